//! One solve's progress as its share of a job made of several (a calibration's
//! evaluations, an implant's two stages): the fraction runs over the whole job.

use mammasim_fe::solver::{Observer, Progress};
use std::sync::Mutex;

/// Maps the progress of one of `total` solves into the progress of the whole job.
pub(crate) struct Share<'a> {
    inner: &'a dyn Observer,
    done: Mutex<f64>,
    total: f64,
}

impl<'a> Share<'a> {
    pub(crate) fn new(inner: &'a dyn Observer, total: usize) -> Self {
        Self {
            inner,
            done: Mutex::new(0.0),
            total: total.max(1) as f64,
        }
    }

    /// One more solve is done.
    pub(crate) fn finish_one(&self) {
        if let Ok(mut d) = self.done.lock() {
            *d += 1.0;
        }
    }
}

impl Observer for Share<'_> {
    fn progress(&self, p: &Progress) {
        let done = self.done.lock().map(|d| *d).unwrap_or(0.0);
        let mut q = p.clone();
        q.fraction = ((done + p.fraction.clamp(0.0, 1.0)) / self.total).min(1.0);
        self.inner.progress(&q);
    }
    fn increment_converged(&self, t: f64, state: &[f64]) {
        self.inner.increment_converged(t, state)
    }
    fn cancelled(&self) -> bool {
        self.inner.cancelled()
    }
}
