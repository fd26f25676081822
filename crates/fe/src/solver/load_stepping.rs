//! The outer loop: the load path `t ∈ [0, 1]` in increments that grow when Newton finds
//! them easy and are cut back when it fails.
//!
//! From `t_0 = 0` with `Δt_1 = min(1 / steps, Δt_max)` (`Δt_max = max_increment`, default
//! `1 / steps`), each increment `t_n → t_{n+1} = t_n + Δt` is solved by Newton
//! (`newton.rs`); then
//!
//! ```text
//! converged in <= 6 iterations:   Δt ← min(1.5 Δt, Δt_max)
//! failed:                          Δt ← 0.5 (t_{n+1} − t_n)   (a quarter when it stalled)
//! ```
//!
//! ([`GROWTH_ITERATIONS`], [`GROWTH_FACTOR`], [`CUTBACK`], [`STALL_CUTBACK`]), and the solve
//! fails when a cut-back would go below `min_increment`. An increment ending within
//! [`SNAP_TO_END`] of `t = 1` ends on it; a stabilized path ends on a short increment
//! ([`FINAL_INCREMENT`]). With the predictor, each increment starts from the last converged
//! one extrapolated linearly in `t` (a secant predictor; dropped for the retry of a failed
//! increment).

use super::newton::{Increment, Iterate, Newton, StepFailure};
use super::options::StaticOptions;
use super::progress::Observer;
use super::report::{SolveError, StaticSolution};
use super::rules::{
    AUGMENTATION_PASSES, CUTBACK, END_OF_PATH, FINAL_INCREMENT, FRICTION_PASSES,
    FRICTION_TOLERANCE, GROWTH_FACTOR, GROWTH_ITERATIONS, SNAP_TO_END, STALL_CUTBACK,
};
use crate::contact::Uzawa;
use crate::linear::{Factorization, Precision, SparseSolver};
use crate::model::{Formulation, Model};
use crate::system::System;
use std::time::Instant;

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
///
/// The load path is followed increment by increment; at full load a stabilized solve settles
/// (its springs to the last increment are removed), and the outputs are computed at the
/// converged state.
pub fn solve_static_from(
    model: &Model,
    opts: &StaticOptions,
    initial: Option<&[f64]>,
    observer: &dyn Observer,
) -> Result<StaticSolution, SolveError> {
    let mut solve = StaticSolve::new(model, opts, initial, observer)?;
    let mut path = LoadPath::new(opts, solve.newton.stabilizer.is_some());
    while !path.finished() {
        let inc = solve.next_attempt(path.t, path.next_target());
        match solve.load_increment(inc) {
            Ok(iterations) => path.advance(inc, iterations),
            Err(StepFailure::Cancelled) => return Err(SolveError::Cancelled),
            Err(failure) => {
                path.cut_back(inc, failure, opts.min_increment)?;
                solve.tally.cutbacks += 1;
                solve.predictor.armed = false;
                tracing::debug!(t = inc.t, dt = path.dt, "increment failed; cutting back");
            }
        }
    }
    let settled = solve.settle(path.dt_max)?;
    solve.augment_contact()?;
    Ok(solve.finish(settled))
}

/// The counts of a solve.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Tally {
    /// Attempted increments (the log's step numbers).
    pub attempts: usize,
    /// Converged increments, settling included.
    pub increments: usize,
    /// Failed increments, settling included.
    pub cutbacks: usize,
    pub newton_iterations: usize,
}

/// Where the load path stands and how long the next increment is.
struct LoadPath {
    /// The last converged pseudo-time.
    t: f64,
    /// Length of the next increment.
    dt: f64,
    dt_max: f64,
    /// A stabilized path ends on a [`FINAL_INCREMENT`].
    ends_short: bool,
}

impl LoadPath {
    fn new(opts: &StaticOptions, stabilized: bool) -> Self {
        let dt_max = opts
            .max_increment
            .unwrap_or(1.0 / opts.steps.max(1) as f64)
            .min(1.0);
        LoadPath {
            t: 0.0,
            dt: (1.0 / opts.steps.max(1) as f64).min(dt_max),
            dt_max,
            ends_short: stabilized,
        }
    }

    fn finished(&self) -> bool {
        self.t >= 1.0 - END_OF_PATH
    }

    /// The end of the next increment: `t + Δt`, on `t = 1` when that is within reach. A
    /// stabilized path ends on a short increment: the springs' force at the end is
    /// proportional to the last increment's motion, and the settling has less to remove.
    fn next_target(&self) -> f64 {
        let t = self.t;
        let target = if t + self.dt > 1.0 - SNAP_TO_END {
            1.0
        } else {
            t + self.dt
        };
        if self.ends_short && target == 1.0 && t < 1.0 - FINAL_INCREMENT - SNAP_TO_END {
            1.0 - FINAL_INCREMENT
        } else {
            target
        }
    }

    /// After `inc` converged in `iterations`: on to its end, with a longer next increment
    /// when it was easy.
    fn advance(&mut self, inc: Increment, iterations: usize) {
        self.t = inc.t;
        if iterations <= GROWTH_ITERATIONS {
            self.dt = (self.dt * GROWTH_FACTOR).min(self.dt_max);
        }
    }

    /// After `inc` failed: retried shorter, or the solve's error when that would be shorter
    /// than `min_increment`.
    fn cut_back(
        &mut self,
        inc: Increment,
        failure: StepFailure,
        min_increment: f64,
    ) -> Result<(), SolveError> {
        let dt_failed = inc.length();
        let cut = if matches!(failure, StepFailure::Stalled(_)) {
            STALL_CUTBACK
        } else {
            CUTBACK
        };
        if dt_failed * cut < min_increment {
            return Err(failure.into_solve_error(inc.t, dt_failed));
        }
        self.dt = dt_failed * cut;
        Ok(())
    }
}

/// The secant predictor: the next increment starts from the last converged one extrapolated
/// linearly in the load, `x_0 = x_n + (Δt_{n+1} / Δt_n) (x_n − x_{n−1})`, so that contact
/// fronts and large strains start near where they will be.
struct Predictor {
    /// Whether the next increment is predicted (off for the retry after a failure).
    armed: bool,
    /// The state before the last converged increment and that increment's length.
    previous: Option<(Vec<f64>, f64)>,
}

impl Predictor {
    /// Extrapolates `current` (the last converged state) into `start` for an increment of
    /// length `dt`; whether it did.
    fn predict(&self, current: &[f64], start: &mut [f64], dt: f64) -> bool {
        let (true, Some((before, dt_before))) = (self.armed, self.previous.as_ref()) else {
            return false;
        };
        let ratio = dt / dt_before;
        for ((xs, &xc), &xb) in start.iter_mut().zip(current).zip(before) {
            *xs += ratio * (xc - xb);
        }
        true
    }
}

/// The state of a static solve: the system, its linear solver and Newton's workspace, the
/// current converged iterate and the counts.
pub(super) struct StaticSolve<'a> {
    pub opts: &'a StaticOptions,
    pub observer: &'a dyn Observer,
    pub sys: System<'a>,
    pub linear: SparseSolver,
    pub newton: Newton<'a>,
    /// The last converged iterate.
    pub current: Iterate,
    pub tally: Tally,
    predictor: Predictor,
}

impl<'a> StaticSolve<'a> {
    fn new(
        model: &'a Model,
        opts: &'a StaticOptions,
        initial: Option<&[f64]>,
        observer: &'a dyn Observer,
    ) -> Result<Self, SolveError> {
        let start = Instant::now();
        let sys = System::new(model)?;
        let kind = match (model.formulation, sys.is_symmetric()) {
            (_, false) => Factorization::Lu,
            (Formulation::Tet4, true) => Factorization::Cholesky,
            (Formulation::Mini | Formulation::Tet10, true) => Factorization::Ldlt,
        };
        let mut linear = SparseSolver::new(kind).with_positions(sys.equation_positions());
        let n_dofs = sys.dofs.n_dofs;
        let x = match initial {
            Some(x0) if x0.len() == n_dofs => x0.to_vec(),
            _ => vec![0.0; n_dofs],
        };
        let current = Iterate {
            x,
            state: sys.initial_state(),
        };
        let newton = Newton::new(&sys, opts, observer, start);
        if newton.is_lagged() {
            // a lagged factor only preconditions GMRES: single precision serves
            linear.set_precision(Precision::Single);
        }
        Ok(StaticSolve {
            opts,
            observer,
            sys,
            linear,
            newton,
            current,
            tally: Tally::default(),
            predictor: Predictor {
                armed: opts.predictor,
                previous: None,
            },
        })
    }

    /// The next attempt, from `t_prev` to `t`.
    pub(super) fn next_attempt(&mut self, t_prev: f64, t: f64) -> Increment {
        self.tally.attempts += 1;
        Increment {
            step: self.tally.attempts,
            t_prev,
            t,
        }
    }

    /// Newton on `inc` from `trial` (a start derived from the current iterate); on
    /// convergence `trial` becomes the current iterate and the one before is returned with
    /// the iterations. The iterations count either way.
    pub(super) fn attempt(
        &mut self,
        mut trial: Iterate,
        inc: Increment,
    ) -> Result<(usize, Iterate), StepFailure> {
        let result = self
            .newton
            .increment(&mut self.sys, &mut self.linear, &mut trial, inc);
        // (on convergence, the iterations returned)
        self.tally.newton_iterations += self.newton.last_iterations;
        let iterations = result?;
        Ok((iterations, std::mem::replace(&mut self.current, trial)))
    }

    /// Friction's staggering at the end of an increment converged at `t`: while the normal
    /// forces of the converged state differ from those it was solved with by more than
    /// [`FRICTION_TOLERANCE`], the increment is solved again with them (the anchors of its
    /// start kept; at most [`FRICTION_PASSES`] times), so that Coulomb's law holds with the
    /// normal force of the state it is applied at; then the anchors move on to the state
    /// (the return mapping). A re-solve that fails leaves the state it started from, its
    /// normal forces those it was solved with: the staggering then lags by one increment.
    pub(super) fn settle_friction(&mut self, t: f64) {
        let mut solved_with = self.sys.friction_state();
        let mut change = self.sys.refresh_normal_forces(&self.current.x, t);
        for _ in 0..FRICTION_PASSES {
            if change <= FRICTION_TOLERANCE {
                break;
            }
            if self.resolve_at(t).is_err() {
                self.sys.restore(solved_with);
                tracing::debug!(t, change, "friction: a re-solve failed; lagging");
                break;
            }
            solved_with = self.sys.friction_state();
            change = self.sys.refresh_normal_forces(&self.current.x, t);
        }
        if change > FRICTION_TOLERANCE {
            tracing::debug!(t, change, "friction: normal forces still changing");
        }
        self.sys.commit(&self.current.x, t);
    }

    /// A re-solve of the current state at the same pseudo-time `t` (friction's staggering,
    /// the augmentation): no predictor, the springs tied to the current state, Newton's
    /// tolerances those of the increment that reached it.
    fn resolve_at(&mut self, t: f64) -> Result<(usize, Iterate), StepFailure> {
        let inc = self.next_attempt(t, t);
        if let Some(st) = self.newton.stabilizer.as_mut() {
            st.anchor(&self.current.x);
        }
        self.newton.predicted = false;
        self.newton.restart = true;
        let result = self.attempt(self.current.clone(), inc);
        self.newton.restart = false;
        result
    }

    /// The augmented Lagrangian at full load, for contact pairs with an
    /// `augmentation_tol_mm`: Uzawa updates of the multipliers, each followed by a re-solve
    /// at `t = 1`, until no point penetrates deeper than the tolerance
    /// ([`AUGMENTATION_PASSES`] at most). The state kept is always one solved with the
    /// multipliers it reports: a failed re-solve goes back to the last ones.
    pub(super) fn augment_contact(&mut self) -> Result<(), SolveError> {
        for pass in 0..AUGMENTATION_PASSES {
            let (deepest, solved_with) = match self.sys.augment(&self.current.x, 1.0) {
                None => return Ok(()),
                Some(Uzawa::Within { deepest }) => {
                    tracing::debug!(pass, deepest, "augmented contact within its tolerance");
                    return Ok(());
                }
                Some(Uzawa::Updated { deepest, previous }) => (deepest, previous),
            };
            match self.resolve_at(1.0) {
                Ok((iterations, _)) => {
                    self.settle_friction(1.0);
                    self.tally.increments += 1;
                    tracing::debug!(pass, deepest, iterations, "augmented contact re-solved");
                }
                Err(StepFailure::Cancelled) => return Err(SolveError::Cancelled),
                Err(_) => {
                    self.sys.set_contact_multipliers(solved_with);
                    self.tally.cutbacks += 1;
                    tracing::warn!(pass, deepest, "augmented contact: a re-solve failed");
                    return Ok(());
                }
            }
        }
        tracing::debug!("augmented contact: passes spent");
        Ok(())
    }

    /// One increment of the load path: the springs tied to the current state, the start
    /// predicted when the predictor is on, Newton.
    fn load_increment(&mut self, inc: Increment) -> Result<usize, StepFailure> {
        let mut trial = self.current.clone();
        if let Some(st) = self.newton.stabilizer.as_mut() {
            st.anchor(&self.current.x);
        }
        self.newton.predicted = self
            .predictor
            .predict(&self.current.x, &mut trial.x, inc.length());
        let (iterations, before) = self.attempt(trial, inc)?;
        self.settle_friction(inc.t);
        self.predictor.previous = Some((before.x, inc.length()));
        self.predictor.armed = self.opts.predictor;
        self.tally.increments += 1;
        self.observer.increment_converged(inc.t, &self.current.x);
        let timings = &self.newton.timings;
        tracing::debug!(
            t = inc.t,
            iters = iterations,
            seconds = self.newton.start.elapsed().as_secs_f64(),
            assembly_s = timings.assembly_s,
            factorization_s = timings.factorization_s,
            solve_s = timings.solve_s,
            factorizations = timings.factorizations,
            krylov = timings.krylov_iterations,
            "increment converged"
        );
        Ok(iterations)
    }
}
