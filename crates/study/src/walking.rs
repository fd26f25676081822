//! Walking (seed 000 §4.3, Fig. 10, Table 4): the clavicle's displacement from motion
//! capture moves the rigid torso (a translation of the chest-wall attachment); the model
//! predicts the nipple displacement, compared per direction with the measured nipple.

use super::lean::{DynamicsSettings, LeanError, Prepared, Subject};
use super::trace_processing::{moving_average_centred, relative_rms_pct, rmse_pct_of_range};
use mammasim_fe::dynamics::{solve_dynamic, InitialState, RigidBaseMotion};
use mammasim_fe::solver::{Observer, Progress};
use serde::Serialize;
use std::sync::Mutex;

/// A walking trace: clavicle positions per frame and, if measured, the nipple's.
#[derive(Debug, Clone)]
pub struct WalkingTrace {
    pub times: Vec<f64>,
    pub clavicle_mm: Vec<[f64; 3]>,
    /// Which nipple was measured (0 left, 1 right) and its positions.
    pub nipple: Option<(usize, Vec<[f64; 3]>)>,
}

/// Per-direction RMSE of the nipple displacement, percent of the measured peak-to-peak
/// range in that direction (Table 4 reports x and y; z depends on the arms, §4.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct DirectionRmse {
    pub x_pct: f64,
    pub y_pct: f64,
    pub z_pct: f64,
}

/// `f(measured, predicted)` of each displacement direction.
fn per_direction(
    exp: &[[f64; 3]],
    fem: &[[f64; 3]],
    f: impl Fn(&[f64], &[f64]) -> f64,
) -> DirectionRmse {
    let col = |v: &[[f64; 3]], k: usize| v.iter().map(|p| p[k]).collect::<Vec<f64>>();
    let direction = |k: usize| f(&col(exp, k), &col(fem, k));
    DirectionRmse {
        x_pct: direction(0),
        y_pct: direction(1),
        z_pct: direction(2),
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct WalkingReport {
    pub times: Vec<f64>,
    /// Filtered clavicle displacement driving the torso, mm.
    pub clavicle_displacement_mm: Vec<[f64; 3]>,
    /// Predicted nipple displacement (from its initial position), mm.
    pub nipple_fem_displacement_mm: Vec<[f64; 3]>,
    /// Measured nipple displacement (from its first frame), mm.
    pub nipple_exp_displacement_mm: Option<Vec<[f64; 3]>>,
    pub rmse: Option<DirectionRmse>,
    /// Seed 001's Eq. 1 per direction (the error relative to the measured displacement,
    /// sample by sample; see [`relative_rms_pct`]), when the trace has the nipple.
    pub relative_rms: Option<DirectionRmse>,
    /// Peak kinetic energy over the first and over the second half of the motion, uJ (mN
    /// mm): under a steady gait the second is not above the first when the time stepping is
    /// stable.
    pub peak_kinetic_energy_uj: [f64; 2],
    pub steps: usize,
    pub newton_iterations: usize,
    pub wall_s: f64,
}

struct Recorder<'a> {
    node: usize,
    inner: &'a dyn Observer,
    samples: Mutex<Vec<(f64, [f64; 3])>>,
}

impl Observer for Recorder<'_> {
    fn progress(&self, p: &Progress) {
        self.inner.progress(p);
    }
    fn increment_converged(&self, t: f64, x: &[f64]) {
        let n = self.node;
        if let Ok(mut s) = self.samples.lock() {
            s.push((t, [x[3 * n], x[3 * n + 1], x[3 * n + 2]]));
        }
    }
    fn cancelled(&self) -> bool {
        self.inner.cancelled()
    }
}

fn interpolate(samples: &[(f64, [f64; 3])], t: f64) -> [f64; 3] {
    let n = samples.len();
    if n == 0 {
        return [0.0; 3];
    }
    if t <= samples[0].0 {
        return samples[0].1;
    }
    if t >= samples[n - 1].0 {
        return samples[n - 1].1;
    }
    let i = samples.partition_point(|s| s.0 <= t).max(1) - 1;
    let (a, b) = (samples[i], samples[i + 1]);
    let w = (t - a.0) / (b.0 - a.0);
    std::array::from_fn(|k| a.1[k] + w * (b.1[k] - a.1[k]))
}

/// Simulates walking on the prepared subject (upright, in its scan posture).
pub fn simulate_walking(
    subject: &Subject,
    prepared: &Prepared,
    trace: &WalkingTrace,
    filter_window: usize,
    dynamics: &DynamicsSettings,
    observer: &dyn Observer,
) -> Result<WalkingReport, LeanError> {
    let body = WalkingBody {
        model: &prepared.model,
        upright: &prepared.scan_state,
        base_nodes: &subject.base_nodes,
        nipples: subject.nipples,
    };
    walk(&body, trace, filter_window, dynamics, observer)
}

/// What walking moves: a model (its base nodes constrained), its upright equilibrium
/// (all unknowns), the torso's nodes and the nipples.
pub struct WalkingBody<'a> {
    pub model: &'a mammasim_fe::Model,
    pub upright: &'a [f64],
    pub base_nodes: &'a [usize],
    pub nipples: [usize; 2],
}

/// Walking on any [`WalkingBody`] (a prepared subject, or a standing body in a bra).
pub fn walk(
    body: &WalkingBody,
    trace: &WalkingTrace,
    filter_window: usize,
    dynamics: &DynamicsSettings,
    observer: &dyn Observer,
) -> Result<WalkingReport, LeanError> {
    let n = trace.times.len();
    if n < 3 || trace.clavicle_mm.len() != n {
        return Err(LeanError::History(format!(
            "walking needs at least 3 frames and one clavicle position per frame ({} times, {} positions)",
            n,
            trace.clavicle_mm.len()
        )));
    }
    let comp = |k: usize| -> Vec<f64> {
        let raw: Vec<f64> = trace
            .clavicle_mm
            .iter()
            .map(|p| p[k] - trace.clavicle_mm[0][k])
            .collect();
        moving_average_centred(&raw, filter_window)
    };
    let d = [comp(0), comp(1), comp(2)];
    let splines = [0, 1, 2].map(|k| {
        let h = dynamics.knot_spacing(&trace.times, &d[k]);
        super::lean::drive_spline(&trace.times, &d[k], h)
    });
    let [sx, sy, sz] = splines;
    let to_err = |e: mammasim_fe::time_series::SplineError| LeanError::History(e.to_string());
    let motion = RigidBaseMotion::translation(
        body.base_nodes.to_vec(),
        [
            sx.map_err(to_err)?,
            sy.map_err(to_err)?,
            sz.map_err(to_err)?,
        ],
    );
    // Start from the upright equilibrium shifted by the torso's initial displacement.
    let (t0, t1) = (trace.times[0], trace.times[n - 1]);
    let pose0 = motion.pose(t0);
    let mut state = body.upright.to_vec();
    // every displacement node (the mesh's, and a bra's own) moves with the torso
    let n_disp = mammasim_fe::dofs::DofMap::new(body.model).n_disp_nodes;
    for node in 0..n_disp {
        for k in 0..3 {
            state[3 * node + k] += pose0.translation[k];
        }
    }
    let mut model = body.model.clone();
    model.gravity_m_s2 = [0.0, -super::lean::G, 0.0];
    let which = trace.nipple.as_ref().map_or(1, |(w, _)| *w).min(1);
    let node = body.nipples[which];
    let x_start = [state[3 * node], state[3 * node + 1], state[3 * node + 2]];
    let recorder = Recorder {
        node,
        inner: observer,
        samples: Mutex::new(vec![(t0, x_start)]),
    };
    let initial = InitialState {
        state,
        velocity: None,
    };
    let sol = solve_dynamic(
        &model,
        &motion,
        &initial,
        &dynamics.options(t0, t1),
        &recorder,
    )?;
    let samples = recorder.samples.into_inner().unwrap_or_default();
    let fem: Vec<[f64; 3]> = trace
        .times
        .iter()
        .map(|&t| {
            let u = interpolate(&samples, t);
            std::array::from_fn(|k| u[k] - x_start[k])
        })
        .collect();
    let exp = trace.nipple.as_ref().map(|(_, p)| {
        let origin = p[0];
        let comp = |k: usize| -> Vec<f64> {
            let raw: Vec<f64> = p.iter().map(|q| q[k] - origin[k]).collect();
            moving_average_centred(&raw, filter_window)
        };
        let (x, y, z) = (comp(0), comp(1), comp(2));
        (0..n).map(|i| [x[i], y[i], z[i]]).collect::<Vec<_>>()
    });
    // The measured displacement's origin is one noisy frame (the marker's true initial
    // position is unknown), so the RMSE removes the mean offset between the curves first: it
    // measures the motion, not where the marker sat at frame 0. Seed 001's Eq. 1 divides by
    // the measured displacement itself, as the paper does.
    let rmse = exp.as_ref().map(|e| {
        per_direction(e, &fem, |ek, fk| {
            let offset = ek.iter().zip(fk).map(|(a, b)| a - b).sum::<f64>() / n as f64;
            let aligned: Vec<f64> = ek.iter().map(|a| a - offset).collect();
            rmse_pct_of_range(&aligned, fk)
        })
    });
    let relative_rms = exp
        .as_ref()
        .map(|e| per_direction(e, &fem, relative_rms_pct));
    let mid = 0.5 * (t0 + t1);
    let peak = |first: bool| {
        sol.energy
            .iter()
            .filter(|e| (e.t <= mid) == first)
            .map(|e| e.kinetic)
            .fold(0.0, f64::max)
    };
    Ok(WalkingReport {
        peak_kinetic_energy_uj: [peak(true), peak(false)],
        times: trace.times.clone(),
        clavicle_displacement_mm: (0..n).map(|i| [d[0][i], d[1][i], d[2][i]]).collect(),
        nipple_fem_displacement_mm: fem,
        nipple_exp_displacement_mm: exp,
        rmse,
        relative_rms,
        steps: sol.steps,
        newton_iterations: sol.newton_iterations,
        wall_s: sol.timings.total_s,
    })
}
