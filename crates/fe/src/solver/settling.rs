//! The settling at full load of a stabilized solve: increments at `t = 1` that drop the
//! springs of [`Stabilizer`](super::stabilization::Stabilizer), or step them down when the
//! body does not settle without them at once (see `stabilization.rs` for the method).

use super::load_stepping::StaticSolve;
use super::newton::StepFailure;
use super::report::SolveError;
use super::rules::{NONZERO, SETTLING_FACTORS};

/// How far the settling got.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Settled {
    /// The springs left on, as a fraction of the stabilization (0: fully settled).
    pub stabilization_left: f64,
    /// The residual of the kept state without any springs, relative to a load increment's
    /// (0 when fully settled).
    pub unstabilized_residual: f64,
}

impl StaticSolve<'_> {
    /// The settling at full load (a no-op without stabilization). `dt_max` is the largest
    /// load increment: the settling's tolerances are relative to the residual of one.
    pub(super) fn settle(&mut self, dt_max: f64) -> Result<Settled, SolveError> {
        let Some(k0) = self.newton.stabilizer.as_ref().map(|s| s.k) else {
            return Ok(Settled::default());
        };
        self.newton.scale = self
            .newton
            .scale
            .map(|(s, dt)| (s * dt_max / dt.max(NONZERO), dt_max));
        self.newton.step_cap = Some(self.sys.model.mesh.mean_edge_length());
        // the end of the load path is itself a converged state, with the full springs: when
        // no settling converges, that one is kept
        let mut last_settled = 1.0;
        for f in SETTLING_FACTORS {
            if self.settling_increment(k0 * f, f)? {
                last_settled = f;
                if f == 0.0 {
                    return Ok(Settled::default());
                }
            } else if f > 0.0 {
                // the state is unchanged: dropping the springs again would fail alike
                break;
            }
        }
        Ok(self.unsettled(last_settled))
    }

    /// One settling increment at `t = 1` with springs `k` (`factor` of the full ones) tied to
    /// the current state; whether it converged (then its state is the current one).
    fn settling_increment(&mut self, k: f64, factor: f64) -> Result<bool, SolveError> {
        if let Some(st) = self.newton.stabilizer.as_mut() {
            st.k = k;
            st.anchor(&self.current.x);
        }
        self.newton.predicted = false;
        let inc = self.next_attempt(1.0, 1.0);
        match self.attempt(self.current.clone(), inc) {
            Ok((iterations, _)) => {
                self.settle_friction(1.0);
                self.tally.increments += 1;
                tracing::debug!(factor, iterations, "stabilization settled");
                Ok(true)
            }
            Err(StepFailure::Cancelled) => Err(SolveError::Cancelled),
            Err(_) => {
                self.tally.cutbacks += 1;
                tracing::debug!(factor, "settling failed");
                Ok(false)
            }
        }
    }

    /// The springs that are left (`last_settled` of them): the residual without them, at the
    /// state kept (the last converged one: a failed settling attempt leaves it untouched).
    fn unsettled(&mut self, last_settled: f64) -> Settled {
        if let Some(st) = self.newton.stabilizer.as_mut() {
            st.k = 0.0;
        }
        let current = &mut self.current;
        let _ = self.sys.evaluate(
            &current.x,
            &mut current.state,
            1.0,
            &mut self.newton.residual,
            None,
        );
        let (f, _) = self.newton.norms(&self.sys, &self.newton.residual);
        let settled = Settled {
            stabilization_left: last_settled,
            unstabilized_residual: f / self.newton.scale.map_or(1.0, |(s, _)| s.max(NONZERO)),
        };
        tracing::warn!(
            stabilization_left = settled.stabilization_left,
            unstabilized_residual = settled.unstabilized_residual,
            "the spring-free settling did not converge; keeping the settled state"
        );
        settled
    }
}
