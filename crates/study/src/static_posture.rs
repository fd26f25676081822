//! The `static` job: a posture under gravity (and any prescribed displacements or surface
//! loads), solved to equilibrium, reported as landmark displacements and solver statistics.

use super::landmarks::landmark_displacement;
use mammasim_fe::post::{element_fields, ElementFields};
use mammasim_fe::solver::{
    solve_static_from, Observer, SolveError, StaticOptions, StaticSolution, Timings,
};
use mammasim_fe::Model;
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Instant;

/// What a posture solve needs besides its model: the solver's options and the landmarks to
/// report.
#[derive(Debug, Clone, Default)]
pub struct PostureSettings {
    pub solver: StaticOptions,
    /// Landmarks to report: one-node sets or named points of the mesh (checked by the caller).
    pub landmarks: Vec<String>,
}

#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct LandmarkResult {
    pub initial_mm: [f64; 3],
    pub displacement_mm: [f64; 3],
    pub final_mm: [f64; 3],
    pub distance_mm: f64,
}

/// The result document of a `static` job (`result.json`).
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct StaticReport {
    pub status: &'static str,
    pub element: &'static str,
    pub landmarks: BTreeMap<String, LandmarkResult>,
    pub max_displacement_mm: f64,
    /// Largest element von Mises stress, kPa.
    pub max_von_mises_kpa: f64,
    pub newton_iterations: usize,
    pub increments: usize,
    pub cutbacks: usize,
    pub equations: usize,
    pub factorization: mammasim_fe::linear::Factorization,
    pub wall_s: f64,
    pub timings: Timings,
    pub nodes: usize,
    pub tets: usize,
    /// Reaction force (mN) on each constrained set.
    pub reactions_mn: BTreeMap<String, [f64; 3]>,
    /// Each rigid plate: force on the body, nodes in contact, deepest penetration.
    pub plates: Vec<super::compression::PlateReport>,
    /// Smallest element volume ratio J (at the centroids); > 0 means nothing inverted.
    pub min_jacobian: f64,
    pub warnings: Vec<String>,
    pub log: Vec<mammasim_fe::solver::IterationRecord>,
}

/// Everything a static job produces: the report (`result.json`), the nodal solution, the
/// model it solved and the element fields (stress, energy) for output.
pub struct StaticOutcome {
    pub report: StaticReport,
    pub solution: StaticSolution,
    pub model: Model,
    pub fields: ElementFields,
}

/// Solves the posture of `model` and reports it; `warnings` (from building the model) go
/// into the report, `start` is when the job began.
pub fn run_static(
    model: Model,
    settings: &PostureSettings,
    warnings: Vec<String>,
    start: Instant,
    observer: &dyn Observer,
) -> Result<StaticOutcome, SolveError> {
    run_static_from(model, None, settings, warnings, start, observer)
}

/// [`run_static`] with Newton started from `initial` (all unknowns; see
/// [`mammasim_fe::solver::solve_static_from`]).
pub fn run_static_from(
    model: Model,
    initial: Option<&[f64]>,
    settings: &PostureSettings,
    mut warnings: Vec<String>,
    start: Instant,
    observer: &dyn Observer,
) -> Result<StaticOutcome, SolveError> {
    let span = tracing::info_span!("static", tets = model.mesh.n_tets());
    let _guard = span.enter();
    let sol = solve_static_from(&model, &settings.solver, initial, observer)?;
    if sol.stabilization_left > 0.0 {
        warnings.push(format!(
            "the stabilization could not be removed entirely: springs of {:.1e} mu h per node \
             are left; without them the residual is {:.1e} of a load increment's",
            sol.stabilization_left * settings.solver.stabilization,
            sol.unstabilized_residual
        ));
    }
    let mesh = &model.mesh;
    let mut landmarks = BTreeMap::new();
    for name in &settings.landmarks {
        if let Some((x0, u)) = landmark_displacement(mesh, &sol.displacement, name) {
            let fin = [x0[0] + u[0], x0[1] + u[1], x0[2] + u[2]];
            landmarks.insert(
                name.clone(),
                LandmarkResult {
                    initial_mm: x0,
                    displacement_mm: u,
                    final_mm: fin,
                    distance_mm: (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt(),
                },
            );
        }
    }
    let max_displacement_mm = sol
        .displacement
        .iter()
        .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
        .fold(0.0, f64::max);
    let fields = element_fields(&model, &sol.displacement, sol.element_pressure.as_deref());
    let max_von_mises_kpa = fields.von_mises_kpa.iter().copied().fold(0.0, f64::max);
    let min_jacobian = fields
        .jacobian
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let plates = super::compression::plate_reports(&model, &sol.state);
    let mut reactions_mn = BTreeMap::new();
    for (c, r) in model.constraints.iter().zip(&sol.reactions_mn) {
        let e = reactions_mn.entry(c.name.clone()).or_insert([0.0; 3]);
        for k in 0..3 {
            e[k] += r[k];
        }
    }
    let report = StaticReport {
        status: "converged",
        element: model.formulation.name(),
        landmarks,
        max_displacement_mm,
        max_von_mises_kpa,
        newton_iterations: sol.newton_iterations,
        increments: sol.increments,
        cutbacks: sol.cutbacks,
        equations: sol.equations,
        factorization: sol.factorization,
        wall_s: start.elapsed().as_secs_f64(),
        timings: sol.timings.clone(),
        nodes: mesh.n_nodes(),
        tets: mesh.n_tets(),
        reactions_mn,
        plates,
        min_jacobian,
        warnings,
        log: sol.log.clone(),
    };
    Ok(StaticOutcome {
        report,
        solution: sol,
        model,
        fields,
    })
}
