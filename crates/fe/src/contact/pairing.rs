//! The contact pairs of a model on the discrete system: which master triangles each slave
//! node may meet (found once, by an R-tree over the master triangles' reference boxes grown
//! by the search radius), and at every evaluation the one it meets.
//!
//! At a state each slave node is projected on its candidates; among those its projection
//! falls inside (barycentric coordinates above `-INSIDE_TOL`), the nearest plane is its
//! partner, and the pair's penalty response ([`super::segment`]) is added when the node has
//! crossed it by less than the search radius (deeper is the far side of a body). The penalty
//! is a pressure per unit penetration times the slave node's tributary area, so a uniform
//! pressure gives a uniform penetration whatever the mesh.

use super::segment::{pair_response, project};
use crate::assembly::{BlockSink, COUPLING};
use crate::dofs::DofMap;
use crate::model::{ContactSurface, Model};
use crate::spatial::ItemBox;
use nalgebra::Vector3;
use rstar::{RTree, AABB};

/// A projection this far outside a triangle (in barycentric coordinates) still counts as
/// inside it, so that a node on an edge between two triangles belongs to one of them.
const INSIDE_TOL: f64 = 1e-3;

/// Why a contact pair cannot be set up.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[error("contact '{pair}': {message}")]
pub struct ContactError {
    pub pair: String,
    pub message: String,
}

/// One pass: the slave side's nodes against the master side's triangles.
#[derive(Debug, Clone)]
struct Pass {
    pair: usize,
    /// Displacement node of each slave node.
    slaves: Vec<usize>,
    /// Penalty per slave node, mN/mm (pressure per mm times reference tributary area).
    penalty: Vec<f64>,
    /// The slave side's triangles as indices into `slaves` (for current tributary areas).
    slave_triangles: Vec<[usize; 3]>,
    depth_limit: f64,
    /// Candidates of slave `i`: `candidates[ptr[i]..ptr[i + 1]]`, master triangles as
    /// displacement nodes.
    ptr: Vec<usize>,
    candidates: Vec<[usize; 3]>,
}

/// Where one slave node touches, at a state.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct NodeTouch {
    /// Pair (model order).
    pub pair: usize,
    /// Displacement node of the slave.
    pub node: usize,
    /// Contact pressure (the normal force over the node's current tributary area), kPa.
    pub pressure_kpa: f64,
    /// Penetration, mm (positive).
    pub penetration_mm: f64,
    /// Force on the slave node, mN.
    pub force_mn: [f64; 3],
}

/// Every contact pass of a model.
#[derive(Debug, Clone, Default)]
pub struct ContactSet {
    passes: Vec<Pass>,
}

/// The triangles of one side as displacement nodes.
fn side_triangles(
    model: &Model,
    dofs: &DofMap,
    side: &ContactSurface,
    fail: &dyn Fn(String) -> ContactError,
) -> Result<Vec<[usize; 3]>, ContactError> {
    match side {
        ContactSurface::Mesh(facets) => {
            let n = model.mesh.n_nodes();
            if let Some(i) = facets.iter().position(|f| f.iter().any(|&v| v >= n)) {
                return Err(fail(format!("facet {i} names a missing vertex")));
            }
            Ok(facets.clone())
        }
        ContactSurface::Membrane(p) => {
            let map = dofs
                .part_nodes
                .get(*p)
                .ok_or_else(|| fail(format!("membrane part {p} does not exist")))?;
            let part = &model.membranes[*p];
            part.triangles
                .iter()
                .map(|t| {
                    t.iter()
                        .all(|&n| n < map.len())
                        .then(|| t.map(|n| map[n]))
                        .ok_or_else(|| fail("a triangle names a missing node".into()))
                })
                .collect()
        }
    }
}

impl ContactSet {
    /// `positions`: reference positions of all displacement nodes.
    pub fn new(model: &Model, dofs: &DofMap, positions: &[[f64; 3]]) -> Result<Self, ContactError> {
        let mut passes = Vec::new();
        for (c, pair) in model.contacts.iter().enumerate() {
            let fail = |message: String| ContactError {
                pair: pair.name.clone(),
                message,
            };
            if dofs.quadratic.is_some() {
                return Err(fail(
                    "contact needs a linear element (tet4 or mini) on the mesh".into(),
                ));
            }
            if !(pair.penalty_kpa_per_mm > 0.0 && pair.search_radius_mm > 0.0) {
                return Err(fail(format!(
                    "penalty {} kPa/mm and search radius {} mm must be positive",
                    pair.penalty_kpa_per_mm, pair.search_radius_mm
                )));
            }
            let slave = side_triangles(model, dofs, &pair.slave, &fail)?;
            let master = side_triangles(model, dofs, &pair.master, &fail)?;
            let scale = if pair.two_pass { 0.5 } else { 1.0 };
            let stiffness = pair.penalty_kpa_per_mm * scale;
            passes.push(Pass::new(
                c,
                &slave,
                &master,
                positions,
                stiffness,
                pair.search_radius_mm,
            ));
            if pair.two_pass {
                passes.push(Pass::new(
                    c,
                    &master,
                    &slave,
                    positions,
                    stiffness,
                    pair.search_radius_mm,
                ));
            }
        }
        Ok(Self { passes })
    }

    pub fn is_empty(&self) -> bool {
        self.passes.is_empty()
    }

    /// The unknowns of every candidate pair, for the pattern.
    pub fn couplings(&self) -> Vec<[usize; COUPLING]> {
        let mut out = Vec::new();
        for pass in &self.passes {
            for (i, &s) in pass.slaves.iter().enumerate() {
                for m in &pass.candidates[pass.ptr[i]..pass.ptr[i + 1]] {
                    let nodes = [s, m[0], m[1], m[2]];
                    out.push(std::array::from_fn(|d| 3 * nodes[d / 3] + d % 3));
                }
            }
        }
        out
    }

    /// Adds the penalty of every touching slave node at state `x`; returns the energy.
    pub fn contribution(&self, positions: &[[f64; 3]], x: &[f64], sink: &mut BlockSink) -> f64 {
        let mut energy = 0.0;
        self.for_each_touch(positions, x, |_, pass, i, m, xs, xm| {
            if let Some(c) = pair_response(xs, xm, pass.penalty[i]) {
                energy += c.energy;
                let nodes = [pass.slaves[i], m[0], m[1], m[2]];
                let g: [usize; COUPLING] = std::array::from_fn(|d| 3 * nodes[d / 3] + d % 3);
                sink.add(&g, &c.residual, &c.tangent);
            }
        });
        energy
    }

    /// Every slave node in contact at state `x`: its pressure, penetration and force.
    pub fn touches(&self, positions: &[[f64; 3]], x: &[f64]) -> Vec<NodeTouch> {
        let mut out = Vec::new();
        let areas: Vec<Vec<f64>> = self
            .passes
            .iter()
            .map(|pass| {
                tributary_areas(&pass.slave_triangles, pass.slaves.len(), |i| {
                    let n = pass.slaves[i];
                    Vector3::from(positions[n]) + Vector3::new(x[3 * n], x[3 * n + 1], x[3 * n + 2])
                })
            })
            .collect();
        self.for_each_touch(positions, x, |p, pass, i, _, xs, xm| {
            if let Some(c) = pair_response(xs, xm, pass.penalty[i]) {
                let area = areas[p][i];
                out.push(NodeTouch {
                    pair: pass.pair,
                    node: pass.slaves[i],
                    pressure_kpa: if area > 0.0 {
                        -c.gap * pass.penalty[i] / area
                    } else {
                        0.0
                    },
                    penetration_mm: -c.gap,
                    force_mn: [-c.residual[0], -c.residual[1], -c.residual[2]],
                });
            }
        });
        out
    }

    /// Calls `f(pass index, pass, slave, master triangle, x_s, x_m)` for each slave node's partner at
    /// state `x` (the nearest candidate plane it projects into, crossed by less than the
    /// depth limit).
    fn for_each_touch<F>(&self, positions: &[[f64; 3]], x: &[f64], mut f: F)
    where
        F: FnMut(usize, &Pass, usize, &[usize; 3], &Vector3<f64>, &[Vector3<f64>; 3]),
    {
        let at = |n: usize| {
            Vector3::new(
                positions[n][0] + x[3 * n],
                positions[n][1] + x[3 * n + 1],
                positions[n][2] + x[3 * n + 2],
            )
        };
        for (p, pass) in self.passes.iter().enumerate() {
            for (i, &s) in pass.slaves.iter().enumerate() {
                let xs = at(s);
                let mut best: Option<(f64, usize, [Vector3<f64>; 3])> = None;
                for (k, m) in pass.candidates[pass.ptr[i]..pass.ptr[i + 1]]
                    .iter()
                    .enumerate()
                {
                    let xm = m.map(at);
                    let Some((g, l)) = project(&xs, &xm) else {
                        continue;
                    };
                    if l.iter().any(|&v| v < -INSIDE_TOL) {
                        continue;
                    }
                    if best.as_ref().is_none_or(|b| g.abs() < b.0.abs()) {
                        best = Some((g, k, xm));
                    }
                }
                if let Some((g, k, xm)) = best {
                    if g <= 0.0 && g > -pass.depth_limit {
                        f(p, pass, i, &pass.candidates[pass.ptr[i] + k], &xs, &xm);
                    }
                }
            }
        }
    }
}

/// A third of the area of each triangle (over local node indices, positions from `at`) at
/// each of its `n` nodes.
fn tributary_areas(
    triangles: &[[usize; 3]],
    n: usize,
    at: impl Fn(usize) -> Vector3<f64>,
) -> Vec<f64> {
    let mut a = vec![0.0; n];
    for t in triangles {
        let p = t.map(&at);
        let area = 0.5 * (p[1] - p[0]).cross(&(p[2] - p[0])).norm();
        for &i in t {
            a[i] += area / 3.0;
        }
    }
    a
}

impl Pass {
    fn new(
        pair: usize,
        slave: &[[usize; 3]],
        master: &[[usize; 3]],
        positions: &[[f64; 3]],
        stiffness: f64,
        radius: f64,
    ) -> Self {
        // slave nodes (in order) and their reference tributary areas
        let mut slaves: Vec<usize> = slave.iter().flatten().copied().collect();
        slaves.sort_unstable();
        slaves.dedup();
        let index: std::collections::HashMap<usize, usize> =
            slaves.iter().enumerate().map(|(i, &n)| (n, i)).collect();
        let slave_triangles: Vec<[usize; 3]> = slave.iter().map(|t| t.map(|n| index[&n])).collect();
        let area = tributary_areas(&slave_triangles, slaves.len(), |i| {
            Vector3::from(positions[slaves[i]])
        });
        let boxes: Vec<ItemBox> = master
            .iter()
            .enumerate()
            .map(|(i, t)| ItemBox::around(i, &t.map(|n| positions[n]), radius))
            .collect();
        let tree = RTree::bulk_load(boxes);
        let mut penalty = Vec::with_capacity(slaves.len());
        let mut ptr = vec![0];
        let mut candidates = Vec::new();
        for (&s, &a) in slaves.iter().zip(&area) {
            let mut found: Vec<usize> = tree
                .locate_in_envelope_intersecting(AABB::from_point(positions[s]))
                .map(|b| b.item)
                .filter(|&t| !master[t].contains(&s))
                .collect();
            found.sort_unstable();
            penalty.push(stiffness * a);
            candidates.extend(found.iter().map(|&t| master[t]));
            ptr.push(candidates.len());
        }
        Self {
            pair,
            slaves,
            penalty,
            slave_triangles,
            depth_limit: radius,
            ptr,
            candidates,
        }
    }
}
