//! Every file of `examples/` through the command line and through the service: both compile
//! it to the same plan (the facts the service stores with the job equal what `mammasim
//! check` prints), and the two quickest (a posture and a lean, 6 s and 26 s) run to the same
//! artifacts, byte for byte, and the same result document (timings aside). A lab that moves
//! a spec from `mammasim run` to `POST /v1/jobs` gets the same files.
//!
//! The other examples (the bra fit, 10 s; the bra fit walking and the embedded-lesion
//! compression, about a minute; the calibrations, the conformal lesion model and the NiftySim
//! case, 4 to 55 minutes) are compiled here and solved by their own tests (the bra fits
//! through the command line); they
//! run the same `Plan::run` and store their artifacts through the same list as the quick
//! ones, so what is compared here holds for them by construction.

use crate::common::{Server, TempDir};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::Duration;

const EXAMPLES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples");

/// The examples solved by both front ends here.
const QUICK: [&str; 2] = ["breast_gravity.json", "lean_dynamic.json"];

fn examples() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(EXAMPLES)
        .expect("examples/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    assert!(v.len() >= 8, "the examples folder has {} specs", v.len());
    v
}

fn cli(args: &[&str]) -> std::process::Output {
    crate::common::succeeds(crate::common::mammasim().args(args))
}

/// The spec as a lab hands it to the service: every `{"file": ...}` mesh uploaded (read
/// here as the command line reads it, sent in the native JSON format), its id in its place.
async fn for_service(server: &Server, path: &Path) -> Value {
    let mut spec: Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("spec")).expect("JSON");
    let dir = path.parent().expect("folder").to_path_buf();
    let mut files = Vec::new();
    collect_files(&spec, "", &mut files);
    for (pointer, file) in files {
        let mesh = mammasim::io::mesh_file::read_mesh_file(&dir.join(&file)).expect("mesh file");
        let id = server.upload_mesh(&mesh, "example").await;
        *spec.pointer_mut(&pointer).expect("pointer") = serde_json::json!({"id": id});
    }
    spec
}

/// Pointers of `{"file": ...}` objects under a `mesh` key.
fn collect_files(v: &Value, at: &str, out: &mut Vec<(String, String)>) {
    if let Value::Object(map) = v {
        for (k, child) in map {
            let p = format!("{at}/{k}");
            match (k.as_str(), child.get("file").and_then(Value::as_str)) {
                ("mesh", Some(f)) => out.push((p, f.to_string())),
                _ => collect_files(child, &p, out),
            }
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_example_compiles_to_the_same_plan_through_both_front_ends() {
    crate::one_solver_thread();
    // an API-only server: submissions compile and are stored, nothing runs
    let dir = TempDir::new("examples");
    let mut config = crate::common::config(&dir.0);
    config.workers = 0;
    let server = Server::with_config(config, dir).await;
    for path in examples() {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let out = cli(&["check", path.to_str().unwrap()]);
        let cli_facts: Value = serde_json::from_slice(&out.stdout).expect("check prints JSON");
        let spec = for_service(&server, &path).await;
        let job = server.submit(&spec).await;
        assert_eq!(job["plan"], cli_facts, "{name}: the service's plan differs");
        assert!(cli_facts["equations"].as_u64().unwrap() > 0, "{name}");
        assert_eq!(job["kind"], cli_facts["kind"], "{name}");
        println!(
            "{name}: {} tets, {} equations, estimate {} min",
            cli_facts["tets"], cli_facts["equations"], cli_facts["estimate_minutes"]
        );
    }
    server.stop().await;
}

/// The result document without what depends on the clock.
fn timeless(v: &Value) -> Value {
    match v {
        Value::Object(map) => Value::Object(
            map.iter()
                .filter(|(k, _)| !["wall_s", "solve_s", "timings", "seconds"].contains(&k.as_str()))
                .map(|(k, v)| (k.clone(), timeless(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(timeless).collect()),
        other => other.clone(),
    }
}

/// A CSV without its `seconds` column.
fn without_seconds(csv: &[u8]) -> String {
    let text = String::from_utf8_lossy(csv);
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let keep: Vec<usize> = (0..head.len()).filter(|&i| head[i] != "seconds").collect();
    let row = |cells: Vec<&str>| keep.iter().map(|&i| cells[i]).collect::<Vec<_>>().join(",");
    std::iter::once(row(head))
        .chain(lines.map(|l| row(l.split(',').collect())))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Where the service serves an artifact.
fn artifact_path(id: &str, name: &str) -> String {
    let mesh = |q: &str| format!("/v1/jobs/{id}/mesh?{q}");
    match name {
        "deformed.vtu" => mesh("format=vtu"),
        "deformed.json" => mesh("format=json"),
        "deformed_surface.stl" => mesh("format=stl"),
        "lesion.vtu" => mesh("part=lesion&format=vtu"),
        "lesion.json" => mesh("part=lesion&format=json"),
        "lesion.stl" => mesh("part=lesion&format=stl"),
        "view.bin" => mesh("format=view"),
        "lesion_view.bin" => mesh("part=lesion&format=view"),
        "bra_view.bin" => mesh("part=bra&format=view"),
        csv => format!(
            "/v1/jobs/{id}/curves/{}?format=csv",
            csv.strip_suffix(".csv").expect("a curve")
        ),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_quick_examples_give_the_same_files_and_results_through_both_front_ends() {
    crate::one_solver_thread();
    // the same solver threads on both sides, so the same numbers to the last bit (a
    // factorization's sums run in another order on another number of threads)
    let server = Server::start_with(|c| c.job_threads = 1).await;
    for name in QUICK {
        let path = Path::new(EXAMPLES).join(name);
        let out = TempDir::new("example-out");
        cli(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            out.0.to_str().unwrap(),
            "--threads",
            "1",
        ]);
        let cli_result: Value = serde_json::from_str(
            &std::fs::read_to_string(out.0.join("result.json")).expect("result.json"),
        )
        .expect("JSON");
        let mut written: Vec<String> = std::fs::read_dir(&out.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .filter(|n| n != "result.json")
            .collect();
        written.sort();

        let spec = for_service(&server, &path).await;
        let job = server.submit(&spec).await;
        let id = job["id"].as_str().unwrap().to_string();
        let done = server.wait_finished(&id, Duration::from_secs(900)).await;
        assert_eq!(done["status"], "succeeded", "{name}: {done}");
        let (status, service_result) = server.get(&format!("/v1/jobs/{id}/result")).await;
        assert_eq!(status, 200);

        let mut listed: Vec<String> = service_result["artifacts"]
            .as_array()
            .expect("artifacts")
            .iter()
            .map(|a| a.as_str().unwrap().to_string())
            .collect();
        listed.sort();
        assert_eq!(written, listed, "{name}: the same artifact names");
        assert_eq!(
            timeless(&cli_result),
            timeless(&service_result),
            "{name}: the same result"
        );
        for a in &written {
            let (status, _, served) = server.get_bytes(&artifact_path(&id, a)).await;
            assert_eq!(status, 200, "{name}: {a}");
            let local = std::fs::read(out.0.join(a)).unwrap();
            if a == "residual.csv" {
                assert_eq!(
                    without_seconds(&local),
                    without_seconds(&served),
                    "{name}: {a}"
                );
            } else {
                assert!(local == served, "{name}: {a} differs");
            }
        }
        println!("{name}: {} artifacts identical", written.len());
    }
    server.stop().await;
}
