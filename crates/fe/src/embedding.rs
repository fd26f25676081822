//! Point location in a host tet mesh for the embedded-element method.
//!
//! # The embedded-element method
//!
//! Lesion model 4 of seed 002 meshes the lesion independently of the breast: the lesion's own
//! tet mesh overlaps the breast (host) mesh instead of being carved out of it, and every
//! lesion node `p` is tied to the host by the isoparametric map of the host tet `e` that
//! contains it,
//!
//! ```text
//! x_p = sum_a N_a(xi_p) x_a        (a = the 4 nodes of e; equally u_p = sum_a N_a u_a)
//! ```
//!
//! For a linear tet the shape functions are the barycentric coordinates, `N_a(xi_p) =
//! lambda_a(p)`, with `sum_a lambda_a = 1` and `sum_a lambda_a X_a = p` in the reference
//! configuration. Because the weights reproduce every affine field exactly, the tie passes
//! the patch test: a homogeneous host deformation carries the lesion nodes with it exactly.
//!
//! # What this module does
//!
//! - [`HostIndex::new`] validates the host tets (indices in range, finite coordinates, no
//!   degenerate tet) and builds an R-tree ([`rstar`]) over their axis-aligned bounding boxes.
//! - [`HostIndex::locate`] finds the host tet of one point and its barycentric coordinates
//!   ([`Embedded`]); [`embed_points`] does it for a list of points (the lesion nodes) and
//!   reports the first point that lies outside the host as [`EmbeddingError::Outside`], with
//!   its exact distance to the host mesh, so that a REST layer can answer 422 naming the node.
//! - [`Embedded::interpolate`] applies the weights to a nodal vector field of the host (its
//!   displacements, or its node positions to recover the point), and [`tie_rows`] gives the
//!   constraint rows: the 4 host nodes and weights of each embedded point.
//!
//! # What it does not do
//!
//! It does not transfer stiffness (the lesion's element stiffness acting on the host nodes
//! through the tie, and any correction for the host material counted twice inside the lesion
//! volume), and it does not eliminate the constraints from the global system (master-slave
//! substitution, penalty or Lagrange multipliers). Both belong to the assembly and the solver,
//! which take the [`TieRow`]s built here. Points are located in the reference configuration
//! only; nothing here follows the deformed host.
//!
//! # Tolerance
//!
//! `tol` is dimensionless, in barycentric units: a tet accepts a point when every barycentric
//! coordinate is `>= -tol`, that is when the point lies inside the tet or outside it by at most
//! `tol` times the tet's height over the face it is beyond. The accepted coordinates are then
//! clamped at 0 and renormalised to sum 1, which moves the represented point onto the closed
//! tet by `O(tol h)` (`h` the tet's size): a point on or just outside the host's boundary,
//! within that band, is accepted and snapped onto the boundary. `tol` should be a little above
//! round-off ([`DEFAULT_TOL`] = 1e-9): with `tol = 0` a point exactly on a face shared by two
//! tets may be rejected by both because of rounding. Values are clamped to `[0, 1]`; NaN is 0.
//!
//! A point accepted by several tets (on or within `tol` of a shared face, edge or node) goes
//! to the one with the lowest tet index, whatever the R-tree's internal order, so the result
//! depends only on the host's node and tet lists.
//!
//! # Cost
//!
//! Building is `O(n log n)` for `n` host tets (R-tree bulk load) and `O(n)` memory (the
//! index keeps its own copy of the host nodes and tets). A query is `O(log n + k)`, `k` the
//! number of bounding boxes containing the point (a few tens at most on a reasonable mesh),
//! each candidate costing one 3x3 LU solve on the stack: a query allocates nothing apart from
//! the R-tree iterator's own stack. The distance reported for an outside point comes from a
//! nearest-neighbour walk of the R-tree (which keeps a heap); it runs on the error path only.

use super::spatial::ItemBox as TetBox;
use crate::mesh::quadratic::{QuadraticTets, TET10_EDGES};
use nalgebra::{Matrix3, Vector3};
use rstar::{RTree, AABB};

use super::mesh::{cross, dot, signed_volume, sub, Mesh};

/// Default barycentric tolerance for [`HostIndex::locate`] and [`embed_points`].
pub const DEFAULT_TOL: f64 = 1e-9;

/// A host tet is degenerate when `|V| <= DEGENERATE_REL * l_mean^3` (`l_mean` the mean of its
/// 6 edge lengths): the same criterion as [`Mesh::validate`].
pub const DEGENERATE_REL: f64 = 1e-12;

/// Why a host index could not be built or a point could not be embedded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EmbeddingError {
    #[error("the host mesh has no tets")]
    EmptyHost,
    #[error("host tet {tet} references node {node}, but the host has {n_nodes} nodes")]
    NodeOutOfRange {
        tet: usize,
        node: usize,
        n_nodes: usize,
    },
    #[error("host node {node} has a non-finite coordinate")]
    NonFiniteNode { node: usize },
    #[error(
        "host tet {tet} is degenerate (volume {volume_mm3:e} mm^3, |V| <= 1e-12 * mean edge \
         length^3); {count} degenerate host tets in all"
    )]
    DegenerateTet {
        /// Lowest index of a degenerate tet.
        tet: usize,
        volume_mm3: f64,
        /// Number of degenerate tets.
        count: usize,
    },
    #[error("point {index} has a non-finite coordinate")]
    NonFinitePoint { index: usize },
    #[error(
        "point {index} at {point:?} mm lies outside the host mesh, {distance_mm} mm from its \
         nearest host tet {nearest_tet}; {count} points outside in all"
    )]
    Outside {
        /// Index of the first point outside the host (in the order given).
        index: usize,
        point: [f64; 3],
        /// Euclidean distance from the point to the host mesh (to its nearest tet), mm.
        distance_mm: f64,
        nearest_tet: usize,
        /// Number of points outside the host.
        count: usize,
    },
}

/// A point expressed in its host tet: `x = sum_a bary[a] * x[host_tets[tet][a]]`.
///
/// `bary` are the linear shape functions `N_a` at the point: each in `[0, 1]`, summing to 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Embedded {
    pub tet: usize,
    pub bary: [f64; 4],
}

impl Embedded {
    /// The nodal vector field `field` (indexed by host node) at the embedded point:
    /// `sum_a bary[a] * field[host_tets[tet][a]]`. With the host node positions it gives the
    /// point back, with host displacements the point's displacement.
    ///
    /// Panics if `tet` or one of its node ids is out of range of the slices given.
    pub fn interpolate(&self, host_tets: &[[usize; 4]], field: &[[f64; 3]]) -> [f64; 3] {
        let t = host_tets[self.tet];
        let mut out = [0.0; 3];
        for a in 0..4 {
            let f = field[t[a]];
            for k in 0..3 {
                out[k] += self.bary[a] * f[k];
            }
        }
        out
    }

    /// The displacement at the embedded point of the 10-node host tets `q` from a solver state
    /// `x` (nodal displacements first, edge nodes after the vertices): the quadratic shape
    /// functions `N_a = l_a (2 l_a - 1)` at the vertices and `N_ab = 4 l_a l_b` at the edges,
    /// `l` the barycentric coordinates.
    pub fn interpolate_quadratic(&self, q: &QuadraticTets, x: &[f64]) -> [f64; 3] {
        let t = &q.tets[self.tet];
        let l = self.bary;
        let mut out = [0.0; 3];
        let mut add = |node: usize, w: f64| {
            for (k, o) in out.iter_mut().enumerate() {
                *o += w * x.get(3 * node + k).copied().unwrap_or(0.0);
            }
        };
        for a in 0..4 {
            add(t[a], l[a] * (2.0 * l[a] - 1.0));
        }
        for (i, &[a, b]) in TET10_EDGES.iter().enumerate() {
            add(t[4 + i], 4.0 * l[a] * l[b]);
        }
        out
    }

    /// The constraint row of this point: its host tet's nodes and the weights.
    ///
    /// Panics if `tet` is out of range of `host_tets`.
    pub fn tie_row(&self, host_tets: &[[usize; 4]]) -> TieRow {
        TieRow {
            nodes: host_tets[self.tet],
            weights: self.bary,
        }
    }
}

/// One tie constraint: `x_p - sum_a weights[a] * x[nodes[a]] = 0`, the same weights for each
/// of the 3 components. Weights may be 0 (a point on a face, an edge or a node of its tet).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TieRow {
    /// Host node ids.
    pub nodes: [usize; 4],
    /// Shape-function values at the point, summing to 1.
    pub weights: [f64; 4],
}

/// The constraint rows of embedded points, in their order.
///
/// Panics if a tet index is out of range of `host_tets`.
pub fn tie_rows(host_tets: &[[usize; 4]], embedded: &[Embedded]) -> Vec<TieRow> {
    embedded.iter().map(|e| e.tie_row(host_tets)).collect()
}

/// Spatial index of a host tet mesh: locates points in its tets.
#[derive(Debug, Clone)]
pub struct HostIndex {
    nodes: Vec<[f64; 3]>,
    tets: Vec<[usize; 4]>,
    tree: RTree<TetBox>,
    /// Largest bounding-box edge over the tets, mm: scales the query box for `tol`.
    max_extent: f64,
}

impl HostIndex {
    /// Validates the host tets and builds the index: `O(n log n)`.
    ///
    /// Errors, checked in this order: no tets, a node id out of range (first tet), a
    /// non-finite node coordinate (first node), degenerate tets (the first and the count).
    /// Inverted (negatively oriented) tets are accepted: barycentric coordinates do not
    /// depend on the orientation.
    pub fn new(nodes: &[[f64; 3]], tets: &[[usize; 4]]) -> Result<Self, EmbeddingError> {
        if tets.is_empty() {
            return Err(EmbeddingError::EmptyHost);
        }
        let n_nodes = nodes.len();
        for (e, t) in tets.iter().enumerate() {
            if let Some(&node) = t.iter().find(|&&n| n >= n_nodes) {
                return Err(EmbeddingError::NodeOutOfRange {
                    tet: e,
                    node,
                    n_nodes,
                });
            }
        }
        if let Some(node) = nodes.iter().position(|x| !x.iter().all(|c| c.is_finite())) {
            return Err(EmbeddingError::NonFiniteNode { node });
        }
        let mut degenerate: Option<(usize, f64)> = None;
        let mut n_degenerate = 0;
        let mut boxes = Vec::with_capacity(tets.len());
        let mut max_extent = 0.0_f64;
        for (e, t) in tets.iter().enumerate() {
            let x = t.map(|n| nodes[n]);
            let volume = signed_volume(x[0], x[1], x[2], x[3]);
            if volume.abs() <= DEGENERATE_REL * mean_edge(&x).powi(3) {
                n_degenerate += 1;
                if degenerate.is_none() {
                    degenerate = Some((e, volume));
                }
                continue;
            }
            let b = TetBox::around(e, &x, 0.0);
            for k in 0..3 {
                max_extent = max_extent.max(b.upper[k] - b.lower[k]);
            }
            boxes.push(b);
        }
        if let Some((tet, volume_mm3)) = degenerate {
            return Err(EmbeddingError::DegenerateTet {
                tet,
                volume_mm3,
                count: n_degenerate,
            });
        }
        Ok(Self {
            nodes: nodes.to_vec(),
            tets: tets.to_vec(),
            tree: RTree::bulk_load(boxes),
            max_extent,
        })
    }

    /// [`HostIndex::new`] on a mesh's nodes and tets.
    pub fn from_mesh(mesh: &Mesh) -> Result<Self, EmbeddingError> {
        Self::new(&mesh.nodes, &mesh.tets)
    }

    /// The host node coordinates, mm.
    pub fn nodes(&self) -> &[[f64; 3]] {
        &self.nodes
    }

    /// The host tets (the index space of [`Embedded::tet`]).
    pub fn tets(&self) -> &[[usize; 4]] {
        &self.tets
    }

    /// The host tet containing `p` (within `tol`, see the module doc) and the clamped,
    /// renormalised barycentric coordinates of `p` in it; the lowest tet index when several
    /// accept it. `None` when no tet accepts it or `p` is not finite. `O(log n)`, no
    /// allocation.
    pub fn locate(&self, p: [f64; 3], tol: f64) -> Option<Embedded> {
        if !p.iter().all(|c| c.is_finite()) {
            return None;
        }
        let tol = if tol.is_nan() {
            0.0
        } else {
            tol.clamp(0.0, 1.0)
        };
        // A point with all coordinates >= -tol lies within 3 tol * extent of its tet's box
        // along each axis (at most 3 coordinates are negative, each weighting a node within
        // one extent of the box).
        let r = 3.0 * tol * self.max_extent;
        let query = AABB::from_corners(
            [p[0] - r, p[1] - r, p[2] - r],
            [p[0] + r, p[1] + r, p[2] + r],
        );
        let mut best: Option<(usize, [f64; 4])> = None;
        for cand in self.tree.locate_in_envelope_intersecting(query) {
            if best.is_some_and(|(e, _)| e < cand.item) {
                continue;
            }
            if let Some(l) = self.barycentric(cand.item, p) {
                if l.iter().all(|&c| c >= -tol) {
                    best = Some((cand.item, l));
                }
            }
        }
        best.map(|(tet, l)| Embedded {
            tet,
            bary: clamp_normalise(l),
        })
    }

    /// The host tet nearest to `p` and the Euclidean distance from `p` to it (0 inside), mm;
    /// the lowest tet index among equally near ones. `None` when `p` is not finite. Walks the
    /// R-tree in order of box distance and stops once the boxes are farther than the best tet.
    pub fn nearest_tet(&self, p: [f64; 3]) -> Option<(usize, f64)> {
        if !p.iter().all(|c| c.is_finite()) {
            return None;
        }
        let mut best: Option<(usize, f64)> = None;
        for (cand, box_d2) in self.tree.nearest_neighbor_iter_with_distance_2(p) {
            if best.is_some_and(|(_, d2)| box_d2 > d2) {
                break;
            }
            let d2 = self.distance_2_to_tet(cand.item, p);
            let better = match best {
                None => true,
                Some((e, b)) => d2 < b || (d2 == b && cand.item < e),
            };
            if better {
                best = Some((cand.item, d2));
            }
        }
        best.map(|(e, d2)| (e, d2.sqrt()))
    }

    /// Unclamped barycentric coordinates of `p` in tet `e`, from `J xi = p - x0` with
    /// `J = [x1 - x0, x2 - x0, x3 - x0]`; `None` if `J` is singular.
    fn barycentric(&self, e: usize, p: [f64; 3]) -> Option<[f64; 4]> {
        let [x0, x1, x2, x3] = self.tets[e].map(|n| self.nodes[n]);
        let (a, b, c) = (sub(x1, x0), sub(x2, x0), sub(x3, x0));
        let j = Matrix3::new(
            a[0], b[0], c[0], //
            a[1], b[1], c[1], //
            a[2], b[2], c[2],
        );
        let d = sub(p, x0);
        let xi = j.lu().solve(&Vector3::new(d[0], d[1], d[2]))?;
        Some([1.0 - xi[0] - xi[1] - xi[2], xi[0], xi[1], xi[2]])
    }

    /// Squared distance from `p` to the closed tet `e`: 0 inside, else to the nearest face.
    fn distance_2_to_tet(&self, e: usize, p: [f64; 3]) -> f64 {
        if let Some(l) = self.barycentric(e, p) {
            if l.iter().all(|&c| c >= 0.0) {
                return 0.0;
            }
        }
        let x = self.tets[e].map(|n| self.nodes[n]);
        const FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];
        FACES
            .iter()
            .map(|f| {
                let q = closest_on_triangle(p, x[f[0]], x[f[1]], x[f[2]]);
                let v = sub(p, q);
                dot(v, v)
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// Locates every point in the host: the embedded points in the order given.
///
/// Errors: the first non-finite point, else the first point no tet accepts
/// ([`EmbeddingError::Outside`], with its distance to the host and the number of such points).
/// No allocation per point apart from the result.
pub fn embed_points(
    index: &HostIndex,
    points: &[[f64; 3]],
    tol: f64,
) -> Result<Vec<Embedded>, EmbeddingError> {
    if let Some(i) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(EmbeddingError::NonFinitePoint { index: i });
    }
    let mut out = Vec::with_capacity(points.len());
    let mut first_outside: Option<usize> = None;
    let mut count = 0;
    for (i, &p) in points.iter().enumerate() {
        match index.locate(p, tol) {
            Some(e) => out.push(e),
            None => {
                count += 1;
                if first_outside.is_none() {
                    first_outside = Some(i);
                }
            }
        }
    }
    match first_outside {
        None => Ok(out),
        Some(i) => {
            let point = points[i];
            let (nearest_tet, distance_mm) = index.nearest_tet(point).unwrap_or((0, f64::NAN));
            Err(EmbeddingError::Outside {
                index: i,
                point,
                distance_mm,
                nearest_tet,
                count,
            })
        }
    }
}

/// Negative coordinates set to 0, then scaled to sum 1.
fn clamp_normalise(l: [f64; 4]) -> [f64; 4] {
    let c = l.map(|x| x.max(0.0));
    // The unclamped coordinates sum to 1, so the clamped ones sum to at least about 1.
    let s = c[0] + c[1] + c[2] + c[3];
    c.map(|x| x / s)
}

/// Mean of the 6 edge lengths of a tet.
fn mean_edge(x: &[[f64; 3]; 4]) -> f64 {
    const EDGES: [[usize; 2]; 6] = [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]];
    EDGES
        .iter()
        .map(|&[i, j]| {
            let v = sub(x[i], x[j]);
            dot(v, v).sqrt()
        })
        .sum::<f64>()
        / 6.0
}

/// The point of triangle `(a, b, c)` closest to `p` (Voronoi regions of vertices, edges and
/// face; Ericson, Real-Time Collision Detection, 5.1.5). The triangle must not be degenerate.
fn closest_on_triangle(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let along =
        |o: [f64; 3], d: [f64; 3], t: f64| [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]];
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        // d1 - d3 = |ab|^2 > 0.
        return along(a, ab, d1 / (d1 - d3));
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        // d2 - d6 = |ac|^2 > 0.
        return along(a, ac, d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        // (d4 - d3) + (d5 - d6) = |bc|^2 > 0.
        return along(b, sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    // Inside the face: va + vb + vc = |ab x ac|^2 > 0.
    let n = cross(ab, ac);
    let denom = dot(n, n);
    let v = vb / denom;
    let w = vc / denom;
    [
        a[0] + v * ab[0] + w * ac[0],
        a[1] + v * ab[1] + w * ac[1],
        a[2] + v * ab[2] + w * ac[2],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::{box_mesh, merge_blocks, structured_block};
    use std::collections::HashMap;

    /// Tiny deterministic generator: 64-bit LCG, top 53 bits as a float in [0, 1).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// A quadratic field given at the 10-node tets' nodes is reproduced exactly at any point
    /// (a linear interpolation of the vertices alone would miss its curvature).
    #[test]
    fn quadratic_interpolation_reproduces_a_quadratic_field() {
        let mesh = host_mesh();
        let q = QuadraticTets::new(&mesh);
        let field = |p: [f64; 3]| {
            [
                0.01 * p[0] * p[1] - 0.002 * p[2] * p[2] + 0.3,
                0.004 * p[0] * p[0] + 0.02 * p[1],
                -0.003 * p[1] * p[2] + 0.001 * p[0] * p[2],
            ]
        };
        let x: Vec<f64> = q.positions(&mesh).into_iter().flat_map(field).collect();
        let index = HostIndex::from_mesh(&mesh).unwrap();
        let mut rng = Lcg(7);
        let vertices: Vec<[f64; 3]> = mesh.nodes.iter().map(|&v| field(v)).collect();
        let mut worst_linear = 0.0f64;
        for _ in 0..50 {
            let p = shear(rng.next(), rng.next(), rng.next());
            let at = embed_points(&index, &[p], DEFAULT_TOL).unwrap()[0];
            let got = at.interpolate_quadratic(&q, &x);
            let want = field(p);
            let linear = at.interpolate(&mesh.tets, &vertices);
            for k in 0..3 {
                assert!((got[k] - want[k]).abs() < 1e-10, "{got:?} vs {want:?}");
                worst_linear = worst_linear.max((linear[k] - want[k]).abs());
            }
        }
        assert!(worst_linear > 1e-3, "the field is curved: {worst_linear}");
    }

    /// The affine map of the unit cube onto the host parallelepiped, mm.
    fn shear(u: f64, v: f64, w: f64) -> [f64; 3] {
        [40.0 * u + 5.0 * v, 30.0 * v + 3.0 * w, 20.0 * w + 2.0 * u]
    }

    /// A 4x3x2-cell sheared block in Kuhn tets, made of two 2x3x2 blocks merged along
    /// u = 1/2, its interior nodes displaced (boundary nodes left on the planar faces).
    fn host_mesh() -> Mesh {
        use std::f64::consts::PI;
        let map = |u: f64, v: f64, w: f64| {
            let s = (PI * u).sin() * (PI * v).sin() * (PI * w).sin();
            shear(u + 0.04 * s, v - 0.03 * s, w + 0.05 * s)
        };
        let left = structured_block(2, 3, 2, move |u, v, w| map(0.5 * u, v, w));
        let right = structured_block(2, 3, 2, move |u, v, w| map(0.5 + 0.5 * u, v, w));
        let mesh = merge_blocks(vec![left, right], 1e-9);
        assert!(mesh.validate().is_ok());
        assert_eq!(mesh.n_tets(), 6 * 24);
        assert_eq!(mesh.n_nodes(), 5 * 4 * 3);
        mesh
    }

    /// The lowest tet whose raw coordinates are all >= -tol, by brute force.
    fn brute_force(index: &HostIndex, p: [f64; 3], tol: f64) -> Option<usize> {
        (0..index.tets().len()).find(|&e| {
            index
                .barycentric(e, p)
                .is_some_and(|l| l.iter().all(|&c| c >= -tol))
        })
    }

    fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
        let v = sub(a, b);
        dot(v, v).sqrt()
    }

    #[test]
    fn random_interior_points_are_located_and_reproduced() {
        let mesh = host_mesh();
        let index = HostIndex::from_mesh(&mesh).unwrap();
        let mut rng = Lcg(2024);
        let points: Vec<[f64; 3]> = (0..2000)
            .map(|_| shear(rng.next(), rng.next(), rng.next()))
            .collect();
        let embedded = embed_points(&index, &points, DEFAULT_TOL).unwrap();
        assert_eq!(embedded.len(), points.len());
        let mut used = vec![false; mesh.n_tets()];
        for (p, e) in points.iter().zip(&embedded) {
            assert_eq!(Some(e.tet), brute_force(&index, *p, DEFAULT_TOL));
            assert!(e.bary.iter().all(|&c| (0.0..=1.0).contains(&c)), "{e:?}");
            assert!((e.bary.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            let x = e.interpolate(index.tets(), &mesh.nodes);
            assert!(dist(x, *p) < 1e-12, "{x:?} vs {p:?}");
            used[e.tet] = true;
        }
        // The points fall all over the host.
        assert!(used.iter().filter(|&&u| u).count() > mesh.n_tets() * 9 / 10);
    }

    #[test]
    fn the_rtree_agrees_with_brute_force_inside_and_outside() {
        let mesh = host_mesh();
        let index = HostIndex::from_mesh(&mesh).unwrap();
        let mut rng = Lcg(7);
        let (mut inside, mut outside) = (0, 0);
        for _ in 0..2000 {
            // Parameters in [-0.2, 1.2]^3: about a third of the points are outside.
            let p = shear(
                1.4 * rng.next() - 0.2,
                1.4 * rng.next() - 0.2,
                1.4 * rng.next() - 0.2,
            );
            let found = index.locate(p, DEFAULT_TOL).map(|e| e.tet);
            assert_eq!(found, brute_force(&index, p, DEFAULT_TOL), "{p:?}");
            match found {
                Some(_) => inside += 1,
                None => {
                    outside += 1;
                    let (_, d) = index.nearest_tet(p).unwrap();
                    assert!(d > 0.0);
                }
            }
        }
        assert!(inside > 300 && outside > 300, "{inside} {outside}");
    }

    #[test]
    fn affine_fields_are_interpolated_exactly() {
        let mesh = host_mesh();
        let index = HostIndex::from_mesh(&mesh).unwrap();
        let a = [
            [0.02, -0.05, 0.01],
            [0.03, 0.04, -0.02],
            [-0.01, 0.06, 0.05],
        ];
        let b = [1.5, -0.7, 2.25];
        let u = |x: [f64; 3]| -> [f64; 3] {
            let mut y = b;
            for i in 0..3 {
                for j in 0..3 {
                    y[i] += a[i][j] * x[j];
                }
            }
            y
        };
        let field: Vec<[f64; 3]> = mesh.nodes.iter().map(|&x| u(x)).collect();
        let mut rng = Lcg(99);
        let points: Vec<[f64; 3]> = (0..500)
            .map(|_| shear(rng.next(), rng.next(), rng.next()))
            .collect();
        let embedded = embed_points(&index, &points, DEFAULT_TOL).unwrap();
        let rows = tie_rows(index.tets(), &embedded);
        for ((p, e), row) in points.iter().zip(&embedded).zip(&rows) {
            let got = e.interpolate(index.tets(), &field);
            assert!(dist(got, u(*p)) < 1e-12, "{got:?} vs {:?}", u(*p));
            // The tie row carries the same map.
            assert_eq!(row.nodes, index.tets()[e.tet]);
            assert!((row.weights.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            let mut x = [0.0; 3];
            for a in 0..4 {
                for k in 0..3 {
                    x[k] += row.weights[a] * mesh.nodes[row.nodes[a]][k];
                }
            }
            assert!(dist(x, *p) < 1e-12);
        }
    }

    #[test]
    fn nodes_faces_and_edges_resolve_to_the_lowest_tet() {
        let mesh = host_mesh();
        // The rule depends on the tet order only: check it on the mesh and with the tets
        // listed in reverse (a different R-tree layout and different winners).
        let mut reversed = mesh.tets.clone();
        reversed.reverse();
        for tets in [mesh.tets.clone(), reversed] {
            let index = HostIndex::new(&mesh.nodes, &tets).unwrap();
            let lowest_with = |nodes: &[usize]| {
                (0..tets.len())
                    .find(|&e| nodes.iter().all(|n| tets[e].contains(n)))
                    .unwrap()
            };

            // Host nodes: weight 1 at the node in the lowest incident tet.
            for (n, &x) in mesh.nodes.iter().enumerate() {
                let e = index.locate(x, DEFAULT_TOL).unwrap();
                assert_eq!(e.tet, lowest_with(&[n]));
                assert_eq!(index.locate(x, DEFAULT_TOL), Some(e));
                let slot = tets[e.tet].iter().position(|&m| m == n).unwrap();
                for a in 0..4 {
                    let expected = if a == slot { 1.0 } else { 0.0 };
                    assert!((e.bary[a] - expected).abs() < 1e-12, "{e:?}");
                }
            }

            // Interior faces (shared by two tets): centroids and random points on them.
            let mut faces: HashMap<[usize; 3], Vec<usize>> = HashMap::new();
            for (e, t) in tets.iter().enumerate() {
                for skip in 0..4 {
                    let mut f = [0; 3];
                    let mut k = 0;
                    for a in 0..4 {
                        if a != skip {
                            f[k] = t[a];
                            k += 1;
                        }
                    }
                    f.sort_unstable();
                    faces.entry(f).or_default().push(e);
                }
            }
            let mut rng = Lcg(5);
            let mut n_shared = 0;
            for (f, owners) in &faces {
                if owners.len() != 2 {
                    continue;
                }
                n_shared += 1;
                let expected = owners[0].min(owners[1]);
                let x = f.map(|n| mesh.nodes[n]);
                let (r, s) = (rng.next(), rng.next());
                let w = if r + s < 1.0 {
                    [r, s, 1.0 - r - s]
                } else {
                    [1.0 - r, 1.0 - s, r + s - 1.0]
                };
                let on_face = |w: [f64; 3]| -> [f64; 3] {
                    [0, 1, 2].map(|k| w[0] * x[0][k] + w[1] * x[1][k] + w[2] * x[2][k])
                };
                for p in [on_face([1.0 / 3.0; 3]), on_face(w)] {
                    let e = index.locate(p, DEFAULT_TOL).unwrap();
                    assert_eq!(e.tet, expected);
                    // The node opposite the face has no weight.
                    let opposite = (0..4).find(|&a| !f.contains(&tets[e.tet][a])).unwrap();
                    assert!(e.bary[opposite] < 1e-12, "{e:?}");
                    assert!(dist(e.interpolate(&tets, &mesh.nodes), p) < 1e-12);
                }
            }
            assert!(n_shared > 200, "{n_shared}");

            // Edges: midpoints go to the lowest tet holding both nodes.
            for t in &tets {
                for (i, j) in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
                    let (a, b) = (mesh.nodes[t[i]], mesh.nodes[t[j]]);
                    let m = [0, 1, 2].map(|k| 0.5 * (a[k] + b[k]));
                    let e = index.locate(m, DEFAULT_TOL).unwrap();
                    assert_eq!(e.tet, lowest_with(&[t[i], t[j]]));
                }
            }
        }
    }

    #[test]
    fn points_outside_report_index_and_distance() {
        let mesh = box_mesh(40.0, 30.0, 20.0, [4, 3, 2]);
        let index = HostIndex::from_mesh(&mesh).unwrap();
        let inside = [12.3, 17.1, 4.4];
        let pushed = [
            [-1.0, 15.2, 10.3],
            [41.0, 15.2, 10.3],
            [20.4, -1.0, 10.3],
            [20.4, 31.0, 10.3],
            [20.4, 15.2, -1.0],
            [20.4, 15.2, 21.0],
        ];
        for p in pushed {
            match embed_points(&index, &[inside, inside, p], DEFAULT_TOL) {
                Err(EmbeddingError::Outside {
                    index: i,
                    point,
                    distance_mm,
                    nearest_tet,
                    count,
                }) => {
                    assert_eq!((i, point, count), (2, p, 1));
                    assert!((distance_mm - 1.0).abs() < 1e-12, "{distance_mm}");
                    assert_eq!(index.nearest_tet(p), Some((nearest_tet, distance_mm)));
                }
                other => panic!("{p:?}: {other:?}"),
            }
        }

        // Far away: the nearest host point is the corner (40, 0, 20).
        let far = [1000.0, -500.0, 300.0];
        let err = embed_points(&index, &[inside, far, inside, pushed[0]], DEFAULT_TOL).unwrap_err();
        let expected = dist(far, [40.0, 0.0, 20.0]);
        match &err {
            EmbeddingError::Outside {
                index: i,
                distance_mm,
                count,
                ..
            } => {
                assert_eq!((*i, *count), (1, 2));
                assert!((distance_mm - expected).abs() < 1e-9 * expected);
            }
            other => panic!("{other:?}"),
        }
        assert!(err.to_string().starts_with("point 1 at"), "{err}");

        // Within the tolerance band a point is accepted and snapped onto the boundary;
        // beyond it, rejected.
        let just_out = [-1e-10, 15.2, 10.3];
        let e = index.locate(just_out, DEFAULT_TOL).unwrap();
        let x = e.interpolate(index.tets(), &mesh.nodes);
        assert!(x[0].abs() < 1e-12 && dist(x, just_out) < 1e-9, "{x:?}");
        assert_eq!(index.locate([-1e-3, 15.2, 10.3], DEFAULT_TOL), None);

        // Non-finite points.
        assert_eq!(
            embed_points(&index, &[inside, [f64::NAN, 0.0, 0.0]], DEFAULT_TOL),
            Err(EmbeddingError::NonFinitePoint { index: 1 })
        );
    }

    #[test]
    fn bad_hosts_are_reported() {
        let nodes = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 1.0, 0.0],
        ];
        // Tet 1 is flat (all in z = 0), tet 2 has a repeated node.
        let tets = [[0, 1, 2, 3], [0, 1, 4, 2], [0, 0, 1, 3], [1, 4, 2, 3]];
        match HostIndex::new(&nodes, &tets) {
            Err(EmbeddingError::DegenerateTet {
                tet,
                volume_mm3,
                count,
            }) => {
                assert_eq!((tet, count), (1, 2));
                assert_eq!(volume_mm3, 0.0);
            }
            other => panic!("{other:?}"),
        }
        let err = HostIndex::new(&nodes, &tets[1..2]).unwrap_err();
        assert!(
            err.to_string().contains("host tet 0 is degenerate"),
            "{err}"
        );

        assert_eq!(
            HostIndex::new(&nodes, &[[0, 1, 2, 3], [1, 2, 3, 5]]).unwrap_err(),
            EmbeddingError::NodeOutOfRange {
                tet: 1,
                node: 5,
                n_nodes: 5
            }
        );
        let mut bad = nodes;
        bad[3][2] = f64::INFINITY;
        assert_eq!(
            HostIndex::new(&bad, &tets[..1]).unwrap_err(),
            EmbeddingError::NonFiniteNode { node: 3 }
        );
        assert_eq!(
            HostIndex::new(&nodes, &[]).unwrap_err(),
            EmbeddingError::EmptyHost
        );

        // Valid tets of either orientation are fine.
        let index = HostIndex::new(&nodes, &[[0, 1, 2, 3], [1, 2, 4, 3]]).unwrap();
        let e = index.locate([0.6, 0.6, 0.1], DEFAULT_TOL).unwrap();
        assert_eq!(e.tet, 1);
        assert!(dist(e.interpolate(index.tets(), &nodes), [0.6, 0.6, 0.1]) < 1e-14);
    }

    #[test]
    fn closest_point_on_triangle_regions() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]);
        let cases = [
            ([0.5, 0.5, 3.0], [0.5, 0.5, 0.0]),
            ([-1.0, -1.0, 1.0], a),
            ([3.0, -1.0, 0.0], b),
            ([-1.0, 3.0, 0.0], c),
            ([1.0, -2.0, 0.0], [1.0, 0.0, 0.0]),
            ([-2.0, 1.0, 0.0], [0.0, 1.0, 0.0]),
            ([2.0, 2.0, 1.0], [1.0, 1.0, 0.0]),
        ];
        for (p, q) in cases {
            assert!(dist(closest_on_triangle(p, a, b, c), q) < 1e-15, "{p:?}");
        }
    }
}
