//! Lesion position, size and overlap under MRI-biopsy compression (seed 002).
//!
//! A lesion is a tet mesh, either one region of the breast mesh ([`LesionGeometry::from_region`])
//! or an independent mesh ([`LesionGeometry::new`], e.g. the embedded lesion of model 4). After a
//! solve its nodes are moved by their displacements ([`LesionGeometry::deformed`]) and the
//! planner gets the centroid travel, volume and surface area ([`lesion_report`]), the error
//! against an observed centroid ([`centroid_error`]) and the overlap of two lesions ([`overlap`]):
//! the Dice coefficient of their volumes and the share of the reference surface lying inside the
//! other lesion. Lengths are mm, areas mm^2, volumes mm^3.
//!
//! Invariant: the constructors orient every tet positively in the configuration given
//! (`det[x1 - x0, x2 - x0, x3 - x0] > 0`, swapping nodes 2 and 3 where needed). A deformed
//! geometry keeps that connectivity, so its boundary stays consistently oriented even if a tet
//! inverts, and an inverted tet counts with negative volume.

use serde::Serialize;

use mammasim_fe::embedding::{EmbeddingError, HostIndex};
use mammasim_fe::mesh::{boundary_faces, cross, dot, signed_volume, sub, Mesh};
use mammasim_fe::surface::Surface;

/// Default number of volume samples along each axis of the union bounding box in [`overlap`].
pub const DEFAULT_SAMPLES_PER_AXIS: usize = 48;

/// Default subdivision of each reference boundary triangle in [`overlap`]: 2 gives 4 samples
/// (the centroids of the midpoint subdivision).
pub const DEFAULT_SURFACE_SUBDIVISION: usize = 2;

/// Barycentric tolerance of the point-in-tet test (see [`mammasim_fe::embedding`]).
pub const INSIDE_TOL: f64 = 1e-9;

/// Why a lesion geometry or one of its measures could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LesionError {
    #[error("the mesh has no region {0}")]
    UnknownRegion(String),
    #[error("the lesion has no tets (an empty region?)")]
    NoTets,
    #[error("a tet references node {node}, but there are {n_nodes} nodes")]
    NodeOutOfRange { node: usize, n_nodes: usize },
    #[error("lesion node {node} has a non-finite coordinate")]
    NonFiniteNode { node: usize },
    #[error("the lesion has {n_nodes} nodes but {found} displacements were given")]
    DisplacementCount { n_nodes: usize, found: usize },
    #[error("a lesion node is mesh node {global}, but the field has {len} entries")]
    GlobalOutOfRange { global: usize, len: usize },
    #[error("samples_per_axis and surface_subdivision must be at least 1")]
    NoSamples,
    #[error("no point of the {0}^3 sampling grid lies inside either lesion")]
    Unresolved(usize),
    #[error("cannot index the lesion tets for inside tests: {0}")]
    Index(#[from] EmbeddingError),
    #[error(
        "the surface is not closed and consistently oriented: edge {a}-{b} is not shared by \
         exactly two triangles running it in opposite directions"
    )]
    OpenSurface { a: usize, b: usize },
    #[error(
        "the surface is not star-shaped about its centroid (triangle {triangle} faces it): give \
         the lesion as a tet mesh"
    )]
    NotStarShaped { triangle: usize },
}

/// A lesion tet mesh (node coordinates in mm) and the breast-mesh node of each lesion node.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct LesionGeometry {
    /// Node coordinates, mm.
    pub nodes: Vec<[f64; 3]>,
    /// Tets as indices into `nodes`, positively oriented (see the module doc).
    pub tets: Vec<[usize; 4]>,
    /// `global[i]` is the node of the source mesh that lesion node `i` was taken from (the
    /// identity for an independent mesh): used to pull the lesion's displacements.
    pub global: Vec<usize>,
}

impl LesionGeometry {
    /// An independent lesion mesh (`global` is the identity). Negatively oriented tets are
    /// reoriented. Errors: no tets, a node id out of range, a non-finite coordinate.
    pub fn new(nodes: Vec<[f64; 3]>, tets: Vec<[usize; 4]>) -> Result<Self, LesionError> {
        let global = (0..nodes.len()).collect();
        Self::checked(nodes, tets, global)
    }

    /// The tets of region `region` of `mesh`, with their nodes renumbered compactly in
    /// increasing mesh-node order (`global` maps back). Errors: unknown or empty region, a node
    /// id out of range, a non-finite coordinate.
    pub fn from_region(mesh: &Mesh, region: usize) -> Result<Self, LesionError> {
        if region >= mesh.regions.len() {
            return Err(LesionError::UnknownRegion(format!("index {region}")));
        }
        let selected: Vec<[usize; 4]> = (mesh.tets.iter().zip(&mesh.tet_region))
            .filter(|(_, &r)| r == region)
            .map(|(t, _)| *t)
            .collect();
        let mut global: Vec<usize> = selected.iter().flatten().copied().collect();
        global.sort_unstable();
        global.dedup();
        let n_nodes = mesh.nodes.len();
        if let Some(&node) = global.last().filter(|&&n| n >= n_nodes) {
            return Err(LesionError::NodeOutOfRange { node, n_nodes });
        }
        let mut local = vec![usize::MAX; n_nodes];
        for (i, &g) in global.iter().enumerate() {
            local[g] = i;
        }
        let nodes = global.iter().map(|&g| mesh.nodes[g]).collect();
        let tets = selected.iter().map(|t| t.map(|g| local[g])).collect();
        Self::checked(nodes, tets, global)
    }

    /// [`LesionGeometry::from_region`] by region name.
    pub fn from_region_name(mesh: &Mesh, name: &str) -> Result<Self, LesionError> {
        let region = mesh.region_index(name);
        let region = region.ok_or_else(|| LesionError::UnknownRegion(format!("'{name}'")))?;
        Self::from_region(mesh, region)
    }

    fn checked(
        nodes: Vec<[f64; 3]>,
        mut tets: Vec<[usize; 4]>,
        global: Vec<usize>,
    ) -> Result<Self, LesionError> {
        if tets.is_empty() {
            return Err(LesionError::NoTets);
        }
        let n_nodes = nodes.len();
        if let Some(&node) = tets.iter().flatten().find(|&&n| n >= n_nodes) {
            return Err(LesionError::NodeOutOfRange { node, n_nodes });
        }
        if let Some(node) = nodes.iter().position(|x| !x.iter().all(|c| c.is_finite())) {
            return Err(LesionError::NonFiniteNode { node });
        }
        for t in &mut tets {
            if signed_volume(nodes[t[0]], nodes[t[1]], nodes[t[2]], nodes[t[3]]) < 0.0 {
                t.swap(2, 3);
            }
        }
        Ok(Self {
            nodes,
            tets,
            global,
        })
    }

    /// The displacements (mm) of the lesion nodes, pulled from a field indexed by source-mesh
    /// node through `global`. Error when `global` points past the end of the field.
    pub fn local_displacements(&self, field: &[[f64; 3]]) -> Result<Vec<[f64; 3]>, LesionError> {
        let len = field.len();
        let missing = |global| LesionError::GlobalOutOfRange { global, len };
        let pull = |&g: &usize| field.get(g).copied().ok_or_else(|| missing(g));
        self.global.iter().map(pull).collect()
    }

    /// The lesion with node `i` moved by `displacement[i]` (mm); same tets and `global`.
    /// Error when the count differs from the number of nodes.
    pub fn deformed(&self, displacement: &[[f64; 3]]) -> Result<Self, LesionError> {
        if displacement.len() != self.nodes.len() {
            return Err(LesionError::DisplacementCount {
                n_nodes: self.nodes.len(),
                found: displacement.len(),
            });
        }
        let nodes = self
            .nodes
            .iter()
            .zip(displacement)
            .map(|(x, u)| [x[0] + u[0], x[1] + u[1], x[2] + u[2]])
            .collect();
        Ok(Self {
            nodes,
            tets: self.tets.clone(),
            global: self.global.clone(),
        })
    }

    /// [`LesionGeometry::deformed`] by a displacement field of the source mesh (via `global`).
    pub fn deformed_by_mesh_field(&self, field: &[[f64; 3]]) -> Result<Self, LesionError> {
        self.deformed(&self.local_displacements(field)?)
    }

    /// Volume (mm^3) and first moment `sum_e V_e c_e` (mm^4), `c_e` the mean of tet `e`'s
    /// corners, with the signed tet volumes `V_e`.
    fn moments(&self) -> (f64, [f64; 3]) {
        let mut first = [0.0; 3];
        let mut volume = 0.0;
        for t in &self.tets {
            let x = t.map(|n| self.nodes[n]);
            let v = signed_volume(x[0], x[1], x[2], x[3]);
            volume += v;
            for k in 0..3 {
                first[k] += v * (x[0][k] + x[1][k] + x[2][k] + x[3][k]) / 4.0;
            }
        }
        (volume, first)
    }

    /// Volume, mm^3: the sum of the signed tet volumes.
    pub fn volume(&self) -> f64 {
        self.moments().0
    }

    /// Volume-weighted centroid, mm: `sum_e V_e c_e / sum_e V_e`, `c_e` the mean of tet `e`'s
    /// four corners (the exact centroid of the solid, not the mean of the nodes). NaN when the
    /// volume is 0.
    pub fn centroid(&self) -> [f64; 3] {
        let (volume, first) = self.moments();
        first.map(|m| m / volume)
    }

    /// The boundary faces (used by exactly one tet) as lesion-node triples whose right-hand
    /// normal `(x1 - x0) x (x2 - x0)` points out of the lesion (away from the owning tet's
    /// fourth node), ordered by owning tet and local face. Faces shared by three or more tets
    /// count as interior.
    pub fn boundary_triangles(&self) -> Vec<[usize; 3]> {
        let topology = Mesh {
            tets: self.tets.clone(),
            ..Default::default()
        };
        boundary_faces(&topology).iter().map(|f| f.nodes).collect()
    }

    /// Area of the boundary, mm^2.
    pub fn surface_area(&self) -> f64 {
        self.boundary_triangles()
            .iter()
            .map(|t| triangle_area(t.map(|n| self.nodes[n])))
            .sum()
    }

    /// The boundary as a triangle surface (vertices = boundary nodes in increasing lesion-node
    /// order, mm; triangles outward), ready for an STL writer.
    pub fn to_surface(&self) -> Surface {
        let mesh = Mesh {
            nodes: self.nodes.clone(),
            tets: self.tets.clone(),
            ..Default::default()
        };
        Surface::deformed_boundary(&mesh, &[])
    }

    /// Axis-aligned bounding box of the nodes, mm.
    fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for x in &self.nodes {
            for k in 0..3 {
                lo[k] = lo[k].min(x[k]);
                hi[k] = hi[k].max(x[k]);
            }
        }
        (lo, hi)
    }
}

/// Area of a triangle, mm^2.
fn triangle_area(x: [[f64; 3]; 3]) -> f64 {
    let n = cross(sub(x[1], x[0]), sub(x[2], x[0]));
    0.5 * dot(n, n).sqrt()
}

fn norm(v: [f64; 3]) -> f64 {
    dot(v, v).sqrt()
}

/// What happened to a lesion between two configurations (e.g. diagnostic and compressed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct LesionReport {
    /// Volume-weighted centroid before, mm.
    pub centroid_before_mm: [f64; 3],
    /// Volume-weighted centroid after, mm.
    pub centroid_after_mm: [f64; 3],
    /// Centroid travel `after - before`, mm.
    pub displacement_mm: [f64; 3],
    /// Euclidean length of the centroid travel, mm.
    pub displacement_magnitude_mm: f64,
    /// Volume before, mm^3.
    pub volume_before_mm3: f64,
    /// Volume after, mm^3.
    pub volume_after_mm3: f64,
    /// Boundary area before, mm^2.
    pub surface_area_before_mm2: f64,
    /// Boundary area after, mm^2.
    pub surface_area_after_mm2: f64,
}

/// Centroid travel, volumes and surface areas of a lesion in two configurations. The two
/// geometries need not share a mesh (e.g. a predicted and a segmented lesion).
pub fn lesion_report(before: &LesionGeometry, after: &LesionGeometry) -> LesionReport {
    let c0 = before.centroid();
    let c1 = after.centroid();
    let d = sub(c1, c0);
    LesionReport {
        centroid_before_mm: c0,
        centroid_after_mm: c1,
        displacement_mm: d,
        displacement_magnitude_mm: norm(d),
        volume_before_mm3: before.volume(),
        volume_after_mm3: after.volume(),
        surface_area_before_mm2: before.surface_area(),
        surface_area_after_mm2: after.surface_area(),
    }
}

/// Error of a predicted lesion centroid against an observed one (seed 002, Table 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct CentroidError {
    /// `|predicted_k - observed_k|` for each axis, mm.
    pub per_axis_mm: [f64; 3],
    /// Euclidean distance between the two centroids, mm.
    pub magnitude_mm: f64,
}

/// Per-axis and Euclidean distance between a predicted and an observed centroid (mm).
pub fn centroid_error(predicted: [f64; 3], observed: [f64; 3]) -> CentroidError {
    let d = sub(predicted, observed);
    CentroidError {
        per_axis_mm: d.map(f64::abs),
        magnitude_mm: norm(d),
    }
}

/// Sampling resolutions of [`overlap`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct OverlapOptions {
    /// Volume samples along each axis of the union bounding box (cell centres).
    pub samples_per_axis: usize,
    /// Each reference boundary triangle is split into `m^2` congruent sub-triangles (`m` per
    /// edge) and tested at their centroids.
    pub surface_subdivision: usize,
}

impl Default for OverlapOptions {
    fn default() -> Self {
        Self {
            samples_per_axis: DEFAULT_SAMPLES_PER_AXIS,
            surface_subdivision: DEFAULT_SURFACE_SUBDIVISION,
        }
    }
}

/// Overlap of a reference lesion `A` (e.g. the diagnostic one) and another lesion `B`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Overlap {
    /// Dice coefficient `2 |A∩B| / (|A| + |B|)` from the sample counts (0..1).
    pub dice: f64,
    /// Sampled `|A∩B|`, mm^3.
    pub intersection_volume_mm3: f64,
    /// Sampled `|A|`, mm^3 (compare with [`LesionGeometry::volume`] to gauge the sampling error).
    pub reference_volume_sampled_mm3: f64,
    /// Sampled `|B|`, mm^3.
    pub other_volume_sampled_mm3: f64,
    /// Area of the boundary of `A`, mm^2.
    pub reference_area_mm2: f64,
    /// Area of the boundary of `A` lying inside `B`, mm^2 (sampled).
    pub overlap_area_mm2: f64,
    /// `100 * overlap_area_mm2 / reference_area_mm2`, percent of the reference surface. (Seed
    /// 002 reports 165 mm^2 = 45 % for surfaces of 310 and 353 mm^2, but 165/310 = 53 % and
    /// 165/353 = 47 %, so its normalisation cannot be recovered; this one is stated exactly.)
    pub overlap_area_pct: f64,
    /// The resolutions used.
    pub options: OverlapOptions,
    /// Edge lengths of a sampling cell, mm.
    pub cell_mm: [f64; 3],
}

/// Volume and surface overlap of `reference` (A) and `other` (B).
///
/// **Volumes.** The union of the two bounding boxes is cut into `n^3` cells (`n =
/// samples_per_axis`) and each cell centre is tested against both tet meshes (inside a tet
/// within the barycentric tolerance [`INSIDE_TOL`], found through an R-tree of tet boxes);
/// counts times the cell volume give the sampled volumes, and `dice = 2 n_AB / (n_A + n_B)`.
/// Only cells that a boundary passes through can be misclassified, so each sampled volume is
/// off by at most the volume of those cells, about `sqrt(3) h S` (`h` the largest cell edge,
/// `S` the surface area). That bound is loose, as misclassifications on the two sides of a
/// surface partly cancel; flat faces normal to an axis are the worst case (a whole layer of
/// cells flips at once, up to `h / 2` times the face area). For unit cubes overlapping by
/// 0.3 to 0.7, with the grid over a union box of about 1.5 side lengths, the Dice error
/// observed was at most 0.013 at `n = 48`, 0.024 at `n = 24` and 0.005 at `n = 96`; curved
/// surfaces do better. Identical geometries give exactly 1. Cost `O(n^3 log n_tets)`: about
/// 0.2 s for two 3000-tet lesions at `n = 48` (release build).
///
/// **Surface.** The overlap area is the area of A's boundary inside B. Each boundary triangle
/// of A is split into `m^2` congruent sub-triangles (`m = surface_subdivision`; `m = 2`: the
/// centroid and the three points with barycentric coordinates `(2/3, 1/6, 1/6)`); each
/// sub-triangle counts with its area when its centroid is inside B. The error is at most the
/// area of the sub-triangles that B's boundary crosses, about `(l / m) L` (`l` the edge length
/// of A's triangles, `L` the length of the curve where the surfaces cross); it is 0 when B's
/// boundary runs along sub-triangle edges. `overlap_area_pct` is that area in percent of A's
/// boundary area. Parts of A's boundary lying exactly on B's boundary are classified by
/// rounding; avoid coplanar faces when a sharp answer matters.
///
/// Errors: a resolution of 0, a degenerate tet (from the R-tree index), or no sample inside
/// either lesion (grid too coarse).
pub fn overlap(
    reference: &LesionGeometry,
    other: &LesionGeometry,
    options: &OverlapOptions,
) -> Result<Overlap, LesionError> {
    let n = options.samples_per_axis;
    let m = options.surface_subdivision;
    if n == 0 || m == 0 {
        return Err(LesionError::NoSamples);
    }
    let a = HostIndex::new(&reference.nodes, &reference.tets)?;
    let b = HostIndex::new(&other.nodes, &other.tets)?;
    let inside = |index: &HostIndex, p| index.locate(p, INSIDE_TOL).is_some();
    let ((lo_a, hi_a), (lo_b, hi_b)) = (reference.bounds(), other.bounds());
    let lo: [f64; 3] = std::array::from_fn(|k| lo_a[k].min(lo_b[k]));
    let hi: [f64; 3] = std::array::from_fn(|k| hi_a[k].max(hi_b[k]));
    let h: [f64; 3] = std::array::from_fn(|k| (hi[k] - lo[k]) / n as f64);
    let at = |k: usize, i: usize| lo[k] + (i as f64 + 0.5) * h[k];
    let (mut n_a, mut n_b, mut n_ab) = (0usize, 0usize, 0usize);
    for kz in 0..n {
        for ky in 0..n {
            for kx in 0..n {
                let p = [at(0, kx), at(1, ky), at(2, kz)];
                let (in_a, in_b) = (inside(&a, p), inside(&b, p));
                n_a += usize::from(in_a);
                n_b += usize::from(in_b);
                n_ab += usize::from(in_a && in_b);
            }
        }
    }
    if n_a + n_b == 0 {
        return Err(LesionError::Unresolved(n));
    }
    let cell_volume = h[0] * h[1] * h[2];

    let mut reference_area = 0.0;
    let mut overlap_area = 0.0;
    let mf = m as f64;
    for t in reference.boundary_triangles() {
        let x = t.map(|i| reference.nodes[i]);
        let area = triangle_area(x);
        let (e1, e2) = (sub(x[1], x[0]), sub(x[2], x[0]));
        // Sub-triangle centroids in the lattice coordinates (u, v) = (i + d, j + d) / m:
        // d = 1/3 for the m(m+1)/2 upright ones, d = 2/3 for the m(m-1)/2 inverted ones.
        let hit = |i: usize, j: usize, d: f64| {
            let (u, v) = ((i as f64 + d) / mf, (j as f64 + d) / mf);
            usize::from(inside(
                &b,
                std::array::from_fn(|k| x[0][k] + u * e1[k] + v * e2[k]),
            ))
        };
        let mut hits = 0usize;
        for i in 0..m {
            for j in 0..m - i {
                hits += hit(i, j, 1.0 / 3.0);
                if i + j + 1 < m {
                    hits += hit(i, j, 2.0 / 3.0);
                }
            }
        }
        reference_area += area;
        overlap_area += area * hits as f64 / (mf * mf);
    }

    Ok(Overlap {
        dice: 2.0 * n_ab as f64 / (n_a + n_b) as f64,
        intersection_volume_mm3: n_ab as f64 * cell_volume,
        reference_volume_sampled_mm3: n_a as f64 * cell_volume,
        other_volume_sampled_mm3: n_b as f64 * cell_volume,
        reference_area_mm2: reference_area,
        overlap_area_mm2: overlap_area,
        overlap_area_pct: 100.0 * overlap_area / reference_area,
        options: *options,
        cell_mm: h,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use mammasim_fe::mesh::generate::{box_mesh, structured_block};

    /// Cube of side `a` with corner `origin`, `n` cells per side, 6 tets per cell.
    fn cube(origin: [f64; 3], a: f64, n: usize) -> LesionGeometry {
        let m = box_mesh(a, a, a, [n; 3]);
        let nodes = m
            .nodes
            .iter()
            .map(|x| std::array::from_fn(|k| x[k] + origin[k]));
        LesionGeometry::new(nodes.collect(), m.tets).unwrap()
    }

    fn assert_close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol, "{a} vs {b} (tol {tol})");
    }

    #[test]
    fn single_tet_has_four_outward_boundary_triangles() {
        // Negatively oriented input: `new` must reorient it.
        let nodes = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]];
        let g = LesionGeometry::new(nodes, vec![[0, 1, 2, 3]]).unwrap();
        assert_close(g.volume(), 1.0 / 6.0, 1e-15);
        let tris = g.boundary_triangles();
        assert_eq!(tris.len(), 4);
        for t in &tris {
            let fourth = (0..4).find(|n| !t.contains(n)).unwrap();
            let x = t.map(|i| g.nodes[i]);
            let normal = cross(sub(x[1], x[0]), sub(x[2], x[0]));
            assert!(
                dot(normal, sub(g.nodes[fourth], x[0])) < 0.0,
                "{t:?} not outward"
            );
        }
        // Three right triangles of area 1/2 and an equilateral one of side sqrt(2).
        assert_close(g.surface_area(), 1.5 + 3f64.sqrt() / 2.0, 1e-14);
    }

    #[test]
    fn cube_volume_centroid_area_and_surface_are_exact() {
        let g = cube([10.0, 20.0, 30.0], 2.0, 3);
        assert_close(g.volume(), 8.0, 1e-12);
        let c = g.centroid();
        (0..3).for_each(|k| assert_close(c[k], [11.0, 21.0, 31.0][k], 1e-12));
        assert_close(g.surface_area(), 24.0, 1e-12);
        let s = g.to_surface();
        assert_eq!(s.triangles.len(), 6 * 9 * 2);
        assert_eq!(s.vertices.len(), 4 * 4 * 4 - 2 * 2 * 2);
        // Divergence theorem on the outward surface: sum of x0 . (x1 x x2) / 6 = volume.
        let enclosed: f64 = (s.triangles.iter())
            .map(|t| t.map(|i| s.vertices[i]))
            .map(|x| dot(x[0], cross(x[1], x[2])) / 6.0)
            .sum();
        assert_close(enclosed, 8.0, 1e-9);
    }

    #[test]
    fn centroid_is_volume_weighted_not_node_mean() {
        // Unit cube with nodes graded towards x = 0: the node mean moves, the solid does not.
        let (nodes, tets) = structured_block(4, 2, 2, |u, v, w| [u * u, v, w]);
        let g = LesionGeometry::new(nodes, tets).unwrap();
        assert_close(g.volume(), 1.0, 1e-12);
        assert_close(g.centroid()[0], 0.5, 1e-12);
        let mean_x = g.nodes.iter().map(|x| x[0]).sum::<f64>() / g.nodes.len() as f64;
        assert_close(mean_x, 0.375, 1e-12); // mean of (i/4)^2, i = 0..4
    }

    #[test]
    fn region_extraction_renumbers_and_pulls_displacements() {
        // 2 x 1 x 1 box of unit cells: the cell at x > 1 is region 1, the lesion.
        let mut mesh = box_mesh(2.0, 1.0, 1.0, [2, 1, 1]);
        mesh.regions = vec!["breast".into(), "lesion".into()];
        let in_lesion = |t: &[usize; 4]| t.iter().all(|&n| mesh.nodes[n][0] >= 1.0);
        mesh.tet_region = mesh
            .tets
            .iter()
            .map(|t| usize::from(in_lesion(t)))
            .collect();
        let g = LesionGeometry::from_region_name(&mesh, "lesion").unwrap();
        assert_eq!((g.tets.len(), g.nodes.len()), (6, 8));
        assert!(g.global.windows(2).all(|w| w[0] < w[1]));
        for (i, &n) in g.global.iter().enumerate() {
            assert_eq!(g.nodes[i], mesh.nodes[n]);
        }
        assert_close(g.volume(), 1.0, 1e-12);
        assert_close(g.centroid()[0], 1.5, 1e-12);
        // Homogeneous stretch of the whole mesh, u = (x, 0, 0): the lesion [1,2] -> [2,4].
        let u: Vec<[f64; 3]> = mesh.nodes.iter().map(|x| [x[0], 0.0, 0.0]).collect();
        let r = lesion_report(&g, &g.deformed_by_mesh_field(&u).unwrap());
        assert_close(r.volume_after_mm3, 2.0, 1e-12);
        assert_close(r.centroid_after_mm[0], 3.0, 1e-12);
        assert_close(r.surface_area_after_mm2, 4.0 * 2.0 + 2.0 * 1.0, 1e-12);
        let no_region = LesionError::UnknownRegion("index 2".into());
        assert_eq!(LesionGeometry::from_region(&mesh, 2), Err(no_region));
        let short = LesionError::GlobalOutOfRange { global: 5, len: 5 };
        assert_eq!(g.deformed_by_mesh_field(&u[..5]), Err(short));
        let count = LesionError::DisplacementCount {
            n_nodes: 8,
            found: 12,
        };
        assert_eq!(g.deformed(&u), Err(count));
    }

    #[test]
    fn translated_cube_reports_the_translation() {
        let g = cube([0.0; 3], 10.0, 2);
        let t = [11.0, -1.3, 4.3];
        let r = lesion_report(&g, &g.deformed(&vec![t; g.nodes.len()]).unwrap());
        (0..3).for_each(|k| assert_close(r.displacement_mm[k], t[k], 1e-12));
        assert_close(r.displacement_magnitude_mm, norm(t), 1e-12);
        assert_close(r.volume_after_mm3, 1000.0, 1e-9);
        assert_close(r.surface_area_after_mm2, 600.0, 1e-9);
        assert!(serde_json::to_string(&r)
            .unwrap()
            .contains("displacement_magnitude_mm"));
    }

    #[test]
    fn centroid_error_of_the_seed_002_travel() {
        // papers.json lesion_compression_002: biopsy vs diagnostic centroid, travel 11.9 mm.
        let e = centroid_error([68.7, 218.0, 40.1], [79.7, 219.3, 44.5]);
        (0..3).for_each(|k| assert_close(e.per_axis_mm[k], [11.0, 1.3, 4.4][k], 1e-9));
        assert_close(e.magnitude_mm, (121.0f64 + 1.69 + 19.36).sqrt(), 1e-9);
        assert_close(e.magnitude_mm, 11.9, 0.05);
    }

    #[test]
    fn dice_of_cube_with_itself_and_half_shift() {
        let a = cube([0.0; 3], 4.0, 4);
        let same = overlap(&a, &a, &OverlapOptions::default()).unwrap();
        assert_eq!(same.dice, 1.0);
        assert_close(same.overlap_area_pct, 100.0, 1e-9);
        // Shift by half the width along x: |A∩B| = 32, Dice = 2 * 32 / 128 = 0.5. The faces
        // x = 2 and x = 4 fall on cell boundaries of the 48-sample grid over [0, 6], so the
        // count is exact here; with 37 samples they do not, and the sampling error shows.
        let b = cube([2.0, 0.0, 0.0], 4.0, 4);
        let half = overlap(&a, &b, &OverlapOptions::default()).unwrap();
        assert_close(half.dice, 0.5, 1e-12);
        assert_close(half.intersection_volume_mm3, 32.0, 1e-9);
        let off_grid = OverlapOptions {
            samples_per_axis: 37,
            ..Default::default()
        };
        assert_close(overlap(&a, &b, &off_grid).unwrap().dice, 0.5, 0.03);
    }

    #[test]
    fn overlap_of_cube_with_oblique_shift_matches_closed_form() {
        // A = [0,1]^3 (8 cells per side), B = A + (1/2, 1/4, 1/8): no face of A is coplanar
        // with a face of B. |A∩B| = (1/2)(3/4)(7/8) = 21/64, so Dice = 2 (21/64) / 2 = 21/64.
        // A's boundary inside B: x = 0, y = 0, z = 0 lie outside B; on x = 1 the part with
        // y > 1/4, z > 1/8 (3/4 * 7/8 = 21/32), on y = 1: x > 1/2, z > 1/8 (1/2 * 7/8 = 7/16),
        // on z = 1: x > 1/2, y > 1/4 (1/2 * 3/4 = 3/8); total 47/32 of 6, i.e. 24.479...%.
        // B's boundary lines on A run along the 1/8 grid, hence along triangle edges, so the
        // surface sampling is exact up to round-off; the volume sampling is not aligned.
        let a = cube([0.0; 3], 1.0, 8);
        let b = cube([0.5, 0.25, 0.125], 1.0, 8);
        let o = overlap(&a, &b, &OverlapOptions::default()).unwrap();
        assert_close(o.dice, 21.0 / 64.0, 0.03);
        assert_close(o.intersection_volume_mm3, 21.0 / 64.0, 0.03);
        assert_close(o.reference_volume_sampled_mm3, 1.0, 0.03);
        assert_close(o.reference_area_mm2, 6.0, 1e-12);
        assert_close(o.overlap_area_mm2, 47.0 / 32.0, 1e-12);
        assert_close(o.overlap_area_pct, 100.0 * 47.0 / 192.0, 1e-10);
        let m3 = OverlapOptions {
            surface_subdivision: 3,
            ..Default::default()
        };
        assert_close(
            overlap(&a, &b, &m3).unwrap().overlap_area_mm2,
            47.0 / 32.0,
            1e-12,
        );
        // Shift (0.3, 0.2, 0.1) cuts A's triangles (edge 1/4): the exact area inside is
        // 0.8 * 0.9 + 0.7 * 0.9 + 0.7 * 0.8 = 1.91.
        let (a4, c) = (cube([0.0; 3], 1.0, 4), cube([0.3, 0.2, 0.1], 1.0, 4));
        // Error bound ~ (l / m) L = (0.25 / m) 4.8; observed 0.043 at m = 2, 0.002 at m = 16.
        for (m, tol) in [(2, 0.05), (16, 0.005)] {
            let opt = OverlapOptions {
                samples_per_axis: 8,
                surface_subdivision: m,
            };
            assert_close(overlap(&a4, &c, &opt).unwrap().overlap_area_mm2, 1.91, tol);
        }
        // Disjoint lesions do not overlap; a zero resolution is refused.
        let far = cube([3.0, 0.0, 0.0], 1.0, 2);
        let none = overlap(&a, &far, &OverlapOptions::default()).unwrap();
        assert_eq!((none.dice, none.overlap_area_mm2), (0.0, 0.0));
        let zero = OverlapOptions {
            samples_per_axis: 0,
            ..Default::default()
        };
        assert_eq!(overlap(&a, &b, &zero), Err(LesionError::NoSamples));
    }
}
