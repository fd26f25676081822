//! The conversion of a NiftySim model to the mesh model ([`NiftySimModel::to_mesh`]).

use std::collections::{BTreeMap, BTreeSet};

use super::{NiftySimError, NiftySimModel};
use crate::mesh_read::validate_logged;
use mammasim_fe::mesh::Mesh;

impl NiftySimModel {
    /// Converts to the mesh model (see the module docs): regions `set_<i>` from the element
    /// sets, node sets from the constraints and plates, then orientation repair and validation.
    pub fn to_mesh(&self) -> Result<Mesh, NiftySimError> {
        let n_tets = self.tets.len();
        let mut owner = vec![usize::MAX; n_tets];
        for (s, set) in self.element_sets.iter().enumerate() {
            for &e in &set.elements {
                let slot = owner.get_mut(e).ok_or(NiftySimError::ElementOutOfRange {
                    set: s,
                    element: e,
                    n_elements: n_tets,
                })?;
                if *slot != usize::MAX && *slot != s {
                    return Err(NiftySimError::ElementInTwoSets {
                        element: e,
                        first: *slot,
                        second: s,
                    });
                }
                *slot = s;
            }
        }
        if let Some(e) = owner.iter().position(|&s| s == usize::MAX) {
            return Err(NiftySimError::ElementInNoSet { element: e });
        }
        let mut region_of_set = vec![usize::MAX; self.element_sets.len()];
        let mut regions = Vec::new();
        for (s, set) in self.element_sets.iter().enumerate() {
            if !set.elements.is_empty() {
                region_of_set[s] = regions.len();
                regions.push(format!("set_{s}"));
            }
        }
        let tet_region = owner
            .iter()
            .map(|&s| region_of_set.get(s).copied().unwrap_or(0))
            .collect();

        let mut node_sets = BTreeMap::new();
        let mut insert = |name: String, nodes: &[usize]| {
            let set: BTreeSet<usize> = nodes.iter().copied().collect();
            if !set.is_empty() {
                node_sets.insert(name, set.into_iter().collect::<Vec<usize>>());
            }
        };
        for (i, c) in self.constraints.iter().enumerate() {
            let name = format!("constraint_{i}_{}", c.kind.type_name().to_lowercase());
            insert(name, &c.nodes);
        }
        for (j, p) in self.plates.iter().enumerate() {
            insert(format!("plate_{j}_slaves"), &p.slaves);
        }
        let fixed = self.fixed_dofs();
        for (d, name) in ["fixed_x", "fixed_y", "fixed_z"].iter().enumerate() {
            let nodes: Vec<usize> = fixed
                .iter()
                .filter(|&&(_, c)| c == d)
                .map(|&(n, _)| n)
                .collect();
            insert((*name).to_owned(), &nodes);
        }

        let mut mesh = Mesh {
            nodes: self.nodes.clone(),
            tets: self.tets.clone(),
            regions,
            tet_region,
            node_sets,
            ..Default::default()
        };
        let reoriented = mesh.fix_orientation();
        if reoriented > 0 {
            tracing::info!("NiftySim model: {reoriented} tets reoriented to positive volume");
        }
        validate_logged(&mesh)?;
        Ok(mesh)
    }
}
