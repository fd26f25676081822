//! Every test that solves something sizeable, in one binary: cargo runs test binaries one
//! after another, libtest runs the tests of one binary side by side, so the long solves
//! (calibrations, the lesion table, the NiftySim case, the examples) share the machine's cores
//! instead of queueing.

#[path = "../common/mod.rs"]
mod common;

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
