//! The outputs at the converged state: displacements, pressures, reactions, the embedded
//! bodies' displacements, and the solve's log and statistics.

use super::load_stepping::StaticSolve;
use super::report::StaticSolution;
use super::settling::Settled;
use crate::dofs::DofMap;
use crate::mass_centre::hold_mass_centre;
use crate::model::{Formulation, Model};
use crate::system::System;

impl StaticSolve<'_> {
    /// The solution at the current (converged, settled) state.
    pub(super) fn finish(mut self, settled: Settled) -> StaticSolution {
        let model = self.sys.model;
        // A translation only inertia holds: put the mass centre back (exact when settled: the
        // pin then carries no load; with springs left it carries their small share, in the
        // reactions).
        hold_mass_centre(model, &mut self.current.x);
        // the residual at the converged state: its constrained entries are the reactions
        let residual = &mut self.newton.residual;
        let x = &self.current.x;
        let _ = self
            .sys
            .evaluate(x, &mut self.current.state, 1.0, residual, None);
        let reactions_mn = reactions(model, &self.sys.dofs, residual);
        let displacement = nodal_displacements(model, x);
        let pressure = nodal_pressures(&self.sys, x);
        let element_pressure = element_pressures(&self.sys, x);
        let mut timings = self.newton.timings;
        timings.total_s = self.newton.start.elapsed().as_secs_f64();
        StaticSolution {
            displacement,
            pressure,
            element_pressure,
            reactions_mn,
            embedded_displacement: self.sys.embedded_displacements(x),
            part_displacement: self.sys.part_displacements(x),
            fabric: self.sys.fabric_stresses(x, 1.0),
            contact: self.sys.contact_touches(x, 1.0),
            cavities: self.sys.cavity_states(x, 1.0),
            beam_state: self.sys.beam_states(x),
            beam_forces: self.sys.beam_forces(x),
            log: self.newton.log,
            increments: self.tally.increments,
            cutbacks: self.tally.cutbacks,
            newton_iterations: self.tally.newton_iterations,
            equations: self.sys.dofs.n_eq,
            factorization: self.linear.used(),
            ordering: self.linear.ordering.clone(),
            timings,
            stabilization_left: settled.stabilization_left,
            unstabilized_residual: settled.unstabilized_residual,
            state: self.current.x,
        }
    }
}

/// The reaction force (mN) of each constraint: the residual summed over its node set, on
/// the components it prescribes, and for quadratic elements over the edge nodes both of whose
/// vertices are in the set (they follow the set, see [`crate::dofs`], and carry most of a
/// quadratic face's load).
fn reactions(model: &Model, dofs: &DofMap, residual: &[f64]) -> Vec<[f64; 3]> {
    model
        .constraints
        .iter()
        .map(|c| {
            let nodes = match &dofs.quadratic {
                Some(q) => q.with_edge_nodes(&c.nodes),
                None => c.nodes.clone(),
            };
            let mut r = [0.0; 3];
            for &n in &nodes {
                for k in 0..3 {
                    if c.components[k] {
                        r[k] += residual[3 * n + k];
                    }
                }
            }
            r
        })
        .collect()
}

/// The displacement of each mesh node, mm.
fn nodal_displacements(model: &Model, x: &[f64]) -> Vec<[f64; 3]> {
    (0..model.mesh.n_nodes())
        .map(|n| [x[3 * n], x[3 * n + 1], x[3 * n + 2]])
        .collect()
}

/// The pressure at each node (kPa), the mean of the pressure unknowns at it (one per region
/// meeting there) for the mixed elements; `None` for tet4.
fn nodal_pressures(sys: &System, x: &[f64]) -> Option<Vec<f64>> {
    if sys.model.formulation == Formulation::Tet4 {
        return None;
    }
    let n_nodes = sys.model.mesh.n_nodes();
    let mut p = vec![0.0; n_nodes];
    let mut c = vec![0usize; n_nodes];
    for (i, &n) in sys.dofs.pressure_node.iter().enumerate() {
        p[n] += x[sys.dofs.pressure_dof(i)];
        c[n] += 1;
    }
    Some(
        p.iter()
            .zip(&c)
            .map(|(p, &c)| if c > 0 { p / c as f64 } else { 0.0 })
            .collect(),
    )
}

/// The mean of each tet's four corner pressures (kPa) for the mixed elements; `None` for tet4.
fn element_pressures(sys: &System, x: &[f64]) -> Option<Vec<f64>> {
    (sys.model.formulation != Formulation::Tet4).then(|| {
        sys.dofs
            .tet_pressure
            .iter()
            .map(|ps| ps.iter().map(|&q| x[sys.dofs.pressure_dof(q)]).sum::<f64>() / 4.0)
            .collect()
    })
}
