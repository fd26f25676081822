//! Job events (progress and completion) for server-sent-event streams: an in-process
//! fan-out from this process's workers ([`EventHub`]), and the job's row read back from the
//! store for workers in other processes ([`stored_events`]).

use crate::store::Store;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use tokio::sync::{broadcast, mpsc};
use tokio_stream::wrappers::ReceiverStream;

/// How often an event stream reads its job's row (one indexed read per open stream).
pub const STORE_POLL: std::time::Duration = std::time::Duration::from_secs(1);

/// Statuses after which a job sends no more events.
pub const TERMINAL: [&str; 3] = ["succeeded", "failed", "cancelled"];

/// One event of a job's stream.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum JobEvent {
    Progress {
        step: usize,
        iteration: usize,
        t: f64,
        residual: f64,
        percent: f64,
        eta_s: Option<f64>,
    },
    Finished {
        status: String,
    },
}

#[derive(Default)]
pub struct EventHub {
    channels: Mutex<HashMap<String, broadcast::Sender<JobEvent>>>,
}

impl EventHub {
    fn sender(&self, id: &str) -> broadcast::Sender<JobEvent> {
        let mut map = match self.channels.lock() {
            Ok(m) => m,
            Err(p) => p.into_inner(),
        };
        map.entry(id.to_string())
            .or_insert_with(|| broadcast::channel(256).0)
            .clone()
    }

    pub fn subscribe(&self, id: &str) -> broadcast::Receiver<JobEvent> {
        self.sender(id).subscribe()
    }

    /// Drops the channel of a job that has already finished (a late subscriber's).
    pub fn forget(&self, id: &str) {
        let mut map = match self.channels.lock() {
            Ok(m) => m,
            Err(p) => p.into_inner(),
        };
        map.remove(id);
    }

    pub fn publish(&self, id: &str, event: JobEvent) {
        let finished = matches!(event, JobEvent::Finished { .. });
        let _ = self.sender(id).send(event);
        if finished {
            let mut map = match self.channels.lock() {
                Ok(m) => m,
                Err(p) => p.into_inner(),
            };
            map.remove(id);
        }
    }
}

/// The events of a job whose worker may be another process: every [`STORE_POLL`] the job's
/// row is read; its stored progress (the worker's last heartbeat, about every half second) is
/// sent when it changed and no local event was `heard` since the last read (a worker in this
/// process sends its own, finer ones), and its final status ends the stream.
pub fn stored_events(
    store: Store,
    tenant: String,
    id: String,
    heard: Arc<AtomicBool>,
) -> ReceiverStream<JobEvent> {
    let (tx, rx) = mpsc::channel(16);
    tokio::spawn(async move {
        let mut last: Option<serde_json::Value> = None;
        let mut tick = tokio::time::interval(STORE_POLL);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        tick.tick().await;
        loop {
            tick.tick().await;
            if tx.is_closed() {
                return;
            }
            let row = match store.get_job(&tenant, &id).await {
                Ok(Some(row)) => row,
                Ok(None) => return,
                Err(e) => {
                    tracing::warn!(error = %e, "event stream: reading the job failed");
                    continue;
                }
            };
            if TERMINAL.contains(&row.status.as_str()) {
                let _ = tx.send(JobEvent::Finished { status: row.status }).await;
                return;
            }
            let local = heard.swap(false, Ordering::SeqCst);
            let fresh = row.progress.is_some() && row.progress != last;
            last = row.progress.clone();
            let event = row
                .progress
                .filter(|_| fresh && !local)
                .and_then(|p| serde_json::from_value::<JobEvent>(p).ok());
            if let Some(e) = event {
                if tx.send(e).await.is_err() {
                    return;
                }
            }
        }
    });
    ReceiverStream::new(rx)
}
