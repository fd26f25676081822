//! Locking: nearly incompressible (nu = 0.499) neo-Hookean Cook's membrane in plane strain
//! (a 3D one-layer extrusion with w = 0), tip load 100 N per unit thickness as a dead shear
//! traction of 6.25 on the right edge. Reference: F-bar Q4 tip deflection 6.89 at 30
//! elements per side (shared/reference/benchmarks.json, after de Souza Neto et al. 1996).

#![allow(clippy::needless_range_loop)]

use mammasim::fe::material::{Law, Material, NeoHookean};
use mammasim::fe::mesh::generate::cooks_membrane;
use mammasim::fe::solver::Silent;
use mammasim::fe::{solve_static, Constraint, Formulation, Model, StaticOptions, Traction};

const REFERENCE_TIP_UY: f64 = 6.89;

fn tip_deflection(n: usize, formulation: Formulation) -> f64 {
    let thickness = 1.0;
    let mesh = cooks_membrane(n, thickness);
    // E = 240.565, nu = 0.499 -> mu = 80.1938, K = E / (3 (1 - 2 nu))
    let (e, nu) = (240.565, 0.499);
    let mu = e / (2.0 * (1.0 + nu));
    let mat = Material::new(
        Law::NeoHookean(NeoHookean { c10: 0.5 * mu }),
        e / (3.0 * (1.0 - 2.0 * nu)),
        0.0,
    );
    let mut model = Model::new(mesh.clone(), vec![mat], formulation);
    model.constraints.push(Constraint::fixed(
        "clamped",
        mesh.node_sets["clamped"].clone(),
    ));
    let mut plane = Constraint::fixed("all", mesh.node_sets["all"].clone());
    plane.components = [false, false, true];
    model.constraints.push(plane);
    model.tractions.push(Traction {
        name: "loaded".into(),
        facets: mesh.facet_sets["loaded"].clone(),
        traction_kpa: [0.0, 100.0 / 16.0, 0.0],
        curve: Default::default(),
    });
    let sol = solve_static(
        &model,
        &StaticOptions {
            steps: 5,
            ..Default::default()
        },
        &Silent,
    )
    .expect("Cook's membrane converges");
    let tip = &mesh.node_sets["tip"];
    tip.iter().map(|&n| sol.displacement[n][1]).sum::<f64>() / tip.len() as f64
}

#[test]
fn mixed_element_converges_and_tet4_locks() {
    crate::one_solver_thread();
    let sizes = [4, 8, 16, 32, 64];
    let mixed: Vec<f64> = sizes
        .iter()
        .map(|&n| tip_deflection(n, Formulation::Mini))
        .collect();
    let plain: Vec<f64> = [8, 32]
        .iter()
        .map(|&n| tip_deflection(n, Formulation::Tet4))
        .collect();
    println!("mixed {mixed:?}\nplain tet4 {plain:?}");
    // Monotone convergence with shrinking increments (the mesh halves each time).
    for w in mixed.windows(2) {
        assert!(
            w[1] > w[0],
            "mixed tip deflection increases under refinement: {mixed:?}"
        );
    }
    let d: Vec<f64> = mixed.windows(2).map(|w| w[1] - w[0]).collect();
    for w in d.windows(2) {
        assert!(w[1] < 0.6 * w[0], "increments shrink: {d:?}");
    }
    // The finest mesh is within 1.5% of the reference, and the Richardson extrapolation of the
    // two finest (observed order from the last three) within 1%.
    let n = mixed.len();
    let last = mixed[n - 1];
    assert!(
        (last - REFERENCE_TIP_UY).abs() / REFERENCE_TIP_UY < 0.015,
        "{last}"
    );
    let ratio = d[d.len() - 2] / d[d.len() - 1];
    let extrapolated = last + d[d.len() - 1] / (ratio - 1.0);
    println!(
        "observed order {:.2}, extrapolated {extrapolated:.3}",
        ratio.log2()
    );
    assert!((extrapolated - REFERENCE_TIP_UY).abs() / REFERENCE_TIP_UY < 0.01);
    // Plain tet4 locks: far too stiff even on the 32 x 32 mesh.
    assert!(plain[0] < 0.5 * REFERENCE_TIP_UY, "tet4 8x8 {}", plain[0]);
    assert!(plain[1] < 0.6 * REFERENCE_TIP_UY, "tet4 32x32 {}", plain[1]);
    assert!(
        plain[1] < mixed[1],
        "tet4 32x32 is stiffer than the mixed 8x8"
    );
}

#[test]
fn quadratic_element_converges_fast() {
    crate::one_solver_thread();
    let q: Vec<f64> = [4, 8, 16]
        .iter()
        .map(|&n| tip_deflection(n, Formulation::Tet10))
        .collect();
    println!("tet10 {q:?}");
    for w in q.windows(2) {
        assert!(w[1] > w[0]);
    }
    // 8 x 8 quadratic is already within 2%, 16 x 16 within 0.5% of the reference
    assert!(
        (q[1] - REFERENCE_TIP_UY).abs() / REFERENCE_TIP_UY < 0.02,
        "{q:?}"
    );
    assert!(
        (q[2] - REFERENCE_TIP_UY).abs() / REFERENCE_TIP_UY < 0.005,
        "{q:?}"
    );
}
