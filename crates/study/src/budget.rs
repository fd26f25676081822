//! The solve-time cost model of a clinical job (compression, implant), for the clinical budget (seed 002: the
//! planner has 30 minutes; the paper's embedded model took 3).
//!
//! A static solve costs, per Newton iteration, one numeric factorization of the tangent and a
//! few assemblies. On the 3D tet meshes here a nested-dissection factorization costs
//! `a n^2` (George 1973: `O(n^2)` flops for a 3D grid of `n` unknowns) and an assembly `b` per
//! tet, so
//!
//! ```text
//! seconds = increments x iterations x (a n_eq^2 + 2 b n_tets)
//! ```
//!
//! with `a`, `b` measured on this machine class (2 cores): the MINI factorization of the
//! NiftySim breast (70,380 equations, 1.1e8 factor entries) takes 9.3 s, so `a = 1.9e-9 s`;
//! the MINI assembly of 28.6k tets takes 0.084 s, so `b = 2.9e-6 s`; the tet4 factorization
//! of the same breast (51,613 equations) takes 1.76 s, so `a = 6.6e-10 s` for displacement
//! elements. Contact problems need about 10 iterations per increment and 1.5 increments per
//! requested step (cut-backs), measured on the same case. The estimate is meant to be pessimistic by up to 2x on small
//! meshes (where the factorization is cheaper than `n^2`), never optimistic.

use mammasim_fe::solver::{Observer, Progress};
use serde::Serialize;
use std::sync::Mutex;
use std::time::Instant;

/// Seconds per squared equation of one factorization (mixed element: four unknowns per
/// vertex couple more densely).
pub const FACTOR_S_PER_EQ2: f64 = 1.9e-9;
/// The same for a displacement-only tangent (tet4): the NiftySim breast's 51,613-equation
/// LL^T/LDL^T (5.3e7 factor entries) takes 1.76 s.
pub const FACTOR_S_PER_EQ2_DISPLACEMENT: f64 = 6.6e-10;
/// Seconds per tet of one assembly.
pub const ASSEMBLY_S_PER_TET: f64 = 2.9e-6;
/// Newton iterations per increment of a contact solve, cut-backs and settling included:
/// conservative (the NiftySim breast now takes 142 over 28 attempted increments; it took 301
/// over 30 before its solver gave up stalled increments early).
pub const ITERATIONS_PER_INCREMENT: f64 = 10.0;
/// Increments per requested load step (cut-backs included).
pub const INCREMENTS_PER_STEP: f64 = 1.5;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct CostEstimate {
    pub equations: usize,
    pub tets: usize,
    pub increments: f64,
    pub iterations: f64,
    pub seconds_per_iteration: f64,
    pub minutes: f64,
}

/// LU of a bordered system (a pocket's pressure beside the MINI unknowns), seconds per
/// squared equation: `benches/implant.rs` at seed 003's size, 71.4 s over 43 factorizations of
/// 91,216 equations.
pub const LU_BORDERED_S_PER_EQ2: f64 = 2.0e-10;

/// The load steps a solve takes: `steps`, or fewer when the largest increment lets the
/// adaptive stepping grow past `1 / steps` (twice `1 / max_increment` covers the growth
/// from a small first increment).
pub fn load_steps(steps: usize, max_increment: Option<f64>) -> usize {
    match max_increment {
        Some(m) if m > 0.0 && m.is_finite() => steps.min((2.0 / m).ceil() as usize),
        _ => steps,
    }
}

/// The estimated wall time of a static solve with `equations` unknowns on `tets` elements
/// (embedded ones included) in `steps` load steps; `mixed`: a displacement-pressure element.
pub fn estimate(equations: usize, tets: usize, steps: usize, mixed: bool) -> CostEstimate {
    let a = if mixed {
        FACTOR_S_PER_EQ2
    } else {
        FACTOR_S_PER_EQ2_DISPLACEMENT
    };
    estimate_with(a, equations, tets, steps)
}

/// [`estimate`] for a system with a cavity's bordered pressure (factored by LU).
pub fn estimate_bordered(equations: usize, tets: usize, steps: usize) -> CostEstimate {
    estimate_with(LU_BORDERED_S_PER_EQ2, equations, tets, steps)
}

/// The estimate with `a` seconds of factorization per squared equation.
fn estimate_with(a: f64, equations: usize, tets: usize, steps: usize) -> CostEstimate {
    let n = equations as f64;
    let per_iteration = a * n * n + 2.0 * ASSEMBLY_S_PER_TET * tets as f64;
    let increments = INCREMENTS_PER_STEP * steps.max(1) as f64;
    let iterations = increments * ITERATIONS_PER_INCREMENT;
    CostEstimate {
        equations,
        tets,
        increments,
        iterations,
        seconds_per_iteration: per_iteration,
        minutes: iterations * per_iteration / 60.0,
    }
}

/// The last converged increment a solve reached: its load fraction, how many increments had
/// converged, and the state (all unknowns, nodal displacements first).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LastIncrement {
    pub t: f64,
    pub increments: usize,
    pub state: Vec<f64>,
}

/// Stops a solve at its wall-clock budget (its `cancelled` turns true) and keeps the last
/// converged increment, so that a stopped job can say how far it got and leave that state.
pub struct BudgetStop<'a> {
    inner: &'a dyn Observer,
    start: Instant,
    budget_s: f64,
    last: Mutex<LastIncrement>,
}

impl<'a> BudgetStop<'a> {
    pub fn new(inner: &'a dyn Observer, start: Instant, budget_s: f64) -> Self {
        Self {
            inner,
            start,
            budget_s,
            last: Mutex::new(LastIncrement::default()),
        }
    }

    /// Past the budget.
    pub fn over(&self) -> bool {
        self.start.elapsed().as_secs_f64() > self.budget_s
    }

    pub fn budget_s(&self) -> f64 {
        self.budget_s
    }

    /// Stopped by the budget, not by the caller's own cancellation.
    pub fn stopped(&self) -> bool {
        self.over() && !self.inner.cancelled()
    }

    pub fn last(&self) -> LastIncrement {
        self.last.lock().map(|l| l.clone()).unwrap_or_default()
    }
}

impl Observer for BudgetStop<'_> {
    fn progress(&self, p: &Progress) {
        self.inner.progress(p)
    }
    fn increment_converged(&self, t: f64, state: &[f64]) {
        if let Ok(mut l) = self.last.lock() {
            l.t = t;
            l.increments += 1;
            l.state.clear();
            l.state.extend_from_slice(state);
        }
        self.inner.increment_converged(t, state)
    }
    fn cancelled(&self) -> bool {
        self.inner.cancelled() || self.over()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_model_reproduces_its_calibration_points() {
        // one MINI factorization of the NiftySim breast: 9.3 s measured
        let e = estimate(70_380, 0, 1, true);
        let fact = e.seconds_per_iteration;
        assert!((fact - 9.3).abs() < 0.3, "{fact}");
        // one assembly of 28.6k tets: 0.084 s measured (two per iteration)
        let a = estimate(0, 28_600, 1, true).seconds_per_iteration / 2.0;
        assert!((a - 0.084).abs() < 0.005, "{a}");
        // one tet4 factorization of the same breast: 1.76 s measured
        let f = estimate(51_613, 0, 1, false).seconds_per_iteration;
        assert!((f - 1.76).abs() < 0.05, "{f}");
        // the whole tet4 NiftySim solve (examples/niftysim_compression.json: 40 steps,
        // increments up to 0.06) took 4.2 min: the estimate is above it, and inside the
        // job's 30-minute budget (the example is accepted)
        let whole = estimate(51_613, 95_865, load_steps(40, Some(0.06)), false).minutes;
        assert!(whole > 4.2 && whole < 30.0, "{whole}");
        // the bordered LU of seed 003's size: 1.66 s per factorization, and the whole
        // benchmark (104.5 s, 43 iterations) below the estimate
        let b = estimate_bordered(91_216, 0, 1).seconds_per_iteration;
        assert!((b - 1.66).abs() < 0.05, "{b}");
        let whole = estimate_bordered(91_216, 123_936, 10).minutes;
        assert!(whole > 104.5 / 60.0 && whole < 30.0, "{whole}");
        // the estimate grows with the steps and the mesh
        let e = |n, t, s| estimate(n, t, s, true).minutes;
        assert!(e(10_000, 12_500, 40) > e(10_000, 12_500, 20));
        assert!(e(20_000, 12_500, 20) > 3.9 * e(10_000, 0, 20));
    }
}
