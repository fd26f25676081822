//! The static solver: the equilibrium `R(x, t) = 0` of the discretized body along the load
//! path `t ∈ [0, 1]`, where `x` holds the nodal displacements (then the pressures of the
//! mixed elements) and every load and prescribed displacement follows its curve of `t`.
//!
//! # The algorithm
//!
//! 1. **Load stepping** (`load_stepping.rs`): increments `t_n → t_{n+1}` of adaptive length,
//!    grown after easy increments and cut back after failed ones.
//! 2. **Newton–Raphson** in each increment (`newton.rs`): `K(x_k) Δx_k = −R(x_k)` with the
//!    consistent tangent `K = ∂R/∂x`, `x_{k+1} = x_k + η_k Δx_k`, converged on the relative
//!    force residual and the relative energy norm `|Δx · R|` (and the volumetric residual of
//!    the mixed elements); given up early when it diverges, is lost or stalls.
//! 3. **The correction** `Δx_k`: a sparse factorization of `K` (Cholesky for tet4, LDLᵀ for
//!    the mixed elements, LU when a follower pressure makes `K` unsymmetric), or on large
//!    systems ([`TangentUpdate::Lagged`]) GMRES preconditioned with the last factorization,
//!    to an Eisenstat–Walker forcing term: the iterates are those of full Newton (to the
//!    linear tolerance) while most iterations cost a few triangular solves instead of a
//!    numeric factorization.
//! 4. **The line search** on `s(η) = Δx · R(x + η Δx)`, by secant steps, halving when a trial
//!    inverts an element.
//! 5. **Stabilization** (`stabilization.rs`, optional): springs to the last converged state
//!    hold the modes only contact will hold; settling increments at full load remove them.
//! 6. **Outputs** at the converged state: displacements, pressures, reactions, the embedded
//!    bodies' displacements, the log ([`IterationRecord`]) and statistics.
//!
//! # Where things are
//!
//! | file | concern |
//! |---|---|
//! | [`options`] | [`StaticOptions`], [`TangentUpdate`], the defaults and the knob table [`KNOBS`] |
//! | [`rules`] | every fixed number of the rules, named, with its reason |
//! | `progress` | [`Observer`], [`Progress`], [`Silent`] |
//! | `report` | [`IterationRecord`], [`Timings`], [`StaticSolution`], [`SolveError`] |
//! | `load_stepping` | [`solve_static`], [`solve_static_from`]: increments, growth, cut-back |
//! | `newton` | one increment: convergence tests, forcing term, line search, correction |
//! | `chatter` | plate slaves that flip in and out of contact, held until convergence |
//! | `stabilization` | the springs, the settling at full load, the step cap |
//! | `outputs` | the solution at the converged state |

mod chatter;
mod load_stepping;
mod newton;
pub mod options;
mod outputs;
mod progress;
mod report;
pub mod rules;
mod settling;
mod stabilization;

pub use load_stepping::{solve_static, solve_static_from};
pub use options::{knob_table_markdown, Knob, KnobDefault, StaticOptions, TangentUpdate, KNOBS};
pub use progress::{Observer, Progress, Silent};
pub use report::{IterationRecord, SolveError, StaticSolution, Timings};
pub use rules::LAGGED_FROM_EQUATIONS;
