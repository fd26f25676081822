//! The forward-leaning model of seed 000 §3: a subject (the scanned, gravity-loaded shape
//! with its chest wall attached to the rigid torso), scaled by the compensation factor
//! `alpha` (coefficients = initial / alpha), unloaded, then either posed statically with
//! gravity rotated by the lean angle (§3.1.3, Fig. 3) or driven dynamically by the lean angle
//! history about the lean axis through L1 parallel to x (§3.2.2, Fig. 5).
//!
//! Frames: the mesh frame is the laboratory frame of the scan posture (x left, y up,
//! z front). The torso rotation applied to the model is `phi = theta - theta_scan`, the
//! measured lean angle minus the back-line angle of the scan's own landmarks, so the model is
//! unrotated in the posture it was scanned in. A static posture is solved in the body frame
//! with gravity `R(phi)^T g`; a dynamic one in the laboratory frame with the chest wall
//! following `R(phi(t))`. The nipple distance is the same in both frames.

use super::field_error::FieldError;
use super::trace_processing::nipple_distance;
use super::unloaded::{unload, UnloadError, UnloadOptions, UnloadReport};
use mammasim_fe::dynamics::{
    rayleigh_coefficients, rotation_about, solve_dynamic, DynamicError, DynamicOptions,
    InitialState, RigidBaseMotion,
};
use mammasim_fe::solver::options::DEFAULT_DISPLACEMENT_TOL;
use mammasim_fe::solver::{solve_static_from, Observer, SolveError, StaticOptions};
use mammasim_fe::time_series::CubicSpline;
use mammasim_fe::Model;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::sync::Mutex;

/// Standard gravity, m/s^2.
pub const G: f64 = 9.81;

/// The subject of a lean study.
#[derive(Debug, Clone)]
pub struct Subject {
    /// The scanned shape (body frame = laboratory frame of the scan), its materials at
    /// `alpha = 1`, the chest wall fixed. Its gravity is ignored (set per posture).
    pub model: Model,
    /// Regions whose materials are divided by `alpha` (the breasts).
    pub scaled_regions: Vec<usize>,
    /// Chest-wall attachment nodes (constrained in `model`), moved with the torso.
    pub base_nodes: Vec<usize>,
    /// Left and right nipple nodes.
    pub nipples: [usize; 2],
    /// L1, the centre of the lean rotation (mm).
    pub lean_center_mm: [f64; 3],
    /// Back-line angle of the scan posture (Eqs. 3–4 on the scan's landmarks), degrees.
    pub scan_angle_deg: f64,
    /// Body axes of the scan posture from its torso landmarks
    /// ([`super::body_frame::torso_axes`]).
    pub torso_axes: nalgebra::Matrix3<f64>,
}

#[derive(Debug, thiserror::Error)]
pub enum LeanError {
    #[error(transparent)]
    Unload(#[from] UnloadError),
    #[error("static posture: {0}")]
    Static(#[from] SolveError),
    #[error("dynamic lean: {0}")]
    Dynamic(#[from] DynamicError),
    #[error("invalid lean history: {0}")]
    History(String),
}

impl LeanError {
    /// Whether the solve stopped because its job was cancelled (not a failure of the model).
    pub fn is_cancelled(&self) -> bool {
        matches!(
            self,
            LeanError::Static(SolveError::Cancelled)
                | LeanError::Unload(UnloadError::Solve(SolveError::Cancelled))
                | LeanError::Dynamic(mammasim_fe::dynamics::DynamicError::Cancelled)
        )
    }
}

/// Time integration and damping of the dynamic model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicsSettings {
    /// Time step, s (1e-4..=1).
    #[schemars(range(min = 0.0001, max = 1.0))]
    pub dt_s: f64,
    /// Damping ratio of the Rayleigh damping (Cai et al. 2018 measured 0.1–0.4 in vivo).
    pub damping_ratio: f64,
    /// The two frequencies (Hz) at which the damping ratio is matched.
    pub damping_band_hz: [f64; 2],
    /// Newmark parameters (default: average acceleration, no numerical dissipation).
    pub beta: f64,
    pub gamma: f64,
    /// Knot spacing (s) of the spline through the measured drive (lean angle, clavicle), so
    /// that marker noise does not reach the torso acceleration (a second derivative)
    /// amplified by 1/h^2; none (the default): chosen per drive by [`auto_knot_spacing`].
    pub drive_knot_s: Option<f64>,
    /// Newton tolerance: force residual relative to the weight (1e-6 moves a nipple by
    /// less than 1e-4 mm).
    pub residual_tol: f64,
    /// Also converged once the residual is below `sqrt(residual_tol)` and the step is
    /// predicted to be within this fraction of the mean edge length of its solution (0: off).
    pub displacement_tol: f64,
}

/// The shortest time step a lean is run with, s (a 600 s trace at it is six million steps).
pub const MIN_DT_S: f64 = 1e-4;

impl DynamicsSettings {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), FieldError> {
        // a step of 1e-300 s would pass (0, 1] and never finish
        if !(self.dt_s >= MIN_DT_S && self.dt_s <= 1.0) {
            return Err(FieldError::new(
                "/dt_s",
                format!("time step must be in [{MIN_DT_S}, 1] s"),
            ));
        }
        if !(self.damping_ratio >= 0.0 && self.damping_ratio < 2.0) {
            return Err(FieldError::new(
                "/damping_ratio",
                "damping ratio must be in [0, 2)",
            ));
        }
        let [f1, f2] = self.damping_band_hz;
        if !(f1 > 0.0 && f2 > f1 && f2.is_finite()) {
            return Err(FieldError::new("/damping_band_hz", "need 0 < f1 < f2 (Hz)"));
        }
        if !(self.residual_tol > 0.0 && self.residual_tol < 1e-2) {
            return Err(FieldError::new("/residual_tol", "must be in (0, 0.01)"));
        }
        if !(0.0..1.0).contains(&self.displacement_tol) {
            return Err(FieldError::new(
                "/displacement_tol",
                "must be in [0, 1) (a fraction of the mean edge length; 0 is off)",
            ));
        }
        if let Some(h) = self.drive_knot_s {
            if !(0.0..=1.0).contains(&h) {
                return Err(FieldError::new("/drive_knot_s", "must be in [0, 1] s"));
            }
        }
        let (beta, gamma) = (self.beta, self.gamma);
        if !((0.5..1.0).contains(&gamma) && beta >= 0.25 * (0.5 + gamma).powi(2) - 1e-12) {
            return Err(FieldError::new(
                "/gamma",
                "Newmark needs gamma in [1/2, 1) and beta >= (gamma + 1/2)^2 / 4 (unconditional \
                 stability)",
            ));
        }
        Ok(())
    }
}

impl Default for DynamicsSettings {
    fn default() -> Self {
        Self {
            dt_s: 0.02,
            damping_ratio: 0.2,
            damping_band_hz: [1.0, 10.0],
            beta: 0.25,
            gamma: 0.5,
            drive_knot_s: None,
            residual_tol: 1e-6,
            displacement_tol: DEFAULT_DISPLACEMENT_TOL,
        }
    }
}

/// The drive `values(times)` as a natural cubic spline through knots every `spacing`
/// seconds (at least the two ends). Each sample belongs to its nearest knot; an interior
/// knot's value is the least-squares line through its samples, evaluated at the knot, so that
/// a window holding one sample more on one side (10 or 11 samples of a 100 Hz trace in a
/// 0.1 s window, as rounding falls) does not shift the knot by half a sample along a moving
/// drive, which would shake the torso at the knot rate. An end knot is the mean of its half
/// window, so a noisy first sample does not jerk the torso at the start (the trace stands
/// still there). With `spacing <= 0` every sample is a knot.
pub fn drive_spline(
    times: &[f64],
    values: &[f64],
    spacing: f64,
) -> Result<CubicSpline, mammasim_fe::time_series::SplineError> {
    let n = times.len().min(values.len());
    if n < 2 || spacing <= 0.0 {
        return CubicSpline::natural(times, values);
    }
    let (t0, t1) = (times[0], times[n - 1]);
    let k = ((t1 - t0) / spacing).round().max(1.0) as usize;
    let h = (t1 - t0) / k as f64;
    // per knot: count, sums of t - tk, v, (t - tk)^2 and (t - tk) v
    let mut sums = vec![[0.0f64; 5]; k + 1];
    for (&t, &v) in times.iter().zip(values).take(n) {
        // a sample half-way between two knots goes to the later one, whatever the rounding
        let j = (((t - t0) / h + 0.5 + 1e-9).floor().max(0.0) as usize).min(k);
        let d = t - (t0 + j as f64 * h);
        let w = &mut sums[j];
        w[0] += 1.0;
        w[1] += d;
        w[2] += v;
        w[3] += d * d;
        w[4] += d * v;
    }
    let mut kt = Vec::with_capacity(k + 1);
    let mut kv = Vec::with_capacity(k + 1);
    for (j, &[cnt, sd, sv, sdd, sdv]) in sums.iter().enumerate() {
        if cnt == 0.0 {
            continue;
        }
        let (md, mv) = (sd / cnt, sv / cnt);
        let var = sdd / cnt - md * md;
        let interior = j > 0 && j < k;
        // the line's value at the knot (d = 0): mean - slope * mean offset
        let v = if interior && cnt >= 3.0 && var > 1e-12 * h * h {
            let slope = (sdv / cnt - md * mv) / var;
            mv - slope * md
        } else {
            mv
        };
        kt.push(t0 + j as f64 * h);
        kv.push(v);
    }
    CubicSpline::natural(&kt, &kv)
}

/// Knot spacings [`auto_knot_spacing`] tries, s.
const AUTO_KNOT_SPACINGS_S: [f64; 6] = [0.1, 0.15, 0.25, 0.4, 0.6, 1.0];

/// The widest knot spacing (of 0.1 to 1 s) whose drive spline still fits `values(times)` to
/// the noise: the RMS misfit at most 1.2 times the 0.1 s spline's (which leaves marker noise
/// only) plus 1e-4 of the drive's range. A slow lean is then smoothed over up to a second, so
/// that marker noise does not shake the torso (0.5 mm markers through 0.1 s knots move a
/// nipple distance by about 0.1 points of dL, through the chosen ones by 0.003), while a
/// drive with real motion at the knot scale (walking) keeps its knots close. At most a
/// quarter of the record.
pub fn auto_knot_spacing(times: &[f64], values: &[f64]) -> f64 {
    let n = times.len().min(values.len());
    let first = AUTO_KNOT_SPACINGS_S[0];
    if n < 4 {
        return first;
    }
    let misfit = |h: f64| -> Option<f64> {
        let s = drive_spline(&times[..n], &values[..n], h).ok()?;
        let ss: f64 = (0..n)
            .map(|i| (values[i] - s.eval(times[i]).0).powi(2))
            .sum();
        Some((ss / n as f64).sqrt())
    };
    let (lo, hi) = values[..n]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let Some(noise) = misfit(first) else {
        return first;
    };
    let allowed = 1.2 * noise + 1e-4 * (hi - lo);
    let duration = times[n - 1] - times[0];
    let mut best = first;
    for &h in &AUTO_KNOT_SPACINGS_S[1..] {
        if h > 0.25 * duration {
            break;
        }
        match misfit(h) {
            Some(m) if m <= allowed => best = h,
            _ => break,
        }
    }
    best
}

impl DynamicsSettings {
    /// The knot spacing of the drive `values(times)`: the one set, else the automatic one.
    pub fn knot_spacing(&self, times: &[f64], values: &[f64]) -> f64 {
        self.drive_knot_s
            .unwrap_or_else(|| auto_knot_spacing(times, values))
    }

    pub fn options(&self, t_start: f64, t_end: f64) -> DynamicOptions {
        let (am, bk) = rayleigh_coefficients(
            self.damping_ratio,
            self.damping_band_hz[0],
            self.damping_band_hz[1],
        );
        DynamicOptions {
            t_start,
            t_end,
            dt: self.dt_s,
            beta: self.beta,
            gamma: self.gamma,
            rayleigh_mass: am,
            rayleigh_stiffness: bk,
            residual_tol: self.residual_tol,
            displacement_tol: self.displacement_tol,
            ..Default::default()
        }
    }
}

/// The subject at one `alpha`, unloaded, with its equilibrium in the scan posture.
#[derive(Debug, Clone)]
pub struct Prepared {
    pub alpha: f64,
    /// The unloaded reference (mesh nodes) with the scaled materials.
    pub model: Model,
    /// Gravity-loaded equilibrium in the scan posture (reproduces the scan).
    pub scan_state: Vec<f64>,
    pub unload: UnloadReport,
}

/// Nipple positions and distance of one state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct NippleState {
    pub left_mm: [f64; 3],
    pub right_mm: [f64; 3],
    pub distance_mm: f64,
}

impl Subject {
    /// A subject from a mesh with regions `breast` (scaled by alpha) and `chestwall`, the
    /// node set `posterior` (attached to the rigid torso), one-node sets `nipple_left` and
    /// `nipple_right`, and landmarks `L1` (or `LPSIS` and `RPSIS`) and `T7` — the layout of
    /// the built-in torso phantom.
    pub fn from_mesh(
        mesh: mammasim_fe::mesh::Mesh,
        breast: mammasim_fe::material::Material,
        chestwall: mammasim_fe::material::Material,
        formulation: mammasim_fe::Formulation,
    ) -> Result<Self, String> {
        let set = |name: &str| -> Result<Vec<usize>, String> {
            mesh.node_sets
                .get(name)
                .filter(|s| !s.is_empty())
                .cloned()
                .ok_or_else(|| format!("the mesh has no node set '{name}'"))
        };
        let base = set("posterior")?;
        let nipples = [set("nipple_left")?[0], set("nipple_right")?[0]];
        let mark = |name: &str| {
            mesh.landmark(name)
                .ok_or_else(|| format!("the mesh has no landmark '{name}'"))
        };
        let (lpsis, rpsis, t7) = (mark("LPSIS")?, mark("RPSIS")?, mark("T7")?);
        let l1: [f64; 3] = std::array::from_fn(|k| 0.5 * (lpsis[k] + rpsis[k]));
        let scan_angle_deg = super::trace_processing::lean_angle_deg(lpsis, rpsis, t7);
        let mut materials = Vec::new();
        let mut scaled = Vec::new();
        for (i, r) in mesh.regions.iter().enumerate() {
            match r.as_str() {
                "breast" => {
                    scaled.push(i);
                    materials.push(breast);
                }
                "chestwall" => materials.push(chestwall),
                other => return Err(format!("unexpected region '{other}'")),
            }
        }
        let mut model = Model::new(mesh, materials, formulation);
        model
            .constraints
            .push(mammasim_fe::Constraint::fixed("posterior", base.clone()));
        Ok(Self {
            model,
            scaled_regions: scaled,
            base_nodes: base,
            nipples,
            lean_center_mm: l1,
            scan_angle_deg,
            torso_axes: super::body_frame::torso_axes(lpsis, rpsis, t7),
        })
    }

    /// The model at compensation factor `alpha`.
    pub fn model_at(&self, alpha: f64) -> Model {
        let mut m = self.model.clone();
        for &r in &self.scaled_regions {
            if let Some(mat) = m.materials.get_mut(r) {
                *mat = mat.scaled(1.0 / alpha);
            }
        }
        m
    }

    /// Scales, unloads and solves the scan posture.
    pub fn prepare(
        &self,
        alpha: f64,
        unload_opts: &UnloadOptions,
        solver: &StaticOptions,
        observer: &dyn Observer,
    ) -> Result<Prepared, LeanError> {
        let mut scanned = self.model_at(alpha);
        scanned.gravity_m_s2 = [0.0, -G, 0.0];
        let u = unload(&scanned, unload_opts, solver, observer)?;
        let mut model = scanned;
        model.set_reference_nodes(u.mesh.nodes);
        Ok(Prepared {
            alpha,
            model,
            scan_state: u.loaded_state,
            unload: u.report,
        })
    }

    pub fn nipples_of(&self, model: &Model, state: &[f64]) -> NippleState {
        let p = |n: usize| {
            let x = model.mesh.nodes[n];
            [
                x[0] + state[3 * n],
                x[1] + state[3 * n + 1],
                x[2] + state[3 * n + 2],
            ]
        };
        let (l, r) = (p(self.nipples[0]), p(self.nipples[1]));
        NippleState {
            left_mm: l,
            right_mm: r,
            distance_mm: nipple_distance(l, r),
        }
    }

    /// The static posture at measured lean angle `theta_deg` (body frame), solved from
    /// `warm` (e.g. the scan equilibrium).
    pub fn posture(
        &self,
        prepared: &Prepared,
        theta_deg: f64,
        solver: &StaticOptions,
        warm: Option<&[f64]>,
        observer: &dyn Observer,
    ) -> Result<(Vec<f64>, NippleState), LeanError> {
        let phi = (theta_deg - self.scan_angle_deg).to_radians();
        let mut m = prepared.model.clone();
        let g = rotation_about(Vector3::x(), phi).transpose() * Vector3::new(0.0, -G, 0.0);
        m.gravity_m_s2 = g.into();
        let opts = if warm.is_some() {
            StaticOptions {
                steps: 1,
                ..solver.clone()
            }
        } else {
            solver.clone()
        };
        let sol = solve_static_from(&m, &opts, warm, observer)?;
        let n = self.nipples_of(&m, &sol.state);
        Ok((sol.state, n))
    }

    /// Rotates a body-frame state by the torso pose `phi` (rad) about the lean axis into the
    /// laboratory frame (displacements only; pressures are invariant).
    pub fn to_lab(&self, model: &Model, state: &[f64], phi: f64) -> Vec<f64> {
        let r = rotation_about(Vector3::x(), phi);
        let c = Vector3::from(self.lean_center_mm);
        let mut out = state.to_vec();
        for (n, x0) in model.mesh.nodes.iter().enumerate() {
            let x0 = Vector3::from(*x0);
            let xb = x0 + Vector3::new(state[3 * n], state[3 * n + 1], state[3 * n + 2]);
            let xl = c + r * (xb - c);
            for k in 0..3 {
                out[3 * n + k] = xl[k] - x0[k];
            }
        }
        out
    }

    /// The dynamic lean driven by the measured angle `theta_deg(t)` (samples `times`), from
    /// the static equilibrium at the first angle. Returns the nipple states after every
    /// time step (laboratory frame), the first being the initial equilibrium.
    pub fn dynamic_lean(
        &self,
        prepared: &Prepared,
        times: &[f64],
        theta_deg: &[f64],
        settings: &DynamicsSettings,
        solver: &StaticOptions,
        observer: &dyn Observer,
    ) -> Result<LeanHistory, LeanError> {
        let phi: Vec<f64> = theta_deg
            .iter()
            .map(|t| (t - self.scan_angle_deg).to_radians())
            .collect();
        let knot_s = settings.knot_spacing(times, &phi);
        let spline =
            drive_spline(times, &phi, knot_s).map_err(|e| LeanError::History(e.to_string()))?;
        let (t0, t1) = (times[0], times[times.len() - 1]);
        let drive = spline.clone();
        // start in equilibrium at the pose the drive starts from
        let phi0 = spline.eval(t0).0;
        let (x_body, _) = self.posture(
            prepared,
            phi0.to_degrees() + self.scan_angle_deg,
            solver,
            Some(&prepared.scan_state),
            observer,
        )?;
        let x_lab = self.to_lab(&prepared.model, &x_body, phi0);
        let mut m = prepared.model.clone();
        m.gravity_m_s2 = [0.0, -G, 0.0];
        let motion = RigidBaseMotion::rotation(
            self.base_nodes.clone(),
            self.lean_center_mm,
            [1.0, 0.0, 0.0],
            spline,
        );
        let recorder = Recorder {
            subject: self,
            model: &m,
            inner: observer,
            samples: Mutex::new(vec![(t0, self.nipples_of(&m, &x_lab))]),
        };
        let initial = InitialState {
            state: x_lab,
            velocity: None,
        };
        let sol = solve_dynamic(&m, &motion, &initial, &settings.options(t0, t1), &recorder)?;
        let samples = recorder.samples.into_inner().unwrap_or_default();
        Ok(LeanHistory {
            phi_rad: samples.iter().map(|s| drive.eval(s.0).0).collect(),
            times: samples.iter().map(|s| s.0).collect(),
            nipples: samples.iter().map(|s| s.1).collect(),
            steps: sol.steps,
            newton_iterations: sol.newton_iterations,
            factorizations: sol.factorizations,
            wall_s: sol.timings.total_s,
            timings: sol.timings,
            drive_knot_s: knot_s,
            drive,
            center_mm: self.lean_center_mm,
        })
    }
}

/// Nipple states over time from a dynamic solve.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct LeanHistory {
    pub times: Vec<f64>,
    /// Torso rotation of the drive at each sample, rad.
    pub phi_rad: Vec<f64>,
    pub nipples: Vec<NippleState>,
    pub steps: usize,
    pub newton_iterations: usize,
    pub factorizations: usize,
    pub wall_s: f64,
    /// Where the solve's time went (assembly, factorization, triangular solves).
    pub timings: mammasim_fe::solver::Timings,
    /// Knot spacing of the drive's spline, s (set, or chosen by [`auto_knot_spacing`]).
    pub drive_knot_s: f64,
    /// The drive (torso rotation about the lean axis through `center_mm`, rad) and its centre.
    #[serde(skip)]
    pub drive: CubicSpline,
    pub center_mm: [f64; 3],
}

impl LeanHistory {
    /// The nipple state at `t` (clamped to the covered range): linear in time in the frame
    /// that turns with the torso, then turned by the drive's rotation at `t`. Interpolating
    /// the laboratory positions instead would cut the chord of the nipples' arc about the lean
    /// axis (about 0.03 mm between 40 ms samples of a 3 s lean), a systematic error.
    pub fn at(&self, t: f64) -> NippleState {
        let n = self.times.len();
        if n < 2 || self.phi_rad.len() != n {
            return self.at_lab(t);
        }
        let t = t.clamp(self.times[0], self.times[n - 1]);
        let i = (self.times.partition_point(|&x| x <= t).max(1) - 1).min(n - 2);
        let (ta, tb) = (self.times[i], self.times[i + 1]);
        let w = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
        let c = Vector3::from(self.center_mm);
        let body = |p: [f64; 3], phi: f64| {
            rotation_about(Vector3::x(), phi).transpose() * (Vector3::from(p) - c)
        };
        let turn = rotation_about(Vector3::x(), self.drive.eval(t).0);
        let lab = |k: usize, side: fn(&NippleState) -> [f64; 3]| -> [f64; 3] {
            let a = body(side(&self.nipples[k]), self.phi_rad[k]);
            let b = body(side(&self.nipples[k + 1]), self.phi_rad[k + 1]);
            (c + turn * (a + w * (b - a))).into()
        };
        let l = lab(i, |s| s.left_mm);
        let r = lab(i, |s| s.right_mm);
        NippleState {
            left_mm: l,
            right_mm: r,
            distance_mm: nipple_distance(l, r),
        }
    }

    /// Linear interpolation of the laboratory positions at `t` (clamped to the covered range).
    pub fn at_lab(&self, t: f64) -> NippleState {
        let n = self.times.len();
        if n == 0 {
            return NippleState {
                left_mm: [0.0; 3],
                right_mm: [0.0; 3],
                distance_mm: 0.0,
            };
        }
        if t <= self.times[0] {
            return self.nipples[0];
        }
        if t >= self.times[n - 1] {
            return self.nipples[n - 1];
        }
        let i = self.times.partition_point(|&x| x <= t).max(1) - 1;
        let (ta, tb) = (self.times[i], self.times[i + 1]);
        let w = (t - ta) / (tb - ta);
        let (a, b) = (self.nipples[i], self.nipples[i + 1]);
        let lerp = |p: [f64; 3], q: [f64; 3]| std::array::from_fn(|k| p[k] + w * (q[k] - p[k]));
        let (l, r) = (lerp(a.left_mm, b.left_mm), lerp(a.right_mm, b.right_mm));
        NippleState {
            left_mm: l,
            right_mm: r,
            distance_mm: nipple_distance(l, r),
        }
    }
}

struct Recorder<'a> {
    subject: &'a Subject,
    model: &'a Model,
    inner: &'a dyn Observer,
    samples: Mutex<Vec<(f64, NippleState)>>,
}

impl Observer for Recorder<'_> {
    fn progress(&self, p: &mammasim_fe::solver::Progress) {
        self.inner.progress(p);
    }
    fn increment_converged(&self, t: f64, state: &[f64]) {
        let n = self.subject.nipples_of(self.model, state);
        if let Ok(mut s) = self.samples.lock() {
            s.push((t, n));
        }
    }
    fn cancelled(&self) -> bool {
        self.inner.cancelled()
    }
}

/// The simulated nipples' displacement in the body frame at `times` (linear in time between
/// the samples of `history`), relative to the first sample.
pub fn simulated_nipple_displacements(
    subject: &Subject,
    history: &LeanHistory,
    times: &[f64],
) -> Vec<[f64; 6]> {
    let c = subject.lean_center_mm;
    let body: Vec<[f64; 6]> = history
        .nipples
        .iter()
        .zip(&history.phi_rad)
        .map(|(s, &phi)| {
            // The model's torso at pose phi: the scan axes rotated about x by phi.
            let axes = subject.torso_axes
                * mammasim_fe::dynamics::rotation_about(Vector3::x(), phi).transpose();
            let l = super::body_frame::body_coordinates(&axes, c, s.left_mm);
            let r = super::body_frame::body_coordinates(&axes, c, s.right_mm);
            [l[0], l[1], l[2], r[0], r[1], r[2]]
        })
        .collect();
    if body.is_empty() {
        return vec![[0.0; 6]; times.len()];
    }
    let first = body[0];
    let ts = &history.times;
    times
        .iter()
        .map(|&t| {
            let j = ts
                .partition_point(|&s| s <= t)
                .clamp(1, ts.len().max(2) - 1);
            let row = if ts.len() < 2 {
                body[0]
            } else {
                let (t0, t1) = (ts[j - 1], ts[j]);
                let w = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
                std::array::from_fn(|k| (1.0 - w) * body[j - 1][k] + w * body[j][k])
            };
            std::array::from_fn(|k| row[k] - first[k])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{drive_spline, DynamicsSettings};

    /// A time step too short to finish (the range (0, 1] let 1e-300 s through) is refused at
    /// its field; the shortest allowed one is accepted.
    #[test]
    fn a_time_step_below_a_tenth_of_a_millisecond_is_refused() {
        for dt in [1e-300, 5e-5, 0.0, 1.5, f64::NAN] {
            let s = DynamicsSettings {
                dt_s: dt,
                ..Default::default()
            };
            assert_eq!(s.validate().unwrap_err().field, "/dt_s", "{dt}");
        }
        let s = DynamicsSettings {
            dt_s: super::MIN_DT_S,
            ..Default::default()
        };
        assert!(s.validate().is_ok());
    }

    /// A drive moving at constant rate, sampled at 100 Hz: its spline through 0.1 s knots is
    /// the line itself, with no acceleration anywhere (knots from plain window means would
    /// move by half a sample wherever rounding puts 10 rather than 11 samples in a window).
    #[test]
    fn a_steady_drive_has_no_acceleration() {
        let times: Vec<f64> = (0..=3200).map(|i| i as f64 / 100.0).collect();
        let values: Vec<f64> = times.iter().map(|t| 0.02 + 0.04 * t).collect();
        let s = drive_spline(&times, &values, 0.1).unwrap();
        let mut worst: f64 = 0.0;
        for i in 0..=3000 {
            let t = 1.0 + i as f64 * 0.01;
            let (v, dv, ddv) = s.eval(t);
            assert!((v - (0.02 + 0.04 * t)).abs() < 1e-9, "value at {t}: {v}");
            assert!((dv - 0.04).abs() < 1e-6, "rate at {t}: {dv}");
            worst = worst.max(ddv.abs());
        }
        // 1e-5 rad/s^2 is 3e-3 mm/s^2 at 300 mm from the lean axis
        assert!(
            worst < 1e-5,
            "a steady drive accelerates by {worst} rad/s^2"
        );
    }

    /// White noise of standard deviation `sigma` (the twins' generator), then the lean
    /// analysis's centred moving average of 5.
    fn filtered_noise(n: usize, sigma: f64) -> Vec<f64> {
        let mut g = crate::twin::Gaussian::new(7);
        let white: Vec<f64> = (0..n).map(|_| sigma * g.sample()).collect();
        crate::trace_processing::moving_average_centred(&white, 5)
    }

    /// The automatic knots: a slow lean seen through marker noise (2.4 mrad per sample, what
    /// 0.5 mm on markers 300 mm apart gives) is smoothed over at least 0.4 s; a drive that
    /// oscillates at 2 Hz (walking) under the same noise keeps knots of at most 0.15 s; a
    /// noise-free lean may take the widest knots, since they fit it anyway.
    #[test]
    fn automatic_knots_smooth_noise_but_keep_motion() {
        let times: Vec<f64> = (0..=3200).map(|i| i as f64 / 100.0).collect();
        let lean = |t: f64| 0.375 * (1.0 - (std::f64::consts::PI * (t / 32.0)).cos());
        let noise = filtered_noise(times.len(), 2.4e-3);
        let noisy: Vec<f64> = times
            .iter()
            .zip(&noise)
            .map(|(&t, e)| lean(t) + e)
            .collect();
        let h = super::auto_knot_spacing(&times, &noisy);
        assert!(h >= 0.4, "a noisy slow lean gets knots of {h} s");
        let clean: Vec<f64> = times.iter().map(|&t| lean(t)).collect();
        let h = super::auto_knot_spacing(&times, &clean);
        let s = drive_spline(&times, &clean, h).unwrap();
        let worst = times
            .iter()
            .map(|&t| (s.eval(t).0 - lean(t)).abs())
            .fold(0.0, f64::max);
        // 3e-4 of the range: 0.013 degrees of a 43-degree lean
        assert!(
            worst < 3e-4 * 0.75,
            "a clean lean is fitted to {worst} rad with {h} s"
        );
        let walk: Vec<f64> = times
            .iter()
            .zip(&noise)
            .map(|(&t, e)| 0.05 * (std::f64::consts::TAU * 2.0 * t).sin() + e)
            .collect();
        let h = super::auto_knot_spacing(&times, &walk);
        assert!(h <= 0.15, "a 2 Hz drive gets knots of {h} s");
    }

    /// A 30 s cosine lean at 100 Hz: the spline follows the angle and its acceleration (to
    /// 3e-4 rad/s^2, 0.1 mm/s^2 at 300 mm from the lean axis; plain window means miss it by
    /// about 0.1 rad/s^2, the half-sample shifts of their knots).
    #[test]
    fn a_cosine_lean_is_followed_with_its_acceleration() {
        let (a, w) = (0.375f64, std::f64::consts::PI / 30.0);
        let times: Vec<f64> = (0..=3000).map(|i| i as f64 / 100.0).collect();
        let values: Vec<f64> = times.iter().map(|t| a * (1.0 - (w * t).cos())).collect();
        let s = drive_spline(&times, &values, 0.1).unwrap();
        for i in 0..=280 {
            let t = 1.0 + i as f64 * 0.1 + 0.037;
            let (v, _, ddv) = s.eval(t);
            assert!(
                (v - a * (1.0 - (w * t).cos())).abs() < 1e-5,
                "value at {t}: {v}"
            );
            let exact = a * w * w * (w * t).cos();
            assert!(
                (ddv - exact).abs() < 3e-4,
                "acceleration at {t}: {ddv} vs {exact}"
            );
        }
    }
}
