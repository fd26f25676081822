//! The solve-time cost model of a compression job, for the clinical budget (seed 002: the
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
//! the MINI assembly of 28.6k tets takes 0.084 s, so `b = 2.9e-6 s`. Contact problems need
//! about 7 iterations per increment and 1.5 increments per requested step (cut-backs),
//! measured on the same case. The estimate is meant to be pessimistic by up to 2x on small
//! meshes (where the factorization is cheaper than `n^2`), never optimistic.

use serde::Serialize;

/// Seconds per squared equation of one factorization.
pub const FACTOR_S_PER_EQ2: f64 = 1.9e-9;
/// Seconds per tet of one assembly.
pub const ASSEMBLY_S_PER_TET: f64 = 2.9e-6;
/// Newton iterations per increment of a contact solve.
pub const ITERATIONS_PER_INCREMENT: f64 = 7.0;
/// Increments per requested load step (cut-backs included).
pub const INCREMENTS_PER_STEP: f64 = 1.5;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CostEstimate {
    pub equations: usize,
    pub tets: usize,
    pub increments: f64,
    pub iterations: f64,
    pub seconds_per_iteration: f64,
    pub minutes: f64,
}

/// The estimated wall time of a static solve with `equations` unknowns on `tets` elements
/// (embedded ones included) in `steps` load steps.
pub fn estimate(equations: usize, tets: usize, steps: usize) -> CostEstimate {
    let n = equations as f64;
    let per_iteration = FACTOR_S_PER_EQ2 * n * n + 2.0 * ASSEMBLY_S_PER_TET * tets as f64;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_model_reproduces_its_calibration_points() {
        // one MINI factorization of the NiftySim breast: 9.3 s measured
        let e = estimate(70_380, 0, 1);
        let fact = e.seconds_per_iteration;
        assert!((fact - 9.3).abs() < 0.3, "{fact}");
        // one assembly of 28.6k tets: 0.084 s measured (two per iteration)
        let a = estimate(0, 28_600, 1).seconds_per_iteration / 2.0;
        assert!((a - 0.084).abs() < 0.005, "{a}");
        // the estimate grows with the steps and the mesh
        assert!(estimate(10_000, 12_500, 40).minutes > estimate(10_000, 12_500, 20).minutes);
        assert!(estimate(20_000, 12_500, 20).minutes > 3.9 * estimate(10_000, 0, 20).minutes);
    }
}
