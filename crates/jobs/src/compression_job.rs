//! The `compression` kind compiled and run: the breast model, the lesion, the loading onto a
//! target surface and the budget check are built once ([`CompressionProblem::prepare`]); the
//! run solves and measures the lesion.

use crate::artifacts;
use crate::compression_spec::{CompressionSpec, LesionSpec};
use crate::inputs::Inputs;
use crate::outcome::{facts, solve_error, JobOutput, PlanFacts, Report, RunError};
use crate::spec_error::SpecError;
use crate::static_spec::ElementChoice;
use mammasim_fe::solver::Observer;
use mammasim_study::lesion_compression::{
    CompressionError, CompressionInput, CompressionProblem, CompressionSetup, ElementPolicy,
    LesionModel, ObservedGeometry, TargetLoading,
};

pub(crate) struct CompressionPlan {
    problem: CompressionProblem,
}

/// Where in a compression spec each input of the study sits.
fn pointer(input: CompressionInput) -> &'static str {
    use CompressionInput as I;
    match input {
        I::BreastMesh => "/breast/mesh",
        I::BreastElement => "/breast/element",
        I::LesionCenter => "/lesion/center_mm",
        I::LesionRadius => "/lesion/radius_mm",
        I::LesionRegion => "/lesion/region",
        I::LesionMesh => "/lesion/mesh",
        I::Lesion => "/lesion",
        I::TargetSurface => "/target_surface/surface",
        I::TargetNodes => "/target_surface/nodes",
        I::ObservedMesh => "/observed/mesh",
        I::ObservedSurface => "/observed/surface",
        I::ReferenceMesh => "/reference/mesh",
        I::Budget => "/budget_minutes",
    }
}

impl CompressionSpec {
    pub(crate) fn compile(
        &self,
        inputs: &dyn Inputs,
    ) -> Result<(CompressionPlan, PlanFacts), SpecError> {
        let problem = self.problem(inputs)?;
        let mut facts = facts("compression", problem.model(), problem.warnings());
        facts.estimate_minutes = Some(problem.estimate().minutes);
        Ok((CompressionPlan { problem }, facts))
    }

    /// The study's compression problem of this spec, prepared (what [`crate::JobSpec::compile`]
    /// wraps in a plan); its run returns the full outcome (model, solution, lesion geometry).
    pub fn problem(&self, inputs: &dyn Inputs) -> Result<CompressionProblem, SpecError> {
        self.check()?;
        let breast = inputs.mesh(&self.breast.mesh, "/breast/mesh")?;
        let (model, warnings) = self
            .breast
            .to_model(breast)
            .map_err(|e| e.within("/breast"))?;
        let material = |m: &crate::material_spec::MaterialSpec| {
            m.to_material("/lesion/material").map(|(m, _)| m)
        };
        let lesion = match &self.lesion {
            LesionSpec::SpecificElements {
                center_mm,
                radius_mm,
                material: m,
            } => LesionModel::SpecificElements {
                center_mm: *center_mm,
                radius_mm: *radius_mm,
                material: material(m)?,
            },
            LesionSpec::SingleNode { center_mm } => LesionModel::SingleNode {
                center_mm: *center_mm,
            },
            LesionSpec::Conformal { region } => LesionModel::Conformal {
                region: region.clone(),
            },
            LesionSpec::Embedded { mesh, material: m } => LesionModel::Embedded {
                mesh: inputs.mesh(mesh, "/lesion/mesh")?,
                material: material(m)?,
            },
        };
        let target = match &self.target_surface {
            Some(t) => Some(TargetLoading {
                surface: inputs.surface(&t.surface, "/target_surface/surface")?,
                nodes: t.nodes.clone(),
            }),
            None => None,
        };
        let observed = match &self.observed {
            Some(o) => match (&o.mesh, &o.surface) {
                (Some(m), _) => Some(ObservedGeometry::Mesh(inputs.mesh(m, "/observed/mesh")?)),
                (None, Some(s)) => Some(ObservedGeometry::Surface(
                    inputs.surface(s, "/observed/surface")?,
                )),
                (None, None) => None,
            },
            None => None,
        };
        let reference = match &self.reference {
            Some(r) => Some(inputs.mesh(&r.mesh, "/reference/mesh")?),
            None => None,
        };
        let setup = CompressionSetup {
            lesion,
            target,
            observed_centroid_mm: self.observed.as_ref().and_then(|o| o.centroid_mm),
            observed,
            reference,
            budget_minutes: self.budget_minutes,
            posture: self.breast.posture_settings(),
            element: if self.breast.element == ElementChoice::Default {
                ElementPolicy::MostAccurateInBudget
            } else {
                ElementPolicy::AsGiven
            },
        };
        CompressionProblem::prepare(model, warnings, setup).map_err(invalid)
    }
}

/// A study error about an input, at that input's pointer.
pub fn invalid(e: CompressionError) -> SpecError {
    SpecError::new(e.input().map_or("", pointer), e.to_string())
}

impl CompressionPlan {
    pub(crate) fn run(
        self,
        observer: &dyn Observer,
        budget_s: Option<f64>,
    ) -> Result<JobOutput, RunError> {
        let (nodes, tets) = {
            let mesh = &self.problem.model().mesh;
            (mesh.nodes.clone(), mesh.tets.clone())
        };
        match self.problem.run(observer, budget_s) {
            Ok(outcome) => {
                let artifacts = artifacts::compression(&outcome)
                    .map_err(|e| RunError::Failed(e.to_string()))?;
                Ok(JobOutput {
                    kind: "compression",
                    report: Report::Compression(outcome.report),
                    artifacts,
                })
            }
            Err(CompressionError::Solve(e)) => Err(solve_error(e)),
            Err(e) => {
                let CompressionError::OverBudget { partial, .. } = &e else {
                    return Err(RunError::Invalid(invalid(e)));
                };
                let c = partial.lesion_centroid_mm;
                let message = format!(
                    "{e}; at t = {:.3} the lesion centroid was at [{:.2}, {:.2}, {:.2}] mm",
                    partial.t, c[0], c[1], c[2]
                );
                let partial = artifacts::partial_compression(&nodes, &tets, partial)
                    .map_err(|e| RunError::Failed(e.to_string()))?;
                Err(RunError::OverBudget { message, partial })
            }
        }
    }
}
