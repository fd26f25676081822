//! The command line, end to end: `mammasim run spec.json --out DIR`.

#![allow(clippy::needless_range_loop)]

use std::process::Command;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_mammasim")
}

#[test]
fn run_writes_result_json_and_vtu() {
    let out = std::env::temp_dir().join(format!("mammasim-cli-{}", std::process::id()));
    let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/breast_gravity.json");
    let status = Command::new(bin())
        .args(["run", spec, "--out"])
        .arg(&out)
        .output()
        .expect("runs");
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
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
    let nipple = &result["landmarks"]["nipple"];
    assert_eq!(nipple["initial_mm"].as_array().unwrap().len(), 3);
    let uy = nipple["displacement_mm"][1].as_f64().unwrap();
    assert!(uy < -1.0, "the nipple sags under gravity along -y: {uy}");
    let vtu = std::fs::read_to_string(out.join("deformed.vtu")).unwrap();
    assert!(vtu.contains("<VTKFile type=\"UnstructuredGrid\""));
    assert!(vtu.contains("Name=\"displacement\""));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn relative_mesh_paths_resolve_against_the_spec_folder() {
    let dir = std::env::temp_dir().join(format!("mammasim-cli-rel-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    let mesh_path = dir.join("meshes/m.json");
    let st = Command::new(bin())
        .args(["phantom", "--cells", "4", "--out"])
        .arg(&mesh_path)
        .output()
        .unwrap();
    assert!(st.status.success());
    let spec = r#"{"kind": "static", "mesh": {"file": "meshes/m.json"}, "element": "tet4",
        "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.45},
                      "chestwall": {"model": "elastic", "e_kpa": 30, "nu": 0.45}},
        "gravity_m_s2": [0, -9.81, 0], "fixed": ["posterior"], "landmarks": ["nipple"], "steps": 2}"#;
    std::fs::write(dir.join("spec.json"), spec).unwrap();
    let st = Command::new(bin())
        .current_dir(std::env::temp_dir())
        .arg("run")
        .arg(dir.join("spec.json"))
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert!(dir.join("out/result.json").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_specs_fail_with_the_field_named() {
    let dir = std::env::temp_dir().join(format!("mammasim-cli-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let spec = r#"{"kind": "static", "mesh": "phantom",
        "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.7},
                      "chestwall": {"model": "elastic", "e_kpa": 30, "nu": 0.45}},
        "fixed": ["posterior"]}"#;
    std::fs::write(dir.join("spec.json"), spec).unwrap();
    let st = Command::new(bin())
        .arg("run")
        .arg(dir.join("spec.json"))
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert!(!st.status.success());
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(err.contains("/materials/breast/nu"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
