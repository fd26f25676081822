//! The workflows of the papers, built only on `fe/`: plain structs in, plain structs out.

// Numeric kernels index vectors, matrices and node lists by the same loop variables as the
// formulas they transcribe (`for a in 0..4`); iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

pub mod body_frame;
pub mod bra_fit;
pub mod bra_upload;
pub mod budget;
pub mod calibrate;
pub mod calibration_error;
pub mod compression;
pub mod drive_sensitivity;
pub mod evaluations;
pub mod field_error;
pub mod implant;
pub mod implant_shape;
pub mod landmarks;
pub mod lean;
pub mod lesion;
pub mod lesion_compression;
pub mod lesion_surface;
pub mod search;
mod share;
pub mod static_posture;
pub mod surface_comparison;
pub mod target_surface;
pub mod trace_processing;
pub mod twin;
pub mod uncertainty;
pub mod unloaded;
pub mod walking;

pub use field_error::FieldError;
pub use static_posture::{run_static, PostureSettings, StaticOutcome, StaticReport};
