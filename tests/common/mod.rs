//! What the service and command-line tests share: a temporary data folder, a server on a
//! free loopback port, a client whose calls answer (status, JSON), bytes or a whole
//! [`Reply`], and the `mammasim` binary run to its end, so that each test reads as the
//! requests it makes.

#![allow(dead_code)]

pub mod contract;

use mammasim::api::{start, Config, Running};
use serde_json::Value;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// A temporary folder, removed when dropped.
pub struct TempDir(pub std::path::PathBuf);

impl TempDir {
    pub fn new(prefix: &str) -> Self {
        let p = std::env::temp_dir().join(format!(
            "mammasim-{prefix}-{}-{}",
            std::process::id(),
            uuid::Uuid::new_v4()
        ));
        std::fs::create_dir_all(&p).expect("temporary folder");
        Self(p)
    }

    /// A path inside the folder.
    pub fn join(&self, path: impl AsRef<std::path::Path>) -> std::path::PathBuf {
        self.0.join(path)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The engines a store can run on; the store's and the service's lifecycle tests run on each
/// ([`on_each_engine!`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Engine {
    /// The embedded SQLite file in the server's data folder.
    Sqlite,
    /// The PostgreSQL server of `MAMMASIM_TEST_POSTGRES` (default [`POSTGRES`]), one fresh
    /// schema per test.
    Postgres,
}

/// A loopback port free at the time of asking (for a process the test starts).
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .expect("a free port")
        .local_addr()
        .expect("its address")
        .port()
}

/// The PostgreSQL database the tests use unless `MAMMASIM_TEST_POSTGRES` names another.
pub const POSTGRES: &str = "postgres://postgres@127.0.0.1:5432/test";

impl Engine {
    /// A fresh, empty store for one test: None for SQLite (the server makes its file in its
    /// data folder); on PostgreSQL the URL of a new schema, so that tests running at once
    /// never see each other's rows. Schemas that earlier runs left behind over an hour ago
    /// are dropped here. Panics when PostgreSQL does not answer: these tests must run.
    pub async fn fresh_database_url(self) -> Option<String> {
        match self {
            Engine::Sqlite => None,
            Engine::Postgres => Some(fresh_postgres_schema().await),
        }
    }
}

async fn fresh_postgres_schema() -> String {
    use sqlx::Connection;
    let base = std::env::var("MAMMASIM_TEST_POSTGRES").unwrap_or_else(|_| POSTGRES.to_string());
    let mut conn = match sqlx::PgConnection::connect(&base).await {
        Ok(c) => c,
        Err(e) => panic!("PostgreSQL at {base} does not answer ({e}); the store's tests need it"),
    };
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let old: Vec<String> = sqlx::query_scalar(
        "SELECT nspname::text FROM pg_namespace WHERE nspname LIKE 'mammasim\\_test\\_%'",
    )
    .fetch_all(&mut conn)
    .await
    .unwrap_or_default();
    for name in old {
        let made: Option<u64> = name.split('_').nth(2).and_then(|t| t.parse().ok());
        if made.is_some_and(|t| t + 3600 < now) {
            let _ = sqlx::query(&format!("DROP SCHEMA IF EXISTS \"{name}\" CASCADE"))
                .execute(&mut conn)
                .await;
        }
    }
    let schema = format!("mammasim_test_{now}_{}", uuid::Uuid::new_v4().simple());
    sqlx::query(&format!("CREATE SCHEMA \"{schema}\""))
        .execute(&mut conn)
        .await
        .expect("a test schema");
    let join = if base.contains('?') { '&' } else { '?' };
    format!("{base}{join}options=-c%20search_path%3D{schema}")
}

/// `on_each_engine!(name)`: the test `async fn name(engine: Engine)` run on SQLite
/// (`name::sqlite`) and on PostgreSQL (`name::postgres`), one body for both.
#[macro_export]
macro_rules! on_each_engine {
    ($($name:ident),* $(,)?) => {$(
        mod $name {
            #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
            async fn sqlite() {
                super::$name($crate::common::Engine::Sqlite).await
            }
            #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
            async fn postgres() {
                super::$name($crate::common::Engine::Postgres).await
            }
        }
    )*};
}

/// The configuration of a test server: loopback, a free port, two workers, no keys.
pub fn config(data_dir: &std::path::Path) -> Config {
    Config {
        bind: "127.0.0.1:0".parse().expect("address"),
        data_dir: data_dir.to_path_buf(),
        database_url: None,
        workers: 2,
        job_body_limit: 64 << 20,
        upload_body_limit: 64 << 20,
        api_keys: vec![],
        store_reserve_bytes: 1 << 20,
        lease_ms: Config::default().lease_ms,
        job_threads: 0,
        serves: mammasim::api::Serves::Api,
    }
}

/// A whole response: its status, its headers and its body read to the end (an event
/// stream too, until the server closes it).
pub struct Reply {
    pub status: u16,
    pub headers: reqwest::header::HeaderMap,
    pub body: Vec<u8>,
}

impl Reply {
    /// A header's value; panics when the header is absent.
    #[track_caller]
    pub fn header(&self, name: &str) -> &str {
        let Some(value) = self.headers.get(name) else {
            panic!("no {name} header");
        };
        value.to_str().expect("a text header")
    }

    /// The `location` header: where the created resource is.
    #[track_caller]
    pub fn location(&self) -> String {
        self.header("location").to_string()
    }

    /// The body as JSON; panics when it is not JSON.
    #[track_caller]
    pub fn json(&self) -> Value {
        match serde_json::from_slice(&self.body) {
            Ok(v) => v,
            Err(e) => panic!("{}: not JSON ({e}): {}", self.status, self.text()),
        }
    }

    /// The body as text.
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }

    /// Asserts a problem document: this status, `application/problem+json`, and the
    /// `pointer` when one is given. Returns the document (null when the body is not JSON).
    #[track_caller]
    pub fn problem(&self, status: u16, pointer: Option<&str>) -> Value {
        assert_eq!(self.status, status, "{}", self.text());
        assert_eq!(self.header("content-type"), "application/problem+json");
        let p: Value = serde_json::from_slice(&self.body).unwrap_or(Value::Null);
        if let Some(pointer) = pointer {
            assert_eq!(p["pointer"], pointer, "{p}");
        }
        p
    }
}

/// A client for a server at `base` (`http://host:port`).
#[derive(Clone)]
pub struct Api {
    pub base: String,
    pub client: reqwest::Client,
}

impl Api {
    pub fn new(base: &str) -> Self {
        Self {
            base: base.to_string(),
            client: reqwest::Client::new(),
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// Sends a request built on `self.client` and reads the whole reply, which must be
    /// what openapi.yaml documents for the operation ([`contract::check`]).
    pub async fn send(&self, request: reqwest::RequestBuilder) -> Reply {
        let request = request.build().expect("a request");
        let method = request.method().to_string();
        let path = request.url().path().to_string();
        let sent = request
            .body()
            .and_then(|b| b.as_bytes())
            .map(<[u8]>::to_vec)
            .unwrap_or_default();
        let r = self
            .client
            .execute(request)
            .await
            .expect("the server answers");
        let status = r.status().as_u16();
        let headers = r.headers().clone();
        let body = r.bytes().await.expect("body").to_vec();
        let content_type = headers
            .get("content-type")
            .and_then(|v| v.to_str().ok())
            .unwrap_or("");
        contract::check(&method, &path, status, content_type, &body);
        contract::check_accepted_request(&method, &path, status, &sent);
        Reply {
            status,
            headers,
            body,
        }
    }

    /// `GET path` as (status, JSON body or null).
    pub async fn get(&self, path: &str) -> (u16, Value) {
        let r = self.get_reply(path).await;
        (
            r.status,
            serde_json::from_slice(&r.body).unwrap_or(Value::Null),
        )
    }

    /// `GET path`'s body, which must be JSON (whatever the status).
    pub async fn get_json(&self, path: &str) -> Value {
        self.get_reply(path).await.json()
    }

    /// `GET path` as (status, body as text).
    pub async fn get_text(&self, path: &str) -> (u16, String) {
        let r = self.get_reply(path).await;
        (r.status, r.text())
    }

    /// `GET path` as (status, content type, bytes).
    pub async fn get_bytes(&self, path: &str) -> (u16, String, Vec<u8>) {
        let r = self.get_reply(path).await;
        let ct = r
            .headers
            .get("content-type")
            .and_then(|v| v.to_str().ok())
            .unwrap_or("")
            .to_string();
        (r.status, ct, r.body)
    }

    /// `GET path` as a whole reply.
    pub async fn get_reply(&self, path: &str) -> Reply {
        self.get_with_headers(path, &[]).await
    }

    /// `GET path` with extra headers (`authorization`, ...) as a whole reply.
    pub async fn get_with_headers(&self, path: &str, headers: &[(&str, &str)]) -> Reply {
        let mut r = self.client.get(self.url(path));
        for (name, value) in headers {
            r = r.header(*name, *value);
        }
        self.send(r).await
    }

    /// `POST path` with a JSON body as (status, JSON body or null).
    pub async fn post_json(&self, path: &str, body: &Value) -> (u16, Value) {
        let r = self.post(path, body).await;
        (
            r.status,
            serde_json::from_slice(&r.body).unwrap_or(Value::Null),
        )
    }

    /// `POST path` with raw bytes as (status, JSON body or null).
    pub async fn post_bytes(&self, path: &str, body: Vec<u8>) -> (u16, Value) {
        let r = self.upload(path, body, &[]).await;
        (
            r.status,
            serde_json::from_slice(&r.body).unwrap_or(Value::Null),
        )
    }

    /// `POST path` with a JSON body as a whole reply.
    pub async fn post(&self, path: &str, body: &Value) -> Reply {
        self.post_with_headers(path, body, &[]).await
    }

    /// `POST path` with a JSON body and extra headers (`Idempotency-Key`, ...).
    pub async fn post_with_headers(
        &self,
        path: &str,
        body: &Value,
        headers: &[(&str, &str)],
    ) -> Reply {
        let mut r = self.client.post(self.url(path)).json(body);
        for (name, value) in headers {
            r = r.header(*name, *value);
        }
        self.send(r).await
    }

    /// `POST path` with a raw body (a mesh or trace file) and extra headers.
    pub async fn upload(
        &self,
        path: &str,
        body: impl Into<reqwest::Body>,
        headers: &[(&str, &str)],
    ) -> Reply {
        let mut r = self.client.post(self.url(path)).body(body);
        for (name, value) in headers {
            r = r.header(*name, *value);
        }
        self.send(r).await
    }

    /// `POST {job}/cancel` (no body); its status.
    pub async fn cancel(&self, job: &str) -> u16 {
        let r = self.client.post(self.url(&format!("{job}/cancel")));
        self.send(r).await.status
    }

    /// Submits a job (expects 202) and returns its resource.
    pub async fn submit(&self, job: &Value) -> Value {
        let (status, body) = self.post_json("/v1/jobs", job).await;
        assert_eq!(status, 202, "{body}");
        body
    }

    /// Polls the job at `job` (its location, `/v1/jobs/{id}`) every 50 ms until its status
    /// is `want` and returns it; fails when that takes longer than `limit`.
    pub async fn wait_status(&self, job: &str, want: &str, limit: Duration) -> Value {
        let t0 = Instant::now();
        loop {
            let j = self.get_json(job).await;
            if j["status"] == want {
                return j;
            }
            assert!(
                t0.elapsed() < limit,
                "still {} after {limit:?}",
                j["status"]
            );
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    /// Polls a job until it is in a final state (within `limit`) and returns it.
    pub async fn wait_finished(&self, id: &str, limit: Duration) -> Value {
        let t0 = Instant::now();
        loop {
            let (_, job) = self.get(&format!("/v1/jobs/{id}")).await;
            if ["succeeded", "failed", "cancelled"].contains(&job["status"].as_str().unwrap_or(""))
            {
                return job;
            }
            assert!(
                t0.elapsed() < limit,
                "job {id} still {} after {limit:?}",
                job["status"]
            );
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    /// Waits (within `limit`) until the server accepts connections: `/readyz` answers.
    pub async fn wait_ready(&self, limit: Duration) {
        let t0 = Instant::now();
        while self.client.get(self.url("/readyz")).send().await.is_err() {
            assert!(t0.elapsed() < limit, "server did not come up");
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    /// A mesh uploaded in the native JSON format; its id.
    pub async fn upload_mesh(&self, mesh: &mammasim::fe::mesh::Mesh, name: &str) -> String {
        let json = mammasim::io::json_mesh::write_json_mesh(mesh);
        let (status, body) = self
            .post_bytes(
                &format!("/v1/meshes?format=json&name={name}"),
                json.into_bytes(),
            )
            .await;
        assert_eq!(status, 201, "{body}");
        body["id"].as_str().expect("an id").to_string()
    }

    /// Posts `bytes` of body on a raw connection and returns the response's status.
    pub async fn oversize_post_status(&self, path: &str, bytes: usize) -> u16 {
        self.oversize_post(path, bytes).await.0
    }

    /// Posts `bytes` of body on a raw connection: the response's status and its head (the
    /// status line and headers, lower-cased).
    ///
    /// The server answers 413 and closes the connection without reading the rest of the
    /// body; an HTTP client that writes the whole body first sees a broken pipe instead
    /// of the answer (curl reads it). So the body is written by its own task, whose write
    /// errors are expected, while this one reads the status line.
    pub async fn oversize_post(&self, path: &str, bytes: usize) -> (u16, String) {
        use tokio::io::{AsyncReadExt, AsyncWriteExt};
        let addr = self.base.trim_start_matches("http://").to_string();
        let stream = tokio::net::TcpStream::connect(&addr).await.unwrap();
        let (mut read, mut write) = stream.into_split();
        let head = format!(
            "POST {path} HTTP/1.1\r\nhost: {addr}\r\ncontent-type: application/json\r\n\
             content-length: {bytes}\r\nconnection: close\r\n\r\n"
        );
        let writer = tokio::spawn(async move {
            write.write_all(head.as_bytes()).await?;
            let chunk = vec![b'x'; 64 << 10];
            let mut sent = 0;
            while sent < bytes {
                let n = chunk.len().min(bytes - sent);
                write.write_all(&chunk[..n]).await?;
                sent += n;
            }
            Ok::<_, std::io::Error>(())
        });
        let mut answer = Vec::new();
        let mut buf = [0u8; 1024];
        while !answer.windows(4).any(|w| w == b"\r\n\r\n") {
            let n = tokio::time::timeout(Duration::from_secs(20), read.read(&mut buf))
                .await
                .expect("the server answers an oversize body")
                .unwrap();
            assert!(n > 0, "connection closed before a status line");
            answer.extend_from_slice(&buf[..n]);
        }
        writer.abort();
        let text = String::from_utf8_lossy(&answer).to_lowercase();
        let status = text.split_whitespace().nth(1).unwrap().parse().unwrap();
        (status, text)
    }
}

/// A running server with its data folder; its client's calls are the server's
/// (`server.get(...)`, through `Deref` to [`Api`]).
pub struct Server {
    pub running: Option<Running>,
    pub api: Api,
    pub dir: TempDir,
}

impl std::ops::Deref for Server {
    type Target = Api;
    fn deref(&self) -> &Api {
        &self.api
    }
}

impl Server {
    pub async fn start() -> Self {
        Self::start_with(|_| {}).await
    }

    /// A server on a fresh data folder, its [`config`] changed by `change` first.
    pub async fn start_with(change: impl FnOnce(&mut Config)) -> Self {
        Self::start_on_with(Engine::Sqlite, change).await
    }

    /// A server on a fresh store of `engine`.
    pub async fn start_on(engine: Engine) -> Self {
        Self::start_on_with(engine, |_| {}).await
    }

    /// A server on a fresh store of `engine`, its [`config`] changed by `change` first.
    pub async fn start_on_with(engine: Engine, change: impl FnOnce(&mut Config)) -> Self {
        let dir = TempDir::new("svc");
        let mut config = config(&dir.0);
        config.database_url = engine.fresh_database_url().await;
        change(&mut config);
        Self::with_config(config, dir).await
    }

    pub async fn with_config(config: Config, dir: TempDir) -> Self {
        let running = start(config).await.expect("server starts");
        let addr = running.addr.expect("the test server listens");
        let api = Api::new(&format!("http://{addr}"));
        Self {
            running: Some(running),
            api,
            dir,
        }
    }

    pub async fn stop(mut self) {
        if let Some(r) = self.running.take() {
            r.stop().await;
        }
    }

    /// Stops the server, giving running solves `grace` to finish, and hands back its data
    /// folder (to start again on).
    pub async fn stop_with_grace(mut self, grace: Duration) -> TempDir {
        if let Some(r) = self.running.take() {
            r.stop_with_grace(grace).await;
        }
        self.dir
    }
}

/// The `mammasim` binary, to be given its arguments.
pub fn mammasim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mammasim"))
}

/// Runs `command` to its end and asserts that it succeeded (its stderr in the message).
#[track_caller]
pub fn succeeds(command: &mut Command) -> Output {
    let out = command.output().expect("the command runs");
    assert!(
        out.status.success(),
        "{command:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
