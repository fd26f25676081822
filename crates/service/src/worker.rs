//! The worker pool: dedicated OS threads (never the tokio runtime) that claim jobs from the
//! store, run them through `study`, heartbeat their lease with progress, honour cancellation
//! between Newton iterations, and write the result with the final status.

use crate::compile::{compile, fetch_uploads, Stage};
use crate::events::{EventHub, JobEvent};
use crate::fan_out::{StoreFanOut, LEAN_BLOB};
use crate::job_observer::JobObserver;
use crate::store::{JobRow, Store};
use mammasim_jobs::builtin::Builtins;
use mammasim_jobs::{Artifact, JobSpec, RunError};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::runtime::Handle;

pub struct WorkerPool {
    stop: Arc<AtomicBool>,
    /// Set when the shutdown grace period is over: running solves stop at their next Newton
    /// iteration and go back to the queue.
    abandon: Arc<AtomicBool>,
    threads: Vec<std::thread::JoinHandle<()>>,
}

impl Drop for WorkerPool {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
    }
}

impl WorkerPool {
    /// Starts `n` worker threads (none for an API-only server) holding their jobs with
    /// leases of `lease_ms`; each runs its solves on a thread pool of its own of
    /// `job_threads` threads (0: the cores shared out among the workers, at least one each),
    /// so that jobs running side by side do not oversubscribe the cores.
    pub fn start(
        n: usize,
        job_threads: usize,
        lease_ms: i64,
        store: Store,
        events: Arc<EventHub>,
        builtins: Arc<Builtins>,
        handle: Handle,
    ) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let abandon = Arc::new(AtomicBool::new(false));
        let threads = (0..n)
            .map(|k| {
                let (store, events, builtins, handle, stop, abandon) = (
                    store.clone(),
                    events.clone(),
                    builtins.clone(),
                    handle.clone(),
                    stop.clone(),
                    abandon.clone(),
                );
                let owner = format!("{}-{}-{k}", std::process::id(), uuid::Uuid::new_v4());
                let threads = threads_per_job(n, job_threads);
                std::thread::Builder::new()
                    .name(format!("mammasim-worker-{k}"))
                    .spawn(move || {
                        let pool = match rayon::ThreadPoolBuilder::new()
                            .num_threads(threads)
                            .thread_name(move |i| format!("mammasim-solve-{k}-{i}"))
                            .build()
                        {
                            Ok(p) => p,
                            Err(e) => {
                                tracing::error!(error = %e, "no thread pool: worker not started");
                                return;
                            }
                        };
                        let worker = Worker {
                            owner: &owner,
                            lease_ms,
                            store: &store,
                            events: &events,
                            builtins: &builtins,
                            handle: &handle,
                        };
                        pool.install(|| worker.run(&stop, &abandon))
                    })
                    .expect("spawn worker thread")
            })
            .collect();
        Self {
            stop,
            abandon,
            threads,
        }
    }

    /// Stops claiming, lets running jobs finish for up to `grace`, then stops them at their
    /// next Newton iteration and puts them back in the queue.
    pub fn shutdown(mut self, grace: Duration) {
        self.stop.store(true, Ordering::SeqCst);
        let deadline = Instant::now() + grace;
        while Instant::now() < deadline && self.threads.iter().any(|t| !t.is_finished()) {
            std::thread::sleep(Duration::from_millis(50));
        }
        if self.threads.iter().any(|t| !t.is_finished()) {
            tracing::info!("grace period over: re-queueing the running jobs");
            self.abandon.store(true, Ordering::SeqCst);
        }
        for t in std::mem::take(&mut self.threads) {
            let _ = t.join();
        }
    }
}

/// The threads of one worker's solves: `job_threads`, or the cores shared out among `workers`.
fn threads_per_job(workers: usize, job_threads: usize) -> usize {
    if job_threads > 0 {
        return job_threads;
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    (cores / workers.max(1)).max(1)
}

/// One worker thread's identity and what it works with.
struct Worker<'a> {
    /// The lease owner it claims as (process id and a uuid: unique across hosts).
    owner: &'a str,
    lease_ms: i64,
    store: &'a Store,
    events: &'a EventHub,
    builtins: &'a Builtins,
    handle: &'a Handle,
}

impl Worker<'_> {
    /// Claims and runs jobs until `stop`; `abandon` stops a running one for the queue.
    fn run(&self, stop: &AtomicBool, abandon: &AtomicBool) {
        let Worker {
            owner,
            lease_ms,
            store,
            events,
            builtins,
            handle,
        } = *self;
        while !stop.load(Ordering::SeqCst) {
            let job = match handle.block_on(store.claim(owner, lease_ms)) {
                Ok(Some(job)) => job,
                Ok(None) => {
                    std::thread::sleep(Duration::from_millis(100));
                    continue;
                }
                Err(e) => {
                    tracing::warn!(error = %e, "claim failed");
                    std::thread::sleep(Duration::from_millis(500));
                    continue;
                }
            };
            let span = tracing::info_span!("job", id = %job.id, attempt = job.attempts);
            let _guard = span.enter();
            tracing::info!("started");
            let obs = JobObserver {
                store,
                lease_ms,
                handle,
                events,
                id: &job.id,
                owner,
                attempt: job.attempts,
                cancel: AtomicBool::new(job.cancel_requested),
                abandon,
                lost: AtomicBool::new(false),
                last_beat: Mutex::new(Instant::now()),
                unsent: Mutex::new(None),
                started: Instant::now(),
            };
            let outcome = run_job(&job, builtins, &obs);
            if obs.lost.load(Ordering::SeqCst) {
                tracing::warn!("lease lost; another worker owns the job now");
                continue;
            }
            if abandon.load(Ordering::SeqCst) && matches!(outcome, Err(JobFailure::Cancelled)) {
                match handle.block_on(store.release(&job.id, owner, job.attempts)) {
                    Ok(_) => tracing::info!("stopped by shutdown; back in the queue"),
                    Err(e) => tracing::error!(error = %e, "could not re-queue"),
                }
                continue;
            }
            let (status, result, error, artifacts) = match outcome {
                Ok((result, artifacts)) => ("succeeded", Some(result), None, artifacts),
                Err(JobFailure::Cancelled) => ("cancelled", None, None, vec![]),
                Err(JobFailure::Failed(problem, partial)) => {
                    ("failed", None, Some(problem), partial)
                }
            };
            match handle.block_on(store.finish(
                &job.id,
                owner,
                job.attempts,
                status,
                result.as_deref(),
                error.as_deref(),
                &artifacts,
            )) {
                Ok(true) => tracing::info!(status, "finished"),
                Ok(false) => tracing::warn!("lease lost before the result was written"),
                Err(e) => tracing::error!(error = %e, "could not store the result"),
            }
            events.publish(
                &job.id,
                JobEvent::Finished {
                    status: status.to_string(),
                },
            );
        }
    }
}

enum JobFailure {
    Cancelled,
    /// A problem document (JSON), and what the job had reached (a budget stop's state).
    Failed(String, Vec<Artifact>),
}

fn problem(title: &str, detail: &str, pointer: Option<&str>) -> String {
    serde_json::json!({"title": title, "detail": detail, "pointer": pointer}).to_string()
}

fn failed(title: &str, detail: &str, pointer: Option<&str>) -> JobFailure {
    JobFailure::Failed(problem(title, detail, pointer), Vec::new())
}

/// Compiles the stored spec (its uploads fetched from the store) and runs the plan: the
/// same plan `mammasim run` runs, so the same report and artifacts.
fn run_job(
    job: &JobRow,
    builtins: &Builtins,
    obs: &JobObserver,
) -> Result<(String, Vec<Artifact>), JobFailure> {
    if let Some(parent) = &job.parent_id {
        return run_evaluation(job, parent, builtins, obs);
    }
    let plan = compile_stored(&job.spec, &job.tenant, builtins, obs)?;
    // a job with independent evaluations hands them to the store's workers
    let run = if plan.fans_out() {
        plan.run_fanned_out(obs, &StoreFanOut { parent: job, obs })
    } else {
        plan.run(obs)
    };
    match run {
        Ok(output) => {
            let result = output
                .result_json()
                .map_err(|e| failed("result encoding", &e.to_string(), None))?;
            Ok((result, output.artifacts))
        }
        Err(RunError::Cancelled) => Err(JobFailure::Cancelled),
        Err(RunError::Invalid(e)) => Err(failed("invalid job", &e.message, Some(&e.pointer))),
        Err(RunError::OverBudget { message, partial }) => Err(JobFailure::Failed(
            problem("over budget", &message, Some("/budget_minutes")),
            partial,
        )),
        Err(RunError::Failed(detail)) => Err(failed("solve failed", &detail, None)),
    }
}

/// A stored spec compiled as it runs, its uploads fetched from the store.
fn compile_stored(
    spec: &str,
    tenant: &str,
    builtins: &Builtins,
    obs: &JobObserver,
) -> Result<mammasim_jobs::Plan, JobFailure> {
    let spec: JobSpec = serde_json::from_str(spec)
        .map_err(|e| failed("invalid stored spec", &e.to_string(), None))?;
    let fetched = obs
        .handle
        .block_on(fetch_uploads(obs.store, tenant, &spec))
        .map_err(|e| failed("store", &e.to_string(), None))?;
    compile(&spec, builtins, fetched, Stage::Run)
        .map_err(|e| failed("invalid job", &e.message, Some(&e.pointer)))
}

/// A child task: one evaluation of its parent's calibration, on the trace the parent stored
/// ([`crate::fan_out`]); its result is the evaluation's outcome.
fn run_evaluation(
    job: &JobRow,
    parent_id: &str,
    builtins: &Builtins,
    obs: &JobObserver,
) -> Result<(String, Vec<Artifact>), JobFailure> {
    let store_failure = |e: crate::store::StoreError| failed("store", &e.to_string(), None);
    let parent = obs
        .handle
        .block_on(obs.store.get_job(&job.tenant, parent_id))
        .map_err(store_failure)?
        .ok_or_else(|| failed("parent gone", "the evaluation's job was deleted", None))?;
    let (_, lean) = obs
        .handle
        .block_on(obs.store.job_blob(&job.tenant, parent_id, LEAN_BLOB))
        .map_err(store_failure)?
        .ok_or_else(|| failed("no trace", "the parent stored no trace", None))?;
    let lean = String::from_utf8(lean).map_err(|e| failed("stored trace", &e.to_string(), None))?;
    let plan = compile_stored(&parent.spec, &job.tenant, builtins, obs)?;
    match plan.evaluate(&lean, &job.spec, obs) {
        Ok(outcome) => Ok((outcome, Vec::new())),
        Err(RunError::Cancelled) => Err(JobFailure::Cancelled),
        Err(e) => Err(failed("evaluation failed", &e.to_string(), None)),
    }
}
