//! Breast compression between rigid plates (seed 002 §2.3; the MRI-biopsy and mammography
//! set-up): the static solve of a model that carries its plates, and what a planner reads off
//! it: the force on each plate, the nodes in contact, the deepest penetration (a check of the
//! penalty), the smallest element volume ratio (no inverted element) and, against a reference
//! solution of the same mesh, the RMS and largest nodal distance.

use mammasim_fe::post::element_fields;
use mammasim_fe::rigid_plate::{current_positions, RigidPlate};
use mammasim_fe::solver::{solve_static, Observer, SolveError, StaticOptions, Timings};
use mammasim_fe::Model;
use nalgebra::Vector3;
use serde::Serialize;

/// What one plate does at the end of the compression.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct PlateReport {
    pub name: String,
    /// Force of the plate on the breast, mN.
    pub force_mn: [f64; 3],
    pub nodes_in_contact: usize,
    pub max_penetration_mm: f64,
    /// Plate travel at the end, mm.
    pub travel_mm: [f64; 3],
}

#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct CompressionReport {
    /// Nodal displacement, mm.
    pub displacement: Vec<[f64; 3]>,
    pub plates: Vec<PlateReport>,
    /// Smallest element volume ratio J at the centroids (> 0: nothing inverted).
    pub min_jacobian: f64,
    pub increments: usize,
    pub cutbacks: usize,
    pub newton_iterations: usize,
    pub equations: usize,
    pub timings: Timings,
}

/// RMS and largest distance between two node lists of the same mesh, mm, and the node of the
/// largest.
#[derive(Debug, Clone, Copy, Serialize, schemars::JsonSchema)]
pub struct NodalDistance {
    pub rms_mm: f64,
    pub max_mm: f64,
    pub max_node: usize,
}

/// Distance between corresponding nodes of `a` and `b` (as many as the shorter list).
pub fn nodal_distance(a: &[[f64; 3]], b: &[[f64; 3]]) -> NodalDistance {
    let (mut sum, mut max, mut at) = (0.0, 0.0, 0);
    let n = a.len().min(b.len());
    for i in 0..n {
        let d = (Vector3::from(a[i]) - Vector3::from(b[i])).norm();
        sum += d * d;
        if d > max {
            max = d;
            at = i;
        }
    }
    NodalDistance {
        rms_mm: (sum / n.max(1) as f64).sqrt(),
        max_mm: max,
        max_node: at,
    }
}

/// One plate at one converged increment: how far it has moved and how hard it pushes (the
/// force against travel curve of a compression).
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct PlateSample {
    pub name: String,
    /// Load fraction of the increment (`1` at the full travel).
    pub t: f64,
    /// Distance the plate has moved from its starting place, mm.
    pub travel_mm: f64,
    /// Size of the plate's force on the breast, N.
    pub force_n: f64,
    pub nodes_in_contact: usize,
}

/// Each of `plates` at pseudo-time `t` against the body at `positions` (mm).
pub fn plate_samples(
    plates: &[RigidPlate],
    positions: &[Vector3<f64>],
    t: f64,
) -> Vec<PlateSample> {
    plates
        .iter()
        .map(|p| {
            let (force_mn, nodes_in_contact, _) = p.reaction(positions, t);
            PlateSample {
                name: p.name.clone(),
                t,
                travel_mm: (p.position(t) - Vector3::from(p.point_mm)).norm(),
                force_n: Vector3::from(force_mn).norm() / 1000.0,
                nodes_in_contact,
            }
        })
        .collect()
}

/// Current node positions: reference `nodes` plus nodal `displacement`, mm.
pub fn deformed_positions(nodes: &[[f64; 3]], displacement: &[[f64; 3]]) -> Vec<Vector3<f64>> {
    nodes
        .iter()
        .zip(displacement)
        .map(|(x, u)| Vector3::from(*x) + Vector3::from(*u))
        .collect()
}

/// What every plate of `model` does at the end of the load path, for the solver's state `x`
/// (the displacement of every displacement node: for the quadratic element the edge nodes
/// too, which carry most of a quadratic face's contact force).
pub fn plate_reports(model: &Model, x: &[f64]) -> Vec<PlateReport> {
    let (plates, reference) = model.solver_plates();
    let positions = current_positions(&reference, x);
    plates
        .iter()
        .map(|p| {
            let (force_mn, nodes_in_contact, max_penetration_mm) = p.reaction(&positions, 1.0);
            let travel = p.position(1.0) - Vector3::from(p.point_mm);
            PlateReport {
                name: p.name.clone(),
                force_mn,
                nodes_in_contact,
                max_penetration_mm,
                travel_mm: travel.into(),
            }
        })
        .collect()
}

/// Solves the compression of `model` (its plates, constraints and gravity ramped together
/// over the pseudo-time) and reports it.
pub fn compress(
    model: &Model,
    opts: &StaticOptions,
    observer: &dyn Observer,
) -> Result<CompressionReport, SolveError> {
    let sol = solve_static(model, opts, observer)?;
    let plates = plate_reports(model, &sol.state);
    let fields = element_fields(model, &sol.displacement, sol.element_pressure.as_deref());
    let min_jacobian = fields
        .jacobian
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    Ok(CompressionReport {
        displacement: sol.displacement,
        plates,
        min_jacobian,
        increments: sol.increments,
        cutbacks: sol.cutbacks,
        newton_iterations: sol.newton_iterations,
        equations: sol.equations,
        timings: sol.timings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nodal_distance_is_rms_and_max() {
        let a = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]];
        let b = [[0.0; 3], [1.0, 3.0, 4.0], [0.0, 0.0, 0.0]];
        let d = nodal_distance(&a, &b);
        assert_eq!(d.max_node, 1);
        assert!((d.max_mm - 5.0).abs() < 1e-12);
        assert!((d.rms_mm - (25.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }
}
