//! Element-quality statistics.
//!
//! Per tet with vertices `x0..x3`, edge vectors `a = x1 - x0`, `b = x2 - x0`, `c = x3 - x0`,
//! and signed volume `V = a . (b x c) / 6`:
//!
//! * circumradius `R = | |a|^2 (b x c) + |b|^2 (c x a) + |c|^2 (a x b) | / (12 |V|)`
//!   (the circumcentre offset from `x0` is that vector divided by `2 a . (b x c)`),
//! * inradius `r = 3 |V| / (A0 + A1 + A2 + A3)` with face areas `A_i`,
//! * aspect ratio `R / (3 r)`, which is 1 for the regular tet and grows without bound as the
//!   tet degenerates,
//! * dihedral angle at edge `(i, j)`: `pi - angle(n_k, n_l)` where `n_k`, `n_l` are the outward
//!   normals of the two faces containing the edge (the faces opposite the other two vertices
//!   `k`, `l`); the regular tet has `acos(1/3) = 70.53 deg` at every edge.

use std::collections::BTreeMap;

use super::boundary::TET_FACES;
use super::{boundary_faces, cross, dot, sub, Mesh};

/// Summary statistics of a mesh. For a mesh without (usable) tets the min/max/mean fields are
/// NaN (serialized as `null`).
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
pub struct MeshQuality {
    pub n_nodes: usize,
    pub n_tets: usize,
    /// Sum of signed tet volumes, mm^3.
    pub volume_mm3: f64,
    /// Smallest signed tet volume, mm^3 (negative for an inverted tet).
    pub min_volume_mm3: f64,
    pub min_dihedral_deg: f64,
    pub max_dihedral_deg: f64,
    /// Largest `R / (3 r)` (1 = regular tet; infinite for a zero-volume tet).
    pub max_aspect_ratio: f64,
    pub mean_aspect_ratio: f64,
    pub min_edge_mm: f64,
    pub max_edge_mm: f64,
    /// Signed volume of each region by name, mm^3.
    pub region_volumes_mm3: BTreeMap<String, f64>,
    /// Number of faces owned by exactly one tet.
    pub boundary_faces: usize,
}

/// Pairs of local vertices forming the 6 edges, each with the two complementary vertices.
const EDGES: [([usize; 2], [usize; 2]); 6] = [
    ([0, 1], [2, 3]),
    ([0, 2], [1, 3]),
    ([0, 3], [1, 2]),
    ([1, 2], [0, 3]),
    ([1, 3], [0, 2]),
    ([2, 3], [0, 1]),
];

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn scale(s: f64, a: [f64; 3]) -> [f64; 3] {
    [s * a[0], s * a[1], s * a[2]]
}

fn add3(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0] + c[0], a[1] + b[1] + c[1], a[2] + b[2] + c[2]]
}

/// Quality measures of one tet.
struct TetQuality {
    volume: f64,
    aspect: f64,
    min_dihedral: f64,
    max_dihedral: f64,
    min_edge: f64,
    max_edge: f64,
}

/// Computes the measures of the tet with vertices `x` (see the module docs). Angles in radians.
fn tet_quality(x: [[f64; 3]; 4]) -> TetQuality {
    let a = sub(x[1], x[0]);
    let b = sub(x[2], x[0]);
    let c = sub(x[3], x[0]);
    let bxc = cross(b, c);
    let six_v = dot(a, bxc);
    let volume = six_v / 6.0;

    // Outward (for V > 0) area-weighted face normals; |n_i| = 2 A_i.
    let normals = TET_FACES.map(|f| cross(sub(x[f[1]], x[f[0]]), sub(x[f[2]], x[f[0]])));
    let area_sum: f64 = normals.iter().map(|n| 0.5 * norm(*n)).sum();

    let circ = add3(
        scale(dot(a, a), bxc),
        scale(dot(b, b), cross(c, a)),
        scale(dot(c, c), cross(a, b)),
    );
    let abs_v = volume.abs();
    let aspect = if abs_v > 0.0 && area_sum > 0.0 {
        let r_circ = norm(circ) / (12.0 * abs_v);
        let r_in = 3.0 * abs_v / area_sum;
        r_circ / (3.0 * r_in)
    } else {
        f64::INFINITY
    };

    let mut min_dihedral = f64::INFINITY;
    let mut max_dihedral = f64::NEG_INFINITY;
    let mut min_edge = f64::INFINITY;
    let mut max_edge = f64::NEG_INFINITY;
    for ([i, j], [k, l]) in EDGES {
        let len = norm(sub(x[j], x[i]));
        min_edge = min_edge.min(len);
        max_edge = max_edge.max(len);
        let (nk, nl) = (normals[k], normals[l]);
        let denom = norm(nk) * norm(nl);
        if denom > 0.0 {
            // Flipping every normal (inverted tet) leaves the product unchanged.
            let cos_between = (dot(nk, nl) / denom).clamp(-1.0, 1.0);
            let theta = std::f64::consts::PI - cos_between.acos();
            min_dihedral = min_dihedral.min(theta);
            max_dihedral = max_dihedral.max(theta);
        }
    }
    TetQuality {
        volume,
        aspect,
        min_dihedral,
        max_dihedral,
        min_edge,
        max_edge,
    }
}

/// Computes [`MeshQuality`] for `mesh`. Intended for validated meshes; tets with out-of-range
/// node ids are skipped, and tets with out-of-range region ids count only towards the totals.
pub fn quality(mesh: &Mesh) -> MeshQuality {
    let mut volume = 0.0;
    let mut min_volume = f64::INFINITY;
    let mut min_dihedral = f64::INFINITY;
    let mut max_dihedral = f64::NEG_INFINITY;
    let mut max_aspect = f64::NEG_INFINITY;
    let mut aspect_sum = 0.0;
    let mut min_edge = f64::INFINITY;
    let mut max_edge = f64::NEG_INFINITY;
    let mut region_volume = vec![0.0; mesh.regions.len()];
    let mut counted = 0usize;

    for (e, t) in mesh.tets.iter().enumerate() {
        let (Some(&x0), Some(&x1), Some(&x2), Some(&x3)) = (
            mesh.nodes.get(t[0]),
            mesh.nodes.get(t[1]),
            mesh.nodes.get(t[2]),
            mesh.nodes.get(t[3]),
        ) else {
            continue;
        };
        let q = tet_quality([x0, x1, x2, x3]);
        counted += 1;
        volume += q.volume;
        min_volume = min_volume.min(q.volume);
        max_aspect = max_aspect.max(q.aspect);
        aspect_sum += q.aspect;
        min_dihedral = min_dihedral.min(q.min_dihedral);
        max_dihedral = max_dihedral.max(q.max_dihedral);
        min_edge = min_edge.min(q.min_edge);
        max_edge = max_edge.max(q.max_edge);
        if let Some(rv) = mesh
            .tet_region
            .get(e)
            .and_then(|&r| region_volume.get_mut(r))
        {
            *rv += q.volume;
        }
    }

    let finite_or_nan = |v: f64| if v.is_finite() { v } else { f64::NAN };
    let mut region_volumes_mm3 = BTreeMap::new();
    for (name, v) in mesh.regions.iter().zip(region_volume) {
        *region_volumes_mm3.entry(name.clone()).or_insert(0.0) += v;
    }
    let (min_dihedral_deg, max_dihedral_deg) = (
        finite_or_nan(min_dihedral).to_degrees(),
        finite_or_nan(max_dihedral).to_degrees(),
    );
    MeshQuality {
        n_nodes: mesh.n_nodes(),
        n_tets: mesh.n_tets(),
        volume_mm3: volume,
        min_volume_mm3: finite_or_nan(min_volume),
        min_dihedral_deg,
        max_dihedral_deg,
        // A zero-volume tet legitimately has infinite aspect ratio.
        max_aspect_ratio: if counted == 0 { f64::NAN } else { max_aspect },
        mean_aspect_ratio: if counted == 0 {
            f64::NAN
        } else {
            aspect_sum / counted as f64
        },
        min_edge_mm: finite_or_nan(min_edge),
        max_edge_mm: finite_or_nan(max_edge),
        region_volumes_mm3,
        boundary_faces: boundary_faces(mesh).len(),
    }
}

impl crate::mesh::Mesh {
    /// Mean length of the tet edges (each edge counted once per tet), mm; 0 for no tets.
    pub fn mean_edge_length(&self) -> f64 {
        let (mut sum, mut count) = (0.0, 0usize);
        for t in &self.tets {
            for (a, b) in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
                let (p, q) = (self.nodes[t[a]], self.nodes[t[b]]);
                sum +=
                    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
                count += 1;
            }
        }
        if count == 0 {
            0.0
        } else {
            sum / count as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::boundary::tests::cube_mesh;
    use super::super::signed_volume;
    use super::*;

    fn regular_tet() -> Mesh {
        let mut nodes = vec![
            [1.0, 1.0, 1.0],
            [1.0, -1.0, -1.0],
            [-1.0, 1.0, -1.0],
            [-1.0, -1.0, 1.0],
        ];
        if signed_volume(nodes[0], nodes[1], nodes[2], nodes[3]) < 0.0 {
            nodes.swap(2, 3);
        }
        Mesh {
            nodes,
            tets: vec![[0, 1, 2, 3]],
            regions: vec!["tissue".into()],
            tet_region: vec![0],
            ..Default::default()
        }
    }

    #[test]
    fn regular_tet_quality() {
        let m = regular_tet();
        let q = quality(&m);
        let dihedral = (1.0f64 / 3.0).acos().to_degrees();
        assert!((dihedral - 70.53).abs() < 0.005);
        assert!((q.min_dihedral_deg - dihedral).abs() < 1e-9);
        assert!((q.max_dihedral_deg - dihedral).abs() < 1e-9);
        assert!((q.max_aspect_ratio - 1.0).abs() < 1e-12);
        assert!((q.mean_aspect_ratio - 1.0).abs() < 1e-12);
        let l = 8f64.sqrt();
        assert!((q.min_edge_mm - l).abs() < 1e-12 && (q.max_edge_mm - l).abs() < 1e-12);
        // V = l^3 / (6 sqrt 2) = 8/3.
        assert!((q.volume_mm3 - 8.0 / 3.0).abs() < 1e-12);
        assert!((q.min_volume_mm3 - 8.0 / 3.0).abs() < 1e-12);
        assert_eq!(q.boundary_faces, 4);
        assert_eq!((q.n_nodes, q.n_tets), (4, 1));
    }

    #[test]
    fn aspect_is_scale_and_orientation_invariant() {
        let mut m = regular_tet();
        for x in &mut m.nodes {
            *x = [x[0] * 7.0 + 3.0, x[1] * 7.0, x[2] * 7.0 - 1.0];
        }
        m.tets[0].swap(2, 3); // inverted
        let q = quality(&m);
        assert!((q.max_aspect_ratio - 1.0).abs() < 1e-12);
        assert!((q.min_dihedral_deg - 70.528_779_365_509_31).abs() < 1e-9);
        assert!(q.min_volume_mm3 < 0.0);
    }

    #[test]
    fn cube_quality() {
        let m = cube_mesh(2);
        let q = quality(&m);
        assert!((q.volume_mm3 - 1.0).abs() < 1e-12);
        assert!((q.min_volume_mm3 - 1.0 / 48.0).abs() < 1e-15);
        assert_eq!(q.boundary_faces, 48);
        assert!((q.region_volumes_mm3["lower"] - 0.5).abs() < 1e-12);
        assert!((q.region_volumes_mm3["upper"] - 0.5).abs() < 1e-12);
        // Kuhn tets: dihedral angles 45, 60 and 90 degrees.
        assert!((q.min_dihedral_deg - 45.0).abs() < 1e-9);
        assert!((q.max_dihedral_deg - 90.0).abs() < 1e-9);
        // R = sqrt(3)/2 h, r = 3V / sum(A) = h / (2 (1 + sqrt 2)).
        let expected = (3f64.sqrt() / 2.0) / (3.0 / (2.0 * (1.0 + 2f64.sqrt())));
        assert!((q.max_aspect_ratio - expected).abs() < 1e-12);
        assert!((q.mean_aspect_ratio - expected).abs() < 1e-12);
        assert!((q.min_edge_mm - 0.5).abs() < 1e-12);
        assert!((q.max_edge_mm - 0.5 * 3f64.sqrt()).abs() < 1e-12);
        #[cfg(feature = "serde")]
        {
            let json = serde_json::to_value(&q).expect("serializable");
            assert_eq!(json["boundary_faces"], 48);
        }
    }

    #[test]
    fn degenerate_and_empty() {
        let mut m = regular_tet();
        // All four vertices in the plane z = 0.
        m.nodes = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        let q = quality(&m);
        assert!(q.max_aspect_ratio.is_infinite());
        assert_eq!(q.volume_mm3, 0.0);

        let q = quality(&Mesh::default());
        assert!(q.min_dihedral_deg.is_nan() && q.mean_aspect_ratio.is_nan());
        assert_eq!(q.boundary_faces, 0);
        #[cfg(feature = "serde")]
        {
            let json = serde_json::to_string(&q).expect("serializable");
            assert!(json.contains("\"min_edge_mm\":null"));
        }
    }
}
