//! Persistence with sqlx on one of two engines behind the one [`Store`]: an embedded SQLite
//! file (WAL mode; the default, for one process) or a PostgreSQL server (many processes on
//! many hosts: `mammasim serve --no-workers` and any number of `mammasim worker`). The
//! statements are shared (sqlx's `Any` driver, `$n` parameters, upserts by `ON CONFLICT`);
//! the engines differ only in how a write transaction starts ([`Store::begin_write`]), in the
//! claim (`FOR UPDATE SKIP LOCKED` on PostgreSQL) and in their migrations
//! (`migrations/sqlite/`, `migrations/postgres/`: the same tables and columns). The jobs table is
//! the queue: a job is claimed by one atomic `UPDATE ... RETURNING`, and every heartbeat and
//! completion is fenced on (id, lease owner, attempt) so a worker that lost its lease cannot
//! overwrite the work of the one that took over. Results are written in the same statement
//! that sets the final status.
//!
//! Every write that acknowledges something to a client runs in an explicit transaction whose
//! commit is awaited: SQLite makes a `RETURNING` statement's changes on its first step but
//! commits an autocommit statement only when it is stepped to its end, so a row read back
//! from an uncommitted statement can be lost (a full disk) while the caller sees success.
//! On SQLite, writes that would eat into the free-space reserve are refused up front
//! ([`StoreError::NoSpace`]) so that running jobs can still store their results (a
//! PostgreSQL server watches its own disk).

use serde::Serialize;
use sqlx::any::{AnyConnectOptions, AnyPoolOptions, AnyRow};
use sqlx::migrate::Migrator;
use sqlx::pool::PoolConnection;
use sqlx::{Any, AnyPool, Executor, Row};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::{SystemTime, UNIX_EPOCH};

#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("database: {0}")]
    Db(#[from] sqlx::Error),
    #[error("migration: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    #[error("database_url {0:?}: neither sqlite: nor postgres:")]
    Url(String),
    #[error("the Idempotency-Key was used before with a different request")]
    IdempotencyConflict,
    #[error("{available} bytes free where the store keeps {reserve} in reserve")]
    NoSpace { available: u64, reserve: u64 },
}

/// SQLite's result code for a full database or disk (`SQLITE_FULL`).
const SQLITE_FULL: i32 = 13;
/// PostgreSQL's SQLSTATE for a full disk (`disk_full`).
const PG_DISK_FULL: &str = "53100";
/// `ENOSPC`: no space left on the device.
const ENOSPC: i32 = 28;

/// The migrations of each engine, embedded at build time.
static SQLITE_MIGRATIONS: Migrator = sqlx::migrate!("../../migrations/sqlite");
static POSTGRES_MIGRATIONS: Migrator = sqlx::migrate!("../../migrations/postgres");

impl StoreError {
    /// Whether the store failed for want of space (the disk, or its reserve), so that the
    /// client can be told 507 rather than 503.
    pub fn is_no_space(&self) -> bool {
        match self {
            StoreError::NoSpace { .. } => true,
            // SQLite's extended result codes keep the primary code in their low byte; a
            // PostgreSQL code is five characters, never a small number
            StoreError::Db(sqlx::Error::Database(e)) => e.code().is_some_and(|c| {
                c == PG_DISK_FULL || c.parse::<i32>().is_ok_and(|c| c & 0xff == SQLITE_FULL)
            }),
            StoreError::Db(sqlx::Error::Io(e)) => e.raw_os_error() == Some(ENOSPC),
            _ => false,
        }
    }
}

/// Free space the store keeps for the results of running jobs: new jobs and uploads are
/// refused (507) when less than this is left on the store's filesystem.
pub const STORE_RESERVE_BYTES: u64 = 32 << 20;

/// zlib-compresses a large stored value (meshes, traces, job outputs). CPU work: call it off
/// the async runtime.
pub fn deflate(bytes: &[u8]) -> std::io::Result<Vec<u8>> {
    use std::io::Write;
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
    z.write_all(bytes)?;
    z.finish()
}

/// The inverse of [`deflate`].
pub fn inflate(bytes: &[u8]) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let mut out = Vec::new();
    flate2::read::ZlibDecoder::new(bytes).read_to_end(&mut out)?;
    Ok(out)
}

/// A stored mesh from its compressed native JSON (see [`Store::insert_mesh`]), or why it
/// cannot be read.
pub fn decode_mesh(data: &[u8]) -> Result<mammasim_fe::mesh::Mesh, String> {
    let bytes = inflate(data).map_err(|e| format!("not zlib data: {e}"))?;
    let json = String::from_utf8(bytes).map_err(|e| format!("not UTF-8: {e}"))?;
    mammasim_io::json_mesh::read_json_mesh(&json).map_err(|e| e.to_string())
}

/// A stored trace from its compressed CSV (see [`Store::insert_trace`]), or why it cannot be
/// read.
pub fn decode_trace(data: &[u8]) -> Result<mammasim_jobs::marker_trace::MarkerTrace, String> {
    let csv = inflate(data).map_err(|e| format!("not zlib data: {e}"))?;
    let t = mammasim_io::trace::read_trace_csv(&csv).map_err(|e| e.to_string())?;
    Ok(mammasim_jobs::marker_trace::MarkerTrace::from_io(&t))
}

/// The compressed native JSON of a mesh, as [`Store::insert_mesh`] stores it.
pub fn encode_mesh(mesh: &mammasim_fe::mesh::Mesh) -> std::io::Result<Vec<u8>> {
    deflate(mammasim_io::json_mesh::write_json_mesh(mesh).as_bytes())
}

/// The engine a database URL names.
#[derive(Clone, Copy)]
enum EngineKind {
    Sqlite,
    Postgres,
}

/// Whether `database_url` names an engine the store has (`sqlite:`, `postgres://`,
/// `postgresql://`): the configuration checks it at start with the store's own rule.
pub fn check_database_url(database_url: &str) -> Result<(), StoreError> {
    engine_of(database_url).map(|_| ())
}

fn engine_of(database_url: &str) -> Result<EngineKind, StoreError> {
    if database_url.starts_with("sqlite:") {
        Ok(EngineKind::Sqlite)
    } else if database_url.starts_with("postgres://") || database_url.starts_with("postgresql://") {
        Ok(EngineKind::Postgres)
    } else {
        Err(StoreError::Url(database_url.to_string()))
    }
}

/// How many migrations the database records as applied (0 before the first).
async fn applied_migrations(conn: &mut sqlx::AnyConnection) -> usize {
    sqlx::query("SELECT COUNT(*) AS n FROM _sqlx_migrations WHERE success")
        .fetch_one(conn)
        .await
        .and_then(|r| r.try_get::<i64, _>("n"))
        .map_or(0, |n| n as usize)
}

fn io_err(e: std::io::Error) -> StoreError {
    StoreError::Db(sqlx::Error::Io(e))
}

pub fn now_ms() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_millis() as i64)
        .unwrap_or(0)
}

/// A job as stored.
#[derive(Debug, Clone, Serialize)]
pub struct JobRow {
    pub id: String,
    #[serde(skip)]
    pub tenant: String,
    pub kind: String,
    pub status: String,
    pub priority: i64,
    pub attempts: i64,
    pub max_attempts: i64,
    pub cancel_requested: bool,
    pub progress: Option<serde_json::Value>,
    #[serde(skip)]
    pub spec: String,
    #[serde(skip)]
    pub result: Option<String>,
    pub error: Option<serde_json::Value>,
    /// What compiling the job found out at submission (nodes, tets, equations, estimate).
    pub plan: Option<serde_json::Value>,
    pub created_at_ms: i64,
    pub started_at_ms: Option<i64>,
    pub finished_at_ms: Option<i64>,
    #[serde(skip)]
    pub rowid: i64,
    /// The job whose evaluation this child task is (kind `evaluation`).
    #[serde(skip)]
    pub parent_id: Option<String>,
    /// The evaluation's name within its parent.
    #[serde(skip)]
    pub task_key: Option<String>,
}

const COLUMNS: &str = "rowid, id, tenant, kind, status, priority, attempts, max_attempts, \
    cancel_requested, progress, spec, result, error, plan, created_at, started_at, finished_at, \
    parent_id, task_key";

fn row_to_job(r: &AnyRow) -> Result<JobRow, sqlx::Error> {
    let json = |s: Option<String>| s.and_then(|s| serde_json::from_str(&s).ok());
    Ok(JobRow {
        rowid: r.try_get("rowid")?,
        id: r.try_get("id")?,
        tenant: r.try_get("tenant")?,
        kind: r.try_get("kind")?,
        status: r.try_get("status")?,
        priority: r.try_get("priority")?,
        attempts: r.try_get("attempts")?,
        max_attempts: r.try_get("max_attempts")?,
        cancel_requested: r.try_get::<i64, _>("cancel_requested")? != 0,
        progress: json(r.try_get("progress")?),
        spec: r.try_get("spec")?,
        result: r.try_get("result")?,
        error: json(r.try_get("error")?),
        plan: json(r.try_get("plan")?),
        created_at_ms: r.try_get("created_at")?,
        started_at_ms: r.try_get("started_at")?,
        finished_at_ms: r.try_get("finished_at")?,
        parent_id: r.try_get("parent_id")?,
        task_key: r.try_get("task_key")?,
    })
}

/// A new job to queue.
pub struct NewJob<'a> {
    pub tenant: &'a str,
    pub kind: &'a str,
    pub spec: &'a str,
    /// The compiled plan's facts (JSON).
    pub plan: Option<&'a str>,
    pub priority: i64,
    pub idempotency_key: Option<&'a str>,
    /// Hash of the request body, compared when the idempotency key repeats.
    pub request_hash: &'a str,
}

/// A child task of a running job: one of its independent evaluations.
pub struct NewChild<'a> {
    /// Its name within the parent (unique there: inserting it again is a no-op).
    pub key: &'a str,
    /// What to evaluate (JSON).
    pub spec: &'a str,
}

/// A child task as its parent sees it.
#[derive(Debug, Clone)]
pub struct ChildRow {
    pub id: String,
    pub key: String,
    pub status: String,
    pub attempts: i64,
    pub result: Option<String>,
    pub error: Option<serde_json::Value>,
}

/// The outcome of a fenced heartbeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lease {
    Held { cancel_requested: bool },
    Lost,
}

/// The engine holding a [`Store`].
#[derive(Debug, Clone, PartialEq, Eq)]
enum Engine {
    /// An embedded SQLite file, owned by one process; `dir` is its folder, whose
    /// filesystem's free space is checked.
    Sqlite { dir: PathBuf },
    /// A PostgreSQL server shared by any number of processes.
    Postgres,
}

#[derive(Clone)]
pub struct Store {
    pool: AnyPool,
    engine: Engine,
    /// See [`STORE_RESERVE_BYTES`].
    reserve: u64,
}

/// The `sqlite:` URL of a database file (created when missing).
pub fn sqlite_url(path: &Path) -> String {
    // the file name is percent-decoded by the driver: escape what a URL would read
    let mut name = String::new();
    for c in path.display().to_string().chars() {
        match c {
            '%' | '?' | '#' => name.push_str(&format!("%{:02X}", c as u32)),
            c => name.push(c),
        }
    }
    format!("sqlite://{name}?mode=rwc")
}

impl Store {
    /// Opens (creating if needed) an embedded SQLite database file and applies its
    /// migrations.
    pub async fn open(path: &Path) -> Result<Self, StoreError> {
        Self::connect(&sqlite_url(path)).await
    }

    /// Connects to the store at `database_url` (`sqlite://FILE` or `postgres://...`) and
    /// applies its engine's migrations (on PostgreSQL under the migrator's advisory lock, so
    /// that processes starting together apply them once).
    pub async fn connect(database_url: &str) -> Result<Self, StoreError> {
        let pool = Self::pool(database_url).await?;
        Self::migrations(database_url)?.run(&pool.0).await?;
        Ok(Self {
            pool: pool.0,
            engine: pool.1,
            reserve: STORE_RESERVE_BYTES,
        })
    }

    /// Applies the migrations of the store at `database_url` and returns how many were
    /// new (`mammasim migrate`).
    pub async fn migrate(database_url: &str) -> Result<usize, StoreError> {
        let (pool, _) = Self::pool(database_url).await?;
        let migrator = Self::migrations(database_url)?;
        let mut conn = pool.acquire().await?;
        let before = applied_migrations(&mut conn).await;
        migrator.run(&mut *conn).await?;
        let after = applied_migrations(&mut conn).await;
        Ok(after.saturating_sub(before))
    }

    fn migrations(database_url: &str) -> Result<&'static Migrator, StoreError> {
        match engine_of(database_url)? {
            EngineKind::Sqlite => Ok(&SQLITE_MIGRATIONS),
            EngineKind::Postgres => Ok(&POSTGRES_MIGRATIONS),
        }
    }

    async fn pool(database_url: &str) -> Result<(AnyPool, Engine), StoreError> {
        sqlx::any::install_default_drivers();
        let opts = AnyConnectOptions::from_str(database_url)?;
        match engine_of(database_url)? {
            EngineKind::Sqlite => {
                let sqlite = sqlx::sqlite::SqliteConnectOptions::from_str(database_url)?;
                let dir = match sqlite.get_filename().parent() {
                    Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                    _ => PathBuf::from("."),
                };
                let pool = AnyPoolOptions::new()
                    .max_connections(8)
                    .after_connect(|conn, _| {
                        Box::pin(async move {
                            // per connection: a writer waits for the lock rather than fail
                            conn.execute("PRAGMA busy_timeout = 10000").await?;
                            conn.execute("PRAGMA foreign_keys = ON").await?;
                            conn.execute("PRAGMA journal_mode = WAL").await?;
                            Ok(())
                        })
                    })
                    .connect_with(opts)
                    .await?;
                Ok((pool, Engine::Sqlite { dir }))
            }
            EngineKind::Postgres => {
                let pool = AnyPoolOptions::new()
                    .max_connections(8)
                    .connect_with(opts)
                    .await?;
                Ok((pool, Engine::Postgres))
            }
        }
    }

    /// The same store with another free-space reserve (bytes; see [`STORE_RESERVE_BYTES`]).
    pub fn with_reserve(mut self, reserve: u64) -> Self {
        self.reserve = reserve;
        self
    }

    /// A connection of its own with a write transaction open on it. On SQLite an
    /// `IMMEDIATE` one: the write lock is taken (waiting up to the busy timeout) before the
    /// first read, so a write after a read cannot fail to upgrade a snapshot that another
    /// writer made stale. On PostgreSQL rows are locked as they are written (and the claim
    /// skips locked ones). End it with [`Store::end`].
    async fn begin_write(&self) -> Result<PoolConnection<Any>, StoreError> {
        let mut conn = self.pool.acquire().await?;
        let begin = match self.engine {
            Engine::Sqlite { .. } => "BEGIN IMMEDIATE",
            Engine::Postgres => "BEGIN",
        };
        sqlx::query(begin).execute(&mut *conn).await?;
        Ok(conn)
    }

    /// Commits the transaction of [`Store::begin_immediate`] when `work` succeeded; when
    /// `work` or the commit failed (a full disk fails at the commit) rolls it back and closes
    /// the connection instead of returning it to the pool, so that no later statement runs
    /// inside a transaction that will never commit.
    async fn end<T>(
        &self,
        mut conn: PoolConnection<Any>,
        work: Result<T, StoreError>,
    ) -> Result<T, StoreError> {
        let outcome = match work {
            Ok(v) => sqlx::query("COMMIT")
                .execute(&mut *conn)
                .await
                .map(|_| v)
                .map_err(StoreError::from),
            Err(e) => Err(e),
        };
        if outcome.is_err() {
            let _ = sqlx::query("ROLLBACK").execute(&mut *conn).await;
            let _ = conn.close().await;
        }
        outcome
    }

    /// Bytes an unprivileged writer may still use on an embedded store's filesystem (None
    /// on a server, which keeps its own disk).
    pub fn available_bytes(&self) -> Result<Option<u64>, StoreError> {
        let Engine::Sqlite { dir } = &self.engine else {
            return Ok(None);
        };
        let s = rustix::fs::statvfs(dir).map_err(|e| io_err(e.into()))?;
        Ok(Some(s.f_bavail.saturating_mul(s.f_frsize)))
    }

    /// Refuses a new write (a job, an upload) when an embedded store's free space is below
    /// the reserve, or gone; the results of running jobs may still use the reserve.
    pub fn check_space(&self) -> Result<(), StoreError> {
        let Some(available) = self.available_bytes()? else {
            return Ok(());
        };
        if available < self.reserve.max(1) {
            return Err(StoreError::NoSpace {
                available,
                reserve: self.reserve,
            });
        }
        Ok(())
    }

    /// Readiness: the store reads, commits a write, and has its free-space reserve.
    pub async fn ping(&self) -> Result<(), StoreError> {
        sqlx::query("SELECT 1").execute(&self.pool).await?;
        let mut conn = self.begin_write().await?;
        let probe = sqlx::query(
            "INSERT INTO readiness (id, at) VALUES (1, $1) \
             ON CONFLICT (id) DO UPDATE SET at = excluded.at",
        )
        .bind(now_ms())
        .execute(&mut *conn)
        .await
        .map(|_| ())
        .map_err(StoreError::from);
        self.end(conn, probe).await?;
        self.check_space()
    }

    /// Queues a job; with an idempotency key already used by this tenant returns the first
    /// job (same request) or `IdempotencyConflict` (different request). The flag tells
    /// whether the job is new.
    pub async fn insert_job(&self, job: NewJob<'_>) -> Result<(JobRow, bool), StoreError> {
        self.check_space()?;
        let mut conn = self.begin_write().await?;
        let work = async {
            if let Some(key) = job.idempotency_key {
                if self.engine == Engine::Postgres {
                    // SQLite's write lock is the whole database's; here one key's inserts
                    // queue behind each other until the transaction ends
                    sqlx::query("SELECT CAST(pg_advisory_xact_lock(hashtextextended($1, 0)) AS TEXT)")
                        // (two keys that share a hash only wait for each other)
                        .bind(format!("{}/{key}", job.tenant))
                        .execute(&mut *conn)
                        .await?;
                }
                let q = format!(
                    "SELECT {COLUMNS}, request_hash FROM jobs WHERE tenant = $1 AND idempotency_key = $2"
                );
                if let Some(r) = sqlx::query(&q)
                    .bind(job.tenant)
                    .bind(key)
                    .fetch_optional(&mut *conn)
                    .await?
                {
                    let hash: Option<String> = r.try_get("request_hash")?;
                    return if hash.as_deref() == Some(job.request_hash) {
                        Ok((row_to_job(&r)?, false))
                    } else {
                        Err(StoreError::IdempotencyConflict)
                    };
                }
            }
            // the write lock (SQLite) or the key's lock (PostgreSQL) is held since the read
            // above: no other insert of this key can come between
            let id = uuid::Uuid::new_v4().to_string();
            sqlx::query(
                "INSERT INTO jobs (id, tenant, kind, status, priority, spec, plan, \
                 idempotency_key, request_hash, created_at) \
                 VALUES ($1, $2, $3, 'queued', $4, $5, $6, $7, $8, $9)",
            )
            .bind(&id)
            .bind(job.tenant)
            .bind(job.kind)
            .bind(job.priority)
            .bind(job.spec)
            .bind(job.plan)
            .bind(job.idempotency_key)
            .bind(job.request_hash)
            .bind(now_ms())
            .execute(&mut *conn)
            .await?;
            let q = format!("SELECT {COLUMNS} FROM jobs WHERE id = $1");
            let row = row_to_job(&sqlx::query(&q).bind(&id).fetch_one(&mut *conn).await?)?;
            Ok((row, true))
        }
        .await;
        // the 202 is sent only once this commit has returned
        self.end(conn, work).await
    }

    pub async fn get_job(&self, tenant: &str, id: &str) -> Result<Option<JobRow>, StoreError> {
        let q = format!("SELECT {COLUMNS} FROM jobs WHERE tenant = $1 AND id = $2");
        let r = sqlx::query(&q)
            .bind(tenant)
            .bind(id)
            .fetch_optional(&self.pool)
            .await?;
        Ok(r.map(|r| row_to_job(&r)).transpose()?)
    }

    /// One page of a tenant's jobs, newest first; `after` is the rowid of the last job of the
    /// previous page.
    pub async fn list_jobs(
        &self,
        tenant: &str,
        status: Option<&str>,
        page_size: i64,
        after: Option<i64>,
    ) -> Result<Vec<JobRow>, StoreError> {
        let q = format!(
            "SELECT {COLUMNS} FROM jobs WHERE tenant = $1 AND parent_id IS NULL \
             AND ($2 IS NULL OR status = $2) \
             AND ($3 IS NULL OR rowid < $3) ORDER BY rowid DESC LIMIT $4"
        );
        let rows = sqlx::query(&q)
            .bind(tenant)
            .bind(status)
            .bind(after)
            .bind(page_size)
            .fetch_all(&self.pool)
            .await?;
        rows.iter()
            .map(|r| row_to_job(r).map_err(Into::into))
            .collect()
    }

    /// Cancels a queued job at once, or flags a running one for its worker; its child tasks
    /// likewise.
    pub async fn request_cancel(
        &self,
        tenant: &str,
        id: &str,
    ) -> Result<Option<JobRow>, StoreError> {
        let now = now_ms();
        sqlx::query(
            "UPDATE jobs SET status = 'cancelled', finished_at = $1, lease_owner = NULL \
             WHERE tenant = $2 AND (id = $3 OR parent_id = $3) AND status = 'queued'",
        )
        .bind(now)
        .bind(tenant)
        .bind(id)
        .execute(&self.pool)
        .await?;
        sqlx::query(
            "UPDATE jobs SET cancel_requested = 1 \
             WHERE tenant = $1 AND (id = $2 OR parent_id = $2) AND status = 'running'",
        )
        .bind(tenant)
        .bind(id)
        .execute(&self.pool)
        .await?;
        self.get_job(tenant, id).await
    }

    /// Claims the next queued job for `owner` with a lease of `lease_ms`: the highest
    /// priority first, a running job's child tasks before other jobs, then the oldest.
    pub async fn claim(&self, owner: &str, lease_ms: i64) -> Result<Option<JobRow>, StoreError> {
        self.claim_of(owner, lease_ms, None).await
    }

    /// Claims the next queued child task of `parent` (its parent's worker runs its own
    /// children while it waits for them).
    pub async fn claim_child(
        &self,
        parent: &str,
        owner: &str,
        lease_ms: i64,
    ) -> Result<Option<JobRow>, StoreError> {
        self.claim_of(owner, lease_ms, Some(parent)).await
    }

    async fn claim_of(
        &self,
        owner: &str,
        lease_ms: i64,
        parent: Option<&str>,
    ) -> Result<Option<JobRow>, StoreError> {
        let now = now_ms();
        // PostgreSQL: concurrent claimers skip the row another one has locked rather than
        // wait for it (and then find it taken)
        let skip_locked = match self.engine {
            Engine::Sqlite { .. } => "",
            Engine::Postgres => " FOR UPDATE SKIP LOCKED",
        };
        // the next queued job in the order of the partial index `jobs_queue`, or a parent's
        // next child (through `jobs_children`)
        let of_parent = if parent.is_some() {
            "AND parent_id = $4"
        } else {
            ""
        };
        let q = format!(
            "UPDATE jobs SET status = 'running', lease_owner = $1, lease_expires_at = $2, \
             attempts = attempts + 1, started_at = COALESCE(started_at, $3) \
             WHERE id = (SELECT id FROM jobs WHERE status = 'queued' {of_parent} \
                         ORDER BY priority DESC, (parent_id IS NULL), created_at, rowid \
                         LIMIT 1{skip_locked}) \
             AND status = 'queued' RETURNING {COLUMNS}"
        );
        let mut conn = self.begin_write().await?;
        let work = async {
            let mut claim = sqlx::query(&q).bind(owner).bind(now + lease_ms).bind(now);
            if let Some(p) = parent {
                claim = claim.bind(p);
            }
            let r = claim.fetch_optional(&mut *conn).await?;
            Ok(r.map(|r| row_to_job(&r)).transpose()?)
        }
        .await;
        self.end(conn, work).await
    }

    /// Extends the lease and records progress, fenced on (id, owner, attempt).
    pub async fn heartbeat(
        &self,
        id: &str,
        owner: &str,
        attempt: i64,
        lease_ms: i64,
        progress: Option<&str>,
    ) -> Result<Lease, StoreError> {
        let mut conn = self.begin_write().await?;
        let work = async {
            let r = sqlx::query(
                "UPDATE jobs SET lease_expires_at = $1, progress = COALESCE($2, progress) \
                 WHERE id = $3 AND lease_owner = $4 AND attempts = $5 AND status = 'running' \
                 RETURNING cancel_requested",
            )
            .bind(now_ms() + lease_ms)
            .bind(progress)
            .bind(id)
            .bind(owner)
            .bind(attempt)
            .fetch_optional(&mut *conn)
            .await?;
            Ok(match r {
                Some(r) => Lease::Held {
                    cancel_requested: r.try_get::<i64, _>("cancel_requested")? != 0,
                },
                None => Lease::Lost,
            })
        }
        .await;
        self.end(conn, work).await
    }

    /// Writes the final status, result or error, and the job's artifacts (compressed
    /// here) in one transaction fenced on (id, owner,
    /// attempt); false when the lease was lost (nothing is written then).
    #[allow(clippy::too_many_arguments)]
    pub async fn finish(
        &self,
        id: &str,
        owner: &str,
        attempt: i64,
        status: &str,
        result: Option<&str>,
        error: Option<&str>,
        artifacts: &[mammasim_jobs::Artifact],
    ) -> Result<bool, StoreError> {
        // compressed before the write lock is taken: other writers wait only for the writes
        let blobs = artifacts
            .iter()
            .map(|a| Ok((a.name, a.media_type, deflate(&a.bytes).map_err(io_err)?)))
            .collect::<Result<Vec<_>, StoreError>>()?;
        let mut conn = self.begin_write().await?;
        let work = async {
            let done = sqlx::query(
                "UPDATE jobs SET status = $1, result = $2, error = $3, finished_at = $4, \
                 lease_owner = NULL, lease_expires_at = NULL, \
                 progress = CASE WHEN $1 = 'succeeded' THEN '{\"percent\": 100.0}' ELSE progress END \
                 WHERE id = $5 AND lease_owner = $6 AND attempts = $7 AND status = 'running'",
            )
            .bind(status)
            .bind(result)
            .bind(error)
            .bind(now_ms())
            .bind(id)
            .bind(owner)
            .bind(attempt)
            .execute(&mut *conn)
            .await?;
            if done.rows_affected() != 1 {
                // nothing was written: committing the empty transaction is harmless
                return Ok(false);
            }
            for (name, content_type, data) in blobs {
                Self::write_blob(&mut conn, id, name, content_type, data).await?;
            }
            Ok(true)
        }
        .await;
        self.end(conn, work).await
    }

    /// Whether `owner` still holds `id`'s lease of `attempt`; on PostgreSQL the row stays
    /// locked until the transaction ends, so that the lease cannot pass to another worker
    /// before the fenced write commits.
    async fn holds(
        conn: &mut sqlx::AnyConnection,
        id: &str,
        owner: &str,
        attempt: i64,
    ) -> Result<bool, StoreError> {
        let r = sqlx::query(
            "UPDATE jobs SET lease_expires_at = lease_expires_at \
             WHERE id = $1 AND lease_owner = $2 AND attempts = $3 AND status = 'running'",
        )
        .bind(id)
        .bind(owner)
        .bind(attempt)
        .execute(conn)
        .await?;
        Ok(r.rows_affected() == 1)
    }

    /// Inserts the child tasks of the running job `parent` that are not there yet (a parent
    /// run again after its worker died finds the children of its first run, finished or
    /// not), fenced on the parent's lease; false when the lease was lost. Each child is a
    /// job of kind `evaluation` of the parent's tenant and priority.
    pub async fn insert_children(
        &self,
        parent: &JobRow,
        owner: &str,
        attempt: i64,
        children: &[NewChild<'_>],
    ) -> Result<bool, StoreError> {
        self.check_space()?;
        let mut conn = self.begin_write().await?;
        let work = async {
            if !Self::holds(&mut conn, &parent.id, owner, attempt).await? {
                return Ok(false);
            }
            let now = now_ms();
            for child in children {
                sqlx::query(
                    "INSERT INTO jobs (id, tenant, kind, status, priority, spec, parent_id, \
                     task_key, created_at) VALUES ($1, $2, 'evaluation', 'queued', $3, $4, $5, \
                     $6, $7) ON CONFLICT (parent_id, task_key) WHERE parent_id IS NOT NULL \
                     DO NOTHING",
                )
                .bind(uuid::Uuid::new_v4().to_string())
                .bind(&parent.tenant)
                .bind(parent.priority)
                .bind(child.spec)
                .bind(&parent.id)
                .bind(child.key)
                .bind(now)
                .execute(&mut *conn)
                .await?;
            }
            Ok(true)
        }
        .await;
        self.end(conn, work).await
    }

    /// The child tasks of `parent`, oldest first.
    pub async fn children(&self, parent: &str) -> Result<Vec<ChildRow>, StoreError> {
        let rows = sqlx::query(
            "SELECT id, task_key, status, attempts, result, error FROM jobs \
             WHERE parent_id = $1 ORDER BY rowid",
        )
        .bind(parent)
        .fetch_all(&self.pool)
        .await?;
        rows.iter()
            .map(|r| {
                let error: Option<String> = r.try_get("error")?;
                Ok(ChildRow {
                    id: r.try_get("id")?,
                    key: r
                        .try_get::<Option<String>, _>("task_key")?
                        .unwrap_or_default(),
                    status: r.try_get("status")?,
                    attempts: r.try_get("attempts")?,
                    result: r.try_get("result")?,
                    error: error.and_then(|e| serde_json::from_str(&e).ok()),
                })
            })
            .collect()
    }

    /// Cancels the child tasks of `parent` that have not finished (a failed sibling ends
    /// them): queued ones at once, running ones at their worker's next heartbeat.
    pub async fn cancel_children(&self, parent: &str) -> Result<(), StoreError> {
        sqlx::query(
            "UPDATE jobs SET status = 'cancelled', finished_at = $1, lease_owner = NULL \
             WHERE parent_id = $2 AND status = 'queued'",
        )
        .bind(now_ms())
        .bind(parent)
        .execute(&self.pool)
        .await?;
        sqlx::query(
            "UPDATE jobs SET cancel_requested = 1 WHERE parent_id = $1 AND status = 'running'",
        )
        .bind(parent)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// Stores an output of a running job before it finishes (what its child tasks read),
    /// fenced on its lease; false when the lease was lost.
    pub async fn put_blob(
        &self,
        id: &str,
        owner: &str,
        attempt: i64,
        artifact: &mammasim_jobs::Artifact,
    ) -> Result<bool, StoreError> {
        let data = deflate(&artifact.bytes).map_err(io_err)?;
        let mut conn = self.begin_write().await?;
        let work = async {
            if !Self::holds(&mut conn, id, owner, attempt).await? {
                return Ok(false);
            }
            Self::write_blob(&mut conn, id, artifact.name, artifact.media_type, data).await?;
            Ok(true)
        }
        .await;
        self.end(conn, work).await
    }

    async fn write_blob(
        conn: &mut sqlx::AnyConnection,
        id: &str,
        name: &str,
        content_type: &str,
        data: Vec<u8>,
    ) -> Result<(), StoreError> {
        sqlx::query(
            "INSERT INTO job_blobs (job_id, name, content_type, data) \
             VALUES ($1, $2, $3, $4) ON CONFLICT (job_id, name) DO UPDATE \
             SET content_type = excluded.content_type, data = excluded.data",
        )
        .bind(id)
        .bind(name)
        .bind(content_type)
        .bind(data)
        .execute(conn)
        .await?;
        Ok(())
    }

    /// A stored job output (content type, decompressed bytes).
    pub async fn job_blob(
        &self,
        tenant: &str,
        id: &str,
        name: &str,
    ) -> Result<Option<(String, Vec<u8>)>, StoreError> {
        let r = sqlx::query(
            "SELECT b.content_type, b.data FROM job_blobs b JOIN jobs j ON j.id = b.job_id \
             WHERE j.tenant = $1 AND b.job_id = $2 AND b.name = $3",
        )
        .bind(tenant)
        .bind(id)
        .bind(name)
        .fetch_optional(&self.pool)
        .await?;
        let Some(r) = r else { return Ok(None) };
        let data: Vec<u8> = r.try_get("data")?;
        Ok(Some((
            r.try_get("content_type")?,
            inflate(&data).map_err(io_err)?,
        )))
    }

    /// Re-queues running jobs whose lease expired (or fails them after `max_attempts`).
    /// Returns how many were re-queued and failed.
    pub async fn recover_expired(&self) -> Result<(u64, u64), StoreError> {
        let now = now_ms();
        let failed = sqlx::query(
            "UPDATE jobs SET status = 'failed', finished_at = $1, lease_owner = NULL, \
             error = '{\"title\": \"worker lost\", \"detail\": \"the job lost its worker too often\"}' \
             WHERE status = 'running' AND lease_expires_at < $1 AND attempts >= max_attempts",
        )
        .bind(now)
        .execute(&self.pool)
        .await?
        .rows_affected();
        let requeued = sqlx::query(
            "UPDATE jobs SET status = 'queued', lease_owner = NULL, lease_expires_at = NULL \
             WHERE status = 'running' AND lease_expires_at < $1",
        )
        .bind(now)
        .execute(&self.pool)
        .await?
        .rows_affected();
        Ok((requeued, failed))
    }

    /// At the start of a process that owns the database alone (embedded SQLite), every job
    /// still marked running lost its worker with the previous process: re-queue them all (or
    /// fail those out of attempts). Returns (re-queued, failed).
    pub async fn recover_orphans(&self) -> Result<(u64, u64), StoreError> {
        sqlx::query("UPDATE jobs SET lease_expires_at = 0 WHERE status = 'running'")
            .execute(&self.pool)
            .await?;
        self.recover_expired().await
    }

    /// Puts a running job of `owner` back in the queue (graceful shutdown).
    pub async fn release(&self, id: &str, owner: &str, attempt: i64) -> Result<bool, StoreError> {
        let r = sqlx::query(
            "UPDATE jobs SET status = 'queued', lease_owner = NULL, lease_expires_at = NULL, \
             attempts = attempts - 1 WHERE id = $1 AND lease_owner = $2 AND attempts = $3 \
             AND status = 'running'",
        )
        .bind(id)
        .bind(owner)
        .bind(attempt)
        .execute(&self.pool)
        .await?;
        Ok(r.rows_affected() == 1)
    }

    /// Stores an uploaded mesh: its node and tet counts, info document and `data` from
    /// [`encode_mesh`] (compressed by the caller, off the runtime).
    pub async fn insert_mesh(
        &self,
        tenant: &str,
        name: Option<&str>,
        source_format: &str,
        (nodes, tets): (usize, usize),
        info: &serde_json::Value,
        data: &[u8],
    ) -> Result<String, StoreError> {
        self.check_space()?;
        let id = uuid::Uuid::new_v4().to_string();
        sqlx::query(
            "INSERT INTO meshes (id, tenant, name, source_format, nodes, tets, info, data, created_at) \
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9)",
        )
        .bind(&id)
        .bind(tenant)
        .bind(name)
        .bind(source_format)
        .bind(nodes as i64)
        .bind(tets as i64)
        .bind(info.to_string())
        .bind(data)
        .bind(now_ms())
        .execute(&self.pool)
        .await?;
        Ok(id)
    }

    /// Replaces the info document of a stored mesh.
    pub async fn set_mesh_info(
        &self,
        tenant: &str,
        id: &str,
        info: &serde_json::Value,
    ) -> Result<(), StoreError> {
        sqlx::query("UPDATE meshes SET info = $1 WHERE tenant = $2 AND id = $3")
            .bind(info.to_string())
            .bind(tenant)
            .bind(id)
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    /// The info document of a stored mesh.
    pub async fn mesh_info(
        &self,
        tenant: &str,
        id: &str,
    ) -> Result<Option<serde_json::Value>, StoreError> {
        let r = sqlx::query("SELECT info FROM meshes WHERE tenant = $1 AND id = $2")
            .bind(tenant)
            .bind(id)
            .fetch_optional(&self.pool)
            .await?;
        Ok(match r {
            Some(r) => serde_json::from_str(&r.try_get::<String, _>("info")?).ok(),
            None => None,
        })
    }

    /// Info documents of a tenant's meshes, newest first.
    pub async fn list_meshes(
        &self,
        tenant: &str,
        limit: i64,
    ) -> Result<Vec<serde_json::Value>, StoreError> {
        let rows = sqlx::query(
            "SELECT info FROM meshes WHERE tenant = $1 ORDER BY created_at DESC, rowid DESC LIMIT $2",
        )
        .bind(tenant)
        .bind(limit)
        .fetch_all(&self.pool)
        .await?;
        Ok(rows
            .iter()
            .filter_map(|r| r.try_get::<String, _>("info").ok())
            .filter_map(|s| serde_json::from_str(&s).ok())
            .collect())
    }

    /// The stored mesh as saved (decode it with [`decode_mesh`], off the runtime).
    pub async fn load_mesh_data(
        &self,
        tenant: &str,
        id: &str,
    ) -> Result<Option<Vec<u8>>, StoreError> {
        self.data_of(
            "SELECT data FROM meshes WHERE tenant = $1 AND id = $2",
            tenant,
            id,
        )
        .await
    }

    /// The `data` column of one tenant's row (`sql` selects it by tenant and id).
    async fn data_of(
        &self,
        sql: &'static str,
        tenant: &str,
        id: &str,
    ) -> Result<Option<Vec<u8>>, StoreError> {
        let r = sqlx::query(sql)
            .bind(tenant)
            .bind(id)
            .fetch_optional(&self.pool)
            .await?;
        Ok(match r {
            Some(r) => Some(r.try_get("data")?),
            None => None,
        })
    }

    /// Stores an uploaded trace (`data`: its CSV from [`deflate`]) with its info document
    /// (which must already carry its `id`).
    pub async fn insert_trace(
        &self,
        tenant: &str,
        id: &str,
        info: &serde_json::Value,
        data: &[u8],
    ) -> Result<(), StoreError> {
        self.check_space()?;
        sqlx::query(
            "INSERT INTO traces (id, tenant, info, data, created_at) VALUES ($1, $2, $3, $4, $5)",
        )
        .bind(id)
        .bind(tenant)
        .bind(info.to_string())
        .bind(data)
        .bind(now_ms())
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// The stored (deflated CSV) data of a tenant's trace.
    pub async fn load_trace_data(
        &self,
        tenant: &str,
        id: &str,
    ) -> Result<Option<Vec<u8>>, StoreError> {
        self.data_of(
            "SELECT data FROM traces WHERE tenant = $1 AND id = $2",
            tenant,
            id,
        )
        .await
    }

    /// Info documents of a tenant's traces (one, or all newest first).
    pub async fn trace_infos(
        &self,
        tenant: &str,
        id: Option<&str>,
    ) -> Result<Vec<serde_json::Value>, StoreError> {
        let rows = sqlx::query(
            "SELECT info FROM traces WHERE tenant = $1 AND ($2 IS NULL OR id = $2) \
             ORDER BY created_at DESC, rowid DESC LIMIT 500",
        )
        .bind(tenant)
        .bind(id)
        .fetch_all(&self.pool)
        .await?;
        Ok(rows
            .iter()
            .filter_map(|r| r.try_get::<String, _>("info").ok())
            .filter_map(|s| serde_json::from_str(&s).ok())
            .collect())
    }

    /// Seconds spent in finished solves, and how many.
    pub async fn solve_seconds(&self) -> Result<(f64, i64), StoreError> {
        let r = sqlx::query(
            "SELECT CAST(COALESCE(SUM(finished_at - started_at), 0) AS BIGINT) AS ms, \
             COUNT(*) AS n FROM jobs \
             WHERE status IN ('succeeded', 'failed', 'cancelled') AND started_at IS NOT NULL",
        )
        .fetch_one(&self.pool)
        .await?;
        Ok((r.try_get::<i64, _>("ms")? as f64 / 1000.0, r.try_get("n")?))
    }

    /// Jobs per status (for metrics).
    pub async fn counts(&self) -> Result<Vec<(String, i64)>, StoreError> {
        let rows = sqlx::query("SELECT status, COUNT(*) AS n FROM jobs GROUP BY status")
            .fetch_all(&self.pool)
            .await?;
        rows.iter()
            .map(|r| Ok((r.try_get("status")?, r.try_get("n")?)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stored mesh that cannot be read says why (it used to read as "no uploaded mesh").
    #[test]
    fn a_corrupt_stored_mesh_is_an_error_that_says_why() {
        let e = decode_mesh(b"not zlib at all").unwrap_err();
        assert!(e.contains("not zlib data"), "{e}");
        let e = decode_mesh(&deflate(b"{\"nodes\": 3}").unwrap()).unwrap_err();
        assert!(!e.is_empty());
        let mesh = mammasim_fe::mesh::generate::box_mesh(1.0, 1.0, 1.0, [1, 1, 1]);
        let back = decode_mesh(&encode_mesh(&mesh).unwrap()).unwrap();
        assert_eq!(back.tets, mesh.tets);
        let e = decode_trace(b"garbage").unwrap_err();
        assert!(e.contains("not zlib data"), "{e}");
    }
}
