//! A running job's link to the store and the event hub: its lease and heartbeats, its
//! progress (to the store for other processes, to the hub for this one's event streams) and
//! its cancellation. The worker loop and the fan-out both run work under one.

use crate::events::{EventHub, JobEvent};
use crate::store::{Lease, Store};
use mammasim_fe::solver::{Observer, Progress};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use tokio::runtime::Handle;

/// The default lease: a job whose worker has not renewed it for this long is claimed again
/// (by any process's reaper). Heartbeats come every [`HEARTBEAT`], far more often.
pub const LEASE_MS: i64 = 30_000;
/// The shortest lease a configuration may ask for: four heartbeats.
pub const MIN_LEASE_MS: i64 = 4 * HEARTBEAT.as_millis() as i64;
const HEARTBEAT: Duration = Duration::from_millis(500);

/// A running job's link to the store and the event hub: its lease, heartbeats, progress and
/// cancellation.
pub(crate) struct JobObserver<'a> {
    pub(crate) store: &'a Store,
    pub(crate) lease_ms: i64,
    pub(crate) handle: &'a Handle,
    pub(crate) events: &'a EventHub,
    pub(crate) id: &'a str,
    pub(crate) owner: &'a str,
    pub(crate) attempt: i64,
    pub(crate) cancel: AtomicBool,
    pub(crate) abandon: &'a AtomicBool,
    pub(crate) lost: AtomicBool,
    pub(crate) last_beat: Mutex<Instant>,
    /// The newest progress the store has not been sent (it goes with the next heartbeat, so
    /// that a parent waiting on others records where it is).
    pub(crate) unsent: Mutex<Option<JobEvent>>,
    pub(crate) started: Instant,
}

impl JobObserver<'_> {
    /// Renews the lease (recording `progress`), and takes in a cancellation or a lost lease.
    pub(crate) fn beat(&self, progress: Option<String>) {
        let lease = self.handle.block_on(self.store.heartbeat(
            self.id,
            self.owner,
            self.attempt,
            self.lease_ms,
            progress.as_deref(),
        ));
        match lease {
            Ok(Lease::Held { cancel_requested }) => {
                if cancel_requested {
                    self.cancel.store(true, Ordering::SeqCst);
                }
            }
            Ok(Lease::Lost) => {
                self.lost.store(true, Ordering::SeqCst);
                self.cancel.store(true, Ordering::SeqCst);
            }
            Err(e) => tracing::warn!(error = %e, "heartbeat failed"),
        }
    }

    /// [`JobObserver::beat`] when the last one is a [`HEARTBEAT`] old, with the newest
    /// progress (`progress` or one kept from before): progress comes at every Newton
    /// iteration, a waiting parent polls every 200 ms; the store needs neither.
    pub(crate) fn beat_if_due(&self, progress: Option<JobEvent>) {
        let send = {
            let mut unsent = match self.unsent.lock() {
                Ok(u) => u,
                Err(e) => e.into_inner(),
            };
            if progress.is_some() {
                *unsent = progress;
            }
            let mut last = match self.last_beat.lock() {
                Ok(l) => l,
                Err(e) => e.into_inner(),
            };
            if last.elapsed() < HEARTBEAT {
                return;
            }
            *last = Instant::now();
            unsent.take()
        };
        self.beat(send.and_then(|e| serde_json::to_string(&e).ok()));
    }
}

impl Observer for JobObserver<'_> {
    fn progress(&self, p: &Progress) {
        let elapsed = self.started.elapsed().as_secs_f64();
        let eta_s = (p.fraction > 0.01).then(|| elapsed * (1.0 - p.fraction) / p.fraction);
        let event = JobEvent::Progress {
            step: p.step,
            iteration: p.iteration,
            t: p.t,
            residual: p.residual,
            percent: 100.0 * p.fraction,
            eta_s,
        };
        self.beat_if_due(Some(event.clone()));
        self.events.publish(self.id, event);
    }
    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::SeqCst) || self.abandon.load(Ordering::SeqCst)
    }
}
