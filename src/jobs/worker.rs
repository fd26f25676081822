//! The worker pool: dedicated OS threads (never the tokio runtime) that claim jobs from the
//! store, run them through `study`, heartbeat their lease with progress, honour cancellation
//! between Newton iterations, and write the result with the final status.

use super::builtin::Builtins;
use super::events::{EventHub, JobEvent};
use super::{JobSpec, MeshSource, SpecError};
use crate::fe::mesh::Mesh;
use crate::fe::solver::{Observer, Progress};
use crate::store::{Lease, Store};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::runtime::Handle;

/// Lease length; heartbeats come at least every `LEASE_MS / 10`.
pub const LEASE_MS: i64 = 30_000;
const HEARTBEAT: Duration = Duration::from_millis(500);

/// Resolves the mesh of a job for the service: a built-in subject, an uploaded mesh (loaded
/// beforehand by the caller into `uploaded`) or an inline mesh. Files on the server's disk
/// are not accepted from clients.
pub fn resolve_mesh(
    source: &MeshSource,
    builtins: &Builtins,
    uploaded: Option<Mesh>,
) -> Result<Mesh, SpecError> {
    match source {
        MeshSource::Uploaded { id } => uploaded
            .ok_or_else(|| SpecError::new("/mesh/id", format!("no uploaded mesh with id '{id}'"))),
        MeshSource::Named(n) => builtins.get(n).cloned().ok_or_else(|| {
            SpecError::new(
                "/mesh",
                format!(
                    "unknown mesh '{n}': use one of {:?} or an inline mesh",
                    super::builtin::NAMES
                ),
            )
        }),
        MeshSource::File { .. } => Err(SpecError::new(
            "/mesh/file",
            "the service does not read files from its own disk: inline the mesh",
        )),
        MeshSource::Inline { inline } => crate::io::json_mesh::read_json_mesh(&inline.to_string())
            .map_err(|e| SpecError::new("/mesh/inline", e.to_string())),
    }
}

pub struct WorkerPool {
    stop: Arc<AtomicBool>,
    /// Set when the shutdown grace period is over: running solves stop at their next Newton
    /// iteration and go back to the queue.
    abandon: Arc<AtomicBool>,
    threads: Vec<std::thread::JoinHandle<()>>,
}

struct JobObserver<'a> {
    store: &'a Store,
    handle: &'a Handle,
    events: &'a EventHub,
    id: &'a str,
    owner: &'a str,
    attempt: i64,
    cancel: AtomicBool,
    abandon: &'a AtomicBool,
    lost: AtomicBool,
    last_beat: Mutex<Instant>,
    started: Instant,
}

impl JobObserver<'_> {
    fn beat(&self, progress: Option<String>) {
        let lease = self.handle.block_on(self.store.heartbeat(
            self.id,
            self.owner,
            self.attempt,
            LEASE_MS,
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
        let due = {
            let mut last = match self.last_beat.lock() {
                Ok(l) => l,
                Err(e) => e.into_inner(),
            };
            if last.elapsed() >= HEARTBEAT {
                *last = Instant::now();
                true
            } else {
                false
            }
        };
        if due {
            self.beat(serde_json::to_string(&event).ok());
        }
        self.events.publish(self.id, event);
    }
    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::SeqCst) || self.abandon.load(Ordering::SeqCst)
    }
}

impl Drop for WorkerPool {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
    }
}

impl WorkerPool {
    /// Starts `n` worker threads.
    pub fn start(
        n: usize,
        store: Store,
        events: Arc<EventHub>,
        phantom: Arc<Builtins>,
        handle: Handle,
    ) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let abandon = Arc::new(AtomicBool::new(false));
        let threads = (0..n.max(1))
            .map(|k| {
                let (store, events, phantom, handle, stop, abandon) = (
                    store.clone(),
                    events.clone(),
                    phantom.clone(),
                    handle.clone(),
                    stop.clone(),
                    abandon.clone(),
                );
                let owner = format!("{}-{}-{k}", std::process::id(), uuid::Uuid::new_v4());
                std::thread::Builder::new()
                    .name(format!("mammasim-worker-{k}"))
                    .spawn(move || {
                        worker_loop(&owner, &store, &events, &phantom, &handle, &stop, &abandon)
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

fn worker_loop(
    owner: &str,
    store: &Store,
    events: &EventHub,
    phantom: &Builtins,
    handle: &Handle,
    stop: &AtomicBool,
    abandon: &AtomicBool,
) {
    while !stop.load(Ordering::SeqCst) {
        let job = match handle.block_on(store.claim(owner, LEASE_MS)) {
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
            handle,
            events,
            id: &job.id,
            owner,
            attempt: job.attempts,
            cancel: AtomicBool::new(job.cancel_requested),
            abandon,
            lost: AtomicBool::new(false),
            last_beat: Mutex::new(Instant::now()),
            started: Instant::now(),
        };
        let outcome = run_job(&job.spec, &job.tenant, phantom, &obs);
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
        let (status, result, error, blobs) = match outcome {
            Ok((result, blobs)) => ("succeeded", Some(result), None, blobs),
            Err(JobFailure::Cancelled) => ("cancelled", None, None, vec![]),
            Err(JobFailure::Failed(problem)) => ("failed", None, Some(problem), vec![]),
        };
        match handle.block_on(store.finish(
            &job.id,
            owner,
            job.attempts,
            status,
            result.as_deref(),
            error.as_deref(),
            &blobs,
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

/// A large job output: name, content type, bytes.
type Blob = (&'static str, &'static str, Vec<u8>);

enum JobFailure {
    Cancelled,
    /// A problem document (JSON).
    Failed(String),
}

fn problem(title: &str, detail: String, pointer: Option<&str>) -> String {
    serde_json::json!({"title": title, "detail": detail, "pointer": pointer}).to_string()
}

fn run_job(
    spec: &str,
    tenant: &str,
    phantom: &Builtins,
    obs: &JobObserver,
) -> Result<(String, Vec<Blob>), JobFailure> {
    let job: JobSpec = serde_json::from_str(spec)
        .map_err(|e| JobFailure::Failed(problem("invalid stored spec", e.to_string(), None)))?;
    let uploaded = match job.mesh() {
        MeshSource::Uploaded { id } => obs
            .handle
            .block_on(obs.store.load_mesh_data(tenant, id))
            .map_err(|e| JobFailure::Failed(problem("mesh store", e.to_string(), None)))?
            .as_deref()
            .and_then(crate::store::decode_mesh),
        _ => None,
    };
    let mesh = resolve_mesh(job.mesh(), phantom, uploaded)
        .map_err(|e| JobFailure::Failed(problem("invalid mesh", e.message, Some(&e.pointer))))?;
    let spec = match job {
        JobSpec::Static(spec) => spec,
        JobSpec::Compression(c) => return run_compression_job(&c, mesh, tenant, phantom, obs),
        other => return run_lean_job(&other, mesh, tenant, obs),
    };
    match crate::study::run_static(&spec, mesh, obs) {
        Ok(outcome) => {
            let report = serde_json::to_string(&outcome.report)
                .map_err(|e| JobFailure::Failed(problem("result encoding", e.to_string(), None)))?;
            let vtu = super::output::deformed_vtu(&outcome)
                .map_err(|e| JobFailure::Failed(problem("mesh encoding", e.to_string(), None)))?;
            let json = super::output::deformed_json(&outcome).into_bytes();
            Ok((
                report,
                vec![
                    ("mesh.vtu", "model/vtu+xml", vtu),
                    ("mesh.json", "application/json", json),
                ],
            ))
        }
        Err(crate::study::StudyError::Solve(crate::fe::solver::SolveError::Cancelled)) => {
            Err(JobFailure::Cancelled)
        }
        Err(e) => Err(JobFailure::Failed(problem(
            "solve failed",
            e.to_string(),
            None,
        ))),
    }
}

/// Runs a `compression` job; its lesion and observed meshes may be uploaded, built-in or
/// inline, its target surface inline.
fn run_compression_job(
    spec: &super::compression_spec::CompressionSpec,
    mesh: Mesh,
    tenant: &str,
    phantom: &Builtins,
    obs: &JobObserver,
) -> Result<(String, Vec<Blob>), JobFailure> {
    let load_mesh = |source: &MeshSource, pointer: &str| -> Result<Mesh, SpecError> {
        let uploaded = match source {
            MeshSource::Uploaded { id } => obs
                .handle
                .block_on(obs.store.load_mesh_data(tenant, id))
                .map_err(|e| SpecError::new(pointer, e.to_string()))?
                .as_deref()
                .and_then(crate::store::decode_mesh),
            _ => None,
        };
        resolve_mesh(source, phantom, uploaded)
            .map_err(|e| super::compression_spec::nested(pointer, SpecError::new("", e.message)))
    };
    let no_files = |_: &str, pointer: &str| -> Result<crate::io::surface::Surface, SpecError> {
        Err(SpecError::new(
            pointer,
            "the service does not read files from its own disk: give the surface inline",
        ))
    };
    let invalid = |e: SpecError| {
        JobFailure::Failed(problem("invalid job", e.message.clone(), Some(&e.pointer)))
    };
    let inputs =
        super::compression_job::load_inputs(spec, &load_mesh, &no_files).map_err(invalid)?;
    match crate::study::lesion_compression::run_compression(spec, mesh, &inputs, obs) {
        Ok(outcome) => {
            let report = serde_json::to_string(&outcome.report)
                .map_err(|e| JobFailure::Failed(problem("result encoding", e.to_string(), None)))?;
            let blobs = super::compression_job::outputs(&outcome)
                .map_err(|e| JobFailure::Failed(problem("mesh encoding", e.to_string(), None)))?;
            Ok((report, blobs))
        }
        Err(crate::study::StudyError::Solve(crate::fe::solver::SolveError::Cancelled)) => {
            Err(JobFailure::Cancelled)
        }
        Err(crate::study::StudyError::Spec(e)) => Err(invalid(e)),
        Err(e @ crate::study::StudyError::OverBudget { .. }) => {
            let mut detail = e.to_string();
            if let crate::study::StudyError::OverBudget {
                partial: Some(p), ..
            } = &e
            {
                let c = p.lesion_centroid_mm;
                detail.push_str(&format!(
                    "; at t = {:.3} the lesion centroid was at [{:.2}, {:.2}, {:.2}] mm",
                    p.t, c[0], c[1], c[2]
                ));
            }
            Err(JobFailure::Failed(problem(
                "over budget",
                detail,
                Some("/budget_minutes"),
            )))
        }
        Err(e) => Err(JobFailure::Failed(problem(
            "solve failed",
            e.to_string(),
            None,
        ))),
    }
}

/// Runs a `dynamic` or `calibrate` job; uploaded traces come from the store.
fn run_lean_job(
    job: &JobSpec,
    mesh: Mesh,
    tenant: &str,
    obs: &JobObserver,
) -> Result<(String, Vec<Blob>), JobFailure> {
    use super::lean_spec::{trace_from_stored, MarkerTrace, TraceSource};
    let loader = |source: &TraceSource| -> Result<MarkerTrace, SpecError> {
        match source {
            TraceSource::Uploaded { id } => {
                let data = obs
                    .handle
                    .block_on(obs.store.load_trace_data(tenant, id))
                    .map_err(|e| SpecError::new("/trace/id", e.to_string()))?
                    .ok_or_else(|| SpecError::new("/trace/id", format!("no trace '{id}'")))?;
                trace_from_stored(&data).map_err(|e| SpecError::new("/trace/id", e))
            }
            _ => Err(SpecError::new(
                "/trace",
                "the service reads uploaded traces ({\"id\"}), inline or synthetic ones; files are for the CLI",
            )),
        }
    };
    let result = match job {
        JobSpec::Dynamic(d) => super::lean_jobs::run_dynamic(d, mesh, &loader, obs),
        JobSpec::Calibrate(c) => super::lean_jobs::run_calibrate(c, mesh, &loader, obs),
        JobSpec::Static(_) | JobSpec::Compression(_) => Err(super::lean_jobs::JobError::Study(
            "internal: static job routed to the lean runner".into(),
        )),
    };
    match result {
        Ok((report, blobs)) => Ok((report.to_string(), blobs)),
        Err(super::lean_jobs::JobError::Cancelled) => Err(JobFailure::Cancelled),
        Err(super::lean_jobs::JobError::Spec(e)) => Err(JobFailure::Failed(problem(
            "invalid job",
            e.message.clone(),
            Some(&e.pointer),
        ))),
        Err(e) => Err(JobFailure::Failed(problem(
            "solve failed",
            e.to_string(),
            None,
        ))),
    }
}
