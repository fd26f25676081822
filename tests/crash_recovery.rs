//! Crash recovery: the built binary is killed with SIGKILL while a job runs and restarted on
//! the same data directory; the job completes exactly once and nothing stored before is lost.

use serde_json::{json, Value};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn start(dir: &std::path::Path, port: u16) -> Child {
    Command::new(env!("CARGO_BIN_EXE_mammasim"))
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
        .expect("server starts")
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

async fn wait_up(client: &reqwest::Client, base: &str) {
    let t0 = Instant::now();
    while client.get(format!("{base}/readyz")).send().await.is_err() {
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "server did not come up"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

async fn job(client: &reqwest::Client, url: &str) -> Value {
    client.get(url).send().await.unwrap().json().await.unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_killed_server_finishes_its_job_exactly_once_after_restart() {
    let dir = std::env::temp_dir().join(format!("mammasim-crash-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let port = free_port();
    let base = format!("http://127.0.0.1:{port}");
    let client = reqwest::Client::new();
    let mut server = start(&dir, port);
    wait_up(&client, &base).await;

    let spec = |steps: usize| {
        json!({"kind": "static", "mesh": "breast_on_slab",
            "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.495},
                          "chestwall": {"model": "neo_hookean", "c10_kpa": 5.0, "nu": 0.495}},
            "gravity_m_s2": [0, -9.81, 0], "fixed": ["posterior"], "landmarks": ["nipple"],
            "steps": steps, "solver": {"max_increment": 1.0 / steps as f64}})
    };
    // a finished job stored before the crash
    let r = client
        .post(format!("{base}/v1/jobs"))
        .json(&spec(1))
        .send()
        .await
        .unwrap();
    let done_url = format!("{base}{}", r.headers()["location"].to_str().unwrap());
    let t0 = Instant::now();
    while job(&client, &done_url).await["status"] != "succeeded" {
        assert!(t0.elapsed() < Duration::from_secs(60));
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let before: Value = client
        .get(format!("{done_url}/result"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();

    // a long job, killed while it runs
    let r = client
        .post(format!("{base}/v1/jobs"))
        .json(&spec(30))
        .send()
        .await
        .unwrap();
    let url = format!("{base}{}", r.headers()["location"].to_str().unwrap());
    let t0 = Instant::now();
    while job(&client, &url).await["status"] != "running" {
        assert!(t0.elapsed() < Duration::from_secs(30));
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    server.kill().unwrap(); // SIGKILL
    server.wait().unwrap();

    let mut server = start(&dir, port);
    wait_up(&client, &base).await;
    let t0 = Instant::now();
    let finished = loop {
        let j = job(&client, &url).await;
        if j["status"] == "succeeded" {
            break j;
        }
        assert!(j["status"] != "failed", "{j}");
        assert!(t0.elapsed() < Duration::from_secs(120), "{j}");
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    assert_eq!(
        finished["attempts"], 2,
        "claimed once before and once after the crash"
    );
    let result: Value = client
        .get(format!("{url}/result"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(result["status"], "converged");
    // the job finished before the crash is intact
    let after: Value = client
        .get(format!("{done_url}/result"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(before, after);
    let list: Value = client
        .get(format!("{base}/v1/jobs"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(
        list["jobs"].as_array().unwrap().len(),
        2,
        "no duplicate job"
    );
    server.kill().unwrap();
    server.wait().unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}
