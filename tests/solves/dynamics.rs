//! Implicit dynamics: energy conservation of the average-acceleration Newmark rule on an
//! undamped elastic body, and the leaning motion of seed 000 (a rigid rotation of the chest
//! wall under gravity): a slow lean reproduces the static posture, a fast one lags behind it
//! as inertia predicts.

#![allow(clippy::needless_range_loop)]

use mammasim::fe::dynamics::{
    rayleigh_coefficients, rotation_about, solve_dynamic, DynamicOptions, InitialState,
    RigidBaseMotion,
};
use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim::fe::mesh::generate::{box_mesh, breast_on_slab, nodes_where, BreastOnSlab};
use mammasim::fe::solver::{Observer, Silent};
use mammasim::fe::time_series::CubicSpline;
use mammasim::fe::{solve_static, Constraint, Formulation, Model, StaticOptions};
use nalgebra::Vector3;
use std::sync::Mutex;

fn tissue(c10: f64, nu: f64) -> Material {
    Material::new(
        Law::NeoHookean(NeoHookean { c10 }),
        bulk_modulus_from_nu(2.0 * c10, nu),
        1000.0,
    )
}

/// Records the displacement of one node after every step.
struct Track {
    node: usize,
    samples: Mutex<Vec<(f64, [f64; 3])>>,
}

impl Observer for Track {
    fn increment_converged(&self, t: f64, x: &[f64]) {
        let n = self.node;
        if let Ok(mut s) = self.samples.lock() {
            s.push((t, [x[3 * n], x[3 * n + 1], x[3 * n + 2]]));
        }
    }
}

#[test]
fn undamped_block_keeps_its_energy_over_ten_periods() {
    crate::one_solver_thread();
    // A 10 x 10 x 40 mm cantilever (fixed at z = 0), tissue-like soft neo-Hookean, set
    // swinging by an initial velocity (z / L)^2 * 5 mm/s along x; no gravity, no damping.
    let mesh = box_mesh(10.0, 10.0, 40.0, [2, 2, 8]);
    let base = nodes_where(&mesh, |p| p[2] < 1e-9);
    let tip = nodes_where(&mesh, |p| {
        (p[2] - 40.0).abs() < 1e-9 && p[0] < 1e-9 && p[1] < 1e-9
    })[0];
    let n = mesh.n_nodes();
    let velocity: Vec<[f64; 3]> = mesh
        .nodes
        .iter()
        .map(|p| [5.0 * (p[2] / 40.0).powi(2), 0.0, 0.0])
        .collect();
    for formulation in [Formulation::Mini, Formulation::Tet4] {
        let mut model = Model::new(mesh.clone(), vec![tissue(1.0, 0.45)], formulation);
        model
            .constraints
            .push(Constraint::fixed("base", base.clone()));
        let motion = RigidBaseMotion::rotation(
            base.clone(),
            [0.0; 3],
            [1.0, 0.0, 0.0],
            CubicSpline::constant(0.0),
        );
        let n_dofs = 3 * n
            + if formulation == Formulation::Mini {
                n
            } else {
                0
            };
        let initial = InitialState {
            state: vec![0.0; n_dofs],
            velocity: Some(velocity.clone()),
        };
        let opts = DynamicOptions {
            t_end: 5.0,
            dt: 0.01,
            residual_tol: 1e-10,
            ..Default::default()
        };
        let track = Track {
            node: tip,
            samples: Mutex::new(Vec::new()),
        };
        let sol = solve_dynamic(&model, &motion, &initial, &opts, &track).unwrap();
        // Periods from the zero crossings of the tip displacement.
        let s = track.samples.lock().unwrap();
        let crossings: Vec<f64> = s
            .windows(2)
            .filter(|w| w[0].1[0] > 0.0 && w[1].1[0] <= 0.0)
            .map(|w| w[0].0)
            .collect();
        let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
        let periods = (opts.t_end - opts.t_start) / period;
        let e0 = sol.energy[0].kinetic + sol.energy[0].potential;
        let drift = sol
            .energy
            .iter()
            .map(|e| ((e.kinetic + e.potential) - e0).abs() / e0)
            .fold(0.0, f64::max);
        println!(
            "{formulation:?}: period {period:.4} s, {periods:.1} periods, {} steps/period, \
             max energy drift {:.3e}, {} steps, {} Newton its, {} factorizations",
            (period / opts.dt).round(),
            drift,
            sol.steps,
            sol.newton_iterations,
            sol.factorizations
        );
        assert!(periods >= 10.0, "only {periods} periods");
        assert!(period / opts.dt >= 20.0);
        assert!(drift < 0.01, "energy drift {drift}");
        // The block really swings: the kinetic energy returns to near zero twice a period.
        let kmin = sol
            .energy
            .iter()
            .map(|e| e.kinetic)
            .fold(f64::MAX, f64::min);
        assert!(kmin < 0.05 * e0);
    }
}

#[test]
fn numerical_dissipation_when_gamma_exceeds_one_half() {
    crate::one_solver_thread();
    // The same block with gamma = 0.6 (beta = (gamma + 1/2)^2 / 4) loses energy: the
    // conservation above is a property of the scheme, not of the test.
    let mesh = box_mesh(10.0, 10.0, 40.0, [2, 2, 4]);
    let base = nodes_where(&mesh, |p| p[2] < 1e-9);
    let mut model = Model::new(mesh.clone(), vec![tissue(1.0, 0.45)], Formulation::Tet4);
    model
        .constraints
        .push(Constraint::fixed("base", base.clone()));
    let motion =
        RigidBaseMotion::rotation(base, [0.0; 3], [1.0, 0.0, 0.0], CubicSpline::constant(0.0));
    let velocity = mesh
        .nodes
        .iter()
        .map(|p| [5.0 * (p[2] / 40.0).powi(2), 0.0, 0.0])
        .collect();
    let initial = InitialState {
        state: vec![0.0; 3 * mesh.n_nodes()],
        velocity: Some(velocity),
    };
    let opts = DynamicOptions {
        t_end: 2.0,
        dt: 0.02,
        gamma: 0.6,
        beta: 0.3025,
        ..Default::default()
    };
    let sol = solve_dynamic(&model, &motion, &initial, &opts, &Silent).unwrap();
    let e = |r: &mammasim::fe::dynamics::EnergyRecord| r.kinetic + r.potential;
    let last = sol.energy.last().map(e).unwrap();
    assert!(
        last < 0.9 * e(&sol.energy[0]),
        "{last} vs {}",
        e(&sol.energy[0])
    );
}

/// A single soft breast on a slab (body frame: x lateral, y up, z front), the slab back
/// attached to the torso, which rotates about the x axis through "L1", 300 mm below and
/// 100 mm behind the breast base (as the lumbar spine is for a real breast).
const L1: [f64; 3] = [0.0, -300.0, -100.0];

fn lean_model(c10: f64) -> Model {
    let p = BreastOnSlab {
        n: 6,
        n_slab: 1,
        n_breast: 3,
        ..Default::default()
    };
    let mesh = breast_on_slab(&p);
    let posterior = mesh.node_sets["posterior"].clone();
    let mut m = Model::new(
        mesh,
        vec![tissue(c10, 0.49), tissue(5.0, 0.49)],
        Formulation::Mini,
    );
    m.constraints
        .push(Constraint::fixed("posterior", posterior));
    m
}

/// Static nipple displacement (body frame) with gravity at lean angle `theta` (rad).
fn static_at(model: &Model, theta: f64) -> (Vec<f64>, [f64; 3]) {
    let mut m = model.clone();
    let g = rotation_about(Vector3::x(), theta).transpose() * Vector3::new(0.0, -9.81, 0.0);
    m.gravity_m_s2 = g.into();
    let sol = solve_static(
        &m,
        &StaticOptions {
            steps: 4,
            ..Default::default()
        },
        &Silent,
    )
    .unwrap();
    let n = m.mesh.node_sets["nipple"][0];
    (sol.state.clone(), sol.displacement[n])
}

/// The lean of seed 000: theta(t) = theta_end (1 - cos(pi t / T)) / 2 over T seconds.
/// Returns the body-frame nipple displacement after every step.
fn lean(model: &Model, theta_end: f64, duration: f64, dt: f64) -> Vec<(f64, Vector3<f64>)> {
    lean_with(
        model,
        theta_end,
        duration,
        dt,
        DynamicOptions::default().displacement_tol,
    )
    .0
}

/// [`lean`] with the Newton stop's `displacement_tol`; also the Newton iterations.
fn lean_with(
    model: &Model,
    theta_end: f64,
    duration: f64,
    dt: f64,
    displacement_tol: f64,
) -> (Vec<(f64, Vector3<f64>)>, usize) {
    let (x0, _) = static_at(model, 0.0);
    let ts: Vec<f64> = (0..=200).map(|i| duration * i as f64 / 200.0).collect();
    let th: Vec<f64> = ts
        .iter()
        .map(|t| theta_end * (1.0 - (std::f64::consts::PI * t / duration).cos()) / 2.0)
        .collect();
    let spline = CubicSpline::natural(&ts, &th).unwrap();
    let motion = RigidBaseMotion::rotation(
        model.mesh.node_sets["posterior"].clone(),
        L1,
        [1.0, 0.0, 0.0],
        spline.clone(),
    );
    let mut m = model.clone();
    m.gravity_m_s2 = [0.0, -9.81, 0.0];
    let (am, bk) = rayleigh_coefficients(0.1, 1.0, 10.0);
    let opts = DynamicOptions {
        t_end: duration,
        dt,
        rayleigh_mass: am,
        rayleigh_stiffness: bk,
        displacement_tol,
        ..Default::default()
    };
    let nip = m.mesh.node_sets["nipple"][0];
    let track = Track {
        node: nip,
        samples: Mutex::new(Vec::new()),
    };
    let initial = InitialState {
        state: x0,
        velocity: None,
    };
    let sol = solve_dynamic(&m, &motion, &initial, &opts, &track).unwrap();
    println!(
        "lean over {duration} s: {} steps, {} Newton its, {} factorizations, {:.1} s",
        sol.steps, sol.newton_iterations, sol.factorizations, sol.timings.total_s
    );
    let x_ref = Vector3::from(m.mesh.nodes[nip]);
    let s = track.samples.lock().unwrap();
    let path = s
        .iter()
        .map(|(t, u)| {
            // back to the body frame: x_body = c + R^T (x_lab - c)
            let r = rotation_about(Vector3::x(), spline.eval(*t).0);
            let c = Vector3::from(L1);
            let x_lab = x_ref + Vector3::from(*u);
            (*t, c + r.transpose() * (x_lab - c) - x_ref)
        })
        .collect();
    (path, sol.newton_iterations)
}

/// The displacement stop saves Newton iterations on a fast lean and keeps the nipple's path
/// within its per-step tolerance (1e-4 of the mean edge length) of the path converged by the
/// residual alone, although the integration carries each step's error on.
#[test]
fn the_displacement_stop_saves_iterations_on_a_lean_and_keeps_the_path() {
    crate::one_solver_thread();
    let model = lean_model(0.3);
    let tol = DynamicOptions::default().displacement_tol;
    let (exact, exact_its) = lean_with(&model, 0.5, 1.0, 0.02, 0.0);
    let (stopped, stopped_its) = lean_with(&model, 0.5, 1.0, 0.02, tol);
    let off = exact
        .iter()
        .zip(&stopped)
        .map(|((_, a), (_, b))| (a - b).norm())
        .fold(0.0, f64::max);
    let tol_mm = tol * model.mesh.mean_edge_length();
    println!(
        "Newton iterations {exact_its} -> {stopped_its}; the nipple's path {off:.2e} mm from \
         the residual-converged one (per-step tolerance {tol_mm:.2e} mm)"
    );
    assert_eq!(exact.len(), stopped.len());
    assert!(stopped_its < exact_its, "{stopped_its} vs {exact_its}");
    assert!(off <= tol_mm, "{off} mm");
}

fn at(samples: &[(f64, Vector3<f64>)], t: f64) -> Vector3<f64> {
    samples
        .iter()
        .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
        .map(|s| s.1)
        .unwrap()
}

#[test]
fn slow_lean_matches_the_static_posture_and_a_fast_lean_lags_behind_it() {
    crate::one_solver_thread();
    let model = lean_model(0.3);
    let theta_end = 30f64.to_radians();
    let (_, u0) = static_at(&model, 0.0);
    let (_, u_end) = static_at(&model, theta_end);
    let (u0, u_end) = (Vector3::from(u0), Vector3::from(u_end));

    // Slow: 20 s. The end state equals the static posture at 30 degrees.
    let slow = lean(&model, theta_end, 20.0, 0.1);
    let end = slow.last().unwrap().1;
    let err = (end - u_end).norm() / u_end.norm();
    println!(
        "slow lean: nipple {end:?} vs static {u_end:?}: {:.3}% of |u|",
        100.0 * err
    );
    assert!(err < 0.01, "slow lean differs from static by {err}");

    // Fast: 1 s. While the torso accelerates forward (t = T/4) the breast, far above the
    // rotation axis, is left behind the static posture of the same angle, and it is still
    // moving (away from the static posture) when the lean stops.
    let fast = lean(&model, theta_end, 1.0, 0.01);
    let progress = |t: f64, duration: f64, u: Vector3<f64>| {
        let theta = theta_end * (1.0 - (std::f64::consts::PI * t / duration).cos()) / 2.0;
        let (_, us) = static_at(&model, theta);
        let ds = Vector3::from(us) - u0;
        (u - u0).dot(&ds) / ds.norm_squared()
    };
    let quarter = progress(0.25, 1.0, at(&fast, 0.25));
    let slow_quarter = progress(5.0, 20.0, at(&slow, 5.0));
    let end_fast = fast.last().unwrap().1;
    let end_difference = (end_fast - u_end).norm() / (u_end - u0).norm();
    println!(
        "fraction of the static change reached at T/4: fast {quarter:.3}, slow \
         {slow_quarter:.3}; fast lean at 30 deg differs from static by {:.1}% of the change",
        100.0 * end_difference
    );
    assert!(quarter < 0.9, "no lag while accelerating: {quarter}");
    assert!(
        (slow_quarter - 1.0).abs() < 0.02,
        "slow lean lags: {slow_quarter}"
    );
    assert!(
        end_difference > 0.02,
        "fast lean ends at the static posture"
    );
}
