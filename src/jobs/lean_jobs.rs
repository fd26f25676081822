//! Running `dynamic` and `calibrate` jobs: resolve the trace, build the subject, run the
//! study, and lay the result out as a report (JSON) plus curve files (CSV) — the same for
//! the CLI and the service.

use super::lean_spec::{
    CalibrateSpec, DynamicSpec, MarkerMap, MarkerTrace, MotionSpec, SubjectSpec, TraceSource,
};
use super::spec::SpecError;
use crate::fe::mesh::Mesh;
use crate::fe::solver::{Observer, SolveError, StaticOptions};
use crate::io::curves::write_curves_csv;
use crate::study::calibrate::{calibrate, CalibrationError};
use crate::study::lean::{LeanError, Subject};
use crate::study::trace_processing::{nipple_distance_change_pct, process_lean};
use crate::study::twin::{synthetic_lean, TorsoMarkers};
use crate::study::uncertainty::Objective;
use crate::study::unloaded::UnloadError;
use crate::study::walking::simulate_walking;
use std::collections::BTreeMap;

/// A named output file: (name, media type, bytes).
pub type Blob = (&'static str, &'static str, Vec<u8>);

#[derive(Debug, thiserror::Error)]
pub enum JobError {
    #[error(transparent)]
    Spec(#[from] SpecError),
    #[error("{0}")]
    Study(String),
    #[error("cancelled")]
    Cancelled,
}

fn lean_error(e: LeanError) -> JobError {
    match e {
        LeanError::Static(SolveError::Cancelled)
        | LeanError::Unload(UnloadError::Solve(SolveError::Cancelled))
        | LeanError::Dynamic(crate::fe::dynamics::DynamicError::Cancelled) => JobError::Cancelled,
        e => JobError::Study(e.to_string()),
    }
}

fn calibration_error(e: CalibrationError) -> JobError {
    match e {
        CalibrationError::Lean(l) => lean_error(l),
        CalibrationError::Trace(t) => JobError::Spec(SpecError::new("/trace", t.to_string())),
        e => JobError::Study(e.to_string()),
    }
}

fn solver() -> StaticOptions {
    StaticOptions {
        steps: 4,
        ..Default::default()
    }
}

/// Resolves a trace source; `external` loads files and uploaded traces.
pub type TraceLoader<'a> = dyn Fn(&TraceSource) -> Result<MarkerTrace, SpecError> + 'a;

#[allow(clippy::too_many_arguments)]
fn resolve(
    source: &TraceSource,
    pointer: &str,
    subject: &Subject,
    map: &MarkerMap,
    external: &TraceLoader,
    observer: &dyn Observer,
    unload: &crate::study::unloaded::UnloadOptions,
    dynamics: &crate::study::lean::DynamicsSettings,
) -> Result<MarkerTrace, JobError> {
    match source {
        TraceSource::Inline { inline } => Ok(MarkerTrace {
            times_s: inline.times_s.clone(),
            markers: inline.markers.clone(),
        }),
        TraceSource::Synthetic { synthetic } => {
            let mesh = &subject.model.mesh;
            let err = |name: &str| {
                SpecError::new(
                    format!("{pointer}/synthetic"),
                    format!("a synthetic trace needs the landmark '{name}' on the mesh"),
                )
            };
            let torso = TorsoMarkers {
                lpsis: mesh.landmark("LPSIS").ok_or_else(|| err("LPSIS"))?,
                rpsis: mesh.landmark("RPSIS").ok_or_else(|| err("RPSIS"))?,
                t7: mesh.landmark("T7").ok_or_else(|| err("T7"))?,
            };
            let s = synthetic_lean(
                subject,
                &torso,
                synthetic.alpha,
                &synthetic.profile,
                synthetic.noise_mm,
                synthetic.seed,
                unload,
                dynamics,
                &solver(),
                observer,
            )
            .map_err(lean_error)?;
            let mut markers = BTreeMap::new();
            markers.insert(map.lpsis.clone(), s.markers.lpsis);
            markers.insert(map.rpsis.clone(), s.markers.rpsis);
            markers.insert(map.t7.clone(), s.markers.t7);
            markers.insert(map.nipple_left.clone(), s.markers.nipple_left);
            markers.insert(map.nipple_right.clone(), s.markers.nipple_right);
            Ok(MarkerTrace {
                times_s: s.times,
                markers,
            })
        }
        other => Ok(external(other)?),
    }
}

fn subject_of(spec: &SubjectSpec, mesh: Mesh) -> Result<(Subject, Vec<String>), JobError> {
    Ok(spec.to_subject(mesh)?)
}

/// Runs a `dynamic` job.
pub fn run_dynamic(
    spec: &DynamicSpec,
    mesh: Mesh,
    external: &TraceLoader,
    observer: &dyn Observer,
) -> Result<(serde_json::Value, Vec<Blob>), JobError> {
    spec.validate()?;
    let start = std::time::Instant::now();
    let (subject, warnings) = subject_of(&spec.subject, mesh)?;
    let prepared = subject
        .prepare(spec.alpha, &spec.unload, &solver(), observer)
        .map_err(lean_error)?;
    let base = serde_json::json!({
        "kind": "dynamic",
        "alpha": spec.alpha,
        "tets": subject.model.mesh.n_tets(),
        "nodes": subject.model.mesh.n_nodes(),
        "unload": prepared.unload,
        "warnings": warnings,
    });
    let (motion_report, (curve, csv)) = match &spec.motion {
        MotionSpec::Walking { trace, markers } => {
            let t = resolve(
                trace,
                "/motion/walking/trace",
                &subject,
                markers,
                external,
                observer,
                &spec.unload,
                &spec.dynamics,
            )?;
            let w = t.walking(markers)?;
            let r = simulate_walking(
                &subject,
                &prepared,
                &w,
                spec.filter_window,
                &spec.dynamics,
                observer,
            )
            .map_err(lean_error)?;
            let col = |v: &[[f64; 3]], k: usize| v.iter().map(|p| p[k]).collect::<Vec<_>>();
            let fem = &r.nipple_fem_displacement_mm;
            let clav = &r.clavicle_displacement_mm;
            let mut cols: Vec<(&str, Vec<f64>)> = vec![
                ("t_s", r.times.clone()),
                ("clavicle_x_mm", col(clav, 0)),
                ("clavicle_y_mm", col(clav, 1)),
                ("clavicle_z_mm", col(clav, 2)),
                ("nipple_fem_x_mm", col(fem, 0)),
                ("nipple_fem_y_mm", col(fem, 1)),
                ("nipple_fem_z_mm", col(fem, 2)),
            ];
            if let Some(e) = &r.nipple_exp_displacement_mm {
                cols.push(("nipple_exp_x_mm", col(e, 0)));
                cols.push(("nipple_exp_y_mm", col(e, 1)));
                cols.push(("nipple_exp_z_mm", col(e, 2)));
            }
            let refs: Vec<(&str, &[f64])> = cols.iter().map(|(n, v)| (*n, v.as_slice())).collect();
            (
                serde_json::json!({"motion": "walking", "walking": r}),
                ("walking.csv", write_curves_csv(&refs)),
            )
        }
        MotionSpec::Lean { trace, markers } => {
            let t = resolve(
                trace,
                "/motion/lean/trace",
                &subject,
                markers,
                external,
                observer,
                &spec.unload,
                &spec.dynamics,
            )?;
            let lm = t.lean_markers(markers)?;
            let p = process_lean(&t.times_s, &lm, spec.filter_window)
                .map_err(|e| SpecError::new("/motion/lean/trace", e.to_string()))?;
            let r = lean_motion(
                &subject,
                &prepared,
                spec,
                p.times.clone(),
                p.theta_deg.clone(),
                Some(p),
                observer,
            )?;
            (r.0, ("nipple_distance.csv", r.1))
        }
        MotionSpec::LeanProfile(p) => {
            let times = p.times();
            let th = times.iter().map(|&t| p.theta_deg(t)).collect();
            let r = lean_motion(&subject, &prepared, spec, times, th, None, observer)?;
            (r.0, ("nipple_distance.csv", r.1))
        }
    };
    let mut report = base;
    if let (Some(obj), Some(m)) = (report.as_object_mut(), motion_report.as_object()) {
        for (k, v) in m {
            obj.insert(k.clone(), v.clone());
        }
        obj.insert(
            "wall_s".into(),
            serde_json::json!(start.elapsed().as_secs_f64()),
        );
    }
    if let Some(obj) = report.as_object_mut() {
        obj.insert(
            "curves".into(),
            serde_json::json!([curve.trim_end_matches(".csv")]),
        );
    }
    Ok((report, vec![(curve, "text/csv", csv.into_bytes())]))
}

#[allow(clippy::too_many_arguments)]
fn lean_motion(
    subject: &Subject,
    prepared: &crate::study::lean::Prepared,
    spec: &DynamicSpec,
    times: Vec<f64>,
    theta: Vec<f64>,
    exp: Option<crate::study::trace_processing::ProcessedLean>,
    observer: &dyn Observer,
) -> Result<(serde_json::Value, String), JobError> {
    let h = subject
        .dynamic_lean(
            prepared,
            &times,
            &theta,
            &spec.dynamics,
            &solver(),
            observer,
        )
        .map_err(lean_error)?;
    let l0 = h.nipples[0].distance_mm;
    let distance: Vec<f64> = times.iter().map(|&t| h.at(t).distance_mm).collect();
    let dl: Vec<f64> = distance
        .iter()
        .map(|&l| nipple_distance_change_pct(l, l0))
        .collect();
    let mut cols: Vec<(&str, Vec<f64>)> = vec![
        ("t_s", times.clone()),
        ("theta_deg", theta.clone()),
        ("nipple_distance_mm", distance.clone()),
        ("dl_fem_pct", dl.clone()),
    ];
    if let Some(p) = &exp {
        cols.push(("dl_exp_pct", p.dl_pct.clone()));
    }
    let refs: Vec<(&str, &[f64])> = cols.iter().map(|(n, v)| (*n, v.as_slice())).collect();
    let csv = write_curves_csv(&refs);
    Ok((
        serde_json::json!({
            "motion": "lean",
            "times_s": times,
            "theta_deg": theta,
            "nipple_distance_mm": distance,
            "dl_fem_pct": dl,
            "experiment": exp,
            "nipples": h.nipples,
            "steps": h.steps,
            "newton_iterations": h.newton_iterations,
            "factorizations": h.factorizations,
            "solve_s": h.wall_s,
            "timings": h.timings,
        }),
        csv,
    ))
}

/// Runs a `calibrate` job.
pub fn run_calibrate(
    spec: &CalibrateSpec,
    mesh: Mesh,
    external: &TraceLoader,
    observer: &dyn Observer,
) -> Result<(serde_json::Value, Vec<Blob>), JobError> {
    spec.validate()?;
    let (subject, warnings) = subject_of(&spec.subject, mesh)?;
    let s = &spec.settings;
    let trace = resolve(
        &spec.trace,
        "/trace",
        &subject,
        &spec.markers,
        external,
        observer,
        &s.unload,
        &s.dynamics,
    )?;
    let lm = trace.lean_markers(&spec.markers)?;
    let lean = process_lean(&trace.times_s, &lm, s.filter_window)
        .map_err(|e| SpecError::new("/trace", e.to_string()))?;
    let mut report =
        calibrate(&subject, &lean, s, &solver(), observer).map_err(calibration_error)?;
    report.warnings.extend(warnings);
    let mut blobs = Vec::new();
    // RMSE per alpha (Table 3) and dL curves (Fig. 7/8).
    let alphas: Vec<f64> = report.refinement.iter().map(|e| e.alpha).collect();
    let eq19: Vec<f64> = report.refinement.iter().map(|e| e.rmse.eq19_pct).collect();
    let rms: Vec<f64> = report
        .refinement
        .iter()
        .map(|e| e.rmse.root_mean_square_pct)
        .collect();
    let traj: Vec<f64> = report
        .refinement
        .iter()
        .map(|e| e.trajectory_rms_mm)
        .collect();
    // the noise floor of each objective: what an exact model scores against noisy data
    let floor = |o: Objective| -> Vec<f64> {
        let v = report
            .uncertainty_by_objective
            .iter()
            .find(|u| u.objective == o)
            .map_or(f64::NAN, |u| u.objective_noise_floor);
        vec![v; alphas.len()]
    };
    let (f_dl, f_tr) = (
        floor(Objective::NippleDistance),
        floor(Objective::Trajectories),
    );
    blobs.push((
        "rmse.csv",
        "text/csv",
        write_curves_csv(&[
            ("alpha", &alphas),
            ("rmse_eq19_pct", &eq19),
            ("rmse_rms_pct", &rms),
            ("eq19_noise_floor_pct", &f_dl),
            ("trajectory_rms_mm", &traj),
            ("trajectory_noise_floor_mm", &f_tr),
        ])
        .into_bytes(),
    ));
    let names: Vec<String> = report
        .refinement
        .iter()
        .map(|e| format!("dl_fem_alpha_{:.2}_pct", e.alpha))
        .collect();
    let mut cols: Vec<(&str, &[f64])> = vec![
        ("theta_deg", &report.experiment.grid_deg),
        ("dl_exp_pct", &report.experiment.dl_exp_pct),
    ];
    for (n, e) in names.iter().zip(&report.refinement) {
        cols.push((n.as_str(), &e.dl_fem_pct));
    }
    blobs.push((
        "dl_curves.csv",
        "text/csv",
        write_curves_csv(&cols).into_bytes(),
    ));
    // Body-frame nipple trajectories: measured and at the best alpha.
    if let Some(best) = report
        .refinement
        .iter()
        .find(|e| (e.alpha - report.best_alpha).abs() < 1e-12)
    {
        const AXES: [&str; 6] = [
            "left_x", "left_y", "left_z", "right_x", "right_y", "right_z",
        ];
        let col = |rows: &[[f64; 6]], k: usize| -> Vec<f64> { rows.iter().map(|r| r[k]).collect() };
        let mut data: Vec<(String, Vec<f64>)> =
            vec![("t_s".into(), report.experiment.lean_times_s.clone())];
        for (k, a) in AXES.iter().enumerate() {
            data.push((
                format!("exp_{a}_mm"),
                col(&report.experiment.nipple_body_mm, k),
            ));
        }
        for (k, a) in AXES.iter().enumerate() {
            data.push((format!("fem_{a}_mm"), col(&best.body_mm, k)));
        }
        let refs: Vec<(&str, &[f64])> = data
            .iter()
            .map(|(n, v)| (n.as_str(), v.as_slice()))
            .collect();
        blobs.push((
            "trajectories.csv",
            "text/csv",
            write_curves_csv(&refs).into_bytes(),
        ));
    }
    let mut value = serde_json::to_value(&report).map_err(|e| JobError::Study(e.to_string()))?;
    if let Some(w) = &spec.walking {
        let t = resolve(
            &w.trace,
            "/walking/trace",
            &subject,
            &w.markers,
            external,
            observer,
            &s.unload,
            &s.dynamics,
        )?;
        let wt = t.walking(&w.markers)?;
        let prepared = subject
            .prepare(report.best_alpha, &s.unload, &solver(), observer)
            .map_err(lean_error)?;
        let r = simulate_walking(
            &subject,
            &prepared,
            &wt,
            s.filter_window,
            &s.dynamics,
            observer,
        )
        .map_err(lean_error)?;
        if let Some(obj) = value.as_object_mut() {
            obj.insert(
                "walking".into(),
                serde_json::to_value(&r).map_err(|e| JobError::Study(e.to_string()))?,
            );
        }
    }
    if let Some(obj) = value.as_object_mut() {
        obj.insert("kind".into(), serde_json::json!("calibrate"));
        obj.insert(
            "curves".into(),
            serde_json::json!(["rmse", "dl_curves", "trajectories"]),
        );
    }
    Ok((value, blobs))
}
