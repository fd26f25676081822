//! Crash recovery: the built binary is killed with SIGKILL while a job runs and restarted on
//! the same data directory; the job completes exactly once and nothing stored before is lost.

mod common;

use common::{free_port, Api, TempDir};
use serde_json::json;
use std::process::{Child, Stdio};
use std::time::Duration;

/// `mammasim serve` with one worker on `port` and the data folder `dir`, up and ready.
async fn serve(api: &Api, dir: &std::path::Path, port: u16) -> Child {
    let child = common::mammasim()
        .args([
            "serve",
            "--bind",
            &format!("127.0.0.1:{port}"),
            "--workers",
            "1",
            "--data-dir",
        ])
        .arg(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("server starts");
    api.wait_ready(Duration::from_secs(20)).await;
    child
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_killed_server_finishes_its_job_exactly_once_after_restart() {
    let dir = TempDir::new("crash");
    let port = free_port();
    let api = Api::new(&format!("http://127.0.0.1:{port}"));
    let mut server = serve(&api, &dir.0, port).await;

    let spec = |steps: usize| {
        json!({"kind": "static", "mesh": "breast_on_slab",
            "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.495},
                          "chestwall": {"model": "neo_hookean", "c10_kpa": 5.0, "nu": 0.495}},
            "gravity_m_s2": [0, -9.81, 0], "fixed": ["posterior"], "landmarks": ["nipple"],
            "steps": steps, "solver": {"max_increment": 1.0 / steps as f64}})
    };
    // a finished job stored before the crash
    let done = api.post("/v1/jobs", &spec(1)).await.location();
    api.wait_status(&done, "succeeded", Duration::from_secs(60))
        .await;
    let before = api.get_json(&format!("{done}/result")).await;

    // a long job, killed while it runs
    let r = api.post("/v1/jobs", &spec(30)).await;
    let (job, id) = (r.location(), r.json()["id"].as_str().unwrap().to_string());
    api.wait_status(&job, "running", Duration::from_secs(30))
        .await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    server.kill().unwrap(); // SIGKILL
    server.wait().unwrap();

    let mut server = serve(&api, &dir.0, port).await;
    let finished = api.wait_finished(&id, Duration::from_secs(120)).await;
    assert_eq!(finished["status"], "succeeded", "{finished}");
    assert_eq!(
        finished["attempts"], 2,
        "claimed once before and once after the crash"
    );
    let result = api.get_json(&format!("{job}/result")).await;
    assert_eq!(result["status"], "converged");
    // the job finished before the crash is intact
    let after = api.get_json(&format!("{done}/result")).await;
    assert_eq!(before, after);
    let list = api.get_json("/v1/jobs").await;
    assert_eq!(
        list["jobs"].as_array().unwrap().len(),
        2,
        "no duplicate job"
    );
    server.kill().unwrap();
    server.wait().unwrap();
}
