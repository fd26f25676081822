//! In-vivo calibration of seed 000 (§3, Figs. 4–5): find the compensation factor `alpha`
//! (coefficients = initial / alpha) for which the simulated change in nipple distance
//! matches the motion capture of a forward lean.
//!
//! 1. **Static stage** (§3.1): golden-section search (or Brent) of `|f(alpha)|`, Eq. 6,
//!    `f = (dL_exp - dL_fem) / dL_exp`, with dL (Eq. 5) between the initial upright posture
//!    and the end posture, each a static solve on the unloaded model with rotated gravity.
//! 2. **Dynamic stage** (§3.2): fixed steps (Eq. 7) over the bracket the static stage found
//!    (rounded outward to the step), each a dynamic lean driven by the filtered angle
//!    history; the relative RMSE of dL over the angle grid, Eq. 19 as written and as the
//!    usual root mean square, both reported; the smallest (Eq. 19) wins.
//!
//! 3. **Uncertainty** ([`super::uncertainty`]): for the paper's objective and for the 3D
//!    nipple trajectories, the sensitivity of the fitted curve to alpha, the marker noise of
//!    the trace, a bootstrap confidence interval and an `identifiable` flag. The objective
//!    that picks `best_alpha` is `settings.objective`, or by default the one whose interval
//!    is identifiable and narrowest ([`choose_objective`]).
//!
//! When `refinement_interval` is given the static stage is skipped: its only job is to find
//! that interval.
//!
//! Every evaluation is a pure function of the subject, the experiment, the settings and
//! `alpha`, and the points a stage needs at once (two at the start of the golden section,
//! all of the fixed-step stage) are evaluated concurrently when `parallel > 1`; a job
//! queue can fan the same points out to workers.

use super::body_frame::measured_nipple_displacements;
pub use super::calibration_error::CalibrationError;
use super::drive_sensitivity::DriveSensitivity;
pub use super::evaluations::{
    Dispatch, DriveRun, DynamicEvaluation, EvaluationOutcome, EvaluationTask, Evaluator, Here,
    LeanWire, OutcomeWire, StaticEvaluation,
};
use super::field_error::FieldError;
use super::lean::simulated_nipple_displacements;
use super::lean::{DynamicsSettings, Prepared, Subject};
use super::search::{
    fixed_step_points, outward_bracket, Brent, Evaluation, GoldenSection, GssStep, PAPER_RATIO,
};
use super::share::Share;
use super::trace_processing::process_lean;
use super::trace_processing::{
    nipple_distance_change_pct, relative_rmse, resample_on_angle_within, AngleGrid, ProcessedLean,
    TraceProcessingError, ANGLE_TOLERANCE_DEG,
};
use super::uncertainty::{
    assess, estimate_noise, objective_value, Curves, Forward, NoiseEstimate, Objective,
    Uncertainty, UncertaintySettings,
};
use super::unloaded::UnloadOptions;
use mammasim_fe::material::Law;
use mammasim_fe::solver::{Observer, StaticOptions};
use serde::{Deserialize, Serialize};
use std::time::Instant;

#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum SearchMethod {
    /// The paper's golden-section search (ratio 0.618, one point reused per step).
    #[default]
    GoldenSection,
    /// Brent's method (parabolic steps with a golden-section safeguard), to `epsilon`.
    Brent,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct CalibrationSettings {
    /// Initial interval of alpha (paper: [1, 30]).
    pub interval: [f64; 2],
    /// Stop the static search when `|b - a| <= epsilon` (paper: 2).
    pub epsilon: f64,
    pub ratio: f64,
    pub method: SearchMethod,
    /// Fixed step of the dynamic refinement (paper: 0.25).
    pub refinement_step: f64,
    /// Refinement interval; default: the static bracket rounded outward to the step.
    pub refinement_interval: Option<[f64; 2]>,
    /// Skip the dynamic stage (static calibration only).
    pub static_only: bool,
    /// Angle grid of the RMSE (paper: 1.87–45 degrees by 0.1, 432 points); clipped to the
    /// range the trace covers.
    pub angle_grid: AngleGrid,
    /// Moving-average window M of Eq. 18 (paper: 5).
    pub filter_window: usize,
    /// Grid points with |dL_exp| below this fraction of its largest magnitude are left out
    /// of the relative RMSE (the relative error is undefined where dL_exp is near zero, at
    /// the start of the lean).
    pub exclude_below_fraction: f64,
    pub unload: UnloadOptions,
    pub dynamics: DynamicsSettings,
    /// Evaluations of one stage run concurrently (threads), at most this many.
    pub parallel: usize,
    /// What picks `best_alpha` in the fixed-step stage: one objective, or none (the
    /// default): the one whose confidence interval is identifiable and narrowest
    /// ([`choose_objective`]).
    pub objective: Option<Objective>,
    /// Bootstrap of the confidence interval of alpha.
    pub uncertainty: UncertaintySettings,
}

impl Default for CalibrationSettings {
    fn default() -> Self {
        Self {
            interval: [1.0, 30.0],
            epsilon: 2.0,
            ratio: PAPER_RATIO,
            method: SearchMethod::GoldenSection,
            refinement_step: 0.25,
            refinement_interval: None,
            static_only: false,
            angle_grid: AngleGrid::default(),
            filter_window: 5,
            exclude_below_fraction: 0.1,
            unload: UnloadOptions::default(),
            dynamics: DynamicsSettings::default(),
            parallel: 1,
            objective: None,
            uncertainty: UncertaintySettings::default(),
        }
    }
}

impl CalibrationSettings {
    /// Checks every field's range (the dynamics settings too).
    pub fn validate(&self) -> Result<(), FieldError> {
        let [a, b] = self.interval;
        if !(a > 0.0 && b > a && b.is_finite()) {
            return Err(FieldError::new(
                "/interval",
                "need 0 < a < b for the alpha interval",
            ));
        }
        if !(self.epsilon > 0.0 && self.epsilon < b - a) {
            return Err(FieldError::new(
                "/epsilon",
                "epsilon must be > 0 and smaller than the interval",
            ));
        }
        if !(self.ratio > 0.5 && self.ratio < 1.0) {
            return Err(FieldError::new("/ratio", "must be in (0.5, 1)"));
        }
        if self.refinement_step.is_nan()
            || self.refinement_step <= 0.0
            || (b - a) / self.refinement_step > 1000.0
        {
            return Err(FieldError::new(
                "/refinement_step",
                "must be > 0 and give at most 1000 points over the interval",
            ));
        }
        if let Some([ra, rb]) = self.refinement_interval {
            if !(ra > 0.0 && rb > ra && rb.is_finite()) {
                return Err(FieldError::new("/refinement_interval", "need 0 < a < b"));
            }
        }
        self.angle_grid
            .validate()
            .map_err(|e| FieldError::new("/angle_grid", e.to_string()))?;
        if self.filter_window == 0 || self.filter_window > 101 {
            return Err(FieldError::new("/filter_window", "must be in 1..=101"));
        }
        if !(0.0..1.0).contains(&self.exclude_below_fraction) {
            return Err(FieldError::new(
                "/exclude_below_fraction",
                "must be in [0, 1)",
            ));
        }
        if self.parallel == 0 || self.parallel > 64 {
            return Err(FieldError::new("/parallel", "must be in 1..=64"));
        }
        let u = &self.uncertainty;
        if u.draws > 10_000 {
            return Err(FieldError::new(
                "/uncertainty/draws",
                "must be at most 10000",
            ));
        }
        if u.drive_draws > 64 {
            return Err(FieldError::new(
                "/uncertainty/drive_draws",
                "must be at most 64",
            ));
        }
        if !(u.confidence > 0.0 && u.confidence < 1.0) {
            return Err(FieldError::new(
                "/uncertainty/confidence",
                "must be in (0, 1)",
            ));
        }
        self.unload.validate().map_err(|e| e.within("/unload"))?;
        self.dynamics.validate().map_err(|e| e.within("/dynamics"))
    }
}

/// The experiment as the calibration sees it (Fig. 7/8 "Exp" curves).
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct ExperimentSummary {
    pub frames: usize,
    pub filter_window: usize,
    pub gaps_filled: usize,
    pub l0_mm: f64,
    /// Angle grid actually used (degrees) and dL_exp on it (percent).
    pub grid_deg: Vec<f64>,
    pub dl_exp_pct: Vec<f64>,
    /// Postures of the static stage: initial and end angle (degrees).
    pub static_angles_deg: [f64; 2],
    pub dl_exp_static_pct: f64,
    /// Time span of the lean phase driven in the dynamic stage, s.
    pub lean_phase_s: [f64; 2],
    /// Frame times of the lean phase, s, and both nipples' measured body-frame displacement
    /// (left x, y, z, right x, y, z; mm) at them.
    pub lean_times_s: Vec<f64>,
    pub nipple_body_mm: Vec<[f64; 6]>,
}

/// Mooney–Rivlin (or neo-Hookean) coefficients of a calibrated region, kPa.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct CalibratedMaterial {
    pub region: String,
    pub c10_kpa: f64,
    pub c01_kpa: f64,
    pub c11_kpa: f64,
    pub c20_kpa: f64,
    pub c02_kpa: f64,
    pub bulk_modulus_kpa: f64,
}

/// One re-simulation under a re-noised drive against the linearized effect of that drive
/// ([`super::drive_sensitivity`]): RMS of the simulated change and of its misfit.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct DriveCheck {
    /// RMS change of dL on the angle grid, percent points.
    pub dl_change_pct: f64,
    /// RMS of the linearized minus the simulated change of dL, percent points.
    pub dl_misfit_pct: f64,
    /// RMS change of the body-frame trajectories, mm.
    pub trajectories_change_mm: f64,
    /// RMS of the linearized minus the simulated change of the trajectories, mm.
    pub trajectories_misfit_mm: f64,
}

#[derive(Debug, Clone, Default, Serialize, schemars::JsonSchema)]
pub struct CalibrationTimings {
    pub static_stage_s: f64,
    pub dynamic_stage_s: f64,
    /// The simulations that check the linearized drive-noise effect.
    pub drive_noise_s: f64,
    pub total_s: f64,
}

#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct CalibrationReport {
    pub experiment: ExperimentSummary,
    pub method: SearchMethod,
    /// Table 2: the static search step by step.
    pub gssm_steps: Vec<GssStep>,
    pub static_evaluations: Vec<StaticEvaluation>,
    pub static_interval: [f64; 2],
    pub static_best_alpha: f64,
    pub refinement_interval: Option<[f64; 2]>,
    /// Table 3: RMSE per alpha of the dynamic refinement.
    pub refinement: Vec<DynamicEvaluation>,
    pub best_alpha: f64,
    /// The stage and objective that chose `best_alpha`, and why that objective.
    pub best_from: String,
    /// The refinement's best alpha under every objective (the paper's Eq. 19 is
    /// `nipple_distance`), whichever chose `best_alpha`.
    pub best_alpha_by_objective: Vec<ObjectiveBest>,
    pub best_materials: Vec<CalibratedMaterial>,
    /// The objective that chose `best_alpha`.
    pub objective: Objective,
    /// Marker noise estimated from the trace.
    pub noise: NoiseEstimate,
    /// The uncertainty of alpha under the chosen objective (none without a refinement of at
    /// least three points).
    pub uncertainty: Option<Uncertainty>,
    /// False when the interval is wider than the refinement step or reaches the ends of the
    /// refined range.
    pub identifiable: Option<bool>,
    /// The uncertainty under every objective, from the same simulations.
    pub uncertainty_by_objective: Vec<Uncertainty>,
    /// How the simulated curves at `best_alpha` move with the drive, for re-assessing other
    /// trials of the same motion with [`alpha_uncertainty`].
    #[serde(skip)]
    pub drive: DriveSensitivity,
    /// The linearized drive effect against full re-simulations under re-noised drives (one
    /// per `uncertainty.drive_draws`).
    pub drive_checks: Vec<DriveCheck>,
    pub timings: CalibrationTimings,
    pub warnings: Vec<String>,
}

/// An evaluation's value under `objective` (smaller is better).
fn score(objective: Objective, e: &DynamicEvaluation) -> f64 {
    match objective {
        Objective::NippleDistance => e.rmse.eq19_pct,
        Objective::Trajectories => e.trajectory_rms_mm,
    }
}

/// The refinement's evaluation with the best value under `objective`.
fn best_under(
    refinement: &[DynamicEvaluation],
    objective: Objective,
) -> Option<&DynamicEvaluation> {
    refinement
        .iter()
        .min_by(|p, q| score(objective, p).total_cmp(&score(objective, q)))
}

/// The best alpha of the refinement under one objective.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct ObjectiveBest {
    pub objective: Objective,
    pub alpha: f64,
    /// The objective's value there (`nipple_distance`: percent; `trajectories`: mm).
    pub value: f64,
}

/// The objective that can tell alpha best, and why: of those whose interval is
/// identifiable, the narrowest; when neither is, the narrower of the two.
pub fn choose_objective(by_objective: &[Uncertainty]) -> Option<(Objective, String)> {
    let width = |u: &Uncertainty| u.interval[1] - u.interval[0];
    let describe = |u: &Uncertainty| {
        format!(
            "{} {:.0}% interval [{:.3}, {:.3}]{}",
            u.objective.name(),
            100.0 * u.confidence,
            u.interval[0],
            u.interval[1],
            if u.identifiable {
                ""
            } else {
                ", not identifiable"
            }
        )
    };
    let pick = by_objective
        .iter()
        .filter(|u| u.identifiable)
        .min_by(|a, b| width(a).total_cmp(&width(b)))
        .or_else(|| {
            by_objective
                .iter()
                .min_by(|a, b| width(a).total_cmp(&width(b)))
        })?;
    let others: Vec<String> = by_objective
        .iter()
        .filter(|u| u.objective != pick.objective)
        .map(describe)
        .collect();
    let why = if pick.identifiable {
        "the narrowest identifiable interval"
    } else {
        "no objective identifies alpha; the narrowest interval"
    };
    Some((
        pick.objective,
        format!("{why}: {}; beside {}", describe(pick), others.join("; ")),
    ))
}

/// The experiment's curves prepared once for every evaluation.
struct Experiment<'a> {
    lean: &'a ProcessedLean,
    grid: Vec<f64>,
    dl_grid: Vec<f64>,
    /// Frames of the lean phase (first frame to the first maximum of the angle).
    phase_end: usize,
    static_angles: [f64; 2],
    dl_static: f64,
    exclude_below: f64,
    /// The measured curves the fixed-step stage compares against.
    measured: Curves,
    /// The noise of the trace's markers (the bootstrap's, and a re-noised drive's, size).
    noise: NoiseEstimate,
}

/// The curves of a processed trial on `grid` over frames `0..=phase_end`.
fn measured_curves(
    lean: &ProcessedLean,
    grid: &[f64],
    phase_end: usize,
) -> Result<Curves, TraceProcessingError> {
    let dl_grid =
        resample_on_angle_within(&lean.theta_deg, &lean.dl_pct, grid, ANGLE_TOLERANCE_DEG)?;
    let mut body =
        measured_nipple_displacements(&lean.tracks, lean.filter_window, lean.standing_frames);
    body.truncate(phase_end + 1);
    Ok(Curves { dl_grid, body })
}

fn experiment<'a>(
    lean: &'a ProcessedLean,
    settings: &CalibrationSettings,
    warnings: &mut Vec<String>,
) -> Result<Experiment<'a>, CalibrationError> {
    settings.angle_grid.validate()?;
    let th = &lean.theta_deg;
    let phase_end = th
        .iter()
        .enumerate()
        .fold(
            (0, f64::MIN),
            |(bi, bv), (i, &v)| {
                if v > bv {
                    (i, v)
                } else {
                    (bi, bv)
                }
            },
        )
        .0;
    if phase_end < 2 {
        return Err(CalibrationError::Invalid(
            "the trace has no forward lean: the lean angle never increases".into(),
        ));
    }
    // Range of the monotone lean phase.
    let lo = th[..=phase_end].iter().copied().fold(f64::MAX, f64::min);
    let hi = th[phase_end];
    let g = &settings.angle_grid;
    let from = g.from_deg.max(lo);
    let to = g.to_deg.min(hi);
    if to <= from {
        return Err(CalibrationError::Invalid(format!(
            "the angle grid [{}, {}] deg does not overlap the lean of the trace [{lo:.2}, {hi:.2}] deg",
            g.from_deg, g.to_deg
        )));
    }
    let start = g.from_deg + ((from - g.from_deg) / g.step_deg - 1e-9).ceil() * g.step_deg;
    let grid = AngleGrid {
        from_deg: start,
        to_deg: to,
        step_deg: g.step_deg,
    }
    .points();
    if start > g.from_deg + 1e-9 || to < g.to_deg - 1e-9 {
        warnings.push(format!(
            "angle grid clipped to the lean the trace covers: {:.2}–{:.2} deg ({} points)",
            grid[0],
            grid[grid.len() - 1],
            grid.len()
        ));
    }
    let measured = measured_curves(lean, &grid, phase_end)?;
    let dl_grid = measured.dl_grid.clone();
    let max_abs = dl_grid.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let end = grid[grid.len() - 1];
    // the upright posture: the mean angle over the standing frames that define L0
    let standing = lean.standing_frames.clamp(1, th.len());
    let upright = th[..standing].iter().sum::<f64>() / standing as f64;
    Ok(Experiment {
        lean,
        noise: estimate_noise(&lean.tracks.named(), lean.standing_frames),
        dl_static: dl_grid[dl_grid.len() - 1],
        static_angles: [upright, end],
        grid,
        dl_grid,
        phase_end,
        exclude_below: settings.exclude_below_fraction * max_abs,
        measured,
    })
}

/// Evaluates one task of a calibration of `subject` on `lean`: the one function that runs an
/// evaluation, in the calibrating process or in a worker elsewhere.
pub fn evaluate(
    subject: &Subject,
    lean: &ProcessedLean,
    settings: &CalibrationSettings,
    solver: &StaticOptions,
    task: EvaluationTask,
    observer: &dyn Observer,
) -> Result<EvaluationOutcome, CalibrationError> {
    let exp = experiment(lean, settings, &mut Vec::new())?;
    evaluate_in(subject, &exp, settings, solver, task, observer)
}

fn evaluate_in(
    subject: &Subject,
    exp: &Experiment,
    settings: &CalibrationSettings,
    solver: &StaticOptions,
    task: EvaluationTask,
    observer: &dyn Observer,
) -> Result<EvaluationOutcome, CalibrationError> {
    Ok(match task {
        EvaluationTask::Static { alpha } => EvaluationOutcome::Static(
            evaluate_static(subject, exp, settings, solver, alpha, observer)?.0,
        ),
        EvaluationTask::Dynamic { alpha } => EvaluationOutcome::Dynamic(Box::new(
            evaluate_dynamic(subject, exp, settings, solver, alpha, observer)?,
        )),
        EvaluationTask::DriveCheck { alpha, draw } => EvaluationOutcome::DriveCheck(
            evaluate_drive_check(subject, exp, settings, solver, alpha, draw, observer)?,
        ),
    })
}

/// The calibrating process's evaluator: every task through [`evaluate_in`] (a drive check on
/// `prepared`, the reference's unloaded subject, when it is at hand), each counted in `share`.
#[derive(Clone, Copy)]
struct Local<'a> {
    subject: &'a Subject,
    exp: &'a Experiment<'a>,
    settings: &'a CalibrationSettings,
    solver: &'a StaticOptions,
    share: &'a Share<'a>,
    prepared: Option<&'a Prepared>,
}

impl Evaluator for Local<'_> {
    fn here(&self, task: EvaluationTask) -> Result<EvaluationOutcome, CalibrationError> {
        let (subject, exp, settings, solver, share) = (
            self.subject,
            self.exp,
            self.settings,
            self.solver,
            self.share,
        );
        let r = match (task, self.prepared) {
            (EvaluationTask::DriveCheck { draw, .. }, Some(p)) => {
                drive_run(subject, exp, settings, solver, p, draw, share)
                    .map(EvaluationOutcome::DriveCheck)
            }
            _ => evaluate_in(subject, exp, settings, solver, task, share),
        };
        share.finish_one();
        r
    }

    fn finished_elsewhere(&self) {
        self.share.finish_elsewhere();
    }
}

/// A stage's outcomes of one kind (a dispatcher returns what it was given to run).
fn of_kind<T>(
    outcomes: Vec<EvaluationOutcome>,
    kind: &str,
    pick: impl Fn(EvaluationOutcome) -> Option<T>,
) -> Result<Vec<T>, CalibrationError> {
    outcomes
        .into_iter()
        .map(|o| {
            pick(o).ok_or_else(|| {
                CalibrationError::Invalid(format!("a {kind} task came back as another kind"))
            })
        })
        .collect()
}

fn statics(outcomes: Vec<EvaluationOutcome>) -> Result<Vec<StaticEvaluation>, CalibrationError> {
    of_kind(outcomes, "static", |o| match o {
        EvaluationOutcome::Static(e) => Some(e),
        _ => None,
    })
}

fn dynamics(outcomes: Vec<EvaluationOutcome>) -> Result<Vec<DynamicEvaluation>, CalibrationError> {
    of_kind(outcomes, "dynamic", |o| match o {
        EvaluationOutcome::Dynamic(e) => Some(*e),
        _ => None,
    })
}

fn drive_runs(outcomes: Vec<EvaluationOutcome>) -> Result<Vec<DriveRun>, CalibrationError> {
    of_kind(outcomes, "drive-check", |o| match o {
        EvaluationOutcome::DriveCheck(r) => Some(r),
        _ => None,
    })
}

/// The static objective at `alpha` (Eq. 6).
fn evaluate_static(
    subject: &Subject,
    exp: &Experiment,
    settings: &CalibrationSettings,
    solver: &StaticOptions,
    alpha: f64,
    observer: &dyn Observer,
) -> Result<(StaticEvaluation, Prepared), CalibrationError> {
    let t0 = Instant::now();
    let prepared = subject.prepare(alpha, &settings.unload, solver, observer)?;
    let (x0, n0) = subject.posture(
        &prepared,
        exp.static_angles[0],
        solver,
        Some(&prepared.scan_state),
        observer,
    )?;
    let (_, ne) = subject.posture(&prepared, exp.static_angles[1], solver, Some(&x0), observer)?;
    let dl_fem = nipple_distance_change_pct(ne.distance_mm, n0.distance_mm);
    let objective = (exp.dl_static - dl_fem) / exp.dl_static;
    tracing::info!(alpha, objective, dl_fem, "static evaluation");
    Ok((
        StaticEvaluation {
            alpha,
            objective,
            dl_fem_pct: dl_fem,
            l0_mm: n0.distance_mm,
            le_mm: ne.distance_mm,
            unload: prepared.unload.clone(),
            wall_s: t0.elapsed().as_secs_f64(),
        },
        prepared,
    ))
}

/// The dynamic lean of `prepared` driven by `theta` (degrees at `times`) and the curves the
/// objectives compare: dL on the grid (resampled on `grid_theta`, the measured angle) and the
/// body-frame trajectories.
#[allow(clippy::too_many_arguments)]
fn simulate_curves(
    subject: &Subject,
    prepared: &Prepared,
    exp: &Experiment,
    times: &[f64],
    theta: &[f64],
    grid_theta: &[f64],
    settings: &CalibrationSettings,
    solver: &StaticOptions,
    observer: &dyn Observer,
) -> Result<(Curves, super::lean::LeanHistory), CalibrationError> {
    let history =
        subject.dynamic_lean(prepared, times, theta, &settings.dynamics, solver, observer)?;
    let l0 = history.nipples[0].distance_mm;
    let dl: Vec<f64> = times
        .iter()
        .map(|&t| nipple_distance_change_pct(history.at(t).distance_mm, l0))
        .collect();
    let dl_grid = resample_on_angle_within(grid_theta, &dl, &exp.grid, ANGLE_TOLERANCE_DEG)?;
    let body = simulated_nipple_displacements(subject, &history, times);
    Ok((Curves { dl_grid, body }, history))
}

/// Adds noise of `sigma` (mm) to every coordinate of the given tracks.
fn perturb(tracks: &mut [&mut Vec<[f64; 3]>], sigma: f64, g: &mut super::twin::Gaussian) {
    for track in tracks.iter_mut() {
        for p in track.iter_mut() {
            for v in p.iter_mut() {
                *v += sigma * g.sample();
            }
        }
    }
}

/// Drive-noise re-simulation `draw` of `prepared` (the subject unloaded at the reference's
/// alpha): the torso markers given fresh noise of the trace's own size, the lean driven and
/// placed by their angles, as a repeated trial would be. A failure on the re-noised drive
/// leaves the draw out; only a cancellation is an error.
fn drive_run(
    subject: &Subject,
    exp: &Experiment,
    settings: &CalibrationSettings,
    solver: &StaticOptions,
    prepared: &Prepared,
    draw: u64,
    observer: &dyn Observer,
) -> Result<DriveRun, CalibrationError> {
    let lean = exp.lean;
    let n = exp.phase_end + 1;
    let seed = settings.uncertainty.seed ^ (0x9e37_79b9 + draw);
    let mut g = super::twin::Gaussian::new(seed);
    let mut t = lean.tracks.clone();
    perturb(
        &mut [&mut t.lpsis, &mut t.rpsis, &mut t.t7],
        exp.noise.sigma_mm,
        &mut g,
    );
    let p = match process_lean(&lean.times, &t.to_markers(), lean.filter_window) {
        Ok(p) => p,
        Err(e) => {
            return Ok(DriveRun::LeftOut {
                reason: e.to_string(),
            })
        }
    };
    let theta = &p.theta_deg[..n];
    match simulate_curves(
        subject,
        prepared,
        exp,
        &lean.times[..n],
        theta,
        theta,
        settings,
        solver,
        observer,
    ) {
        Ok((c, _)) => Ok(DriveRun::Simulated {
            theta_deg: theta.to_vec(),
            dl_grid_pct: c.dl_grid,
            body_mm: c.body,
        }),
        Err(CalibrationError::Lean(e)) if e.is_cancelled() => Err(CalibrationError::Lean(e)),
        Err(e) => Ok(DriveRun::LeftOut {
            reason: e.to_string(),
        }),
    }
}

/// The drive-noise check `task` where no unloaded subject is at hand (another process): the
/// subject unloaded at the task's alpha first.
fn evaluate_drive_check(
    subject: &Subject,
    exp: &Experiment,
    settings: &CalibrationSettings,
    solver: &StaticOptions,
    alpha: f64,
    draw: u64,
    observer: &dyn Observer,
) -> Result<DriveRun, CalibrationError> {
    match subject.prepare(alpha, &settings.unload, solver, observer) {
        Ok(prepared) => drive_run(subject, exp, settings, solver, &prepared, draw, observer),
        Err(e) if e.is_cancelled() => Err(e.into()),
        Err(e) => Ok(DriveRun::LeftOut {
            reason: format!("unloading failed: {e}"),
        }),
    }
}

/// The re-simulations under re-noised drives against the linearized effect of the same
/// drive at `reference` ([`super::drive_sensitivity`]); a draw left out becomes a warning.
fn drive_checks(
    exp: &Experiment,
    reference: &DynamicEvaluation,
    runs: Vec<DriveRun>,
    warnings: &mut Vec<String>,
) -> Vec<DriveCheck> {
    let base = Curves {
        dl_grid: reference.dl_fem_pct.clone(),
        body: reference.body_mm.clone(),
    };
    let mut out = Vec::new();
    for (j, run) in runs.into_iter().enumerate() {
        let (theta, curves) = match run {
            DriveRun::Simulated {
                theta_deg,
                dl_grid_pct,
                body_mm,
            } => (
                theta_deg,
                Curves {
                    dl_grid: dl_grid_pct,
                    body: body_mm,
                },
            ),
            DriveRun::LeftOut { reason } => {
                warnings.push(format!("drive-noise check {j} left out: {reason}"));
                continue;
            }
        };
        let linear = match reference.drive.effect(&theta, &exp.grid) {
            Ok(l) => l,
            Err(e) => {
                warnings.push(format!("drive-noise check {j} left out: {e}"));
                continue;
            }
        };
        let simulated = curves.minus(&base);
        let misfit = linear.minus(&simulated);
        out.push(DriveCheck {
            dl_change_pct: simulated.rms(Objective::NippleDistance),
            dl_misfit_pct: misfit.rms(Objective::NippleDistance),
            trajectories_change_mm: simulated.rms(Objective::Trajectories),
            trajectories_misfit_mm: misfit.rms(Objective::Trajectories),
        });
    }
    out
}

/// The dynamic RMSE at `alpha` (Eq. 19).
fn evaluate_dynamic(
    subject: &Subject,
    exp: &Experiment,
    settings: &CalibrationSettings,
    solver: &StaticOptions,
    alpha: f64,
    observer: &dyn Observer,
) -> Result<DynamicEvaluation, CalibrationError> {
    let t0 = Instant::now();
    let prepared = subject.prepare(alpha, &settings.unload, solver, observer)?;
    let n = exp.phase_end + 1;
    let times = &exp.lean.times[..n];
    let theta = &exp.lean.theta_deg[..n];
    let (fem, history) = simulate_curves(
        subject, &prepared, exp, times, theta, theta, settings, solver, observer,
    )?;
    let dl_grid = fem.dl_grid.clone();
    let drive = DriveSensitivity::of_run(subject, &history, times, theta, &settings.dynamics);
    let rmse = relative_rmse(&exp.dl_grid, &dl_grid, exp.exclude_below)?;
    let trajectory_rms_mm = objective_value(Objective::Trajectories, &exp.measured, &fem, 0.0);
    tracing::info!(
        alpha,
        eq19 = rmse.eq19_pct,
        rms = rmse.root_mean_square_pct,
        "dynamic evaluation"
    );
    Ok(DynamicEvaluation {
        alpha,
        rmse,
        trajectory_rms_mm,
        body_mm: fem.body,
        dl_fem_pct: dl_grid,
        steps: history.steps,
        newton_iterations: history.newton_iterations,
        unload: prepared.unload.clone(),
        wall_s: t0.elapsed().as_secs_f64(),
        prepared: Some(prepared),
        drive,
    })
}

fn materials_at(subject: &Subject, alpha: f64) -> Vec<CalibratedMaterial> {
    let m = subject.model_at(alpha);
    subject
        .scaled_regions
        .iter()
        .filter_map(|&r| {
            let mat = m.materials.get(r)?;
            let (c10, c01, c11, c20, c02) = match mat.law {
                Law::NeoHookean(n) => (n.c10, 0.0, 0.0, 0.0, 0.0),
                Law::MooneyRivlin(mr) => (mr.c10, mr.c01, mr.c11, mr.c20, mr.c02),
            };
            Some(CalibratedMaterial {
                region: m.mesh.regions.get(r).cloned().unwrap_or_default(),
                c10_kpa: c10,
                c01_kpa: c01,
                c11_kpa: c11,
                c20_kpa: c20,
                c02_kpa: c02,
                bulk_modulus_kpa: mat.bulk_modulus,
            })
        })
        .collect()
}

/// Expected number of golden-section evaluations: two plus one per step.
fn golden_evaluations(width: f64, eps: f64, ratio: f64) -> usize {
    let steps = ((eps / width).ln() / ratio.ln()).ceil().max(0.0) as usize;
    steps + 1
}

/// The uncertainty of alpha under every objective for another trial `lean` of the motion
/// `reference` was calibrated on, without new simulations: the trial compared with the
/// reference's simulations over the reference's frames and the grid points both cover, the
/// simulations moved to the trial's drive to first order ([`DriveSensitivity`]).
pub fn alpha_uncertainty(
    lean: &ProcessedLean,
    settings: &CalibrationSettings,
    reference: &CalibrationReport,
) -> Result<(NoiseEstimate, Vec<Uncertainty>), CalibrationError> {
    let mut exp = experiment(lean, settings, &mut Vec::new())?;
    let frames = reference.experiment.lean_times_s.len();
    if frames == 0 || frames > lean.theta_deg.len() {
        return Err(CalibrationError::Invalid(format!(
            "the trial has {} frames, the reference's lean {frames}",
            lean.theta_deg.len()
        )));
    }
    let grid = &reference.experiment.grid_deg;
    let (lo, hi) = (exp.grid[0] - 1e-9, exp.grid[exp.grid.len() - 1] + 1e-9);
    let keep: Vec<usize> = (0..grid.len())
        .filter(|&i| (lo..=hi).contains(&grid[i]))
        .collect();
    if keep.is_empty() {
        return Err(CalibrationError::Invalid(
            "the trial's lean covers none of the reference's angle grid".into(),
        ));
    }
    exp.grid = keep.iter().map(|&i| grid[i]).collect();
    exp.phase_end = frames - 1;
    exp.measured = measured_curves(lean, &exp.grid, exp.phase_end)?;
    uncertainty_of(
        &exp,
        settings,
        &reference.refinement,
        &keep,
        &reference.drive,
    )
}

/// The marker noise of the trial of `exp` and, per objective, a bootstrap interval of alpha
/// ([`super::uncertainty::assess`]) from the fixed-step evaluations `refinement` (at least
/// three; their grid points `keep`). Each draw re-noises every marker; the torso markers'
/// noise moves the drive and so the simulations, by the linearized effect `drive` (none when
/// empty).
fn uncertainty_of(
    exp: &Experiment,
    settings: &CalibrationSettings,
    refinement: &[DynamicEvaluation],
    keep: &[usize],
    drive: &DriveSensitivity,
) -> Result<(NoiseEstimate, Vec<Uncertainty>), CalibrationError> {
    let lean = exp.lean;
    let n = exp.phase_end + 1;
    // The simulations were driven by the reference's angles; this trial's drive moves them by
    // `moved` (zero for the reference itself): as if its data moved by -moved against them.
    let moved = if drive.is_empty() {
        None
    } else {
        Some(drive.effect(&lean.theta_deg[..n], &exp.grid)?)
    };
    let data = match &moved {
        Some(m) => exp.measured.minus(m),
        None => exp.measured.clone(),
    };
    let noise = exp.noise.clone();
    let alphas: Vec<f64> = refinement.iter().map(|e| e.alpha).collect();
    let curves: Vec<Curves> = refinement
        .iter()
        .map(|e| Curves {
            dl_grid: keep
                .iter()
                .filter_map(|&i| e.dl_fem_pct.get(i).copied())
                .collect(),
            body: e.body_mm.clone(),
        })
        .collect();
    if curves
        .iter()
        .any(|c| c.dl_grid.len() != data.dl_grid.len() || c.body.len() != data.body.len())
    {
        return Err(CalibrationError::Invalid(
            "the simulations and the trial cover different grid points or frames".into(),
        ));
    }
    let mut uncertainty_by_objective = Vec::new();
    if refinement.len() >= 3 && settings.uncertainty.draws > 0 {
        let forward = Forward {
            alphas: &alphas,
            curves: &curves,
        };
        let sigma = noise.sigma_mm;
        for objective in Objective::ALL {
            let mut draw = |g: &mut super::twin::Gaussian| -> Option<Curves> {
                let mut t = lean.tracks.clone();
                perturb(
                    &mut [
                        &mut t.lpsis,
                        &mut t.rpsis,
                        &mut t.t7,
                        &mut t.nipple_left,
                        &mut t.nipple_right,
                    ],
                    sigma,
                    g,
                );
                let perturbed =
                    process_lean(&lean.times, &t.to_markers(), lean.filter_window).ok()?;
                let c = measured_curves(&perturbed, &exp.grid, exp.phase_end).ok()?;
                if c.body.len() != exp.measured.body.len() {
                    return None;
                }
                let mut noise = c.minus(&exp.measured);
                // this draw's drive moves the simulations by `d - moved` from the trial's
                if let Some(m) = &moved {
                    let d = drive.effect(&perturbed.theta_deg[..n], &exp.grid).ok()?;
                    noise = noise.minus(&d.minus(m));
                }
                Some(noise)
            };
            if let Some(u) = assess(
                objective,
                &forward,
                &data,
                settings.exclude_below_fraction,
                settings.refinement_step,
                &settings.uncertainty,
                &mut draw,
            ) {
                uncertainty_by_objective.push(u);
            }
        }
    }
    Ok((noise, uncertainty_by_objective))
}

/// Calibrates `subject` on the processed lean trace, its evaluations in this process
/// (`settings.parallel` at a time).
pub fn calibrate(
    subject: &Subject,
    lean: &ProcessedLean,
    settings: &CalibrationSettings,
    solver: &StaticOptions,
    observer: &dyn Observer,
) -> Result<CalibrationReport, CalibrationError> {
    let here = Here {
        parallel: settings.parallel,
    };
    calibrate_with(subject, lean, settings, solver, observer, &here)
}

/// Calibrates `subject` on the processed lean trace, each stage's independent evaluations
/// run by `dispatch`.
pub fn calibrate_with(
    subject: &Subject,
    lean: &ProcessedLean,
    settings: &CalibrationSettings,
    solver: &StaticOptions,
    observer: &dyn Observer,
    dispatch: &dyn Dispatch,
) -> Result<CalibrationReport, CalibrationError> {
    let start = Instant::now();
    let mut warnings = Vec::new();
    let exp = experiment(lean, settings, &mut warnings)?;
    let skip_static = settings.refinement_interval.is_some() && !settings.static_only;
    if !skip_static && exp.dl_static.abs() < 1e-9 {
        return Err(CalibrationError::Invalid(
            "the nipple distance does not change between the initial and end postures of the trace; Eq. 6 is undefined".into(),
        ));
    }
    let [a, b] = settings.interval;
    let n_static = if skip_static {
        0
    } else {
        golden_evaluations(b - a, settings.epsilon, settings.ratio)
    };
    let n_dynamic = if settings.static_only {
        0
    } else if let Some([ra, rb]) = settings.refinement_interval {
        ((rb - ra) / settings.refinement_step).round() as usize + 1
    } else {
        ((b - a).min(4.0 * settings.epsilon) / settings.refinement_step) as usize + 1
    };
    let share = Share::new(
        observer,
        n_static + n_dynamic + settings.uncertainty.drive_draws,
    );
    // every evaluation, wherever the dispatcher runs it; counted in the progress here
    let local = Local {
        subject,
        exp: &exp,
        settings,
        solver,
        share: &share,
        prepared: None,
    };
    // Static stage.
    let mut static_evaluations: Vec<StaticEvaluation> = Vec::new();
    let mut eval_static = |alphas: &[f64]| -> Result<Vec<f64>, CalibrationError> {
        let tasks: Vec<EvaluationTask> = alphas
            .iter()
            .map(|&alpha| EvaluationTask::Static { alpha })
            .collect();
        let evaluations = statics(dispatch.run(&tasks, &local)?)?;
        let values = evaluations.iter().map(|e| e.objective.abs()).collect();
        static_evaluations.extend(evaluations);
        Ok(values)
    };
    let (gssm_steps, static_interval, static_best) = match settings.method {
        _ if skip_static => {
            let [ra, rb] = settings.refinement_interval.unwrap_or([a, b]);
            (Vec::new(), [ra, rb], 0.5 * (ra + rb))
        }
        SearchMethod::GoldenSection => {
            let mut gs = GoldenSection::with_ratio(a, b, settings.epsilon, settings.ratio)?;
            while !gs.is_done() {
                let pending = gs.pending();
                if pending.is_empty() {
                    break;
                }
                let values = eval_static(&pending)?;
                for (p, v) in pending.iter().zip(values) {
                    gs.tell(*p, v)?;
                }
            }
            let (lo, hi) = gs.interval();
            let best = gs.best().map_or(0.5 * (lo + hi), |e: Evaluation| e.alpha);
            (gs.steps().to_vec(), [lo, hi], best)
        }
        SearchMethod::Brent => {
            let mut br = Brent::new(a, b, settings.epsilon)?;
            while !br.is_done() {
                let pending = br.pending();
                if pending.is_empty() {
                    break;
                }
                let values = eval_static(&pending)?;
                for (p, v) in pending.iter().zip(values) {
                    br.tell(*p, v)?;
                }
            }
            let (lo, hi) = br.interval();
            let best = br.best().map_or(0.5 * (lo + hi), |e| e.alpha);
            (Vec::new(), [lo, hi], best)
        }
    };
    let static_stage_s = start.elapsed().as_secs_f64();

    // Dynamic stage.
    let mut refinement = Vec::new();
    let mut refinement_interval = None;
    let t_dyn = Instant::now();
    if !settings.static_only {
        let [ra, rb] = settings.refinement_interval.unwrap_or_else(|| {
            let (p, q) = outward_bracket(
                static_interval[0],
                static_interval[1],
                settings.refinement_step,
            );
            [p.max(a), q.min(b)]
        });
        refinement_interval = Some([ra, rb]);
        let points = fixed_step_points(ra, rb, settings.refinement_step)?;
        let tasks: Vec<EvaluationTask> = points
            .iter()
            .map(|&alpha| EvaluationTask::Dynamic { alpha })
            .collect();
        refinement = dynamics(dispatch.run(&tasks, &local)?)?;
    }
    let dynamic_stage_s = t_dyn.elapsed().as_secs_f64();
    // the drive-noise simulations run at the best alpha of the set objective, or of the 3D
    // trajectories (the richer data) when the objective is chosen afterwards
    let first_choice = settings.objective.unwrap_or(Objective::Trajectories);
    // Drive noise: linearized at the best alpha, checked by re-simulations there.
    let sigma = exp.noise.sigma_mm;
    let t_drive = Instant::now();
    let (drive, checks) = match best_under(&refinement, first_choice) {
        Some(best) if refinement.len() >= 3 && settings.uncertainty.draws > 0 => {
            let draws = settings.uncertainty.drive_draws as u64;
            let checks = if draws == 0 || sigma <= 0.0 || best.drive.is_empty() {
                Vec::new()
            } else {
                let tasks: Vec<EvaluationTask> = (0..draws)
                    .map(|draw| EvaluationTask::DriveCheck {
                        alpha: best.alpha,
                        draw,
                    })
                    .collect();
                // here the reference's unloaded subject is reused; elsewhere it is unloaded again
                let local = Local {
                    prepared: best.prepared.as_ref(),
                    ..local
                };
                let runs = drive_runs(dispatch.run(&tasks, &local)?)?;
                drive_checks(&exp, best, runs, &mut warnings)
            };
            (best.drive.clone(), checks)
        }
        _ => (DriveSensitivity::default(), Vec::new()),
    };
    // the unloaded subjects are not needed any more
    for e in refinement.iter_mut() {
        e.prepared = None;
    }
    let drive_noise_s = t_drive.elapsed().as_secs_f64();
    let all: Vec<usize> = (0..exp.grid.len()).collect();
    let (noise, uncertainty_by_objective) =
        uncertainty_of(&exp, settings, &refinement, &all, &drive)?;
    let curve_noise = |o: Objective| {
        uncertainty_by_objective
            .iter()
            .find(|u| u.objective == o)
            .map_or(0.0, |u| u.curve_noise)
    };
    for c in &checks {
        // The linearization is trusted while it misses by under half the effect, or by under a
        // fifth of the measured curves' noise (then it adds under 2 % to the noise's variance:
        // a fast lean rings under its drive's noise, which the slope does not follow, but the
        // ring is small beside the markers' own noise).
        let off = |misfit: f64, change: f64, noise: f64| {
            misfit > 0.5 * change.max(1e-12) && misfit > 0.2 * noise
        };
        if off(
            c.dl_misfit_pct,
            c.dl_change_pct,
            curve_noise(Objective::NippleDistance),
        ) || off(
            c.trajectories_misfit_mm,
            c.trajectories_change_mm,
            curve_noise(Objective::Trajectories),
        ) {
            warnings.push(format!(
                "the linearized drive-noise effect misses a re-simulation by more than half and by more than a fifth of the curves' noise: dL {:.4} of {:.4} points, trajectories {:.4} of {:.4} mm; the interval may be too narrow",
                c.dl_misfit_pct, c.dl_change_pct, c.trajectories_misfit_mm, c.trajectories_change_mm
            ));
        }
    }
    let (objective, why) = match settings.objective {
        Some(o) => (o, "set by settings.objective".to_string()),
        None => choose_objective(&uncertainty_by_objective).unwrap_or((
            first_choice,
            "no refinement of three points or more to tell the objectives apart".to_string(),
        )),
    };
    let (best_alpha, best_from) = match best_under(&refinement, objective) {
        Some(e) => (
            e.alpha,
            format!("dynamic refinement, {} objective ({why})", objective.name()),
        ),
        None => (static_best, "static search".to_string()),
    };
    if let Some(first) = refinement.first() {
        let last = &refinement[refinement.len() - 1];
        if (best_alpha - first.alpha).abs() < 1e-12 || (best_alpha - last.alpha).abs() < 1e-12 {
            warnings.push(format!(
                "the best alpha {best_alpha} lies on the edge of the refinement interval; the optimum may be outside it"
            ));
        }
    }
    let best_alpha_by_objective = Objective::ALL
        .iter()
        .filter_map(|&o| {
            best_under(&refinement, o).map(|e| ObjectiveBest {
                objective: o,
                alpha: e.alpha,
                value: score(o, e),
            })
        })
        .collect();
    let uncertainty = uncertainty_by_objective
        .iter()
        .find(|u| u.objective == objective)
        .cloned();
    if let Some(u) = &uncertainty {
        if let Some(r) = &u.reason {
            warnings.push(format!(
                "alpha is not identifiable from the {} objective: {r}",
                u.objective.name()
            ));
        }
    }
    Ok(CalibrationReport {
        experiment: ExperimentSummary {
            frames: lean.times.len(),
            filter_window: settings.filter_window,
            gaps_filled: lean.gaps_filled,
            l0_mm: lean.l0_mm,
            grid_deg: exp.grid.clone(),
            dl_exp_pct: exp.dl_grid.clone(),
            static_angles_deg: exp.static_angles,
            dl_exp_static_pct: exp.dl_static,
            lean_phase_s: [lean.times[0], lean.times[exp.phase_end]],
            lean_times_s: lean.times[..=exp.phase_end].to_vec(),
            nipple_body_mm: exp.measured.body.clone(),
        },
        method: settings.method,
        gssm_steps,
        static_evaluations,
        static_interval,
        static_best_alpha: static_best,
        refinement_interval,
        refinement,
        best_alpha,
        best_from,
        best_alpha_by_objective,
        best_materials: materials_at(subject, best_alpha),
        objective,
        noise,
        identifiable: uncertainty.as_ref().map(|u| u.identifiable),
        uncertainty,
        uncertainty_by_objective,
        drive_checks: checks,
        drive,
        timings: CalibrationTimings {
            static_stage_s,
            dynamic_stage_s,
            drive_noise_s,
            total_s: start.elapsed().as_secs_f64(),
        },
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::{choose_objective, Objective, Uncertainty};

    fn u(objective: Objective, interval: [f64; 2], identifiable: bool) -> Uncertainty {
        Uncertainty {
            objective,
            unit: objective.unit(),
            alpha_hat: 0.5 * (interval[0] + interval[1]),
            alpha_fit: 0.5 * (interval[0] + interval[1]),
            bias: 0.0,
            objective_at_best: 0.0,
            sensitivity_per_alpha: 1.0,
            curve_noise: 0.1,
            objective_noise_floor: 0.0,
            misfit_ratio: 1.0,
            confidence: 0.95,
            interval,
            std: 0.25 * (interval[1] - interval[0]),
            draws: 200,
            at_bounds_fraction: 0.0,
            identifiable,
            reason: (!identifiable).then(|| "flat".to_string()),
        }
    }

    /// The objective that can tell wins; of two that can, the narrower; the reason names both.
    #[test]
    fn the_objective_that_can_tell_chooses() {
        let nd = |w: f64, ok: bool| u(Objective::NippleDistance, [5.0, 5.0 + w], ok);
        let tr = |w: f64, ok: bool| u(Objective::Trajectories, [5.4, 5.4 + w], ok);
        // the outside twin: nipple distance narrow but not identifiable
        let (o, why) = choose_objective(&[nd(0.375, false), tr(0.165, true)]).unwrap();
        assert_eq!(o, Objective::Trajectories);
        assert!(
            why.contains("narrowest identifiable") && why.contains("nipple_distance"),
            "{why}"
        );
        let (o, _) = choose_objective(&[nd(0.1, true), tr(0.165, true)]).unwrap();
        assert_eq!(o, Objective::NippleDistance);
        let (o, _) = choose_objective(&[nd(0.1, false), tr(0.05, true)]).unwrap();
        assert_eq!(o, Objective::Trajectories);
        let (o, why) = choose_objective(&[nd(0.3, false), tr(0.5, false)]).unwrap();
        assert_eq!(o, Objective::NippleDistance);
        assert!(why.starts_with("no objective identifies"), "{why}");
        assert!(choose_objective(&[]).is_none());
    }
}
