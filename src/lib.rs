//! mammasim: nonlinear finite-element simulation of the human breast.
//!
//! `fe` is the pure numeric core, `study` the workflows of the papers built on it, `jobs`
//! the experiment definitions, `io` file formats. See ARCHITECTURE.md.

pub mod fe;
pub mod io;
pub mod jobs;
pub mod study;
