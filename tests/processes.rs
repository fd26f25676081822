//! Scale-out: one API process (`mammasim serve --no-workers`) and worker processes
//! (`mammasim worker`), each the built binary, sharing one PostgreSQL store. Jobs run once
//! each; a worker killed with SIGKILL loses its job to another once its lease expires; the
//! API's event stream carries the progress of a worker in another process.

mod common;

use common::{Api, Engine};
use serde_json::json;
use sqlx::Connection;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The lease the processes are started with: short, so that a killed worker's job is
/// taken over within seconds (the default is 30 s).
const LEASE_S: &str = "2";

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
