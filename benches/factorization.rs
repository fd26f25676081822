//! Benchmark (issue 20, item 3): one factorization of the tangent at the reference state for
//! tet4 and for MINI on the same mesh, to see why the mixed system costs more than its size
//! says. Per case: equations, the matrix's nonzeros, the factor's nonzeros with AMD and with
//! the geometric nested dissection (the smaller is used), whether faer factors it supernodally,
//! its supernodes, and the numeric factorization's time.
//!
//! Meshes: the NiftySim breast (95,865 tets; shared/data/niftysim-breast-compression) and the
//! torso phantom at 8.5 mm (124k tets, a thin shell over the chest), and at the peer
//! comparison's 20 and 10 mm. The factorization is timed on 1 thread, and on 2 with faer's
//! own factorization and with the subtree-parallel one (five rounds in turn, medians). `cargo bench --bench
//! factorization`; `-- --sizes niftysim` runs one.

use mammasim::fe::linear::{Factorization, Precision, SparseSolver};
use mammasim::fe::system::System;
use mammasim::fe::{Formulation, Model};
use mammasim::jobs::builtin::Builtins;
use mammasim::jobs::compression_spec::CompressionSpec;
use mammasim::jobs::static_spec::StaticSpec;
use mammasim::jobs::{Inputs, Resolver};
use std::time::Instant;
mod common;
use common::peak_rss_mb;

const CASES: [&str; 6] = [
    "niftysim-tet4",
    "niftysim-mini",
    "torso-tet4",
    "torso-mini",
    "torso20-tet4",
    "torso10-tet4",
];

/// The case's model: the NiftySim example's breast, or the torso phantom's static posture.
fn model(case: &str) -> Model {
    let builtins = Builtins::new();
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/examples");
    let resolver = Resolver::files(&builtins, root);
    let element = if case.ends_with("tet4") {
        "tet4"
    } else {
        "mini"
    };
    let mut breast: StaticSpec = if case.starts_with("niftysim") {
        let text = std::fs::read_to_string(format!("{root}/niftysim_compression.json"))
            .expect("the NiftySim example");
        let mut v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
        v.as_object_mut().map(|o| o.remove("kind"));
        let spec: CompressionSpec = serde_json::from_value(v).expect("a compression spec");
        spec.breast
    } else {
        // torso20/torso10: the peer comparison's gravity meshes (benches/peer)
        let edge_mm = if case.starts_with("torso20") {
            20.0
        } else if case.starts_with("torso10") {
            10.0
        } else {
            8.5
        };
        let m = |c10: f64| serde_json::json!({"model": "neo_hookean", "c10_kpa": c10, "nu": 0.495, "density_kg_m3": 1000});
        serde_json::from_value(serde_json::json!({
            "mesh": {"phantom": {"edge_mm": edge_mm}},
            "materials": {"breast": m(0.54), "chestwall": m(5.0)},
            "gravity_m_s2": [0, -9.81, 0], "fixed": ["posterior"]
        }))
        .expect("a static spec")
    };
    breast.element = serde_json::from_value(serde_json::json!(element)).expect("element");
    let mesh = resolver
        .mesh(&breast.mesh, "/breast/mesh")
        .expect("the mesh");
    let (model, _) = breast.to_model(mesh).expect("a model");
    assert_eq!(
        model.formulation,
        if element == "tet4" {
            Formulation::Tet4
        } else {
            Formulation::Mini
        }
    );
    model
}

fn run_one(case: &str) {
    let model = model(case);
    let mut sys = System::new(&model).expect("a system");
    let x = vec![0.0; sys.dofs.n_dofs];
    let mut state = sys.initial_state();
    let mut residual = vec![0.0; sys.dofs.n_dofs];
    let mut values = vec![0.0; sys.assembler.pattern.nnz()];
    sys.evaluate(&x, &mut state, 1.0, &mut residual, Some(&mut values))
        .expect("the tangent");
    let kind = if model.formulation == Formulation::Tet4 {
        Factorization::Cholesky
    } else {
        Factorization::Ldlt
    };
    // 1 thread, 2 threads with faer's own factorization, 2 threads with the subtree-parallel
    // one: 5 rounds taking the three in turn (the machine is noisy), medians
    let configs = [(1usize, false), (2, false), (2, true)];
    let mut samples: Vec<Vec<f64>> = vec![Vec::new(); configs.len()];
    for _ in 0..5 {
        for (k, &(threads, subtree)) in configs.iter().enumerate() {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a pool");
            let mut solver = SparseSolver::new(kind)
                .with_positions(sys.equation_positions())
                .with_subtree_parallelism(subtree);
            // the symbolic analysis once, outside the timing
            pool.install(|| solver.factorize(&sys.assembler.pattern, &values))
                .expect("factorizes");
            let t0 = Instant::now();
            pool.install(|| solver.factorize(&sys.assembler.pattern, &values))
                .expect("factorizes");
            samples[k].push(t0.elapsed().as_secs_f64());
        }
    }
    let times: Vec<f64> = samples
        .iter_mut()
        .map(|t| {
            t.sort_by(f64::total_cmp);
            t[t.len() / 2]
        })
        .collect();
    let mut solver = SparseSolver::new(kind).with_positions(sys.equation_positions());
    solver
        .factorize(&sys.assembler.pattern, &values)
        .expect("factorizes");
    // one triangular solve (forward and back) with the factor, median of 5, per precision:
    // what a GMRES iteration of the lagged tangent pays (on one thread, as the solver runs it)
    // (the factor above is the double-precision one)
    let mut solve_times = Vec::new();
    for precision in [Precision::Double, Precision::Single] {
        if precision != solver.precision() {
            solver.set_precision(precision);
            solver
                .factorize(&sys.assembler.pattern, &values)
                .expect("factorizes");
        }
        let mut t: Vec<f64> = (0..5)
            .map(|_| {
                let mut rhs = residual.clone();
                let t0 = Instant::now();
                solver.apply_inverse(&mut rhs);
                t0.elapsed().as_secs_f64()
            })
            .collect();
        t.sort_by(f64::total_cmp);
        solve_times.push(t[2]);
    }
    let shape = solver.symbolic_shape().expect("a symmetric factorization");
    let ordering = solver.ordering.clone().expect("an ordering report");
    println!(
        "| {case} | {} | {} | {} | {:.1}M | {} | {:.1}M | {} | {} | {} (widest {}) | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.0} |",
        model.mesh.n_tets(),
        sys.dofs.n_eq,
        sys.assembler.pattern.nnz(),
        ordering.amd_factor_nnz as f64 / 1e6,
        ordering
            .nested_dissection_factor_nnz
            .map_or("-".into(), |n| format!("{:.1}M", n as f64 / 1e6)),
        shape.factor_nnz as f64 / 1e6,
        ordering.chosen,
        if shape.supernodal {
            "supernodal"
        } else {
            "simplicial"
        },
        shape.supernodes,
        shape.widest_supernode,
        times[0],
        times[1],
        times[2],
        solve_times[0],
        solve_times[1],
        peak_rss_mb(),
    );
}

fn main() {
    common::run_sizes(
        &CASES,
        "| case | tets | equations | matrix nnz | factor nnz, AMD | factor nnz, ND | factor nnz used | ordering | faer | supernodes | 1 thread s | 2 threads s, faer | 2 threads s, subtrees | solve s (f64) | solve s (f32) | peak RSS MB |",
        run_one,
    );
}
