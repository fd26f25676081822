//! The assembled tangent of every formulation is the derivative of the assembled residual,
//! including constraints, gravity, dead traction and follower pressure (directional central
//! differences on a deformed state).

#![allow(clippy::needless_range_loop)]

use mammasim::fe::cavity::Cavity;
use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, MooneyRivlin};
use mammasim::fe::mesh::generate::{box_mesh, facets_where, nodes_where};
use mammasim::fe::system::System;
use mammasim::fe::{Constraint, Formulation, Model, Pressure, Traction};

/// The assembled tangent at `x0` (pseudo-time 0.8) against central differences of the
/// residual along a fixed direction over the free equations: the largest error relative to
/// the largest entry of `K d`, and each equation's (difference, `K d`).
fn directional_check(sys: &mut System, x0: &[f64]) -> (f64, Vec<(f64, f64)>) {
    let mut state = sys.initial_state();
    let n = sys.dofs.n_dofs;
    let mut r = vec![0.0; n];
    let mut k = vec![0.0; sys.assembler.pattern.nnz()];
    sys.evaluate(x0, &mut state, 0.8, &mut r, Some(&mut k))
        .unwrap();
    let dir: Vec<f64> = (0..sys.dofs.n_eq)
        .map(|i| ((i as f64) * 1.3).cos())
        .collect();
    let mut kv = vec![0.0; sys.dofs.n_eq];
    sys.assembler.pattern.matvec(&k, &dir, &mut kv);
    let h = 1e-6;
    let shifted = |s: f64| -> Vec<f64> {
        (0..n)
            .map(|d| match sys.dofs.eq[d] {
                u32::MAX => x0[d],
                q => x0[d] + s * dir[q as usize],
            })
            .collect()
    };
    let (xp, xm) = (shifted(h), shifted(-h));
    let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
    sys.evaluate(&xp, &mut state, 0.8, &mut rp, None).unwrap();
    sys.evaluate(&xm, &mut state, 0.8, &mut rm, None).unwrap();
    let scale = kv.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let mut rows = vec![(0.0, 0.0); sys.dofs.n_eq];
    let mut worst = 0.0f64;
    for d in 0..n {
        let q = sys.dofs.eq[d];
        if q != u32::MAX {
            let fd = (rp[d] - rm[d]) / (2.0 * h);
            rows[q as usize] = (fd, kv[q as usize]);
            worst = worst.max((fd - kv[q as usize]).abs() / scale);
        }
    }
    (worst, rows)
}

#[test]
fn assembled_tangent_matches_directional_finite_differences() {
    crate::one_solver_thread();
    for form in [Formulation::Tet4, Formulation::Mini, Formulation::Tet10] {
        let mesh = box_mesh(20.0, 10.0, 10.0, [4, 2, 2]);
        let law = Law::MooneyRivlin(MooneyRivlin {
            c10: 0.3,
            c01: 0.31,
            c11: 2.25,
            c20: 4.72,
            c02: 3.8,
        });
        let mat = Material::new(law, bulk_modulus_from_nu(1.22, 0.49), 1000.0);
        let mut model = Model::new(mesh.clone(), vec![mat], form);
        model.gravity_m_s2 = [0.0, -9.81, 3.0];
        model
            .constraints
            .push(Constraint::fixed("x0", nodes_where(&mesh, |p| p[0] < 1e-9)));
        model.pressures.push(Pressure {
            name: "top".into(),
            facets: facets_where(&mesh, |p| (p[1] - 10.0).abs() < 1e-9),
            pressure_kpa: 0.4,
            curve: Default::default(),
        });
        model.tractions.push(Traction {
            name: "end".into(),
            facets: facets_where(&mesh, |p| (p[0] - 20.0).abs() < 1e-9),
            traction_kpa: [0.1, -0.2, 0.05],
            curve: Default::default(),
        });
        let mut sys = System::new(&model).unwrap();
        let x0: Vec<f64> = (0..sys.dofs.n_dofs)
            .map(|d| match sys.dofs.eq[d] {
                u32::MAX => 0.0,
                _ => 0.2 * ((d as f64) * 0.7).sin(),
            })
            .collect();
        let (worst, _) = directional_check(&mut sys, &x0);
        assert!(worst < 1e-6, "{form:?}: relative error {worst:e}");
    }
}

/// The bordered system of a volume-controlled cavity (crates/fe/src/cavity.rs, Eq. 2): the
/// tangent, with its pressure row and column, is the derivative of the residual, with the
/// volume constraint, on a deformed state with a nonzero cavity pressure.
#[test]
fn the_bordered_system_of_a_cavity_is_the_derivative_of_its_residual() {
    crate::one_solver_thread();
    // a held volume on both linear elements, and a compressible fill (the gel's compliance)
    for (form, compliance) in [
        (Formulation::Tet4, 0.0),
        (Formulation::Mini, 0.0),
        (Formulation::Mini, 40.0),
    ] {
        let mesh = box_mesh(20.0, 10.0, 10.0, [4, 2, 2]);
        let mat = Material::new(
            Law::NeoHookean(mammasim::fe::material::NeoHookean { c10: 0.27 }),
            bulk_modulus_from_nu(0.54, 0.49),
            1000.0,
        );
        let mut model = Model::new(mesh.clone(), vec![mat], form);
        model
            .constraints
            .push(Constraint::fixed("x0", nodes_where(&mesh, |p| p[0] < 1e-9)));
        // the top face as the wall of a cone from a point below it (it need not be closed
        // for the derivative)
        let wall: Vec<[usize; 3]> = facets_where(&mesh, |p| (p[1] - 10.0).abs() < 1e-9);
        let mut cavity = Cavity::closed("pocket", wall, &mesh.nodes, 0.0);
        cavity.apex_mm = [10.0, 4.0, 5.0];
        cavity.target_mm3 = 1.3 * cavity.volume(|n| mesh.nodes[n].into());
        cavity.compliance_mm3_per_kpa = compliance;
        model.cavities.push(cavity);
        let mut sys = System::new(&model).unwrap();
        let n = sys.dofs.n_dofs;
        let pd = sys.dofs.cavity_dofs[0];
        assert_eq!(pd, n - 1, "the cavity's pressure is the last unknown");
        let x0: Vec<f64> = (0..n)
            .map(|d| match (sys.dofs.eq[d], d == pd) {
                (u32::MAX, _) => 0.0,
                (_, true) => 0.37,
                _ => 0.2 * ((d as f64) * 0.7).sin(),
            })
            .collect();
        let mut r = vec![0.0; n];
        let mut state = sys.initial_state();
        sys.evaluate(&x0, &mut state, 0.8, &mut r, None).unwrap();
        assert!(r[pd].abs() > 1.0, "the constraint is off at this state");
        let (worst, rows) = directional_check(&mut sys, &x0);
        // the pressure row on its own, relative to its own size
        let (fd, kv) = rows[sys.dofs.eq[pd] as usize];
        let row = (fd - kv).abs() / kv.abs();
        println!("{form:?}, C = {compliance}: relative error {worst:e}, volume row {row:e}");
        assert!(worst < 1e-6, "{form:?}: relative error {worst:e}");
        assert!(row < 1e-6, "{form:?}: volume row relative error {row:e}");
    }
}
