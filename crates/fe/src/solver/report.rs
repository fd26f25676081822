//! What a static solve returns: the solution with its log and statistics, or a typed error.

use crate::linear::{Factorization, LinearError, OrderingReport};
use crate::system::SetupError;

/// One Newton iteration in the solver log.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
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

/// Where the time of a solve went.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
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

/// The converged state at the full load and the outputs computed from it.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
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
    /// Displacement of the nodes of each membrane part (model order), mm.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Vec::is_empty"))]
    pub part_displacement: Vec<Vec<[f64; 3]>>,
    /// Strain and membrane force of every membrane triangle (parts in model order).
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Vec::is_empty"))]
    pub fabric: Vec<crate::fabric::TriangleStress>,
    /// Displacement and rotation vector of each node of each beam part (model order).
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Vec::is_empty"))]
    pub beam_state: Vec<Vec<([f64; 3], [f64; 3])>>,
    /// Section forces of every beam element (parts in model order).
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Vec::is_empty"))]
    pub beam_forces: Vec<crate::beams::SectionForces>,
    /// Every slave node in contact: pressure, penetration, force.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Vec::is_empty"))]
    pub contact: Vec<crate::contact::NodeTouch>,
    /// Each cavity's pressure and volume (model order).
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Vec::is_empty"))]
    pub cavities: Vec<crate::cavity::CavityState>,
    pub log: Vec<IterationRecord>,
    pub increments: usize,
    pub cutbacks: usize,
    pub newton_iterations: usize,
    pub equations: usize,
    pub factorization: Factorization,
    pub ordering: Option<OrderingReport>,
    pub timings: Timings,
    /// The stabilization springs left on at the end, as a fraction of
    /// [`StaticOptions::stabilization`](super::StaticOptions::stabilization) (0: fully
    /// settled), and the residual the state has without them, relative to a load increment's:
    /// when the spring-free settling does not converge, the last settled state is kept and
    /// this says how far from equilibrium.
    pub stabilization_left: f64,
    pub unstabilized_residual: f64,
    /// The converged unknowns: displacements `3 n + k`, then pressures (a warm start).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub state: Vec<f64>,
}

/// Why a static solve stopped without a solution.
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
