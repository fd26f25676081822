//! Numbering of the unknowns. Global unknown `3 n + k` is displacement component `k` of node
//! `n`; for the mixed element the pressures follow, one per (node, region) pair, so that the
//! pressure may jump across material interfaces. Constrained unknowns get no equation.

use super::mesh::Mesh;
use super::model::{Formulation, Model};

pub const NONE: u32 = u32::MAX;

#[derive(Debug, Clone)]
pub struct DofMap {
    pub n_nodes: usize,
    /// Unknowns in all (displacements, then pressures).
    pub n_dofs: usize,
    /// Per tet, the global pressure unknown of each corner (mixed element only).
    pub tet_pressure: Vec<[usize; 4]>,
    /// Node of each pressure unknown (index `i` is global unknown `3 n_nodes + i`).
    pub pressure_node: Vec<usize>,
    /// Equation number of each global unknown, or [`NONE`].
    pub eq: Vec<u32>,
    pub n_eq: usize,
    /// Equations that are displacement components (for force-residual norms).
    pub is_displacement_eq: Vec<bool>,
}

impl DofMap {
    pub fn new(model: &Model) -> Self {
        let mesh = &model.mesh;
        let n_nodes = mesh.n_nodes();
        let (tet_pressure, pressure_node) = match model.formulation {
            Formulation::Tet4 => (Vec::new(), Vec::new()),
            Formulation::Mini => pressure_numbering(mesh),
        };
        let n_dofs = 3 * n_nodes + pressure_node.len();
        let mut constrained = vec![false; n_dofs];
        for c in &model.constraints {
            for &n in &c.nodes {
                for k in 0..3 {
                    if c.components[k] {
                        constrained[3 * n + k] = true;
                    }
                }
            }
        }
        let mut eq = vec![NONE; n_dofs];
        let mut is_displacement_eq = Vec::new();
        let mut next = 0u32;
        for (d, e) in eq.iter_mut().enumerate() {
            if !constrained[d] {
                *e = next;
                next += 1;
                is_displacement_eq.push(d < 3 * n_nodes);
            }
        }
        Self {
            n_nodes,
            n_dofs,
            tet_pressure,
            pressure_node,
            eq,
            n_eq: next as usize,
            is_displacement_eq,
        }
    }

    /// The 12 displacement unknowns of a tet, node-major.
    #[inline]
    pub fn tet4_dofs(&self, t: &[usize; 4]) -> [usize; 12] {
        std::array::from_fn(|i| 3 * t[i / 3] + i % 3)
    }

    /// The 16 unknowns of a mixed tet: per corner `(ux, uy, uz, p)`.
    #[inline]
    pub fn mini_dofs(&self, e: usize, t: &[usize; 4]) -> [usize; 16] {
        let p = self.tet_pressure[e];
        std::array::from_fn(|i| {
            let (a, k) = (i / 4, i % 4);
            if k < 3 {
                3 * t[a] + k
            } else {
                3 * self.n_nodes + p[a]
            }
        })
    }
}

/// One pressure unknown per (node, region), numbered in order of first appearance.
fn pressure_numbering(mesh: &Mesh) -> (Vec<[usize; 4]>, Vec<usize>) {
    let n_regions = mesh.regions.len().max(1);
    let mut id = vec![usize::MAX; mesh.n_nodes() * n_regions];
    let mut pressure_node = Vec::new();
    let tet_pressure = mesh
        .tets
        .iter()
        .zip(&mesh.tet_region)
        .map(|(t, &r)| {
            std::array::from_fn(|a| {
                let key = t[a] * n_regions + r;
                if id[key] == usize::MAX {
                    id[key] = pressure_node.len();
                    pressure_node.push(t[a]);
                }
                id[key]
            })
        })
        .collect();
    (tet_pressure, pressure_node)
}
