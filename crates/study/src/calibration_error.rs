//! Why a calibration (or one of its evaluations) failed.

use super::lean::LeanError;
use super::search::SearchError;
use super::trace_processing::TraceProcessingError;

#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    #[error(transparent)]
    Lean(#[from] LeanError),
    #[error(transparent)]
    Search(#[from] SearchError),
    #[error("experiment: {0}")]
    Trace(#[from] TraceProcessingError),
    #[error("{0}")]
    Invalid(String),
    /// Stopped by its job's cancellation while its evaluations ran elsewhere.
    #[error("cancelled")]
    Cancelled,
    /// An evaluation that ran elsewhere failed (its key and its reason).
    #[error("evaluation {key} failed: {reason}")]
    Evaluation { key: String, reason: String },
}
