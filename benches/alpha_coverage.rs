//! Coverage of the calibration's confidence interval, the long way: `N` complete twin
//! calibrations of the coarse phantom (alpha* = 7.25, 0.5 mm marker noise), each with its own
//! noise draw, its own simulations (synthetic trace, fixed-step refinement, re-driven
//! simulations) and its own interval, through the `calibrate` job itself. Prints each draw and
//! how many of the 95% intervals contain alpha*, per objective.
//!
//! `cargo bench --bench alpha_coverage -- --draws 20` (about 2 minutes per draw on 2 cores).

use mammasim::fe::solver::Silent;
use mammasim::jobs::builtin::Builtins;
use mammasim::jobs::{JobSpec, Resolver};
use serde_json::{json, Value};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let draws: u64 = args
        .iter()
        .position(|a| a == "--draws")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(20);
    let truth = 7.25;
    let mut covered = [0usize; 2];
    let mut widths = [0.0f64; 2];
    let builtins = Builtins::new();
    let mut done = 0usize;
    for d in 0..draws {
        let spec = json!({"kind": "calibrate",
            "subject": {"mesh": "phantom_coarse", "materials": {
                "breast": {"model": "mooney_rivlin", "c10_kpa": 0.3, "c01_kpa": 0.31,
                           "c11_kpa": 2.25, "c20_kpa": 4.72, "c02_kpa": 3.8, "nu": 0.495},
                "chestwall": {"model": "mooney_rivlin", "c10_kpa": 5.0, "c01_kpa": 5.0,
                              "nu": 0.495}}},
            "trace": {"synthetic": {"alpha": truth, "noise_mm": 0.5, "seed": 5000 + d,
                                    "profile": {"theta_start_deg": 1.5}}},
            "settings": {"refinement_interval": [6.25, 8.25], "refinement_step": 0.25,
                         "dynamics": {"dt_s": 0.04, "drive_knot_s": 0.25},
                         "uncertainty": {"seed": 11 + d}}});
        let mut spec = spec;
        spec["kind"] = serde_json::json!("calibrate");
        let spec: JobSpec = match serde_json::from_value(spec) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("spec: {e}");
                return;
            }
        };
        let t = std::time::Instant::now();
        let run = spec
            .compile(&Resolver::uploads(&builtins))
            .map_err(|e| e.to_string())
            .and_then(|plan| plan.run(&Silent).map_err(|e| e.to_string()))
            .and_then(|out| out.result_json().map_err(|e| e.to_string()));
        let result: Value = match run.map(|r| serde_json::from_str(&r)) {
            Ok(Ok(r)) => r,
            Ok(Err(e)) => {
                eprintln!("draw {d}: {e}");
                continue;
            }
            Err(e) => {
                eprintln!("draw {d}: {e}");
                continue;
            }
        };
        done += 1;
        let us: &Vec<Value> = match result["uncertainty_by_objective"].as_array() {
            Some(u) => u,
            None => continue,
        };
        let mut line = format!("draw {d:2} ({:.0} s):", t.elapsed().as_secs_f64());
        for (i, name) in ["nipple_distance", "trajectories"].iter().enumerate() {
            if let Some(u) = us.iter().find(|u| u["objective"] == *name) {
                let lo = u["interval"][0].as_f64().unwrap_or(f64::NAN);
                let hi = u["interval"][1].as_f64().unwrap_or(f64::NAN);
                let hat = u["alpha_hat"].as_f64().unwrap_or(f64::NAN);
                if lo <= truth && truth <= hi {
                    covered[i] += 1;
                }
                widths[i] += hi - lo;
                line.push_str(&format!("  {name} {hat:.3} [{lo:.3}, {hi:.3}]"));
            }
        }
        println!("{line}");
    }
    let n = done.max(1) as f64;
    println!(
        "\n| objective | draws | intervals containing alpha* = {truth} | mean width |\n|---|---|---|---|"
    );
    for (i, name) in ["nipple_distance", "trajectories"].iter().enumerate() {
        println!(
            "| {name} | {done} | {} | {:.3} |",
            covered[i],
            widths[i] / n
        );
    }
}
