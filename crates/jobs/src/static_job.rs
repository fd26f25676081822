//! The `static` kind compiled and run: the model built once from the spec and its mesh, then
//! solved; the report and the posture artifacts.

use crate::artifacts;
use crate::inputs::Inputs;
use crate::outcome::{facts, solve_error, JobOutput, PlanFacts, Report, RunError};
use crate::spec_error::SpecError;
use crate::static_spec::StaticSpec;
use mammasim_fe::solver::Observer;
use mammasim_fe::Model;
use mammasim_study::{run_static, PostureSettings};
use std::time::Instant;

pub(crate) struct StaticPlan {
    model: Model,
    warnings: Vec<String>,
    settings: PostureSettings,
}

impl StaticSpec {
    /// The posture settings of this spec: solver options and landmarks.
    pub fn posture_settings(&self) -> PostureSettings {
        PostureSettings {
            solver: self.solver_options(),
            landmarks: self.landmarks.clone(),
        }
    }

    pub(crate) fn compile(
        &self,
        inputs: &dyn Inputs,
    ) -> Result<(StaticPlan, PlanFacts), SpecError> {
        let mesh = inputs.mesh(&self.mesh, "/mesh")?;
        let (model, warnings) = self.to_model(mesh)?;
        let facts = facts("static", &model, &warnings);
        Ok((
            StaticPlan {
                model,
                warnings,
                settings: self.posture_settings(),
            },
            facts,
        ))
    }
}

impl StaticPlan {
    pub(crate) fn run(self, observer: &dyn Observer) -> Result<JobOutput, RunError> {
        let start = Instant::now();
        let outcome = run_static(self.model, &self.settings, self.warnings, start, observer)
            .map_err(solve_error)?;
        let artifacts =
            artifacts::posture(&outcome).map_err(|e| RunError::Failed(e.to_string()))?;
        Ok(JobOutput {
            kind: "static",
            report: Report::Static(outcome.report),
            artifacts,
        })
    }
}
