//! Convergence study of the elements under compression (issue 20, item 1): the lesion
//! phantom with a conformal 10 mm lesion, squeezed between seed 002's plates, solved with
//! tet4, MINI and tet10 on one mesh and on its uniform refinements (each tet split in eight,
//! the faceted geometry kept exactly). The spec is `data/convergence_compression.json`, which
//! `tests/solves/element_convergence.rs` solves too. Reported: the lesion centroid's travel
//! and the apex (nipple) node's displacement, their converged values by Richardson
//! extrapolation, and each solution's error against them. Each run is a child process of its
//! own (peak memory).
//!
//! `cargo bench --bench convergence` prints the tables; `-- --runs tet4-0,mini-1` runs some;
//! `-- --travel 0.5` scales the plates' travel; `-- --base coarse|medium` picks the base mesh.

use mammasim::fe::mesh::generate::{conformal_lesion_phantom, LesionPhantom};
use mammasim::fe::mesh::refine::refine_uniform;
use mammasim::fe::mesh::Mesh;
use mammasim::fe::solver::Silent;
use mammasim::jobs::builtin::Builtins;
use mammasim::jobs::compression_spec::CompressionSpec;
use mammasim::jobs::Resolver;
use serde_json::json;
use std::process::Command;
#[allow(dead_code)] // this bench has its own `main`, not `run_sizes`
mod common;
use common::peak_rss_mb;

/// Runs in the order of the tables: element, then refinement level.
const RUNS: [&str; 8] = [
    "tet4-0", "tet4-1", "tet4-2", "mini-0", "mini-1", "mini-2", "tet10-0", "tet10-1",
];

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .map(|i| args[i + 1].clone())
}

/// The base mesh: the lesion phantom with its lesion two (coarse) or four (medium) cells
/// across.
fn base_mesh() -> Mesh {
    let p = if arg("--base").as_deref() == Some("medium") {
        LesionPhantom {
            growth: 2.0,
            ..Default::default()
        }
    } else {
        LesionPhantom::coarse()
    };
    conformal_lesion_phantom(&p)
}

fn run_one(label: &str) {
    let (element, level) = label.split_once('-').expect("element-level");
    let level: usize = level.parse().expect("a refinement level");
    let travel: f64 = arg("--travel").map_or(1.0, |s| s.parse().expect("a travel scale"));
    let mut mesh = base_mesh();
    // the apex: the base mesh's foremost node (vertices keep their ids under refinement)
    let apex = (0..mesh.n_nodes())
        .max_by(|&a, &b| mesh.nodes[a][2].total_cmp(&mesh.nodes[b][2]))
        .expect("a node");
    for _ in 0..level {
        mesh = refine_uniform(&mesh);
    }
    let mut spec: serde_json::Value =
        serde_json::from_str(include_str!("data/convergence_compression.json")).expect("JSON");
    spec["breast"]["element"] = json!(element);
    spec["budget_minutes"] = json!(600);
    for p in spec["breast"]["plates"].as_array_mut().expect("plates") {
        p["travel_mm"][0] = json!(p["travel_mm"][0].as_f64().expect("travel") * travel);
    }
    let spec: CompressionSpec = serde_json::from_value(spec).expect("study spec");
    let builtins = Builtins::new();
    let mut inputs = Resolver::uploads(&builtins);
    inputs.with_mesh("breast", mesh);
    let t0 = std::time::Instant::now();
    let o = spec
        .problem(&inputs)
        .expect("a valid study spec")
        .run(&Silent, None)
        .expect("the study's solve converges");
    let wall = t0.elapsed().as_secs_f64();
    let r = &o.report;
    let u = o.outcome.solution.displacement[apex];
    println!(
        "{}",
        json!({
            "label": label, "tets": r.total_elements, "equations": r.solve.equations,
            "increments": r.solve.increments, "iterations": r.solve.newton_iterations,
            "wall_s": wall, "rss_mb": peak_rss_mb(),
            "assembly_s": r.solve.timings.assembly_s,
            "factorization_s": r.solve.timings.factorization_s,
            "solve_s": r.solve.timings.solve_s,
            "lesion": r.lesion.displacement_mm, "apex": u,
        })
    );
}

#[derive(Clone)]
struct Row {
    label: String,
    lesion: [f64; 3],
    apex: [f64; 3],
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn minus(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Richardson extrapolation of three solutions on meshes h, h/2, h/4, component by component:
/// the observed order `p = log2(|f0 - f1| / |f1 - f2|)` of the magnitude, then
/// `f_inf = f2 + (f2 - f1) / (2^p - 1)`.
fn richardson3(f: [[f64; 3]; 3]) -> ([f64; 3], f64) {
    let d01 = norm(minus(f[0], f[1]));
    let d12 = norm(minus(f[1], f[2]));
    let p = (d01 / d12).log2();
    let c = 1.0 / (2f64.powf(p) - 1.0);
    (
        std::array::from_fn(|k| f[2][k] + c * (f[2][k] - f[1][k])),
        p,
    )
}

/// Two-mesh extrapolation at an assumed order `p`.
fn richardson2(f: [[f64; 3]; 2], p: f64) -> [f64; 3] {
    let c = 1.0 / (2f64.powf(p) - 1.0);
    std::array::from_fn(|k| f[1][k] + c * (f[1][k] - f[0][k]))
}

fn main() {
    if let Some(label) = arg("--one") {
        run_one(&label);
        return;
    }
    let runs: Vec<String> = arg("--runs").map_or_else(
        || RUNS.iter().map(|s| s.to_string()).collect(),
        |s| s.split(',').map(str::to_string).collect(),
    );
    let exe = std::env::current_exe().expect("own path");
    let pass: Vec<String> = ["--travel", "--base"]
        .iter()
        .filter_map(|a| arg(a).map(|v| [a.to_string(), v]))
        .flatten()
        .collect();
    let mut rows = Vec::new();
    println!(
        "| run | tets | equations | increments | Newton iterations | wall s | assembly s | \
         factorization s | solve s | peak RSS MB | lesion travel mm | apex displacement mm |"
    );
    println!("|{}", "---|".repeat(12));
    for label in &runs {
        let out = Command::new(&exe)
            .args(["--one", label])
            .args(&pass)
            .output()
            .expect("child runs");
        let text = String::from_utf8_lossy(&out.stdout);
        let Some(line) = text.lines().rev().find(|l| l.starts_with('{')) else {
            println!(
                "| {label} | failed: {} |",
                String::from_utf8_lossy(&out.stderr)
                    .lines()
                    .last()
                    .unwrap_or("")
            );
            continue;
        };
        let v: serde_json::Value = serde_json::from_str(line).expect("a child's row");
        let vec3 = |k: &str| -> [f64; 3] { serde_json::from_value(v[k].clone()).expect("vector") };
        let row = Row {
            label: label.clone(),
            lesion: vec3("lesion"),
            apex: vec3("apex"),
        };
        println!(
            "| {label} | {} | {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.0} | {:.3} | {:.3} |",
            v["tets"],
            v["equations"],
            v["increments"],
            v["iterations"],
            v["wall_s"].as_f64().unwrap_or(f64::NAN),
            v["assembly_s"].as_f64().unwrap_or(f64::NAN),
            v["factorization_s"].as_f64().unwrap_or(f64::NAN),
            v["solve_s"].as_f64().unwrap_or(f64::NAN),
            v["rss_mb"].as_f64().unwrap_or(f64::NAN),
            norm(row.lesion),
            norm(row.apex),
        );
        rows.push(row);
    }
    // the converged values, per quantity: each element's extrapolation where it has the meshes
    let find = |l: &str| rows.iter().find(|r| r.label == l).cloned();
    for (name, pick) in [
        (
            "lesion travel",
            (|r: &Row| r.lesion) as fn(&Row) -> [f64; 3],
        ),
        ("apex displacement", |r: &Row| r.apex),
    ] {
        println!("\n{name}: extrapolated");
        let mut refs = Vec::new();
        for e in ["tet4", "mini"] {
            if let (Some(a), Some(b), Some(c)) = (
                find(&format!("{e}-0")),
                find(&format!("{e}-1")),
                find(&format!("{e}-2")),
            ) {
                let (f, p) = richardson3([pick(&a), pick(&b), pick(&c)]);
                println!(
                    "- {e} (h, h/2, h/4): {:.3} mm, observed order {p:.2}",
                    norm(f)
                );
                refs.push((e, f));
            }
        }
        if let (Some(a), Some(b)) = (find("tet10-0"), find("tet10-1")) {
            let f = richardson2([pick(&a), pick(&b)], 2.0);
            println!("- tet10 (h, h/2, order 2 assumed): {:.3} mm", norm(f));
            refs.push(("tet10", f));
        }
        let Some(&(_, best)) = refs.last() else {
            continue;
        };
        println!("\n| run | {name} mm | error vs converged (vector), % |\n|---|---|---|");
        for r in &rows {
            let f = pick(r);
            println!(
                "| {} | {:.3} | {:.2} |",
                r.label,
                norm(f),
                100.0 * norm(minus(f, best)) / norm(best)
            );
        }
    }
}
