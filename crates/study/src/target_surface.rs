//! Closest-point boundary condition onto a target compressed surface (seed 002, Fig. 8).
//!
//! A breast mesh is compressed until its surface matches a *target surface* (an STL or
//! surface mesh registered to the same frame). Every breast surface node `X` is given the
//! prescribed displacement `u = y(X) - X`, `y(X)` being the closest point of the target
//! surface to `X`; the static solver applies it incrementally as `curve(t) u` for the
//! pseudo-time `t` in `[0, 1]` (that scaling is the solver's, see [`to_constraints`]).
//! After the solve, [`surface_distance`] measures how far the deformed surface nodes are from
//! the target (acceptance: RMS below [`ACCEPT_RMS_MM`]).
//!
//! [`TargetSurface`] keeps the non-degenerate triangles in an R-tree ([`rstar`]) over their
//! axis-aligned bounding boxes; [`TargetSurface::closest_point`] walks it in order of box
//! distance (a lower bound of the triangle distance) and refines with the exact
//! point-triangle distance until the next box is farther than the best triangle.
//!
//! The paper's variant that leaves the chest-wall nodes free of the closest-point BC needs
//! nothing special here: the caller passes only the surface nodes that are not on the chest
//! wall as `surface_nodes` (and fixes the chest wall with its own constraint).

use mammasim_fe::spatial::ItemBox as TriBox;
use rstar::RTree;
use serde::Serialize;

use mammasim_fe::load_curve::LoadCurve;
use mammasim_fe::surface::Surface;
use mammasim_fe::Constraint;

/// Acceptance of the fit of the deformed surface to the target: RMS distance below this, mm.
pub const ACCEPT_RMS_MM: f64 = 0.5;

/// A triangle is degenerate (skipped) when twice its area is at most this times the square
/// of its longest edge (zero area up to rounding).
const DEGENERATE_REL: f64 = 1e-12;

/// Why a target surface cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TargetSurfaceError {
    #[error("the target surface has no triangles")]
    Empty,
    #[error("target surface vertex {vertex} has a non-finite coordinate")]
    NonFiniteVertex { vertex: usize },
    #[error("target triangle {triangle} references vertex {vertex}, but there are {n_vertices}")]
    TriangleOutOfRange {
        triangle: usize,
        vertex: usize,
        n_vertices: usize,
    },
    #[error("all {count} target triangles are degenerate (zero area)")]
    AllDegenerate { count: usize },
}

/// The closest point of the target surface to a query point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct ClosestPoint {
    /// The closest point, mm.
    pub point: [f64; 3],
    /// Euclidean distance from the query point to `point`, mm.
    pub distance_mm: f64,
    /// Index of the triangle holding `point`, in the input [`Surface::triangles`].
    pub triangle: usize,
}

/// The prescribed displacement of one surface node: from it to its closest target point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct NodeTarget {
    pub node: usize,
    pub displacement_mm: [f64; 3],
    /// Length of `displacement_mm`, mm.
    pub distance_mm: f64,
}

/// Distance statistics of surface nodes to the target surface, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct SurfaceFit {
    pub rms_mm: f64,
    pub max_mm: f64,
    /// The node at `max_mm` (the first such); `None` when there are no nodes.
    pub max_node: Option<usize>,
    pub mean_mm: f64,
    /// Number of nodes measured.
    pub n: usize,
}

impl SurfaceFit {
    /// True when at least one node was measured and the RMS is below [`ACCEPT_RMS_MM`].
    pub fn is_accepted(&self) -> bool {
        self.n > 0 && self.rms_mm < ACCEPT_RMS_MM
    }
}

/// A target surface indexed for closest-point queries.
#[derive(Debug, Clone)]
pub struct TargetSurface {
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[usize; 3]>,
    tree: RTree<TriBox>,
    n_degenerate: usize,
}

impl TargetSurface {
    /// Validates the surface and indexes its triangles: `O(n log n)`.
    ///
    /// Errors, checked in this order: no triangles, a vertex index out of range (first
    /// triangle), a non-finite vertex coordinate (first vertex), every triangle degenerate.
    /// Degenerate (zero-area) triangles are skipped and counted ([`Self::n_degenerate`]).
    pub fn new(surface: &Surface) -> Result<Self, TargetSurfaceError> {
        if surface.triangles.is_empty() {
            return Err(TargetSurfaceError::Empty);
        }
        let n_vertices = surface.vertices.len();
        for (triangle, t) in surface.triangles.iter().enumerate() {
            if let Some(&vertex) = t.iter().find(|&&v| v >= n_vertices) {
                return Err(TargetSurfaceError::TriangleOutOfRange {
                    triangle,
                    vertex,
                    n_vertices,
                });
            }
        }
        if let Some(vertex) = surface
            .vertices
            .iter()
            .position(|x| !x.iter().all(|c| c.is_finite()))
        {
            return Err(TargetSurfaceError::NonFiniteVertex { vertex });
        }
        let mut boxes = Vec::with_capacity(surface.triangles.len());
        for (tri, t) in surface.triangles.iter().enumerate() {
            let [a, b, c] = t.map(|v| surface.vertices[v]);
            let longest = norm2(sub(b, a)).max(norm2(sub(c, b))).max(norm2(sub(a, c)));
            if norm2(cross(sub(b, a), sub(c, a))).sqrt() <= DEGENERATE_REL * longest {
                continue;
            }
            boxes.push(TriBox::around(tri, &[a, b, c], 0.0));
        }
        let n_degenerate = surface.triangles.len() - boxes.len();
        if boxes.is_empty() {
            return Err(TargetSurfaceError::AllDegenerate {
                count: n_degenerate,
            });
        }
        Ok(Self {
            vertices: surface.vertices.clone(),
            triangles: surface.triangles.clone(),
            tree: RTree::bulk_load(boxes),
            n_degenerate,
        })
    }

    /// Number of degenerate triangles skipped.
    pub fn n_degenerate(&self) -> usize {
        self.n_degenerate
    }

    /// Number of triangles indexed (the non-degenerate ones).
    pub fn n_indexed(&self) -> usize {
        self.tree.size()
    }

    /// The closest point of the surface to `p`; the lowest triangle index among equally
    /// near triangles. Expected `O(log n)` for a surface of well-shaped triangles.
    ///
    /// `p` should be finite: for a non-finite `p` the point and distance are NaN and the
    /// triangle is the lowest indexed one.
    /// The (area-weighted, not normalized) normal of triangle `t` by its node order.
    pub fn triangle_normal(&self, t: usize) -> [f64; 3] {
        let Some(tri) = self.triangles.get(t) else {
            return [0.0; 3];
        };
        let [a, b, c] = tri.map(|v| self.vertices[v]);
        let (e1, e2) = (
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
        );
        [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ]
    }

    pub fn closest_point(&self, p: [f64; 3]) -> ClosestPoint {
        if !p.iter().all(|c| c.is_finite()) {
            let triangle = self.tree.iter().map(|b| b.item).min().unwrap_or(0);
            return ClosestPoint {
                point: [f64::NAN; 3],
                distance_mm: f64::NAN,
                triangle,
            };
        }
        let mut best: Option<(usize, f64, [f64; 3])> = None;
        for (cand, box_d2) in self.tree.nearest_neighbor_iter_with_distance_2(p) {
            if best.is_some_and(|(_, d2, _)| box_d2 > d2) {
                break;
            }
            let q = self.closest_on(cand.item, p);
            let d2 = norm2(sub(p, q));
            let better = match best {
                None => true,
                Some((t, b, _)) => d2 < b || (d2 == b && cand.item < t),
            };
            if better {
                best = Some((cand.item, d2, q));
            }
        }
        // The tree holds at least one triangle (checked in `new`).
        let (triangle, d2, point) = best.expect("non-empty R-tree");
        ClosestPoint {
            point,
            distance_mm: d2.sqrt(),
            triangle,
        }
    }

    /// Brute force over all indexed triangles (reference for the tests).
    #[cfg(test)]
    fn closest_point_brute(&self, p: [f64; 3]) -> ClosestPoint {
        let mut best: Option<(usize, f64, [f64; 3])> = None;
        for b in self.tree.iter() {
            let q = self.closest_on(b.item, p);
            let d2 = norm2(sub(p, q));
            if best.is_none_or(|(t, bd, _)| d2 < bd || (d2 == bd && b.item < t)) {
                best = Some((b.item, d2, q));
            }
        }
        let (triangle, d2, point) = best.unwrap();
        ClosestPoint {
            point,
            distance_mm: d2.sqrt(),
            triangle,
        }
    }

    fn closest_on(&self, tri: usize, p: [f64; 3]) -> [f64; 3] {
        let [a, b, c] = self.triangles[tri].map(|v| self.vertices[v]);
        closest_point_triangle(p, a, b, c).0
    }
}

/// The Voronoi region of a triangle `abc` in which a query point falls (which feature holds
/// its closest point): a vertex (0 = a, 1 = b, 2 = c), an edge (01 = ab, 02 = ac, 12 = bc),
/// or the face interior.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Region {
    Vertex(u8),
    Edge(u8, u8),
    Face,
}

/// The closest point of the closed triangle `abc` to `p`, and its region.
///
/// Ericson, *Real-Time Collision Detection* (2005), §5.1.5 "Closest point on triangle to
/// point", `ClosestPtPointTriangle`: the vertex regions are tested first, then the edge
/// regions with the signed areas `va, vb, vc` (barycentric numerators), and a point in none
/// of them projects into the face with barycentric coordinates `(va, vb, vc) / (va+vb+vc)`.
/// Only dot products are needed; a degenerate triangle never reaches the face division.
fn closest_point_triangle(
    p: [f64; 3],
    a: [f64; 3],
    b: [f64; 3],
    c: [f64; 3],
) -> ([f64; 3], Region) {
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Region::Vertex(0));
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Region::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (axpy(a, v, ab), Region::Edge(0, 1));
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Region::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (axpy(a, w, ac), Region::Edge(0, 2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (axpy(b, w, sub(c, b)), Region::Edge(1, 2));
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (axpy(axpy(a, v, ab), w, ac), Region::Face)
}

/// The closest-point displacement of each node in `surface_nodes` (in that order): the
/// vector from `nodes[i]` to its closest point on `target`.
///
/// Pass only the nodes that should get the BC (e.g. the surface nodes not on the chest wall
/// for the paper's variant). Panics if an index in `surface_nodes` is out of range of `nodes`.
pub fn closest_point_displacements(
    nodes: &[[f64; 3]],
    surface_nodes: &[usize],
    target: &TargetSurface,
) -> Vec<NodeTarget> {
    surface_nodes
        .iter()
        .map(|&node| {
            let x = nodes[node];
            let cp = target.closest_point(x);
            NodeTarget {
                node,
                displacement_mm: sub(cp.point, x),
                distance_mm: cp.distance_mm,
            }
        })
        .collect()
}

/// The distance (mm) of the deformed position of each of `surface_nodes` to `target`, in their
/// order. Panics if an index is out of range of `nodes_deformed`.
pub fn distances_to(
    nodes_deformed: &[[f64; 3]],
    surface_nodes: &[usize],
    target: &TargetSurface,
) -> Vec<f64> {
    surface_nodes
        .iter()
        .map(|&node| target.closest_point(nodes_deformed[node]).distance_mm)
        .collect()
}

/// Distance statistics of the deformed positions of `surface_nodes` to `target` (after the
/// solve: does the deformed surface reproduce the target?). All zeros and `max_node: None`
/// for no nodes; a non-finite position gives NaN statistics. Panics if an index in
/// `surface_nodes` is out of range of `nodes_deformed`.
pub fn surface_distance(
    nodes_deformed: &[[f64; 3]],
    surface_nodes: &[usize],
    target: &TargetSurface,
) -> SurfaceFit {
    let mut fit = SurfaceFit {
        rms_mm: 0.0,
        max_mm: 0.0,
        max_node: None,
        mean_mm: 0.0,
        n: surface_nodes.len(),
    };
    if surface_nodes.is_empty() {
        return fit;
    }
    let (mut sum, mut sum2) = (0.0, 0.0);
    for (&node, d) in surface_nodes
        .iter()
        .zip(distances_to(nodes_deformed, surface_nodes, target))
    {
        sum += d;
        sum2 += d * d;
        // The first NaN distance is kept as the maximum, so that it shows in `max_mm`.
        let larger = d > fit.max_mm || d.is_nan();
        if fit.max_node.is_none() || (larger && !fit.max_mm.is_nan()) {
            fit.max_mm = d;
            fit.max_node = Some(node);
        }
    }
    let n = surface_nodes.len() as f64;
    fit.mean_mm = sum / n;
    fit.rms_mm = (sum2 / n).sqrt();
    fit
}

/// One constraint per target, named `target_<node>`, prescribing all three components to
/// its displacement; the solver applies `curve(t) * displacement_mm` (the ramp
/// [`LoadCurve::default`] gives the incremental application `t u`).
pub fn to_constraints(targets: &[NodeTarget], curve: LoadCurve) -> Vec<Constraint> {
    targets
        .iter()
        .map(|t| Constraint {
            name: format!("target_{}", t.node),
            nodes: vec![t.node],
            components: [true; 3],
            displacement_mm: t.displacement_mm,
            curve: curve.clone(),
        })
        .collect()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm2(a: [f64; 3]) -> f64 {
    dot(a, a)
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `o + t d`.
fn axpy(o: [f64; 3], t: f64, d: [f64; 3]) -> [f64; 3] {
    [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    /// Deterministic uniform numbers in [0, 1) (Knuth's MMIX LCG, top 53 bits).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next()
        }
    }

    fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        norm2(sub(a, b)).sqrt() <= tol
    }

    fn unit(x: [f64; 3]) -> [f64; 3] {
        axpy([0.0; 3], 1.0 / norm2(x).sqrt(), x)
    }

    /// Icosahedron subdivided `levels` times, vertices projected onto the unit sphere.
    fn icosphere(levels: usize) -> Surface {
        // The 12 cyclic permutations of (0, +-1, +-t); the faces are the 20 triples at mutual
        // distance 2 (the edge length).
        let t = (1.0 + 5f64.sqrt()) / 2.0;
        let mut v = Vec::new();
        for k in 0..3 {
            for (s1, s2) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                let mut x = [0.0; 3];
                (x[(k + 1) % 3], x[(k + 2) % 3]) = (s1, s2 * t);
                v.push(x);
            }
        }
        let edge = |i: usize, j: usize| (norm2(sub(v[i], v[j])) - 4.0).abs() < 1e-9;
        let mut f = Vec::new();
        for i in 0..12 {
            for j in i + 1..12 {
                for k in j + 1..12 {
                    if edge(i, j) && edge(j, k) && edge(i, k) {
                        f.push([i, j, k]);
                    }
                }
            }
        }
        assert_eq!(f.len(), 20);
        let mut v: Vec<[f64; 3]> = v.into_iter().map(unit).collect();
        for _ in 0..levels {
            let mut mid: HashMap<(usize, usize), usize> = HashMap::new();
            let mut m = |i: usize, j: usize, v: &mut Vec<[f64; 3]>| {
                *mid.entry((i.min(j), i.max(j))).or_insert_with(|| {
                    v.push(unit(axpy(v[i], 1.0, v[j])));
                    v.len() - 1
                })
            };
            let mut g = Vec::with_capacity(4 * f.len());
            for [a, b, c] in f {
                let (ab, bc, ca) = (m(a, b, &mut v), m(b, c, &mut v), m(c, a, &mut v));
                g.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
            }
            f = g;
        }
        Surface {
            vertices: v,
            triangles: f,
        }
    }

    /// The surface of the box `[lo, hi]^3`: 8 corners, 12 triangles.
    fn box_surface(lo: f64, hi: f64) -> Surface {
        let vertices = (0..8)
            .map(|i| [i & 1, (i >> 1) & 1, (i >> 2) & 1].map(|b| if b == 1 { hi } else { lo }))
            .collect();
        let quads = [
            [0, 2, 6, 4],
            [1, 5, 7, 3],
            [0, 4, 5, 1],
            [2, 3, 7, 6],
            [0, 1, 3, 2],
            [4, 6, 7, 5],
        ];
        let triangles = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        Surface {
            vertices,
            triangles,
        }
    }

    #[test]
    fn point_triangle_voronoi_regions() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]);
        // (query, closest point, distance, region), worked out by hand.
        let cases = [
            ([-1.0, -1.0, 1.0], a, 3f64.sqrt(), Region::Vertex(0)),
            ([3.0, -1.0, 0.0], b, 2f64.sqrt(), Region::Vertex(1)),
            ([-1.0, 3.0, 2.0], c, 6f64.sqrt(), Region::Vertex(2)),
            (
                [1.0, -2.0, 1.0],
                [1.0, 0.0, 0.0],
                5f64.sqrt(),
                Region::Edge(0, 1),
            ),
            ([-3.0, 1.0, 0.0], [0.0, 1.0, 0.0], 3.0, Region::Edge(0, 2)),
            (
                [2.0, 2.0, 1.0],
                [1.0, 1.0, 0.0],
                3f64.sqrt(),
                Region::Edge(1, 2),
            ),
            ([0.5, 0.5, -3.0], [0.5, 0.5, 0.0], 3.0, Region::Face),
            ([0.5, 1.0, 0.0], [0.5, 1.0, 0.0], 0.0, Region::Face),
            ([2.0, 0.0, 0.0], b, 0.0, Region::Vertex(1)),
        ];
        for (p, q, d, region) in cases {
            let (got, r) = closest_point_triangle(p, a, b, c);
            assert_eq!(r, region, "{p:?}");
            assert!(close(got, q, 1e-14), "{p:?}: {got:?} vs {q:?}");
            assert!((norm2(sub(p, got)).sqrt() - d).abs() < 1e-14);
        }
    }

    /// Every vertex lies on the unit sphere, so the polyhedron lies in the unit ball and the
    /// distance from `|p| = 2` is at least 1. The ray from the origin to `p` leaves the
    /// (closed, star-shaped) polyhedron through a face whose plane is at least `r_min` from
    /// the origin, so the distance is at most `2 - r_min`: the chord error is `1 - r_min`.
    #[test]
    fn unit_sphere_from_radius_two() {
        let s = icosphere(3);
        assert_eq!((s.vertices.len(), s.triangles.len()), (642, 1280));
        let r_min = s
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| s.vertices[v]);
                let n = cross(sub(b, a), sub(c, a));
                dot(n, a).abs() / norm2(n).sqrt()
            })
            .fold(f64::INFINITY, f64::min);
        let chord = 1.0 - r_min;
        assert!(chord > 0.0 && chord < 0.01, "chord error {chord}");
        let target = TargetSurface::new(&s).unwrap();
        assert_eq!(target.n_degenerate(), 0);
        let mut rng = Lcg(7);
        for _ in 0..200 {
            let d = [
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            ];
            let p = axpy([0.0; 3], 2.0, unit(d));
            let cp = target.closest_point(p);
            assert!(cp.distance_mm >= 1.0 - 1e-12, "{}", cp.distance_mm);
            assert!(cp.distance_mm <= 1.0 + chord + 1e-12, "{}", cp.distance_mm);
            assert!((norm2(sub(p, cp.point)).sqrt() - cp.distance_mm).abs() < 1e-12);
        }
    }

    #[test]
    fn rtree_search_matches_brute_force() {
        let mut rng = Lcg(42);
        let mut s = Surface::default();
        for i in 0..300 {
            let o = [
                rng.range(0.0, 10.0),
                rng.range(0.0, 10.0),
                rng.range(0.0, 10.0),
            ];
            s.vertices.push(o);
            for _ in 0..2 {
                let e = [
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                ];
                s.vertices.push(axpy(o, 1.0, e));
            }
            s.triangles.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        // Two degenerate triangles: a repeated vertex and three collinear vertices.
        s.vertices
            .extend([[5.0, 5.0, 5.0], [6.0, 6.0, 6.0], [7.0, 7.0, 7.0]]);
        s.triangles.extend([[900, 900, 901], [900, 901, 902]]);
        let target = TargetSurface::new(&s).unwrap();
        assert_eq!((target.n_degenerate(), target.n_indexed()), (2, 300));
        for _ in 0..500 {
            let p = [
                rng.range(-3.0, 13.0),
                rng.range(-3.0, 13.0),
                rng.range(-3.0, 13.0),
            ];
            assert_eq!(
                target.closest_point(p),
                target.closest_point_brute(p),
                "{p:?}"
            );
        }
    }

    #[test]
    fn own_vertices_are_at_zero_distance() {
        let s = icosphere(2);
        let target = TargetSurface::new(&s).unwrap();
        let all: Vec<usize> = (0..s.vertices.len()).collect();
        let fit = surface_distance(&s.vertices, &all, &target);
        assert_eq!(fit.n, s.vertices.len());
        assert!(fit.max_mm < 1e-12 && fit.rms_mm < 1e-12 && fit.mean_mm < 1e-12);
        assert!(fit.is_accepted());
        let none = surface_distance(&s.vertices, &[], &target);
        assert_eq!((none.n, none.max_node, none.rms_mm), (0, None, 0.0));
        assert!(!none.is_accepted());
    }

    /// The 26 boundary nodes of a 3x3x3 grid on `[0, 2]^3` (node 13, the centre, is interior)
    /// go onto the box `[0.5, 1.5]^3`, whose closest point to an outside `x` is `x` clamped.
    #[test]
    fn box_surface_onto_smaller_box() {
        let nodes: Vec<[f64; 3]> = (0..27)
            .map(|i| [i % 3, (i / 3) % 3, i / 9].map(|k| k as f64))
            .collect();
        let surface: Vec<usize> = (0..27).filter(|&i| i != 13).collect();
        let target = TargetSurface::new(&box_surface(0.5, 1.5)).unwrap();
        let targets = closest_point_displacements(&nodes, &surface, &target);
        assert_eq!(targets.len(), 26);
        for t in &targets {
            let x = nodes[t.node];
            let u = sub(x.map(|c| c.clamp(0.5, 1.5)), x);
            assert!(close(t.displacement_mm, u, 1e-14), "node {}", t.node);
            assert!((t.distance_mm - norm2(u).sqrt()).abs() < 1e-14);
        }
        assert!(close(targets[0].displacement_mm, [0.5; 3], 1e-14));
        assert!(close(targets[4].displacement_mm, [0.0, 0.0, 0.5], 1e-14)); // (1, 1, 0)
                                                                            // Before: 6 face centres at 0.5, 12 edge midpoints at sqrt(0.5), 8 corners at sqrt(0.75).
        let before = surface_distance(&nodes, &surface, &target);
        let mean = (6.0 * 0.5 + 12.0 * 0.5f64.sqrt() + 8.0 * 0.75f64.sqrt()) / 26.0;
        assert!((before.mean_mm - mean).abs() < 1e-14);
        assert!(
            (before.rms_mm - ((6.0 * 0.25 + 12.0 * 0.5 + 8.0 * 0.75) / 26.0f64).sqrt()).abs()
                < 1e-14
        );
        assert_eq!(before.max_node, Some(0));
        assert!((before.max_mm - 0.75f64.sqrt()).abs() < 1e-14);
        let mut moved = nodes.clone();
        for t in &targets {
            moved[t.node] = axpy(moved[t.node], 1.0, t.displacement_mm);
        }
        let after = surface_distance(&moved, &surface, &target);
        assert!(after.rms_mm < 1e-14 && after.max_mm < 1e-14, "{after:?}");
        let cs = to_constraints(&targets, LoadCurve::default());
        assert_eq!(cs.len(), 26);
        assert_eq!(cs[4].name, "target_4");
        assert_eq!(
            (cs[4].nodes.clone(), cs[4].components),
            (vec![4], [true; 3])
        );
        assert_eq!(cs[4].displacement_mm, targets[4].displacement_mm);
        assert_eq!(cs[4].curve, LoadCurve::ramp());
    }

    #[test]
    fn invalid_surfaces_are_rejected() {
        let err = |s: &Surface| TargetSurface::new(s).unwrap_err();
        assert_eq!(err(&Surface::default()), TargetSurfaceError::Empty);
        let mut s = box_surface(0.0, 1.0);
        s.triangles[3] = [0, 1, 8];
        assert_eq!(
            err(&s),
            TargetSurfaceError::TriangleOutOfRange {
                triangle: 3,
                vertex: 8,
                n_vertices: 8
            }
        );
        let mut s = box_surface(0.0, 1.0);
        s.vertices[5][1] = f64::NAN;
        assert_eq!(err(&s), TargetSurfaceError::NonFiniteVertex { vertex: 5 });
        let s = Surface {
            vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
            triangles: vec![[0, 1, 2], [0, 0, 1]],
        };
        assert_eq!(err(&s), TargetSurfaceError::AllDegenerate { count: 2 });
        let t = TargetSurface::new(&box_surface(0.0, 1.0)).unwrap();
        assert!(t.closest_point([f64::NAN, 0.0, 0.0]).distance_mm.is_nan());
    }
}
