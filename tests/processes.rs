//! Scale-out: one API process (`mammasim serve --no-workers`) and worker processes
//! (`mammasim worker`), each the built binary, sharing one PostgreSQL store. Jobs run once
//! each; a worker killed with SIGKILL loses its job to another once its lease expires; the
//! API's event stream carries the progress of a worker in another process.

mod common;

use common::{free_port, Api, Engine};
use serde_json::json;
use sqlx::Connection;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

/// The lease the processes are started with: short, so that a killed worker's job is
/// taken over within seconds (the default is 30 s), yet several heartbeats long.
const LEASE_S: &str = "3";

/// Kills a child process when dropped (a failing test leaves none behind).
struct Process(Child);

impl Drop for Process {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn spawn(args: &[&str]) -> Process {
    let child = common::mammasim()
        .args(args)
        .env("MAMMASIM_LEASE_S", LEASE_S)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the process starts");
    Process(child)
}

/// The API (no workers) and `n` worker processes (one thread each, a probe port each) on
/// the store at `url`, all ready.
async fn cluster(url: &str, n: usize) -> (Process, Api, Vec<Option<Process>>) {
    let port = free_port();
    let api_process = spawn(&[
        "serve",
        "--no-workers",
        "--database-url",
        url,
        "--bind",
        &format!("127.0.0.1:{port}"),
    ]);
    let api = Api::new(&format!("http://127.0.0.1:{port}"));
    api.wait_ready(Duration::from_secs(30)).await;
    let mut workers = Vec::new();
    for _ in 0..n {
        let p = free_port();
        workers.push(Some(spawn(&[
            "worker",
            "--database-url",
            url,
            "--workers",
            "1",
            "--health-bind",
            &format!("127.0.0.1:{p}"),
        ])));
        Api::new(&format!("http://127.0.0.1:{p}"))
            .wait_ready(Duration::from_secs(30))
            .await;
    }
    (api_process, api, workers)
}

/// The process id in a lease owner (`pid-uuid-thread`).
fn owner_pid(owner: &str) -> u32 {
    owner.split('-').next().unwrap().parse().unwrap()
}

/// A calibration whose dynamic stage has 9 evaluations (alpha 6.25 to 8.25 by 0.25), on
/// the coarse phantom and a synthetic trace (the static stage is skipped): the scale-out
/// bench's spec, its trace's noise drawn with `seed`.
fn calibration(seed: u64) -> serde_json::Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/benches/data/calibration_nine_evaluations.json"
    );
    let mut spec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("the spec")).expect("JSON");
    spec["trace"]["synthetic"]["seed"] = json!(seed);
    spec
}

/// (task key, status, attempts, lease owner) of every child of `parent`.
async fn children(
    db: &mut sqlx::PgConnection,
    parent: &str,
) -> Vec<(String, String, i64, Option<String>)> {
    sqlx::query_as(
        "SELECT task_key, status, attempts, lease_owner FROM jobs WHERE parent_id = $1 \
         ORDER BY task_key",
    )
    .bind(parent)
    .fetch_all(db)
    .await
    .unwrap()
}

/// Issue 21's fan-out: a calibration's 9 dynamic evaluations become child tasks that three
/// worker processes claim; one worker is killed in the middle of an evaluation, which
/// another takes over once its lease expires; the result has all 9, each evaluated once
/// (twice only the killed one, counted in the database); then a second calibration is
/// cancelled while its children run, and every child stops within 2 s of its next
/// heartbeat.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_calibration_fans_out_to_three_workers_survives_a_killed_one_and_is_cancelled_with_its_children(
) {
    let url = Engine::Postgres.fresh_database_url().await.unwrap();
    let (_api_process, api, mut workers) = cluster(&url, 3).await;
    let mut db = sqlx::PgConnection::connect(&url).await.unwrap();
    let r = api.post("/v1/jobs", &calibration(3)).await;
    assert_eq!(r.status, 202);
    let (job, id) = (r.location(), r.json()["id"].as_str().unwrap().to_string());

    // a child running on a worker that is not the parent's: kill that worker
    let t0 = Instant::now();
    let (victim, key) = loop {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no child ran elsewhere"
        );
        let parent_owner: Option<String> =
            sqlx::query_scalar("SELECT lease_owner FROM jobs WHERE id = $1")
                .bind(&id)
                .fetch_one(&mut db)
                .await
                .unwrap();
        let running = children(&mut db, &id).await;
        let found = parent_owner.and_then(|p| {
            running.iter().find_map(|(key, status, _, owner)| {
                let pid = owner_pid(owner.as_deref()?);
                (status == "running" && pid != owner_pid(&p)).then(|| (pid, key.clone()))
            })
        });
        if let Some(found) = found {
            break found;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    tokio::time::sleep(Duration::from_millis(1000)).await;
    let holder = workers
        .iter()
        .position(|w| w.as_ref().is_some_and(|w| w.0.id() == victim))
        .expect("a worker of this test holds the child");
    drop(workers[holder].take()); // SIGKILL
    println!("killed the worker running {key}");

    // the parent's progress, read from its row while it runs, counts the evaluations other
    // workers finished: by the drive check (the last tenth) it is past 80 %, where the ones
    // the parent ran itself (at most six of the nine) would leave it at 70 % or less
    let mut highest = 0.0f64;
    let t0 = Instant::now();
    loop {
        assert!(t0.elapsed() < Duration::from_secs(600), "not finished");
        let (status, progress): (String, Option<String>) =
            sqlx::query_as("SELECT status, progress FROM jobs WHERE id = $1")
                .bind(&id)
                .fetch_one(&mut db)
                .await
                .unwrap();
        if status != "running" && status != "queued" {
            break;
        }
        if let Some(p) = progress.and_then(|p| serde_json::from_str::<serde_json::Value>(&p).ok()) {
            highest = highest.max(p["percent"].as_f64().unwrap_or(0.0));
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert!(
        highest > 80.0,
        "the parent's progress reached only {highest} %"
    );
    let finished = api.wait_finished(&id, Duration::from_secs(10)).await;
    assert_eq!(finished["status"], "succeeded", "{finished}");
    let result = api.get_json(&format!("{job}/result")).await;
    let alphas: Vec<f64> = result["refinement"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["alpha"].as_f64().unwrap())
        .collect();
    let expected: Vec<f64> = (0..9).map(|k| 6.25 + 0.25 * k as f64).collect();
    assert_eq!(alphas, expected, "each alpha once, in order");
    // the drive-noise re-simulation (one, `drive_draws`) ran as a child too, at the best alpha
    let checks = result["drive_checks"].as_array().unwrap();
    assert_eq!(checks.len(), 1, "{result}");
    assert!(checks[0]["trajectories_change_mm"].as_f64().unwrap() > 0.0);
    // counted in the database: nine evaluations and the check, each claimed once, the killed
    // one twice
    let rows = children(&mut db, &id).await;
    let keys: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
    assert_eq!(
        keys.iter().filter(|k| k.starts_with("dynamic/")).count(),
        9,
        "{keys:?}"
    );
    let best = result["best_alpha_by_objective"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["objective"] == "trajectories")
        .and_then(|b| b["alpha"].as_f64())
        .unwrap();
    assert!(
        keys.contains(&format!("drive/{best}/0").as_str()),
        "{keys:?}"
    );
    assert_eq!(rows.len(), 10, "{keys:?}");
    for (k, status, attempts, _) in &rows {
        assert_eq!(status, "succeeded");
        let want = if *k == key { 2 } else { 1 };
        assert_eq!(*attempts, want, "{k}: {rows:?}");
    }

    // a second calibration, cancelled while its children run
    let r = api.post("/v1/jobs", &calibration(4)).await;
    let (job, id) = (r.location(), r.json()["id"].as_str().unwrap().to_string());
    let t0 = Instant::now();
    loop {
        assert!(t0.elapsed() < Duration::from_secs(120), "no children ran");
        let running = children(&mut db, &id)
            .await
            .into_iter()
            .filter(|c| c.1 == "running")
            .count();
        if running >= 2 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    let cancelled_at = Instant::now();
    assert_eq!(api.cancel(&job).await, 202);
    loop {
        let rows = children(&mut db, &id).await;
        if rows.iter().all(|c| c.1 != "running" && c.1 != "queued") {
            assert!(
                rows.iter()
                    .all(|c| c.1 == "cancelled" || c.1 == "succeeded"),
                "{rows:?}"
            );
            break;
        }
        // 2 s after the next heartbeat (every 0.5 s)
        assert!(
            cancelled_at.elapsed() < Duration::from_millis(2500),
            "children still running: {rows:?}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    println!(
        "every child stopped {:?} after the cancel",
        cancelled_at.elapsed()
    );
    let parent = api.wait_finished(&id, Duration::from_secs(10)).await;
    assert_eq!(parent["status"], "cancelled", "{parent}");
}

/// A child that fails fails its parent with the child's key and reason, and its queued
/// siblings are cancelled. The failure is a child task whose stored spec is not a task
/// (written into the queue while it waits, as a corrupted row would be): the worker that
/// claims it fails it, as it would fail an evaluation whose solve failed.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failing_child_fails_the_calibration_with_its_reason_and_stops_its_siblings() {
    let url = Engine::Postgres.fresh_database_url().await.unwrap();
    // one worker: it runs the children one after another, in the order of their alphas
    let (_api_process, api, _workers) = cluster(&url, 1).await;
    let mut db = sqlx::PgConnection::connect(&url).await.unwrap();
    let r = api.post("/v1/jobs", &calibration(5)).await;
    assert_eq!(r.status, 202);
    let id = r.json()["id"].as_str().unwrap().to_string();
    let t0 = Instant::now();
    loop {
        assert!(t0.elapsed() < Duration::from_secs(120), "no child ran");
        let rows = children(&mut db, &id).await;
        if rows.iter().any(|c| c.1 == "running") {
            break;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let spoiled = sqlx::query(
        "UPDATE jobs SET spec = '{\"stage\": \"nonsense\"}' \
         WHERE parent_id = $1 AND task_key = 'dynamic/6.5' AND status = 'queued'",
    )
    .bind(&id)
    .execute(&mut db)
    .await
    .unwrap()
    .rows_affected();
    assert_eq!(spoiled, 1, "dynamic/6.5 was still queued");

    let parent = api.wait_finished(&id, Duration::from_secs(300)).await;
    assert_eq!(parent["status"], "failed", "{parent}");
    let error = parent["error"].to_string();
    assert!(
        error.contains("dynamic/6.5") && error.contains("nonsense"),
        "the parent's error names the child and its reason: {error}"
    );
    let rows = children(&mut db, &id).await;
    let status = |key: &str| rows.iter().find(|c| c.0 == key).unwrap().1.clone();
    assert_eq!(status("dynamic/6.5"), "failed", "{rows:?}");
    assert_eq!(status("dynamic/6.25"), "succeeded", "{rows:?}");
    // the siblings after it never ran
    for key in ["dynamic/6.75", "dynamic/7.5", "dynamic/8.25"] {
        assert_eq!(status(key), "cancelled", "{rows:?}");
    }
    assert!(
        rows.iter().all(|c| c.1 != "queued" && c.1 != "running"),
        "{rows:?}"
    );
}

/// A static solve of `steps` increments on the built-in breast-on-slab mesh.
fn job(steps: usize) -> serde_json::Value {
    json!({"kind": "static", "mesh": "breast_on_slab",
        "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.495},
                      "chestwall": {"model": "neo_hookean", "c10_kpa": 5.0, "nu": 0.495}},
        "gravity_m_s2": [0, -9.81, 0], "fixed": ["posterior"], "landmarks": ["nipple"],
        "steps": steps, "solver": {"max_increment": 1.0 / steps as f64}})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_api_and_two_workers_share_one_queue_and_survive_a_killed_worker() {
    let url = Engine::Postgres.fresh_database_url().await.unwrap();
    let port = free_port();
    let _api_process = spawn(&[
        "serve",
        "--no-workers",
        "--database-url",
        &url,
        "--bind",
        &format!("127.0.0.1:{port}"),
    ]);
    let api = Api::new(&format!("http://127.0.0.1:{port}"));
    api.wait_ready(Duration::from_secs(30)).await;
    let health = [free_port(), free_port()];
    let mut workers: Vec<Option<Process>> = health
        .iter()
        .map(|p| {
            Some(spawn(&[
                "worker",
                "--database-url",
                &url,
                "--workers",
                "1",
                "--health-bind",
                &format!("127.0.0.1:{p}"),
            ]))
        })
        .collect();
    for p in health {
        let probe = Api::new(&format!("http://127.0.0.1:{p}"));
        probe.wait_ready(Duration::from_secs(30)).await;
        assert_eq!(probe.get_text("/healthz").await, (200, "ok".to_string()));
        let (status, metrics) = probe.get_text("/metrics").await;
        assert_eq!(status, 200);
        assert!(metrics.contains("mammasim_queue_depth"), "{metrics}");
        // a worker serves no API (asked without the contract check: it is not the API)
        let r = probe
            .client
            .get(probe.url("/v1/jobs"))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 404);
    }

    // a long job, followed through the API while a worker process runs it
    let long = api.post("/v1/jobs", &job(60)).await;
    assert_eq!(long.status, 202);
    let (long_url, long_id) = (
        long.location(),
        long.json()["id"].as_str().unwrap().to_string(),
    );
    let follower = {
        let api = api.clone();
        let at = format!("{long_url}/events");
        tokio::spawn(async move { api.get_reply(&at).await.text() })
    };
    // and short ones, which the other worker takes meanwhile
    let mut short = Vec::new();
    for _ in 0..3 {
        short.push(
            api.post("/v1/jobs", &job(2)).await.json()["id"]
                .as_str()
                .unwrap()
                .to_string(),
        );
    }
    api.wait_status(&long_url, "running", Duration::from_secs(30))
        .await;

    // which worker holds the long job: its lease owner starts with the process id
    let mut db = sqlx::PgConnection::connect(&url).await.unwrap();
    let owner: String = sqlx::query_scalar("SELECT lease_owner FROM jobs WHERE id = $1")
        .bind(&long_id)
        .fetch_one(&mut db)
        .await
        .unwrap();
    let pid: u32 = owner.split('-').next().unwrap().parse().unwrap();
    let holder = workers
        .iter()
        .position(|w| w.as_ref().is_some_and(|w| w.0.id() == pid))
        .expect("one of the two workers holds the job");
    // let it make progress, then SIGKILL it in the middle of the solve
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let killed_at = Instant::now();
    drop(workers[holder].take());

    let finished = api.wait_finished(&long_id, Duration::from_secs(180)).await;
    assert_eq!(finished["status"], "succeeded", "{finished}");
    assert_eq!(
        finished["attempts"], 2,
        "claimed again after its worker died"
    );
    println!(
        "taken over and finished {:?} after the kill",
        killed_at.elapsed()
    );
    let result = api.get_json(&format!("{long_url}/result")).await;
    assert_eq!(result["status"], "converged");
    for id in &short {
        let j = api.wait_finished(id, Duration::from_secs(120)).await;
        assert_eq!(
            (j["status"].as_str(), j["attempts"].as_i64()),
            (Some("succeeded"), Some(1))
        );
    }
    // the event stream saw the remote worker's progress, then the end
    let events = tokio::time::timeout(Duration::from_secs(30), follower)
        .await
        .expect("the stream ends with the job")
        .unwrap();
    assert!(events.contains("event: progress"), "{events}");
    assert!(events.contains("\"status\":\"succeeded\""), "{events}");
    // the survivor ran everything after the kill; nothing is left running or queued
    let counts: Vec<(String, i64)> =
        sqlx::query_as("SELECT status, COUNT(*) FROM jobs GROUP BY status")
            .fetch_all(&mut db)
            .await
            .unwrap();
    assert_eq!(counts, vec![("succeeded".to_string(), 4)]);
}
