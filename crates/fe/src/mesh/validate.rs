//! Mesh validation, orientation repair and named-set lookup.
//!
//! [`Mesh::validate`] checks, in this order, stopping at the first failing class:
//!
//! 1. non-emptiness and `tet_region.len() == tets.len()`,
//! 2. node indices of every tet `< n_nodes`,
//! 3. finiteness of every node coordinate,
//! 4. tet volumes `V = det[x1 - x0, x2 - x0, x3 - x0] / 6`: degenerate when
//!    `|V| <= 1e-12 * l_mean^3` (`l_mean` the mean of the 6 edge lengths), inverted when `V < 0`,
//! 5. region indices `< regions.len()` and every region owning at least one tet,
//! 6. no two nodes of one region at the same place (within `1e-9` of the mean edge): a
//!    crack left by the mesher (nodes of different regions may coincide: bodies in contact),
//! 7. node-set ids `< n_nodes`, facet-set node ids `< n_nodes`, and every facet-set triangle
//!    being a boundary face of the tet mesh (a face owned by exactly one tet), in either
//!    orientation.
//!
//! Errors name at most 10 offenders plus the total count.

use super::{boundary_faces, signed_volume, sub, Mesh};

/// Maximum number of offending ids stored in a [`MeshError`] / [`MeshWarning`].
pub(crate) const MAX_REPORTED: usize = 10;

/// Two nodes of one region closer than this times the mean edge length are one node meshed
/// twice.
pub(crate) const COINCIDENT_REL: f64 = 1e-9;

/// Relative degeneracy threshold: a tet is degenerate when `|V| <= DEGENERATE_REL * l_mean^3`.
pub(crate) const DEGENERATE_REL: f64 = 1e-12;

/// `"s"` unless `n == 1`, for messages.
fn s(n: &usize) -> &'static str {
    if *n == 1 {
        ""
    } else {
        "s"
    }
}

/// A structural defect that makes the mesh unusable for simulation.
///
/// Variants listing ids hold at most 10 of them (the first in index order);
/// `count` is the total number of offenders.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum MeshError {
    #[error("mesh is empty (it needs at least one node and one tet)")]
    Empty,
    #[error(
        "{count} tet{} reference node ids out of range (mesh has {n_nodes} nodes), first: {tets:?}",
        s(.count)
    )]
    NodeIndexOutOfRange {
        tets: Vec<usize>,
        count: usize,
        n_nodes: usize,
    },
    #[error(
        "{count} node{} with non-finite coordinates, first: {nodes:?}",
        s(.count)
    )]
    NonFiniteCoordinate { nodes: Vec<usize>, count: usize },
    #[error(
        "{count} degenerate tet{} (|volume| <= 1e-12 * mean edge length^3), first: {tets:?}",
        s(.count)
    )]
    DegenerateTet { tets: Vec<usize>, count: usize },
    #[error("{count} inverted tet{} (negative volume), first: {tets:?}", s(.count))]
    InvertedTet { tets: Vec<usize>, count: usize },
    #[error(
        "{count} tet{} with a region index out of range, first: {tets:?}",
        s(.count)
    )]
    RegionIndexOutOfRange { tets: Vec<usize>, count: usize },
    #[error("tet_region has {found} entries but the mesh has {expected} tets")]
    TetRegionLength { expected: usize, found: usize },
    #[error("region '{region}' has no tets")]
    EmptyRegion { region: String },
    #[error("node set '{set}' references node ids out of range: {nodes:?}")]
    NodeSetOutOfRange { set: String, nodes: Vec<usize> },
    #[error("facet set '{set}' has facets with node ids out of range, facet indices: {facets:?}")]
    FacetSetOutOfRange { set: String, facets: Vec<usize> },
    #[error(
        "{count} facet{} of facet set '{set}' {} not boundary faces of the tet mesh, first facet indices: {facets:?}",
        s(.count),
        if *.count == 1 { "is" } else { "are" }
    )]
    FacetNotOnBoundary {
        set: String,
        facets: Vec<usize>,
        count: usize,
    },
    #[error(
        "{count} pair{} of coincident nodes in region '{region}' (first: {nodes:?}): the \
         body would be cut there; merge them",
        s(.count)
    )]
    CoincidentNodes {
        region: String,
        /// Pairs of coincident nodes (at most 10).
        nodes: Vec<[usize; 2]>,
        count: usize,
    },
    #[error("unknown node set '{name}'")]
    UnknownNodeSet { name: String },
    #[error("unknown facet set '{name}'")]
    UnknownFacetSet { name: String },
}

/// A suspicious but non-fatal property of a mesh.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshWarning {
    /// Nodes not referenced by any tet (at most 10 ids, `count` in total).
    UnusedNodes { nodes: Vec<usize>, count: usize },
}

impl std::fmt::Display for MeshWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MeshWarning::UnusedNodes { nodes, count } => write!(
                f,
                "{count} node{} not used by any tet, first: {nodes:?}",
                s(count)
            ),
        }
    }
}

/// Collects the first [`MAX_REPORTED`] offending ids and the total count.
#[derive(Debug, Default)]
struct Offenders {
    ids: Vec<usize>,
    count: usize,
}

impl Offenders {
    fn push(&mut self, id: usize) {
        if self.ids.len() < MAX_REPORTED {
            self.ids.push(id);
        }
        self.count += 1;
    }

    fn any(&self) -> bool {
        self.count > 0
    }
}

/// Euclidean length of a 3-vector.
fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Node triple sorted ascending: orientation-free key of a triangle.
pub(crate) fn face_key(f: [usize; 3]) -> [usize; 3] {
    let mut k = f;
    k.sort_unstable();
    k
}

/// True when `f` is a cyclic rotation of `g` (same vertex set and same orientation).
pub(crate) fn same_orientation(f: [usize; 3], g: [usize; 3]) -> bool {
    f == g || f == [g[1], g[2], g[0]] || f == [g[2], g[0], g[1]]
}

impl Mesh {
    /// Checks the mesh invariants (see the module docs for the order of checks) and returns
    /// the non-fatal warnings on success.
    pub fn validate(&self) -> Result<Vec<MeshWarning>, MeshError> {
        let n_nodes = self.nodes.len();
        let n_tets = self.tets.len();

        // 1. Lengths.
        if n_nodes == 0 || n_tets == 0 {
            return Err(MeshError::Empty);
        }
        if self.tet_region.len() != n_tets {
            return Err(MeshError::TetRegionLength {
                expected: n_tets,
                found: self.tet_region.len(),
            });
        }

        // 2. Node index ranges.
        let mut bad = Offenders::default();
        for (e, t) in self.tets.iter().enumerate() {
            if t.iter().any(|&n| n >= n_nodes) {
                bad.push(e);
            }
        }
        if bad.any() {
            return Err(MeshError::NodeIndexOutOfRange {
                tets: bad.ids,
                count: bad.count,
                n_nodes,
            });
        }

        // 3. Finite coordinates.
        let mut bad = Offenders::default();
        for (i, x) in self.nodes.iter().enumerate() {
            if !x.iter().all(|c| c.is_finite()) {
                bad.push(i);
            }
        }
        if bad.any() {
            return Err(MeshError::NonFiniteCoordinate {
                nodes: bad.ids,
                count: bad.count,
            });
        }

        // 4. Volumes: degenerate takes precedence over inverted.
        let mut degenerate = Offenders::default();
        let mut inverted = Offenders::default();
        for (e, t) in self.tets.iter().enumerate() {
            let x = [
                self.nodes[t[0]],
                self.nodes[t[1]],
                self.nodes[t[2]],
                self.nodes[t[3]],
            ];
            let v = signed_volume(x[0], x[1], x[2], x[3]);
            let l_mean = (norm(sub(x[1], x[0]))
                + norm(sub(x[2], x[0]))
                + norm(sub(x[3], x[0]))
                + norm(sub(x[2], x[1]))
                + norm(sub(x[3], x[1]))
                + norm(sub(x[3], x[2])))
                / 6.0;
            if v.abs() <= DEGENERATE_REL * l_mean * l_mean * l_mean {
                degenerate.push(e);
            } else if v < 0.0 {
                inverted.push(e);
            }
        }
        if degenerate.any() {
            return Err(MeshError::DegenerateTet {
                tets: degenerate.ids,
                count: degenerate.count,
            });
        }
        if inverted.any() {
            return Err(MeshError::InvertedTet {
                tets: inverted.ids,
                count: inverted.count,
            });
        }

        // 5. Regions.
        let n_regions = self.regions.len();
        let mut bad = Offenders::default();
        let mut region_tets = vec![0usize; n_regions];
        for (e, &r) in self.tet_region.iter().enumerate() {
            match region_tets.get_mut(r) {
                Some(c) => *c += 1,
                None => bad.push(e),
            }
        }
        if bad.any() {
            return Err(MeshError::RegionIndexOutOfRange {
                tets: bad.ids,
                count: bad.count,
            });
        }
        if let Some(r) = region_tets.iter().position(|&c| c == 0) {
            return Err(MeshError::EmptyRegion {
                region: self.regions[r].clone(),
            });
        }

        // 6. Coincident nodes within one region: a crack the mesher left (two regions may
        // share a location on purpose: bodies meshed in contact).
        if let Some(e) = self.coincident_nodes() {
            return Err(e);
        }

        // 7. Node sets and facet sets.
        for (name, set) in &self.node_sets {
            let bad: Vec<usize> = set
                .iter()
                .copied()
                .filter(|&n| n >= n_nodes)
                .take(MAX_REPORTED)
                .collect();
            if !bad.is_empty() {
                return Err(MeshError::NodeSetOutOfRange {
                    set: name.clone(),
                    nodes: bad,
                });
            }
        }
        for (name, set) in &self.facet_sets {
            let bad: Vec<usize> = set
                .iter()
                .enumerate()
                .filter(|(_, f)| f.iter().any(|&n| n >= n_nodes))
                .map(|(i, _)| i)
                .take(MAX_REPORTED)
                .collect();
            if !bad.is_empty() {
                return Err(MeshError::FacetSetOutOfRange {
                    set: name.clone(),
                    facets: bad,
                });
            }
        }
        if self.facet_sets.values().any(|s| !s.is_empty()) {
            let mut keys: Vec<[usize; 3]> = boundary_faces(self)
                .iter()
                .map(|b| face_key(b.nodes))
                .collect();
            keys.sort_unstable();
            for (name, set) in &self.facet_sets {
                let mut bad = Offenders::default();
                for (i, f) in set.iter().enumerate() {
                    if keys.binary_search(&face_key(*f)).is_err() {
                        bad.push(i);
                    }
                }
                if bad.any() {
                    return Err(MeshError::FacetNotOnBoundary {
                        set: name.clone(),
                        facets: bad.ids,
                        count: bad.count,
                    });
                }
            }
        }

        // Warnings.
        let mut warnings = Vec::new();
        let mut used = vec![false; n_nodes];
        for t in &self.tets {
            for &n in t {
                used[n] = true;
            }
        }
        let mut unused = Offenders::default();
        for (i, &u) in used.iter().enumerate() {
            if !u {
                unused.push(i);
            }
        }
        if unused.any() {
            warnings.push(MeshWarning::UnusedNodes {
                nodes: unused.ids,
                count: unused.count,
            });
        }
        Ok(warnings)
    }

    /// The first region with two distinct nodes closer than `COINCIDENT_REL` times the mean
    /// edge length, both used by its tets (sorted sweep along x: `O(n log n)`).
    fn coincident_nodes(&self) -> Option<MeshError> {
        let n = self.nodes.len();
        let mut region_of = vec![usize::MAX; n];
        let mut shared = vec![false; n];
        for (t, &r) in self.tets.iter().zip(&self.tet_region) {
            for &v in t {
                if region_of[v] == usize::MAX {
                    region_of[v] = r;
                } else if region_of[v] != r {
                    shared[v] = true;
                }
            }
        }
        let tol = COINCIDENT_REL * self.mean_edge_length();
        let mut order: Vec<usize> = (0..n).filter(|&v| region_of[v] != usize::MAX).collect();
        order.sort_unstable_by(|&a, &b| self.nodes[a][0].total_cmp(&self.nodes[b][0]));
        let mut found: Option<(usize, Vec<[usize; 2]>, usize)> = None;
        for (i, &a) in order.iter().enumerate() {
            for &b in &order[i + 1..] {
                if self.nodes[b][0] - self.nodes[a][0] > tol {
                    break;
                }
                let r = region_of[a];
                if r == region_of[b]
                    && !shared[a]
                    && !shared[b]
                    && norm(sub(self.nodes[b], self.nodes[a])) <= tol
                {
                    match &mut found {
                        Some((fr, pairs, count)) if *fr == r => {
                            *count += 1;
                            if pairs.len() < MAX_REPORTED {
                                pairs.push([a.min(b), a.max(b)]);
                            }
                        }
                        Some(_) => {}
                        None => found = Some((r, vec![[a.min(b), a.max(b)]], 1)),
                    }
                }
            }
        }
        found.map(|(r, nodes, count)| MeshError::CoincidentNodes {
            region: self.regions.get(r).cloned().unwrap_or_default(),
            nodes,
            count,
        })
    }

    /// Makes every tet with negative signed volume positive by swapping its local nodes 2 and 3
    /// (an odd permutation flips the sign of `det[x1 - x0, x2 - x0, x3 - x0]`). Returns the
    /// number of tets changed. Tets with out-of-range node ids are left untouched.
    pub fn fix_orientation(&mut self) -> usize {
        let nodes = &self.nodes;
        let mut fixed = 0;
        for t in &mut self.tets {
            let (Some(&a), Some(&b), Some(&c), Some(&d)) = (
                nodes.get(t[0]),
                nodes.get(t[1]),
                nodes.get(t[2]),
                nodes.get(t[3]),
            ) else {
                continue;
            };
            if signed_volume(a, b, c, d) < 0.0 {
                t.swap(2, 3);
                fixed += 1;
            }
        }
        fixed
    }

    /// Reorders every facet of every facet set so that its right-hand normal
    /// `(x1 - x0) x (x2 - x0)` points out of the body, i.e. matches the orientation of the
    /// boundary face (see [`boundary_faces`]) with the same vertex set. A reversed facet
    /// `[p, q, r]` becomes `[p, r, q]`. Facets that are not boundary faces are left unchanged
    /// ([`Mesh::validate`] reports them). Assumes positively oriented tets.
    pub fn orient_facet_sets_outward(&mut self) {
        if self.facet_sets.values().all(|s| s.is_empty()) {
            return;
        }
        let mut outward: Vec<([usize; 3], [usize; 3])> = boundary_faces(self)
            .iter()
            .map(|b| (face_key(b.nodes), b.nodes))
            .collect();
        outward.sort_unstable();
        for set in self.facet_sets.values_mut() {
            for f in set.iter_mut() {
                let key = face_key(*f);
                if let Ok(i) = outward.binary_search_by(|(k, _)| k.cmp(&key)) {
                    if !same_orientation(*f, outward[i].1) {
                        f.swap(1, 2);
                    }
                }
            }
        }
    }

    /// The node set `name`.
    pub fn node_set(&self, name: &str) -> Result<&[usize], MeshError> {
        self.node_sets
            .get(name)
            .map(Vec::as_slice)
            .ok_or_else(|| MeshError::UnknownNodeSet {
                name: name.to_owned(),
            })
    }

    /// The facet set `name` (outward-oriented triangles).
    pub fn facet_set(&self, name: &str) -> Result<&[[usize; 3]], MeshError> {
        self.facet_sets
            .get(name)
            .map(Vec::as_slice)
            .ok_or_else(|| MeshError::UnknownFacetSet {
                name: name.to_owned(),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::super::boundary::tests::cube_mesh;
    use super::*;

    /// Two tets sharing face (1, 2, 3): tet 0 = [0,1,2,3] positive, tet 1 = [4,1,3,2] positive.
    fn two_tets() -> Mesh {
        Mesh {
            nodes: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [1.0, 1.0, 1.0],
            ],
            tets: vec![[0, 1, 2, 3], [4, 1, 3, 2]],
            regions: vec!["tissue".into()],
            tet_region: vec![0, 0],
            ..Default::default()
        }
    }

    #[test]
    fn a_node_meshed_twice_in_one_region_is_an_error_but_bodies_may_touch() {
        // the two tets sharing a face, the second with its own copy of node 1
        let mut m = two_tets();
        m.nodes.push(m.nodes[1]);
        m.tets[1] = [4, 5, 3, 2];
        match m.validate() {
            Err(MeshError::CoincidentNodes {
                region,
                nodes,
                count,
            }) => {
                assert_eq!(region, "tissue");
                assert_eq!(nodes, vec![[1, 5]]);
                assert_eq!(count, 1);
            }
            other => panic!("{other:?}"),
        }
        // the same two tets as two regions (bodies meshed in contact): allowed
        m.tet_region = vec![0, 1];
        m.regions.push("implant".into());
        assert!(m.validate().is_ok());
    }

    #[test]
    fn two_tets_valid() {
        let m = two_tets();
        assert!(m.tet_volume(0) > 0.0 && m.tet_volume(1) > 0.0);
        assert_eq!(m.validate(), Ok(vec![]));
    }

    #[test]
    fn empty_mesh() {
        assert_eq!(Mesh::default().validate(), Err(MeshError::Empty));
    }

    #[test]
    fn inverted_tet_is_named_and_fixed() {
        let mut m = two_tets();
        m.tets[1] = [4, 1, 2, 3];
        let err = m.validate().unwrap_err();
        assert_eq!(
            err,
            MeshError::InvertedTet {
                tets: vec![1],
                count: 1
            }
        );
        assert_eq!(
            err.to_string(),
            "1 inverted tet (negative volume), first: [1]"
        );
        assert_eq!(m.fix_orientation(), 1);
        assert_eq!(m.tets[1], [4, 1, 3, 2]);
        assert_eq!(m.fix_orientation(), 0);
        assert!(m.validate().is_ok());
    }

    #[test]
    fn many_inverted_tets_message() {
        let mut m = cube_mesh(2);
        for e in [12, 40, 41] {
            m.tets[e].swap(0, 1);
        }
        let err = m.validate().unwrap_err();
        assert_eq!(
            err.to_string(),
            "3 inverted tets (negative volume), first: [12, 40, 41]"
        );
        assert_eq!(m.fix_orientation(), 3);
        assert!(m.validate().is_ok());
    }

    #[test]
    fn offender_list_is_capped() {
        let mut m = cube_mesh(2);
        for t in &mut m.tets {
            t.swap(2, 3);
        }
        match m.validate() {
            Err(MeshError::InvertedTet { tets, count }) => {
                assert_eq!(count, 48);
                assert_eq!(tets, (0..MAX_REPORTED).collect::<Vec<_>>());
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn nan_coordinate() {
        let mut m = two_tets();
        m.nodes[2][1] = f64::NAN;
        assert_eq!(
            m.validate(),
            Err(MeshError::NonFiniteCoordinate {
                nodes: vec![2],
                count: 1
            })
        );
        m.nodes[4][0] = f64::INFINITY;
        assert_eq!(
            m.validate(),
            Err(MeshError::NonFiniteCoordinate {
                nodes: vec![2, 4],
                count: 2
            })
        );
    }

    #[test]
    fn node_index_out_of_range() {
        let mut m = two_tets();
        m.tets[1][0] = 5;
        let err = m.validate().unwrap_err();
        assert_eq!(
            err,
            MeshError::NodeIndexOutOfRange {
                tets: vec![1],
                count: 1,
                n_nodes: 5
            }
        );
        assert!(err.to_string().contains("first: [1]"));
        // fix_orientation must not panic on such a mesh.
        assert_eq!(m.fix_orientation(), 0);
    }

    #[test]
    fn degenerate_tet() {
        let mut m = two_tets();
        // Node 4 in the plane z = 0 of nodes 0, 1, 2: tet [0, 1, 2, 4] is flat.
        m.nodes[4] = [0.5, 0.5, 0.0];
        m.tets[1] = [0, 1, 2, 4];
        assert_eq!(
            m.validate(),
            Err(MeshError::DegenerateTet {
                tets: vec![1],
                count: 1
            })
        );
    }

    #[test]
    fn region_errors() {
        let mut m = two_tets();
        m.tet_region = vec![0];
        assert_eq!(
            m.validate(),
            Err(MeshError::TetRegionLength {
                expected: 2,
                found: 1
            })
        );
        m.tet_region = vec![0, 1];
        assert_eq!(
            m.validate(),
            Err(MeshError::RegionIndexOutOfRange {
                tets: vec![1],
                count: 1
            })
        );
        m.tet_region = vec![0, 0];
        m.regions.push("chestwall".into());
        let err = m.validate().unwrap_err();
        assert_eq!(
            err,
            MeshError::EmptyRegion {
                region: "chestwall".into()
            }
        );
        assert_eq!(err.to_string(), "region 'chestwall' has no tets");
        m.tet_region = vec![0, 1];
        assert!(m.validate().is_ok());
    }

    #[test]
    fn unused_node_warning() {
        let mut m = two_tets();
        m.nodes.push([5.0, 5.0, 5.0]);
        let w = m.validate().unwrap();
        assert_eq!(
            w,
            vec![MeshWarning::UnusedNodes {
                nodes: vec![5],
                count: 1
            }]
        );
        assert_eq!(w[0].to_string(), "1 node not used by any tet, first: [5]");
    }

    #[test]
    fn node_and_facet_sets() {
        let mut m = two_tets();
        m.node_sets.insert("apex".into(), vec![4]);
        m.facet_sets.insert("bottom".into(), vec![[0, 2, 1]]);
        assert!(m.validate().is_ok());
        assert_eq!(m.node_set("apex"), Ok(&[4usize][..]));
        assert_eq!(
            m.node_set("nope"),
            Err(MeshError::UnknownNodeSet {
                name: "nope".into()
            })
        );
        assert_eq!(m.facet_set("bottom").unwrap(), &[[0, 2, 1]]);
        assert_eq!(
            m.facet_set("nope"),
            Err(MeshError::UnknownFacetSet {
                name: "nope".into()
            })
        );

        m.node_sets.insert("bad".into(), vec![0, 7, 9]);
        assert_eq!(
            m.validate(),
            Err(MeshError::NodeSetOutOfRange {
                set: "bad".into(),
                nodes: vec![7, 9]
            })
        );
        m.node_sets.remove("bad");

        m.facet_sets
            .insert("oob".into(), vec![[0, 2, 1], [0, 1, 8]]);
        assert_eq!(
            m.validate(),
            Err(MeshError::FacetSetOutOfRange {
                set: "oob".into(),
                facets: vec![1]
            })
        );
        m.facet_sets.remove("oob");

        // The shared interior face (1, 2, 3) is not on the boundary, in either orientation.
        m.facet_sets
            .insert("inner".into(), vec![[0, 1, 2], [1, 2, 3], [3, 2, 1]]);
        let err = m.validate().unwrap_err();
        assert_eq!(
            err,
            MeshError::FacetNotOnBoundary {
                set: "inner".into(),
                facets: vec![1, 2],
                count: 2
            }
        );
        assert!(err
            .to_string()
            .starts_with("2 facets of facet set 'inner' are not"));
    }

    #[test]
    fn orient_facets_outward() {
        let mut m = two_tets();
        // Bottom face z = 0 of tet 0: outward normal is -z, i.e. (0, 2, 1); give it reversed.
        m.facet_sets
            .insert("bottom".into(), vec![[0, 1, 2], [2, 0, 1], [1, 0, 2]]);
        assert!(m.validate().is_ok(), "either orientation is accepted");
        m.orient_facet_sets_outward();
        let f = m.facet_set("bottom").unwrap();
        assert_eq!(f[0], [0, 2, 1]);
        assert_eq!(f[1], [2, 1, 0]);
        assert_eq!(f[2], [1, 0, 2], "already outward: unchanged");
        for t in f {
            let n = super::super::cross(
                sub(m.nodes[t[1]], m.nodes[t[0]]),
                sub(m.nodes[t[2]], m.nodes[t[0]]),
            );
            assert!(n[2] < 0.0);
        }
    }

    #[test]
    fn orient_cube_skin() {
        let mut m = cube_mesh(2);
        let mut skin: Vec<[usize; 3]> = boundary_faces(&m).iter().map(|b| b.nodes).collect();
        let reference = skin.clone();
        for (i, f) in skin.iter_mut().enumerate() {
            if i % 3 == 0 {
                f.swap(0, 2);
            }
        }
        m.facet_sets.insert("skin".into(), skin);
        assert!(m.validate().is_ok());
        m.orient_facet_sets_outward();
        for (f, r) in m.facet_sets["skin"].iter().zip(&reference) {
            assert!(same_orientation(*f, *r));
        }
    }
}
