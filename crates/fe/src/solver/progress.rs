//! What the solver tells its caller while it runs, and how the caller stops it.

/// What the observer is told after each iteration.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
pub struct Progress {
    pub step: usize,
    pub iteration: usize,
    pub t: f64,
    pub residual: f64,
    /// Fraction of the load path completed (accepted increments), 0..1.
    pub fraction: f64,
}

/// Progress reporting and cooperative cancellation.
pub trait Observer: Sync {
    fn progress(&self, _p: &Progress) {}
    /// Called after each accepted increment with its pseudo-time and the state (nodal
    /// displacements first, `3 n + k`, then pressures).
    fn increment_converged(&self, _t: f64, _state: &[f64]) {}
    fn cancelled(&self) -> bool {
        false
    }
}

/// An observer that ignores everything.
pub struct Silent;
impl Observer for Silent {}
