//! The `implant` kind compiled and run: the pockets cut into the subject's mesh and the model
//! built on it once, with a volume-controlled cavity per pocket; the run inflates them.

use crate::artifacts;
use crate::implant_spec::{Breast, FootprintSpec, ImplantSpec};
use crate::inputs::Inputs;
use crate::outcome::{facts, solve_error, JobOutput, PlanFacts, Report, RunError};
use crate::spec_error::SpecError;
use mammasim_fe::mesh::pocket::Pocket;
use mammasim_fe::solver::Observer;
use mammasim_fe::surface::Surface;
use mammasim_fe::{Formulation, Model};
use mammasim_study::implant::{
    compare_post_op, open_pockets, pocket_cavities, run_implant, Footprint, ImplantReport,
    PocketPlan, PostOp,
};
use mammasim_study::PostureSettings;
use std::time::Instant;

pub(crate) struct ImplantPlan {
    model: Model,
    plans: Vec<PocketPlan>,
    pockets: Vec<Pocket>,
    warnings: Vec<String>,
    settings: PostureSettings,
    post_op: Option<PostOpInput>,
}

/// The post-operative surface and landmarks, resolved at compile.
struct PostOpInput {
    surface: Surface,
    landmarks: Vec<(String, [f64; 3])>,
    align_nodes: Option<Vec<usize>>,
}

impl ImplantSpec {
    pub(crate) fn compile(
        &self,
        inputs: &dyn Inputs,
    ) -> Result<(ImplantPlan, PlanFacts), SpecError> {
        self.check()?;
        if self.subject.element.formulation() == Formulation::Tet10 {
            return Err(SpecError::new(
                "/subject/element",
                "a pocket needs a linear element (default, mini or tet4)",
            ));
        }
        let mut mesh = inputs.mesh(&self.subject.mesh, "/subject/mesh")?;
        let geometry = self
            .subject
            .mesh
            .torso_phantom()
            .and_then(|p| p.phantom().geometry().ok());
        let plans = self
            .implants
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let footprint = match &p.footprint {
                    FootprintSpec::Breast { breast, fraction } => match &geometry {
                        Some(g) => {
                            Footprint::under_phantom_breast(g, *breast == Breast::Left, *fraction)
                        }
                        None => {
                            return Err(SpecError::new(
                                format!("/implants/{i}/footprint/breast"),
                                "a footprint by breast needs a torso phantom subject \
                                 (\"phantom\", \"phantom_coarse\" or {\"phantom\": ...}); on \
                                 another mesh give centre_mm, normal and radii_mm",
                            ))
                        }
                    },
                    FootprintSpec::Ellipse {
                        centre_mm,
                        normal,
                        radii_mm,
                        depth_mm,
                    } => Footprint {
                        centre_mm: *centre_mm,
                        normal: *normal,
                        radii_mm: *radii_mm,
                        depth_mm: *depth_mm,
                    },
                };
                Ok(PocketPlan {
                    name: p.name.clone(),
                    lower: p.lower_region.clone(),
                    upper: p.upper_region.clone(),
                    footprint,
                    volume_ml: p.volume_ml,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let pockets = open_pockets(&mut mesh, &plans).map_err(|e| {
            let i = plans.iter().position(|p| p.name == e.pocket()).unwrap_or(0);
            SpecError::new(format!("/implants/{i}/footprint"), e.to_string())
        })?;
        let post_op = match &self.post_op {
            None => None,
            Some(p) => {
                let surface = inputs.surface(&p.surface, "/post_op/surface")?;
                mammasim_study::target_surface::TargetSurface::new(&surface)
                    .map_err(|e| SpecError::new("/post_op/surface", e.to_string()))?;
                let align_nodes = match &p.align_set {
                    None => None,
                    Some(set) => Some(mesh.node_sets.get(set).cloned().ok_or_else(|| {
                        SpecError::new(
                            "/post_op/align_set",
                            format!("the subject's mesh has no node set '{set}'"),
                        )
                    })?),
                };
                Some(PostOpInput {
                    surface,
                    landmarks: p.landmarks.iter().map(|(k, v)| (k.clone(), *v)).collect(),
                    align_nodes,
                })
            }
        };
        let (mut model, warnings) = self
            .subject
            .to_model(mesh)
            .map_err(|e| e.within("/subject"))?;
        model.cavities = pocket_cavities(&model.mesh, &plans, &pockets);
        let facts = facts("implant", &model, &warnings);
        Ok((
            ImplantPlan {
                model,
                plans,
                pockets,
                warnings,
                settings: self.subject.posture_settings(),
                post_op,
            },
            facts,
        ))
    }
}

impl ImplantPlan {
    pub(crate) fn run(self, observer: &dyn Observer) -> Result<JobOutput, RunError> {
        let start = Instant::now();
        let (pockets, outcome) = run_implant(
            self.model,
            &self.pockets,
            &self.settings,
            self.warnings,
            start,
            observer,
        )
        .map_err(solve_error)?;
        let post_op = match &self.post_op {
            None => None,
            Some(p) => Some(
                compare_post_op(
                    &outcome,
                    &self.plans,
                    &self.pockets,
                    &PostOp {
                        surface: &p.surface,
                        landmarks: &p.landmarks,
                        align_nodes: p.align_nodes.as_deref(),
                    },
                )
                .map_err(|e| RunError::Failed(format!("the post-operative comparison: {e}")))?,
            ),
        };
        let artifacts = artifacts::implant(&outcome, &pockets, post_op.as_ref())
            .map_err(|e| RunError::Failed(e.to_string()))?;
        Ok(JobOutput {
            kind: "implant",
            report: Report::Implant(ImplantReport {
                pockets,
                solve: outcome.report,
                post_op,
            }),
            artifacts,
        })
    }
}
