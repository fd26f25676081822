//! mammasim: nonlinear finite-element simulation of the human breast.
//!
//! `fe` is the pure numeric core, `study` the workflows of the papers built on it, `jobs`
//! the experiment definitions, `io` file formats. See ARCHITECTURE.md.

// Numeric kernels index vectors, matrices and node lists by the same loop variables as the
// formulas they transcribe (`for a in 0..4`); iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

pub mod api;
pub mod fe;
pub mod io;
pub mod jobs;
pub mod store;
pub mod study;
