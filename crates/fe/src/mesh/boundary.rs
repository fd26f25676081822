//! Boundary extraction: the faces owned by exactly one tet.
//!
//! For a positively oriented tet `[a, b, c, d]` (`det[b - a, c - a, d - a] > 0`) the four faces,
//! ordered so that the right-hand normal `(x1 - x0) x (x2 - x0)` points out of the tet, are
//!
//! | local face | opposite node | outward triple |
//! |-----------:|:-------------:|:--------------:|
//! | 0          | a             | (b, c, d)      |
//! | 1          | b             | (a, d, c)      |
//! | 2          | c             | (a, b, d)      |
//! | 3          | d             | (a, c, b)      |

use super::{cross, sub, Mesh};

/// Local node indices of the outward-oriented face opposite local node `i`, for `i = 0..4`.
pub(crate) const TET_FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// A face of the tet mesh that belongs to exactly one tet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BoundaryFace {
    /// Global node ids, ordered so that the right-hand normal points out of the body.
    pub nodes: [usize; 3],
    /// The tet owning the face.
    pub tet: usize,
    /// Local face index in that tet = local index of the opposite node (see module docs).
    pub local_face: usize,
}

/// All boundary faces of `mesh`, ordered by `(tet, local_face)`.
///
/// Every tet face gets an orientation-free key (its sorted node triple); after sorting the
/// `4 n_tets` keys, faces whose key occurs exactly once are boundary faces. Cost
/// O(n log n), deterministic. Faces shared by three or more tets (non-manifold) are treated as
/// interior. Orientation is outward provided the tets are positively oriented.
pub fn boundary_faces(mesh: &Mesh) -> Vec<BoundaryFace> {
    // (sorted key, 4 * tet + local_face)
    let mut faces: Vec<([usize; 3], usize)> = Vec::with_capacity(4 * mesh.tets.len());
    for (e, t) in mesh.tets.iter().enumerate() {
        for (lf, f) in TET_FACES.iter().enumerate() {
            let mut key = [t[f[0]], t[f[1]], t[f[2]]];
            key.sort_unstable();
            faces.push((key, 4 * e + lf));
        }
    }
    faces.sort_unstable();

    let mut out = Vec::new();
    let mut i = 0;
    while i < faces.len() {
        let mut j = i + 1;
        while j < faces.len() && faces[j].0 == faces[i].0 {
            j += 1;
        }
        if j == i + 1 {
            let code = faces[i].1;
            let (tet, local_face) = (code / 4, code % 4);
            let t = mesh.tets[tet];
            let f = TET_FACES[local_face];
            out.push(BoundaryFace {
                nodes: [t[f[0]], t[f[1]], t[f[2]]],
                tet,
                local_face,
            });
        }
        i = j;
    }
    out.sort_unstable_by_key(|b| (b.tet, b.local_face));
    out
}

impl Mesh {
    /// Sorted, deduplicated ids of the nodes lying on a boundary face.
    pub fn boundary_node_ids(&self) -> Vec<usize> {
        let mut ids: Vec<usize> = boundary_faces(self).iter().flat_map(|b| b.nodes).collect();
        ids.sort_unstable();
        ids.dedup();
        ids
    }

    /// Total area (mm^2) of the triangles `facets`: sum of `|(x1 - x0) x (x2 - x0)| / 2`.
    /// Triangles with out-of-range node ids contribute nothing ([`Mesh::validate`] reports them).
    pub fn surface_area(&self, facets: &[[usize; 3]]) -> f64 {
        facets
            .iter()
            .filter_map(|f| {
                let p = self.nodes.get(f[0])?;
                let q = self.nodes.get(f[1])?;
                let r = self.nodes.get(f[2])?;
                let n = cross(sub(*q, *p), sub(*r, *p));
                Some(0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt())
            })
            .sum()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::super::{dot, signed_volume};
    use super::*;

    /// Structured mesh of the unit cube [0,1]^3 with `n^3` sub-cubes, each split into 6 tets
    /// (Kuhn / Freudenthal split along the (0,0,0)-(1,1,1) diagonal). The tet for the axis
    /// permutation `p` walks 0 -> e_p0 -> e_p0 + e_p1 -> (1,1,1); its signed volume is
    /// `sign(p) h^3 / 6`, so odd permutations get their last two nodes swapped.
    /// Region 0 ("lower") holds the tets with centroid z < 0.5, region 1 ("upper") the rest.
    pub(crate) fn cube_mesh(n: usize) -> Mesh {
        let h = 1.0 / n as f64;
        let id = |i: usize, j: usize, k: usize| (k * (n + 1) + j) * (n + 1) + i;
        let mut nodes = Vec::with_capacity((n + 1).pow(3));
        for k in 0..=n {
            for j in 0..=n {
                for i in 0..=n {
                    nodes.push([i as f64 * h, j as f64 * h, k as f64 * h]);
                }
            }
        }
        // (permutation, is_even)
        const PERMS: [([usize; 3], bool); 6] = [
            ([0, 1, 2], true),
            ([1, 2, 0], true),
            ([2, 0, 1], true),
            ([0, 2, 1], false),
            ([2, 1, 0], false),
            ([1, 0, 2], false),
        ];
        let mut tets = Vec::with_capacity(6 * n * n * n);
        let mut tet_region = Vec::with_capacity(6 * n * n * n);
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    for (p, even) in PERMS {
                        let mut c = [i, j, k];
                        let mut t = [id(c[0], c[1], c[2]); 4];
                        for (step, &axis) in p.iter().enumerate() {
                            c[axis] += 1;
                            t[step + 1] = id(c[0], c[1], c[2]);
                        }
                        if !even {
                            t.swap(2, 3);
                        }
                        tets.push(t);
                        tet_region.push(usize::from(2 * k >= n));
                    }
                }
            }
        }
        Mesh {
            nodes,
            tets,
            regions: vec!["lower".into(), "upper".into()],
            tet_region,
            ..Default::default()
        }
    }

    #[test]
    fn cube_helper_is_positive_and_valid() {
        let m = cube_mesh(2);
        assert_eq!(m.n_tets(), 48);
        assert_eq!(m.n_nodes(), 27);
        for e in 0..m.n_tets() {
            assert!((m.tet_volume(e) - 1.0 / 48.0).abs() < 1e-15, "tet {e}");
        }
        assert!((m.volume() - 1.0).abs() < 1e-12);
        assert_eq!(m.validate(), Ok(vec![]));
    }

    #[test]
    fn face_table_is_outward_on_reference_tet() {
        let x = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        assert!(signed_volume(x[0], x[1], x[2], x[3]) > 0.0);
        for (i, f) in TET_FACES.iter().enumerate() {
            assert!(!f.contains(&i));
            let n = cross(sub(x[f[1]], x[f[0]]), sub(x[f[2]], x[f[0]]));
            // Outward: away from the opposite vertex.
            assert!(dot(n, sub(x[f[0]], x[i])) > 0.0, "face {i}");
        }
    }

    #[test]
    fn cube_boundary() {
        let m = cube_mesh(2);
        let faces = boundary_faces(&m);
        assert_eq!(faces.len(), 2 * 6 * 4);
        let centre = [0.5, 0.5, 0.5];
        for b in &faces {
            let [p, q, r] = b.nodes.map(|i| m.nodes[i]);
            let n = cross(sub(q, p), sub(r, p));
            let c = [
                (p[0] + q[0] + r[0]) / 3.0,
                (p[1] + q[1] + r[1]) / 3.0,
                (p[2] + q[2] + r[2]) / 3.0,
            ];
            assert!(dot(n, sub(c, centre)) > 0.0, "face {b:?} points inward");
            // The face lies on one cube side and its normal is along that side's axis.
            let axis = (0..3)
                .find(|&a| (c[a] - 0.0).abs() < 1e-12 || (c[a] - 1.0).abs() < 1e-12)
                .expect("boundary face not on a cube side");
            let along = n[axis].abs() / dot(n, n).sqrt();
            assert!((along - 1.0).abs() < 1e-12);
            // Consistent with the owning tet.
            let t = m.tets[b.tet];
            let f = TET_FACES[b.local_face];
            assert_eq!(b.nodes, [t[f[0]], t[f[1]], t[f[2]]]);
        }
        // Deterministic order.
        assert!(faces
            .windows(2)
            .all(|w| (w[0].tet, w[0].local_face) < (w[1].tet, w[1].local_face)));

        let skin: Vec<[usize; 3]> = faces.iter().map(|b| b.nodes).collect();
        assert!((m.surface_area(&skin) - 6.0).abs() < 1e-12);
        // All nodes but the centre one (1,1,1) -> id 13.
        let ids = m.boundary_node_ids();
        assert_eq!(ids.len(), 26);
        assert!(!ids.contains(&13));
    }

    #[test]
    fn single_tet_boundary() {
        let m = Mesh {
            nodes: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
            ],
            tets: vec![[0, 1, 2, 3]],
            regions: vec!["t".into()],
            tet_region: vec![0],
            ..Default::default()
        };
        let faces = boundary_faces(&m);
        let nodes: Vec<_> = faces.iter().map(|b| b.nodes).collect();
        assert_eq!(nodes, vec![[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]]);
        let skin: Vec<[usize; 3]> = nodes;
        assert!((m.surface_area(&skin) - (1.5 + 0.5 * 3f64.sqrt())).abs() < 1e-12);
        assert_eq!(m.surface_area(&[[0, 1, 99]]), 0.0);
    }

    #[test]
    fn empty_mesh_has_no_boundary() {
        assert!(boundary_faces(&Mesh::default()).is_empty());
        assert!(Mesh::default().boundary_node_ids().is_empty());
    }
}
