//! Benchmark: the `implant` job (seed 003's pockets: sub-glandular under both breasts of the
//! torso phantom, 150 mL each, supine, MINI, 10 load steps; then the solid implants set in and
//! settled, the default fill) at three sizes: the coarse phantom
//! (rim 6), the regular 20 mm phantom, and the regular phantom at 8.5 mm, about seed 003's
//! 25,088 nodes. Each size runs in its own process so that its peak resident memory (VmHWM)
//! is its own.
//!
//! `cargo bench --bench implant` prints a markdown table; `-- --sizes 10k` runs one size.

use mammasim::fe::solver::Silent;
use mammasim::jobs::builtin::Builtins;
use mammasim::jobs::{JobSpec, Report, Resolver};
use serde_json::json;
mod common;
use common::peak_rss_mb;

const SIZES: [&str; 3] = ["10k", "29k", "seed003"];

fn run_one(label: &str) {
    let phantom = match label {
        "10k" => json!({"rim_cells": 6}),
        "29k" => json!({}),
        "seed003" => json!({"edge_mm": 8.5}),
        other => {
            eprintln!("unknown size {other}");
            std::process::exit(2);
        }
    };
    let m = |c10: f64| json!({"model": "neo_hookean", "c10_kpa": c10, "nu": 0.495, "density_kg_m3": 1000});
    let pocket =
        |side: &str| json!({"name": side, "footprint": {"breast": side}, "volume_ml": 150});
    let spec = json!({
        "kind": "implant",
        "subject": {"mesh": {"phantom": phantom},
            "materials": {"breast": m(0.54), "chestwall": m(5.0)},
            "gravity_m_s2": [0, 0, -9.81], "fixed": ["posterior"],
            "landmarks": ["nipple_left"], "steps": 10},
        "implants": [pocket("left"), pocket("right")],
        // the bench measures; the clinical budget's estimate is checked by the tests
        "budget_minutes": 120
    });
    let job = JobSpec::from_json(spec.to_string().as_bytes()).expect("bench spec");
    let builtins = Builtins::new();
    let plan = job
        .compile(&Resolver::uploads(&builtins))
        .expect("a valid benchmark spec");
    let facts = plan.facts().clone();
    let t0 = std::time::Instant::now();
    let out = plan.run(&Silent).expect("benchmark solve converges");
    let wall = t0.elapsed().as_secs_f64();
    let Report::Implant(r) = out.report else {
        panic!("an implant report");
    };
    let inflation = r.inflation.as_ref().expect("the solid fill's inflation");
    let (a, b) = (&inflation.timings, &r.solve.timings);
    let left = &r.pockets[0];
    let implant = &r.implants[0];
    println!(
        "| {label} | {} | {} | {} | {} + {} | {} + {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.0} | {:.3} | {:.1e} | {} | {:.1} |",
        facts.tets,
        facts.nodes,
        facts.equations,
        inflation.increments,
        r.solve.increments,
        inflation.newton_iterations,
        r.solve.newton_iterations,
        wall,
        a.assembly_s + b.assembly_s,
        a.factorization_s + b.factorization_s,
        a.solve_s + b.solve_s,
        peak_rss_mb(),
        left.pressure_kpa,
        left.volume_error.abs(),
        implant.tets,
        implant.volume_ml,
    );
}

fn main() {
    common::run_sizes(
        &SIZES,
        "| size | tets | nodes | equations | increments (inflate + settle) | Newton iterations (inflate + settle) | wall s | assembly s | factorization s | solve s | peak RSS MB | left pocket kPa | volume error | left implant tets | settled mL |",
        run_one,
    );
}
