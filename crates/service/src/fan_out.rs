//! A calibration's independent evaluations as child tasks in the store: the parent's worker
//! stores the trace once, inserts one child per evaluation (a job of kind `evaluation`,
//! keyed within its parent so that a parent run again finds the children of its first run),
//! then runs its own children while any is queued and waits for those other workers
//! claimed. The stage's outcomes are read back from the children's rows in the order of
//! the tasks, each once. A failed child fails the parent with its reason and cancels its
//! siblings; a cancelled parent cancels its children (the store cascades the request).

use crate::job_observer::JobObserver;
use crate::store::{ChildRow, JobRow, Lease, NewChild};
use mammasim_fe::solver::Observer;
use mammasim_jobs::{Artifact, FanOut, RunError};
use mammasim_study::calibrate::{
    CalibrationError, Dispatch, EvaluationOutcome, EvaluationTask, Evaluator, LeanWire, OutcomeWire,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// The parent's stored trace, read by every child.
pub const LEAN_BLOB: &str = "evaluation_lean.json";

/// How often a parent waiting for children elsewhere reads their rows.
const POLL: Duration = Duration::from_millis(200);

/// The fan-out of one running job, through its worker's observer (store, lease, heartbeat).
pub(crate) struct StoreFanOut<'a> {
    pub parent: &'a JobRow,
    pub obs: &'a JobObserver<'a>,
}

impl FanOut for StoreFanOut<'_> {
    fn dispatcher<'a>(&'a self, lean: &LeanWire) -> Result<Box<dyn Dispatch + 'a>, RunError> {
        let json = serde_json::to_vec(lean).map_err(|e| RunError::Failed(e.to_string()))?;
        let blob = Artifact::new(LEAN_BLOB, "application/json", json);
        let obs = self.obs;
        match obs.handle.block_on(obs.store.put_blob(
            &self.parent.id,
            obs.owner,
            obs.attempt,
            &blob,
        )) {
            Ok(true) => Ok(Box::new(StoreDispatch {
                parent: self.parent,
                obs,
            })),
            Ok(false) => Err(RunError::Cancelled),
            Err(e) => Err(RunError::Failed(format!("storing the trace: {e}"))),
        }
    }
}

struct StoreDispatch<'a> {
    parent: &'a JobRow,
    obs: &'a JobObserver<'a>,
}

fn store_error(e: crate::store::StoreError) -> CalibrationError {
    CalibrationError::Invalid(format!("store: {e}"))
}

impl Dispatch for StoreDispatch<'_> {
    fn run(
        &self,
        tasks: &[EvaluationTask],
        local: &dyn Evaluator,
    ) -> Result<Vec<EvaluationOutcome>, CalibrationError> {
        let obs = self.obs;
        let specs: Vec<(String, String)> = tasks
            .iter()
            .map(|t| {
                serde_json::to_string(t)
                    .map(|s| (t.key(), s))
                    .map_err(|e| CalibrationError::Invalid(e.to_string()))
            })
            .collect::<Result<_, _>>()?;
        let children: Vec<NewChild> = specs
            .iter()
            .map(|(key, spec)| NewChild { key, spec })
            .collect();
        let held = obs
            .handle
            .block_on(
                obs.store
                    .insert_children(self.parent, obs.owner, obs.attempt, &children),
            )
            .map_err(store_error)?;
        if !held {
            return Err(CalibrationError::Cancelled);
        }
        tracing::info!(tasks = tasks.len(), "evaluations fanned out");
        // the children that finished, here or counted as finished elsewhere
        let mut counted: std::collections::HashSet<String> = Default::default();
        loop {
            if obs.cancelled() {
                let _ = obs
                    .handle
                    .block_on(obs.store.cancel_children(&self.parent.id));
                return Err(CalibrationError::Cancelled);
            }
            // a failure anywhere ends the stage before this worker claims another child
            let rows = obs
                .handle
                .block_on(obs.store.children(&self.parent.id))
                .map_err(store_error)?;
            for row in &rows {
                let mine = specs.iter().any(|(key, _)| *key == row.key);
                if mine && row.status == "succeeded" && counted.insert(row.key.clone()) {
                    local.finished_elsewhere();
                }
            }
            if let Some(outcomes) = self.outcomes(&specs, &rows)? {
                return Ok(outcomes);
            }
            // this worker runs its own children while any is queued
            let claimed = obs
                .handle
                .block_on(
                    obs.store
                        .claim_child(&self.parent.id, obs.owner, obs.lease_ms),
                )
                .map_err(store_error)?;
            if let Some(child) = claimed {
                self.run_here(&child, local);
                counted.extend(child.task_key.clone());
                continue;
            }
            // renews the parent's lease while others work
            obs.beat_if_due(None);
            std::thread::sleep(POLL);
        }
    }
}

impl StoreDispatch<'_> {
    /// Runs a child this worker claimed: `local` evaluates it here while a helper thread
    /// renews the child's lease; the outcome is written fenced on that lease.
    fn run_here(&self, child: &JobRow, local: &dyn Evaluator) {
        let obs = self.obs;
        let span = tracing::info_span!("evaluation", id = %child.id, key = ?child.task_key);
        let _guard = span.enter();
        let done = AtomicBool::new(false);
        let outcome = std::thread::scope(|s| {
            s.spawn(|| {
                while !done.load(Ordering::SeqCst) {
                    let beat = obs.handle.block_on(obs.store.heartbeat(
                        &child.id,
                        obs.owner,
                        child.attempts,
                        obs.lease_ms,
                        None,
                    ));
                    if let Ok(Lease::Lost) = beat {
                        tracing::warn!("the evaluation's lease was lost");
                        return;
                    }
                    for _ in 0..5 {
                        if done.load(Ordering::SeqCst) {
                            return;
                        }
                        std::thread::sleep(Duration::from_millis(100));
                    }
                }
            });
            let r = serde_json::from_str::<EvaluationTask>(&child.spec)
                .map_err(|e| CalibrationError::Invalid(format!("the stored task: {e}")))
                .and_then(|t| local.here(t))
                .and_then(|o| {
                    serde_json::to_string(&OutcomeWire::from(&o))
                        .map_err(|e| CalibrationError::Invalid(e.to_string()))
                });
            done.store(true, Ordering::SeqCst);
            r
        });
        let (status, result, error) = match outcome {
            Ok(json) => ("succeeded", Some(json), None),
            Err(_) if obs.cancelled() => ("cancelled", None, None),
            Err(e) => (
                "failed",
                None,
                Some(
                    serde_json::json!({"title": "evaluation failed", "detail": e.to_string()})
                        .to_string(),
                ),
            ),
        };
        match obs.handle.block_on(obs.store.finish(
            &child.id,
            obs.owner,
            child.attempts,
            status,
            result.as_deref(),
            error.as_deref(),
            &[],
        )) {
            Ok(true) => tracing::info!(status, "evaluation finished here"),
            Ok(false) => tracing::warn!("the evaluation's lease was lost before its result"),
            Err(e) => tracing::error!(error = %e, "could not store the evaluation"),
        }
    }

    /// The outcomes in the order of the tasks (`specs`: key, task) once every child
    /// succeeded; None while some still run; the first failure otherwise.
    fn outcomes(
        &self,
        specs: &[(String, String)],
        rows: &[ChildRow],
    ) -> Result<Option<Vec<EvaluationOutcome>>, CalibrationError> {
        let row_of = |key: &str| {
            rows.iter().find(|r| r.key == key).ok_or_else(|| {
                CalibrationError::Invalid(format!("the child task {key} is missing"))
            })
        };
        let mine = specs
            .iter()
            .map(|(key, _)| row_of(key))
            .collect::<Result<Vec<_>, _>>()?;
        if let Some(row) = mine.iter().find(|r| r.status == "failed") {
            let _ = self
                .obs
                .handle
                .block_on(self.obs.store.cancel_children(&self.parent.id));
            let reason = row.error.as_ref().map_or_else(
                || "no reason given".to_string(),
                |e| {
                    let field = |k: &str| e[k].as_str().unwrap_or_default().to_string();
                    format!("{}: {}", field("title"), field("detail"))
                },
            );
            return Err(CalibrationError::Evaluation {
                key: row.key.clone(),
                reason,
            });
        }
        if mine.iter().any(|r| r.status == "cancelled") {
            return Err(CalibrationError::Cancelled);
        }
        if mine.iter().any(|r| r.status != "succeeded") {
            return Ok(None);
        }
        let mut out = Vec::with_capacity(mine.len());
        for row in mine {
            let json = row.result.as_deref().unwrap_or("null");
            let wire: OutcomeWire = serde_json::from_str(json).map_err(|e| {
                CalibrationError::Invalid(format!("the result of {}: {e}", row.key))
            })?;
            out.push(EvaluationOutcome::from(wire));
        }
        Ok(Some(out))
    }
}
