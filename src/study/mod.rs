//! The workflows of the papers, built only on `fe/`: plain structs in, plain structs out.

pub mod landmarks;
pub mod static_posture;

pub use static_posture::{run_static, StaticOutcome, StaticReport, StudyError};
