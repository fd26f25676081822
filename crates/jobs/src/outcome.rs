//! What a run produces or why it did not: the vocabulary shared by the kinds and the
//! front ends (the facts compile learns, the typed report, the artifacts, the run errors).

use crate::artifacts::Artifact;
use crate::lean_report::{CalibrateReport, DynamicReport};
use crate::spec_error::SpecError;
use mammasim_fe::solver::SolveError;
use mammasim_fe::Model;
use mammasim_study::bra_fit::BraFitReport;
use mammasim_study::lesion_compression::CompressionReport;
use mammasim_study::StaticReport;
use serde::{Deserialize, Serialize};

/// What compiling found out about a job, kept with it (the service stores it beside the spec
/// and shows it in the job resource).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PlanFacts {
    pub kind: String,
    pub nodes: usize,
    /// Tets of the solve (an embedded lesion's included).
    pub tets: usize,
    /// Free unknowns of the static system.
    pub equations: usize,
    /// The cost model's estimate of the solve, minutes (compression jobs).
    pub estimate_minutes: Option<f64>,
    pub warnings: Vec<String>,
}

/// A failed solve as a run error.
pub(crate) fn solve_error(e: SolveError) -> RunError {
    match e {
        SolveError::Cancelled => RunError::Cancelled,
        e => RunError::Failed(e.to_string()),
    }
}

pub(crate) fn facts(kind: &str, model: &Model, warnings: &[String]) -> PlanFacts {
    PlanFacts {
        kind: kind.to_string(),
        nodes: model.mesh.n_nodes(),
        tets: model.mesh.n_tets() + model.embedded.iter().map(|b| b.tets.len()).sum::<usize>(),
        equations: mammasim_fe::dofs::DofMap::new(model).n_eq,
        estimate_minutes: None,
        warnings: warnings.to_vec(),
    }
}

/// The result document of a job, by kind.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
#[allow(clippy::large_enum_variant)]
pub enum Report {
    Static(StaticReport),
    Compression(CompressionReport),
    Dynamic(DynamicReport),
    Calibrate(CalibrateReport),
    BraFit(BraFitReport),
    Implant(mammasim_study::implant::ImplantReport),
}

/// What a job produces: its report and its files.
#[derive(Debug, Clone)]
pub struct JobOutput {
    pub kind: &'static str,
    pub report: Report,
    pub artifacts: Vec<Artifact>,
}

/// `result.json`: the report with the job's kind, the names of its curves and its artifacts.
#[derive(Serialize)]
struct ResultDocument<'a> {
    kind: &'static str,
    #[serde(flatten)]
    report: &'a Report,
    curves: Vec<&'static str>,
    artifacts: Vec<&'static str>,
}

impl JobOutput {
    /// The curves (`.csv` artifacts) by name.
    pub fn curves(&self) -> Vec<&'static str> {
        self.artifacts
            .iter()
            .filter_map(|a| a.curve_name())
            .collect()
    }

    /// The result document as JSON.
    pub fn result_json(&self) -> serde_json::Result<String> {
        serde_json::to_string(&self.document())
    }

    /// The result document as indented JSON (`result.json` on disk).
    pub fn result_json_pretty(&self) -> serde_json::Result<String> {
        serde_json::to_string_pretty(&self.document())
    }

    fn document(&self) -> ResultDocument<'_> {
        ResultDocument {
            kind: self.kind,
            report: &self.report,
            curves: self.curves(),
            artifacts: self.artifacts.iter().map(|a| a.name).collect(),
        }
    }
}

/// Why a plan did not produce its output.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("cancelled")]
    Cancelled,
    /// An input that only running could check (a synthetic trace's landmarks, a lesion that
    /// inverts).
    #[error(transparent)]
    Invalid(SpecError),
    /// Stopped by its wall-clock budget; `partial` holds the state reached.
    #[error("{message}")]
    OverBudget {
        message: String,
        partial: Vec<Artifact>,
    },
    #[error("{0}")]
    Failed(String),
}
