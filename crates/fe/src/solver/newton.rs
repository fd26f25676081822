//! The Newton iteration of one load increment.
//!
//! At the increment's pseudo-time `t` (prescribed displacements and loads at `t`), from the
//! start `x_0` (the last converged state, or the predictor's extrapolation), Newton's method
//! for the free equations of `R(x, t) = 0`:
//!
//! ```text
//! K(x_k) Δx_k = −R(x_k),        x_{k+1} = x_k + η_k Δx_k,
//! ```
//!
//! with `K = ∂R/∂x` the consistent tangent and `η_k` from the line search.
//!
//! **Convergence.** With `r_k = ‖R_k‖ / ‖R_0‖` the relative force residual and
//! `e_k = |Δx_{k−1} · R_{k−1}| / |Δx_0 · R_0|` the relative energy norm of the last
//! correction, the increment has converged at the first `k >= 1` with `r_k <= residual_tol`
//! and `e_k <= energy_tol`, or with the force residual at round-off ([`RESIDUAL_FLOOR`]) (at
//! `k = 0` when `R_0 = 0`), in both cases with the volumetric residual of the mixed
//! elements below `residual_tol` times its reference ([`VOLUME_REFERENCE`]); or, without
//! the energy test, with both residuals below `sqrt(residual_tol)` and the distance to the
//! solution estimated from the last step below `displacement_tol` times the mean edge
//! length ([`displacement_converged`]: Newton's last iteration, which takes the residual
//! from 1e-7 to 1e-11 and moves no node by more than a micron, is saved). The scale
//! `‖R_0‖` is that of a plain start: a predicted start, closer to the solution, must not
//! tighten the absolute tolerance (see [`Newton::force_scale`]).
//!
//! **Giving up.** An increment is given up as diverged when `r_k` is not finite or above
//! `divergence_ratio`, as lost when far above its best iterate ([`LOST_RATIO`]), as stalled
//! when too slow to finish ([`STALL_WINDOW`]), a spring-free settling when its residual grows
//! ([`SETTLING_GROWTH`]), and after `max_iterations`; the load stepping then cuts it back.
//!
//! **Chatter.** A plate slave that flips in and out of contact from iterate to iterate is
//! held in contact until the iterates converge, and let go then if the plate would not push
//! on it (`chatter.rs`, [`CHATTER_FLIPS`](super::rules::CHATTER_FLIPS)); the stall rule
//! starts its window again from there.
//!
//! **The correction.** Under the full tangent `K Δx = −R` is factorized and solved. Under the
//! lagged tangent it is solved by GMRES preconditioned with the last factorization of `K`, to
//! the relative residual `η_k` (the forcing term) of an inexact Newton method (Eisenstat &
//! Walker 1996, *Choosing the forcing terms in an inexact Newton method*, SIAM J. Sci.
//! Comput. 17(1), choice 2):
//!
//! ```text
//! η_k = γ (r_k / r_{k−1})^2,   η_k ← max(η_k, γ η_{k−1}^2) when γ η_{k−1}^2 > 0.1,
//! η_k ← clamp(max(η_k, ½ residual_tol / r_k), η_min, η_max),
//! ```
//!
//! ([`EW_GAMMA`], [`EW_SAFEGUARD`], [`FORCING_MARGIN`], [`FORCING_MIN`], [`FORCING_MAX`]), and
//! refactorizes when GMRES is slow or fails ([`krylov_refresh`], [`krylov_budget`]: a
//! correction may spend on GMRES as many iterations as a factorization costs, estimated from
//! the factor's flops). After a refactorization the next correction lags again on the fresh
//! factor; an increment whose GMRES fails twice factorizes for the rest of it.
//!
//! **The line search** on the directional residual `s(η) = Δx · R(x + η Δx)` (the derivative
//! of the energy along the step): the full step is taken when `|s(1)| <= 0.9 |s(0)|`
//! ([`SUFFICIENT_DECREASE`]), otherwise secant steps towards `s = 0`, kept in `[0.1, 1]`
//! ([`LINE_SEARCH_FLOOR`]); a trial that inverts an element is halved ([`BACKTRACK`]). From
//! the fifth trial on any finite one is taken ([`ACCEPT_FROM_TRIAL`]); when all
//! [`LINE_SEARCH_TRIALS`] fail, the best one seen.

use super::chatter::ChatterControl;
use super::options::StaticOptions;
use super::progress::{Observer, Progress};
use super::report::{IterationRecord, SolveError, Timings};
use super::rules::{
    displacement_converged, factorization_in_krylov_iterations, krylov_budget, krylov_refresh,
    ACCEPT_FROM_TRIAL, BACKTRACK, CORRECTION_ACCURACY, EW_GAMMA, EW_SAFEGUARD, FORCING_MARGIN,
    FORCING_MAX, FORCING_MIN, KRYLOV_MIN, LAG_FAILURES, LINE_SEARCH_FLOOR, LINE_SEARCH_TRIALS,
    LOST_FROM_ITERATION, LOST_RATIO, NONZERO, RESIDUAL_FLOOR, SETTLING_CHECK_FROM, SETTLING_GROWTH,
    STALL_REDUCTION, STALL_WINDOW, SUFFICIENT_DECREASE, VOLUME_REFERENCE,
};
use super::stabilization::{cap_nodal_step, Stabilizer};
use crate::dofs::NONE;
use crate::element::ElementFailure;
use crate::krylov::Gmres;
use crate::linear::{LinearError, Precision, SparseSolver};
use crate::system::{ElementState, System};
use std::time::Instant;

/// One load increment: from the converged pseudo-time `t_prev` to `t` (`t == t_prev` for a
/// settling increment at full load).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Increment {
    /// Attempt number (1-based, counting accepted and rejected attempts).
    pub step: usize,
    pub t_prev: f64,
    pub t: f64,
}

impl Increment {
    /// `Δt = t − t_prev`.
    pub fn length(&self) -> f64 {
        self.t - self.t_prev
    }
}

/// The unknowns (displacements `3 n + k`, then pressures) and the element state that goes
/// with them (the condensed bubbles' last linearization).
#[derive(Debug, Clone)]
pub(super) struct Iterate {
    pub x: Vec<f64>,
    pub state: ElementState,
}

/// Why an increment failed.
pub(super) enum StepFailure {
    Inversion(usize),
    NoConvergence(Vec<f64>),
    /// Converging too slowly to finish (see [`STALL_WINDOW`]).
    Stalled(Vec<f64>),
    Linear(LinearError),
    Cancelled,
}

impl StepFailure {
    /// The error of a solve that cannot cut this increment (to `t`, of length `dt`) further.
    pub fn into_solve_error(self, t: f64, dt: f64) -> SolveError {
        match self {
            StepFailure::Inversion(element) => SolveError::ElementInversion { element, t },
            StepFailure::NoConvergence(history) | StepFailure::Stalled(history) => {
                SolveError::NonConvergence { t, dt, history }
            }
            StepFailure::Linear(e) => SolveError::Linear(e),
            StepFailure::Cancelled => SolveError::Cancelled,
        }
    }
}

/// The Newton solver's workspace, kept across increments: residual and tangent at the
/// current and the trial iterate, the lagged tangent's state, the log.
pub(super) struct Newton<'a> {
    pub opts: &'a StaticOptions,
    pub observer: &'a dyn Observer,
    /// Residual (all unknowns) and tangent values at the current iterate.
    pub residual: Vec<f64>,
    values: Vec<f64>,
    /// The iterate of the line search's trial and its residual and tangent.
    trial_x: Vec<f64>,
    trial_residual: Vec<f64>,
    trial_values: Vec<f64>,
    /// Right-hand side `−R` on the free equations.
    rhs: Vec<f64>,
    pub timings: Timings,
    pub log: Vec<IterationRecord>,
    pub start: Instant,
    /// Reference of the volumetric residual (see [`VOLUME_REFERENCE`]).
    volume_ref: f64,
    /// [`StaticOptions::displacement_tol`] in mm.
    displacement_tol_mm: f64,
    /// Iterations of the last increment: those it converged in or was given up after by a
    /// rule (lost, stalled, `max_iterations`, every line-search trial inverted); 0 when it
    /// diverged or a linear solve or a re-evaluation failed (those are not counted).
    pub last_iterations: usize,
    /// The workspace of the lagged tangent's GMRES (`None` under the full tangent).
    gmres: Option<Gmres>,
    /// Whether `linear` holds a factorization to precondition with.
    factorized: bool,
    /// GMRES iterations of the last lagged correction.
    last_krylov: usize,
    /// GMRES iterations a correction may spend before refactorizing ([`krylov_budget`] of the
    /// factor in `linear`).
    krylov_budget: usize,
    /// GMRES failures in this increment: from [`LAG_FAILURES`] on the rest of it factorizes.
    lag_failures: usize,
    /// First residual of the last unpredicted increment and that increment's length.
    pub scale: Option<(f64, f64)>,
    /// Whether this increment starts from the predictor.
    pub predicted: bool,
    /// Incremental stabilization, when on.
    pub stabilizer: Option<Stabilizer>,
    /// Largest nodal move of one correction, mm (settling increments only; see
    /// [`cap_nodal_step`]).
    pub step_cap: Option<f64>,
    /// Whether this increment re-solves a converged state at the same load (friction's
    /// staggering): its start is nearly in equilibrium, so its energy norm is taken against
    /// the first correction of a start with the scale's residual, `(scale / ‖R_0‖)^2` times
    /// its own (the energy goes as the square of the force), and its force scale is that of
    /// the increment it continues.
    pub restart: bool,
    /// The force scale of the last increment solved.
    last_force_scale: f64,
    /// The plates' chatter control (with plates only).
    chatter: Option<ChatterControl>,
}

/// What the residual of an iteration says about the increment.
enum Verdict {
    Iterate,
    Converged,
    /// Not finite, or past `divergence_ratio`.
    Diverged,
    /// Far above the best iterate (see [`LOST_RATIO`]).
    Lost,
    /// Too slow to finish (see [`STALL_WINDOW`]).
    Stalled,
    /// A spring-free settling whose residual grows (see [`SETTLING_GROWTH`]).
    WalksOff,
}

/// The residual history of one increment and the tests on it.
struct Monitor {
    /// `‖R_0‖`, mN, and the scale the relative residuals are taken against.
    f0: f64,
    force_scale: f64,
    /// Reference of the volumetric residual (see [`VOLUME_REFERENCE`]).
    volume_ref: f64,
    /// Relative residuals `r_0 = 1, r_1, ...` (the start is 1 by definition).
    history: Vec<f64>,
    /// The relative residual of the last iteration recorded (`r_{k−1}` at iteration `k`,
    /// the start's own at `k = 1`).
    last_rel: f64,
    /// Largest nodal move of the last step taken, mm.
    step_mm: f64,
    /// [`StaticOptions::displacement_tol`] in mm (times the mean edge length).
    displacement_tol_mm: f64,
    best: f64,
    first: f64,
    /// `|Δx_0 · R_0|` (times `energy_scale`) and the last `e_k`.
    energy0: f64,
    energy: f64,
    /// Factor on the first correction's energy norm as the reference (1 but on a restart).
    energy_scale: f64,
    /// Whether the stall rule applies (not in the settling, whose steps are capped).
    stall_rule: bool,
    /// The iteration the stall rule's window starts from (0, or where held plate slaves were
    /// released: the residual their pull left is new, and `best` starts again there).
    window_from: usize,
    /// Whether this is the spring-free settling, given up when its residual grows.
    spring_free_settling: bool,
}

impl Monitor {
    /// The relative residual of iteration `it`, recorded.
    fn record(&mut self, it: usize, f: f64) -> f64 {
        let rel = f / self.force_scale;
        if it > 0 {
            self.history.push(rel);
        }
        rel
    }

    /// Records the last step's largest nodal move, mm, and the residual it started from.
    fn record_step(&mut self, rel: f64, step_mm: f64) {
        self.last_rel = rel;
        self.step_mm = step_mm;
    }

    /// The energy norm `|Δx_k · R_k|` of iteration `it`'s correction, recorded relative to
    /// the first.
    fn record_energy(&mut self, it: usize, e: f64) {
        if it == 0 {
            self.energy0 = (e * self.energy_scale).max(NONZERO);
        }
        self.energy = e / self.energy0;
    }

    /// The tests on iteration `it`'s relative residual `rel` (force norm `f`, volumetric norm
    /// `v`), in the order they are applied.
    fn verdict(&mut self, it: usize, rel: f64, f: f64, v: f64, opts: &StaticOptions) -> Verdict {
        if !rel.is_finite() || rel > opts.divergence_ratio {
            return Verdict::Diverged;
        }
        if it >= LOST_FROM_ITERATION && rel > 1.0 && rel > LOST_RATIO * self.best {
            return Verdict::Lost;
        }
        if self.stall_rule
            && it >= self.window_from + STALL_WINDOW + 2
            && rel > STALL_REDUCTION * self.history[it - STALL_WINDOW]
        {
            return Verdict::Stalled;
        }
        if it == 0 {
            self.first = rel;
        }
        if self.spring_free_settling
            && it >= SETTLING_CHECK_FROM
            && rel > SETTLING_GROWTH * self.first.max(opts.residual_tol)
        {
            return Verdict::WalksOff;
        }
        self.best = self.best.min(rel);
        let volume_ok = v <= opts.residual_tol * self.volume_ref;
        // the displacement test stands for the energy test: it bounds the corrections still
        // to come
        let displacements_ok = displacement_converged(
            rel,
            self.last_rel,
            self.step_mm,
            self.displacement_tol_mm,
            opts.residual_tol,
            v / self.volume_ref,
        );
        let converged = (self.f0 == 0.0 && volume_ok)
            || (it > 0 && rel <= opts.residual_tol && self.energy <= opts.energy_tol && volume_ok)
            || (it > 0 && displacements_ok)
            || (it > 0 && f <= RESIDUAL_FLOOR * self.force_scale.max(1.0) && volume_ok);
        if converged {
            Verdict::Converged
        } else {
            Verdict::Iterate
        }
    }
}

/// The forcing term `η_k` of iteration `k >= 1` from the last one (`previous`) and the
/// relative residuals `rel = r_k`, `prev_rel = r_{k−1}`: Eisenstat & Walker (1996), choice 2
/// with `γ = 0.9`, `α = 2`, safeguarded against a sudden drop, and no sharper than the
/// tolerance still to be gained needs.
fn forcing_term(previous: f64, rel: f64, prev_rel: f64, residual_tol: f64) -> f64 {
    let ew = EW_GAMMA * (rel / prev_rel).powi(2);
    let safeguard = EW_GAMMA * previous * previous;
    let forcing = if safeguard > EW_SAFEGUARD {
        ew.max(safeguard)
    } else {
        ew
    };
    forcing
        .max(FORCING_MARGIN * residual_tol / rel.max(NONZERO))
        .clamp(FORCING_MIN, FORCING_MAX)
}

/// The next trial factor of the line search: the secant step towards `s(η) = 0` through
/// `s(0) = s0` and `s(eta) = s`, kept in `[LINE_SEARCH_FLOOR, 1]`.
fn secant_factor(eta: f64, s0: f64, s: f64) -> f64 {
    let next = if (s0 - s).abs() > 0.0 {
        eta * s0 / (s0 - s)
    } else {
        BACKTRACK * eta
    };
    next.clamp(LINE_SEARCH_FLOOR, 1.0)
}

/// How a line search failed.
enum LineSearchFailure {
    /// Every trial inverted an element (the first inverted one).
    EveryTrialInverted(usize),
    /// The best trial, evaluated again, inverted an element.
    Inverted(usize),
}

impl<'a> Newton<'a> {
    pub fn new(
        sys: &System,
        opts: &'a StaticOptions,
        observer: &'a dyn Observer,
        start: Instant,
    ) -> Self {
        let n_dofs = sys.dofs.n_dofs;
        let nnz = sys.assembler.pattern.nnz();
        let lagged = opts
            .tangent
            .is_lagged(sys.dofs.n_eq, !sys.model.contacts.is_empty());
        let n_pressure = sys.dofs.pressure_node.len().max(1) as f64;
        Newton {
            opts,
            observer,
            residual: vec![0.0; n_dofs],
            values: vec![0.0; nnz],
            trial_x: vec![0.0; n_dofs],
            trial_residual: vec![0.0; n_dofs],
            trial_values: vec![0.0; nnz],
            rhs: vec![0.0; sys.dofs.n_eq],
            timings: Timings::default(),
            log: Vec::new(),
            start,
            volume_ref: VOLUME_REFERENCE * sys.model.mesh.volume() / n_pressure.sqrt(),
            displacement_tol_mm: opts.displacement_tol * sys.model.mesh.mean_edge_length(),
            last_iterations: 0,
            gmres: lagged.then(|| Gmres::new(sys.dofs.n_eq, KRYLOV_MIN)),
            factorized: false,
            last_krylov: 0,
            krylov_budget: KRYLOV_MIN,
            lag_failures: 0,
            scale: None,
            predicted: false,
            stabilizer: Stabilizer::for_options(sys, opts.stabilization),
            step_cap: None,
            restart: false,
            last_force_scale: 0.0,
            chatter: (!sys.model.plates.is_empty()).then(ChatterControl::default),
        }
    }

    /// Norms of the free residual: (force, volumetric).
    pub fn norms(&self, sys: &System, r: &[f64]) -> (f64, f64) {
        sys.dofs.free_norms(r)
    }

    /// Newton's method on the increment `inc` from `current`, which holds the converged
    /// iterate on success (and is left in between on failure). Returns the iterations.
    pub fn increment(
        &mut self,
        sys: &mut System,
        linear: &mut SparseSolver,
        current: &mut Iterate,
        inc: Increment,
    ) -> Result<usize, StepFailure> {
        let result = self.iterate(sys, linear, current, inc);
        // what a converged increment holds, the plates' own law gives as well (chatter.rs)
        sys.hold_plate_contacts(&[]);
        result
    }

    /// [`Newton::increment`] with the plates' chatter control on.
    fn iterate(
        &mut self,
        sys: &mut System,
        linear: &mut SparseSolver,
        current: &mut Iterate,
        inc: Increment,
    ) -> Result<usize, StepFailure> {
        self.last_iterations = 0;
        sys.dofs.apply_prescribed(sys.model, inc.t, &mut current.x);
        self.trial_x.copy_from_slice(&current.x);
        self.eval_into_trial(sys, &mut current.state, inc.t)
            .map_err(StepFailure::Inversion)?;
        self.accept_trial();
        // no slave is held here: `increment` lets them all go after every increment
        if let Some(c) = self.chatter.as_mut() {
            sys.plate_gaps(&current.x, inc.t, &mut c.gaps);
            c.start();
        }
        let mut monitor = self.monitor(sys, inc);
        let mut du = vec![0.0; sys.dofs.n_eq];
        self.lag_failures = 0;
        let mut forcing = FORCING_MAX;
        let mut prev_rel = 1.0;
        let mut eta = 1.0;
        for it in 0..=self.opts.max_iterations {
            if self.observer.cancelled() {
                return Err(StepFailure::Cancelled);
            }
            let (f, v) = self.norms(sys, &self.residual);
            let rel = monitor.record(it, f);
            let energy = if it == 0 { 1.0 } else { monitor.energy };
            self.report(inc, it, rel, f, energy, eta);
            match monitor.verdict(it, rel, f, v, self.opts) {
                Verdict::Iterate => {}
                Verdict::Converged => {
                    let limits = [
                        self.opts.residual_tol * monitor.force_scale,
                        self.opts.residual_tol.sqrt() * monitor.force_scale,
                    ];
                    if !self.release_pulled(sys, current, inc, it, limits)? {
                        self.last_iterations = it;
                        return Ok(it);
                    }
                    monitor.window_from = it;
                    monitor.best = f64::INFINITY;
                }
                Verdict::Diverged => return Err(StepFailure::NoConvergence(monitor.history)),
                Verdict::Lost => {
                    self.last_iterations = it;
                    return Err(StepFailure::NoConvergence(monitor.history));
                }
                Verdict::Stalled => {
                    self.last_iterations = it;
                    tracing::debug!(t = inc.t, it, rel, "increment stalled");
                    return Err(StepFailure::Stalled(monitor.history));
                }
                Verdict::WalksOff => {
                    self.last_iterations = it;
                    tracing::debug!(
                        t = inc.t,
                        it,
                        rel,
                        "settling: the residual grows without the springs"
                    );
                    return Err(StepFailure::Stalled(monitor.history));
                }
            }
            if it == self.opts.max_iterations {
                break;
            }
            if it > 0 {
                forcing = forcing_term(forcing, rel, prev_rel, self.opts.residual_tol);
            }
            prev_rel = rel;
            self.direction(sys, linear, &mut du, forcing)?;
            if it == 0 && !sys.dofs.cavity_dofs.is_empty() {
                // a volume-controlled increment starts in equilibrium with only its volumes
                // off: its force scale is that of the pressure change its first correction
                // makes, as a pressure-controlled increment's would be
                let load = sys.cavity_force_change(&current.x, &du);
                if load > monitor.force_scale {
                    monitor.force_scale = load;
                    self.last_force_scale = load;
                    if !self.predicted && inc.t > inc.t_prev {
                        self.scale = Some((load, inc.length()));
                    }
                }
            }
            let s0 = self.directional(sys, &du, &self.residual);
            monitor.record_energy(it, s0.abs());
            eta = match self.line_search(sys, current, inc.t, &du, s0) {
                Ok(eta) => eta,
                Err(LineSearchFailure::EveryTrialInverted(e)) => {
                    self.last_iterations = it + 1;
                    return Err(StepFailure::Inversion(e));
                }
                Err(LineSearchFailure::Inverted(e)) => return Err(StepFailure::Inversion(e)),
            };
            monitor.record_step(rel, eta * sys.dofs.largest_nodal_move(&du));
            current.x.copy_from_slice(&self.trial_x);
            self.accept_trial();
            self.hold_chattering(sys, current, inc, it + 1);
        }
        self.last_iterations = self.opts.max_iterations;
        Err(StepFailure::NoConvergence(monitor.history))
    }

    /// After the accepted iterate `it`: holds the plate slaves that chatter (chatter.rs). The
    /// held law equals the plate's at a newly held node, so the residual and tangent stand.
    fn hold_chattering(&mut self, sys: &mut System, current: &Iterate, inc: Increment, it: usize) {
        let Some(c) = self.chatter.as_mut() else {
            return;
        };
        sys.plate_gaps(&current.x, inc.t, &mut c.gaps);
        if c.observe() {
            sys.hold_plate_contacts(c.held());
            tracing::debug!(
                t = inc.t,
                it,
                held = c.held_count(),
                "contact chatter: nodes held"
            );
        }
    }

    /// At the converged iterate `it`: releases the held plate slaves the plate would not push
    /// (chatter.rs; `limits`: the pull in mN kept, of any and of those held again) and, when
    /// there were any, evaluates the residual again without their pull. Returns whether it
    /// did (the increment goes on).
    fn release_pulled(
        &mut self,
        sys: &mut System,
        current: &mut Iterate,
        inc: Increment,
        it: usize,
        limits: [f64; 2],
    ) -> Result<bool, StepFailure> {
        let Some(c) = self.chatter.as_mut() else {
            return Ok(false);
        };
        if c.held_count() == 0 {
            return Ok(false);
        }
        // `c.gaps` are those of `current.x`: taken at the increment's start and after every
        // accepted iterate (`hold_chattering`), and a release does not move the nodes
        let released = c.release_pulled(limits[0], limits[1]);
        if released == 0 {
            return Ok(false);
        }
        sys.hold_plate_contacts(c.held());
        tracing::debug!(
            t = inc.t,
            it,
            released,
            "contact chatter: pulled nodes released"
        );
        self.trial_x.copy_from_slice(&current.x);
        self.eval_into_trial(sys, &mut current.state, inc.t)
            .map_err(StepFailure::Inversion)?;
        self.accept_trial();
        Ok(true)
    }

    /// The monitor of an increment whose first residual has just been evaluated.
    fn monitor(&mut self, sys: &System, inc: Increment) -> Monitor {
        let (f0, _) = self.norms(sys, &self.residual);
        let settling = self.step_cap.is_some();
        let force_scale = if self.restart {
            f0.max(self.last_force_scale).max(NONZERO)
        } else {
            self.force_scale(f0, inc)
        };
        self.last_force_scale = force_scale;
        Monitor {
            f0,
            force_scale,
            energy_scale: if self.restart && f0 > 0.0 {
                (force_scale / f0).powi(2)
            } else {
                1.0
            },
            volume_ref: self.volume_ref,
            history: vec![1.0],
            last_rel: f64::NAN,
            step_mm: f64::INFINITY,
            displacement_tol_mm: self.displacement_tol_mm,
            best: f64::INFINITY,
            first: f64::NAN,
            energy0: f64::NAN,
            energy: f64::INFINITY,
            stall_rule: !settling,
            window_from: 0,
            // Dropping the last springs can only remove the residual they leave: when it
            // grows instead, the body is walking off along a mode nothing but the springs
            // held (an unstable one) and the attempt is given up early.
            spring_free_settling: settling
                && self.stabilizer.as_ref().is_some_and(|st| st.k == 0.0),
        }
    }

    /// The force scale of an increment whose first residual is `f0`: the first residual a
    /// plain (unpredicted) start would have. A predicted start begins closer, which must not
    /// tighten the absolute tolerance: its scale is the last plain increment's, in proportion
    /// to the increments' lengths. A settling increment at fixed load takes the scale of the
    /// load increments. Records `f0` as the scale of the plain load increments.
    fn force_scale(&mut self, f0: f64, inc: Increment) -> f64 {
        let scale = match self.scale {
            Some((scale, dt)) if self.predicted && dt > 0.0 => f0.max(scale * inc.length() / dt),
            Some((scale, _)) if inc.t <= inc.t_prev => f0.max(scale),
            _ => f0,
        }
        .max(NONZERO);
        if !self.predicted && inc.t > inc.t_prev {
            self.scale = Some((f0, inc.length()));
        }
        scale
    }

    /// Logs iteration `it` and tells the observer.
    fn report(&mut self, inc: Increment, it: usize, rel: f64, f: f64, energy: f64, eta: f64) {
        self.log.push(IterationRecord {
            step: inc.step,
            iteration: it,
            t: inc.t,
            residual: rel,
            residual_mn: f,
            energy,
            line_search: eta,
            seconds: self.start.elapsed().as_secs_f64(),
        });
        self.observer.progress(&Progress {
            step: inc.step,
            iteration: it,
            t: inc.t,
            residual: rel,
            fraction: inc.t_prev,
        });
        tracing::trace!(
            t = inc.t,
            it,
            rel,
            energy_rel = energy,
            eta,
            seconds = self.start.elapsed().as_secs_f64(),
            "newton iteration"
        );
    }

    /// The Newton direction `du`: `K du = −R` on the free equations, solved to the relative
    /// residual `forcing` under the lagged tangent, capped per node in the settling.
    fn direction(
        &mut self,
        sys: &System,
        linear: &mut SparseSolver,
        du: &mut [f64],
        forcing: f64,
    ) -> Result<(), StepFailure> {
        for (d, &q) in sys.dofs.eq.iter().enumerate() {
            if q != NONE {
                self.rhs[q as usize] = -self.residual[d];
            }
        }
        self.correction(sys, linear, du, forcing)?;
        if let Some(cap) = self.step_cap {
            let scale = cap_nodal_step(&sys.dofs.eq, du, cap);
            if scale < 1.0 {
                tracing::trace!(scale, "correction capped");
            }
        }
        Ok(())
    }

    /// The line search on `s(η) = du · R(x + η du)` from `s(0) = s0`: the accepted factor,
    /// with the trial iterate, its residual and tangent in the trial buffers and
    /// `current.state` updated to it.
    fn line_search(
        &mut self,
        sys: &mut System,
        current: &mut Iterate,
        t: f64,
        du: &[f64],
        s0: f64,
    ) -> Result<f64, LineSearchFailure> {
        let mut eta = 1.0;
        let mut best: Option<(f64, f64)> = None; // (eta, |s|)
        let mut inverted = None;
        for trial in 0..LINE_SEARCH_TRIALS {
            self.set_trial(sys, &current.x, du, eta);
            let mut state = current.state.clone();
            if let Err(e) = self.eval_into_trial(sys, &mut state, t) {
                tracing::trace!(element = e, eta, "line search: element inverted");
                inverted = Some(e);
                eta *= BACKTRACK;
                continue;
            }
            let s = self.directional(sys, du, &self.trial_residual);
            let good = !self.opts.line_search
                || s.abs() <= SUFFICIENT_DECREASE * s0.abs()
                || trial >= ACCEPT_FROM_TRIAL;
            if best.is_none_or(|(_, bs)| s.abs() < bs) {
                best = Some((eta, s.abs()));
            }
            if good && s.is_finite() {
                current.state = state;
                return Ok(eta);
            }
            eta = secant_factor(eta, s0, s);
        }
        // no trial accepted: evaluate again at the best factor seen
        let (eta, _) = best.ok_or(LineSearchFailure::EveryTrialInverted(inverted.unwrap_or(0)))?;
        self.set_trial(sys, &current.x, du, eta);
        self.eval_into_trial(sys, &mut current.state, t)
            .map_err(LineSearchFailure::Inverted)?;
        Ok(eta)
    }

    /// `trial_x = x + eta du` (du by equation).
    fn set_trial(&mut self, sys: &System, x: &[f64], du: &[f64], eta: f64) {
        self.trial_x.copy_from_slice(x);
        for (d, &q) in sys.dofs.eq.iter().enumerate() {
            if q != NONE {
                self.trial_x[d] += eta * du[q as usize];
            }
        }
    }

    /// The trial's residual and tangent become the current ones.
    fn accept_trial(&mut self) {
        std::mem::swap(&mut self.residual, &mut self.trial_residual);
        std::mem::swap(&mut self.values, &mut self.trial_values);
    }

    /// Residual and tangent (with the stabilization springs) at `trial_x`, or the first
    /// element that failed.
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
            if q != NONE {
                s += du[q as usize] * r[d];
            }
        }
        s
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
        let lagged = self.gmres.is_some() && self.factorized && self.lag_failures < LAG_FAILURES;
        if lagged
            && !krylov_refresh(self.last_krylov, self.krylov_budget)
            && self.krylov(sys, linear, du, forcing)
        {
            return Ok(());
        }
        self.factorized_correction(sys, linear, du, forcing)
    }

    /// GMRES on the current tangent preconditioned with the factorization in `linear`, for at
    /// most the budget; whether it converged (when not, the correction refactorizes, and
    /// after [`LAG_FAILURES`] failures the rest of the increment does).
    fn krylov(
        &mut self,
        sys: &System,
        linear: &SparseSolver,
        du: &mut [f64],
        forcing: f64,
    ) -> bool {
        let Some(gmres) = self.gmres.as_mut() else {
            return false;
        };
        if gmres.restart() < self.krylov_budget {
            *gmres = Gmres::new(sys.dofs.n_eq, self.krylov_budget);
        }
        let pattern = &sys.assembler.pattern;
        let t0 = Instant::now();
        let values = &self.values;
        let out = gmres.solve(
            |v, out| pattern.matvec(values, v, out),
            |v| linear.apply_inverse(v),
            &self.rhs,
            du,
            forcing,
            self.krylov_budget,
        );
        self.timings.solve_s += t0.elapsed().as_secs_f64();
        self.timings.krylov_iterations += out.iterations;
        self.last_krylov = out.iterations;
        if !out.converged {
            // the tangent is changing fast (contact): refactorize, and after a second
            // failure factorize for the rest of the increment
            self.lag_failures += 1;
            tracing::debug!(
                ?out,
                "lagged tangent: GMRES did not converge; refactorizing"
            );
        }
        out.converged
    }

    /// Factorizes the current tangent and solves `K du = rhs` with it: refined to
    /// [`CORRECTION_ACCURACY`] under the full tangent; under the lagged one by GMRES on the
    /// fresh factor to the forcing term, like any lagged correction, and by a
    /// double-precision factor when a single-precision one cannot get there.
    fn factorized_correction(
        &mut self,
        sys: &System,
        linear: &mut SparseSolver,
        du: &mut [f64],
        forcing: f64,
    ) -> Result<(), StepFailure> {
        self.factorize(sys, linear)?;
        if self.gmres.is_some() {
            if self.krylov(sys, linear, du, forcing) {
                return Ok(());
            }
            if linear.precision() == Precision::Single {
                tracing::debug!("GMRES on a fresh single-precision factor failed: double");
                linear.set_precision(Precision::Double);
                self.factorize(sys, linear)?;
            }
        }
        let t0 = Instant::now();
        du.copy_from_slice(&self.rhs);
        linear
            .solve_to(&sys.assembler.pattern, du, CORRECTION_ACCURACY)
            .map_err(StepFailure::Linear)?;
        self.timings.solve_s += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// The numeric factorization of the current tangent, and the GMRES budget it sets.
    fn factorize(&mut self, sys: &System, linear: &mut SparseSolver) -> Result<(), StepFailure> {
        let t0 = Instant::now();
        linear
            .factorize(&sys.assembler.pattern, &self.values)
            .map_err(StepFailure::Linear)?;
        self.timings.factorization_s += t0.elapsed().as_secs_f64();
        self.timings.factorizations += 1;
        self.factorized = true;
        self.last_krylov = 0;
        self.krylov_budget = linear
            .symbolic_shape()
            .map(|s| {
                krylov_budget(factorization_in_krylov_iterations(
                    s.factor_flops,
                    s.solve_flops(),
                ))
            })
            .unwrap_or(KRYLOV_MIN);
        Ok(())
    }

    /// Whether the corrections are lagged (GMRES on an older factor).
    pub fn is_lagged(&self) -> bool {
        self.gmres.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_forcing_term_follows_the_residual_reduction_squared_within_its_bounds() {
        // r_k / r_{k-1} = 0.1: 0.9 * 0.01 = 9e-3, the safeguard 0.9 * 0.1^2 = 9e-3 <= 0.1
        let eta = forcing_term(0.1, 1e-2, 1e-1, 1e-8);
        assert!((eta - 9e-3).abs() < 1e-15, "{eta}");
        // a sudden drop after a large forcing term is held up by the safeguard
        assert_eq!(
            forcing_term(0.5, 1e-6, 1e-1, 1e-8),
            (0.9 * 0.5 * 0.5f64).min(0.1)
        );
        // never sharper than the tolerance needs, never below the floor
        assert_eq!(forcing_term(1e-3, 1e-7, 1e-2, 1e-8), 0.5 * 1e-8 / 1e-7);
        assert_eq!(forcing_term(1e-3, 1e-12, 1e-2, 1e-20), FORCING_MIN);
    }

    #[test]
    fn the_secant_step_is_kept_in_the_floor_and_one() {
        // s linear in eta with the root at 0.6: s(1) = -0.4 s0 / 0.6
        let eta = secant_factor(1.0, 0.6, -0.4);
        assert!((eta - 0.6).abs() < 1e-15);
        // the root beyond the full step (s(1) = s0 / 2): kept at 1
        assert_eq!(secant_factor(1.0, 1.0, 0.5), 1.0);
        // far overshot, or s grew the wrong way: the floor
        assert_eq!(secant_factor(1.0, 1.0, -100.0), LINE_SEARCH_FLOOR);
        assert_eq!(secant_factor(1.0, 1.0, 5.0), LINE_SEARCH_FLOOR);
        // no secant through equal values: halved
        assert_eq!(secant_factor(0.8, 1.0, 1.0), 0.4);
    }
}
