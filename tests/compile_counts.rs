//! The service compiles a job's spec once when it is submitted and once when a worker runs
//! it, never more (the counts `/metrics` exports; in a process of its own, so that no other
//! test's jobs are counted).

mod common;

use common::Server;
use serde_json::json;
use std::time::Duration;

/// The `mammasim_job_compiles_total` counts (submit, run).
async fn compiles(server: &Server) -> (u64, u64) {
    let (status, _, body) = server.get_bytes("/metrics").await;
    assert_eq!(status, 200);
    let text = String::from_utf8(body).expect("text");
    let count = |stage: &str| -> u64 {
        let key = format!("mammasim_job_compiles_total{{stage=\"{stage}\"}} ");
        text.lines()
            .find_map(|l| l.strip_prefix(&key))
            .unwrap_or_else(|| panic!("no {key} in /metrics:\n{text}"))
            .trim()
            .parse()
            .expect("a count")
    };
    (count("submit"), count("run"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_is_compiled_once_at_submission_and_once_per_run() {
    let server = Server::start().await;
    assert_eq!(compiles(&server).await, (0, 0));
    let job = json!({"kind": "static", "mesh": "breast_on_slab",
        "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.495},
                      "chestwall": {"model": "neo_hookean", "c10_kpa": 5.0, "nu": 0.495}},
        "gravity_m_s2": [0, -9.81, 0], "fixed": ["posterior"], "landmarks": ["nipple"],
        "steps": 1});
    let queued = server.submit(&job).await;
    let id = queued["id"].as_str().expect("an id");
    // the facts of the compile are stored with the job
    assert!(queued["plan"]["equations"].as_u64().expect("equations") > 0);
    let done = server.wait_finished(id, Duration::from_secs(300)).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    assert_eq!(compiles(&server).await, (1, 1));
    // a job refused at submission is compiled once and never runs
    let mut bad = job.clone();
    bad["landmarks"] = json!(["areola"]);
    let (status, problem) = server.post_json("/v1/jobs", &bad).await;
    assert_eq!(status, 422, "{problem}");
    assert_eq!(problem["pointer"], "/landmarks/0");
    assert_eq!(compiles(&server).await, (2, 1));
    server.stop().await;
}
