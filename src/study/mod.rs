//! The workflows of the papers, built only on `fe/`: plain structs in, plain structs out.

pub mod body_frame;
pub mod budget;
pub mod calibrate;
pub mod compression;
pub mod landmarks;
pub mod lean;
pub mod lesion;
pub mod lesion_compression;
pub mod lesion_surface;
pub mod search;
pub mod static_posture;
pub mod target_surface;
pub mod trace_processing;
pub mod twin;
pub mod uncertainty;
pub mod unloaded;
pub mod walking;

pub use static_posture::{run_static, StaticOutcome, StaticReport, StudyError};
