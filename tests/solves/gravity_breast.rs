//! Gravity on a breast-shaped body (the breast-on-slab phantom: a hemi-ellipsoid, semi-axes
//! 60 x 55 x 60 mm, on a chest-wall slab; breast C10 = 0.54 kPa, nu = 0.495; standing,
//! gravity along -y).

#![allow(clippy::needless_range_loop)]

use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim::fe::mesh::generate::{breast_on_slab, BreastOnSlab};
use mammasim::fe::mesh::refine::refine_uniform;
use mammasim::fe::mesh::Mesh;
use mammasim::fe::solver::Silent;
use mammasim::fe::{solve_static, Constraint, Formulation, Model, StaticOptions, StaticSolution};

fn model(p: &BreastOnSlab, formulation: Formulation) -> Model {
    model_on(breast_on_slab(p), formulation)
}

fn model_on(mesh: Mesh, formulation: Formulation) -> Model {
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
    let mut m = Model::new(mesh, vec![breast, chest], formulation);
    m.gravity_m_s2 = [0.0, -9.81, 0.0];
    m.constraints
        .push(Constraint::fixed("posterior", posterior));
    m
}

fn nipple_distance(m: &Model, s: &StaticSolution) -> f64 {
    let u = s.displacement[m.mesh.node_sets["nipple"][0]];
    (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt()
}

/// The phantom with `n` cells across the footprint (n = 10: 4 200 tets).
fn smooth_breast(n: usize) -> BreastOnSlab {
    BreastOnSlab {
        n,
        n_slab: n / 5,
        n_breast: n / 2,
        ..Default::default()
    }
}

#[test]
fn newton_converges_quadratically_near_the_solution() {
    crate::one_solver_thread();
    let m = model(&smooth_breast(10), Formulation::Mini);
    let opts = StaticOptions {
        steps: 2,
        residual_tol: 1e-13,
        energy_tol: 1e-26,
        // the raw Newton iteration is studied here, to the round-off floor
        displacement_tol: 0.0,
        ..Default::default()
    };
    let s = solve_static(&m, &opts, &Silent).unwrap();
    let last_step = s.log.last().unwrap().step;
    let r: Vec<f64> = s
        .log
        .iter()
        .filter(|l| l.step == last_step)
        .map(|l| l.residual)
        .collect();
    println!("residuals of the last increment: {r:?}");
    // In the asymptotic range each residual is bounded by a constant times the square of the
    // previous one, and the observed order log r_{k+1} / log r_k approaches 2 (pairs that
    // reach the round-off floor, about 1e-13 here, are left out).
    let mut quadratic_pairs = 0;
    for w in r.windows(2) {
        if w[0] < 1e-1 && w[1] > 1e-13 {
            assert!(w[1] <= 10.0 * w[0] * w[0], "not quadratic: {w:?}");
            let order = w[1].ln() / w[0].ln();
            assert!(order > 1.7, "order {order} for {w:?}");
            quadratic_pairs += 1;
        }
    }
    assert!(
        quadratic_pairs >= 1,
        "no iterations in the asymptotic range: {r:?}"
    );
}

/// The displacement stop ends each increment one iteration sooner than the residual test
/// alone (tolerance 1e-8), and leaves every node within its tolerance (1e-4 of the mean edge
/// length) of the answer converged to round-off.
#[test]
fn the_displacement_stop_saves_iterations_and_keeps_every_node_within_its_tolerance() {
    crate::one_solver_thread();
    let m = model(&smooth_breast(10), Formulation::Mini);
    let solve = |residual_tol: f64, displacement_tol: f64| {
        let opts = StaticOptions {
            steps: 2,
            residual_tol,
            displacement_tol,
            ..Default::default()
        };
        solve_static(&m, &opts, &Silent).unwrap()
    };
    let exact = solve(1e-13, 0.0);
    let residual_only = solve(1e-8, 0.0);
    let stopped = solve(1e-8, StaticOptions::default().displacement_tol);
    let tol_mm = StaticOptions::default().displacement_tol * m.mesh.mean_edge_length();
    let off = stopped
        .displacement
        .iter()
        .zip(&exact.displacement)
        .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    println!(
        "Newton iterations: residual test {}, with the displacement stop {}; largest nodal \
         distance to the exact answer {off:.2e} mm (tolerance {tol_mm:.2e} mm)",
        residual_only.newton_iterations, stopped.newton_iterations
    );
    assert!(
        stopped.newton_iterations < residual_only.newton_iterations,
        "{} vs {}",
        stopped.newton_iterations,
        residual_only.newton_iterations
    );
    assert!(off <= tol_mm, "{off} mm off, tolerance {tol_mm} mm");
}

/// The converged reference is the same problem (the same faceted geometry) on the mesh
/// refined once uniformly (8x the tets, h/2), and, independently, the quadratic Taylor–Hood
/// element on the coarse mesh; the two references agree with each other too.
#[test]
fn default_element_is_within_three_percent_of_converged_references() {
    crate::one_solver_thread();
    let mesh = breast_on_slab(&smooth_breast(10));
    let opts = StaticOptions {
        steps: 2,
        ..Default::default()
    };
    let solve = |m: &Model| nipple_distance(m, &solve_static(m, &opts, &Silent).unwrap());
    let coarse = model_on(mesh.clone(), Formulation::Mini);
    let fine = model_on(refine_uniform(&mesh), Formulation::Mini);
    let quadratic = model_on(mesh.clone(), Formulation::Tet10);
    let plain = model_on(mesh, Formulation::Tet4);
    let (dc, df, dq, dp) = (
        solve(&coarse),
        solve(&fine),
        solve(&quadratic),
        solve(&plain),
    );
    let pct = |a: f64, b: f64| 100.0 * (a - b) / b;
    println!(
        "nipple displacement: mini {} tets {dc:.4} mm; mini refined {} tets {df:.4} mm ({:+.2}%); \
         tet10 {dq:.4} mm ({:+.2}%); plain tet4 {dp:.4} mm ({:+.2}% vs tet10)",
        coarse.mesh.n_tets(),
        fine.mesh.n_tets(),
        pct(dc, df),
        pct(dc, dq),
        pct(dp, dq)
    );
    assert!(pct(dc, df).abs() < 3.0);
    assert!(pct(dc, dq).abs() < 3.0);
    assert!(pct(df, dq).abs() < 1.0, "the two references agree");
}

#[test]
fn results_are_identical_for_one_and_two_threads() {
    crate::one_solver_thread();
    let m = model(&smooth_breast(6), Formulation::Mini);
    let opts = StaticOptions {
        steps: 2,
        ..Default::default()
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| solve_static(&m, &opts, &Silent).unwrap())
    };
    let (a, b) = (run(1), run(2));
    let scale = a
        .displacement
        .iter()
        .flatten()
        .fold(0.0f64, |s, v| s.max(v.abs()));
    let diff = a
        .displacement
        .iter()
        .flatten()
        .zip(b.displacement.iter().flatten())
        .fold(0.0f64, |s, (x, y)| s.max((x - y).abs()));
    assert!(diff <= 1e-10 * scale, "max difference {diff:e} of {scale}");
    assert_eq!(a.newton_iterations, b.newton_iterations);
}
