//! The contact pairs of a model on the discrete system: where the slave side is checked
//! (its slave points, [`SlavePoints`]), which master triangles each point may meet (found
//! once per slave node or facet, by an R-tree over the master triangles' reference boxes
//! grown by the search radius), and at every evaluation the one it meets.
//!
//! At a state each slave point is projected on its candidates; with every candidate its
//! projection falls inside or near (barycentric coordinates above `-EDGE_BLEND`) and whose
//! plane it has crossed by less than the depth limit (deeper is the far side of a body), the
//! point's penalty response is added, faded across the triangle's edges
//! ([`super::segment::blended_point_response`]): across an edge between two triangles the
//! two shares hand over smoothly, past a free edge the contact lets go smoothly. The penalty is a pressure per unit penetration times the point's share of the
//! slave area (a node's tributary area, or a facet's area over its points), so a uniform
//! pressure gives a uniform penetration whatever the mesh. Surfaces that start
//! interpenetrating (a bra generated on faceted skin) are eased apart: a point's penetration
//! in the reference state is free at `t = 0` and costs its full penalty at `t = 1`, the
//! allowance shrinking linearly with the load.
//!
//! With a Coulomb coefficient, each touching point also sticks to an anchor on the master
//! triangle it presses on most ([`super::segment::friction_response`]): while Newton solves
//! an increment, the anchor, the normal force and the slip plane are those of the last
//! converged state; [`ContactSet::commit`] then returns the anchors of slipping points onto
//! the slip surface and records the new normal forces (a staggered return mapping).

use super::segment::{
    blended_point_response, edge_weight, friction_response, project, Friction, Penalty, EDGE_BLEND,
    POINT_NDOF,
};
use crate::assembly::{current_position, BlockSink, COUPLING};
use crate::dofs::DofMap;
use crate::model::{ContactSurface, Model, SlavePoints};
use crate::spatial::ItemBox;
use nalgebra::Vector3;
use rstar::{RTree, AABB};

/// Why a contact pair cannot be set up.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[error("contact '{pair}': {message}")]
pub struct ContactError {
    pub pair: String,
    pub message: String,
}

/// A point of the slave side: `x_p = sum_a shape[a] x(nodes[a])`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SlavePoint {
    nodes: [usize; 3],
    shape: [f64; 3],
    /// The group (slave node or facet) whose candidates it searches.
    group: usize,
}

/// One pass: the slave side's points against the master side's triangles.
#[derive(Debug, Clone)]
struct Pass {
    pair: usize,
    points: Vec<SlavePoint>,
    /// Penalty per point, mN/mm (pressure per mm times the point's reference area).
    penalty: Vec<f64>,
    /// The slave side's nodes (displacement nodes) and its triangles over them, for the
    /// nodal pressures of the output.
    slaves: Vec<usize>,
    slave_triangles: Vec<[usize; 3]>,
    /// Index in `slaves` of each point's nodes.
    point_slaves: Vec<[usize; 3]>,
    /// Coulomb coefficient (0: frictionless).
    mu: f64,
    /// Per point: the candidate it sticks to and its friction state, when it touched at the
    /// last converged state.
    stick: Vec<Option<(usize, Friction)>>,
    depth_limit: f64,
    /// Width of the penalty's smoothing, mm ([`Penalty`]).
    smoothing: f64,
    /// Search radius, mm (the deepest reference penetration taken as interference).
    radius: f64,
    /// Penetration of each point in the reference state (the interference the surfaces
    /// were generated with), mm; removed linearly over the load ramp.
    interference: Vec<f64>,
    /// Per point, the augmented Lagrangian multiplier as a penetration (its pressure over
    /// the penalty), mm: the point presses as if that much deeper. 0 until
    /// [`ContactSet::augment`].
    shift: Vec<f64>,
    /// Penetration the augmentation stops at, mm (0: off).
    augmentation_tol: f64,
    /// Candidates of group `g`: `candidates[ptr[g]..ptr[g + 1]]`, master triangles as
    /// displacement nodes, with the membrane part of each (`parts`, same indexing), and the
    /// group's slave nodes.
    ptr: Vec<usize>,
    candidates: Vec<[usize; 3]>,
    parts: Vec<Option<usize>>,
    group_nodes: Vec<[usize; 3]>,
}

/// Where one slave node touches, at a state.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
pub struct NodeTouch {
    /// Pair (model order).
    pub pair: usize,
    /// Displacement node of the slave.
    pub node: usize,
    /// Contact pressure (the normal force over the node's current tributary area), kPa.
    pub pressure_kpa: f64,
    /// Friction traction (the tangential force over the same area), kPa.
    pub shear_kpa: f64,
    /// Penetration, mm (positive; the largest of its points').
    pub penetration_mm: f64,
    /// Force on the slave node, mN.
    pub force_mn: [f64; 3],
    /// The membrane part of the master triangle it meets (`None`: a mesh facet).
    pub master_part: Option<usize>,
}

/// What one Uzawa step of [`ContactSet::augment`] did; `deepest` is the deepest carried
/// penetration at the state it looked at, mm.
#[derive(Debug, Clone, PartialEq)]
pub enum Uzawa {
    /// Every augmented pass is within its tolerance: the multipliers are unchanged.
    Within { deepest: f64 },
    /// The multipliers were raised; `previous` are those the state was solved with.
    Updated {
        deepest: f64,
        previous: Vec<Vec<f64>>,
    },
}

/// The friction anchors of a contact set at one converged state.
#[derive(Debug, Clone, Default)]
pub struct FrictionState(Vec<Vec<Option<(usize, Friction)>>>);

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
        ContactSurface::Membrane(p) => part_triangles(model, dofs, *p, fail),
        ContactSurface::Membranes(parts) => {
            let mut out = Vec::new();
            for &p in parts {
                out.extend(part_triangles(model, dofs, p, fail)?);
            }
            Ok(out)
        }
    }
}

/// The membrane part each triangle of a side belongs to (in [`side_triangles`] order), or
/// `None` for mesh facets.
fn side_parts(model: &Model, side: &ContactSurface) -> Vec<Option<usize>> {
    match side {
        ContactSurface::Mesh(facets) => vec![None; facets.len()],
        ContactSurface::Membrane(p) => vec![Some(*p); model.membranes[*p].triangles.len()],
        ContactSurface::Membranes(parts) => parts
            .iter()
            .flat_map(|&p| std::iter::repeat_n(Some(p), model.membranes[p].triangles.len()))
            .collect(),
    }
}

fn part_triangles(
    model: &Model,
    dofs: &DofMap,
    p: usize,
    fail: &dyn Fn(String) -> ContactError,
) -> Result<Vec<[usize; 3]>, ContactError> {
    let (Some(map), Some(part)) = (dofs.part_nodes.get(p), model.membranes.get(p)) else {
        return Err(fail(format!("membrane part {p} does not exist")));
    };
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
            if !(pair.penalty_kpa_per_mm > 0.0
                && pair.search_radius_mm > 0.0
                && pair.depth_limit_mm > 0.0
                && pair.smoothing_mm >= 0.0
                && pair.smoothing_mm < pair.depth_limit_mm
                && pair.friction >= 0.0
                && pair.friction.is_finite())
            {
                return Err(fail(format!(
                    "penalty {} kPa/mm, search radius {} mm and depth limit {} mm must be \
                     positive, the smoothing {} mm in [0, depth limit) and the friction \
                     coefficient {} finite and >= 0",
                    pair.penalty_kpa_per_mm,
                    pair.search_radius_mm,
                    pair.depth_limit_mm,
                    pair.smoothing_mm,
                    pair.friction
                )));
            }
            if let SlavePoints::Facets(n) = pair.slave_points {
                if !(1..=8).contains(&n) {
                    return Err(fail(format!("{n} subdivisions per facet is not in 1..=8")));
                }
            }
            let slave = side_triangles(model, dofs, &pair.slave, &fail)?;
            let master = side_triangles(model, dofs, &pair.master, &fail)?;
            let (slave_parts, master_parts) = (
                side_parts(model, &pair.slave),
                side_parts(model, &pair.master),
            );
            let scale = if pair.two_pass { 0.5 } else { 1.0 };
            let setup = PassSetup {
                stiffness: pair.penalty_kpa_per_mm * scale,
                smoothing: pair.smoothing_mm,
                radius: pair.search_radius_mm,
                depth_limit: pair.depth_limit_mm,
                points: pair.slave_points,
                mu: pair.friction,
                augmentation_tol: pair.augmentation_tol_mm.max(0.0),
            };
            passes.push(Pass::new(
                c,
                &slave,
                (&master, &master_parts),
                positions,
                &setup,
            ));
            if pair.two_pass {
                passes.push(Pass::new(
                    c,
                    &master,
                    (&slave, &slave_parts),
                    positions,
                    &setup,
                ));
            }
        }
        let mut set = Self { passes };
        // any reference penetration within the search radius is interference
        let x0 = vec![0.0; 3 * positions.len()];
        let mut interference: Vec<Vec<f64>> = set
            .passes
            .iter()
            .map(|p| vec![0.0; p.points.len()])
            .collect();
        for (pass, slot) in set.passes.iter().zip(&mut interference) {
            pass.for_each_touch(
                positions,
                &x0,
                |_| pass.radius,
                |i, _, xa, xm| {
                    if let Some((g, _)) = project(&pass.points[i].at(xa), xm) {
                        slot[i] = (-g).max(0.0);
                    }
                },
            );
        }
        for (pass, a) in set.passes.iter_mut().zip(interference) {
            pass.interference = a;
        }
        Ok(set)
    }

    pub fn is_empty(&self) -> bool {
        self.passes.is_empty()
    }

    /// The unknowns each slave group may couple to, for the pattern: its slave nodes with
    /// every master node of its candidates (the master triangles' own nodes are coupled by
    /// their elements).
    pub fn couplings(&self) -> Vec<[usize; COUPLING]> {
        let mut out = Vec::new();
        let mut masters = Vec::new();
        for pass in &self.passes {
            for (g, s) in pass.group_nodes.iter().enumerate() {
                masters.clear();
                masters.extend(
                    pass.candidates[pass.ptr[g]..pass.ptr[g + 1]]
                        .iter()
                        .flatten(),
                );
                masters.sort_unstable();
                masters.dedup();
                for &m in &masters {
                    let nodes = [s[0], s[1], s[2], m];
                    out.push(std::array::from_fn(|d| 3 * nodes[d / 3] + d % 3));
                }
            }
        }
        out
    }

    /// Adds the penalty of every touching slave point at state `x`, pseudo-time `t`;
    /// returns the energy.
    pub fn contribution(
        &self,
        positions: &[[f64; 3]],
        x: &[f64],
        t: f64,
        sink: &mut BlockSink,
    ) -> f64 {
        let mut energy = 0.0;
        let left = interference_left(t);
        for pass in &self.passes {
            pass.for_each_touch(
                positions,
                x,
                |i| pass.depth(i),
                |i, k, xa, xm| {
                    let p = &pass.points[i];
                    if let Some(c) = blended_point_response(xa, &p.shape, xm, &pass.law(i, left)) {
                        let m = pass.candidates[k];
                        energy += c.energy;
                        let nodes = [p.nodes[0], p.nodes[1], p.nodes[2], m[0], m[1], m[2]];
                        let g: [usize; POINT_NDOF] =
                            std::array::from_fn(|d| 3 * nodes[d / 3] + d % 3);
                        sink.add(&g, &c.residual, &c.tangent);
                    }
                },
            );
            pass.for_each_stick(positions, x, |i, k, c| {
                let (p, m) = (&pass.points[i], pass.candidates[k]);
                energy += c.energy;
                let nodes = [p.nodes[0], p.nodes[1], p.nodes[2], m[0], m[1], m[2]];
                let g: [usize; POINT_NDOF] = std::array::from_fn(|d| 3 * nodes[d / 3] + d % 3);
                sink.add(&g, &c.residual, &c.tangent);
            });
        }
        energy
    }

    /// The friction anchors of every pass (to go back to when an increment is cut back).
    pub fn friction_state(&self) -> FrictionState {
        FrictionState(self.passes.iter().map(|p| p.stick.clone()).collect())
    }

    /// One Uzawa step of the augmented Lagrangian at state `x`, pseudo-time `t`, for the
    /// passes with an augmentation tolerance (`None` when none has one). When every pass's
    /// deepest carried penetration is within its tolerance nothing changes
    /// ([`Uzawa::Within`]); otherwise every point's multiplier becomes its penalty force
    /// there, `lambda <- max(0, lambda + k h)` (kept as a penetration, `s <- max(0, s + h)`,
    /// `h` the point's penetration beyond its allowed interference), a point that touches
    /// nothing drops its multiplier, and the multipliers the state was solved with are
    /// returned ([`Uzawa::Updated`]) to go back to with [`ContactSet::set_multipliers`].
    pub fn augment(&mut self, positions: &[[f64; 3]], x: &[f64], t: f64) -> Option<Uzawa> {
        let left = interference_left(t);
        let mut deepest: Option<f64> = None;
        let mut within = true;
        // per augmented pass and point: the smallest gap of its touches (with its present
        // multiplier), or infinity where it touches nothing
        let mut gaps: Vec<(usize, Vec<f64>)> = Vec::new();
        for (q, pass) in self.passes.iter().enumerate() {
            if pass.augmentation_tol <= 0.0 {
                continue;
            }
            let n = pass.points.len();
            // how much of the contact each point carries: the touches' edge weights, 1
            // inside the master, fading past a free edge
            let (mut gap, mut weight) = (vec![f64::INFINITY; n], vec![0.0f64; n]);
            pass.for_each_touch(
                positions,
                x,
                |i| pass.depth(i),
                |i, _, xa, xm| {
                    let law = pass.law(i, left);
                    let Some((g, l)) = project(&pass.points[i].at(xa), xm) else {
                        return;
                    };
                    // the reported gap carries the allowance: g + a = g_true + a_i - s
                    let g = g + law.allowance;
                    if law.law(-g).is_some() {
                        gap[i] = gap[i].min(g);
                        weight[i] += edge_weight(l.iter().copied().fold(f64::INFINITY, f64::min));
                    }
                },
            );
            // the penetration that counts is the carried one: a point hanging past a free
            // edge (a band's rim) is let go by design, not a contact to close
            let worst = (0..n)
                .filter(|&i| gap[i].is_finite())
                .map(|i| weight[i].min(1.0) * (-gap[i] - pass.shift[i]))
                .fold(0.0f64, f64::max);
            within &= worst <= pass.augmentation_tol;
            deepest = Some(deepest.map_or(worst, |d: f64| d.max(worst)));
            gaps.push((q, gap));
        }
        let deepest = deepest?;
        if within {
            return Some(Uzawa::Within { deepest });
        }
        let previous = self.multipliers();
        for (q, gap) in gaps {
            for (s, g) in self.passes[q].shift.iter_mut().zip(gap) {
                *s = if g.is_finite() { (-g).max(0.0) } else { 0.0 };
            }
        }
        Some(Uzawa::Updated { deepest, previous })
    }

    /// The multipliers of every pass (see [`ContactSet::augment`]).
    fn multipliers(&self) -> Vec<Vec<f64>> {
        self.passes.iter().map(|p| p.shift.clone()).collect()
    }

    pub fn set_multipliers(&mut self, m: Vec<Vec<f64>>) {
        for (p, s) in self.passes.iter_mut().zip(m) {
            p.shift = s;
        }
    }

    /// Goes back to anchors taken by [`ContactSet::friction_state`].
    pub fn restore(&mut self, state: FrictionState) {
        for (p, s) in self.passes.iter_mut().zip(state.0) {
            p.stick = s;
        }
    }

    /// Ends an increment converged at state `x`, pseudo-time `t`, for friction: every
    /// touching point is anchored on the master triangle it presses on most, where it
    /// stuck or, when its slip passed `mu F_N / k`, where the return to the slip surface
    /// leaves it (Eq. 7); its normal force and that triangle's normal are recorded for the
    /// next increment. A point that let go forgets its anchor. Returns how much the normal
    /// forces changed from those the increment was solved with: `sum |F_N - F_N,old|` over
    /// `sum F_N` (0 without friction).
    pub fn commit(&mut self, positions: &[[f64; 3]], x: &[f64], t: f64) -> f64 {
        self.update_friction(positions, x, t, true)
    }

    /// The staggering within an increment: the normal force of every anchored point becomes
    /// that of state `x` (its anchor and slip plane those of the increment's start), and a
    /// point that touches for the first time is anchored where it is. Returns the relative
    /// change of the normal forces, as [`ContactSet::commit`].
    pub fn refresh_normal_forces(&mut self, positions: &[[f64; 3]], x: &[f64], t: f64) -> f64 {
        self.update_friction(positions, x, t, false)
    }

    fn update_friction(
        &mut self,
        positions: &[[f64; 3]],
        x: &[f64],
        t: f64,
        return_map: bool,
    ) -> f64 {
        let left = interference_left(t);
        let (mut changed, mut total) = (0.0, 0.0);
        for pass in self.passes.iter_mut().filter(|p| p.mu > 0.0) {
            let n = pass.points.len();
            // per point: total normal force and the candidate carrying most of it
            let mut normal = vec![0.0f64; n];
            let mut best: Vec<(f64, usize)> = vec![(0.0, usize::MAX); n];
            pass.for_each_touch(
                positions,
                x,
                |i| pass.depth(i),
                |i, k, xa, xm| {
                    let p = &pass.points[i];
                    if let Some(c) = blended_point_response(xa, &p.shape, xm, &pass.law(i, left)) {
                        let f = (0..3).fold(Vector3::zeros(), |acc, a| {
                            acc + Vector3::new(
                                c.residual[3 * a],
                                c.residual[3 * a + 1],
                                c.residual[3 * a + 2],
                            )
                        });
                        let f = f.norm();
                        normal[i] += f;
                        if f > best[i].0 {
                            best[i] = (f, k);
                        }
                    }
                },
            );
            let mut next = vec![None; n];
            for i in 0..n {
                let old = pass.stick[i].map_or(0.0, |(_, f)| f.normal_force);
                changed += (normal[i] - old).abs();
                total += normal[i];
                let (_, k) = best[i];
                if normal[i] <= 0.0 || k == usize::MAX {
                    continue;
                }
                if let (false, Some((k0, f))) = (return_map, pass.stick[i]) {
                    next[i] = Some((
                        k0,
                        Friction {
                            normal_force: normal[i],
                            ..f
                        },
                    ));
                    continue;
                }
                let p = &pass.points[i];
                let xa = p.nodes.map(|m| current_position(positions, x, m));
                let xp = p.at(&xa);
                // where the point is held now: its old anchor, returned onto the slip
                // surface when it slipped; a new contact holds where it is
                let held = match pass.stick[i] {
                    Some((k0, f)) => {
                        let xm = pass.candidates[k0].map(|m| current_position(positions, x, m));
                        let anchor: Vector3<f64> = (0..3).map(|j| xm[j] * f.anchor[j]).sum();
                        let s = (xp - anchor) - f.normal * f.normal.dot(&(xp - anchor));
                        let sc = f.mu * f.normal_force / f.k;
                        if s.norm() > sc {
                            anchor + s * (1.0 - sc / s.norm())
                        } else {
                            anchor
                        }
                    }
                    None => xp,
                };
                let xm = pass.candidates[k].map(|m| current_position(positions, x, m));
                let Some((_, bary)) = project(&held, &xm) else {
                    continue;
                };
                let nrm = (xm[1] - xm[0]).cross(&(xm[2] - xm[0])).normalize();
                next[i] = Some((
                    k,
                    Friction {
                        mu: pass.mu,
                        k: pass.penalty[i],
                        normal_force: normal[i],
                        anchor: bary,
                        normal: nrm,
                    },
                ));
            }
            pass.stick = next;
        }
        if total > 0.0 {
            changed / total
        } else {
            0.0
        }
    }

    /// Every slave node in contact at state `x`, pseudo-time `t`: its pressure (the normal
    /// force its points put on it over its current tributary area), penetration and force.
    pub fn touches(&self, positions: &[[f64; 3]], x: &[f64], t: f64) -> Vec<NodeTouch> {
        let left = interference_left(t);
        let mut out = Vec::new();
        for pass in &self.passes {
            let n = pass.slaves.len();
            let area = tributary_areas(&pass.slave_triangles, n, |i| {
                current_position(positions, x, pass.slaves[i])
            });
            // per slave node: force, deepest penetration, and the part of its largest share
            let mut force = vec![Vector3::zeros(); n];
            let mut depth = vec![0.0f64; n];
            let mut part: Vec<(f64, Option<usize>)> = vec![(0.0, None); n];
            let mut touched = vec![false; n];
            let mut shear = vec![Vector3::zeros(); n];
            pass.for_each_stick(positions, x, |i, _, c| {
                let sp = &pass.points[i];
                for a in 0..3 {
                    if sp.shape[a] != 0.0 {
                        let f = Vector3::new(
                            c.residual[3 * a],
                            c.residual[3 * a + 1],
                            c.residual[3 * a + 2],
                        );
                        shear[pass.point_slaves[i][a]] -= f;
                    }
                }
            });
            pass.for_each_touch(
                positions,
                x,
                |i| pass.depth(i),
                |i, k, xa, xm| {
                    let sp = &pass.points[i];
                    if let Some(c) = blended_point_response(xa, &sp.shape, xm, &pass.law(i, left)) {
                        for a in 0..3 {
                            if sp.shape[a] == 0.0 {
                                continue;
                            }
                            let s = pass.point_slaves[i][a];
                            let f = -Vector3::new(
                                c.residual[3 * a],
                                c.residual[3 * a + 1],
                                c.residual[3 * a + 2],
                            );
                            force[s] += f;
                            // the true penetration (the gap carries the multiplier)
                            depth[s] = depth[s].max(-c.gap - pass.shift[i]);
                            touched[s] = true;
                            if f.norm() >= part[s].0 {
                                part[s] = (f.norm(), pass.parts[k]);
                            }
                        }
                    }
                },
            );
            for s in (0..n).filter(|&s| touched[s]) {
                let per_area = |f: f64| if area[s] > 0.0 { f / area[s] } else { 0.0 };
                let f = force[s] + shear[s];
                out.push(NodeTouch {
                    pair: pass.pair,
                    node: pass.slaves[s],
                    pressure_kpa: per_area(force[s].norm()),
                    shear_kpa: per_area(shear[s].norm()),
                    penetration_mm: depth[s],
                    force_mn: [f[0], f[1], f[2]],
                    master_part: part[s].1,
                });
            }
        }
        out
    }
}

/// The fraction of a point's reference interference still allowed at pseudo-time `t`.
fn interference_left(t: f64) -> f64 {
    (1.0 - t).clamp(0.0, 1.0)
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

/// What a pass is built with.
struct PassSetup {
    stiffness: f64,
    smoothing: f64,
    radius: f64,
    depth_limit: f64,
    points: SlavePoints,
    mu: f64,
    augmentation_tol: f64,
}

/// Barycentric shape values and area fractions of the centroids of the `n x n`
/// sub-triangles of a triangle.
fn facet_points(n: usize) -> Vec<[f64; 3]> {
    let h = 1.0 / n as f64;
    let mut out = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n - i {
            let (u, v) = ((i as f64 + 1.0 / 3.0) * h, (j as f64 + 1.0 / 3.0) * h);
            out.push([1.0 - u - v, u, v]);
            if i + j + 1 < n {
                let (u, v) = ((i as f64 + 2.0 / 3.0) * h, (j as f64 + 2.0 / 3.0) * h);
                out.push([1.0 - u - v, u, v]);
            }
        }
    }
    out
}

impl SlavePoint {
    /// `x_p` from the positions `xa` of its facet's nodes.
    fn at(&self, xa: &[Vector3<f64>; 3]) -> Vector3<f64> {
        (0..3).map(|a| xa[a] * self.shape[a]).sum()
    }
}

impl Pass {
    /// How deep point `i` may be behind a master plane and still touch it.
    fn depth(&self, i: usize) -> f64 {
        self.depth_limit + self.interference[i]
    }

    /// Calls `f(point, candidate index, x_a, x_m)` for each slave point's partners at state
    /// `x`: the candidates it projects into or near (barycentric coordinates above
    /// `-EDGE_BLEND`) whose plane it has crossed by less than `depth(point)`, or approaches
    /// within the smoothing (plus its augmented multiplier). `x_a` are the positions of the
    /// point's facet nodes.
    fn for_each_touch<D, F>(&self, positions: &[[f64; 3]], x: &[f64], depth: D, mut f: F)
    where
        D: Fn(usize) -> f64,
        F: FnMut(usize, usize, &[Vector3<f64>; 3], &[Vector3<f64>; 3]),
    {
        for (i, point) in self.points.iter().enumerate() {
            let xa = point.nodes.map(|n| current_position(positions, x, n));
            let xp = point.at(&xa);
            let g0 = point.group;
            for k in self.ptr[g0]..self.ptr[g0 + 1] {
                let xm = self.candidates[k].map(|n| current_position(positions, x, n));
                let Some((g, l)) = project(&xp, &xm) else {
                    continue;
                };
                // a point with an augmented multiplier presses until it is that far off
                let reach = self.smoothing + self.shift[i];
                if l.iter().all(|&v| v > -EDGE_BLEND) && g <= reach && g > -depth(i) {
                    f(i, k, &xa, &xm);
                }
            }
        }
    }

    /// Calls `f(point, candidate, response)` with the friction response of every point
    /// anchored at the last converged state.
    fn for_each_stick<F>(&self, positions: &[[f64; 3]], x: &[f64], mut f: F)
    where
        F: FnMut(usize, usize, &super::segment::PointResponse),
    {
        for (i, stick) in self.stick.iter().enumerate() {
            let Some((k, fr)) = stick else { continue };
            let p = &self.points[i];
            let xa = p.nodes.map(|n| current_position(positions, x, n));
            let xm = self.candidates[*k].map(|n| current_position(positions, x, n));
            if let Some(c) = friction_response(&xa, &p.shape, &xm, fr) {
                f(i, *k, &c);
            }
        }
    }

    /// The penalty law of point `i` with the fraction `left` of its interference still
    /// allowed.
    fn law(&self, i: usize, left: f64) -> Penalty {
        Penalty {
            k: self.penalty[i],
            allowance: self.interference[i] * left - self.shift[i],
            smoothing: self.smoothing,
        }
    }

    fn new(
        pair: usize,
        slave: &[[usize; 3]],
        (master, master_parts): (&[[usize; 3]], &[Option<usize>]),
        positions: &[[f64; 3]],
        setup: &PassSetup,
    ) -> Self {
        // slave nodes (in order) and their reference tributary areas
        let mut slaves: Vec<usize> = slave.iter().flatten().copied().collect();
        slaves.sort_unstable();
        slaves.dedup();
        let index: std::collections::HashMap<usize, usize> =
            slaves.iter().enumerate().map(|(i, &n)| (n, i)).collect();
        let slave_triangles: Vec<[usize; 3]> = slave.iter().map(|t| t.map(|n| index[&n])).collect();
        let area_of = |t: &[usize; 3]| {
            let p = t.map(|n| Vector3::from(positions[n]));
            0.5 * (p[1] - p[0]).cross(&(p[2] - p[0])).norm()
        };
        // groups (a node or a facet) and their points with reference areas
        let mut group_nodes: Vec<[usize; 3]> = Vec::new();
        let mut points = Vec::new();
        let mut weight = Vec::new();
        match setup.points {
            SlavePoints::Nodes => {
                let area = tributary_areas(&slave_triangles, slaves.len(), |i| {
                    Vector3::from(positions[slaves[i]])
                });
                for (g, (&s, &a)) in slaves.iter().zip(&area).enumerate() {
                    group_nodes.push([s; 3]);
                    points.push(SlavePoint {
                        nodes: [s; 3],
                        shape: [1.0, 0.0, 0.0],
                        group: g,
                    });
                    weight.push(a);
                }
            }
            SlavePoints::Facets(n) => {
                let rule = facet_points(n);
                for (g, t) in slave.iter().enumerate() {
                    group_nodes.push(*t);
                    let a = area_of(t) / rule.len() as f64;
                    for shape in &rule {
                        points.push(SlavePoint {
                            nodes: *t,
                            shape: *shape,
                            group: g,
                        });
                        weight.push(a);
                    }
                }
            }
        }
        let boxes: Vec<ItemBox> = master
            .iter()
            .enumerate()
            .map(|(i, t)| ItemBox::around(i, &t.map(|n| positions[n]), setup.radius))
            .collect();
        let tree = RTree::bulk_load(boxes);
        let mut ptr = vec![0];
        let mut candidates = Vec::new();
        let mut parts = Vec::new();
        for s in &group_nodes {
            let pts = s.map(|n| positions[n]);
            let lo = [0, 1, 2].map(|k| pts.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min));
            let hi = [0, 1, 2].map(|k| pts.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max));
            let mut found: Vec<usize> = tree
                .locate_in_envelope_intersecting(AABB::from_corners(lo, hi))
                .map(|b| b.item)
                .filter(|&t| !master[t].iter().any(|m| s.contains(m)))
                .collect();
            found.sort_unstable();
            candidates.extend(found.iter().map(|&t| master[t]));
            parts.extend(found.iter().map(|&t| master_parts[t]));
            ptr.push(candidates.len());
        }
        let point_slaves = points.iter().map(|p| p.nodes.map(|n| index[&n])).collect();
        let n_points = points.len();
        let mu = setup.mu;
        Self {
            pair,
            penalty: weight.iter().map(|w| setup.stiffness * w).collect(),
            points,
            slaves,
            slave_triangles,
            point_slaves,
            depth_limit: setup.depth_limit,
            smoothing: setup.smoothing,
            radius: setup.radius,
            interference: vec![0.0; n_points],
            shift: vec![0.0; n_points],
            augmentation_tol: setup.augmentation_tol,
            mu,
            stick: vec![None; n_points],
            ptr,
            candidates,
            parts,
            group_nodes,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::facet_points;

    #[test]
    fn facet_points_cover_the_triangle_evenly() {
        for n in 1..=4 {
            let p = facet_points(n);
            assert_eq!(p.len(), n * n);
            // the centroid rule integrates linear functions exactly: the mean is the centroid
            for k in 0..3 {
                let m = p.iter().map(|s| s[k]).sum::<f64>() / p.len() as f64;
                assert!((m - 1.0 / 3.0).abs() < 1e-12, "n {n}: {m}");
            }
            assert!(p.iter().flatten().all(|&v| v > 0.0));
        }
    }
}
