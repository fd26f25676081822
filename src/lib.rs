//! mammasim: nonlinear finite-element simulation of the human breast.
//!
//! The layers are crates (see ARCHITECTURE.md); this facade re-exports them under their short
//! names for the command line, the integration tests and the benches.

pub use mammasim_fe as fe;
pub use mammasim_io as io;
pub use mammasim_jobs as jobs;
pub use mammasim_service::{api, store};
pub use mammasim_study as study;
