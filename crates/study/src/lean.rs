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

/// Time integration and damping of the dynamic model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicsSettings {
    /// Time step, s.
    pub dt_s: f64,
    /// Damping ratio of the Rayleigh damping (Cai et al. 2018 measured 0.1–0.4 in vivo).
    pub damping_ratio: f64,
    /// The two frequencies (Hz) at which the damping ratio is matched.
    pub damping_band_hz: [f64; 2],
    /// Newmark parameters (default: average acceleration, no numerical dissipation).
    pub beta: f64,
    pub gamma: f64,
    /// Knot spacing (s) of the spline through the measured drive (lean angle, clavicle):
    /// the filtered samples are averaged over each knot interval, so that marker noise does
    /// not reach the torso acceleration (a second derivative) amplified by 1/dt^2.
    pub drive_knot_s: f64,
    /// Newton tolerance: force residual relative to the weight (1e-6 moves a nipple by
    /// less than 1e-4 mm).
    pub residual_tol: f64,
}

impl DynamicsSettings {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(self.dt_s > 0.0 && self.dt_s <= 1.0) {
            return Err(FieldError::new("/dt_s", "time step must be in (0, 1] s"));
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
        if !(self.drive_knot_s >= 0.0 && self.drive_knot_s <= 1.0) {
            return Err(FieldError::new("/drive_knot_s", "must be in [0, 1] s"));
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
            drive_knot_s: 0.1,
            residual_tol: 1e-6,
        }
    }
}

/// The drive `values(times)` as a natural cubic spline through knot averages: knots every
/// `spacing` seconds (at least the two ends), each the mean of the samples within half a
/// spacing of it (one-sided at the ends, so a noisy first sample does not jerk the torso at
/// the start). With `spacing <= 0` every sample is a knot.
pub fn drive_spline(
    times: &[f64],
    values: &[f64],
    spacing: f64,
) -> Result<CubicSpline, mammasim_fe::time_series::SplineError> {
    let n = times.len();
    if n < 2 || spacing <= 0.0 {
        return CubicSpline::natural(times, values);
    }
    let (t0, t1) = (times[0], times[n - 1]);
    let k = ((t1 - t0) / spacing).round().max(1.0) as usize;
    let h = (t1 - t0) / k as f64;
    let mut kt = Vec::with_capacity(k + 1);
    let mut kv = Vec::with_capacity(k + 1);
    for i in 0..=k {
        let tk = t0 + i as f64 * h;
        // the end knots average the half window inside the record
        let (mut sum, mut cnt) = (0.0, 0usize);
        for (t, v) in times.iter().zip(values) {
            if (t - tk).abs() <= 0.5 * h {
                sum += v;
                cnt += 1;
            }
        }
        if cnt == 0 {
            continue;
        }
        let v = sum / cnt as f64;
        kt.push(tk);
        kv.push(v);
    }
    CubicSpline::natural(&kt, &kv)
}

impl DynamicsSettings {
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
        let spline = drive_spline(times, &phi, settings.drive_knot_s)
            .map_err(|e| LeanError::History(e.to_string()))?;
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
