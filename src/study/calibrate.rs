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
//! Every evaluation is a pure function of the subject, the experiment, the settings and
//! `alpha`, and the points a stage needs at once (two at the start of the golden section,
//! all of the fixed-step stage) are evaluated concurrently when `parallel > 1`; a job
//! queue can fan the same points out to workers.

use super::lean::{DynamicsSettings, LeanError, Prepared, Subject};
use super::search::{
    fixed_step_points, outward_bracket, Brent, Evaluation, GoldenSection, GssStep, SearchError,
    PAPER_RATIO,
};
use super::trace_processing::{
    nipple_distance_change_pct, relative_rmse, resample_on_angle, AngleGrid, ProcessedLean,
    RelativeRmse, TraceProcessingError,
};
use super::unloaded::{UnloadOptions, UnloadReport};
use crate::fe::material::Law;
use crate::fe::solver::{Observer, Progress, StaticOptions};
use serde::{Deserialize, Serialize};
use std::sync::Mutex;
use std::time::Instant;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SearchMethod {
    /// The paper's golden-section search (ratio 0.618, one point reused per step).
    #[default]
    GoldenSection,
    /// Brent's method (parabolic steps with a golden-section safeguard), to `epsilon`.
    Brent,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    #[error(transparent)]
    Lean(#[from] LeanError),
    #[error(transparent)]
    Search(#[from] SearchError),
    #[error("experiment: {0}")]
    Trace(#[from] TraceProcessingError),
    #[error("{0}")]
    Invalid(String),
}

/// The experiment as the calibration sees it (Fig. 7/8 "Exp" curves).
#[derive(Debug, Clone, Serialize)]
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
}

/// One static evaluation (a row behind Table 2).
#[derive(Debug, Clone, Serialize)]
pub struct StaticEvaluation {
    pub alpha: f64,
    /// Eq. 6 (signed); the search minimises its magnitude.
    pub objective: f64,
    pub dl_fem_pct: f64,
    pub l0_mm: f64,
    pub le_mm: f64,
    pub unload: UnloadReport,
    pub wall_s: f64,
}

/// One dynamic evaluation (a column of Table 3, a curve of Fig. 7/8).
#[derive(Debug, Clone, Serialize)]
pub struct DynamicEvaluation {
    pub alpha: f64,
    pub rmse: RelativeRmse,
    /// dL_fem on the angle grid, percent.
    pub dl_fem_pct: Vec<f64>,
    pub steps: usize,
    pub newton_iterations: usize,
    pub unload: UnloadReport,
    pub wall_s: f64,
}

/// Mooney–Rivlin (or neo-Hookean) coefficients of a calibrated region, kPa.
#[derive(Debug, Clone, Serialize)]
pub struct CalibratedMaterial {
    pub region: String,
    pub c10_kpa: f64,
    pub c01_kpa: f64,
    pub c11_kpa: f64,
    pub c20_kpa: f64,
    pub c02_kpa: f64,
    pub bulk_modulus_kpa: f64,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct CalibrationTimings {
    pub static_stage_s: f64,
    pub dynamic_stage_s: f64,
    pub total_s: f64,
}

#[derive(Debug, Clone, Serialize)]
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
    /// The stage that chose `best_alpha`.
    pub best_from: &'static str,
    pub best_materials: Vec<CalibratedMaterial>,
    pub timings: CalibrationTimings,
    pub warnings: Vec<String>,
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
    let lo = th[..=phase_end]
        .iter()
        .copied()
        .fold(f64::MAX, f64::min)
        .max(th[0]);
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
    let dl_grid = resample_on_angle(th, &lean.dl_pct, &grid)?;
    let max_abs = dl_grid.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let end = grid[grid.len() - 1];
    // the upright posture: the mean angle over the standing frames that define L0
    let standing = lean.standing_frames.clamp(1, th.len());
    let upright = th[..standing].iter().sum::<f64>() / standing as f64;
    Ok(Experiment {
        lean,
        dl_static: dl_grid[dl_grid.len() - 1],
        static_angles: [upright, end],
        grid,
        dl_grid,
        phase_end,
        exclude_below: settings.exclude_below_fraction * max_abs,
    })
}

/// Maps the progress of one evaluation into the progress of the whole calibration.
struct Share<'a> {
    inner: &'a dyn Observer,
    done: Mutex<f64>,
    total: f64,
}

impl Observer for Share<'_> {
    fn progress(&self, p: &Progress) {
        let done = self.done.lock().map(|d| *d).unwrap_or(0.0);
        let mut q = p.clone();
        q.fraction = ((done + p.fraction.clamp(0.0, 1.0)) / self.total).min(1.0);
        self.inner.progress(&q);
    }
    fn cancelled(&self) -> bool {
        self.inner.cancelled()
    }
}

impl Share<'_> {
    fn finish_one(&self) {
        if let Ok(mut d) = self.done.lock() {
            *d += 1.0;
        }
    }
}

/// Runs `f` on every point, at most `parallel` at a time, keeping the order.
fn evaluate_all<T: Send>(
    points: &[f64],
    parallel: usize,
    f: &(dyn Fn(f64) -> Result<T, CalibrationError> + Sync),
) -> Result<Vec<T>, CalibrationError> {
    let mut out = Vec::with_capacity(points.len());
    for chunk in points.chunks(parallel.max(1)) {
        if chunk.len() == 1 {
            out.push(f(chunk[0])?);
            continue;
        }
        let results: Vec<Result<T, CalibrationError>> = std::thread::scope(|s| {
            let handles: Vec<_> = chunk.iter().map(|&a| s.spawn(move || f(a))).collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(CalibrationError::Invalid("an evaluation panicked".into()))
                    })
                })
                .collect()
        });
        for r in results {
            out.push(r?);
        }
    }
    Ok(out)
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
    let history = subject.dynamic_lean(
        &prepared,
        times,
        theta,
        &settings.dynamics,
        solver,
        observer,
    )?;
    let l0 = history.nipples[0].distance_mm;
    let dl: Vec<f64> = times
        .iter()
        .map(|&t| nipple_distance_change_pct(history.at(t).distance_mm, l0))
        .collect();
    let dl_grid = resample_on_angle(theta, &dl, &exp.grid)?;
    let rmse = relative_rmse(&exp.dl_grid, &dl_grid, exp.exclude_below)?;
    tracing::info!(
        alpha,
        eq19 = rmse.eq19_pct,
        rms = rmse.root_mean_square_pct,
        "dynamic evaluation"
    );
    Ok(DynamicEvaluation {
        alpha,
        rmse,
        dl_fem_pct: dl_grid,
        steps: history.steps,
        newton_iterations: history.newton_iterations,
        unload: prepared.unload,
        wall_s: t0.elapsed().as_secs_f64(),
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

/// Calibrates `subject` on the processed lean trace.
pub fn calibrate(
    subject: &Subject,
    lean: &ProcessedLean,
    settings: &CalibrationSettings,
    solver: &StaticOptions,
    observer: &dyn Observer,
) -> Result<CalibrationReport, CalibrationError> {
    let start = Instant::now();
    let mut warnings = Vec::new();
    let exp = experiment(lean, settings, &mut warnings)?;
    if exp.dl_static.abs() < 1e-9 {
        return Err(CalibrationError::Invalid(
            "the nipple distance does not change between the initial and end postures of the trace; Eq. 6 is undefined".into(),
        ));
    }
    let [a, b] = settings.interval;
    let n_static = golden_evaluations(b - a, settings.epsilon, settings.ratio);
    let n_dynamic = if settings.static_only {
        0
    } else {
        ((b - a).min(4.0 * settings.epsilon) / settings.refinement_step) as usize + 1
    };
    let share = Share {
        inner: observer,
        done: Mutex::new(0.0),
        total: (n_static + n_dynamic).max(1) as f64,
    };
    // Static stage.
    let static_evals: Mutex<Vec<StaticEvaluation>> = Mutex::new(Vec::new());
    let eval_static = |alpha: f64| -> Result<f64, CalibrationError> {
        let (e, _) = evaluate_static(subject, &exp, settings, solver, alpha, &share)?;
        share.finish_one();
        let v = e.objective.abs();
        if let Ok(mut s) = static_evals.lock() {
            s.push(e);
        }
        Ok(v)
    };
    let (gssm_steps, static_interval, static_best) = match settings.method {
        SearchMethod::GoldenSection => {
            let mut gs = GoldenSection::with_ratio(a, b, settings.epsilon, settings.ratio)?;
            while !gs.is_done() {
                let pending = gs.pending();
                if pending.is_empty() {
                    break;
                }
                let values = evaluate_all(&pending, settings.parallel, &eval_static)?;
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
                let values = evaluate_all(&pending, 1, &eval_static)?;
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
    let static_evaluations = static_evals.into_inner().unwrap_or_default();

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
        let eval_dynamic = |alpha: f64| -> Result<DynamicEvaluation, CalibrationError> {
            let r = evaluate_dynamic(subject, &exp, settings, solver, alpha, &share);
            share.finish_one();
            r
        };
        refinement = evaluate_all(&points, settings.parallel, &eval_dynamic)?;
    }
    let dynamic_stage_s = t_dyn.elapsed().as_secs_f64();
    let (best_alpha, best_from) = match refinement
        .iter()
        .min_by(|p, q| p.rmse.eq19_pct.total_cmp(&q.rmse.eq19_pct))
    {
        Some(e) => (e.alpha, "dynamic refinement"),
        None => (static_best, "static search"),
    };
    if let Some(first) = refinement.first() {
        let last = &refinement[refinement.len() - 1];
        if (best_alpha - first.alpha).abs() < 1e-12 || (best_alpha - last.alpha).abs() < 1e-12 {
            warnings.push(format!(
                "the best alpha {best_alpha} lies on the edge of the refinement interval; the optimum may be outside it"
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
        best_materials: materials_at(subject, best_alpha),
        timings: CalibrationTimings {
            static_stage_s,
            dynamic_stage_s,
            total_s: start.elapsed().as_secs_f64(),
        },
        warnings,
    })
}
