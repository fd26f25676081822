//! The HTTP API (axum): routes, request validation, problem+json errors, progress streams.
//! Solves never run on the runtime: jobs go to the store and the worker threads pick them up.

pub mod auth;
pub mod config;
pub mod implants;
pub mod jobs;
pub mod meshes;
pub mod phantoms;
pub mod problem;
pub mod traces;
pub mod web;

use crate::events::EventHub;
use crate::store::Store;
use crate::worker::WorkerPool;
use axum::extract::{DefaultBodyLimit, State};
use axum::http::StatusCode;
use axum::response::IntoResponse;
use axum::routing::{get, post};
use axum::Router;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(Clone)]
pub struct AppState {
    pub keys: Arc<Vec<config::ApiKey>>,
    pub store: Store,
    pub events: Arc<EventHub>,
    /// Built-in subjects, generated once at start.
    pub builtins: Arc<mammasim_jobs::builtin::Builtins>,
    /// Set when shutdown begins: readiness answers 503 while the rest keeps answering.
    pub draining: Arc<AtomicBool>,
}

/// Service configuration.
#[derive(Debug, Clone)]
pub struct Config {
    pub bind: SocketAddr,
    pub data_dir: PathBuf,
    /// The store's URL (`postgres://...`, `sqlite://FILE`); None: `data_dir/mammasim.db`.
    pub database_url: Option<String>,
    /// Worker threads; 0 serves the API only (jobs wait in the queue for a worker).
    pub workers: usize,
    /// Largest accepted job body (inline meshes), bytes.
    pub job_body_limit: usize,
    /// Largest accepted mesh upload, bytes.
    pub upload_body_limit: usize,
    /// API keys with their tenants; empty: no authentication, one anonymous tenant.
    pub api_keys: Vec<config::ApiKey>,
    /// Free space kept for running jobs' results, bytes (see `store::STORE_RESERVE_BYTES`).
    pub store_reserve_bytes: u64,
    /// How long a worker's claim on a job lasts without a heartbeat, ms.
    pub lease_ms: i64,
    /// Threads of each worker's solves (0: the cores shared out among the workers).
    pub job_threads: usize,
    /// What the process serves on `bind`: the whole API (`serve`), health and metrics only
    /// (`worker --health-bind`), or nothing (`worker`).
    pub serves: Serves,
}

/// What a process serves over HTTP.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Serves {
    /// The API, the browser app, health and metrics.
    Api,
    /// `/healthz`, `/readyz` and `/metrics` only: a worker process's probe port.
    Health,
    /// No listener: a worker process without a probe port.
    Nothing,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            bind: SocketAddr::from(([127, 0, 0, 1], 8080)),
            data_dir: PathBuf::from("data"),
            database_url: None,
            workers: std::thread::available_parallelism().map_or(2, |n| n.get()),
            job_body_limit: 64 << 20,
            upload_body_limit: 256 << 20,
            api_keys: Vec::new(),
            store_reserve_bytes: crate::store::STORE_RESERVE_BYTES,
            lease_ms: crate::job_observer::LEASE_MS,
            job_threads: 0,
            serves: Serves::Api,
        }
    }
}

/// Every (method, path) the router serves; `tests/service.rs` checks it against
/// `openapi.yaml` in both directions and sends each one to the server.
pub const ROUTES: &[(&str, &str)] = &[
    ("get", "/healthz"),
    ("get", "/readyz"),
    ("get", "/metrics"),
    ("post", "/v1/meshes"),
    ("get", "/v1/meshes"),
    ("get", "/v1/meshes/{id}"),
    ("post", "/v1/phantoms"),
    ("get", "/v1/implants"),
    ("post", "/v1/traces"),
    ("get", "/v1/traces"),
    ("get", "/v1/traces/{id}"),
    ("post", "/v1/jobs"),
    ("get", "/v1/jobs"),
    ("get", "/v1/jobs/{id}"),
    ("post", "/v1/jobs/{id}/cancel"),
    ("get", "/v1/jobs/{id}/result"),
    ("get", "/v1/jobs/{id}/events"),
    ("get", "/v1/jobs/{id}/mesh"),
    ("get", "/v1/jobs/{id}/curves/{name}"),
];

/// The probes alone, for a worker process: liveness, readiness (its store) and metrics.
fn health_router(state: AppState) -> Router {
    Router::new()
        .route("/healthz", get(|| async { "ok" }))
        .route("/readyz", get(readyz))
        .route("/metrics", get(metrics))
        .fallback(|| async { problem::Problem::not_found("route") })
        .layer(axum::middleware::from_fn(request_span))
        .with_state(state)
}

pub fn router(state: AppState, config: &Config) -> Router {
    Router::new()
        .route("/healthz", get(|| async { "ok" }))
        .route("/readyz", get(readyz))
        .route("/metrics", get(metrics))
        .route(
            "/v1/meshes",
            post(meshes::upload)
                .layer(DefaultBodyLimit::max(config.upload_body_limit))
                .get(meshes::list),
        )
        .route("/v1/meshes/{id}", get(meshes::get))
        .route("/v1/phantoms", post(phantoms::create))
        .route("/v1/implants", get(implants::list))
        .route(
            "/v1/traces",
            post(traces::upload)
                .layer(DefaultBodyLimit::max(config.upload_body_limit))
                .get(traces::list),
        )
        .route("/v1/traces/{id}", get(traces::get))
        .route("/v1/jobs", post(jobs::submit).get(jobs::list))
        .route("/v1/jobs/{id}", get(jobs::get))
        .route("/v1/jobs/{id}/cancel", post(jobs::cancel))
        .route("/v1/jobs/{id}/result", get(jobs::result))
        .route("/v1/jobs/{id}/events", get(jobs::events))
        .route("/v1/jobs/{id}/mesh", get(jobs::mesh))
        .route("/v1/jobs/{id}/curves/{name}", get(jobs::curve))
        .layer(DefaultBodyLimit::max(config.job_body_limit))
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            auth::authenticate,
        ))
        .route("/", get(web::index))
        .route("/app/{*path}", get(web::file))
        .fallback(|| async { problem::Problem::not_found("route") })
        .layer(axum::middleware::from_fn(problem::framework_rejections))
        .layer(axum::middleware::from_fn(request_span))
        .with_state(state)
}

/// Prometheus text: jobs by state, queue depth, seconds spent in finished solves.
async fn metrics(State(state): State<AppState>) -> Result<impl IntoResponse, problem::Problem> {
    let counts = state.store.counts().await?;
    let (seconds, finished) = state.store.solve_seconds().await?;
    let mut out = String::from("# HELP mammasim_jobs Jobs by state.\n# TYPE mammasim_jobs gauge\n");
    for status in ["queued", "running", "succeeded", "failed", "cancelled"] {
        let n = counts.iter().find(|(s, _)| s == status).map_or(0, |c| c.1);
        out.push_str(&format!("mammasim_jobs{{status=\"{status}\"}} {n}\n"));
    }
    let queued = counts
        .iter()
        .find(|(s, _)| s == "queued")
        .map_or(0, |c| c.1);
    out.push_str("# HELP mammasim_queue_depth Jobs waiting for a worker.\n");
    out.push_str("# TYPE mammasim_queue_depth gauge\n");
    out.push_str(&format!("mammasim_queue_depth {queued}\n"));
    out.push_str("# HELP mammasim_solve_seconds Wall time of finished jobs.\n");
    out.push_str("# TYPE mammasim_solve_seconds summary\n");
    out.push_str(&format!("mammasim_solve_seconds_sum {seconds}\n"));
    out.push_str(&format!("mammasim_solve_seconds_count {finished}\n"));
    out.push_str(
        "# HELP mammasim_job_compiles_total Job specs compiled, at submission and at run.\n",
    );
    out.push_str("# TYPE mammasim_job_compiles_total counter\n");
    for (stage, n) in [
        ("submit", &crate::compile::COMPILED_AT_SUBMIT),
        ("run", &crate::compile::COMPILED_AT_RUN),
    ] {
        let n = n.load(std::sync::atomic::Ordering::Relaxed);
        out.push_str(&format!(
            "mammasim_job_compiles_total{{stage=\"{stage}\"}} {n}\n"
        ));
    }
    Ok((
        [(
            axum::http::header::CONTENT_TYPE,
            "text/plain; version=0.0.4",
        )],
        out,
    ))
}

/// One tracing span per request (method, path, request id); the status and duration are
/// logged when it ends.
async fn request_span(
    req: axum::extract::Request,
    next: axum::middleware::Next,
) -> axum::response::Response {
    use tracing::Instrument;
    let span = tracing::info_span!(
        "request",
        id = %uuid::Uuid::new_v4(),
        method = %req.method(),
        path = %req.uri().path()
    );
    async move {
        let t0 = std::time::Instant::now();
        let resp = next.run(req).await;
        tracing::info!(
            status = resp.status().as_u16(),
            ms = t0.elapsed().as_millis() as u64,
            "done"
        );
        resp
    }
    .instrument(span)
    .await
}

/// Ready: not draining, and the store reads, commits a write and has its space reserve.
async fn readyz(State(state): State<AppState>) -> impl IntoResponse {
    if state.draining.load(Ordering::SeqCst) {
        return problem::Problem::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "draining",
            "the service is shutting down; it still answers for its jobs until it stops",
        )
        .into_response();
    }
    match state.store.ping().await {
        Ok(()) => (StatusCode::OK, "ready").into_response(),
        Err(e) => {
            problem::Problem::new(StatusCode::SERVICE_UNAVAILABLE, "not ready", e.to_string())
                .into_response()
        }
    }
}

/// How long open connections (event streams) get to close once the listener stops.
const CONNECTION_GRACE: std::time::Duration = std::time::Duration::from_secs(2);

/// A running service: its address, and how to stop it.
pub struct Running {
    /// Where it listens (None: a worker process without a probe port).
    pub addr: Option<SocketAddr>,
    listener: Option<Listener>,
    pool: WorkerPool,
    draining: Arc<AtomicBool>,
}

impl Running {
    /// Drains, then stops: readiness turns 503 and no new job is claimed, while health, job
    /// status, results and submissions (stored for the next start) keep answering; running
    /// jobs get `grace` to finish and are then put back in the queue; only then does the
    /// listener close.
    pub async fn stop_with_grace(self, grace: std::time::Duration) {
        self.draining.store(true, Ordering::SeqCst);
        let pool = self.pool;
        let _ = tokio::task::spawn_blocking(move || pool.shutdown(grace)).await;
        let Some((shutdown, mut server)) = self.listener else {
            return;
        };
        let _ = shutdown.send(());
        if tokio::time::timeout(CONNECTION_GRACE, &mut server)
            .await
            .is_err()
        {
            server.abort();
        }
    }

    /// `stop_with_grace` with no grace: running jobs go back to the queue at once.
    pub async fn stop(self) {
        self.stop_with_grace(std::time::Duration::ZERO).await
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error(transparent)]
    Store(#[from] crate::store::StoreError),
    #[error("binding {0}: {1}")]
    Bind(SocketAddr, std::io::Error),
    #[error("data directory {0}: {1}")]
    DataDir(PathBuf, std::io::Error),
}

/// Opens the store (`database_url`, or the SQLite file in `data_dir`), re-queues jobs whose
/// lease expired, starts the worker threads and the HTTP server (what `config.serves` says).
/// Call from inside a tokio runtime. The same function starts `mammasim serve` (the API,
/// with or without workers) and `mammasim worker` (workers, and probes at most).
pub async fn start(config: Config) -> Result<Running, ServeError> {
    let store = match &config.database_url {
        Some(url) => Store::connect(url).await?,
        None => {
            std::fs::create_dir_all(&config.data_dir)
                .map_err(|e| ServeError::DataDir(config.data_dir.clone(), e))?;
            Store::open(&config.data_dir.join("mammasim.db")).await?
        }
    }
    .with_reserve(config.store_reserve_bytes);
    // The embedded SQLite database belongs to this process alone (unless it is named by
    // URL, when worker processes may share it): whatever was running belonged to a previous
    // process that stopped. A shared store's running jobs may be other processes' work: only
    // their expired leases are taken back (by the reaper).
    let owns_store = config.database_url.is_none() && config.serves == Serves::Api;
    if owns_store {
        let (requeued, failed) = store.recover_orphans().await?;
        if requeued + failed > 0 {
            tracing::info!(requeued, failed, "recovered jobs whose worker stopped");
        }
    }
    let builtins = Arc::new(mammasim_jobs::builtin::Builtins::generate());
    let events = Arc::new(EventHub::default());
    let draining = Arc::new(AtomicBool::new(false));
    let state = AppState {
        draining: draining.clone(),
        keys: Arc::new(config.api_keys.clone()),
        store: store.clone(),
        events: events.clone(),
        builtins: builtins.clone(),
    };
    // Leases of workers elsewhere (or stuck here) are reaped periodically, by every process.
    let reaper_store = store.clone();
    tokio::spawn(async move {
        let mut tick = tokio::time::interval(REAPER_PERIOD);
        loop {
            tick.tick().await;
            if let Err(e) = reaper_store.recover_expired().await {
                tracing::warn!(error = %e, "lease reaper failed");
            }
        }
    });
    let pool = WorkerPool::start(
        config.workers,
        config.job_threads,
        config.lease_ms,
        store,
        events,
        builtins,
        tokio::runtime::Handle::current(),
    );
    let app = match config.serves {
        Serves::Api => Some(router(state, &config)),
        Serves::Health => Some(health_router(state)),
        Serves::Nothing => None,
    };
    let (addr, listener) = match app {
        Some(app) => {
            let (addr, listener) = listen(config.bind, app).await?;
            (Some(addr), Some(listener))
        }
        None => (None, None),
    };
    tracing::info!(?addr, workers = config.workers, serves = ?config.serves, "mammasim started");
    Ok(Running {
        addr,
        listener,
        pool,
        draining,
    })
}

/// How often every process re-queues the jobs whose lease expired.
const REAPER_PERIOD: std::time::Duration = std::time::Duration::from_secs(5);

type Listener = (
    tokio::sync::oneshot::Sender<()>,
    tokio::task::JoinHandle<()>,
);

/// Serves `app` on `bind` until told to stop.
async fn listen(bind: SocketAddr, app: Router) -> Result<(SocketAddr, Listener), ServeError> {
    let listener = tokio::net::TcpListener::bind(bind)
        .await
        .map_err(|e| ServeError::Bind(bind, e))?;
    let addr = listener
        .local_addr()
        .map_err(|e| ServeError::Bind(bind, e))?;
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(async move {
        let _ = axum::serve(listener, app)
            .with_graceful_shutdown(async {
                let _ = rx.await;
            })
            .await;
    });
    Ok((addr, (tx, server)))
}
