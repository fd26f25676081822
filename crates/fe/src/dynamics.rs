//! Implicit dynamics in the inertial (laboratory) frame:
//!
//! `M a + C_R (v - v_base) + f_int(u) = f_ext`
//!
//! integrated with the Newmark family (default: the average-acceleration rule,
//! `beta = 1/4`, `gamma = 1/2`, unconditionally stable and without numerical dissipation, so
//! an undamped linear system keeps its energy exactly). Part of the boundary (the chest-wall
//! attachment) follows a prescribed rigid motion of the torso, a rotation `theta(t)` about a
//! fixed axis plus a translation `d(t)`; because the equations are written in the inertial
//! frame, the centrifugal and Coriolis terms of seed 000's rotating-frame form (Eqs. 15–17)
//! are contained in `M a` and need no separate treatment.
//!
//! Damping is Rayleigh, `C_R = a_M M + b_K K_uu` with `K_uu` the displacement block of the
//! current tangent, acting on the velocity relative to the rigid base motion
//! `v_base(x) = omega x (x - c - d) + d'`: a body that moves rigidly with the torso is not
//! damped, and the damping force is frame-indifferent (the current tangent rotates with the
//! body). For the mixed elements `K_uu` holds the deviatoric part of the stiffness (the
//! volumetric part sits in the pressure coupling), so the stiffness-proportional term damps
//! shape changes, not volume changes. The coefficients follow from a damping ratio `zeta`
//! matched at two frequencies ([`rayleigh_coefficients`]).
//!
//! Newton's method on each step uses the effective tangent
//! `K_t (1 + b_K gamma / (beta dt)) + M (1 / (beta dt^2) + a_M gamma / (beta dt))`; the
//! factorization is kept across iterations and steps while the contraction stays fast
//! (modified Newton), and refreshed otherwise.
//!
//! Supported elements: the linear tet and the MINI mixed tet (the consistent mass of
//! [`NodalMass`]); the quadratic tet needs its own mass matrix and is refused.

use super::dofs::{DofMap, NONE};
use super::element::ElementFailure;
use super::linear::{Factorization, LinearError, SparseSolver};
use super::mass::NodalMass;
use super::model::{Formulation, Model};
use super::solver::options::DEFAULT_DISPLACEMENT_TOL;
use super::solver::rules::displacement_converged;
use super::solver::{Observer, Progress, Timings};
use super::system::{SetupError, System};
use super::time_series::CubicSpline;
use nalgebra::{Matrix3, Vector3};
use std::time::Instant;

/// A prescribed rigid motion of a node set: rotation by `angle_rad(t)` about the axis
/// through `center_mm` along `axis`, then translation by `translation_mm(t)`. A base node at
/// reference `X` is at `c + R (X - c) + d`. The nodes must be constrained in all components
/// in the model (their values are overwritten at every step).
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBaseMotion {
    pub nodes: Vec<usize>,
    pub center_mm: [f64; 3],
    pub axis: [f64; 3],
    pub angle_rad: CubicSpline,
    pub translation_mm: [CubicSpline; 3],
}

/// The rigid pose at one time and its rates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub rotation: Matrix3<f64>,
    /// Angular velocity and acceleration vectors, rad/s and rad/s^2.
    pub omega: Vector3<f64>,
    pub alpha: Vector3<f64>,
    pub translation: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    pub center: Vector3<f64>,
}

/// Rotation by `angle` about the unit vector `n` (Rodrigues).
pub fn rotation_about(n: Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let k = Matrix3::new(0.0, -n.z, n.y, n.z, 0.0, -n.x, -n.y, n.x, 0.0);
    Matrix3::identity() + k * angle.sin() + k * k * (1.0 - angle.cos())
}

impl RigidBaseMotion {
    /// A rotation only (no translation).
    pub fn rotation(
        nodes: Vec<usize>,
        center_mm: [f64; 3],
        axis: [f64; 3],
        angle_rad: CubicSpline,
    ) -> Self {
        Self {
            nodes,
            center_mm,
            axis,
            angle_rad,
            translation_mm: [
                CubicSpline::constant(0.0),
                CubicSpline::constant(0.0),
                CubicSpline::constant(0.0),
            ],
        }
    }

    /// A translation only.
    pub fn translation(nodes: Vec<usize>, translation_mm: [CubicSpline; 3]) -> Self {
        Self {
            nodes,
            center_mm: [0.0; 3],
            axis: [1.0, 0.0, 0.0],
            angle_rad: CubicSpline::constant(0.0),
            translation_mm,
        }
    }

    pub fn pose(&self, t: f64) -> Pose {
        let n = Vector3::from(self.axis).normalize();
        let (th, w, al) = self.angle_rad.eval(t);
        let tr: [(f64, f64, f64); 3] = std::array::from_fn(|k| self.translation_mm[k].eval(t));
        Pose {
            rotation: rotation_about(n, th),
            omega: n * w,
            alpha: n * al,
            translation: Vector3::new(tr[0].0, tr[1].0, tr[2].0),
            velocity: Vector3::new(tr[0].1, tr[1].1, tr[2].1),
            acceleration: Vector3::new(tr[0].2, tr[1].2, tr[2].2),
            center: Vector3::from(self.center_mm),
        }
    }
}

impl Pose {
    /// Displacement, velocity and acceleration of a point rigidly attached to the base with
    /// reference position `x0`.
    pub fn attached(&self, x0: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let r = self.rotation * (x0 - self.center);
        let x = self.center + r + self.translation;
        let v = self.omega.cross(&r) + self.velocity;
        let a = self.alpha.cross(&r) + self.omega.cross(&self.omega.cross(&r)) + self.acceleration;
        (x - x0, v, a)
    }

    /// Velocity of the rigid base motion at the current position `x`.
    pub fn velocity_at(&self, x: Vector3<f64>) -> Vector3<f64> {
        self.omega.cross(&(x - self.center - self.translation)) + self.velocity
    }

    /// Acceleration of the rigid base motion at the current position `x`.
    pub fn acceleration_at(&self, x: Vector3<f64>) -> Vector3<f64> {
        let r = x - self.center - self.translation;
        self.alpha.cross(&r) + self.omega.cross(&self.omega.cross(&r)) + self.acceleration
    }
}

/// Rayleigh coefficients `(a_M [1/s], b_K [s])` giving damping ratio `zeta` at the two
/// frequencies `f1_hz`, `f2_hz` (and less than `zeta` between them).
pub fn rayleigh_coefficients(zeta: f64, f1_hz: f64, f2_hz: f64) -> (f64, f64) {
    let w1 = 2.0 * std::f64::consts::PI * f1_hz;
    let w2 = 2.0 * std::f64::consts::PI * f2_hz;
    (2.0 * zeta * w1 * w2 / (w1 + w2), 2.0 * zeta / (w1 + w2))
}

#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
pub struct DynamicOptions {
    pub t_start: f64,
    pub t_end: f64,
    /// Time step, s (halved on a failed step, regrown after easy steps).
    pub dt: f64,
    pub min_dt: f64,
    pub beta: f64,
    pub gamma: f64,
    /// Rayleigh mass coefficient, 1/s.
    pub rayleigh_mass: f64,
    /// Rayleigh stiffness coefficient, s.
    pub rayleigh_stiffness: f64,
    pub max_iterations: usize,
    /// Force residual relative to the larger of the weight and the inertial force.
    pub residual_tol: f64,
    /// Converged also once the residual is below `sqrt(residual_tol)` and the step's state
    /// is predicted to lie within `displacement_tol` times the mean edge length of the
    /// solution ([`displacement_converged`]); `0` is off.
    pub displacement_tol: f64,
    /// Keep the factorization while Newton contracts by at least 4x per iteration.
    pub reuse_factorization: bool,
}

impl Default for DynamicOptions {
    fn default() -> Self {
        Self {
            t_start: 0.0,
            t_end: 1.0,
            dt: 0.01,
            min_dt: 1e-5,
            beta: 0.25,
            gamma: 0.5,
            rayleigh_mass: 0.0,
            rayleigh_stiffness: 0.0,
            max_iterations: 25,
            residual_tol: 1e-8,
            displacement_tol: DEFAULT_DISPLACEMENT_TOL,
            reuse_factorization: true,
        }
    }
}

/// Energies at the end of a step, uJ (mN mm).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
pub struct EnergyRecord {
    pub t: f64,
    pub kinetic: f64,
    /// Stored energy minus the work of the dead loads at their current value.
    pub potential: f64,
}

#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
pub struct DynamicSolution {
    /// Final state: displacements `3 n + k` then pressures.
    pub state: Vec<f64>,
    pub velocity: Vec<[f64; 3]>,
    pub energy: Vec<EnergyRecord>,
    pub steps: usize,
    pub cutbacks: usize,
    pub newton_iterations: usize,
    pub factorizations: usize,
    pub equations: usize,
    pub factorization: Factorization,
    pub timings: Timings,
}

#[derive(Debug, thiserror::Error)]
pub enum DynamicError {
    #[error("invalid model: {0}")]
    Setup(#[from] SetupError),
    #[error("dynamics supports the tet4 and MINI elements, not {0:?}")]
    Element(Formulation),
    #[error("base-motion node {0} is not constrained in all components")]
    FreeBaseNode(usize),
    #[error("initial state has {got} values, expected {expected}")]
    InitialState { got: usize, expected: usize },
    #[error("invalid time stepping: {0}")]
    Options(String),
    #[error("step to t = {t:.5} s failed at the smallest time step: {reason}")]
    StepFailed { t: f64, reason: String },
    #[error(transparent)]
    Linear(#[from] LinearError),
    #[error("cancelled")]
    Cancelled,
}

/// Where the dynamic solve starts: a state (typically a static equilibrium, already in the
/// pose of the base at `t_start`) and nodal velocities (default: the rigid base velocity
/// field, i.e. at rest relative to the torso).
#[derive(Debug, Clone, Default)]
pub struct InitialState {
    pub state: Vec<f64>,
    pub velocity: Option<Vec<[f64; 3]>>,
}

/// The held nodes of the membrane and beam parts (a strap's shoulder end, a band's hooks):
/// their displacement nodes and reference positions. They are anchored on the rigid torso,
/// so in a dynamic solve they move with the base (massless, as the parts are: a fabric's
/// inertia is negligible beside the breast's).
fn part_anchors(model: &Model, dofs: &DofMap) -> Vec<(usize, Vector3<f64>)> {
    let mut out = Vec::new();
    for (part, map) in model.membranes.iter().zip(&dofs.part_nodes) {
        for &i in &part.fixed {
            if let (Some(&n), Some(p)) = (map.get(i), part.nodes.get(i)) {
                out.push((n, Vector3::from(*p)));
            }
        }
    }
    for (part, map) in model.beams.iter().zip(&dofs.beam_nodes) {
        for &i in &part.fixed {
            if let (Some(&n), Some(p)) = (map.get(i), part.nodes.get(i)) {
                out.push((n, Vector3::from(*p)));
            }
        }
    }
    out
}

/// Solves the dynamic problem from `opts.t_start` to `opts.t_end`. Dead loads (gravity,
/// tractions) act at their full value (load-curve value at 1); the parts' held nodes move
/// with the base ([`part_anchors`]). The observer's `increment_converged` is called after
/// every step with the physical time.
pub fn solve_dynamic(
    model: &Model,
    base: &RigidBaseMotion,
    initial: &InitialState,
    opts: &DynamicOptions,
    observer: &dyn Observer,
) -> Result<DynamicSolution, DynamicError> {
    let start = Instant::now();
    if model.formulation == Formulation::Tet10 {
        return Err(DynamicError::Element(model.formulation));
    }
    if !(opts.dt > 0.0 && opts.t_end > opts.t_start && opts.min_dt > 0.0) {
        return Err(DynamicError::Options(format!(
            "need dt > 0 and t_end > t_start (dt {}, t {}..{})",
            opts.dt, opts.t_start, opts.t_end
        )));
    }
    if !(opts.beta > 0.0 && opts.gamma >= 0.5) {
        return Err(DynamicError::Options(
            "Newmark needs beta > 0 and gamma >= 1/2".into(),
        ));
    }
    let mut sys = System::new(model)?;
    let dofs = sys.dofs.clone();
    for &n in &base.nodes {
        if (0..3).any(|k| dofs.eq[3 * n + k] != NONE) {
            return Err(DynamicError::FreeBaseNode(n));
        }
    }
    let n_dofs = dofs.n_dofs;
    if initial.state.len() != n_dofs {
        return Err(DynamicError::InitialState {
            got: initial.state.len(),
            expected: n_dofs,
        });
    }
    let mesh = &model.mesh;
    let nn = mesh.n_nodes();
    let nd = 3 * nn;
    let mass = NodalMass::new(model);
    let kind = if model.formulation == Formulation::Tet4 && sys.is_symmetric() {
        Factorization::Cholesky
    } else if sys.is_symmetric() {
        Factorization::Ldlt
    } else {
        Factorization::Lu
    };
    let mut linear = SparseSolver::new(kind).with_positions(sys.equation_positions());
    let pattern = sys.assembler.pattern.clone();
    // Value positions of the free–free mass entries, and which entries are disp–disp.
    let mass_pos = mass.value_positions(&dofs.eq, &pattern);
    // The stiffness-proportional damping acts on the mesh's displacements (the parts are
    // massless and carry none): its tangent scales the mesh–mesh block only.
    let mut mesh_eq = vec![false; dofs.n_eq];
    for &q in &dofs.eq[..nd] {
        if q != NONE {
            mesh_eq[q as usize] = true;
        }
    }
    let mut uu_entry = vec![false; pattern.nnz()];
    for j in 0..pattern.n {
        for p in pattern.col_ptr[j]..pattern.col_ptr[j + 1] {
            uu_entry[p] = mesh_eq[j] && mesh_eq[pattern.row_idx[p]];
        }
    }
    let is_base = {
        let mut b = vec![false; nn];
        for &n in &base.nodes {
            b[n] = true;
        }
        b
    };
    let positions0: Vec<Vector3<f64>> = mesh.nodes.iter().map(|p| Vector3::from(*p)).collect();
    let anchors = part_anchors(model, &dofs);

    // Initial kinematics.
    let mut x = initial.state.clone();
    let pose0 = base.pose(opts.t_start);
    let mut v = vec![0.0; nd];
    let mut a = vec![0.0; nd];
    for n in 0..nn {
        let cur = positions0[n] + Vector3::new(x[3 * n], x[3 * n + 1], x[3 * n + 2]);
        let (vn, an) = match &initial.velocity {
            Some(vel) => (
                Vector3::from(vel.get(n).copied().unwrap_or([0.0; 3])),
                Vector3::zeros(),
            ),
            None => (pose0.velocity_at(cur), pose0.acceleration_at(cur)),
        };
        for k in 0..3 {
            v[3 * n + k] = vn[k];
            a[3 * n + k] = an[k];
        }
    }
    let mut state = sys.initial_state();
    let mut residual = vec![0.0; n_dofs];
    let mut values = vec![0.0; pattern.nnz()];
    // Weight scale for the convergence test.
    let weight = {
        let zero = vec![0.0; n_dofs];
        let mut st = sys.initial_state();
        let _ = sys.evaluate(&zero, &mut st, 1.0, &mut residual, None);
        dofs.free_norms(&residual).0
    };
    let volume_ref = 1e-3 * mesh.volume() / (dofs.pressure_node.len().max(1) as f64).sqrt();
    let displacement_tol_mm = opts.displacement_tol * mesh.mean_edge_length();

    let mut ctx = StepContext {
        timings: Timings::default(),
        factor_dt: None,
        factorizations: 0,
        newton_iterations: 0,
        force_scale: weight.max(1e-300),
        last_iterations: 0,
    };
    let mut energy = Vec::new();
    {
        let mut st = state.clone();
        let pot = sys
            .evaluate(&x, &mut st, 1.0, &mut residual, None)
            .unwrap_or(0.0);
        energy.push(EnergyRecord {
            t: opts.t_start,
            kinetic: mass.kinetic_energy(&v),
            potential: pot,
        });
    }
    let mut t = opts.t_start;
    let mut h = opts.dt;
    let mut steps = 0;
    let mut cutbacks = 0;
    let total = opts.t_end - opts.t_start;
    while t < opts.t_end - 1e-9 * opts.dt {
        if observer.cancelled() {
            return Err(DynamicError::Cancelled);
        }
        let h_try = h.min(opts.t_end - t);
        let t_new = t + h_try;
        let mut xs = x.clone();
        let mut st = state.clone();
        let mut vs = v.clone();
        let mut acc = a.clone();
        let res = ctx.step(
            &mut sys,
            &mut linear,
            StepData {
                base,
                mass: &mass,
                mass_pos: &mass_pos,
                uu_entry: &uu_entry,
                is_base: &is_base,
                positions0: &positions0,
                anchors: &anchors,
                volume_ref,
                displacement_tol_mm,
            },
            opts,
            t_new,
            h_try,
            (&x, &v, &a),
            (&mut xs, &mut vs, &mut acc),
            &mut st,
            &mut residual,
            &mut values,
        );
        match res {
            Ok(pot) => {
                sys.commit(&xs, 1.0);
                x = xs;
                v = vs;
                a = acc;
                state = st;
                t = t_new;
                steps += 1;
                energy.push(EnergyRecord {
                    t,
                    kinetic: mass.kinetic_energy(&v),
                    potential: pot,
                });
                observer.increment_converged(t, &x);
                observer.progress(&Progress {
                    step: steps,
                    iteration: ctx.last_iterations,
                    t,
                    residual: 0.0,
                    fraction: (t - opts.t_start) / total,
                });
                if ctx.last_iterations <= 4 && h < opts.dt {
                    h = (h * 2.0).min(opts.dt);
                }
            }
            Err(reason) => {
                if h_try * 0.5 < opts.min_dt {
                    return Err(DynamicError::StepFailed {
                        t: t_new,
                        reason: reason.to_string(),
                    });
                }
                tracing::debug!(t = t_new, dt = h_try, %reason, "dynamic step failed; halving");
                h = h_try * 0.5;
                cutbacks += 1;
            }
        }
    }
    ctx.timings.total_s = start.elapsed().as_secs_f64();
    Ok(DynamicSolution {
        velocity: (0..nn)
            .map(|n| [v[3 * n], v[3 * n + 1], v[3 * n + 2]])
            .collect(),
        state: x,
        energy,
        steps,
        cutbacks,
        newton_iterations: ctx.newton_iterations,
        factorizations: ctx.factorizations,
        equations: dofs.n_eq,
        factorization: linear.used(),
        timings: ctx.timings,
    })
}

#[derive(Debug, thiserror::Error)]
enum StepError {
    #[error("element {0} inverted")]
    Inverted(usize),
    #[error("Newton did not converge (residual history {0:?})")]
    NoConvergence(Vec<f64>),
    #[error(transparent)]
    Linear(LinearError),
}

struct StepContext {
    timings: Timings,
    /// The time step the current factorization was built for.
    factor_dt: Option<f64>,
    factorizations: usize,
    newton_iterations: usize,
    force_scale: f64,
    last_iterations: usize,
}

struct StepData<'a> {
    base: &'a RigidBaseMotion,
    mass: &'a NodalMass,
    mass_pos: &'a [(usize, f64)],
    uu_entry: &'a [bool],
    is_base: &'a [bool],
    positions0: &'a [Vector3<f64>],
    /// Held nodes of membrane and beam parts (displacement node, reference position).
    anchors: &'a [(usize, Vector3<f64>)],
    volume_ref: f64,
    /// [`DynamicOptions::displacement_tol`] in mm.
    displacement_tol_mm: f64,
}

type Kinematics<'a> = (&'a [f64], &'a [f64], &'a [f64]);
type KinematicsMut<'a> = (&'a mut Vec<f64>, &'a mut Vec<f64>, &'a mut Vec<f64>);

impl StepContext {
    /// One Newmark step to `t_new`; returns the potential energy at the converged state.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        sys: &mut System,
        linear: &mut SparseSolver,
        d: StepData,
        opts: &DynamicOptions,
        t_new: f64,
        h: f64,
        old: Kinematics,
        new: KinematicsMut,
        state: &mut super::system::ElementState,
        residual: &mut [f64],
        values: &mut [f64],
    ) -> Result<f64, StepError> {
        let (x0, v0, a0) = old;
        let (x, v, a) = new;
        let dofs = &sys.dofs;
        let eq = dofs.eq.clone();
        let nn = sys.model.mesh.n_nodes();
        let nd = 3 * nn;
        let (beta, gamma) = (opts.beta, opts.gamma);
        let c0 = 1.0 / (beta * h * h);
        let c1 = gamma / (beta * h);
        let (am, bk) = (opts.rayleigh_mass, opts.rayleigh_stiffness);
        let pose = d.base.pose(t_new);
        // Predictor: constant acceleration for free nodes, the exact base pose for base
        // nodes, other constraints at their (full) prescribed value.
        dofs.apply_prescribed(sys.model, 1.0, x);
        for i in 0..nd {
            if eq[i] != NONE {
                x[i] = x0[i] + h * v0[i] + 0.5 * h * h * a0[i];
            }
        }
        // the parts' held nodes (strap ends, hooks) are anchored on the rigid torso
        for &(n, p0) in d.anchors {
            let (u, _, _) = pose.attached(p0);
            for k in 0..3 {
                x[3 * n + k] = u[k];
            }
        }
        let mut base_v = vec![[0.0; 3]; nn];
        let mut base_a = vec![[0.0; 3]; nn];
        for n in 0..nn {
            if d.is_base[n] {
                let (u, vb, ab) = pose.attached(d.positions0[n]);
                for k in 0..3 {
                    x[3 * n + k] = u[k];
                }
                base_v[n] = vb.into();
                base_a[n] = ab.into();
            }
        }
        let n_eq = dofs.n_eq;
        let mut du = vec![0.0; n_eq];
        let mut w_eq = vec![0.0; n_eq];
        let mut kw = vec![0.0; n_eq];
        let mut w = vec![0.0; nd];
        let mut mw = vec![0.0; nd];
        let mut ma = vec![0.0; nd];
        let mut history = Vec::new();
        let mut prev = f64::INFINITY;
        // largest nodal move of the last correction, mm
        let mut step_mm = f64::INFINITY;
        let mut predictor_reset = false;
        let mut first = 1e-300;
        for it in 0..=opts.max_iterations {
            let t0 = Instant::now();
            let res = sys.evaluate(x, state, 1.0, residual, Some(values));
            self.timings.assembly_s += t0.elapsed().as_secs_f64();
            let potential = match res {
                Ok(e) => e,
                Err((e, ElementFailure::Inverted { .. }))
                | Err((e, ElementFailure::Condensation)) => {
                    if it == 0 && !predictor_reset {
                        // The extrapolated predictor turned an element inside out: restart
                        // from the previous positions.
                        predictor_reset = true;
                        for i in 0..nd {
                            if eq[i] != NONE {
                                x[i] = x0[i];
                            }
                        }
                        continue;
                    }
                    return Err(StepError::Inverted(e));
                }
            };
            // Newmark kinematics at the current iterate.
            for n in 0..nn {
                for k in 0..3 {
                    let i = 3 * n + k;
                    if d.is_base[n] {
                        v[i] = base_v[n][k];
                        a[i] = base_a[n][k];
                    } else if eq[i] != NONE {
                        a[i] = c0 * (x[i] - x0[i] - h * v0[i]) - (0.5 / beta - 1.0) * a0[i];
                        v[i] = v0[i] + h * ((1.0 - gamma) * a0[i] + gamma * a[i]);
                    } else {
                        // fixed support: at rest
                        v[i] = 0.0;
                        a[i] = 0.0;
                    }
                }
            }
            d.mass.apply(a, &mut ma);
            for n in 0..nn {
                let cur = d.positions0[n] + Vector3::new(x[3 * n], x[3 * n + 1], x[3 * n + 2]);
                let vb = pose.velocity_at(cur);
                for k in 0..3 {
                    let i = 3 * n + k;
                    w[i] = if eq[i] != NONE { v[i] - vb[k] } else { 0.0 };
                }
            }
            if am != 0.0 {
                d.mass.apply(&w, &mut mw);
            }
            if bk != 0.0 {
                for i in 0..nd {
                    if eq[i] != NONE {
                        w_eq[eq[i] as usize] = w[i];
                    }
                }
                sys.assembler.pattern.matvec(values, &w_eq, &mut kw);
            }
            for i in 0..nd {
                residual[i] += ma[i];
                if am != 0.0 {
                    residual[i] += am * mw[i];
                }
                if bk != 0.0 && eq[i] != NONE {
                    residual[i] += bk * kw[eq[i] as usize];
                }
            }
            let (f, vol) = sys.dofs.free_norms(residual);
            let inertia = (0..nd)
                .filter(|&i| eq[i] != NONE)
                .map(|i| ma[i] * ma[i])
                .sum::<f64>()
                .sqrt();
            self.force_scale = self.force_scale.max(inertia);
            if it == 0 {
                first = f.max(1e-300);
            }
            let rel = f / self.force_scale.max(first);
            history.push(rel);
            if !f.is_finite() || f > 1e8 * first {
                self.newton_iterations += it;
                return Err(StepError::NoConvergence(history));
            }
            let converged = (rel <= opts.residual_tol && vol <= opts.residual_tol * d.volume_ref)
                || displacement_converged(
                    rel,
                    prev,
                    step_mm,
                    d.displacement_tol_mm,
                    opts.residual_tol,
                    vol / d.volume_ref,
                );
            if converged {
                self.newton_iterations += it;
                self.last_iterations = it;
                return Ok(potential);
            }
            if it == opts.max_iterations {
                break;
            }
            let ratio = rel / prev;
            prev = rel;
            let refactor = !opts.reuse_factorization
                || self.factor_dt != Some(h)
                || (it > 0 && ratio > 0.25)
                || (it == 0 && self.last_iterations > 3);
            if refactor && it == 0 {
                self.last_iterations = 0;
            }
            if refactor {
                for (p, val) in values.iter_mut().enumerate() {
                    if d.uu_entry[p] {
                        *val *= 1.0 + bk * c1;
                    }
                }
                for &(p, m) in d.mass_pos {
                    values[p] += (c0 + am * c1) * m;
                }
                let t0 = Instant::now();
                linear
                    .factorize(&sys.assembler.pattern, values)
                    .map_err(StepError::Linear)?;
                self.timings.factorization_s += t0.elapsed().as_secs_f64();
                self.factorizations += 1;
                self.factor_dt = Some(h);
            }
            for (i, &q) in eq.iter().enumerate() {
                if q != NONE {
                    du[q as usize] = -residual[i];
                }
            }
            let t0 = Instant::now();
            linear
                .solve(&sys.assembler.pattern, &mut du)
                .map_err(StepError::Linear)?;
            self.timings.solve_s += t0.elapsed().as_secs_f64();
            step_mm = sys.dofs.largest_nodal_move(&du);
            for (i, &q) in eq.iter().enumerate() {
                if q != NONE {
                    x[i] += du[q as usize];
                }
            }
        }
        self.newton_iterations += opts.max_iterations;
        // Force a fresh factorization on the retry.
        self.factor_dt = None;
        Err(StepError::NoConvergence(history))
    }
}
