//! The static solver: load stepping in pseudo-time `t` in [0, 1] with adaptive increments and
//! cut-back, full Newton–Raphson with the consistent tangent and a line search, convergence on
//! the relative force residual and the relative energy norm (and the volumetric residual of
//! the mixed element).
//!
//! On large systems the Newton correction is solved by GMRES preconditioned with the last
//! factorization of the tangent ([`TangentUpdate::Lagged`]): the iterates are those of full
//! Newton (to the linear tolerance) while most iterations cost a few triangular solves
//! instead of a numeric factorization.

use super::element::ElementFailure;
use super::krylov::Gmres;
use super::linear::{Factorization, LinearError, SparseSolver};
use super::model::{Formulation, Model};
use super::system::{ElementState, SetupError, System};
use serde::Serialize;
use std::time::Instant;

#[derive(Debug, Clone, PartialEq)]
pub struct StaticOptions {
    /// Initial number of increments: the first increment is `1 / steps`.
    pub steps: usize,
    /// Largest increment (default `1 / steps`).
    pub max_increment: Option<f64>,
    /// Smallest increment before giving up.
    pub min_increment: f64,
    pub max_iterations: usize,
    /// Force residual relative to the first residual of the increment.
    pub residual_tol: f64,
    /// Energy norm `|du . R|` relative to that of the first iteration of the increment.
    pub energy_tol: f64,
    pub line_search: bool,
    /// Residual norm past which an increment is considered diverging (relative to its first).
    pub divergence_ratio: f64,
    /// How the tangent's factorization is kept between iterations.
    pub tangent: TangentUpdate,
    /// Incremental stabilization: each node is tied to its last converged position by a
    /// spring `stabilization * mu_max * h` (mN/mm, `h` the mean edge length), which holds
    /// modes that only contact holds once the contact has grown. `0` is off. Settling
    /// increments at full load remove it, or reduce it to a tenth when the body is not
    /// stable without it (see [`solve_static_from`]).
    pub stabilization: f64,
    /// Start each increment from the last one extrapolated linearly in the load (a secant
    /// predictor) instead of from the last converged state.
    pub predictor: bool,
}

/// When the tangent is factorized.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TangentUpdate {
    /// `Full` below [`LAGGED_FROM_EQUATIONS`] free unknowns, `Lagged` from there on.
    Auto,
    /// Factorize the current tangent at every iteration.
    Full,
    /// Solve the current tangent by GMRES preconditioned with the last factorization;
    /// factorize again when GMRES needs more than [`KRYLOV_REFRESH`] iterations or fails.
    Lagged,
}

/// Systems from this size on use the lagged tangent under [`TangentUpdate::Auto`]: below
/// it a factorization costs little more than a few triangular solves.
pub const LAGGED_FROM_EQUATIONS: usize = 20_000;
/// GMRES iterations past which the next correction refactorizes (its preconditioner has
/// gone stale).
pub const KRYLOV_REFRESH: usize = 5;
/// GMRES iterations before giving up on the old factor for this correction: one triangular
/// solve costs about a tenth of a factorization on the breast meshes.
const KRYLOV_MAX: usize = 8;
/// Length of the last load increment of a stabilized solve.
const FINAL_INCREMENT: f64 = 0.01;
/// Smallest factor the secant line search takes.
const LINE_SEARCH_FLOOR: f64 = 0.1;
/// Relative residual to which a factorized Newton correction is refined.
const CORRECTION_ACCURACY: f64 = 1e-10;
/// An increment whose residual is not below half of what it was this many iterations
/// earlier (checked from iteration `STALL_WINDOW + 2` on) is given up and cut to a quarter.
const STALL_WINDOW: usize = 4;
/// Bounds of the forcing term (the linear solve's relative residual) of the inexact Newton
/// iteration under the lagged tangent (Eisenstat & Walker 1996, choice 2).
const FORCING_MAX: f64 = 0.1;
const FORCING_MIN: f64 = 1e-8;

impl Default for StaticOptions {
    fn default() -> Self {
        Self {
            steps: 10,
            max_increment: None,
            min_increment: 1e-4,
            max_iterations: 20,
            residual_tol: 1e-8,
            energy_tol: 1e-14,
            line_search: true,
            divergence_ratio: 1e8,
            tangent: TangentUpdate::Auto,
            stabilization: 0.0,
            predictor: false,
        }
    }
}

/// One Newton iteration in the solver log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationRecord {
    /// Increment number (1-based, counting accepted and rejected attempts).
    pub step: usize,
    pub iteration: usize,
    /// Pseudo-time targeted by the increment.
    pub t: f64,
    /// Force residual norm relative to the first of the increment.
    pub residual: f64,
    /// Absolute force residual norm, mN.
    pub residual_mn: f64,
    /// Energy norm of the last correction relative to the first of the increment.
    pub energy: f64,
    /// Line-search factor used for the correction that led here.
    pub line_search: f64,
    /// Seconds since the solve started.
    pub seconds: f64,
}

/// What the observer is told after each iteration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Progress {
    pub step: usize,
    pub iteration: usize,
    pub t: f64,
    pub residual: f64,
    /// Fraction of the load path completed (accepted increments), 0..1.
    pub fraction: f64,
}

/// Progress reporting and cooperative cancellation.
pub trait Observer: Sync {
    fn progress(&self, _p: &Progress) {}
    /// Called after each accepted increment with its pseudo-time and the state (nodal
    /// displacements first, `3 n + k`, then pressures).
    fn increment_converged(&self, _t: f64, _state: &[f64]) {}
    fn cancelled(&self) -> bool {
        false
    }
}

/// An observer that ignores everything.
pub struct Silent;
impl Observer for Silent {}

#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Timings {
    pub assembly_s: f64,
    pub factorization_s: f64,
    /// Triangular solves, and GMRES under the lagged tangent.
    pub solve_s: f64,
    pub total_s: f64,
    /// Numeric factorizations.
    pub factorizations: usize,
    /// GMRES iterations (matrix products) under the lagged tangent.
    pub krylov_iterations: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct StaticSolution {
    /// Nodal displacement, mm.
    pub displacement: Vec<[f64; 3]>,
    /// Nodal pressure (kPa, mean over regions meeting at the node) for the mixed element.
    pub pressure: Option<Vec<f64>>,
    /// Mean pressure unknown of each tet (kPa) for the mixed elements.
    pub element_pressure: Option<Vec<f64>>,
    /// Reaction force (mN) summed over each constraint's node set, in model order.
    pub reactions_mn: Vec<[f64; 3]>,
    /// Displacement of the nodes of each embedded body (model order), mm.
    pub embedded_displacement: Vec<Vec<[f64; 3]>>,
    pub log: Vec<IterationRecord>,
    pub increments: usize,
    pub cutbacks: usize,
    pub newton_iterations: usize,
    pub equations: usize,
    pub factorization: Factorization,
    pub ordering: Option<super::linear::OrderingReport>,
    pub timings: Timings,
    /// The stabilization springs left on at the end, as a fraction of
    /// [`StaticOptions::stabilization`] (0: fully settled), and the residual the state has
    /// without them, relative to a load increment's: when the spring-free settling does not
    /// converge, the last settled state is kept and this says how far from equilibrium.
    pub stabilization_left: f64,
    pub unstabilized_residual: f64,
    /// The converged unknowns: displacements `3 n + k`, then pressures (a warm start).
    #[serde(skip)]
    pub state: Vec<f64>,
}

#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    #[error("invalid model: {0}")]
    Setup(#[from] SetupError),
    #[error("element {element} inverted at t = {t:.4} and the increment could not be cut further")]
    ElementInversion { element: usize, t: f64 },
    #[error(
        "Newton did not converge at t = {t:.4} (increment {dt:.2e}); residual history {history:?}"
    )]
    NonConvergence { t: f64, dt: f64, history: Vec<f64> },
    #[error(transparent)]
    Linear(#[from] LinearError),
    #[error("cancelled")]
    Cancelled,
}

enum StepFailure {
    Inversion(usize),
    NoConvergence(Vec<f64>),
    /// Converging too slowly to finish (see [`STALL_WINDOW`]).
    Stalled(Vec<f64>),
    Linear(LinearError),
    Cancelled,
}

/// Solves the static problem `R(x, t) = 0` from `t = 0` to `t = 1`.
pub fn solve_static(
    model: &Model,
    opts: &StaticOptions,
    observer: &dyn Observer,
) -> Result<StaticSolution, SolveError> {
    solve_static_from(model, opts, None, observer)
}

/// [`solve_static`] with Newton started from `initial` (all unknowns, displacements then
/// pressures) instead of zero: with a guess close to the solution, `opts.steps = 1` reaches
/// the full load in one increment (cut-backs still apply).
pub fn solve_static_from(
    model: &Model,
    opts: &StaticOptions,
    initial: Option<&[f64]>,
    observer: &dyn Observer,
) -> Result<StaticSolution, SolveError> {
    let start = Instant::now();
    let mut sys = System::new(model)?;
    let kind = match (model.formulation, sys.is_symmetric()) {
        (_, false) => Factorization::Lu,
        (Formulation::Tet4, true) => Factorization::Cholesky,
        (Formulation::Mini | Formulation::Tet10, true) => Factorization::Ldlt,
    };
    let mut linear = SparseSolver::new(kind).with_positions(sys.equation_positions());
    let n_dofs = sys.dofs.n_dofs;
    let lagged = match opts.tangent {
        TangentUpdate::Full => false,
        TangentUpdate::Lagged => true,
        TangentUpdate::Auto => sys.dofs.n_eq >= LAGGED_FROM_EQUATIONS,
    };
    let mut x = match initial {
        Some(x0) if x0.len() == n_dofs => x0.to_vec(),
        _ => vec![0.0; n_dofs],
    };
    let mut state = sys.initial_state();
    let mut ctx = Newton {
        residual: vec![0.0; n_dofs],
        values: vec![0.0; sys.assembler.pattern.nnz()],
        trial_x: vec![0.0; n_dofs],
        trial_residual: vec![0.0; n_dofs],
        trial_values: vec![0.0; sys.assembler.pattern.nnz()],
        rhs: vec![0.0; sys.dofs.n_eq],
        timings: Timings::default(),
        log: Vec::new(),
        start,
        volume_ref: 1e-3 * model.mesh.volume()
            / (sys.dofs.pressure_node.len().max(1) as f64).sqrt(),
        last_iterations: 0,
        gmres: lagged.then(|| Gmres::new(sys.dofs.n_eq, KRYLOV_MAX)),
        factorized: false,
        last_krylov: 0,
        lag_in_increment: true,
        scale: None,
        predicted: false,
        stabilizer: None,
        step_cap: None,
    };
    if opts.stabilization > 0.0 {
        let mu = model
            .materials
            .iter()
            .map(|m| m.initial_shear_modulus())
            .fold(0.0, f64::max);
        let k = opts.stabilization * mu * model.mesh.mean_edge_length();
        ctx.stabilizer = Some(Stabilizer::new(&sys, k, n_dofs));
    }

    let dt_max = opts
        .max_increment
        .unwrap_or(1.0 / opts.steps.max(1) as f64)
        .min(1.0);
    let mut dt = (1.0 / opts.steps.max(1) as f64).min(dt_max);
    let mut t = 0.0;
    let mut increments = 0;
    let mut cutbacks = 0;
    let mut newton_iterations = 0;
    let mut attempt = 0;
    // The last converged increment, for the predictor: (state before it, its length).
    let mut previous: Option<(Vec<f64>, f64)> = None;
    let mut predict = opts.predictor;
    while t < 1.0 - 1e-12 {
        let mut t_new = if t + dt > 1.0 - 1e-9 { 1.0 } else { t + dt };
        // A stabilized path ends on a short increment: the springs' force at the end is
        // proportional to the last increment's motion, and the settling has less to remove.
        if ctx.stabilizer.is_some() && t_new == 1.0 && t < 1.0 - FINAL_INCREMENT - 1e-9 {
            t_new = 1.0 - FINAL_INCREMENT;
        }
        attempt += 1;
        let mut x_trial = x.clone();
        // Predictor: extrapolate the last increment's change linearly in the load (a secant
        // start, so contact fronts and large strains start near where they will be). Dropped
        // for the retry after a failed increment.
        if let Some(st) = ctx.stabilizer.as_mut() {
            st.x_ref.copy_from_slice(&x);
        }
        ctx.predicted = predict && previous.is_some();
        if let (true, Some((x_before, dt_before))) = (predict, previous.as_ref()) {
            let ratio = (t_new - t) / dt_before;
            for ((xt, &xc), &xb) in x_trial.iter_mut().zip(&x).zip(x_before) {
                *xt += ratio * (xc - xb);
            }
        }
        let mut state_trial = state.clone();
        match ctx.increment(
            &mut sys,
            &mut linear,
            &mut x_trial,
            &mut state_trial,
            t_new,
            attempt,
            t,
            opts,
            observer,
        ) {
            Ok(iters) => {
                newton_iterations += iters;
                previous = Some((std::mem::replace(&mut x, x_trial), t_new - t));
                predict = opts.predictor;
                state = state_trial;
                t = t_new;
                increments += 1;
                observer.increment_converged(t, &x);
                if iters <= 6 {
                    dt = (dt * 1.5).min(dt_max);
                }
                tracing::debug!(
                    t,
                    iters,
                    seconds = ctx.start.elapsed().as_secs_f64(),
                    assembly_s = ctx.timings.assembly_s,
                    factorization_s = ctx.timings.factorization_s,
                    solve_s = ctx.timings.solve_s,
                    factorizations = ctx.timings.factorizations,
                    krylov = ctx.timings.krylov_iterations,
                    "increment converged"
                );
            }
            Err(fail) => {
                let dt_failed = t_new - t;
                newton_iterations += ctx.last_iterations;
                if let StepFailure::Cancelled = fail {
                    return Err(SolveError::Cancelled);
                }
                // a stalled increment was far from what Newton can take in one go: a quarter
                // (a half stalls again more often than not on the breast between plates)
                let cut = if matches!(fail, StepFailure::Stalled(_)) {
                    0.25
                } else {
                    0.5
                };
                if dt_failed * cut < opts.min_increment {
                    return Err(match fail {
                        StepFailure::Inversion(element) => {
                            SolveError::ElementInversion { element, t: t_new }
                        }
                        StepFailure::NoConvergence(history) | StepFailure::Stalled(history) => {
                            SolveError::NonConvergence {
                                t: t_new,
                                dt: dt_failed,
                                history,
                            }
                        }
                        StepFailure::Linear(e) => SolveError::Linear(e),
                        StepFailure::Cancelled => SolveError::Cancelled,
                    });
                }
                cutbacks += 1;
                dt = dt_failed * cut;
                predict = false;
                tracing::debug!(t = t_new, dt, "increment failed; cutting back");
            }
        }
    }

    // Settle: the stabilized equilibrium carries the springs' forces `k (x - x_ref)` of the
    // last increment; drop them, or if that does not converge keep a tenth of them. The
    // settling corrections are capped at one element length per node: without the springs
    // the tangent may be nearly singular or indefinite along the mode they held (a breast
    // squeezed between frictionless plates can shear sideways), and a full Newton step along
    // it is far outside where its contact set holds. When dropping the springs makes the
    // residual grow, the springs were all that held that mode there (the state is unstable
    // without them) and the settled state is kept, with its unstabilized residual.
    let mut stabilization_left = 0.0;
    let mut unstabilized_residual = 0.0;
    if let Some(k0) = ctx.stabilizer.as_ref().map(|s| s.k) {
        // tolerances of the settling: relative to the residual of a full-size increment
        ctx.scale = ctx
            .scale
            .map(|(s, dt)| (s * dt_max / dt.max(1e-300), dt_max));
        // springs none, then a tenth as stiff, then none again; past that the state with the
        // weak springs is kept (below)
        const FACTORS: [f64; 3] = [0.0, 0.1, 0.0];
        let mut done = false;
        ctx.step_cap = Some(model.mesh.mean_edge_length());
        // the end of the load path is itself a converged state, with the full springs: when
        // no settling converges, that one is kept (below)
        let mut last_settled = 1.0;
        for f in FACTORS {
            if let Some(st) = ctx.stabilizer.as_mut() {
                st.k = k0 * f;
                st.x_ref.copy_from_slice(&x);
            }
            ctx.predicted = false;
            attempt += 1;
            let mut x_trial = x.clone();
            let mut state_trial = state.clone();
            match ctx.increment(
                &mut sys,
                &mut linear,
                &mut x_trial,
                &mut state_trial,
                1.0,
                attempt,
                1.0,
                opts,
                observer,
            ) {
                Ok(iters) => {
                    newton_iterations += iters;
                    increments += 1;
                    x = x_trial;
                    state = state_trial;
                    tracing::debug!(factor = f, iters, "stabilization settled");
                    last_settled = f;
                    if f == 0.0 {
                        done = true;
                        break;
                    }
                }
                Err(StepFailure::Cancelled) => return Err(SolveError::Cancelled),
                Err(_) => {
                    newton_iterations += ctx.last_iterations;
                    cutbacks += 1;
                    tracing::debug!(factor = f, "settling failed");
                    if f > 0.0 {
                        // the state is unchanged: dropping the springs again would fail alike
                        break;
                    }
                }
            }
        }
        if !done {
            // The springs that are left: measure the residual without them and keep the state
            // (the last converged one: a failed settling attempt leaves `x` untouched).
            stabilization_left = last_settled;
            if let Some(st) = ctx.stabilizer.as_mut() {
                st.k = 0.0;
            }
            let _ = sys.evaluate(&x, &mut state, 1.0, &mut ctx.residual, None);
            let (f, _) = ctx.norms(&sys, &ctx.residual);
            unstabilized_residual = f / ctx.scale.map_or(1.0, |(s, _)| s.max(1e-300));
            tracing::warn!(
                stabilization_left,
                unstabilized_residual,
                "the spring-free settling did not converge; keeping the settled state"
            );
        }
    }
    // A translation only inertia holds: put the mass centre back (exact when settled: the pin
    // then carries no load; with springs left it carries their small share, in the reactions).
    super::mass_centre::hold_mass_centre(model, &mut x);
    // Reactions and outputs at the converged state.
    let _ = sys.evaluate(&x, &mut state, 1.0, &mut ctx.residual, None);
    let reactions_mn = model
        .constraints
        .iter()
        .map(|c| {
            let mut r = [0.0; 3];
            for &n in &c.nodes {
                for k in 0..3 {
                    if c.components[k] {
                        r[k] += ctx.residual[3 * n + k];
                    }
                }
            }
            r
        })
        .collect();
    let n_nodes = model.mesh.n_nodes();
    let displacement = (0..n_nodes)
        .map(|n| [x[3 * n], x[3 * n + 1], x[3 * n + 2]])
        .collect();
    let pressure = (model.formulation != Formulation::Tet4).then(|| {
        let mut p = vec![0.0; n_nodes];
        let mut c = vec![0usize; n_nodes];
        for (i, &n) in sys.dofs.pressure_node.iter().enumerate() {
            p[n] += x[sys.dofs.pressure_dof(i)];
            c[n] += 1;
        }
        p.iter()
            .zip(&c)
            .map(|(p, &c)| if c > 0 { p / c as f64 } else { 0.0 })
            .collect()
    });
    let element_pressure = (model.formulation != Formulation::Tet4).then(|| {
        sys.dofs
            .tet_pressure
            .iter()
            .map(|ps| ps.iter().map(|&q| x[sys.dofs.pressure_dof(q)]).sum::<f64>() / 4.0)
            .collect()
    });
    ctx.timings.total_s = start.elapsed().as_secs_f64();
    Ok(StaticSolution {
        displacement,
        pressure,
        element_pressure,
        reactions_mn,
        embedded_displacement: sys.embedded_displacements(&x),
        log: ctx.log,
        increments,
        cutbacks,
        newton_iterations,
        equations: sys.dofs.n_eq,
        factorization: linear.used(),
        ordering: linear.ordering.clone(),
        timings: ctx.timings,
        stabilization_left,
        unstabilized_residual,
        state: x,
    })
}

struct Newton {
    residual: Vec<f64>,
    values: Vec<f64>,
    trial_x: Vec<f64>,
    trial_residual: Vec<f64>,
    trial_values: Vec<f64>,
    rhs: Vec<f64>,
    timings: Timings,
    log: Vec<IterationRecord>,
    start: Instant,
    volume_ref: f64,
    last_iterations: usize,
    /// The workspace of the lagged tangent's GMRES (`None` under the full tangent).
    gmres: Option<Gmres>,
    /// Whether `linear` holds a factorization to precondition with.
    factorized: bool,
    /// GMRES iterations of the last lagged correction.
    last_krylov: usize,
    /// Cleared when GMRES fails within an increment: the rest of it factorizes.
    lag_in_increment: bool,
    /// First residual of the last unpredicted increment and that increment's length.
    scale: Option<(f64, f64)>,
    /// Whether this increment starts from the predictor.
    predicted: bool,
    /// Incremental stabilization, when on.
    stabilizer: Option<Stabilizer>,
    /// Largest nodal move of one correction, mm (settling increments only; see
    /// [`cap_nodal_step`]).
    step_cap: Option<f64>,
}

/// Scales the correction `du` (by equation; `eq` maps `3 n + k` to equations) so that no
/// node moves more than `cap` mm, and returns the factor. Without its springs the tangent
/// of a breast squeezed between frictionless plates is nearly singular, even indefinite,
/// along a sideways shear: the full Newton step there is tens of millimetres long and
/// lands far outside where the contact set it was computed with holds. Steps of at most an
/// element walk along that mode instead (a trust region in the max norm).
fn cap_nodal_step(eq: &[u32], du: &mut [f64], cap: f64) -> f64 {
    let mut largest = 0.0f64;
    for node in eq.chunks_exact(3) {
        let d2: f64 = node
            .iter()
            .filter(|&&q| q != super::dofs::NONE)
            .map(|&q| du[q as usize] * du[q as usize])
            .sum();
        largest = largest.max(d2);
    }
    let largest = largest.sqrt();
    if largest <= cap || !largest.is_finite() {
        return 1.0;
    }
    let scale = cap / largest;
    du.iter_mut().for_each(|v| *v *= scale);
    scale
}

/// The springs of [`StaticOptions::stabilization`]: residual `k (x - x_ref)` and tangent
/// `k I` on every free displacement unknown.
struct Stabilizer {
    /// Spring per node and direction, mN/mm.
    k: f64,
    /// Position of each equation's diagonal in the tangent values.
    diagonal: Vec<usize>,
    /// The last converged state.
    x_ref: Vec<f64>,
    /// Displacement unknowns (`3 * nodes`); pressures and bubbles are left alone.
    n_displacement: usize,
}

impl Stabilizer {
    fn new(sys: &System, k: f64, n_dofs: usize) -> Self {
        let p = &sys.assembler.pattern;
        let diagonal = (0..p.n)
            .map(|q| {
                let rows = &p.row_idx[p.col_ptr[q]..p.col_ptr[q + 1]];
                p.col_ptr[q] + rows.binary_search(&q).unwrap_or(0)
            })
            .collect();
        Self {
            k,
            diagonal,
            x_ref: vec![0.0; n_dofs],
            n_displacement: 3 * sys.model.mesh.n_nodes(),
        }
    }

    fn apply(&self, eq: &[u32], x: &[f64], residual: &mut [f64], values: &mut [f64]) {
        if self.k == 0.0 {
            return;
        }
        for (d, &q) in eq.iter().enumerate().take(self.n_displacement) {
            if q != super::dofs::NONE {
                residual[d] += self.k * (x[d] - self.x_ref[d]);
                values[self.diagonal[q as usize]] += self.k;
            }
        }
    }
}

impl Newton {
    /// Norms of the free residual: (force, volumetric).
    fn norms(&self, sys: &System, r: &[f64]) -> (f64, f64) {
        sys.dofs.free_norms(r)
    }

    fn eval_into_trial(
        &mut self,
        sys: &mut System,
        state: &mut ElementState,
        t: f64,
    ) -> Result<(), usize> {
        let t0 = Instant::now();
        let res = sys.evaluate(
            &self.trial_x,
            state,
            t,
            &mut self.trial_residual,
            Some(&mut self.trial_values),
        );
        if let (Ok(_), Some(st)) = (&res, &self.stabilizer) {
            st.apply(
                &sys.dofs.eq,
                &self.trial_x,
                &mut self.trial_residual,
                &mut self.trial_values,
            );
        }
        self.timings.assembly_s += t0.elapsed().as_secs_f64();
        match res {
            Ok(_) => Ok(()),
            Err((e, ElementFailure::Inverted { .. })) | Err((e, ElementFailure::Condensation)) => {
                Err(e)
            }
        }
    }

    /// `du . R` over free unknowns.
    fn directional(&self, sys: &System, du: &[f64], r: &[f64]) -> f64 {
        let mut s = 0.0;
        for (d, &q) in sys.dofs.eq.iter().enumerate() {
            if q != super::dofs::NONE {
                s += du[q as usize] * r[d];
            }
        }
        s
    }

    #[allow(clippy::too_many_arguments)]
    fn increment(
        &mut self,
        sys: &mut System,
        linear: &mut SparseSolver,
        x: &mut [f64],
        state: &mut ElementState,
        t: f64,
        step: usize,
        t_prev: f64,
        opts: &StaticOptions,
        observer: &dyn Observer,
    ) -> Result<usize, StepFailure> {
        self.last_iterations_reset();
        // Prescribed values at the new time.
        sys.dofs.apply_prescribed(sys.model, t, x);
        self.trial_x.copy_from_slice(x);
        if let Err(e) = self.eval_into_trial(sys, state, t) {
            return Err(StepFailure::Inversion(e));
        }
        std::mem::swap(&mut self.residual, &mut self.trial_residual);
        std::mem::swap(&mut self.values, &mut self.trial_values);
        let (f0, _) = self.norms(sys, &self.residual);
        // Tolerances are relative to the residual a plain (unpredicted) start would have: a
        // predicted start begins closer, which must not tighten the absolute tolerance.
        let force_scale = match self.scale {
            Some((scale, dt)) if self.predicted && dt > 0.0 => f0.max(scale * (t - t_prev) / dt),
            // a settling increment at fixed load: the scale of the load increments
            Some((scale, _)) if t <= t_prev => f0.max(scale),
            _ => f0,
        }
        .max(1e-300);
        if !self.predicted && t > t_prev {
            self.scale = Some((f0, t - t_prev));
        }
        let mut history = vec![1.0];
        let mut energy0 = f64::NAN;
        let mut energy_rel = f64::INFINITY;
        let mut eta_used = 1.0;
        let n_eq = sys.dofs.n_eq;
        let mut du = vec![0.0; n_eq];
        self.lag_in_increment = true;
        let mut forcing = FORCING_MAX;
        let mut prev_rel = 1.0;
        let mut best_rel = f64::INFINITY;
        let mut rel0 = f64::NAN;
        // Dropping the last springs can only remove the residual they leave: when it grows
        // instead, the body is walking off along a mode nothing but the springs held (an
        // unstable one) and the attempt is given up early.
        let spring_free_settling =
            self.step_cap.is_some() && self.stabilizer.as_ref().is_some_and(|st| st.k == 0.0);
        for it in 0..=opts.max_iterations {
            if observer.cancelled() {
                return Err(StepFailure::Cancelled);
            }
            let (f, v) = self.norms(sys, &self.residual);
            let rel = f / force_scale;
            if it > 0 {
                history.push(rel);
            }
            self.log.push(IterationRecord {
                step,
                iteration: it,
                t,
                residual: rel,
                residual_mn: f,
                energy: if it == 0 { 1.0 } else { energy_rel },
                line_search: eta_used,
                seconds: self.start.elapsed().as_secs_f64(),
            });
            observer.progress(&Progress {
                step,
                iteration: it,
                t,
                residual: rel,
                fraction: t_prev,
            });
            tracing::trace!(
                t,
                it,
                rel,
                energy_rel,
                eta = eta_used,
                seconds = self.start.elapsed().as_secs_f64(),
                "newton iteration"
            );
            if !rel.is_finite() || rel > opts.divergence_ratio {
                return Err(StepFailure::NoConvergence(history));
            }
            // Lost: far above the best iterate and above the start. A smaller increment is
            // cheaper than the remaining iterations (which rarely recover from here).
            if it >= 3 && rel > 1.0 && rel > 10.0 * best_rel {
                self.last_iterations = it;
                return Err(StepFailure::NoConvergence(history));
            }
            // Stalled: less than halved over the last four iterations (the line search keeps
            // cutting the steps while contact nodes flip). A quarter of the increment costs
            // fewer iterations than crawling on.
            if self.step_cap.is_none()
                && it >= STALL_WINDOW + 2
                && rel > 0.5 * history[it - STALL_WINDOW]
            {
                self.last_iterations = it;
                tracing::debug!(t, it, rel, "increment stalled");
                return Err(StepFailure::Stalled(history));
            }
            if it == 0 {
                rel0 = rel;
            }
            if spring_free_settling && it >= 2 && rel > 10.0 * rel0.max(opts.residual_tol) {
                self.last_iterations = it;
                tracing::debug!(
                    t,
                    it,
                    rel,
                    "settling: the residual grows without the springs"
                );
                return Err(StepFailure::Stalled(history));
            }
            best_rel = best_rel.min(rel);
            let volume_ok = v <= opts.residual_tol * self.volume_ref;
            let converged = (f0 == 0.0 && volume_ok)
                || (it > 0
                    && rel <= opts.residual_tol
                    && energy_rel <= opts.energy_tol
                    && volume_ok)
                || (it > 0 && f <= 1e-13 * force_scale.max(1.0) && volume_ok);
            if converged {
                self.last_iterations = it;
                return Ok(it);
            }
            if it == opts.max_iterations {
                break;
            }
            // Newton correction: K du = -R on free equations.
            for (d, &q) in sys.dofs.eq.iter().enumerate() {
                if q != super::dofs::NONE {
                    self.rhs[q as usize] = -self.residual[d];
                }
            }
            if it > 0 {
                // Eisenstat–Walker choice 2, safeguarded against a sudden drop
                let ew = 0.9 * (rel / prev_rel).powi(2);
                let floor = 0.9 * forcing * forcing;
                forcing = if floor > 0.1 { ew.max(floor) } else { ew };
                // no sharper than the tolerance still to be gained needs
                forcing = forcing
                    .max(0.5 * opts.residual_tol / rel.max(1e-300))
                    .clamp(FORCING_MIN, FORCING_MAX);
            }
            prev_rel = rel;
            self.correction(sys, linear, &mut du, forcing)?;
            if let Some(cap) = self.step_cap {
                let scale = cap_nodal_step(&sys.dofs.eq, &mut du, cap);
                if scale < 1.0 {
                    tracing::trace!(scale, "correction capped");
                }
            }
            let s0 = self.directional(sys, &du, &self.residual);
            let e = s0.abs();
            if it == 0 {
                energy0 = e.max(1e-300);
            }
            energy_rel = e / energy0;

            // Line search on s(eta) = du . R(x + eta du).
            let mut eta = 1.0;
            let mut best: Option<(f64, f64)> = None; // (eta, |s|)
            let mut inverted = None;
            let mut accepted = false;
            for trial in 0..8 {
                self.trial_x.copy_from_slice(x);
                for (d, &q) in sys.dofs.eq.iter().enumerate() {
                    if q != super::dofs::NONE {
                        self.trial_x[d] += eta * du[q as usize];
                    }
                }
                let mut st = state.clone();
                match self.eval_into_trial(sys, &mut st, t) {
                    Err(e) => {
                        tracing::trace!(element = e, eta, "line search: element inverted");
                        inverted = Some(e);
                        eta *= 0.5;
                        continue;
                    }
                    Ok(()) => {
                        let s = self.directional(sys, &du, &self.trial_residual);
                        let good = !opts.line_search || s.abs() <= 0.9 * s0.abs() || trial >= 4;
                        if best.is_none_or(|(_, bs)| s.abs() < bs) {
                            best = Some((eta, s.abs()));
                        }
                        if good && s.is_finite() {
                            *state = st;
                            accepted = true;
                            break;
                        }
                        // secant step towards s = 0, kept in [0.1, 1]
                        let next = if (s0 - s).abs() > 0.0 {
                            eta * s0 / (s0 - s)
                        } else {
                            0.5 * eta
                        };
                        eta = next.clamp(LINE_SEARCH_FLOOR, 1.0);
                    }
                }
            }
            if !accepted {
                match best {
                    Some((b, _)) => {
                        // re-evaluate at the best factor seen
                        eta = b;
                        self.trial_x.copy_from_slice(x);
                        for (d, &q) in sys.dofs.eq.iter().enumerate() {
                            if q != super::dofs::NONE {
                                self.trial_x[d] += eta * du[q as usize];
                            }
                        }
                        if let Err(e) = self.eval_into_trial(sys, state, t) {
                            return Err(StepFailure::Inversion(e));
                        }
                    }
                    None => {
                        // every trial inverted an element
                        self.last_iterations = it + 1;
                        return Err(StepFailure::Inversion(inverted.unwrap_or(0)));
                    }
                }
            }
            eta_used = eta;
            x.copy_from_slice(&self.trial_x);
            std::mem::swap(&mut self.residual, &mut self.trial_residual);
            std::mem::swap(&mut self.values, &mut self.trial_values);
        }
        self.last_iterations = opts.max_iterations;
        Err(StepFailure::NoConvergence(history))
    }

    /// The Newton correction `K du = rhs` on the current tangent `self.values`; under the
    /// lagged tangent to the relative residual `forcing`.
    fn correction(
        &mut self,
        sys: &System,
        linear: &mut SparseSolver,
        du: &mut [f64],
        forcing: f64,
    ) -> Result<(), StepFailure> {
        let pattern = &sys.assembler.pattern;
        if let Some(gmres) = self
            .gmres
            .as_mut()
            .filter(|_| self.factorized && self.lag_in_increment)
        {
            if self.last_krylov <= KRYLOV_REFRESH {
                let t0 = Instant::now();
                let values = &self.values;
                let precondition: &SparseSolver = linear;
                let out = gmres.solve(
                    |v, out| pattern.matvec(values, v, out),
                    |v| precondition.apply_inverse(v),
                    &self.rhs,
                    du,
                    forcing,
                    KRYLOV_MAX,
                );
                self.timings.solve_s += t0.elapsed().as_secs_f64();
                self.timings.krylov_iterations += out.iterations;
                self.last_krylov = out.iterations;
                if out.converged {
                    return Ok(());
                }
                // the tangent is changing fast (contact): full Newton for this increment
                self.lag_in_increment = false;
                tracing::debug!(
                    ?out,
                    "lagged tangent: GMRES did not converge; refactorizing"
                );
            }
        }
        let t0 = Instant::now();
        linear
            .factorize(pattern, &self.values)
            .map_err(StepFailure::Linear)?;
        self.timings.factorization_s += t0.elapsed().as_secs_f64();
        self.timings.factorizations += 1;
        self.factorized = true;
        self.last_krylov = 0;
        let t0 = Instant::now();
        du.copy_from_slice(&self.rhs);
        // as accurate as the lagged corrections need, far below the Newton tolerances
        linear
            .solve_to(pattern, du, CORRECTION_ACCURACY)
            .map_err(StepFailure::Linear)?;
        self.timings.solve_s += t0.elapsed().as_secs_f64();
        Ok(())
    }

    fn last_iterations_reset(&mut self) {
        self.last_iterations = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::dofs::NONE;

    #[test]
    fn a_capped_step_moves_no_node_farther_than_the_cap_and_keeps_its_direction() {
        // three nodes; node 1's y is constrained
        let eq = [0, 1, 2, 3, NONE, 4, 5, 6, 7];
        let mut du = vec![3.0, 4.0, 0.0, 1.0, 0.5, 0.2, 0.1, 0.0];
        let before = du.clone();
        let scale = cap_nodal_step(&eq, &mut du, 2.5);
        // the largest node moves |(3, 4, 0)| = 5
        assert!((scale - 0.5).abs() < 1e-15);
        for (a, b) in du.iter().zip(&before) {
            assert!((a - 0.5 * b).abs() < 1e-15);
        }
        let largest = eq
            .chunks_exact(3)
            .map(|n| {
                n.iter()
                    .filter(|&&q| q != NONE)
                    .map(|&q| du[q as usize].powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max);
        assert!((largest - 2.5).abs() < 1e-12);
        // a step within the cap is left alone
        let mut small = vec![0.1; 8];
        assert_eq!(cap_nodal_step(&eq, &mut small, 2.5), 1.0);
        assert!(small.iter().all(|&v| v == 0.1));
    }
}
