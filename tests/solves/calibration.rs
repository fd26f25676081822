//! The calibration of seed 000 end to end on a coarse two-breast phantom: exact unloading,
//! a twin experiment (a synthetic lean trace generated at alpha* = 7.25 with 0.5 mm marker
//! noise, recovered by the static golden-section stage and the dynamic fixed-step stage) and
//! a walking twin.

use mammasim::fe::dynamics::rotation_about;
use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, MooneyRivlin};
use mammasim::fe::mesh::generate::{twin_breasts_on_slab, BreastOnSlab, TorsoPhantom};
use mammasim::fe::solver::Silent;
use mammasim::fe::{Formulation, StaticOptions};
use mammasim::study::calibrate::{
    alpha_uncertainty, calibrate, choose_objective, CalibrationSettings,
};
use mammasim::study::lean::{DynamicsSettings, LeanHistory, Prepared, Subject};
use mammasim::study::trace_processing::process_lean;
use mammasim::study::trace_processing::LeanMarkers;
use mammasim::study::twin::{synthetic_lean, Gaussian, LeanProfile, TorsoMarkers};
use mammasim::study::uncertainty::{Objective, UncertaintySettings};
use mammasim::study::unloaded::{UnloadMethod, UnloadOptions};
use mammasim::study::walking::{simulate_walking, WalkingTrace};
use nalgebra::Vector3;

fn subject() -> Subject {
    subject_on(
        TorsoPhantom {
            edge_mm: 40.0,
            ..Default::default()
        }
        .coarse_mesh(4)
        .unwrap(),
    )
}

/// Seed 000 Table 1: the breast's initial Mooney–Rivlin set and the soft-tissue layer.
fn subject_on(mesh: mammasim::fe::mesh::Mesh) -> Subject {
    let mr = MooneyRivlin {
        c10: 0.3,
        c01: 0.31,
        c11: 2.25,
        c20: 4.72,
        c02: 3.8,
    };
    let breast = Material::new(
        Law::MooneyRivlin(mr),
        bulk_modulus_from_nu(2.0 * (0.3 + 0.31), 0.495),
        1000.0,
    );
    let layer = MooneyRivlin {
        c10: 5.0,
        c01: 5.0,
        c11: 0.0,
        c20: 0.0,
        c02: 0.0,
    };
    let chest = Material::new(
        Law::MooneyRivlin(layer),
        bulk_modulus_from_nu(20.0, 0.495),
        1000.0,
    );
    Subject::from_mesh(mesh, breast, chest, Formulation::Mini).unwrap()
}

fn torso_markers(s: &Subject) -> TorsoMarkers {
    let m = &s.model.mesh;
    TorsoMarkers {
        lpsis: m.landmark("LPSIS").unwrap(),
        rpsis: m.landmark("RPSIS").unwrap(),
        t7: m.landmark("T7").unwrap(),
    }
}

fn solver() -> StaticOptions {
    StaticOptions {
        steps: 4,
        ..Default::default()
    }
}

#[test]
fn exact_unloading_reproduces_the_scan() {
    crate::one_solver_thread();
    let s = subject();
    for alpha in [1.0, 7.25] {
        let p = s
            .prepare(alpha, &UnloadOptions::default(), &solver(), &Silent)
            .unwrap();
        let r = &p.unload;
        println!(
            "alpha {alpha}: unloading moves nodes up to {:.2} mm; re-loaded mismatch: inverse \
             gravity {:.3} mm, exact {:.4} mm after {} iterations {:?}; the two unloaded \
             shapes differ by {:.3} mm",
            r.max_unloading_mm,
            r.inverse_gravity_mismatch_mm.unwrap(),
            r.exact_mismatch_mm.unwrap(),
            r.exact_iterations,
            r.history_mm,
            r.difference_mm.unwrap()
        );
        // Independent check: load the unloaded shape and compare with the scan.
        let mut m = p.model.clone();
        m.gravity_m_s2 = [0.0, -9.81, 0.0];
        let sol = mammasim::fe::solve_static(&m, &solver(), &Silent).unwrap();
        let err = m
            .mesh
            .nodes
            .iter()
            .zip(&sol.displacement)
            .zip(&s.model.mesh.nodes)
            .map(|((x, u), xs)| {
                (0..3)
                    .map(|k| (x[k] + u[k] - xs[k]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max);
        println!("  independent re-load: max nodal error {err:.4} mm");
        assert!(err < 0.05, "exact unloading misses the scan by {err} mm");
        assert!(r.inverse_gravity_mismatch_mm.unwrap() > 10.0 * err);
        assert!(r.max_unloading_mm > 1.0);
    }
    // The approximation alone is reported when asked for.
    let p = s
        .prepare(
            7.25,
            &UnloadOptions {
                method: UnloadMethod::InverseGravity,
                ..Default::default()
            },
            &solver(),
            &Silent,
        )
        .unwrap();
    assert!(p.unload.exact_mismatch_mm.is_none());
    assert!(p.unload.inverse_gravity_mismatch_mm.unwrap() > 0.05);
}

#[test]
fn twin_experiment_recovers_the_true_compensation_factor() {
    crate::one_solver_thread();
    let s = subject();
    // The paper's settings, with a 40 ms time step to keep the test short; the drive-noise
    // checks are tested by `alpha_interval_covers_the_truth_on_a_slow_asymmetric_twin`, so they
    // are left out here.
    let settings = CalibrationSettings {
        dynamics: DynamicsSettings {
            dt_s: 0.04,
            ..Default::default()
        },
        uncertainty: UncertaintySettings {
            drive_draws: 0,
            ..Default::default()
        },
        ..Default::default()
    };
    // Standing at 1.5 degrees so that the noisy trace covers the paper's grid from 1.87.
    let profile = LeanProfile {
        theta_start_deg: 1.5,
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let trace = synthetic_lean(
        &s,
        &torso_markers(&s),
        7.25,
        &profile,
        0.5,
        2026,
        &settings.unload,
        &settings.dynamics,
        &solver(),
        &Silent,
    )
    .unwrap();
    println!(
        "synthetic trace: {} frames in {:.1} s",
        trace.times.len(),
        t.elapsed().as_secs_f64()
    );
    let lean = process_lean(&trace.times, &trace.markers, settings.filter_window).unwrap();
    // The processed angle follows the profile (noise 0.5 mm on markers ~290 mm apart).
    let angle_err = lean
        .times
        .iter()
        .zip(&lean.theta_deg)
        .map(|(t, th)| (th - profile.theta_deg(*t)).abs())
        .fold(0.0, f64::max);
    println!("filtered lean angle within {angle_err:.3} deg of the truth");
    assert!(angle_err < 0.3);
    let report = calibrate(&s, &lean, &settings, &solver(), &Silent).unwrap();
    println!("Table 2 (static golden section):");
    for st in &report.gssm_steps {
        println!(
            "  {} a {:.2} b {:.2} alpha1 {:?} alpha2 {:?} width {:.2}",
            st.step, st.a, st.b, st.alpha1, st.alpha2, st.width
        );
    }
    for e in &report.static_evaluations {
        println!(
            "  static alpha {:.3}: dL_fem {:.4}% (exp {:.4}%) f {:+.4}",
            e.alpha, e.dl_fem_pct, report.experiment.dl_exp_static_pct, e.objective
        );
    }
    println!(
        "Table 3 (dynamic refinement over {:?}):",
        report.refinement_interval
    );
    for e in &report.refinement {
        println!(
            "  alpha {:.2}: RMSE Eq.19 {:.4}% / root-mean-square {:.3}% ({} points, {} excluded), {:.1} s",
            e.alpha,
            e.rmse.eq19_pct,
            e.rmse.root_mean_square_pct,
            e.rmse.points_used,
            e.rmse.points_excluded,
            e.wall_s
        );
    }
    println!(
        "best alpha {} from the {}; timings {:?}; warnings {:?}",
        report.best_alpha, report.best_from, report.timings, report.warnings
    );
    assert_eq!(report.experiment.grid_deg.len(), 432);
    assert!(report.gssm_steps.last().unwrap().width <= 2.0);
    assert!(
        (report.best_alpha - 7.25).abs() <= 0.25 + 1e-9,
        "recovered alpha {} (true 7.25)",
        report.best_alpha
    );
    let m = &report.best_materials[0];
    assert!((m.c10_kpa - 0.3 / report.best_alpha).abs() < 1e-12);
}

#[test]
fn walking_twin_per_direction_rmse() {
    crate::one_solver_thread();
    let s = subject();
    let prep = s
        .prepare(7.25, &UnloadOptions::default(), &solver(), &Silent)
        .unwrap();
    // Clavicle during slow treadmill walking (2.5 km/h): vertical bounce at the step
    // frequency, lateral sway at half of it, a little fore-aft motion.
    let times: Vec<f64> = (0..=200).map(|i| i as f64 * 0.01).collect();
    let two_pi = 2.0 * std::f64::consts::PI;
    let clavicle: Vec<[f64; 3]> = times
        .iter()
        .map(|&t| {
            [
                8.0 * (two_pi * 0.8 * t).sin(),
                12.0 * (1.0 - (two_pi * 1.6 * t).cos()),
                3.0 * (two_pi * 1.6 * t).sin(),
            ]
        })
        .collect();
    let dynamics = DynamicsSettings {
        dt_s: 0.01,
        drive_knot_s: Some(0.05),
        ..Default::default()
    };
    let truth = simulate_walking(
        &s,
        &prep,
        &WalkingTrace {
            times: times.clone(),
            clavicle_mm: clavicle.clone(),
            nipple: None,
        },
        5,
        &dynamics,
        &Silent,
    )
    .unwrap();
    // The measured nipple: truth + 0.5 mm noise.
    let mut g = Gaussian::new(11);
    let nipple: Vec<[f64; 3]> = truth
        .nipple_fem_displacement_mm
        .iter()
        .map(|u| std::array::from_fn(|k| 100.0 + u[k] + 0.5 * g.sample()))
        .collect();
    let trace = WalkingTrace {
        times,
        clavicle_mm: clavicle,
        nipple: Some((1, nipple)),
    };
    let right = simulate_walking(&s, &prep, &trace, 5, &dynamics, &Silent).unwrap();
    let stiff = s
        .prepare(1.0, &UnloadOptions::default(), &solver(), &Silent)
        .unwrap();
    let wrong = simulate_walking(&s, &stiff, &trace, 5, &dynamics, &Silent).unwrap();
    let (r, w) = (right.rmse.unwrap(), wrong.rmse.unwrap());
    let range = |k: usize| {
        let v: Vec<f64> = truth
            .nipple_fem_displacement_mm
            .iter()
            .map(|u| u[k])
            .collect();
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    println!(
        "nipple range x {:.1} y {:.1} mm; RMSE with alpha 7.25: x {:.2}% y {:.2}% z {:.2}%; \
         with alpha 1 (the ex-vivo set): x {:.2}% y {:.2}%; {} steps in {:.1} s",
        range(0),
        range(1),
        r.x_pct,
        r.y_pct,
        r.z_pct,
        w.x_pct,
        w.y_pct,
        right.steps,
        right.wall_s
    );
    // The nipple moves more than the clavicle in y (the breast bounces on the torso).
    assert!(range(1) > 24.0);
    assert!(r.x_pct < 3.0 && r.y_pct < 3.0, "{r:?}");
    // The right material fits better than the ex-vivo one (x and y together); the
    // difference is small because the clavicle drive dominates the nipple's motion.
    assert!(
        w.x_pct.hypot(w.y_pct) > r.x_pct.hypot(r.y_pct),
        "the ex-vivo (stiffer) breast is not worse: {w:?} vs {r:?}"
    );
    assert_eq!(right.nipple_fem_displacement_mm.len(), 201);
}

/// The twin's settings for the uncertainty tests: the refinement interval given (so the static
/// stage is skipped), a 40 ms step.
fn refinement_settings() -> CalibrationSettings {
    CalibrationSettings {
        refinement_interval: Some([6.25, 8.25]),
        dynamics: DynamicsSettings {
            dt_s: 0.04,
            drive_knot_s: Some(0.25),
            ..Default::default()
        },
        ..Default::default()
    }
}

/// The noise-free twin trace at alpha* = 7.25 (standing at 1.5 degrees, 45-degree lean in 3 s).
fn clean_twin(s: &Subject, settings: &CalibrationSettings) -> (Vec<f64>, LeanMarkers) {
    let profile = LeanProfile {
        theta_start_deg: 1.5,
        ..Default::default()
    };
    twin_markers(s, &profile, &settings.unload, &settings.dynamics)
}

/// The noise-free twin trace of `profile` at alpha* = 7.25, simulated with `dynamics`.
fn twin_markers(
    s: &Subject,
    profile: &LeanProfile,
    unload: &UnloadOptions,
    dynamics: &DynamicsSettings,
) -> (Vec<f64>, LeanMarkers) {
    let t = synthetic_lean(
        s,
        &torso_markers(s),
        7.25,
        profile,
        0.0,
        0,
        unload,
        dynamics,
        &solver(),
        &Silent,
    )
    .unwrap();
    (t.times, t.markers)
}

/// One noise realisation (0.5 mm per marker coordinate and frame) of the clean trace.
fn noisy(markers: &LeanMarkers, seed: u64) -> LeanMarkers {
    let mut g = Gaussian::new(seed);
    let mut add = |track: &[Option<[f64; 3]>]| -> Vec<Option<[f64; 3]>> {
        track
            .iter()
            .map(|p| p.map(|p| std::array::from_fn(|k| p[k] + 0.5 * g.sample())))
            .collect()
    };
    LeanMarkers {
        lpsis: add(&markers.lpsis),
        rpsis: add(&markers.rpsis),
        t7: add(&markers.t7),
        nipple_left: add(&markers.nipple_left),
        nipple_right: add(&markers.nipple_right),
    }
}

/// The coarse phantom made asymmetric as the outside twin's subject was: the left half
/// (x > 0) 10 % wider and its breast raised by 6 % of its lateral offset (an affine map per
/// half, continuous at the midline).
fn asymmetric_subject() -> Subject {
    let mut mesh = TorsoPhantom {
        edge_mm: 40.0,
        ..Default::default()
    }
    .coarse_mesh(4)
    .unwrap();
    let warp = |p: &mut [f64; 3]| {
        if p[0] > 0.0 {
            p[1] += 0.06 * p[0];
            p[0] *= 1.1;
        }
    };
    mesh.nodes.iter_mut().for_each(warp);
    mesh.landmarks.values_mut().for_each(warp);
    subject_on(mesh)
}

/// Issue 16 item 2 (issue 7's coverage on the outside twin's features): asymmetric breasts, a
/// 32 s slow lean from 1.87 degrees (not upright) recorded at 100 Hz (3,201 frames), the twin
/// generated with a 50 ms step and calibrated with 250 ms and an automatic drive spline (a
/// model that is not the twin's), 0.5 mm of noise on every marker coordinate. The calibration
/// reports a bootstrap interval per objective in which every draw carries its own drive's
/// linearized effect, checked by one re-simulation. Coverage: 40 independent noise draws of
/// the same lean, each re-assessed by the same code on the first draw's simulations moved to
/// its drive; both 95% intervals must contain alpha* = 7.25 in at least 36 of the 40, and the
/// nipple-distance estimate's mean bias must be below a quarter of its spread.
#[test]
fn alpha_interval_covers_the_truth_on_a_slow_asymmetric_twin() {
    crate::one_solver_thread();
    let s = asymmetric_subject();
    let settings = CalibrationSettings {
        refinement_interval: Some([6.25, 8.25]),
        dynamics: DynamicsSettings {
            dt_s: 0.25,
            ..Default::default()
        },
        ..Default::default()
    };
    let profile = LeanProfile {
        theta_start_deg: 1.87,
        standing_s: 1.0,
        lean_s: 30.0,
        hold_s: 1.0,
        ..Default::default()
    };
    let twin_dynamics = DynamicsSettings {
        dt_s: 0.05,
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let (times, clean) = twin_markers(&s, &profile, &settings.unload, &twin_dynamics);
    println!(
        "twin: {} frames in {:.1} s",
        times.len(),
        t.elapsed().as_secs_f64()
    );
    assert_eq!(times.len(), 3201);
    let lean = process_lean(&times, &noisy(&clean, 2026), settings.filter_window).unwrap();
    let report = calibrate(&s, &lean, &settings, &solver(), &Silent).unwrap();
    println!(
        "noise: sigma {:.3} mm; timings {:?}; warnings {:?}",
        report.noise.sigma_mm, report.timings, report.warnings
    );
    assert!((report.noise.sigma_mm - 0.5).abs() < 0.05);
    for e in &report.refinement {
        println!(
            "  alpha {:.2}: Eq.19 {:.4}%  trajectories {:.4} mm  ({:.1} s)",
            e.alpha, e.rmse.eq19_pct, e.trajectory_rms_mm, e.wall_s
        );
    }
    // the linearized drive effect against a full re-simulation
    assert_eq!(report.drive_checks.len(), 1);
    let c = &report.drive_checks[0];
    println!("drive check: {c:?}");
    assert!(c.dl_misfit_pct < 0.5 * c.dl_change_pct, "{c:?}");
    assert!(
        c.trajectories_misfit_mm < 0.5 * c.trajectories_change_mm,
        "{c:?}"
    );
    for u in &report.uncertainty_by_objective {
        println!(
            "{:?}: alpha_hat {:.3}, 95% [{:.3}, {:.3}], std {:.3}, misfit ratio {:.2}, {} draws, identifiable {} {:?}",
            u.objective, u.alpha_hat, u.interval[0], u.interval[1], u.std, u.misfit_ratio, u.draws,
            u.identifiable, u.reason
        );
    }
    let draws = 40;
    let mut covered = [0usize; 2];
    let mut dl_hats = Vec::new();
    for d in 0..draws {
        let lean_d = process_lean(&times, &noisy(&clean, 100 + d), settings.filter_window).unwrap();
        let (_, us) = alpha_uncertainty(&lean_d, &settings, &report).unwrap();
        for (i, o) in Objective::ALL.iter().enumerate() {
            let u = us.iter().find(|u| u.objective == *o).unwrap();
            if u.interval[0] <= 7.25 && 7.25 <= u.interval[1] {
                covered[i] += 1;
            }
            if *o == Objective::NippleDistance {
                dl_hats.push(u.alpha_hat);
            }
            println!(
                "  draw {d} {:?}: alpha_hat {:.3} [{:.3}, {:.3}] misfit ratio {:.2}",
                o, u.alpha_hat, u.interval[0], u.interval[1], u.misfit_ratio
            );
        }
    }
    let mean = dl_hats.iter().sum::<f64>() / dl_hats.len() as f64;
    let spread = (dl_hats.iter().map(|a| (a - mean).powi(2)).sum::<f64>()
        / (dl_hats.len() - 1) as f64)
        .sqrt();
    println!(
        "coverage of alpha* = 7.25 over {draws} draws: nipple distance {}, trajectories {}; nipple-distance bias {:.3} (spread {:.3})",
        covered[0], covered[1], mean - 7.25, spread
    );
    assert!(covered[0] >= 36 && covered[1] >= 36, "{covered:?}");
    assert!(
        (mean - 7.25).abs() < 0.25 * spread,
        "bias {} vs spread {spread}",
        mean - 7.25
    );
}

/// A symmetric phantom whose breasts point straight forward (two domes on a flat slab): a
/// forward lean barely changes the nipple distance, so the calibration on it must say that
/// alpha is not identifiable from it.
#[test]
fn forward_pointing_phantom_is_not_identifiable_from_nipple_distance() {
    crate::one_solver_thread();
    // the coarsest slab whose domes still point forward as a smooth body (6 cells across, 3
    // layers): the claim is about the shape, which this mesh keeps
    let s = subject_on(twin_breasts_on_slab(&BreastOnSlab {
        n: 6,
        n_breast: 3,
        ..Default::default()
    }));
    // alpha every 0.5 over the interval: flat is flat at any spacing; the paper's objective
    // chooses, as the claim is about it
    let settings = CalibrationSettings {
        refinement_step: 0.5,
        objective: Some(Objective::NippleDistance),
        ..refinement_settings()
    };
    let (times, clean) = clean_twin(&s, &settings);
    let lean = process_lean(&times, &noisy(&clean, 7), settings.filter_window).unwrap();
    let report = calibrate(&s, &lean, &settings, &solver(), &Silent).unwrap();
    for u in &report.uncertainty_by_objective {
        println!(
            "{:?}: alpha_hat {:.3}, 95% [{:.3}, {:.3}], sensitivity {:.5} {}/alpha vs curve noise {:.4}, identifiable {} {:?}",
            u.objective, u.alpha_hat, u.interval[0], u.interval[1], u.sensitivity_per_alpha, u.unit,
            u.curve_noise, u.identifiable, u.reason
        );
    }
    println!(
        "dL_exp at the end of the lean: {:.3}%",
        report.experiment.dl_exp_static_pct
    );
    assert_eq!(report.identifiable, Some(false));
    assert!(report
        .warnings
        .iter()
        .any(|w| w.contains("not identifiable")));
    // left to choose, the calibration takes the 3D trajectories where they can tell
    let (auto, why) = choose_objective(&report.uncertainty_by_objective).unwrap();
    let trajectories = &report.uncertainty_by_objective[1];
    assert_eq!(trajectories.objective, Objective::Trajectories);
    if trajectories.identifiable {
        assert_eq!(auto, Objective::Trajectories, "{why}");
    }
}

/// The subject of the slow-lean tests, unloaded at alpha 5.5, and their lean: 30 s from 1.87
/// to 45 degrees at 100 Hz (the outside twin's pace), standing and holding 1 s each.
fn slow_lean() -> (Subject, Prepared, LeanProfile) {
    let s = subject();
    let prepared = s
        .prepare(5.5, &UnloadOptions::default(), &solver(), &Silent)
        .unwrap();
    let profile = LeanProfile {
        theta_start_deg: 1.87,
        theta_end_deg: 45.0,
        standing_s: 1.0,
        lean_s: 30.0,
        hold_s: 1.0,
        frame_rate_hz: 100.0,
    };
    (s, prepared, profile)
}

/// The first frame of the lean at or past each angle of `at_deg`, with the quasi-static dL
/// there (Eq. 5, percent): the static posture at the frame's angle against the static
/// posture at the first frame's.
fn static_dl(
    s: &Subject,
    prepared: &Prepared,
    theta_deg: &[f64],
    at_deg: &[f64],
) -> Vec<(usize, f64)> {
    let warm = Some(prepared.scan_state.as_slice());
    let distance = |theta: f64| {
        s.posture(prepared, theta, &solver(), warm, &Silent)
            .unwrap()
            .1
            .distance_mm
    };
    let l0 = distance(theta_deg[0]);
    at_deg
        .iter()
        .map(|&a| {
            let f = theta_deg.iter().position(|&th| th >= a).unwrap();
            (f, 100.0 * (distance(theta_deg[f]) - l0) / l0)
        })
        .collect()
}

/// The dynamic lean's dL (Eq. 5, percent) at frame `f`, against its state at the first frame.
fn dynamic_dl(history: &LeanHistory, times: &[f64], f: usize) -> f64 {
    let l0 = history.at(times[0]).distance_mm;
    100.0 * (history.at(times[f]).distance_mm - l0) / l0
}

/// Point `p` of the scan turned with the torso to lean angle `theta_deg` about the lean axis.
fn turned(s: &Subject, p: [f64; 3], theta_deg: f64) -> Vector3<f64> {
    let phi = (theta_deg - s.scan_angle_deg).to_radians();
    let c = Vector3::from(s.lean_center_mm);
    c + rotation_about(Vector3::x(), phi) * (Vector3::from(p) - c)
}

/// Issue 16 item 1(a): the slow lean is quasi-static: its dL at each angle is the static
/// posture's dL there, to a small fraction of what 0.5 mm marker noise does to a measured dL
/// (about 0.3 points per frame). At the outside twin's step of 0.25 s; measured 0.0015 points
/// at most, the same at 0.05 s. Before the drive's knots were fitted by lines, the
/// half-sample shifts of plain window means shook the torso by +-0.035 points.
#[test]
fn a_slow_lean_is_quasi_static() {
    crate::one_solver_thread();
    let (s, prepared, profile) = slow_lean();
    let times = profile.times();
    let theta: Vec<f64> = times.iter().map(|&t| profile.theta_deg(t)).collect();
    let dynamics = DynamicsSettings {
        dt_s: 0.25,
        ..Default::default()
    };
    let history = s
        .dynamic_lean(&prepared, &times, &theta, &dynamics, &solver(), &Silent)
        .unwrap();
    let at: Vec<f64> = (0..9).map(|i| 2.0 + 5.0 * i as f64).chain([44.9]).collect();
    for (f, st_dl) in static_dl(&s, &prepared, &theta, &at) {
        let dyn_dl = dynamic_dl(&history, &times, f);
        assert!(
            (dyn_dl - st_dl).abs() < 0.005,
            "at {:.2} degrees the slow lean's dL is {dyn_dl:.4}, the static {st_dl:.4}",
            theta[f]
        );
    }
}

/// Issue 16 item 1(b): a trace that starts away from the scan's angle and holds still there
/// (20 degrees for 3 s) starts in equilibrium at that angle: the nipples do not move (no
/// transient rings) and stay where the static posture at 20 degrees puts them.
#[test]
fn a_lean_starts_in_equilibrium_at_its_first_angle() {
    crate::one_solver_thread();
    let (s, prepared, _) = slow_lean();
    let times: Vec<f64> = (0..=300).map(|i| i as f64 / 100.0).collect();
    let theta = vec![20.0; times.len()];
    let dynamics = DynamicsSettings {
        dt_s: 0.05,
        ..Default::default()
    };
    let history = s
        .dynamic_lean(&prepared, &times, &theta, &dynamics, &solver(), &Silent)
        .unwrap();
    let warm = Some(prepared.scan_state.as_slice());
    let (_, rest) = s
        .posture(&prepared, 20.0, &solver(), warm, &Silent)
        .unwrap();
    // the static posture in the laboratory frame: turned with the torso by 20 degrees
    let (want_l, want_r) = (
        turned(&s, rest.left_mm, 20.0),
        turned(&s, rest.right_mm, 20.0),
    );
    let mut worst: f64 = 0.0;
    for n in &history.nipples {
        let dl = (Vector3::from(n.left_mm) - want_l).norm();
        let dr = (Vector3::from(n.right_mm) - want_r).norm();
        worst = worst.max(dl).max(dr);
    }
    assert!(
        history.nipples.len() > 50,
        "{} samples",
        history.nipples.len()
    );
    assert!(
        worst < 1e-3,
        "the nipples move by up to {worst:.2e} mm while the torso holds still at 20 degrees"
    );
}

/// Issue 16 item 1: the slow lean of [`a_slow_lean_is_quasi_static`] seen through 0.5 mm
/// marker noise on the torso markers. The drive the calibration derives from them must not
/// shake the torso: its dL stays within 0.005 points of the static postures' at the true
/// angles. Measured: through 0.1 s knots (the old default) up to 0.09 points, the shape error
/// the outside twin showed; 0.25 s 0.008; 0.5 s 0.003; 1 s 0.003.
#[test]
fn a_noisy_drive_does_not_shake_a_slow_lean() {
    crate::one_solver_thread();
    let (s, prepared, profile) = slow_lean();
    let times = profile.times();
    let exact: Vec<f64> = times.iter().map(|&t| profile.theta_deg(t)).collect();
    let torso = torso_markers(&s);
    let mut g = Gaussian::new(11);
    let mut track = |p: [f64; 3]| -> Vec<Option<[f64; 3]>> {
        exact
            .iter()
            .map(|&theta| {
                let q = turned(&s, p, theta);
                Some(std::array::from_fn(|k| q[k] + 0.5 * g.sample()))
            })
            .collect()
    };
    let nl = s.model.mesh.nodes[s.nipples[0]];
    let nr = s.model.mesh.nodes[s.nipples[1]];
    let markers = LeanMarkers {
        lpsis: track(torso.lpsis),
        rpsis: track(torso.rpsis),
        t7: track(torso.t7),
        nipple_left: track(nl),
        nipple_right: track(nr),
    };
    let lean = process_lean(&times, &markers, 5).unwrap();
    let at: Vec<f64> = (0..9).map(|i| 5.0 + 5.0 * i as f64).collect();
    let statics = static_dl(&s, &prepared, &exact, &at);
    // the outside twin's settings: a 0.25 s step, the drive's knots left to the default
    let dynamics = DynamicsSettings {
        dt_s: 0.25,
        ..Default::default()
    };
    let history = s
        .dynamic_lean(
            &prepared,
            &times,
            &lean.theta_deg,
            &dynamics,
            &solver(),
            &Silent,
        )
        .unwrap();
    for (f, st) in statics {
        let d = dynamic_dl(&history, &times, f);
        assert!(
            (d - st).abs() < 0.005,
            "at {:.2} degrees the noisy drive's dL is {d:.4}, the static {st:.4} (knots {} s)",
            exact[f],
            history.drive_knot_s
        );
    }
}
