//! Benchmark: the gravity solve of the breast-on-slab phantom (default mixed element,
//! standing posture) at about 5k, 20k and 80k tets. Each size runs in its own process so
//! that its peak resident memory (VmHWM) is its own.
//!
//! `cargo bench --bench gravity` prints a markdown table; `-- --sizes 5k` runs one size.

#![allow(clippy::needless_range_loop)]

use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim::fe::mesh::generate::{breast_on_slab, BreastOnSlab};
use mammasim::fe::solver::Silent;
use mammasim::fe::{solve_static, Constraint, Formulation, Model, StaticOptions};
mod common;
use common::peak_rss_mb;

/// (label, cells across, slab layers, breast layers)
const SIZES: [(&str, usize, usize, usize); 3] =
    [("5k", 10, 2, 6), ("20k", 16, 3, 10), ("80k", 26, 5, 15)];

fn run_one(label: &str) {
    let Some(&(_, n, ns, nb)) = SIZES.iter().find(|s| s.0 == label) else {
        eprintln!("unknown size {label}");
        std::process::exit(2);
    };
    let mesh = breast_on_slab(&BreastOnSlab {
        n,
        n_slab: ns,
        n_breast: nb,
        ..Default::default()
    });
    let breast = Material::new(
        Law::NeoHookean(NeoHookean { c10: 0.54 }),
        bulk_modulus_from_nu(1.08, 0.495),
        1000.0,
    );
    let chest = Material::new(
        Law::NeoHookean(NeoHookean { c10: 5.0 }),
        bulk_modulus_from_nu(10.0, 0.495),
        1000.0,
    );
    let posterior = mesh.node_sets["posterior"].clone();
    let nipple = mesh.node_sets["nipple"][0];
    let mut model = Model::new(mesh, vec![breast, chest], Formulation::Mini);
    model.gravity_m_s2 = [0.0, -9.81, 0.0];
    model
        .constraints
        .push(Constraint::fixed("posterior", posterior));
    let steps: usize = std::env::var("BENCH_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2);
    let opts = StaticOptions {
        steps,
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let s = solve_static(&model, &opts, &Silent).expect("benchmark solve converges");
    let wall = t0.elapsed().as_secs_f64();
    let u = s.displacement[nipple];
    let t = &s.timings;
    let ord = s
        .ordering
        .as_ref()
        .map(|o| {
            format!(
                "{} ({:.1}M vs AMD {:.1}M)",
                o.chosen,
                o.nested_dissection_factor_nnz.unwrap_or(o.amd_factor_nnz) as f64 / 1e6,
                o.amd_factor_nnz as f64 / 1e6
            )
        })
        .unwrap_or_default();
    println!(
        "| {label} | {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.0} | {:.3} | {ord} |",
        model.mesh.n_tets(),
        s.equations,
        s.increments,
        s.newton_iterations,
        wall,
        t.assembly_s,
        t.factorization_s,
        t.solve_s,
        peak_rss_mb(),
        (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt(),
    );
}

fn main() {
    let labels: Vec<&str> = SIZES.iter().map(|s| s.0).collect();
    common::run_sizes(
        &labels,
        "| size | tets | equations | increments | Newton iterations | wall s | assembly s | factorization s | solve s | peak RSS MB | nipple mm | ordering (factor nnz) |",
        run_one,
    );
}
