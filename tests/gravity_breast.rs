//! Gravity on a breast-shaped body (the breast-on-slab phantom: an elliptic dome on a chest
//! wall slab, breast C10 = 0.54 kPa, nu = 0.495; standing, gravity along -y).

#![allow(clippy::needless_range_loop)]

use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim::fe::mesh::generate::{breast_on_slab, BreastOnSlab};
use mammasim::fe::solver::Silent;
use mammasim::fe::{solve_static, Constraint, Formulation, Model, StaticOptions, StaticSolution};

fn model(p: &BreastOnSlab, formulation: Formulation) -> Model {
    let mesh = breast_on_slab(p);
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

/// A smooth dome (profile exponent 3/2, 35 mm projection) on the slab.
fn smooth_breast(n: usize) -> BreastOnSlab {
    BreastOnSlab {
        h: 35.0,
        alpha: 1.5,
        n,
        n_slab: n / 5,
        n_breast: n / 2,
        ..Default::default()
    }
}

#[test]
fn newton_converges_quadratically_near_the_solution() {
    let m = model(&smooth_breast(10), Formulation::Mini);
    let opts = StaticOptions {
        steps: 2,
        residual_tol: 1e-13,
        energy_tol: 1e-26,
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

#[test]
fn default_element_is_within_three_percent_of_the_twice_finer_mesh() {
    let coarse = model(&smooth_breast(10), Formulation::Mini);
    let fine = model(&smooth_breast(20), Formulation::Mini);
    let opts = StaticOptions {
        steps: 2,
        ..Default::default()
    };
    let dc = nipple_distance(&coarse, &solve_static(&coarse, &opts, &Silent).unwrap());
    let df = nipple_distance(&fine, &solve_static(&fine, &opts, &Silent).unwrap());
    let rel = (dc - df).abs() / df;
    println!(
        "nipple displacement: {} tets {dc:.4} mm, {} tets {df:.4} mm ({:.2}%)",
        coarse.mesh.n_tets(),
        fine.mesh.n_tets(),
        100.0 * rel
    );
    assert!(rel < 0.03);
}

#[test]
fn results_are_identical_for_one_and_two_threads() {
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
