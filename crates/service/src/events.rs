//! In-process fan-out of job events (progress and completion) to server-sent-event streams.

use serde::Serialize;
use std::collections::HashMap;
use std::sync::Mutex;
use tokio::sync::broadcast;

/// One event of a job's stream.
#[derive(Debug, Clone, Serialize)]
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
