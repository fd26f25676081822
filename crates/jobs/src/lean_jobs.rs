//! The `dynamic` and `calibrate` kinds compiled and run: the subject built once, the recorded
//! traces resolved and processed once (a synthetic trace is made by the model when the job
//! runs), then the study, laid out as a typed report and curve files.

use crate::artifacts::Artifact;
use crate::inputs::Inputs;
use crate::lean_report::{CalibrateReport, DynamicReport, LeanReport, MotionReport};
use crate::lean_spec::{
    CalibrateSpec, DynamicSpec, MarkerMap, MotionSpec, SubjectSpec, WalkingSpec,
};
use crate::marker_trace::MarkerTrace;
use crate::outcome::{facts, JobOutput, PlanFacts, Report, RunError};
use crate::source::{SyntheticSpec, TraceSource};
use crate::spec_error::SpecError;
use mammasim_fe::mesh::Mesh;
use mammasim_fe::solver::{Observer, StaticOptions};
use mammasim_io::curves::write_curves_csv;
use mammasim_study::calibrate::{
    calibrate, calibrate_with, evaluate, CalibrationError, CalibrationReport, Dispatch,
    EvaluationTask, LeanWire, OutcomeWire,
};
use mammasim_study::lean::{DynamicsSettings, LeanError, Prepared, Subject};
use mammasim_study::trace_processing::{
    nipple_distance_change_pct, process_lean, LeanMarkers, ProcessedLean,
};
use mammasim_study::twin::{synthetic_lean, TorsoMarkers};
use mammasim_study::uncertainty::Objective;
use mammasim_study::unloaded::UnloadOptions;
use mammasim_study::walking::{simulate_walking, WalkingReport, WalkingTrace};

/// Load steps of the static solves inside a lean study (scan posture, unloading).
const LEAN_STATIC_STEPS: usize = 4;

fn solver() -> StaticOptions {
    StaticOptions {
        steps: LEAN_STATIC_STEPS,
        ..Default::default()
    }
}

pub(crate) fn lean_error(e: LeanError) -> RunError {
    if e.is_cancelled() {
        RunError::Cancelled
    } else {
        RunError::Failed(e.to_string())
    }
}

fn calibration_error(e: CalibrationError) -> RunError {
    match e {
        CalibrationError::Lean(l) => lean_error(l),
        CalibrationError::Trace(t) => RunError::Invalid(SpecError::new("/trace", t.to_string())),
        CalibrationError::Cancelled => RunError::Cancelled,
        e => RunError::Failed(e.to_string()),
    }
}

fn invalid(e: SpecError) -> RunError {
    RunError::Invalid(e)
}

/// A trace as compile leaves it: recorded (resolved and checked) or to be synthesized.
#[derive(Clone)]
enum TraceData {
    Recorded(MarkerTrace),
    Synthetic(SyntheticSpec),
}

fn resolve_trace(
    inputs: &dyn Inputs,
    source: &TraceSource,
    pointer: &str,
) -> Result<TraceData, SpecError> {
    match source {
        TraceSource::Synthetic { synthetic } => Ok(TraceData::Synthetic(synthetic.clone())),
        other => Ok(TraceData::Recorded(inputs.trace(other, pointer)?)),
    }
}

/// The subject of a lean or walking study on its resolved mesh.
fn subject(inputs: &dyn Inputs, spec: &SubjectSpec) -> Result<(Subject, Vec<String>), SpecError> {
    let mesh: Mesh = inputs.mesh(&spec.mesh, "/subject/mesh")?;
    spec.to_subject(mesh)
}

/// The lean markers of a synthetic trace: the model at the trace's alpha, noised.
fn synthesize(
    subject: &Subject,
    synthetic: &SyntheticSpec,
    pointer: &str,
    unload: &UnloadOptions,
    dynamics: &DynamicsSettings,
    observer: &dyn Observer,
) -> Result<(Vec<f64>, LeanMarkers), RunError> {
    let mesh = &subject.model.mesh;
    let err = |name: &str| {
        RunError::Invalid(SpecError::new(
            format!("{pointer}/synthetic"),
            format!("a synthetic trace needs the landmark '{name}' on the mesh"),
        ))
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
    Ok((s.times, s.markers))
}

/// The processed lean of a trace: at compile for a recorded one, at run for a synthetic one.
#[derive(Clone)]
enum LeanData {
    Processed(Box<ProcessedLean>),
    Synthetic(SyntheticSpec),
}

fn lean_data(
    trace: TraceData,
    map: &MarkerMap,
    trace_at: &str,
    markers_at: &str,
    window: usize,
) -> Result<LeanData, SpecError> {
    match trace {
        TraceData::Synthetic(s) => Ok(LeanData::Synthetic(s)),
        TraceData::Recorded(t) => {
            let lm = t.lean_markers(map, markers_at)?;
            let p = process_lean(&t.times_s, &lm, window)
                .map_err(|e| SpecError::new(trace_at, e.to_string()))?;
            Ok(LeanData::Processed(Box::new(p)))
        }
    }
}

impl LeanData {
    #[allow(clippy::too_many_arguments)]
    fn processed(
        self,
        subject: &Subject,
        trace_at: &str,
        window: usize,
        unload: &UnloadOptions,
        dynamics: &DynamicsSettings,
        observer: &dyn Observer,
    ) -> Result<ProcessedLean, RunError> {
        match self {
            LeanData::Processed(p) => Ok(*p),
            LeanData::Synthetic(s) => {
                let (times, lm) = synthesize(subject, &s, trace_at, unload, dynamics, observer)?;
                process_lean(&times, &lm, window)
                    .map_err(|e| invalid(SpecError::new(trace_at, e.to_string())))
            }
        }
    }
}

/// The walking drive of `spec` (its trace and markers under `at`, e.g. `/motion/walking`).
pub(crate) fn walking_trace(
    inputs: &dyn Inputs,
    spec: &WalkingSpec,
    at: &str,
) -> Result<WalkingTrace, SpecError> {
    let trace_at = format!("{at}/trace");
    let t = resolve_trace(inputs, &spec.trace, &trace_at)?;
    walking_data(t, &spec.markers, &trace_at, &format!("{at}/markers"))
}

/// A walking drive: the clavicle track (and a measured nipple) of a recorded trace.
fn walking_data(
    trace: TraceData,
    map: &MarkerMap,
    trace_at: &str,
    markers_at: &str,
) -> Result<WalkingTrace, SpecError> {
    match trace {
        TraceData::Recorded(t) => t.walking(map, markers_at),
        TraceData::Synthetic(_) => Err(SpecError::new(
            format!("{trace_at}/synthetic"),
            "a synthetic trace is a lean; walking needs a recorded clavicle track",
        )),
    }
}

// ---------------------------------------------------------------------------------------
// dynamic

enum Drive {
    Lean(LeanData),
    Walking(WalkingTrace),
    Profile,
}

pub(crate) struct DynamicPlan {
    subject: Subject,
    warnings: Vec<String>,
    spec: DynamicSpec,
    drive: Drive,
}

impl DynamicSpec {
    pub(crate) fn compile(
        &self,
        inputs: &dyn Inputs,
    ) -> Result<(DynamicPlan, PlanFacts), SpecError> {
        self.check()?;
        let (subject, warnings) = subject(inputs, &self.subject)?;
        let drive = match &self.motion {
            MotionSpec::LeanProfile(_) => Drive::Profile,
            MotionSpec::Lean { trace, markers } => {
                let t = resolve_trace(inputs, trace, "/motion/lean/trace")?;
                Drive::Lean(lean_data(
                    t,
                    markers,
                    "/motion/lean/trace",
                    "/motion/lean/markers",
                    self.filter_window,
                )?)
            }
            MotionSpec::Walking { trace, markers } => {
                let t = resolve_trace(inputs, trace, "/motion/walking/trace")?;
                Drive::Walking(walking_data(
                    t,
                    markers,
                    "/motion/walking/trace",
                    "/motion/walking/markers",
                )?)
            }
        };
        let facts = facts("dynamic", &subject.model, &warnings);
        Ok((
            DynamicPlan {
                subject,
                warnings,
                spec: self.clone(),
                drive,
            },
            facts,
        ))
    }
}

impl DynamicPlan {
    pub(crate) fn run(self, observer: &dyn Observer) -> Result<JobOutput, RunError> {
        let start = std::time::Instant::now();
        let DynamicPlan {
            subject,
            warnings,
            spec,
            drive,
        } = self;
        let prepared = subject
            .prepare(spec.alpha, &spec.unload, &solver(), observer)
            .map_err(lean_error)?;
        let (motion, artifact) = match drive {
            Drive::Walking(w) => {
                let r = simulate_walking(
                    &subject,
                    &prepared,
                    &w,
                    spec.filter_window,
                    &spec.dynamics,
                    observer,
                )
                .map_err(lean_error)?;
                let csv = walking_csv(&r);
                (
                    MotionReport::Walking { walking: r },
                    Artifact::csv("walking.csv", csv),
                )
            }
            Drive::Lean(data) => {
                let p = data.processed(
                    &subject,
                    "/motion/lean/trace",
                    spec.filter_window,
                    &spec.unload,
                    &spec.dynamics,
                    observer,
                )?;
                let (times, theta) = (p.times.clone(), p.theta_deg.clone());
                lean_motion(&subject, &prepared, &spec, times, theta, Some(p), observer)?
            }
            Drive::Profile => {
                let MotionSpec::LeanProfile(profile) = &spec.motion else {
                    return Err(RunError::Failed(
                        "internal: a profile drive without its profile".into(),
                    ));
                };
                let times = profile.times();
                let theta = times.iter().map(|&t| profile.theta_deg(t)).collect();
                lean_motion(&subject, &prepared, &spec, times, theta, None, observer)?
            }
        };
        let report = DynamicReport {
            alpha: spec.alpha,
            tets: subject.model.mesh.n_tets(),
            nodes: subject.model.mesh.n_nodes(),
            unload: prepared.unload.clone(),
            warnings,
            motion,
            wall_s: start.elapsed().as_secs_f64(),
        };
        Ok(JobOutput {
            kind: "dynamic",
            report: Report::Dynamic(report),
            artifacts: vec![artifact],
        })
    }
}

fn walking_csv(r: &WalkingReport) -> String {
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
    write_curves_csv(&refs)
}

fn lean_motion(
    subject: &Subject,
    prepared: &Prepared,
    spec: &DynamicSpec,
    times: Vec<f64>,
    theta: Vec<f64>,
    exp: Option<ProcessedLean>,
    observer: &dyn Observer,
) -> Result<(MotionReport, Artifact), RunError> {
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
    let mut cols: Vec<(&str, &[f64])> = vec![
        ("t_s", &times),
        ("theta_deg", &theta),
        ("nipple_distance_mm", &distance),
        ("dl_fem_pct", &dl),
    ];
    if let Some(p) = &exp {
        cols.push(("dl_exp_pct", &p.dl_pct));
    }
    let csv = write_curves_csv(&cols);
    let report = LeanReport {
        times_s: times,
        theta_deg: theta,
        nipple_distance_mm: distance,
        dl_fem_pct: dl,
        experiment: exp,
        nipples: h.nipples,
        steps: h.steps,
        newton_iterations: h.newton_iterations,
        factorizations: h.factorizations,
        solve_s: h.wall_s,
        timings: h.timings,
    };
    Ok((
        MotionReport::Lean(Box::new(report)),
        Artifact::csv("nipple_distance.csv", csv),
    ))
}

// ---------------------------------------------------------------------------------------
// calibrate

pub(crate) struct CalibratePlan {
    subject: Subject,
    warnings: Vec<String>,
    spec: CalibrateSpec,
    lean: LeanData,
    walking: Option<WalkingTrace>,
}

impl CalibrateSpec {
    pub(crate) fn compile(
        &self,
        inputs: &dyn Inputs,
    ) -> Result<(CalibratePlan, PlanFacts), SpecError> {
        self.check()?;
        let (subject, warnings) = subject(inputs, &self.subject)?;
        let t = resolve_trace(inputs, &self.trace, "/trace")?;
        let lean = lean_data(
            t,
            &self.markers,
            "/trace",
            "/markers",
            self.settings.filter_window,
        )?;
        let walking = match &self.walking {
            Some(w) => {
                let t = resolve_trace(inputs, &w.trace, "/walking/trace")?;
                Some(walking_data(
                    t,
                    &w.markers,
                    "/walking/trace",
                    "/walking/markers",
                )?)
            }
            None => None,
        };
        let facts = facts("calibrate", &subject.model, &warnings);
        Ok((
            CalibratePlan {
                subject,
                warnings,
                spec: self.clone(),
                lean,
                walking,
            },
            facts,
        ))
    }
}

impl CalibratePlan {
    /// Runs the calibration, its evaluations here (`fan_out` None) or handed to `fan_out`.
    pub(crate) fn run(
        self,
        observer: &dyn Observer,
        fan_out: Option<&dyn FanOut>,
    ) -> Result<JobOutput, RunError> {
        let CalibratePlan {
            subject,
            warnings,
            spec,
            lean,
            walking,
        } = self;
        let s = &spec.settings;
        let lean = lean.processed(
            &subject,
            "/trace",
            s.filter_window,
            &s.unload,
            &s.dynamics,
            observer,
        )?;
        let mut report = match fan_out {
            None => calibrate(&subject, &lean, s, &solver(), observer),
            Some(f) => {
                let dispatch = f.dispatcher(&LeanWire::of(&lean))?;
                calibrate_with(&subject, &lean, s, &solver(), observer, dispatch.as_ref())
            }
        }
        .map_err(calibration_error)?;
        report.warnings.extend(warnings);
        let artifacts = calibration_curves(&report);
        let walking = match walking {
            Some(w) => {
                let prepared = subject
                    .prepare(report.best_alpha, &s.unload, &solver(), observer)
                    .map_err(lean_error)?;
                Some(
                    simulate_walking(
                        &subject,
                        &prepared,
                        &w,
                        s.filter_window,
                        &s.dynamics,
                        observer,
                    )
                    .map_err(lean_error)?,
                )
            }
            None => None,
        };
        Ok(JobOutput {
            kind: "calibrate",
            report: Report::Calibrate(CalibrateReport {
                calibration: report,
                walking,
            }),
            artifacts,
        })
    }
}

/// RMSE per alpha (Table 3), the dL curves (Figs. 7–8) and the body-frame nipple trajectories
/// measured and at the best alpha.
fn calibration_curves(report: &CalibrationReport) -> Vec<Artifact> {
    let mut out = Vec::new();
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
    out.push(Artifact::csv(
        "rmse.csv",
        write_curves_csv(&[
            ("alpha", &alphas),
            ("rmse_eq19_pct", &eq19),
            ("rmse_rms_pct", &rms),
            ("eq19_noise_floor_pct", &f_dl),
            ("trajectory_rms_mm", &traj),
            ("trajectory_noise_floor_mm", &f_tr),
        ]),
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
    out.push(Artifact::csv("dl_curves.csv", write_curves_csv(&cols)));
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
        out.push(Artifact::csv("trajectories.csv", write_curves_csv(&refs)));
    }
    out
}

/// Where a job's independent evaluations run when they may leave this process: a job queue
/// whose workers claim them as child tasks (the service).
pub trait FanOut {
    /// The dispatcher of a calibration whose evaluations receive the trace as `lean`.
    fn dispatcher<'a>(&'a self, lean: &LeanWire) -> Result<Box<dyn Dispatch + 'a>, RunError>;
}

impl CalibratePlan {
    /// One evaluation of this calibration, as a child task runs it: `task` (the JSON of an
    /// [`EvaluationTask`]) on the trace `lean` (the JSON of a [`LeanWire`]) that its parent
    /// stored; the outcome as the JSON of an [`OutcomeWire`].
    pub(crate) fn evaluate(
        &self,
        lean: &str,
        task: &str,
        observer: &dyn Observer,
    ) -> Result<String, RunError> {
        let bad = |what: &str, e: serde_json::Error| RunError::Failed(format!("{what}: {e}"));
        let lean: LeanWire = serde_json::from_str(lean).map_err(|e| bad("the stored trace", e))?;
        let task: EvaluationTask =
            serde_json::from_str(task).map_err(|e| bad("the evaluation task", e))?;
        let lean = lean.processed().map_err(calibration_error)?;
        let outcome = evaluate(
            &self.subject,
            &lean,
            &self.spec.settings,
            &solver(),
            task,
            observer,
        )
        .map_err(calibration_error)?;
        serde_json::to_string(&OutcomeWire::from(&outcome))
            .map_err(|e| bad("the evaluation's outcome", e))
    }
}
