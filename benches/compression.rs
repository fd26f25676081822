//! Benchmark: the `compression` job of seed 002 (embedded 10 mm lesion, 46 + 15 mm of plate
//! travel, MINI, 20 load steps) on the lesion phantom's host at three sizes; the middle one
//! is the paper's size (10,584 + 1,296 = 11,880 tets; seed 002: 12,477). Each size runs in its
//! own process so that its peak resident memory (VmHWM) is its own.
//!
//! `cargo bench --bench compression` prints a markdown table; `-- --sizes 12k` runs one size.

use mammasim::fe::mesh::generate::{lesion_host_phantom, lesion_mesh, BreastOnSlab, LesionPhantom};
use mammasim::fe::solver::Silent;
use mammasim::jobs::builtin::Builtins;
use mammasim::jobs::compression_spec::CompressionSpec;
use mammasim::jobs::Resolver;
use serde_json::json;
mod common;
use common::peak_rss_mb;

/// (label, cells across, breast layers)
const SIZES: [(&str, usize, usize); 3] = [("5k", 10, 5), ("12k", 14, 7), ("30k", 20, 10)];

fn run_one(label: &str) {
    let Some(&(_, n, nb)) = SIZES.iter().find(|s| s.0 == label) else {
        eprintln!("unknown size {label}");
        std::process::exit(2);
    };
    let p = LesionPhantom {
        breast: BreastOnSlab {
            n,
            n_breast: nb,
            ..Default::default()
        },
        ..Default::default()
    };
    let m = |c10: f64| json!({"model": "neo_hookean", "c10_kpa": c10, "nu": 0.495});
    let spec: CompressionSpec = serde_json::from_value(json!({
        "breast": {"mesh": {"id": "host"},
            "materials": {"breast": m(1.1), "chestwall": m(5.0)}, "fixed": ["posterior"],
            "plates": [
                {"name": "compression", "nodes": "breast_surface_nodes", "point_mm": [60, 0, 0],
                 "normal": [-1, 0, 0], "travel_mm": [-46, 0, 0]},
                {"name": "immobilization", "nodes": "breast_surface_nodes",
                 "point_mm": [-60, 0, 0], "normal": [1, 0, 0], "travel_mm": [15, 0, 0]}],
            "steps": 20, "solver": {"residual_tol": 1e-6}},
        "lesion": {"model": "embedded", "mesh": {"id": "lesion"}, "material": m(4.2)},
        "budget_minutes": 60
    }))
    .expect("bench spec");
    let builtins = Builtins::new();
    let mut inputs = Resolver::uploads(&builtins);
    inputs
        .with_mesh("host", lesion_host_phantom(&p))
        .with_mesh("lesion", lesion_mesh(&p, 6));
    let t0 = std::time::Instant::now();
    let o = spec
        .problem(&inputs)
        .expect("a valid benchmark spec")
        .run(&Silent, None)
        .expect("benchmark solve converges");
    let wall = t0.elapsed().as_secs_f64();
    let r = &o.report;
    let t = &r.solve.timings;
    println!(
        "| {label} | {} | {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.0} | {:.2} | {:.2} | {:.1} |",
        r.total_elements,
        r.solve.equations,
        r.solve.increments,
        r.solve.newton_iterations,
        wall,
        t.assembly_s,
        t.factorization_s,
        t.solve_s,
        peak_rss_mb(),
        r.lesion.displacement_magnitude_mm,
        r.solve.min_jacobian,
        60.0 * r.estimate.minutes,
    );
}

fn main() {
    let labels: Vec<&str> = SIZES.iter().map(|s| s.0).collect();
    common::run_sizes(
        &labels,
        "| size | tets (host + lesion) | equations | increments | Newton iterations | wall s | assembly s | factorization s | solve s | peak RSS MB | lesion travel mm | smallest J | estimate s |",
        run_one,
    );
}
