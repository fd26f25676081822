//! What the mesh readers share once a file is parsed: `finish_mesh` (the Gmsh and Abaqus
//! readers' clean-up and validation), the [`MeshReadReport`] of what it did, and the boundary
//! and validation steps the VTK, NiftySim and JSON readers also use.

use mammasim_fe::mesh::{boundary_faces, Mesh, MeshError, MeshWarning};

/// What a mesh reader did besides building the mesh (the Gmsh and Abaqus readers).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshReadReport {
    /// Tets whose node order was flipped by [`Mesh::fix_orientation`].
    pub reoriented_tets: usize,
    /// 10-node tets reduced to their 4 corners.
    pub quadratic_tets: usize,
    /// Elements read but not used (lower-dimensional elements in no physical group, lines,
    /// quadrangles, shells, ...).
    pub ignored_elements: usize,
    /// Nodes removed because no tet uses them (e.g. edge nodes of 10-node tets).
    pub dropped_nodes: usize,
    /// Facet sets removed because some of their triangles are not boundary faces of the tet
    /// mesh (their node sets, if any, are kept).
    pub dropped_facet_sets: Vec<String>,
    /// Warnings of [`Mesh::validate`].
    pub warnings: Vec<MeshWarning>,
}

/// Finishes a freshly read mesh: removes nodes no tet uses (renumbering the rest in order),
/// drops regions without tets, repairs tet orientation, drops facet sets that are not on the
/// boundary, orients facet sets outward and validates.
pub(crate) fn finish_mesh(mut m: Mesh, report: &mut MeshReadReport) -> Result<Mesh, MeshError> {
    let n = m.nodes.len();
    // Node compaction (only when all tet indices are in range; otherwise validate reports it).
    if m.tets.iter().all(|t| t.iter().all(|&i| i < n)) {
        let mut used = vec![false; n];
        for t in &m.tets {
            for &i in t {
                if let Some(u) = used.get_mut(i) {
                    *u = true;
                }
            }
        }
        let kept = used.iter().filter(|&&u| u).count();
        if kept < n {
            let mut new_id = vec![usize::MAX; n];
            let mut nodes = Vec::with_capacity(kept);
            for (i, (&u, x)) in used.iter().zip(&m.nodes).enumerate() {
                if u {
                    if let Some(slot) = new_id.get_mut(i) {
                        *slot = nodes.len();
                    }
                    nodes.push(*x);
                }
            }
            let map = |i: usize| new_id.get(i).copied().unwrap_or(usize::MAX);
            for t in &mut m.tets {
                for i in t.iter_mut() {
                    *i = map(*i);
                }
            }
            for set in m.node_sets.values_mut() {
                *set = set
                    .iter()
                    .map(|&i| map(i))
                    .filter(|&i| i != usize::MAX)
                    .collect();
            }
            for set in m.facet_sets.values_mut() {
                for f in set.iter_mut() {
                    for i in f.iter_mut() {
                        *i = map(*i);
                    }
                }
            }
            report.dropped_nodes = n - kept;
            m.nodes = nodes;
        }
    }

    // Regions without tets.
    let mut count = vec![0usize; m.regions.len()];
    for &r in &m.tet_region {
        if let Some(c) = count.get_mut(r) {
            *c += 1;
        }
    }
    if count.contains(&0) && m.tet_region.iter().all(|&r| r < count.len()) {
        let mut new_idx = vec![usize::MAX; count.len()];
        let mut regions = Vec::new();
        for (r, (name, &c)) in m.regions.iter().zip(&count).enumerate() {
            if c > 0 {
                if let Some(slot) = new_idx.get_mut(r) {
                    *slot = regions.len();
                }
                regions.push(name.clone());
            } else {
                tracing::warn!("mesh: region '{name}' has no tets; dropped");
            }
        }
        for r in &mut m.tet_region {
            *r = new_idx.get(*r).copied().unwrap_or(usize::MAX);
        }
        m.regions = regions;
    }

    report.reoriented_tets = m.fix_orientation();

    // Facet sets must be boundary faces.
    if !m.facet_sets.is_empty() {
        let boundary = BoundaryFaces::of(&m);
        let bad: Vec<String> = m
            .facet_sets
            .iter()
            .filter(|(_, set)| set.iter().any(|&f| !boundary.contains(f)))
            .map(|(name, _)| name.clone())
            .collect();
        for name in bad {
            tracing::warn!(
                "mesh: facet set '{name}' has triangles that are not boundary faces; dropped"
            );
            m.facet_sets.remove(&name);
            report.dropped_facet_sets.push(name);
        }
    }
    m.orient_facet_sets_outward();
    report.warnings = validate_logged(&m)?;
    Ok(m)
}

/// The boundary faces of a tet mesh, for asking whether a triangle is one (in any node order).
pub(crate) struct BoundaryFaces {
    /// Sorted node ids of each boundary face, sorted.
    keys: Vec<[usize; 3]>,
}

impl BoundaryFaces {
    pub(crate) fn of(mesh: &Mesh) -> BoundaryFaces {
        let mut keys: Vec<[usize; 3]> = boundary_faces(mesh)
            .iter()
            .map(|b| sorted3(b.nodes))
            .collect();
        keys.sort_unstable();
        BoundaryFaces { keys }
    }

    /// Whether the triangle `f` is a boundary face.
    pub(crate) fn contains(&self, f: [usize; 3]) -> bool {
        self.keys.binary_search(&sorted3(f)).is_ok()
    }
}

fn sorted3(f: [usize; 3]) -> [usize; 3] {
    let mut k = f;
    k.sort_unstable();
    k
}

/// [`Mesh::validate`], logging each warning with `tracing`.
pub(crate) fn validate_logged(mesh: &Mesh) -> Result<Vec<MeshWarning>, MeshError> {
    let warnings = mesh.validate()?;
    for w in &warnings {
        tracing::warn!("mesh: {w}");
    }
    Ok(warnings)
}
