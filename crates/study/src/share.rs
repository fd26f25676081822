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
        self.count_one();
    }

    /// One more solve is done in another process: counted, and the job's progress told
    /// (no solve here reports it).
    pub(crate) fn finish_elsewhere(&self) {
        if let Some(done) = self.count_one() {
            self.inner.progress(&Progress {
                step: 0,
                iteration: 0,
                t: 0.0,
                residual: 0.0,
                fraction: (done / self.total).min(1.0),
            });
        }
    }

    /// Counts one more finished solve; the count (None when the lock is poisoned).
    fn count_one(&self) -> Option<f64> {
        let mut d = self.done.lock().ok()?;
        *d += 1.0;
        Some(*d)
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

#[cfg(test)]
mod tests {
    use super::*;

    struct Record(Mutex<Vec<f64>>);
    impl Observer for Record {
        fn progress(&self, p: &Progress) {
            self.0.lock().unwrap().push(p.fraction);
        }
    }

    /// A solve finished elsewhere moves the job's progress at once; one here moves it at
    /// its next report, from where the others left it.
    #[test]
    fn solves_finished_elsewhere_count_in_the_progress() {
        let record = Record(Mutex::new(Vec::new()));
        let share = Share::new(&record, 4);
        share.finish_elsewhere();
        share.finish_elsewhere();
        share.progress(&Progress {
            step: 1,
            iteration: 2,
            t: 0.5,
            residual: 1e-3,
            fraction: 0.5,
        });
        share.finish_one();
        share.finish_elsewhere();
        assert_eq!(*record.0.lock().unwrap(), vec![0.25, 0.5, 0.625, 1.0]);
    }
}
