//! Every test that solves something sizeable, in one binary: cargo runs test binaries one
//! after another, libtest runs the tests of one binary side by side, so the long solves
//! (calibrations, the lesion table, the NiftySim case, the examples) share the machine's cores
//! instead of queueing.

#[path = "../common/mod.rs"]
mod common;

/// Solver parallelism for the tests here: one thread (rayon's global pool of one). libtest
/// already runs two of them at a time on the 2 cores; a solver pool of two each put four
/// threads on two cores (measured on two calibration tests side by side: 94 s, against 64 s
/// with one solver thread). Every test calls it first; the first call sets the pool and the
/// others find it set. The service's workers size their own pools (`job_threads`).
pub fn one_solver_thread() {
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global();
}

mod bra_fit;
mod calibration;
mod contact;
mod cooks_membrane;
mod dynamics;
mod element_convergence;
mod embedded;
mod examples;
mod global_tangent;
mod gravity_breast;
mod implant;
mod lesion_compression;
// `a_`: libtest runs a binary's tests in name order, two at a time here; the longest solve
// (the NiftySim case, about 6 minutes) then starts first and the others share the second
// core beside it, instead of it running alone at the end (measured: 749 s for the binary
// in name order).
#[path = "niftysim_case.rs"]
mod a_niftysim_case;
mod patch_test;
mod phantom;
mod solver_failures;
mod thick_sphere;
