//! Numbering of the unknowns. Global unknown `3 n + k` is displacement component `k` of
//! displacement node `n` (the mesh vertices, then for quadratic elements the edge nodes, then
//! the nodes of the membrane and beam parts that are not tied to another node); then the
//! pressures of the mixed elements; then three rotation unknowns per beam node;
//! for the mixed elements the pressures follow, one per (vertex, region) pair, so that the
//! pressure may jump across material interfaces. Constrained unknowns get no equation. An
//! edge node is constrained in a component when both its vertices are, and follows their
//! mean (exact for the affine prescribed fields of a node set).

use super::mesh::quadratic::QuadraticTets;
use super::mesh::Mesh;
use super::model::{Formulation, Model, NodeRef};

pub const NONE: u32 = u32::MAX;

/// The largest Euclidean norm of the free components of `du` (by equation) over the
/// consecutive triples of `eq`.
pub fn largest_move(eq: &[u32], du: &[f64]) -> f64 {
    let mut largest = 0.0f64;
    for node in eq.chunks_exact(3) {
        let d2: f64 = node
            .iter()
            .filter(|&&q| q != NONE)
            .map(|&q| du[q as usize] * du[q as usize])
            .sum();
        largest = largest.max(d2);
    }
    largest.sqrt()
}

#[derive(Debug, Clone)]
pub struct DofMap {
    /// Mesh vertices.
    pub n_nodes: usize,
    /// Displacement nodes: vertices plus edge nodes of quadratic elements plus the parts'
    /// own nodes.
    pub n_disp_nodes: usize,
    /// Per membrane part, the displacement node of each of its nodes (its own, or the mesh
    /// vertex it is tied to).
    pub part_nodes: Vec<Vec<usize>>,
    /// Per beam part, the displacement node of each of its nodes.
    pub beam_nodes: Vec<Vec<usize>>,
    /// Per beam part, the first of the three rotation unknowns of each of its nodes.
    pub beam_rotations: Vec<Vec<usize>>,
    /// The quadratic topology, for the 10-node element.
    pub quadratic: Option<QuadraticTets>,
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
    /// The pressure unknown of each cavity (model order), after every other unknown; its
    /// equation is the cavity's volume constraint, measured with the volumetric residuals.
    pub cavity_dofs: Vec<usize>,
}

impl DofMap {
    pub fn new(model: &Model) -> Self {
        let mesh = &model.mesh;
        let n_nodes = mesh.n_nodes();
        let (tet_pressure, pressure_node) = match model.formulation {
            Formulation::Tet4 => (Vec::new(), Vec::new()),
            Formulation::Mini | Formulation::Tet10 => pressure_numbering(mesh),
        };
        let quadratic = (model.formulation == Formulation::Tet10).then(|| QuadraticTets::new(mesh));
        let mut n_disp_nodes = quadratic.as_ref().map_or(n_nodes, |q| q.n_nodes());
        // a node tied to a mesh vertex or to a node of an earlier membrane part shares its
        // position
        let resolve = |part_nodes: &[Vec<usize>], r: &NodeRef| -> Option<usize> {
            match *r {
                NodeRef::Mesh(v) => (v < n_nodes).then_some(v),
                NodeRef::Membrane { part, node } => part_nodes.get(part)?.get(node).copied(),
                NodeRef::Beam { .. } => None,
            }
        };
        let mut part_nodes: Vec<Vec<usize>> = Vec::with_capacity(model.membranes.len());
        for part in &model.membranes {
            let ties: Vec<_> = part
                .tied
                .iter()
                .map(|(i, r)| (*i, resolve(&part_nodes, r)))
                .collect();
            let map = part_numbering(part.nodes.len(), ties.into_iter(), &mut n_disp_nodes);
            part_nodes.push(map);
        }
        let beam_nodes: Vec<Vec<usize>> = model
            .beams
            .iter()
            .map(|part| {
                let ties = part.tied.iter().map(|(i, r)| (*i, resolve(&part_nodes, r)));
                part_numbering(part.nodes.len(), ties, &mut n_disp_nodes)
            })
            .collect();
        let rotation_base = 3 * n_disp_nodes + pressure_node.len();
        let mut next_rotation = rotation_base;
        let beam_rotations: Vec<Vec<usize>> = model
            .beams
            .iter()
            .map(|part| {
                (0..part.nodes.len())
                    .map(|_| {
                        next_rotation += 3;
                        next_rotation - 3
                    })
                    .collect()
            })
            .collect();
        let cavity_dofs: Vec<usize> = (0..model.cavities.len())
            .map(|i| next_rotation + i)
            .collect();
        let n_dofs = next_rotation + cavity_dofs.len();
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
        for (part, map) in model.membranes.iter().zip(&part_nodes) {
            for &i in &part.fixed {
                if let Some(&n) = map.get(i) {
                    constrained[3 * n..3 * n + 3].fill(true);
                }
            }
        }
        for ((part, map), rot) in model.beams.iter().zip(&beam_nodes).zip(&beam_rotations) {
            for &i in &part.fixed {
                if let (Some(&n), Some(&r)) = (map.get(i), rot.get(i)) {
                    constrained[3 * n..3 * n + 3].fill(true);
                    constrained[r..r + 3].fill(true);
                }
            }
        }
        if let Some(q) = &quadratic {
            for (e, &[a, b]) in q.edges.iter().enumerate() {
                for k in 0..3 {
                    if constrained[3 * a + k] && constrained[3 * b + k] {
                        constrained[3 * (n_nodes + e) + k] = true;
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
                // a beam node's moments count with the forces; a cavity's volume constraint
                // with the volumetric residuals
                is_displacement_eq
                    .push(d < 3 * n_disp_nodes || (d >= rotation_base && d < next_rotation));
            }
        }
        Self {
            n_nodes,
            n_disp_nodes,
            part_nodes,
            beam_nodes,
            beam_rotations,
            quadratic,
            n_dofs,
            tet_pressure,
            pressure_node,
            eq,
            n_eq: next as usize,
            is_displacement_eq,
            cavity_dofs,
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
                self.pressure_dof(p[a])
            }
        })
    }

    /// The 34 unknowns of a quadratic mixed tet: 10 nodes x 3 displacements, 4 pressures.
    #[inline]
    pub fn tet10_dofs(&self, e: usize, t: &[usize; 10]) -> [usize; 34] {
        let p = self.tet_pressure[e];
        std::array::from_fn(|i| {
            if i < 30 {
                3 * t[i / 3] + i % 3
            } else {
                self.pressure_dof(p[i - 30])
            }
        })
    }

    /// Norms of the free part of a residual over all unknowns: (force over the displacement
    /// equations, volumetric over the pressure equations).
    pub fn free_norms(&self, r: &[f64]) -> (f64, f64) {
        let mut f = 0.0;
        let mut v = 0.0;
        for (d, &q) in self.eq.iter().enumerate() {
            if q != NONE {
                if self.is_displacement_eq[q as usize] {
                    f += r[d] * r[d];
                } else {
                    v += r[d] * r[d];
                }
            }
        }
        (f.sqrt(), v.sqrt())
    }

    /// The largest distance a displacement node moves under the correction `du` (by
    /// equation), mm: the max over nodes of the Euclidean norm of their free components.
    pub fn largest_nodal_move(&self, du: &[f64]) -> f64 {
        largest_move(&self.eq[..3 * self.n_disp_nodes], du)
    }

    /// The displacement node of a model node, if it exists.
    pub fn node(&self, r: &NodeRef) -> Option<usize> {
        match *r {
            NodeRef::Mesh(v) => (v < self.n_nodes).then_some(v),
            NodeRef::Membrane { part, node } => self.part_nodes.get(part)?.get(node).copied(),
            NodeRef::Beam { part, node } => self.beam_nodes.get(part)?.get(node).copied(),
        }
    }

    /// Global unknown of pressure number `q`.
    #[inline]
    pub fn pressure_dof(&self, q: usize) -> usize {
        3 * self.n_disp_nodes + q
    }

    /// Writes the prescribed displacements of `model` at pseudo-time `t` into `x`.
    pub fn apply_prescribed(&self, model: &Model, t: f64, x: &mut [f64]) {
        for c in &model.constraints {
            let s = c.curve.value(t);
            for &n in &c.nodes {
                for k in 0..3 {
                    if c.components[k] {
                        x[3 * n + k] = c.displacement_mm[k] * s;
                    }
                }
            }
        }
        if let Some(q) = &self.quadratic {
            for (e, &[a, b]) in q.edges.iter().enumerate() {
                let d = 3 * (self.n_nodes + e);
                for k in 0..3 {
                    if self.eq[d + k] == NONE {
                        x[d + k] = 0.5 * (x[3 * a + k] + x[3 * b + k]);
                    }
                }
            }
        }
    }
}

/// The displacement node of each of a part's `n` nodes: the node it is tied to, or the next
/// new one (counted in `next`). Ties to a missing node (`None`) or node index are ignored
/// here; the part's own set-up reports them.
fn part_numbering(
    n: usize,
    ties: impl Iterator<Item = (usize, Option<usize>)>,
    next: &mut usize,
) -> Vec<usize> {
    let mut map = vec![usize::MAX; n];
    for (i, to) in ties {
        if let (Some(m), Some(to)) = (map.get_mut(i), to) {
            *m = to;
        }
    }
    for m in map.iter_mut().filter(|m| **m == usize::MAX) {
        *m = *next;
        *next += 1;
    }
    map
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
