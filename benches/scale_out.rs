//! Benchmark (issue 21): scale-out on PostgreSQL.
//!
//! 1. The claim's latency with 10,000 jobs queued, on SQLite and on PostgreSQL: the
//!    store's own `claim`, timed 200 times (median and 95th percentile), with 10,000
//!    finished jobs beside the queued ones.
//! 2. The same calibration (9 dynamic evaluations and a drive-noise check, the coarse
//!    phantom, a synthetic trace) run by one API process and worker processes, each
//!    `mammasim` built by this bench: one worker on one solver thread (a one-core host),
//!    two such workers (two hosts), and one worker on both cores (`job_threads` 2, this
//!    machine's default for a lone job). The first two give the scaling in hosts; the last
//!    what a second process gains over one that already uses both cores.
//!
//! It prints both tables and how far the queue would carry more hosts.
//! `cargo bench --bench scale_out` (`MAMMASIM_TEST_POSTGRES` names the server, default
//! `postgres://postgres@127.0.0.1:5432/test`); `-- --claims-only` skips the calibrations.

#[path = "../tests/common/mod.rs"]
mod test_common;

use mammasim::store::{NewJob, Store};
use sqlx::Connection;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};
use test_common::{free_port, Api};

/// How long a started process may take to answer its readiness probe.
const READY: Duration = Duration::from_secs(30);

const POSTGRES: &str = "postgres://postgres@127.0.0.1:5432/test";
const QUEUED: usize = 10_000;
const CLAIMS: usize = 200;

/// A fresh schema of the benchmark's own on the PostgreSQL server (dropped at the end).
async fn schema(base: &str, name: &str) -> String {
    let mut conn = sqlx::PgConnection::connect(base)
        .await
        .expect("PostgreSQL answers");
    for q in [
        format!("DROP SCHEMA IF EXISTS {name} CASCADE"),
        format!("CREATE SCHEMA {name}"),
    ] {
        sqlx::query(&q).execute(&mut conn).await.expect(&q);
    }
    let join = if base.contains('?') { '&' } else { '?' };
    format!("{base}{join}options=-c%20search_path%3D{name}")
}

async fn drop_schema(base: &str, name: &str) {
    if let Ok(mut conn) = sqlx::PgConnection::connect(base).await {
        let _ = sqlx::query(&format!("DROP SCHEMA IF EXISTS {name} CASCADE"))
            .execute(&mut conn)
            .await;
    }
}

fn job() -> NewJob<'static> {
    NewJob {
        tenant: "bench",
        kind: "static",
        spec: "{}",
        plan: None,
        priority: 0,
        idempotency_key: None,
        request_hash: "h",
    }
}

/// Median and 95th percentile of the claim, ms, with `QUEUED` jobs waiting and as many
/// finished.
async fn claim_latency(store: &Store) -> (f64, f64) {
    for _ in 0..2 * QUEUED {
        store.insert_job(job()).await.expect("a job");
    }
    // half of them finished, as a store that has run for a while holds them
    for _ in 0..QUEUED {
        let j = store.claim("filler", 60_000).await.unwrap().unwrap();
        store
            .finish(
                &j.id,
                "filler",
                j.attempts,
                "succeeded",
                Some("{}"),
                None,
                &[],
            )
            .await
            .unwrap();
    }
    let mut ms = Vec::with_capacity(CLAIMS);
    for _ in 0..CLAIMS {
        let t = Instant::now();
        let j = store.claim("bench", 60_000).await.unwrap();
        ms.push(t.elapsed().as_secs_f64() * 1e3);
        assert!(j.is_some());
    }
    ms.sort_by(f64::total_cmp);
    (ms[CLAIMS / 2], ms[CLAIMS * 95 / 100])
}

struct Process(Child);

impl Drop for Process {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn mammasim(args: &[&str], threads: &str) -> Process {
    Process(
        test_common::mammasim()
            .args(args)
            .env("MAMMASIM_JOB_THREADS", threads)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("mammasim starts"),
    )
}

/// What one calibration run measured.
struct Run {
    /// Submission to finish, s.
    wall_s: f64,
    /// The calibration's own stages (`timings` of the result), s.
    dynamic_stage_s: f64,
    drive_noise_s: f64,
    total_s: f64,
    /// Wall time of each fanned-out evaluation, s.
    evaluation_s: Vec<f64>,
}

/// The calibration run by `workers` worker processes of `threads` solver threads each.
async fn calibration(url: &str, workers: usize, threads: usize) -> Run {
    let port = free_port();
    let _api = mammasim(
        &[
            "serve",
            "--no-workers",
            "--database-url",
            url,
            "--bind",
            &format!("127.0.0.1:{port}"),
        ],
        "1",
    );
    let api = Api::new(&format!("http://127.0.0.1:{port}"));
    api.wait_ready(READY).await;
    let threads = threads.to_string();
    let mut procs = Vec::new();
    for _ in 0..workers {
        let p = free_port();
        procs.push(mammasim(
            &[
                "worker",
                "--database-url",
                url,
                "--workers",
                "1",
                "--health-bind",
                &format!("127.0.0.1:{p}"),
            ],
            &threads,
        ));
        Api::new(&format!("http://127.0.0.1:{p}"))
            .wait_ready(READY)
            .await;
    }
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/benches/data/calibration_nine_evaluations.json"
    );
    let spec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("the spec")).expect("JSON");
    let t = Instant::now();
    let id = api.submit(&spec).await["id"]
        .as_str()
        .expect("a job id")
        .to_string();
    let job = api.wait_finished(&id, Duration::from_secs(3600)).await;
    assert_eq!(job["status"], "succeeded", "the calibration ended: {job}");
    let wall_s = t.elapsed().as_secs_f64();
    let r = api.get_json(&format!("/v1/jobs/{id}/result")).await;
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    Run {
        wall_s,
        dynamic_stage_s: f(&r["timings"]["dynamic_stage_s"]),
        drive_noise_s: f(&r["timings"]["drive_noise_s"]),
        total_s: f(&r["timings"]["total_s"]),
        evaluation_s: r["refinement"]
            .as_array()
            .map(|a| a.iter().map(|e| f(&e["wall_s"])).collect())
            .unwrap_or_default(),
    }
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let claims_only = std::env::args().any(|a| a == "--claims-only");
    let base = std::env::var("MAMMASIM_TEST_POSTGRES").unwrap_or_else(|_| POSTGRES.into());

    println!(
        "| store | queued | finished | claim median ms | claim p95 ms | claims/s (one at a time) |"
    );
    println!("|---|---|---|---|---|---|");
    let dir = std::env::temp_dir().join(format!("mammasim-scale-out-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sqlite = Store::open(&dir.join("bench.db"))
        .await
        .unwrap()
        .with_reserve(0);
    let pg_url = schema(&base, "mammasim_bench_claims").await;
    let pg = Store::connect(&pg_url).await.unwrap();
    let mut pg_median = 0.0;
    for (name, store) in [("SQLite", &sqlite), ("PostgreSQL", &pg)] {
        let (median, p95) = claim_latency(store).await;
        if name == "PostgreSQL" {
            pg_median = median;
        }
        println!(
            "| {name} | {QUEUED} | {QUEUED} | {median:.2} | {p95:.2} | {:.0} |",
            1e3 / median
        );
    }
    drop(pg);
    drop_schema(&base, "mammasim_bench_claims").await;
    let _ = std::fs::remove_dir_all(&dir);
    if claims_only {
        return;
    }

    println!();
    println!(
        "| worker processes | solver threads each | wall s | before the calibration s | dynamic stage s | drive check s | evaluation s (mean) | speed-up over one one-core worker |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let mut one = f64::NAN;
    let mut per_evaluation_s = 0.0;
    for (workers, threads) in [(1, 1), (2, 1), (1, 2)] {
        let url = schema(&base, "mammasim_bench_calibration").await;
        let run = calibration(&url, workers, threads).await;
        drop_schema(&base, "mammasim_bench_calibration").await;
        let mean = run.evaluation_s.iter().sum::<f64>() / run.evaluation_s.len().max(1) as f64;
        if (workers, threads) == (1, 1) {
            one = run.wall_s;
        }
        if (workers, threads) == (1, 2) {
            per_evaluation_s = mean;
        }
        println!(
            "| {workers} | {threads} | {:.1} | {:.1} | {:.1} | {:.1} | {mean:.1} | {:.2} |",
            run.wall_s,
            run.wall_s - run.total_s,
            run.dynamic_stage_s,
            run.drive_noise_s,
            one / run.wall_s
        );
    }
    // a queue that answers one claim in `pg_median` ms serves 1/pg_median claims a second;
    // workers that each finish an evaluation every `per_evaluation_s` seconds (on two cores)
    // ask for 1/per_evaluation_s claims a second per host
    let hosts = per_evaluation_s / (pg_median / 1e3);
    println!();
    println!(
        "Extrapolation: an evaluation takes about {per_evaluation_s:.1} s of a 2-core host here; one \
         PostgreSQL claim {pg_median:.2} ms; the claims of about {hosts:.0} such hosts would \
         keep one connection's claims busy (claims on several connections overlap, so this is a \
         lower bound)."
    );
}
