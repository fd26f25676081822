//! The command line, end to end: `mammasim run spec.json --out DIR`.

#![allow(clippy::needless_range_loop)]

mod common;

use common::{mammasim, succeeds, TempDir};

#[test]
fn run_writes_result_json_and_vtu() {
    let out = TempDir::new("cli");
    let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/breast_gravity.json");
    succeeds(mammasim().args(["run", spec, "--out"]).arg(&out.0));
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(result["status"], "converged");
    assert_eq!(result["element"], "mini");
    for key in [
        "max_displacement_mm",
        "newton_iterations",
        "wall_s",
        "nodes",
        "tets",
    ] {
        assert!(result[key].is_number(), "{key}");
    }
    let nipple = &result["landmarks"]["nipple_left"];
    assert!(result["landmarks"]["nipple_right"].is_object());
    assert_eq!(nipple["initial_mm"].as_array().unwrap().len(), 3);
    let uy = nipple["displacement_mm"][1].as_f64().unwrap();
    assert!(uy < -1.0, "the nipple sags under gravity along -y: {uy}");
    let vtu = std::fs::read_to_string(out.join("deformed.vtu")).unwrap();
    assert!(vtu.contains("<VTKFile type=\"UnstructuredGrid\""));
    assert!(vtu.contains("Name=\"displacement\""));
    assert!(vtu.contains("Name=\"von_mises_kpa\""));
    assert!(vtu.contains("Name=\"cauchy_stress_kpa\""));
    assert!(result["max_von_mises_kpa"].as_f64().unwrap() > 0.0);
    // the deformed skin as STL, and the solver log as CSV
    let stl = std::fs::read(out.join("deformed_surface.stl")).unwrap();
    let skin = mammasim::io::surface::read_stl(&stl).unwrap();
    assert!(skin.triangles.len() > 100);
    let log = std::fs::read_to_string(out.join("residual.csv")).unwrap();
    assert!(log.starts_with("step,iteration,t,residual,energy,seconds\n"));
    assert_eq!(
        log.lines().count(),
        1 + result["log"].as_array().unwrap().len()
    );
}

/// A log written to a pipe (or a file) is plain text: no terminal colour codes.
#[test]
fn logs_to_a_pipe_carry_no_colour_codes() {
    let out = TempDir::new("cli-logs");
    let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/breast_gravity.json");
    let o = succeeds(
        mammasim()
            .env("RUST_LOG", "debug")
            .env_remove("NO_COLOR")
            .args(["run", spec, "--out"])
            .arg(&out.0),
    );
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(log.contains("DEBUG"), "the run logs: {log}");
    assert!(
        !log.contains('\u{1b}'),
        "colour codes in a piped log: {log}"
    );
}

#[test]
fn relative_mesh_paths_resolve_against_the_spec_folder() {
    let dir = TempDir::new("cli-rel");
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    let mesh_path = dir.join("meshes/m.json");
    succeeds(
        mammasim()
            .args(["phantom", "--cells", "4", "--out"])
            .arg(&mesh_path),
    );
    let spec = r#"{"kind": "static", "mesh": {"file": "meshes/m.json"}, "element": "tet4",
        "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.45},
                      "chestwall": {"model": "elastic", "e_kpa": 30, "nu": 0.45}},
        "gravity_m_s2": [0, -9.81, 0], "fixed": ["posterior"], "landmarks": ["nipple"], "steps": 2}"#;
    std::fs::write(dir.join("spec.json"), spec).unwrap();
    succeeds(
        mammasim()
            .current_dir(std::env::temp_dir())
            .arg("run")
            .arg(dir.join("spec.json"))
            .arg("--out")
            .arg(dir.join("out")),
    );
    assert!(dir.join("out/result.json").exists());
}

#[test]
fn bad_specs_fail_with_the_field_named() {
    let dir = TempDir::new("cli-bad");
    let spec = r#"{"kind": "static", "mesh": "phantom",
        "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.7},
                      "chestwall": {"model": "elastic", "e_kpa": 30, "nu": 0.45}},
        "fixed": ["posterior"]}"#;
    std::fs::write(dir.join("spec.json"), spec).unwrap();
    let st = mammasim()
        .arg("run")
        .arg(dir.join("spec.json"))
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert!(!st.status.success());
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(err.contains("/materials/breast/nu"), "{err}");
}

fn mesh_info_json(path: &str) -> serde_json::Value {
    let out = succeeds(mammasim().args(["mesh", "info", "--json", path]));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn mesh_info_reports_fixture_counts() {
    for f in [
        "box.msh41.msh",
        "box.msh41bin.msh",
        "box.msh22.msh",
        "box.inp",
    ] {
        let path = format!("{}/tests/data/{f}", env!("CARGO_MANIFEST_DIR"));
        let info = mesh_info_json(&path);
        assert_eq!(info["nodes"], 263, "{f}");
        assert_eq!(info["tets"], 830, "{f}");
        let regions = info["regions"].as_array().unwrap();
        let tets: Vec<(String, u64)> = regions
            .iter()
            .map(|r| {
                (
                    r["name"].as_str().unwrap().to_string(),
                    r["tets"].as_u64().unwrap(),
                )
            })
            .collect();
        assert!(tets.contains(&("breast".into(), 532)), "{f}: {tets:?}");
        assert!(tets.contains(&("chestwall".into(), 298)), "{f}: {tets:?}");
    }
}

#[test]
fn mesh_info_reads_the_meshio_vtu_fixture() {
    // written by meshio 5.3.5 (tests/data/make_vtu_fixture.py): zlib-compressed binary VTU,
    // regions from the integer cell array "gmsh:physical"
    let path = format!("{}/tests/data/box.vtu", env!("CARGO_MANIFEST_DIR"));
    let info = mesh_info_json(&path);
    assert_eq!(info["nodes"], 263);
    assert_eq!(info["tets"], 830);
    let regions: Vec<(String, u64)> = info["regions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["name"].as_str().unwrap().to_string(),
                r["tets"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        regions,
        vec![("region_1".into(), 532), ("region_2".into(), 298)]
    );
}

#[test]
fn mesh_info_on_the_real_niftysim_mesh() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/niftysim-breast-compression/volmesh3.vtk"
    );
    if !std::path::Path::new(path).exists() {
        eprintln!("shared data not present; skipping");
        return;
    }
    let info = mesh_info_json(path);
    assert_eq!(info["nodes"], 17595);
    assert_eq!(info["tets"], 95865);
    let counts: Vec<u64> = info["regions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["tets"].as_u64().unwrap())
        .collect();
    assert_eq!(counts, vec![73903, 15119, 6843]);
}

#[test]
fn mesh_convert_round_trips_through_every_format() {
    let dir = TempDir::new("cli-conv");
    let src = format!("{}/tests/data/box.msh41.msh", env!("CARGO_MANIFEST_DIR"));
    let mut prev = src.clone();
    for ext in ["json", "inp", "vtu", "msh"] {
        let out = dir.join(format!("m.{ext}"));
        succeeds(mammasim().args(["mesh", "convert", &prev]).arg(&out));
        let info = mesh_info_json(out.to_str().unwrap());
        assert_eq!(info["tets"], 830, "{ext}");
        prev = out.to_str().unwrap().to_string();
    }
}
