//! The service end to end: the real server on 127.0.0.1 with a temporary database.

mod common;

use common::{Engine, Server, TempDir};
use serde_json::{json, Value};
use std::time::{Duration, Instant};

// The job lifecycle on each store engine (one body each, run on SQLite and on PostgreSQL).
on_each_engine!(
    submit_follow_events_and_read_the_result,
    idempotency_pagination_and_problems,
    a_running_job_is_cancelled_within_two_seconds,
    upload_meshes_and_run_a_job_on_one,
    shutdown_puts_a_running_job_back_in_the_queue,
    api_keys_isolate_tenants,
    upload_a_trace_with_a_gap,
);

fn phantom_job(steps: usize) -> Value {
    json!({"kind": "static", "mesh": "breast_on_slab",
        "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.495},
                      "chestwall": {"model": "neo_hookean", "c10_kpa": 5.0, "nu": 0.495}},
        "gravity_m_s2": [0, -9.81, 0], "fixed": ["posterior"], "landmarks": ["nipple"],
        "steps": steps, "solver": {"max_increment": 1.0 / steps as f64}})
}

/// A tiny inline mesh job (a 2x2x2 block of 48 tets) that runs in milliseconds.
fn tiny_job(c10: f64) -> Value {
    block_job(c10, 2)
}

/// An inline mesh job on a block of `cells`^3 cubes (6 tets each).
fn block_job(c10: f64, cells: usize) -> Value {
    use mammasim::fe::mesh::generate::{box_mesh, nodes_where};
    let mut mesh = box_mesh(10.0, 10.0, 10.0, [cells, cells, cells]);
    let bottom = nodes_where(&mesh, |p| p[2] < 1e-9);
    mesh.node_sets.insert("bottom".into(), bottom);
    let inline: Value =
        serde_json::from_str(&mammasim::io::json_mesh::write_json_mesh(&mesh)).unwrap();
    json!({"kind": "static", "mesh": {"inline": inline},
        "element": "tet4",
        "materials": {"tissue": {"model": "neo_hookean", "c10_kpa": c10, "nu": 0.3}},
        "gravity_m_s2": [0, 0, -9.81], "fixed": ["bottom"], "steps": 1})
}

async fn submit_follow_events_and_read_the_result(engine: Engine) {
    let server = Server::start_on(engine).await;
    // the built-in torso phantom (generated once at start)
    let mut spec = phantom_job(2);
    spec["mesh"] = json!("phantom");
    spec["landmarks"] = json!(["nipple_left", "nipple_right"]);
    let r = server.post("/v1/jobs", &spec).await;
    assert_eq!(r.status, 202);
    let location = r.location();
    let at = |p: &str| format!("{location}{p}");
    // follow the event stream to its end
    let sse = server.get_reply(&at("/events")).await;
    assert_eq!(sse.header("content-type"), "text/event-stream");
    let text = sse.text();
    assert!(text.contains("event: finished"), "{text}");
    assert!(text.contains("\"status\":\"succeeded\""), "{text}");
    let job = server.get_json(&location).await;
    assert_eq!(job["status"], "succeeded");
    let result = server.get_json(&at("/result")).await;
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
    let (status, vtu) = server.get_text(&at("/mesh?format=vtu")).await;
    assert_eq!(status, 200);
    assert!(vtu.contains("<VTKFile type=\"UnstructuredGrid\"") && vtu.contains("von_mises_kpa"));
    let m = server.get_json(&at("/mesh?format=json")).await;
    assert_eq!(
        m["displacement_mm"].as_array().unwrap().len(),
        m["nodes"].as_array().unwrap().len()
    );
    let c = server.get_json(&at("/curves/residual")).await;
    assert_eq!(
        c["residual"].as_array().unwrap().len(),
        result["log"].as_array().unwrap().len()
    );
    let (_, csv) = server.get_text(&at("/curves/residual?format=csv")).await;
    assert!(csv.starts_with("step,iteration,t,residual,energy,seconds\n"));
    let (status, _) = server.get(&at("/curves/lean_angle")).await;
    assert_eq!(status, 404);
    // the deformed skin as STL, as README promises (issue 17, item 5), and a part the job
    // does not have is not found, not "exists once it has succeeded" (item 11)
    let stl = server.get_reply(&at("/mesh?format=stl")).await;
    assert_eq!(stl.status, 200);
    let skin = mammasim::io::surface::read_stl(&stl.body);
    assert!(skin.is_ok_and(|s| s.triangles.len() > 100));
    let p = server
        .get_reply(&at("/mesh?part=lesion"))
        .await
        .problem(404, None);
    assert!(
        p["detail"].as_str().unwrap().contains("no lesion mesh"),
        "{p}"
    );
    // the browser's view surface is the deformed skin of the STL, triangle for triangle (to
    // single precision), with a nodal von Mises stress no larger than the largest element's
    let view = server.get_reply(&at("/mesh?format=view")).await;
    assert_eq!(view.status, 200);
    assert_eq!(view.header("content-type"), "application/vnd.mammasim.view");
    let view = mammasim::io::view_surface::ViewSurface::decode(&view.body).unwrap();
    let skin = mammasim::io::surface::read_stl(&stl.body).unwrap();
    assert_eq!(view.triangles.len(), skin.triangles.len());
    for (t, s) in view.triangles.iter().zip(&skin.triangles) {
        for (&a, &b) in t.iter().zip(s) {
            let (r, u, x) = (view.reference[a], view.displacement[a], skin.vertices[b]);
            for k in 0..3 {
                assert!((r[k] + u[k] - x[k]).abs() < 1e-3, "{r:?} + {u:?} != {x:?}");
            }
        }
    }
    let vm = &view
        .fields
        .iter()
        .find(|f| f.name == "von_mises_kpa")
        .unwrap()
        .values;
    let max = result["max_von_mises_kpa"].as_f64().unwrap();
    assert!(
        vm.iter().all(|&v| v >= 0.0 && v <= max * (1.0 + 1e-6)),
        "{max}"
    );
    assert!(vm.iter().any(|&v| v > 0.1 * max));
    server
        .get_reply(&at("/mesh?part=skin&format=view"))
        .await
        .problem(422, Some("/query/format"));
    server.stop().await;
}

/// `POST /v1/phantoms` stores the generator's mesh as an upload would, and names a bad
/// measurement by its field.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_phantom_is_generated_to_measurements_and_stored_as_a_mesh() {
    let server = Server::start().await;
    let r = server
        .post(
            "/v1/phantoms",
            &json!({"band_cm": 75, "cup": "D", "ptosis": 0.2, "edge_mm": 30, "rim_cells": 4, "name": "s7"}),
        )
        .await;
    assert_eq!(r.status, 201, "{}", r.text());
    let info = r.json();
    let want = mammasim::fe::mesh::generate::TorsoPhantom {
        band_cm: 75.0,
        cup: 'D',
        ptosis: 0.2,
        edge_mm: 30.0,
    }
    .coarse_mesh(4)
    .unwrap();
    assert_eq!(info["tets"], want.n_tets());
    assert_eq!(info["nodes"], want.n_nodes());
    assert_eq!(info["name"], "s7");
    assert_eq!(info["source_format"], "phantom");
    assert_eq!(info["phantom"]["cup"], "D");
    let got = server.get_json(&r.location()).await;
    assert_eq!(got["id"], info["id"]);
    let list = server.get_json("/v1/meshes").await;
    assert_eq!(list["meshes"].as_array().unwrap().len(), 1);
    for (body, pointer) in [
        (json!({"band_cm": 200}), "/band_cm"),
        (json!({"cup": "Z"}), "/cup"),
        (json!({"edge_mm": 2}), "/edge_mm"),
        (json!({"rim_cells": 40}), "/rim_cells"),
        (json!({"ptosis": "some"}), "/ptosis"),
        (json!({"name": 7}), "/name"),
    ] {
        let (status, p) = server.post_json("/v1/phantoms", &body).await;
        assert_eq!(status, 422, "{body}: {p}");
        assert_eq!(p["pointer"], pointer, "{body}: {p}");
    }
    let (status, _) = server
        .post_json("/v1/phantoms", &json!({"colour": 1}))
        .await;
    assert_eq!(status, 422);
    server.stop().await;
}

async fn idempotency_pagination_and_problems(engine: Engine) {
    let server = Server::start_on_with(engine, |c| c.job_body_limit = 1 << 20).await;
    let k1 = [("Idempotency-Key", "k1")];
    let first = server
        .post_with_headers("/v1/jobs", &tiny_job(1.0), &k1)
        .await;
    assert_eq!(first.status, 202);
    let again = server
        .post_with_headers("/v1/jobs", &tiny_job(1.0), &k1)
        .await;
    assert_eq!(again.status, 200);
    assert_eq!(
        first.json()["id"],
        again.json()["id"],
        "same key and body: the first job"
    );
    let other = server
        .post_with_headers("/v1/jobs", &tiny_job(2.0), &k1)
        .await;
    other.problem(422, Some("/headers/idempotency-key"));
    server.post("/v1/jobs", &tiny_job(3.0)).await;
    server.post("/v1/jobs", &tiny_job(4.0)).await;

    // pagination: 3 jobs, pages of 2
    let page1 = server.get_json("/v1/jobs?page_size=2").await;
    assert_eq!(page1["jobs"].as_array().unwrap().len(), 2);
    let token = page1["next_page_token"].as_str().unwrap().to_string();
    let page2 = server
        .get_json(&format!("/v1/jobs?page_size=2&page_token={token}"))
        .await;
    assert_eq!(page2["jobs"].as_array().unwrap().len(), 1);
    assert!(page2["next_page_token"].is_null());

    // problems
    server.get_reply("/v1/jobs/nope").await.problem(404, None);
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
    let (status, p) = server.post_json("/v1/jobs", &over_budget).await;
    assert_eq!(status, 422);
    assert_eq!(p["pointer"], "/budget_minutes");
    assert!(p["detail"].as_str().unwrap().contains("estimated"), "{p}");
    let mut bad = phantom_job(2);
    bad["materials"]["breast"]["nu"] = json!(0.7);
    let (status, p) = server.post_json("/v1/jobs", &bad).await;
    assert_eq!(status, 422);
    assert_eq!(p["pointer"], "/materials/breast/nu");
    let mut unknown_set = phantom_job(2);
    unknown_set["fixed"] = json!(["back"]);
    let (_, p) = server.post_json("/v1/jobs", &unknown_set).await;
    assert_eq!(p["pointer"], "/fixed/0");
    assert_eq!(server.oversize_post_status("/v1/jobs", 2 << 20).await, 413);
    let (status, _) = server.get("/v1/jobs?status=done").await;
    assert_eq!(status, 422);
    server.stop().await;
}

/// Parse errors name their field (not "" and "line 0"), absurd values are refused where
/// they stand instead of surfacing later as an inverted element, a 1 MB unknown key is not
/// echoed back whole, and a node meshed twice is refused before any solve.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_values_are_named_at_their_field_and_not_echoed_whole() {
    let server = Server::start_with(|c| c.workers = 0).await;
    let good = tiny_job(1.0);
    let mut cases: Vec<(Value, &str)> = Vec::new();
    let mut j = good.clone();
    j["steps"] = json!("two");
    cases.push((j, "/steps"));
    let mut j = good.clone();
    j.as_object_mut().unwrap().remove("mesh");
    cases.push((j, "/mesh"));
    let mut j = good.clone();
    j["materials"]["tissue"]["c10_kpa"] = json!(1e308);
    cases.push((j, "/materials/tissue/c10_kpa"));
    let mut j = good.clone();
    j["gravity_m_s2"][2] = json!(-1e308);
    cases.push((j, "/gravity_m_s2/2"));
    // a file named below a nested mesh is refused at its full pointer (the service reads
    // no files)
    let mut j =
        serde_json::from_str::<Value>(include_str!("../examples/compression_embedded.json"))
            .unwrap();
    j["breast"]["mesh"] = json!({"file": "breast.msh"});
    cases.push((j, "/breast/mesh/file"));
    for (spec, pointer) in cases {
        let (status, p) = server.post_json("/v1/jobs", &spec).await;
        assert_eq!(status, 422, "{pointer}: {p}");
        assert_eq!(p["pointer"], pointer, "{p}");
    }
    // a megabyte-long unknown key: named by its start
    let mut j = good.clone();
    j["k".repeat(1 << 20)] = json!(1);
    let r = server.post("/v1/jobs", &j).await;
    assert_eq!(r.status, 422);
    assert!(r.text().len() < 4096, "{} bytes", r.text().len());
    assert!(r.text().contains("unknown field"), "{}", r.text());
    // node 0 meshed twice: a copy of it takes its place in the first tet
    let mut j = good.clone();
    let mesh = &mut j["mesh"]["inline"];
    let copy = mesh["nodes"][0].clone();
    let nodes = mesh["nodes"].as_array_mut().unwrap();
    nodes.push(copy);
    let last = nodes.len() - 1;
    let tets = mesh["tets"].as_array_mut().unwrap();
    let first = tets
        .iter_mut()
        .find(|t| t.as_array().unwrap().contains(&json!(0)))
        .unwrap();
    for v in first.as_array_mut().unwrap() {
        if *v == json!(0) {
            *v = json!(last);
        }
    }
    let (status, p) = server.post_json("/v1/jobs", &j).await;
    assert_eq!(status, 422, "{p}");
    assert!(p["detail"].as_str().unwrap().contains("coincide"), "{p}");
    server.stop().await;
}

async fn a_running_job_is_cancelled_within_two_seconds(engine: Engine) {
    let server = Server::start_on(engine).await;
    let job = server.post("/v1/jobs", &phantom_job(400)).await.location();
    server
        .wait_status(&job, "running", Duration::from_secs(20))
        .await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let t0 = Instant::now();
    assert_eq!(server.cancel(&job).await, 202);
    server
        .wait_status(&job, "cancelled", Duration::from_secs(2))
        .await;
    println!("cancelled after {:?}", t0.elapsed());
    let (status, _) = server.get(&format!("{job}/result")).await;
    assert_eq!(status, 409);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_api_answers_while_two_solves_run() {
    let server = Server::start().await;
    let mut jobs = vec![];
    for _ in 0..2 {
        jobs.push(server.post("/v1/jobs", &phantom_job(100)).await.location());
    }
    for j in &jobs {
        server
            .wait_status(j, "running", Duration::from_secs(20))
            .await;
    }
    let mut set = tokio::task::JoinSet::new();
    for k in 0..200 {
        let (api, job) = (server.api.clone(), jobs[k % 2].clone());
        set.spawn(async move {
            let t0 = Instant::now();
            let (status, _) = api.get(&job).await;
            (status, t0.elapsed())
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
    for j in &jobs {
        server.cancel(j).await;
    }
    server.stop().await;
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
    let server = Server::start().await;
    for (m, p) in &spec {
        let path = p.replace("{id}", "00000000-0000-0000-0000-000000000000");
        let (status, body) = match m.as_str() {
            "get" if p.ends_with("/events") => continue, // a stream; covered above
            "get" => server.get(&path).await,
            _ => server.post_json(&path, &json!({})).await,
        };
        assert_ne!(status, 405, "{m} {p}");
        if status == 404 {
            // unknown ids answer 404 with a problem that names the resource, not the route
            let detail = body["detail"].as_str().unwrap_or_default().to_string();
            assert!(
                detail.starts_with("no ") && detail.ends_with(" with this id"),
                "{m} {p}: {detail}"
            );
        }
    }
    server.stop().await;
}

/// What openapi.yaml shows a client as a request works as shown: each example body, posted
/// with its media type, is accepted (and, for a job, runs to success).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_openapi_request_example_is_accepted() {
    let server = Server::start().await;
    for e in common::contract::request_examples() {
        assert_eq!(e.method, "post", "{} {}", e.method, e.path);
        let body = match &e.value {
            Value::String(text) => text.clone().into_bytes(),
            v => serde_json::to_vec(v).unwrap(),
        };
        let reply = server
            .upload(&e.path, body, &[("Content-Type", e.media_type.as_str())])
            .await;
        assert!(
            (200..300).contains(&reply.status),
            "POST {} ({}): {} {}",
            e.path,
            e.media_type,
            reply.status,
            reply.text()
        );
        if e.path == "/v1/jobs" {
            let id = reply.json()["id"].as_str().unwrap().to_string();
            let job = server.wait_finished(&id, Duration::from_secs(120)).await;
            assert_eq!(job["status"], "succeeded", "{job}");
            let (status, _) = server.get(&format!("/v1/jobs/{id}/result")).await;
            assert_eq!(status, 200);
        }
    }
    server.stop().await;
}

async fn upload_meshes_and_run_a_job_on_one(engine: Engine) {
    let server = Server::start_on_with(engine, |c| c.upload_body_limit = 4 << 20).await;
    let msh = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/box.msh41.msh"
    ))
    .unwrap();
    let r = server
        .upload("/v1/meshes?format=msh&name=box", msh, &[])
        .await;
    assert_eq!(r.status, 201);
    let info = r.json();
    assert_eq!(info["nodes"], 263);
    assert_eq!(info["tets"], 830);
    assert_eq!(info["name"], "box");
    let id = info["id"].as_str().unwrap().to_string();
    let got = server.get_json(&r.location()).await;
    assert_eq!(got["id"], id.as_str());
    assert!(got["quality"]["min_dihedral_deg"].as_f64().unwrap() > 5.0);

    // the native JSON format too, and the listing
    let json_mesh = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/box.msh41.msh"
    ))
    .unwrap();
    let mesh = mammasim::io::gmsh::read_msh(json_mesh.as_bytes()).unwrap();
    let r = server
        .upload(
            "/v1/meshes",
            mammasim::io::json_mesh::write_json_mesh(&mesh),
            &[("content-type", "application/json")],
        )
        .await;
    assert_eq!(r.status, 201);
    let list = server.get_json("/v1/meshes").await;
    assert_eq!(list["meshes"].as_array().unwrap().len(), 2);

    // bad uploads
    server
        .upload("/v1/meshes?format=msh", "$MeshFormat\n4.1 0 8\n", &[])
        .await
        .problem(422, None);
    let r = server.upload("/v1/meshes?format=stl", "x", &[]).await;
    assert_eq!(r.status, 422);
    assert_eq!(
        server.oversize_post_status("/v1/meshes", 5 << 20).await,
        413
    );

    // a job on the uploaded mesh
    let spec = json!({"kind": "static", "mesh": {"id": id},
        "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.495},
                      "chestwall": {"model": "neo_hookean", "c10_kpa": 5.0, "nu": 0.495}},
        "gravity_m_s2": [0, -9.81, 0], "fixed": ["posterior"], "landmarks": ["nipple"], "steps": 2});
    let r = server.post("/v1/jobs", &spec).await;
    assert_eq!(r.status, 202);
    let job = r.location();
    server
        .wait_status(&job, "succeeded", Duration::from_secs(60))
        .await;
    let result = server.get_json(&format!("{job}/result")).await;
    assert!(
        result["landmarks"]["nipple"]["displacement_mm"][1]
            .as_f64()
            .unwrap()
            < 0.0
    );
    // an unknown mesh id is a 422 naming /mesh/id
    let mut bad = spec.clone();
    bad["mesh"] = json!({"id": "nope"});
    let (_, p) = server.post_json("/v1/jobs", &bad).await;
    assert_eq!(p["pointer"], "/mesh/id");

    let (_, metrics) = server.get_text("/metrics").await;
    assert!(
        metrics.contains("mammasim_jobs{status=\"succeeded\"} 1"),
        "{metrics}"
    );
    assert!(metrics.contains("mammasim_queue_depth 0"));
    server.stop().await;
}

async fn shutdown_puts_a_running_job_back_in_the_queue(engine: Engine) {
    let dir = TempDir::new("svc");
    let mut config = common::config(&dir.0);
    config.workers = 1;
    config.database_url = engine.fresh_database_url().await;
    let server = Server::with_config(config.clone(), dir).await;
    let job = server.post("/v1/jobs", &phantom_job(400)).await.location();
    server
        .wait_status(&job, "running", Duration::from_secs(20))
        .await;
    let t0 = Instant::now();
    let dir = server.stop_with_grace(Duration::from_millis(200)).await;
    assert!(
        t0.elapsed() < Duration::from_secs(5),
        "stopped within the grace period plus one iteration"
    );
    // on the next start the job is queued again (and runs)
    let server = Server::with_config(config, dir).await;
    let job = server.get_json(&job).await;
    assert!(
        job["status"] == "queued" || job["status"] == "running",
        "{job}"
    );
    assert!(
        job["attempts"].as_i64().unwrap() <= 1,
        "a released job does not burn an attempt: {job}"
    );
    server.stop().await;
}

async fn api_keys_isolate_tenants(engine: Engine) {
    use mammasim::api::config::ApiKey;
    let server = Server::start_on_with(engine, |c| {
        c.workers = 1;
        c.api_keys = vec![
            ApiKey {
                key: "key-of-lab-a".into(),
                tenant: "lab-a".into(),
            },
            ApiKey {
                key: "key-of-lab-b".into(),
                tenant: "lab-b".into(),
            },
        ];
    })
    .await;
    let lab_a = ("authorization", "Bearer key-of-lab-a");
    let lab_b = ("authorization", "Bearer key-of-lab-b");
    // no key, or a wrong key: 401
    server.get_reply("/v1/jobs").await.problem(401, None);
    let r = server
        .get_with_headers("/v1/jobs", &[("authorization", "Bearer key-of-lab-c")])
        .await;
    assert_eq!(r.status, 401);
    // health needs no key
    assert_eq!(server.get("/healthz").await.0, 200);
    // lab A's job is invisible to lab B
    let r = server
        .post_with_headers("/v1/jobs", &tiny_job(1.0), &[lab_a])
        .await;
    assert_eq!(r.status, 202);
    let location = r.location();
    let a = server.get_with_headers(&location, &[lab_a]).await;
    assert_eq!(a.status, 200);
    let b = server.get_with_headers(&location, &[lab_b]).await;
    assert_eq!(b.status, 404);
    let list = server.get_with_headers("/v1/jobs", &[lab_b]).await.json();
    assert!(list["jobs"].as_array().unwrap().is_empty());
    // the same Idempotency-Key in two tenants makes two jobs
    let same = ("Idempotency-Key", "same");
    let ja = server
        .post_with_headers("/v1/jobs", &tiny_job(2.0), &[lab_a, same])
        .await
        .json();
    let jb = server
        .post_with_headers("/v1/jobs", &tiny_job(2.0), &[lab_b, same])
        .await
        .json();
    assert_ne!(ja["id"], jb["id"]);
    server.stop().await;
}

async fn upload_a_trace_with_a_gap(engine: Engine) {
    let server = Server::start_on(engine).await;
    let csv = "time,nipple_x,nipple_y,nipple_z\n0.0,1,2,3\n0.01,1,2,\n0.02,1,2,3\n";
    let r = server
        .upload("/v1/traces?format=csv&name=lean", csv, &[])
        .await;
    assert_eq!(r.status, 201);
    let info = r.json();
    assert_eq!(info["markers"], json!(["nipple"]));
    assert_eq!(info["frames"], 3);
    assert_eq!(info["gaps"][0]["first_frame"], 1);
    let got = server.get_json(&r.location()).await;
    assert_eq!(got["id"], info["id"]);
    let list = server.get_json("/v1/traces").await;
    assert_eq!(list["traces"].as_array().unwrap().len(), 1);
    let r = server.upload("/v1/traces?format=csv", "garbage", &[]).await;
    assert_eq!(r.status, 422);
    server.stop().await;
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
    let server = Server::start().await;
    let r = server
        .upload(
            "/v1/traces?format=csv&name=lean",
            rigid_lean_csv(1.0, 50.0, 20.0),
            &[],
        )
        .await;
    assert_eq!(r.status, 201);
    let id = r.json()["id"].as_str().unwrap().to_string();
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
    let (status, p) = server.post_json("/v1/jobs", &spec).await;
    assert_eq!(status, 422);
    assert_eq!(p["pointer"], "/motion/lean/markers/T7", "{p}");
    spec["motion"]["lean"]["markers"] = json!({});
    spec["motion"]["lean"]["trace"] = json!({"id": "nope"});
    let (status, p) = server.post_json("/v1/jobs", &spec).await;
    assert_eq!(status, 422);
    assert_eq!(p["pointer"], "/motion/lean/trace/id", "{p}");
    spec["motion"]["lean"]["trace"] = json!({"id": id});
    spec["dynamics"]["damping_ratio"] = json!(-1);
    let (status, p) = server.post_json("/v1/jobs", &spec).await;
    assert_eq!(status, 422);
    assert_eq!(p["pointer"], "/dynamics/damping_ratio", "{p}");
    spec["dynamics"]["damping_ratio"] = json!(0.2);
    let r = server.post("/v1/jobs", &spec).await;
    assert_eq!(r.status, 202);
    let location = r.location();
    let job = server
        .wait_status(&location, "succeeded", Duration::from_secs(300))
        .await;
    assert_eq!(job["kind"], "dynamic");
    let result = server.get_json(&format!("{location}/result")).await;
    assert_eq!(result["motion"], "lean");
    let dl = result["dl_fem_pct"].as_array().unwrap();
    assert_eq!(dl.len(), 51);
    // leaning forward brings the nipples together (seed 000 §4.1)
    assert!(
        dl.last().unwrap().as_f64().unwrap() < -0.5,
        "{:?}",
        dl.last()
    );
    let curve = server
        .get_json(&format!("{location}/curves/nipple_distance"))
        .await;
    assert_eq!(curve["theta_deg"].as_array().unwrap().len(), 51);
    assert_eq!(curve["dl_fem_pct"], result["dl_fem_pct"]);
    server.stop().await;
}

/// A `calibrate` job through the service: out-of-range uncertainty settings are a 422 naming
/// the field; the result says how well alpha is known (noise, interval per objective,
/// `identifiable`) and serves the body-frame trajectories as a curve.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_calibrate_job_reports_how_well_alpha_is_known() {
    let server = Server::start().await;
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
    let (status, p) = server.post_json("/v1/jobs", &spec).await;
    assert_eq!(status, 422);
    assert_eq!(p["pointer"], "/settings/uncertainty/confidence", "{p}");
    spec["settings"]["uncertainty"]["confidence"] = json!(0.9);
    let r = server.post("/v1/jobs", &spec).await;
    assert_eq!(r.status, 202);
    let location = r.location();
    server
        .wait_status(&location, "succeeded", Duration::from_secs(600))
        .await;
    let result = server.get_json(&format!("{location}/result")).await;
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
    let (_, curve) = server
        .get_text(&format!("{location}/curves/trajectories?format=csv"))
        .await;
    assert!(
        curve.starts_with("t_s,exp_left_x_mm"),
        "{}",
        &curve[..80.min(curve.len())]
    );
    server.stop().await;
}

/// A `bra_fit` job as a bra designer's form submits it: each bad value is refused with a 422
/// at its pointer before anything is queued (the style, the fabrics, the subject, the
/// phantom's measurements, a lattice too coarse for the straps), and a good one is stored
/// with its plan (the body and the bra's fabric counted in its equations).
/// The parametric bra of the coarse phantom as a designer would upload it: one surface,
/// a group per component, seams shared.
fn uploaded_bra_json() -> (Value, Vec<String>) {
    use mammasim::fe::mesh::generate::{parametric_bra, BraStyle, TorsoPhantom};
    let g = TorsoPhantom {
        edge_mm: 40.0,
        ..Default::default()
    }
    .geometry()
    .unwrap();
    let bra = parametric_bra(
        &g,
        &BraStyle {
            strap_width_mm: 30.0,
            edge_mm: 20.0,
            ..Default::default()
        },
    )
    .unwrap();
    let mut global: Vec<Vec<usize>> = Vec::new();
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    for c in &bra.components {
        let mut ids = vec![usize::MAX; c.nodes.len()];
        for &(i, (k, n)) in &c.tied {
            ids[i] = global[k][n];
        }
        for (i, p) in c.nodes.iter().enumerate() {
            if ids[i] == usize::MAX {
                vertices.push(*p);
                ids[i] = vertices.len() - 1;
            }
        }
        global.push(ids);
    }
    let (mut triangles, mut groups) = (Vec::new(), Vec::new());
    for (c, ids) in bra.components.iter().zip(&global) {
        for t in &c.triangles {
            triangles.push(t.map(|v| ids[v]));
            groups.push(c.name.clone());
        }
    }
    let mut anchors = serde_json::Map::new();
    for c in &bra.components {
        if !c.anchors.is_empty() {
            anchors.insert(
                c.name.clone(),
                json!(c.anchors.iter().map(|&a| c.nodes[a]).collect::<Vec<_>>()),
            );
        }
    }
    let kinds: serde_json::Map<String, Value> = bra
        .components
        .iter()
        .map(|c| {
            let k = match c.kind {
                mammasim::fe::mesh::generate::ComponentKind::Band => "band",
                mammasim::fe::mesh::generate::ComponentKind::Cup => "cup",
                mammasim::fe::mesh::generate::ComponentKind::Strap => "strap",
            };
            (c.name.clone(), json!(k))
        })
        .collect();
    (
        json!({"surface": {"vertices": vertices, "triangles": triangles, "groups": groups},
               "components": kinds, "anchors": anchors, "pre_tension": 0.2}),
        bra.components.iter().map(|c| c.name.clone()).collect(),
    )
}

/// A designer's bra given inline is accepted (202) and each fault in it is a 422 naming
/// the component: a group without a kind, normals facing out of the body or disagreeing
/// across an edge, a bra far from the body, a strap cut loose, an anchor off its strap.
#[tokio::test]
async fn an_uploaded_bra_names_each_bad_component() {
    let server = Server::start_with(|c| c.workers = 0).await;
    let mut good: Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/bra_fit.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let (bra, names) = uploaded_bra_json();
    good["bra"] = bra;
    let r = server.post("/v1/jobs", &good).await;
    assert_eq!(r.status, 202, "{}", r.text());
    let groups: Vec<String> = good["bra"]["surface"]["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g.as_str().unwrap().to_string())
        .collect();
    let of =
        |name: &str| -> Vec<usize> { (0..groups.len()).filter(|&t| groups[t] == name).collect() };
    let mut cases: Vec<(Value, &str, &str)> = Vec::new();
    // a group without a kind
    let mut j = good.clone();
    j["bra"]["components"]
        .as_object_mut()
        .unwrap()
        .remove("strap_right");
    cases.push((j, "/bra/components/strap_right", "strap_right"));
    // the left cup's normals facing out of the body
    let mut j = good.clone();
    for t in of("cup_left") {
        let tri = &mut j["bra"]["surface"]["triangles"][t];
        let (a, b) = (tri[1].clone(), tri[2].clone());
        tri[1] = b;
        tri[2] = a;
    }
    cases.push((j, "/bra/surface", "cup_left"));
    // one triangle of the right cup flipped: its normals disagree
    let mut j = good.clone();
    let t = of("cup_right")[3];
    let tri = &mut j["bra"]["surface"]["triangles"][t];
    let (a, b) = (tri[1].clone(), tri[2].clone());
    tri[1] = b;
    tri[2] = a;
    cases.push((j, "/bra/surface", "cup_right"));
    // the whole bra 200 mm in front of the body
    let mut j = good.clone();
    for v in j["bra"]["surface"]["vertices"].as_array_mut().unwrap() {
        v[2] = json!(v[2].as_f64().unwrap() + 200.0);
    }
    cases.push((j, "/bra/surface", "band"));
    // the left strap cut loose: its own copies of the seam's nodes
    let mut j = good.clone();
    {
        let surface = &mut j["bra"]["surface"];
        let used_elsewhere: std::collections::HashSet<u64> = (0..groups.len())
            .filter(|&t| groups[t] != "strap_left")
            .flat_map(|t| {
                surface["triangles"][t]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_u64().unwrap())
                    .collect::<Vec<_>>()
            })
            .collect();
        let mut copies = std::collections::HashMap::new();
        for t in of("strap_left") {
            for k in 0..3 {
                let v = surface["triangles"][t][k].as_u64().unwrap();
                if used_elsewhere.contains(&v) {
                    let n = surface["vertices"].as_array().unwrap().len() as u64;
                    let id = *copies.entry(v).or_insert_with(|| {
                        let p = surface["vertices"][v as usize].clone();
                        surface["vertices"].as_array_mut().unwrap().push(p);
                        n
                    });
                    surface["triangles"][t][k] = json!(id);
                }
            }
        }
    }
    cases.push((j, "/bra/surface", "strap_left"));
    // an anchor 50 mm off the right strap
    let mut j = good.clone();
    let a = &mut j["bra"]["anchors"]["strap_right"][0];
    a[1] = json!(a[1].as_f64().unwrap() + 50.0);
    cases.push((j, "/bra/anchors/strap_right/0", "strap_right"));
    // a parametric style with a surface
    let mut j = good.clone();
    j["bra"]["style"] = json!({"edge_mm": 15});
    cases.push((j, "/bra/style", "style"));
    for (job, pointer, name) in cases {
        let (status, p) = server.post_json("/v1/jobs", &job).await;
        assert_eq!(status, 422, "{pointer}: {p}");
        assert_eq!(p["pointer"], pointer, "{p}");
        assert!(p["detail"].as_str().unwrap().contains(name), "{name}: {p}");
    }
    assert_eq!(names.len(), 5);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bra_fit_job_names_each_bad_field() {
    let server = Server::start_with(|c| c.workers = 0).await;
    let good: Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/bra_fit.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let with = |pointer: &str, value: Value| {
        let mut j = good.clone();
        *j.pointer_mut(pointer)
            .unwrap_or_else(|| panic!("{pointer}")) = value;
        j
    };
    let cases = [
        (
            with("/bra/style/strap_width_mm", json!(60)),
            "/bra/style/strap_width_mm",
        ),
        // a strap narrower than the lattice's edge has no cells across it
        (
            with("/bra/style/strap_width_mm", json!(18)),
            "/bra/style/strap_width_mm",
        ),
        (with("/bra/pre_tension", json!(-0.1)), "/bra/pre_tension"),
        (
            with(
                "/bra/fabrics",
                json!({"cup": {"thickness_mm": 0, "young_kpa": 3500, "poisson": 0.3}}),
            ),
            "/bra/fabrics/cup/thickness_mm",
        ),
        (
            with("/subject/mesh", json!("breast_on_slab")),
            "/subject/mesh",
        ),
        (
            with("/subject/mesh", json!({"phantom": {"cup": "Z"}})),
            "/subject/mesh/phantom/cup",
        ),
        (
            with("/subject/materials/chestwall/nu", json!(0.7)),
            "/subject/materials/chestwall/nu",
        ),
        (
            with("/contact/search_radius_mm", json!(-1)),
            "/contact/search_radius_mm",
        ),
        (
            {
                let mut j = good.clone();
                j["contact"]["friction"] = json!(-0.3);
                j
            },
            "/contact/friction",
        ),
        (
            {
                let mut j = good.clone();
                j["subject"]["skin"] = json!({"surface": "dermis", "thickness_mm": 1,
                                              "young_kpa": 650, "poisson": 0.3});
                j
            },
            "/subject/skin/surface",
        ),
        // the bra in motion: a trace without the clavicle that drives the torso
        (
            {
                let mut j = good.clone();
                j["motion"] = json!({"walking": {"trace": {"inline": {
                    "times_s": [0.0, 0.01, 0.02],
                    "markers": {"sternum": [[0, 0, 0], [0, 1, 0], [0, 2, 0]]}}}}});
                j
            },
            "/motion/walking/markers/clavicle",
        ),
        (
            {
                let mut j = good.clone();
                j["motion"] = json!({"walking": {"trace": {"inline": {
                    "times_s": [0.0, 0.01, 0.02],
                    "markers": {"clavicle": [[0, 0, 0], [0, 1, 0], [0, 2, 0]]}}}},
                    "dynamics": {"dt_s": -1}});
                j
            },
            "/motion/dynamics/dt_s",
        ),
    ];
    for (spec, pointer) in cases {
        let (status, p) = server.post_json("/v1/jobs", &spec).await;
        assert_eq!(status, 422, "{pointer}: {p}");
        assert_eq!(p["pointer"], pointer, "{p}");
    }
    // a chest wall without a material: the region is named
    let mut no_chest = good.clone();
    no_chest["subject"]["materials"]
        .as_object_mut()
        .unwrap()
        .remove("chestwall");
    let (status, p) = server.post_json("/v1/jobs", &no_chest).await;
    assert_eq!(status, 422);
    assert_eq!(p["pointer"], "/subject/materials", "{p}");
    assert!(p["detail"].as_str().unwrap().contains("chestwall"), "{p}");

    let r = server.post("/v1/jobs", &good).await;
    assert_eq!(r.status, 202);
    let job = r.json();
    assert_eq!(job["kind"], "bra_fit");
    let plan = &job["plan"];
    assert_eq!(plan["tets"], 2880, "{plan}");
    // the body's MINI unknowns alone are fewer than the equations with the bra
    let body_only = server
        .post_json(
            "/v1/jobs",
            &json!({"kind": "static", "mesh": "phantom_coarse",
                "materials": good["subject"]["materials"], "gravity_m_s2": [0, -9.81, 0],
                "fixed": ["posterior"]}),
        )
        .await
        .1;
    assert!(
        plan["equations"].as_u64().unwrap() > body_only["plan"]["equations"].as_u64().unwrap(),
        "{plan} vs {}",
        body_only["plan"]
    );
    server.stop().await;
}

/// The framework's own rejections are problem documents like every other error, naming the
/// field where there is one: a query string that does not parse (a repeated key, a `frame`
/// that is no number), a method a route does not take, a body over the limit, and a job
/// body that is not JSON (415).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn framework_rejections_are_problems_too() {
    let server = Server::start_with(|c| {
        c.job_body_limit = 1 << 20;
        c.workers = 0;
    })
    .await;
    server
        .get_reply("/v1/jobs?status=queued&status=running")
        .await
        .problem(400, Some("/query/status"));
    let job = server.submit(&tiny_job(1.0)).await;
    let id = job["id"].as_str().unwrap();
    server
        .get_reply(&format!("/v1/jobs/{id}/mesh?frame=first"))
        .await
        .problem(400, Some("/query/frame"));
    let put = server.client.put(server.url("/v1/jobs"));
    let r = server.send(put).await;
    r.problem(405, None);
    assert!(r.header("allow").contains("POST"), "{}", r.header("allow"));
    let (status, head) = server.oversize_post("/v1/jobs", 2 << 20).await;
    assert_eq!(status, 413);
    assert!(
        head.contains("content-type: application/problem+json"),
        "{head}"
    );
    let body = serde_json::to_vec(&tiny_job(1.0)).unwrap();
    for wrong in ["text/plain", "application/x-www-form-urlencoded"] {
        server
            .upload("/v1/jobs", body.clone(), &[("content-type", wrong)])
            .await
            .problem(415, Some("/headers/content-type"));
    }
    for right in ["application/json; charset=utf-8", "application/merge+json"] {
        let r = server
            .upload("/v1/jobs", body.clone(), &[("content-type", right)])
            .await;
        assert_eq!(r.status, 202, "{right}: {}", r.text());
    }
    let none = server.upload("/v1/jobs", body, &[]).await;
    assert_eq!(none.status, 202, "a body without a type is read as JSON");
    server.stop().await;
}

/// On SIGTERM the service drains: readiness answers 503 at once, while health, job status
/// and submissions keep answering until the running job's grace period is over.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn draining_is_not_ready_but_still_answers() {
    let server = Server::start_with(|c| c.workers = 1).await;
    let job = server.post("/v1/jobs", &phantom_job(400)).await.location();
    server
        .wait_status(&job, "running", Duration::from_secs(20))
        .await;
    let api = server.api.clone();
    let stopping = tokio::spawn(server.stop_with_grace(Duration::from_secs(3)));
    tokio::time::sleep(Duration::from_millis(300)).await;
    api.get_reply("/readyz").await.problem(503, None);
    let (status, _) = api.get_text("/healthz").await;
    assert_eq!(status, 200);
    let (status, j) = api.get(&job).await;
    assert_eq!(status, 200, "{j}");
    assert_eq!(
        j["status"], "running",
        "the job is still in its grace period"
    );
    let stored = api.post("/v1/jobs", &tiny_job(1.0)).await;
    assert_eq!(stored.status, 202, "kept for the next start");
    let _dir = stopping.await.unwrap();
    assert!(
        api.client.get(api.url("/healthz")).send().await.is_err(),
        "closed once drained"
    );
}

/// Unmounts a filesystem the test mounted.
struct Unmount(std::path::PathBuf);

impl Drop for Unmount {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount")
            .arg("-l")
            .arg(&self.0)
            .status();
    }
}

/// Writes zeros to `path` until the filesystem is full.
fn fill_up(path: &std::path::Path) {
    use std::io::Write;
    let mut f = std::fs::File::create(path).unwrap();
    for chunk in [1 << 20, 4 << 10, 512] {
        let zeros = vec![0u8; chunk];
        while f.write_all(&zeros).is_ok() {}
    }
    let _ = f.flush();
}

/// A 202 means the job is stored, also on a full disk: on a small tmpfs filled to the last
/// byte, new jobs and uploads are refused with 507 and `Retry-After`, readiness is 503,
/// nothing stored before changes, and the service takes work again once space returns.
/// Then with space below the size of the job (but above the reserve), SQLite itself runs
/// out: the commit fails, and the client must hear it (before the fix it got a 202 for a
/// job that was never stored).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_disk_loses_nothing_acknowledged() {
    let mount = TempDir::new("tmpfs");
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=24m", "tmpfs"])
        .arg(&mount.0)
        .status()
        .expect("mount runs");
    assert!(
        mounted.success(),
        "this test mounts a small tmpfs (root, here and in CI)"
    );
    let _unmount = Unmount(mount.0.clone());
    let data = mount.join("data");
    let mut config = common::config(&data);
    config.workers = 0;
    config.store_reserve_bytes = 256 << 10;
    let server = Server::with_config(config, TempDir(data)).await;
    let first = server.submit(&tiny_job(1.0)).await;
    let first_url = format!("/v1/jobs/{}", first["id"].as_str().unwrap());
    let before = server.get_json(&first_url).await;
    let block = mammasim::fe::mesh::generate::box_mesh(10.0, 10.0, 10.0, [3, 3, 3]);
    let mesh = server.upload_mesh(&block, "block").await;
    let mesh_before = server.get_json(&format!("/v1/meshes/{mesh}")).await;

    let filler = mount.join("filler");
    fill_up(&filler);
    server.get_reply("/readyz").await.problem(503, None);
    let r = server.post("/v1/jobs", &tiny_job(2.0)).await;
    r.problem(507, None);
    assert!(r.header("retry-after").parse::<u32>().is_ok());
    let json = mammasim::io::json_mesh::write_json_mesh(&block).into_bytes();
    let r = server
        .upload("/v1/meshes?format=json&name=more", json, &[])
        .await;
    r.problem(507, None);
    assert_eq!(server.get_json(&first_url).await, before);
    assert_eq!(
        server.get_json(&format!("/v1/meshes/{mesh}")).await,
        mesh_before
    );

    // free space above the reserve but half of what the job needs: SQLite itself fails
    let big = block_job(1.0, 16);
    let need = serde_json::to_vec(&big).unwrap().len() as u64;
    let free = need / 2;
    assert!(free > (256 << 10) + (64 << 10), "{need} bytes");
    let used = std::fs::metadata(&filler).unwrap().len();
    let file = std::fs::OpenOptions::new()
        .write(true)
        .open(&filler)
        .unwrap();
    file.set_len(used.saturating_sub(free)).unwrap();
    drop(file);
    let mut refused = 0;
    for k in 0..4 {
        let r = server.post("/v1/jobs", &big).await;
        match r.status {
            202 => {
                let (status, _) = server.get(&r.location()).await;
                assert_eq!(status, 200, "a 202 for a job that was not stored");
            }
            _ => {
                let p = r.problem(507, None);
                if k == 0 {
                    assert!(
                        p["detail"].as_str().unwrap().contains("disk is full"),
                        "{p}"
                    );
                }
                refused += 1;
            }
        }
    }
    assert!(refused > 0, "{free} bytes cannot hold four jobs of {need}");
    assert_eq!(server.get_json(&first_url).await, before);

    // space returns
    std::fs::remove_file(&filler).unwrap();
    let (status, _) = server.get_text("/readyz").await;
    assert_eq!(status, 200);
    let again = server.submit(&tiny_job(3.0)).await;
    let (status, _) = server
        .get(&format!("/v1/jobs/{}", again["id"].as_str().unwrap()))
        .await;
    assert_eq!(status, 200);
    assert_eq!(server.get_json(&first_url).await, before);
    let listed = server.get_json("/v1/jobs?page_size=500").await;
    let ids: Vec<&str> = listed["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["id"].as_str().unwrap())
        .collect();
    assert!(ids.contains(&first["id"].as_str().unwrap()));
    assert_eq!(ids.len(), 2 + 4 - refused, "{ids:?}");
    server.stop().await;
}

/// An implant job through the service: pockets inflated to their volumes, the pressure
/// against the volume as a curve, the view surface; and each bad field named.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_implant_job_inflates_its_pockets_and_names_each_bad_field() {
    let server = Server::start().await;
    let spec: Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/implant.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let bad = |f: &dyn Fn(&mut Value)| {
        let mut s = spec.clone();
        f(&mut s);
        s
    };
    for (body, pointer) in [
        (
            bad(&|s| s["implants"][0]["volume_ml"] = json!(0)),
            "/implants/0/volume_ml",
        ),
        (
            bad(&|s| s["implants"][1]["volume_ml"] = json!(-40)),
            "/implants/1/volume_ml",
        ),
        (
            bad(&|s| s["subject"]["mesh"] = json!("breast_on_slab")),
            "/implants/0/footprint/breast",
        ),
        (
            bad(&|s| s["subject"]["element"] = json!("tet10")),
            "/subject/element",
        ),
        (
            bad(&|s| s["implants"][0]["lower_region"] = json!("muscle")),
            "/implants/0/lower_region",
        ),
        (
            bad(&|s| s["implants"][1]["name"] = json!("left")),
            "/implants/1/name",
        ),
        (bad(&|s| s["implants"] = json!([])), "/implants"),
        (
            bad(&|s| s["budget_minutes"] = json!(0.001)),
            "/budget_minutes",
        ),
        (
            bad(&|s| s["fill"] = json!({"type": "solid", "layers": 20})),
            "/fill/layers",
        ),
        (
            bad(&|s| s["implants"][0]["footprint"] = json!({"facet_set": "pocket_left"})),
            "/implants/0/footprint/facet_set",
        ),
        (
            bad(&|s| {
                s["implants"][0]["implant"] = json!("round_moderate_999");
                s["implants"][0]
                    .as_object_mut()
                    .unwrap()
                    .remove("volume_ml");
            }),
            "/implants/0/implant",
        ),
        (
            bad(&|s| s["implants"][0]["implant"] = json!("round_moderate_150")),
            "/implants/0/volume_ml",
        ),
        (
            bad(&|s| {
                s["implants"][0]["implant"] =
                    json!({"volume_ml": 300, "width_mm": 120, "projection_mm": 4});
                s["implants"][0]
                    .as_object_mut()
                    .unwrap()
                    .remove("volume_ml");
            }),
            "/implants/0/implant",
        ),
        (
            bad(&|s| {
                s["implants"][0]["implant"] = json!("round_low_750");
                s["implants"][0]
                    .as_object_mut()
                    .unwrap()
                    .remove("volume_ml");
            }),
            "/implants/0/implant",
        ),
        (
            bad(&|s| s["fill"] = json!({"type": "gel", "bulk_modulus_kpa": -1})),
            "/fill/bulk_modulus_kpa",
        ),
        (
            bad(&|s| {
                s["fill"] = json!({"type": "solid", "material":
                    {"model": "neo_hookean", "c10_kpa": 0.71, "nu": 0.7}})
            }),
            "/fill/material/nu",
        ),
        (
            bad(&|s| {
                s["implants"][0]["footprint"] =
                    json!({"centre_mm": [0, 900, 0], "normal": [0, 0, 1], "radii_mm": [30, 30]})
            }),
            "/implants/0/footprint",
        ),
    ] {
        let (status, p) = server.post_json("/v1/jobs", &body).await;
        assert_eq!(status, 422, "{p}");
        assert_eq!(p["pointer"], pointer, "{p}");
    }
    // the catalogue a form offers: every entry an implant job takes by its id
    let catalogue = server.get_json("/v1/implants").await;
    let entries = catalogue["implants"].as_array().unwrap();
    assert_eq!(entries.len(), 100);
    let moderate = entries
        .iter()
        .find(|e| e["id"] == "round_moderate_200")
        .unwrap();
    assert_eq!(moderate["volume_ml"].as_f64(), Some(200.0));
    let r = server.post("/v1/jobs", &spec).await;
    assert_eq!(r.status, 202, "{}", r.text());
    let location = r.location();
    server
        .wait_status(&location, "succeeded", Duration::from_secs(240))
        .await;
    let result = server.get_json(&format!("{location}/result")).await;
    assert_eq!(result["kind"], "implant");
    for p in result["pockets"].as_array().unwrap() {
        let (v, t) = (
            p["volume_ml"].as_f64().unwrap(),
            p["target_ml"].as_f64().unwrap(),
        );
        assert!((v - t).abs() < 0.005 * t, "{p}");
        assert!(p["pressure_kpa"].as_f64().unwrap() > 0.0);
    }
    let curve = server
        .get_json(&format!("{location}/curves/pocket_pressure"))
        .await;
    let p = curve["left_pressure_kpa"].as_array().unwrap();
    assert_eq!(p.len(), curve["left_volume_ml"].as_array().unwrap().len());
    assert!(p.windows(2).all(|w| w[1].as_f64() > w[0].as_f64()));
    let view = server
        .get_reply(&format!("{location}/mesh?format=view"))
        .await;
    assert_eq!(view.status, 200);
    mammasim::io::view_surface::ViewSurface::decode(&view.body).unwrap();
    // the solid implants (the default fill), settled, and as a part of their own
    let implants = result["implants"].as_array().unwrap();
    assert_eq!(implants.len(), 2);
    for i in implants {
        let (v, v0) = (
            i["volume_ml"].as_f64().unwrap(),
            i["placed_volume_ml"].as_f64().unwrap(),
        );
        assert!((v / v0 - 1.0).abs() < 0.03, "{i}");
    }
    assert!(result["inflation"]["newton_iterations"].as_u64().unwrap() > 0);
    let part = server
        .get_reply(&format!("{location}/mesh?part=implant&format=view"))
        .await;
    assert_eq!(part.status, 200);
    let part = mammasim::io::view_surface::ViewSurface::decode(&part.body).unwrap();
    assert!(!part.triangles.is_empty());
    let vtu = server
        .get_reply(&format!("{location}/mesh?part=implant"))
        .await;
    assert_eq!(vtu.status, 200);
    assert!(String::from_utf8_lossy(&vtu.body).contains("von_mises_kpa"));
    let bad_format = server
        .get_reply(&format!("{location}/mesh?part=implant&format=json"))
        .await;
    assert_eq!(bad_format.status, 422);
    let p = bad_format.json();
    assert_eq!(p["pointer"], "/query/format");
    // the prediction against "the patient after surgery": its own skin moved as a scanner's
    // frame would be, given inline; the distance is nil, in the result and in the VTU
    let stl = server
        .get_reply(&format!("{location}/mesh?format=stl"))
        .await;
    let scan = mammasim::io::surface::read_stl(&stl.body).unwrap();
    let moved: Vec<[f64; 3]> = scan
        .vertices
        .iter()
        .map(|v| [v[0] + 7.0, v[2] - 3.0, -v[1] + 1.0])
        .collect();
    let mut with_scan = spec.clone();
    with_scan["post_op"] = json!({"surface": {"vertices": moved, "triangles": scan.triangles}});
    let r = server.post("/v1/jobs", &with_scan).await;
    assert_eq!(r.status, 202, "{}", r.text());
    let second = r.location();
    server
        .wait_status(&second, "succeeded", Duration::from_secs(240))
        .await;
    let result = server.get_json(&format!("{second}/result")).await;
    let both = result["post_op"]["comparison"]["groups"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .clone();
    assert_eq!(both["name"], "both");
    assert!(both["rms_mm"].as_f64().unwrap() < 0.01, "{both}");
    let vtu = server.get_reply(&format!("{second}/mesh")).await;
    assert!(String::from_utf8_lossy(&vtu.body).contains("distance_to_post_op_mm"));
    // a volume the pocket cannot take: the job fails and says how far each pocket got
    let mut too_big = spec.clone();
    for i in 0..2 {
        too_big["implants"][i]["volume_ml"] = json!(1500);
        too_big["implants"][i]["footprint"]["fraction"] = json!(0.2);
    }
    let r = server.post("/v1/jobs", &too_big).await;
    assert_eq!(r.status, 202, "{}", r.text());
    let third = r.location();
    let job = server
        .wait_status(&third, "failed", Duration::from_secs(240))
        .await;
    let reason = job.to_string();
    assert!(
        reason.contains("could not be inflated past left"),
        "{reason}"
    );
    server.stop().await;
}
