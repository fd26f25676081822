//! The result documents of the `dynamic` and `calibrate` kinds.

use mammasim_study::calibrate::CalibrationReport;
use mammasim_study::lean::NippleState;
use mammasim_study::trace_processing::ProcessedLean;
use mammasim_study::unloaded::UnloadReport;
use mammasim_study::walking::WalkingReport;
use serde::Serialize;

/// The result document of a `dynamic` job.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct DynamicReport {
    pub alpha: f64,
    pub tets: usize,
    pub nodes: usize,
    pub unload: UnloadReport,
    pub warnings: Vec<String>,
    #[serde(flatten)]
    pub motion: MotionReport,
    pub wall_s: f64,
}

#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
#[serde(tag = "motion", rename_all = "snake_case")]
pub enum MotionReport {
    Walking { walking: WalkingReport },
    Lean(Box<LeanReport>),
}

#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct LeanReport {
    pub times_s: Vec<f64>,
    pub theta_deg: Vec<f64>,
    pub nipple_distance_mm: Vec<f64>,
    pub dl_fem_pct: Vec<f64>,
    pub experiment: Option<ProcessedLean>,
    pub nipples: Vec<NippleState>,
    pub steps: usize,
    pub newton_iterations: usize,
    pub factorizations: usize,
    pub solve_s: f64,
    pub timings: mammasim_fe::solver::Timings,
}

/// The result document of a `calibrate` job: the calibration (seed 000's Tables 2–3, the
/// interval of alpha) and, when asked for, the walking predicted with the calibrated material.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct CalibrateReport {
    #[serde(flatten)]
    pub calibration: CalibrationReport,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub walking: Option<WalkingReport>,
}
