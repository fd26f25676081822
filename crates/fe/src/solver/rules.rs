//! The numbers in the static solver's rules, each named with the reason for its value.
//!
//! The knobs a caller sets are in [`StaticOptions`](super::StaticOptions); these constants
//! are the fixed rules the algorithm applies around them. Changing one changes the iterates
//! (and so every converged answer to within the tolerances): the values were tuned on the
//! breast-between-plates compressions and the gravity postures.
//!
//! | rule | what it decides |
//! |---|---|
//! | [`GROWTH_ITERATIONS`] | load stepping: an increment this easy lets the next one grow |
//! | [`GROWTH_FACTOR`] | load stepping: growth of the next increment |
//! | [`CUTBACK`] | load stepping: retry of a failed increment |
//! | [`STALL_CUTBACK`] | load stepping: retry of a stalled increment |
//! | [`END_OF_PATH`] | load stepping: when the path is done |
//! | [`SNAP_TO_END`] | load stepping: an end this close to a target lands on it |
//! | [`LOST_FROM_ITERATION`] | Newton: from when an increment may be lost |
//! | [`LOST_RATIO`] | Newton: lost, far above the best iterate |
//! | [`STALL_WINDOW`] | Newton: stalled, too little reduction over this many iterations |
//! | [`STALL_REDUCTION`] | Newton: stalled, the reduction required |
//! | [`RESIDUAL_FLOOR`] | Newton: converged at round-off |
//! | [`VOLUME_REFERENCE`] | Newton: the scale of the volumetric residual |
//! | [`displacement_converged`] | Newton: converged in the displacements |
//! | [`EW_GAMMA`] | forcing term: Eisenstat–Walker's `γ` |
//! | [`EW_SAFEGUARD`] | forcing term: when the safeguard applies |
//! | [`FORCING_MAX`] | forcing term: largest, and the first |
//! | [`FORCING_MIN`] | forcing term: smallest |
//! | [`FORCING_MARGIN`] | forcing term: no sharper than the tolerance needs |
//! | [`LINE_SEARCH_TRIALS`] | line search: trials |
//! | [`SUFFICIENT_DECREASE`] | line search: acceptance |
//! | [`ACCEPT_FROM_TRIAL`] | line search: any finite trial from this one |
//! | [`LINE_SEARCH_FLOOR`] | line search: smallest secant factor |
//! | [`BACKTRACK`] | line search: after an inversion |
//! | [`LAGGED_FROM_EQUATIONS`] | correction: the lagged tangent under `auto` |
//! | [`krylov_budget`] | correction: GMRES iterations before refactorizing (a factorization's worth, [`SOLVE_FLOP_COST`], [`KRYLOV_MIN`], [`KRYLOV_CAP`]) |
//! | [`LAG_FAILURES`] | correction: GMRES failures after which an increment factorizes |
//! | [`krylov_refresh`] | correction: refactorize after a GMRES this long ([`KRYLOV_REFRESH_SHARE`]) |
//! | [`CORRECTION_ACCURACY`] | correction: refinement of a factorized solve |
//! | [`FINAL_INCREMENT`] | stabilization: the last increment of the path |
//! | [`SETTLING_FACTORS`] | stabilization: the springs of the settling increments |
//! | [`SETTLING_GROWTH`] | stabilization: the spring-free settling gives up |
//! | [`SETTLING_CHECK_FROM`] | stabilization: ... from this iteration |
//! | [`FRICTION_PASSES`] | friction: re-solves of an increment for its normal forces |
//! | [`FRICTION_TOLERANCE`] | friction: when the normal forces have settled |
//! | [`AUGMENTATION_PASSES`] | contact: Uzawa updates of the augmented Lagrangian |
//! | [`CHATTER_FLIPS`] | plates: a slave that chatters is held in contact (`chatter.rs`) |
//! | [`NONZERO`] | everywhere: floor of norms that divide |

// ---------------------------------------------------------------------------------------
// Load stepping

/// An increment that converged in at most this many Newton iterations (of the
/// `max_iterations`, 20 by default) was easy, and the next one grows by [`GROWTH_FACTOR`]; a
/// harder one keeps its length.
pub const GROWTH_ITERATIONS: usize = 6;
/// Growth of the increment after an easy one, up to the largest increment: moderate, since a
/// growth that overshoots costs a failed increment and a cut-back.
pub const GROWTH_FACTOR: f64 = 1.5;
/// A failed increment is retried with this fraction of its length (bisection).
pub const CUTBACK: f64 = 0.5;
/// A stalled increment (see [`STALL_WINDOW`]) was far from what Newton can take in one go and
/// is retried with a quarter: a half stalls again more often than not on the breast between
/// plates.
pub const STALL_CUTBACK: f64 = 0.25;
/// The load path is finished once `t >= 1 - END_OF_PATH`: the round-off of summing increments.
pub const END_OF_PATH: f64 = 1e-12;
/// An increment whose end falls within this of a target (`t = 1`, or the start of the final
/// increment) ends on the target instead, so that no sliver of an increment is left over.
pub const SNAP_TO_END: f64 = 1e-9;

// ---------------------------------------------------------------------------------------
// Newton: giving up on an increment

/// From this iteration on an increment may be declared lost (see [`LOST_RATIO`]): the first
/// iterations are left alone, they may rise before they fall.
pub const LOST_FROM_ITERATION: usize = 3;
/// Lost: the relative residual is above 1 (the start) and above `LOST_RATIO` times the best
/// iterate of the increment. A smaller increment is cheaper than the remaining iterations,
/// which rarely recover from there.
pub const LOST_RATIO: f64 = 10.0;
/// Stalled: the relative residual is not below [`STALL_REDUCTION`] times what it was
/// `STALL_WINDOW` iterations earlier (checked from iteration `STALL_WINDOW + 2` on), as when
/// the line search keeps cutting the steps while contact nodes flip. The increment is given up
/// and cut to [`STALL_CUTBACK`]: that costs fewer iterations than crawling on.
pub const STALL_WINDOW: usize = 4;
/// The reduction a residual must make over [`STALL_WINDOW`] iterations not to be stalled.
pub const STALL_REDUCTION: f64 = 0.5;

// ---------------------------------------------------------------------------------------
// Newton: convergence

/// Converged regardless of the relative tests once the force residual is below
/// `RESIDUAL_FLOOR * max(scale, 1)` mN: round-off in the assembly of forces of that scale.
pub const RESIDUAL_FLOOR: f64 = 1e-13;
/// The volumetric residual of the mixed elements (`∫ (J − 1 − p / K) q dV`, mm³, `K` the
/// bulk modulus) is measured against `VOLUME_REFERENCE * V / sqrt(n_p)` (`V` the body's
/// volume, `n_p` the pressure unknowns): a thousandth of the volume spread over the pressure
/// unknowns in the 2-norm.
pub const VOLUME_REFERENCE: f64 = 1e-3;

/// Whether an iterate has converged in its displacements: the force residual (relative,
/// `rel`) and the volumetric residual of the mixed elements (relative to its reference,
/// `volume_rel`; 0 without pressures) are below `sqrt(residual_tol)`, the force residual
/// contracted over the last step (`ρ = rel / prev_rel < 1`), and the distance still to go,
/// estimated as for a contraction with that rate from the largest nodal move of the last
/// step (`step_mm`),
///
/// ```text
/// ‖x_k − x*‖_∞ ≲ ρ / (1 − ρ) · ‖x_k − x_{k−1}‖_∞ ≤ tol_mm,
/// ```
///
/// is within `tol_mm` (`0`: the test is off). Newton near the solution contracts
/// quadratically, so the estimate is pessimistic: the iteration that would take the
/// residual from `1e-7` to `1e-11` moves the nodes by about `1e-6` mm and is saved.
pub fn displacement_converged(
    rel: f64,
    prev_rel: f64,
    step_mm: f64,
    tol_mm: f64,
    residual_tol: f64,
    volume_rel: f64,
) -> bool {
    // every comparison is false on a NaN, so an undefined rate or step never converges
    let loose = residual_tol.sqrt();
    let applies = tol_mm > 0.0 && rel <= loose && volume_rel <= loose && prev_rel > 0.0;
    let rho = rel / prev_rel;
    applies && rho < 1.0 && step_mm * rho / (1.0 - rho) <= tol_mm
}

/// A plate slave is held in contact (`chatter.rs`) after this many changes of its contact
/// status within one increment: in, out, in again (a node that touches down once changes
/// once).
pub const CHATTER_FLIPS: u8 = 2;

// ---------------------------------------------------------------------------------------
// Newton: the forcing term of the inexact (lagged-tangent) iteration

/// `γ` of Eisenstat & Walker (1996), choice 2: `η_k = γ (‖R_k‖ / ‖R_{k−1}‖)^α` with `α = 2`.
pub const EW_GAMMA: f64 = 0.9;
/// The safeguard of choice 2: when `γ η_{k−1}^α > EW_SAFEGUARD`, `η_k` is kept at least
/// that, so that one lucky reduction does not make the next solve needlessly sharp.
pub const EW_SAFEGUARD: f64 = 0.1;
/// Largest forcing term, and the one of the first iteration of an increment: a lagged
/// correction reduces the Newton system's residual at least tenfold.
pub const FORCING_MAX: f64 = 0.1;
/// Smallest forcing term: a floor that binds only for tolerances far below the default (see
/// [`FORCING_MARGIN`]).
pub const FORCING_MIN: f64 = 1e-8;
/// The forcing term is no smaller than `FORCING_MARGIN * residual_tol / ‖R_k‖_rel`: no
/// sharper than the tolerance still to be gained needs.
pub const FORCING_MARGIN: f64 = 0.5;

// ---------------------------------------------------------------------------------------
// Newton: the line search

/// Trial factors of the line search before it falls back on the best one seen.
pub const LINE_SEARCH_TRIALS: usize = 8;
/// A trial `η` is accepted when `|s(η)| <= SUFFICIENT_DECREASE * |s(0)|`,
/// `s(η) = Δx · R(x + η Δx)`: a loose test, since full steps are what converge quadratically.
pub const SUFFICIENT_DECREASE: f64 = 0.9;
/// From this trial on (0-based: the fifth) any finite trial is accepted: the secant iterates
/// have stopped helping.
pub const ACCEPT_FROM_TRIAL: usize = 4;
/// Smallest factor a secant step of the line search takes (and largest: 1).
pub const LINE_SEARCH_FLOOR: f64 = 0.1;
/// A trial that inverts an element, or whose secant is undefined, is halved.
pub const BACKTRACK: f64 = 0.5;

// ---------------------------------------------------------------------------------------
// Newton: the linear correction

/// Systems from this size on use the lagged tangent under
/// [`TangentUpdate::Auto`](super::TangentUpdate::Auto): below it a factorization costs little
/// more than a few triangular solves.
pub const LAGGED_FROM_EQUATIONS: usize = 20_000;
/// The time of one GMRES iteration per flop of its triangular solves, counted in flops of
/// the numeric factorization. The solves stream the factor from memory, the factorization
/// works on dense blocks in cache: on the NiftySim breast with MINI (2.5e11 flops per
/// factorization, 1.1e8 factor entries) a factorization took 6.5 s (38 GFlop/s on 2 cores)
/// and a GMRES iteration 0.145 s (3.0 GFlop/s of its solves), a ratio of 12.5 per flop.
pub const SOLVE_FLOP_COST: f64 = 12.0;
/// Fewest GMRES iterations a correction may spend on the old factor, however cheap a
/// factorization is.
pub const KRYLOV_MIN: usize = 8;
/// Most GMRES iterations a correction may spend (and the length of its basis, which holds one
/// more vector of the system's size).
pub const KRYLOV_CAP: usize = 60;
/// The share of [`krylov_budget`] past which the next correction refactorizes: a GMRES that
/// long says the old factor has gone stale, and the next one would take longer.
pub const KRYLOV_REFRESH_SHARE: f64 = 0.5;

/// How many GMRES iterations cost as much as one numeric factorization of `factor_flops`
/// whose solves take `solve_flops` each: `factor_flops / (SOLVE_FLOP_COST solve_flops)`
/// (45 for MINI on the NiftySim breast, 29 for tet4 on it, under 10 for the systems of a
/// few ten thousand equations).
pub fn factorization_in_krylov_iterations(factor_flops: f64, solve_flops: f64) -> f64 {
    factor_flops / (SOLVE_FLOP_COST * solve_flops.max(1.0))
}

/// The GMRES iterations a correction may spend on the old factor before it gives up and
/// refactorizes: as many as one factorization costs (the break-even rule of a rent-or-buy
/// choice: whatever GMRES does, the correction costs at most twice the better choice made
/// in hindsight), within [`KRYLOV_MIN`] and [`KRYLOV_CAP`].
pub fn krylov_budget(factorization_in_iterations: f64) -> usize {
    let b = factorization_in_iterations.round();
    if b.is_finite() {
        (b as usize).clamp(KRYLOV_MIN, KRYLOV_CAP)
    } else {
        KRYLOV_MIN
    }
}

/// Whether a correction should refactorize before trying GMRES, the last GMRES on the same
/// factor having taken `last` iterations of a `budget` (see [`KRYLOV_REFRESH_SHARE`]).
pub fn krylov_refresh(last: usize, budget: usize) -> bool {
    last as f64 > KRYLOV_REFRESH_SHARE * budget as f64
}
/// GMRES failures in one increment from which the rest of it factorizes at every iteration:
/// the first failure is met with a fresh factor to lag on, a second says the tangent changes
/// faster than lagging pays.
pub const LAG_FAILURES: usize = 2;

/// Relative residual to which a factorized Newton correction is refined: as accurate as the
/// lagged corrections need, far below the Newton tolerances.
pub const CORRECTION_ACCURACY: f64 = 1e-10;

// ---------------------------------------------------------------------------------------
// Stabilization and settling

/// Length of the last load increment of a stabilized solve: the springs' force at the end is
/// proportional to the last increment's motion, and the settling has less to remove.
pub const FINAL_INCREMENT: f64 = 0.01;
/// The spring stiffness of the settling increments at full load, as fractions of the
/// stabilization: none; when that does not converge, a tenth as stiff, then a hundredth, a
/// thousandth and none again, each tied to the state the one before settled in. Past a
/// failure the last settled state is kept and its unstabilized residual reported. The
/// gradual steps let a slack fabric that only the springs held find its spring-free
/// equilibrium in stages (the 20 mm bra fit: none fails, growing the residual; the
/// sequence settles, with 4 to 9 iterations each).
pub const SETTLING_FACTORS: [f64; 5] = [0.0, 0.1, 0.01, 0.001, 0.0];
/// The spring-free settling is given up when the residual grows past `SETTLING_GROWTH` times
/// its start: dropping the springs can only remove the residual they leave, so growth means
/// the body walks off along a mode nothing but the springs held (an unstable one).
pub const SETTLING_GROWTH: f64 = 10.0;
/// The iteration from which [`SETTLING_GROWTH`] is checked: the first correction is allowed
/// to overshoot.
pub const SETTLING_CHECK_FROM: usize = 2;

// ---------------------------------------------------------------------------------------

/// A floor for norms that divide (`1e-300`): a zero first residual or energy then gives
/// ratios of 0 or ∞ instead of NaN.
pub const NONZERO: f64 = 1e-300;

/// Friction: at most this many re-solves of a converged increment with the normal forces and
/// anchors it ended with (the staggering's fixed point; the usual case needs one or two).
pub const FRICTION_PASSES: usize = 4;

/// Friction: the normal forces have settled when they changed by less than this fraction of
/// their sum over a pass (Coulomb's law then holds pointwise to about this fraction).
pub const FRICTION_TOLERANCE: f64 = 1e-3;

/// Contact: at most this many Uzawa updates of the augmented multipliers at full load, each
/// followed by a re-solve. Each pass divides the penetration by about `1 + k / k_body` (the
/// penalty over the stiffness the body opposes to it); at the bra fit's 10 kPa/mm against
/// breast tissue a pass takes off most of it, so a few reach 0.01 mm.
pub const AUGMENTATION_PASSES: usize = 10;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_krylov_budget_is_a_factorization_s_worth_of_iterations_within_its_bounds() {
        // MINI on the NiftySim breast: 2.48e11 flops, 1.10e8 factor entries
        let r = factorization_in_krylov_iterations(2.48e11, 4.0 * 1.10e8);
        assert!((r - 47.0).abs() < 1.0, "{r}");
        assert_eq!(krylov_budget(r), 47);
        // a small system: the floor; a huge one: the cap; nonsense: the floor
        assert_eq!(
            krylov_budget(factorization_in_krylov_iterations(1e8, 4e6)),
            KRYLOV_MIN
        );
        assert_eq!(krylov_budget(1e6), KRYLOV_CAP);
        assert_eq!(krylov_budget(f64::NAN), KRYLOV_MIN);
        // refactorize once a GMRES took more than half the budget
        assert!(!krylov_refresh(23, 47));
        assert!(krylov_refresh(24, 47));
        assert!(!krylov_refresh(4, 8) && krylov_refresh(5, 8));
    }

    #[test]
    fn the_displacement_test_bounds_the_distance_still_to_go_by_the_contraction() {
        // a residual from 1e-3 to 1e-7 (rate 1e-4) after a step of 1e-2 mm: 1e-6 mm to go
        assert!(displacement_converged(1e-7, 1e-3, 1e-2, 2e-6, 1e-8, 0.0));
        assert!(!displacement_converged(1e-7, 1e-3, 1e-2, 0.5e-6, 1e-8, 0.0));
        // a slow contraction (rate 1/2) leaves as much to go as the last step
        assert!(!displacement_converged(1e-5, 2e-5, 1e-3, 0.9e-3, 1e-8, 0.0));
        assert!(displacement_converged(1e-5, 2e-5, 1e-3, 1.1e-3, 1e-8, 0.0));
        // no contraction, a residual above sqrt(residual_tol), the test off, no step yet
        assert!(!displacement_converged(1e-5, 1e-5, 1e-9, 1.0, 1e-8, 0.0));
        assert!(!displacement_converged(2e-4, 1.0, 1e-9, 1.0, 1e-8, 0.0));
        assert!(!displacement_converged(1e-7, 1e-3, 1e-9, 0.0, 1e-8, 0.0));
        assert!(!displacement_converged(
            1e-7,
            f64::NAN,
            1e-9,
            1.0,
            1e-8,
            0.0
        ));
        // the volumetric residual above sqrt(residual_tol) of its reference
        assert!(!displacement_converged(1e-7, 1e-3, 1e-2, 2e-6, 1e-8, 2e-4));
        assert!(!displacement_converged(
            1e-7,
            1e-3,
            f64::INFINITY,
            1.0,
            1e-8,
            0.0
        ));
    }
}
