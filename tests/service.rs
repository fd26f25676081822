//! The service end to end: the real server on 127.0.0.1 with a temporary database.

use mammasim::api::{start, Config, Running};
use serde_json::{json, Value};
use std::time::{Duration, Instant};

/// Posts `bytes` of body on a raw connection and returns the response's status.
///
/// The server answers 413 and closes the connection without reading the rest of the
/// body; an HTTP client that writes the whole body first sees a broken pipe instead
/// of the answer (curl reads it). So the body is written by its own task, whose write
/// errors are expected, while this one reads the status line.
async fn oversize_post_status(base: &str, path: &str, bytes: usize) -> u16 {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let addr = base.trim_start_matches("http://").to_string();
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
    let text = String::from_utf8_lossy(&answer);
    text.split_whitespace().nth(1).unwrap().parse().unwrap()
}

async fn server(job_body_limit: usize) -> (Running, String, tempdir::Dir) {
    let dir = tempdir::Dir::new();
    let config = Config {
        bind: "127.0.0.1:0".parse().unwrap(),
        data_dir: dir.0.clone(),
        workers: 2,
        job_body_limit,
        upload_body_limit: 4 << 20,
        api_keys: vec![],
    };
    let running = start(config).await.expect("server starts");
    let base = format!("http://{}", running.addr);
    (running, base, dir)
}

mod tempdir {
    pub struct Dir(pub std::path::PathBuf);
    impl Dir {
        pub fn new() -> Self {
            let p = std::env::temp_dir().join(format!(
                "mammasim-svc-{}-{}",
                std::process::id(),
                uuid::Uuid::new_v4()
            ));
            std::fs::create_dir_all(&p).unwrap();
            Self(p)
        }
    }
    impl Drop for Dir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

fn phantom_job(steps: usize) -> Value {
    json!({"kind": "static", "mesh": "breast_on_slab",
        "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.495},
                      "chestwall": {"model": "neo_hookean", "c10_kpa": 5.0, "nu": 0.495}},
        "gravity_m_s2": [0, -9.81, 0], "fixed": ["posterior"], "landmarks": ["nipple"],
        "steps": steps, "solver": {"max_increment": 1.0 / steps as f64}})
}

/// A tiny inline mesh job (a 2x2x2 block of 48 tets) that runs in milliseconds.
fn tiny_job(c10: f64) -> Value {
    use mammasim::fe::mesh::generate::{box_mesh, nodes_where};
    let mut mesh = box_mesh(10.0, 10.0, 10.0, [2, 2, 2]);
    let bottom = nodes_where(&mesh, |p| p[2] < 1e-9);
    mesh.node_sets.insert("bottom".into(), bottom);
    let inline: Value =
        serde_json::from_str(&mammasim::io::json_mesh::write_json_mesh(&mesh)).unwrap();
    json!({"kind": "static", "mesh": {"inline": inline},
        "element": "tet4",
        "materials": {"tissue": {"model": "neo_hookean", "c10_kpa": c10, "nu": 0.3}},
        "gravity_m_s2": [0, 0, -9.81], "fixed": ["bottom"], "steps": 1})
}

async fn wait_status(client: &reqwest::Client, url: &str, want: &str, limit: Duration) -> Value {
    let t0 = Instant::now();
    loop {
        let job: Value = client.get(url).send().await.unwrap().json().await.unwrap();
        if job["status"] == want {
            return job;
        }
        assert!(
            t0.elapsed() < limit,
            "still {} after {limit:?}",
            job["status"]
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn submit_follow_events_and_read_the_result() {
    let (running, base, _dir) = server(64 << 20).await;
    let client = reqwest::Client::new();
    // the built-in torso phantom (generated once at start)
    let mut spec = phantom_job(2);
    spec["mesh"] = json!("phantom");
    spec["landmarks"] = json!(["nipple_left", "nipple_right"]);
    let resp = client
        .post(format!("{base}/v1/jobs"))
        .json(&spec)
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), 202);
    let location = resp.headers()["location"].to_str().unwrap().to_string();
    // follow the event stream to its end
    let mut sse = client
        .get(format!("{base}{location}/events"))
        .send()
        .await
        .unwrap();
    assert_eq!(sse.headers()["content-type"], "text/event-stream");
    let mut text = String::new();
    while let Some(chunk) = sse.chunk().await.unwrap() {
        text.push_str(&String::from_utf8_lossy(&chunk));
    }
    assert!(text.contains("event: finished"), "{text}");
    assert!(text.contains("\"status\":\"succeeded\""), "{text}");
    let job: Value = client
        .get(format!("{base}{location}"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(job["status"], "succeeded");
    let result: Value = client
        .get(format!("{base}{location}/result"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(result["status"], "converged");
    let (l, r) = (
        &result["landmarks"]["nipple_left"],
        &result["landmarks"]["nipple_right"],
    );
    let (ly, ry) = (
        l["displacement_mm"][1].as_f64().unwrap(),
        r["displacement_mm"][1].as_f64().unwrap(),
    );
    assert!(ly < -1.0 && (ly - ry).abs() < 1e-6, "{ly} {ry}");
    // the deformed mesh as VTU and JSON, and the residual curve as JSON and CSV
    let vtu = client
        .get(format!("{base}{location}/mesh?format=vtu"))
        .send()
        .await
        .unwrap();
    assert_eq!(vtu.status(), 200);
    let vtu = vtu.text().await.unwrap();
    assert!(vtu.contains("<VTKFile type=\"UnstructuredGrid\"") && vtu.contains("von_mises_kpa"));
    let m: Value = client
        .get(format!("{base}{location}/mesh?format=json"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(
        m["displacement_mm"].as_array().unwrap().len(),
        m["nodes"].as_array().unwrap().len()
    );
    let c: Value = client
        .get(format!("{base}{location}/curves/residual"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(
        c["residual"].as_array().unwrap().len(),
        result["log"].as_array().unwrap().len()
    );
    let csv = client
        .get(format!("{base}{location}/curves/residual?format=csv"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(csv.starts_with("step,iteration,t,residual,energy,seconds\n"));
    let r = client
        .get(format!("{base}{location}/curves/lean_angle"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 404);
    running.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idempotency_pagination_and_problems() {
    let (running, base, _dir) = server(1 << 20).await;
    let client = reqwest::Client::new();
    let post = |body: Value, key: Option<&str>| {
        let mut r = client.post(format!("{base}/v1/jobs")).json(&body);
        if let Some(k) = key {
            r = r.header("Idempotency-Key", k);
        }
        r.send()
    };
    let first = post(tiny_job(1.0), Some("k1")).await.unwrap();
    assert_eq!(first.status(), 202);
    let a: Value = first.json().await.unwrap();
    let again = post(tiny_job(1.0), Some("k1")).await.unwrap();
    assert_eq!(again.status(), 200);
    let again: Value = again.json().await.unwrap();
    assert_eq!(a["id"], again["id"], "same key and body: the first job");
    let other = post(tiny_job(2.0), Some("k1")).await.unwrap();
    assert_eq!(other.status(), 422);
    assert_eq!(other.headers()["content-type"], "application/problem+json");
    let p: Value = other.json().await.unwrap();
    assert_eq!(p["pointer"], "/headers/idempotency-key");
    post(tiny_job(3.0), None).await.unwrap();
    post(tiny_job(4.0), None).await.unwrap();

    // pagination: 3 jobs, pages of 2
    let page1: Value = client
        .get(format!("{base}/v1/jobs?page_size=2"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(page1["jobs"].as_array().unwrap().len(), 2);
    let token = page1["next_page_token"].as_str().unwrap().to_string();
    let page2: Value = client
        .get(format!("{base}/v1/jobs?page_size=2&page_token={token}"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(page2["jobs"].as_array().unwrap().len(), 1);
    assert!(page2["next_page_token"].is_null());

    // problems
    let r = client
        .get(format!("{base}/v1/jobs/nope"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 404);
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    // a compression job whose estimate exceeds its budget is refused before it is queued
    let over_budget = json!({"kind": "compression",
        "breast": {"mesh": "lesion_phantom",
            "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 1.1, "nu": 0.495},
                          "chestwall": {"model": "neo_hookean", "c10_kpa": 5.0, "nu": 0.495},
                          "lesion": {"model": "neo_hookean", "c10_kpa": 4.2, "nu": 0.495}},
            "fixed": ["posterior"],
            "plates": [{"name": "compression", "nodes": "breast_surface_nodes",
                        "point_mm": [60, 0, 0], "normal": [-1, 0, 0], "travel_mm": [-46, 0, 0]}]},
        "lesion": {"model": "conformal", "region": "lesion"},
        "budget_minutes": 0.01});
    let r = post(over_budget, None).await.unwrap();
    assert_eq!(r.status(), 422);
    let p: Value = r.json().await.unwrap();
    assert_eq!(p["pointer"], "/budget_minutes");
    assert!(p["detail"].as_str().unwrap().contains("estimated"), "{p}");
    let mut bad = phantom_job(2);
    bad["materials"]["breast"]["nu"] = json!(0.7);
    let r = post(bad, None).await.unwrap();
    assert_eq!(r.status(), 422);
    let p: Value = r.json().await.unwrap();
    assert_eq!(p["pointer"], "/materials/breast/nu");
    let mut unknown_set = phantom_job(2);
    unknown_set["fixed"] = json!(["back"]);
    let p: Value = post(unknown_set, None).await.unwrap().json().await.unwrap();
    assert_eq!(p["pointer"], "/fixed/0");
    assert_eq!(oversize_post_status(&base, "/v1/jobs", 2 << 20).await, 413);
    let r = client
        .get(format!("{base}/v1/jobs?status=done"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    running.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_running_job_is_cancelled_within_two_seconds() {
    let (running, base, _dir) = server(64 << 20).await;
    let client = reqwest::Client::new();
    let resp = client
        .post(format!("{base}/v1/jobs"))
        .json(&phantom_job(400))
        .send()
        .await
        .unwrap();
    let location = resp.headers()["location"].to_str().unwrap().to_string();
    let url = format!("{base}{location}");
    wait_status(&client, &url, "running", Duration::from_secs(20)).await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let t0 = Instant::now();
    let r = client.post(format!("{url}/cancel")).send().await.unwrap();
    assert_eq!(r.status(), 202);
    wait_status(&client, &url, "cancelled", Duration::from_secs(2)).await;
    println!("cancelled after {:?}", t0.elapsed());
    let r = client.get(format!("{url}/result")).send().await.unwrap();
    assert_eq!(r.status(), 409);
    running.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_api_answers_while_two_solves_run() {
    let (running, base, _dir) = server(64 << 20).await;
    let client = reqwest::Client::new();
    let mut urls = vec![];
    for _ in 0..2 {
        let r = client
            .post(format!("{base}/v1/jobs"))
            .json(&phantom_job(100))
            .send()
            .await
            .unwrap();
        urls.push(format!(
            "{base}{}",
            r.headers()["location"].to_str().unwrap()
        ));
    }
    for u in &urls {
        wait_status(&client, u, "running", Duration::from_secs(20)).await;
    }
    let mut set = tokio::task::JoinSet::new();
    for k in 0..200 {
        let (client, url) = (client.clone(), urls[k % 2].clone());
        set.spawn(async move {
            let t0 = Instant::now();
            let r = client.get(&url).send().await.unwrap();
            (r.status().as_u16(), t0.elapsed())
        });
    }
    let mut times = vec![];
    while let Some(r) = set.join_next().await {
        let (status, t) = r.unwrap();
        assert_eq!(status, 200);
        times.push(t);
    }
    times.sort();
    println!(
        "200 concurrent GETs during two solves: p50 {:?}, p99 {:?}",
        times[100], times[197]
    );
    for u in &urls {
        client.post(format!("{u}/cancel")).send().await.unwrap();
    }
    running.stop().await;
}

/// `(method, path)` pairs of openapi.yaml, read from its `paths:` block.
fn openapi_routes() -> Vec<(String, String)> {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml")).unwrap();
    let mut out = vec![];
    let mut in_paths = false;
    let mut path = String::new();
    for line in text.lines() {
        if line.starts_with("paths:") {
            in_paths = true;
            continue;
        }
        if in_paths && !line.starts_with(' ') && !line.is_empty() {
            break;
        }
        if let Some(p) = line.strip_prefix("  /") {
            path = format!("/{}", p.trim_end_matches(':'));
        } else if let Some(m) = line.strip_prefix("    ") {
            let m = m.trim_end_matches(':');
            if ["get", "post", "put", "delete", "patch"].contains(&m) {
                out.push((m.to_string(), path.clone()));
            }
        }
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn openapi_and_router_agree() {
    let mut spec = openapi_routes();
    let mut served: Vec<(String, String)> = mammasim::api::ROUTES
        .iter()
        .map(|(m, p)| (m.to_string(), p.to_string()))
        .collect();
    spec.sort();
    served.sort();
    assert_eq!(spec, served, "openapi.yaml and api::ROUTES differ");
    let (running, base, _dir) = server(1 << 20).await;
    let client = reqwest::Client::new();
    for (m, p) in &spec {
        let url = format!(
            "{base}{}",
            p.replace("{id}", "00000000-0000-0000-0000-000000000000")
        );
        let r = match m.as_str() {
            "get" if p.ends_with("/events") => continue, // a stream; covered above
            "get" => client.get(&url).send().await.unwrap(),
            _ => client
                .post(&url)
                .json(&serde_json::json!({}))
                .send()
                .await
                .unwrap(),
        };
        let status = r.status().as_u16();
        assert_ne!(status, 405, "{m} {p}");
        if status == 404 {
            // unknown ids answer 404 with a problem that names the resource, not the route
            let body: Value = r.json().await.unwrap();
            let detail = body["detail"].as_str().unwrap_or_default().to_string();
            assert!(
                detail.starts_with("no ") && detail.ends_with(" with this id"),
                "{m} {p}: {detail}"
            );
        }
    }
    running.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn upload_meshes_and_run_a_job_on_one() {
    let (running, base, _dir) = server(64 << 20).await;
    let client = reqwest::Client::new();
    let msh = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/box.msh41.msh"
    ))
    .unwrap();
    let r = client
        .post(format!("{base}/v1/meshes?format=msh&name=box"))
        .body(msh)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let location = r.headers()["location"].to_str().unwrap().to_string();
    let info: Value = r.json().await.unwrap();
    assert_eq!(info["nodes"], 263);
    assert_eq!(info["tets"], 830);
    assert_eq!(info["name"], "box");
    let id = info["id"].as_str().unwrap().to_string();
    let got: Value = client
        .get(format!("{base}{location}"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(got["id"], id.as_str());
    assert!(got["quality"]["min_dihedral_deg"].as_f64().unwrap() > 5.0);

    // the native JSON format too, and the listing
    let json_mesh = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/box.msh41.msh"
    ))
    .unwrap();
    let mesh = mammasim::io::gmsh::read_msh(json_mesh.as_bytes()).unwrap();
    let r = client
        .post(format!("{base}/v1/meshes"))
        .header("content-type", "application/json")
        .body(mammasim::io::json_mesh::write_json_mesh(&mesh))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let list: Value = client
        .get(format!("{base}/v1/meshes"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(list["meshes"].as_array().unwrap().len(), 2);

    // bad uploads
    let r = client
        .post(format!("{base}/v1/meshes?format=msh"))
        .body("$MeshFormat\n4.1 0 8\n")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    let r = client
        .post(format!("{base}/v1/meshes?format=stl"))
        .body("x")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    assert_eq!(
        oversize_post_status(&base, "/v1/meshes", 5 << 20).await,
        413
    );

    // a job on the uploaded mesh
    let spec = json!({"kind": "static", "mesh": {"id": id},
        "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.495},
                      "chestwall": {"model": "neo_hookean", "c10_kpa": 5.0, "nu": 0.495}},
        "gravity_m_s2": [0, -9.81, 0], "fixed": ["posterior"], "landmarks": ["nipple"], "steps": 2});
    let r = client
        .post(format!("{base}/v1/jobs"))
        .json(&spec)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    let url = format!("{base}{}", r.headers()["location"].to_str().unwrap());
    wait_status(&client, &url, "succeeded", Duration::from_secs(60)).await;
    let result: Value = client
        .get(format!("{url}/result"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert!(
        result["landmarks"]["nipple"]["displacement_mm"][1]
            .as_f64()
            .unwrap()
            < 0.0
    );
    // an unknown mesh id is a 422 naming /mesh/id
    let mut bad = spec.clone();
    bad["mesh"] = json!({"id": "nope"});
    let p: Value = client
        .post(format!("{base}/v1/jobs"))
        .json(&bad)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(p["pointer"], "/mesh/id");

    let metrics = client
        .get(format!("{base}/metrics"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(
        metrics.contains("mammasim_jobs{status=\"succeeded\"} 1"),
        "{metrics}"
    );
    assert!(metrics.contains("mammasim_queue_depth 0"));
    running.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_puts_a_running_job_back_in_the_queue() {
    let dir = tempdir::Dir::new();
    let config = Config {
        bind: "127.0.0.1:0".parse().unwrap(),
        data_dir: dir.0.clone(),
        workers: 1,
        job_body_limit: 1 << 20,
        upload_body_limit: 1 << 20,
        api_keys: vec![],
    };
    let running = start(config.clone()).await.unwrap();
    let base = format!("http://{}", running.addr);
    let client = reqwest::Client::new();
    let r = client
        .post(format!("{base}/v1/jobs"))
        .json(&phantom_job(400))
        .send()
        .await
        .unwrap();
    let location = r.headers()["location"].to_str().unwrap().to_string();
    wait_status(
        &client,
        &format!("{base}{location}"),
        "running",
        Duration::from_secs(20),
    )
    .await;
    let t0 = Instant::now();
    running.stop_with_grace(Duration::from_millis(200)).await;
    assert!(
        t0.elapsed() < Duration::from_secs(5),
        "stopped within the grace period plus one iteration"
    );
    // on the next start the job is queued again (and runs)
    let running = start(config).await.unwrap();
    let base = format!("http://{}", running.addr);
    let job: Value = reqwest::Client::new()
        .get(format!("{base}{location}"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert!(
        job["status"] == "queued" || job["status"] == "running",
        "{job}"
    );
    assert!(
        job["attempts"].as_i64().unwrap() <= 1,
        "a released job does not burn an attempt: {job}"
    );
    running.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn api_keys_isolate_tenants() {
    use mammasim::api::config::ApiKey;
    let dir = tempdir::Dir::new();
    let config = Config {
        bind: "127.0.0.1:0".parse().unwrap(),
        data_dir: dir.0.clone(),
        workers: 1,
        job_body_limit: 1 << 20,
        upload_body_limit: 1 << 20,
        api_keys: vec![
            ApiKey {
                key: "key-of-lab-a".into(),
                tenant: "lab-a".into(),
            },
            ApiKey {
                key: "key-of-lab-b".into(),
                tenant: "lab-b".into(),
            },
        ],
    };
    let running = start(config).await.unwrap();
    let base = format!("http://{}", running.addr);
    let client = reqwest::Client::new();
    // no key, or a wrong key: 401
    let r = client.get(format!("{base}/v1/jobs")).send().await.unwrap();
    assert_eq!(r.status(), 401);
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    let r = client
        .get(format!("{base}/v1/jobs"))
        .bearer_auth("key-of-lab-c")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 401);
    // health needs no key
    assert_eq!(
        client
            .get(format!("{base}/healthz"))
            .send()
            .await
            .unwrap()
            .status(),
        200
    );
    // lab A's job is invisible to lab B
    let r = client
        .post(format!("{base}/v1/jobs"))
        .bearer_auth("key-of-lab-a")
        .json(&tiny_job(1.0))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    let location = r.headers()["location"].to_str().unwrap().to_string();
    let a = client
        .get(format!("{base}{location}"))
        .bearer_auth("key-of-lab-a")
        .send()
        .await
        .unwrap();
    assert_eq!(a.status(), 200);
    let b = client
        .get(format!("{base}{location}"))
        .bearer_auth("key-of-lab-b")
        .send()
        .await
        .unwrap();
    assert_eq!(b.status(), 404);
    let list: Value = client
        .get(format!("{base}/v1/jobs"))
        .bearer_auth("key-of-lab-b")
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert!(list["jobs"].as_array().unwrap().is_empty());
    // the same Idempotency-Key in two tenants makes two jobs
    let post = |key: &'static str| {
        client
            .post(format!("{base}/v1/jobs"))
            .bearer_auth(key)
            .header("Idempotency-Key", "same")
            .json(&tiny_job(2.0))
            .send()
    };
    let ja: Value = post("key-of-lab-a").await.unwrap().json().await.unwrap();
    let jb: Value = post("key-of-lab-b").await.unwrap().json().await.unwrap();
    assert_ne!(ja["id"], jb["id"]);
    running.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn upload_a_trace_with_a_gap() {
    let (running, base, _dir) = server(1 << 20).await;
    let client = reqwest::Client::new();
    let csv = "time,nipple_x,nipple_y,nipple_z\n0.0,1,2,3\n0.01,1,2,\n0.02,1,2,3\n";
    let r = client
        .post(format!("{base}/v1/traces?format=csv&name=lean"))
        .body(csv)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let location = r.headers()["location"].to_str().unwrap().to_string();
    let info: Value = r.json().await.unwrap();
    assert_eq!(info["markers"], json!(["nipple"]));
    assert_eq!(info["frames"], 3);
    assert_eq!(info["gaps"][0]["first_frame"], 1);
    let got: Value = client
        .get(format!("{base}{location}"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(got["id"], info["id"]);
    let list: Value = client
        .get(format!("{base}/v1/traces"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(list["traces"].as_array().unwrap().len(), 1);
    let r = client
        .post(format!("{base}/v1/traces?format=csv"))
        .body("garbage")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    running.stop().await;
}

/// A rigid forward lean of the coarse phantom (markers LPSIS, RPSIS, T7 and both nipples
/// rotating with the torso about L1) as a CSV trace.
fn rigid_lean_csv(seconds: f64, rate: f64, theta_end_deg: f64) -> String {
    let mesh = mammasim::jobs::builtin::builtin_mesh("phantom_coarse").unwrap();
    let names = ["LPSIS", "RPSIS", "T7", "nipple_left", "nipple_right"];
    let points: Vec<[f64; 3]> = names
        .iter()
        .map(|n| {
            mesh.landmark(n)
                .unwrap_or_else(|| mesh.nodes[mesh.node_sets[*n][0]])
        })
        .collect();
    let c: [f64; 3] = std::array::from_fn(|k| 0.5 * (points[0][k] + points[1][k]));
    let mut csv = String::from("time");
    for n in names {
        csv.push_str(&format!(",{n}_x,{n}_y,{n}_z"));
    }
    csv.push('\n');
    let frames = (seconds * rate) as usize;
    for i in 0..=frames {
        let t = i as f64 / rate;
        let s = (t / seconds).min(1.0);
        let phi = theta_end_deg.to_radians() * (1.0 - (std::f64::consts::PI * s).cos()) / 2.0;
        csv.push_str(&format!("{t}"));
        for p in &points {
            let (y, z) = (p[1] - c[1], p[2] - c[2]);
            let (yr, zr) = (y * phi.cos() - z * phi.sin(), y * phi.sin() + z * phi.cos());
            csv.push_str(&format!(",{},{},{}", p[0], c[1] + yr, c[2] + zr));
        }
        csv.push('\n');
    }
    csv
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_dynamic_lean_job_on_an_uploaded_trace() {
    let (running, base, _dir) = server(8 << 20).await;
    let client = reqwest::Client::new();
    let r = client
        .post(format!("{base}/v1/traces?format=csv&name=lean"))
        .body(rigid_lean_csv(1.0, 50.0, 20.0))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let info: Value = r.json().await.unwrap();
    let id = info["id"].as_str().unwrap().to_string();
    let materials = json!({
        "breast": {"model": "mooney_rivlin", "c10_kpa": 0.3, "c01_kpa": 0.31, "c11_kpa": 2.25,
                   "c20_kpa": 4.72, "c02_kpa": 3.8, "nu": 0.495},
        "chestwall": {"model": "mooney_rivlin", "c10_kpa": 5.0, "c01_kpa": 5.0, "nu": 0.495}});
    let mut spec = json!({"kind": "dynamic",
        "subject": {"mesh": "phantom_coarse", "materials": materials},
        "alpha": 7.25,
        "motion": {"lean": {"trace": {"id": id}}},
        "unload": {"method": "inverse_gravity"},
        "dynamics": {"dt_s": 0.04}});
    // a marker the trace does not have, an unknown trace, a bad damping ratio: 422 naming
    // the field, before anything is queued
    spec["motion"]["lean"]["markers"] = json!({"T7": "MidBack"});
    let r = client
        .post(format!("{base}/v1/jobs"))
        .json(&spec)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    let p: Value = r.json().await.unwrap();
    assert_eq!(p["pointer"], "/motion/lean/markers/T7", "{p}");
    spec["motion"]["lean"]["markers"] = json!({});
    spec["motion"]["lean"]["trace"] = json!({"id": "nope"});
    let r = client
        .post(format!("{base}/v1/jobs"))
        .json(&spec)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    let p: Value = r.json().await.unwrap();
    assert_eq!(p["pointer"], "/motion/lean/trace/id", "{p}");
    spec["motion"]["lean"]["trace"] = json!({"id": id});
    spec["dynamics"]["damping_ratio"] = json!(-1);
    let r = client
        .post(format!("{base}/v1/jobs"))
        .json(&spec)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    let p: Value = r.json().await.unwrap();
    assert_eq!(p["pointer"], "/dynamics/damping_ratio", "{p}");
    spec["dynamics"]["damping_ratio"] = json!(0.2);
    let r = client
        .post(format!("{base}/v1/jobs"))
        .json(&spec)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    let location = r.headers()["location"].to_str().unwrap().to_string();
    let job = wait_status(
        &client,
        &format!("{base}{location}"),
        "succeeded",
        Duration::from_secs(300),
    )
    .await;
    assert_eq!(job["kind"], "dynamic");
    let result: Value = client
        .get(format!("{base}{location}/result"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(result["motion"], "lean");
    let dl = result["dl_fem_pct"].as_array().unwrap();
    assert_eq!(dl.len(), 51);
    // leaning forward brings the nipples together (seed 000 §4.1)
    assert!(
        dl.last().unwrap().as_f64().unwrap() < -0.5,
        "{:?}",
        dl.last()
    );
    let curve: Value = client
        .get(format!("{base}{location}/curves/nipple_distance"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(curve["theta_deg"].as_array().unwrap().len(), 51);
    assert_eq!(curve["dl_fem_pct"], result["dl_fem_pct"]);
    running.stop().await;
}

/// A `calibrate` job through the service: out-of-range uncertainty settings are a 422 naming
/// the field; the result says how well alpha is known (noise, interval per objective,
/// `identifiable`) and serves the body-frame trajectories as a curve.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_calibrate_job_reports_how_well_alpha_is_known() {
    let (running, base, _dir) = server(8 << 20).await;
    let client = reqwest::Client::new();
    let materials = json!({
        "breast": {"model": "mooney_rivlin", "c10_kpa": 0.3, "c01_kpa": 0.31, "c11_kpa": 2.25,
                   "c20_kpa": 4.72, "c02_kpa": 3.8, "nu": 0.495},
        "chestwall": {"model": "mooney_rivlin", "c10_kpa": 5.0, "c01_kpa": 5.0, "nu": 0.495}});
    let mut spec = json!({"kind": "calibrate",
        "subject": {"mesh": "phantom_coarse", "materials": materials},
        "trace": {"synthetic": {"alpha": 7.25, "noise_mm": 0.5, "seed": 3}},
        "settings": {"refinement_interval": [6.75, 7.75], "refinement_step": 0.5,
                     "objective": "trajectories",
                     "unload": {"method": "inverse_gravity"},
                     "dynamics": {"dt_s": 0.05, "drive_knot_s": 0.25},
                     "uncertainty": {"draws": 40, "drive_draws": 1, "confidence": 1.5}}});
    let r = client
        .post(format!("{base}/v1/jobs"))
        .json(&spec)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    let p: Value = r.json().await.unwrap();
    assert_eq!(p["pointer"], "/settings/uncertainty/confidence", "{p}");
    spec["settings"]["uncertainty"]["confidence"] = json!(0.9);
    let r = client
        .post(format!("{base}/v1/jobs"))
        .json(&spec)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    let location = r.headers()["location"].to_str().unwrap().to_string();
    wait_status(
        &client,
        &format!("{base}{location}"),
        "succeeded",
        Duration::from_secs(600),
    )
    .await;
    let result: Value = client
        .get(format!("{base}{location}/result"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(result["objective"], "trajectories");
    assert_eq!(result["refinement"].as_array().unwrap().len(), 3);
    let sigma = result["noise"]["sigma_mm"].as_f64().unwrap();
    assert!((sigma - 0.5).abs() < 0.05, "{sigma}");
    let u = &result["uncertainty"];
    assert_eq!(u["objective"], "trajectories");
    assert_eq!(u["confidence"], 0.9);
    let (lo, hi) = (
        u["interval"][0].as_f64().unwrap(),
        u["interval"][1].as_f64().unwrap(),
    );
    assert!(6.75 <= lo && lo <= hi && hi <= 7.75, "{u}");
    assert_eq!(result["identifiable"], u["identifiable"]);
    assert_eq!(
        result["uncertainty_by_objective"].as_array().unwrap().len(),
        2
    );
    let curve = client
        .get(format!("{base}{location}/curves/trajectories?format=csv"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(
        curve.starts_with("t_s,exp_left_x_mm"),
        "{}",
        &curve[..80.min(curve.len())]
    );
    running.stop().await;
}
