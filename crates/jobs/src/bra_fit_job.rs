//! The `bra_fit` kind compiled and run: the standing subject, the parametric bra on the
//! phantom's shape and the settings are built once; the run solves without and with the bra
//! and writes the pressure map, the bra and the report.

use crate::artifacts;
use crate::bra_fit_spec::BraFitSpec;
use crate::inputs::Inputs;
use crate::material_spec::convert_materials;
use crate::outcome::{facts, solve_error, JobOutput, PlanFacts, Report, RunError};
use crate::spec_error::{pointer_key, SpecError};
use mammasim_fe::mesh::generate::{parametric_bra, BraStyle, BraSurface};
use mammasim_fe::solver::Observer;
use mammasim_fe::Model;
use mammasim_study::bra_fit::{add_bra, run_bra_fit, standing_body, BraFitSettings};

pub(crate) struct BraFitPlan {
    body: Model,
    skin: Vec<[usize; 3]>,
    nipples: [usize; 2],
    bra: BraSurface,
    settings: BraFitSettings,
    warnings: Vec<String>,
}

impl BraFitSpec {
    pub(crate) fn compile(
        &self,
        inputs: &dyn Inputs,
    ) -> Result<(BraFitPlan, PlanFacts), SpecError> {
        let settings = self.settings()?;
        let Some(phantom) = self.subject.mesh.torso_phantom() else {
            return Err(SpecError::new(
                "/subject/mesh",
                "the parametric bra is generated on the torso phantom's shape: give \"phantom\", \
                 \"phantom_coarse\" or {\"phantom\": {...}} (bras for other subjects are not \
                 supported yet)",
            ));
        };
        let style = BraStyle::from(self.bra.style);
        style
            .validate()
            .map_err(|e| SpecError::new(format!("/bra/style/{}", e.field), e.reason))?;
        let mesh = inputs.mesh(&self.subject.mesh, "/subject/mesh")?;
        let geometry = phantom
            .phantom()
            .geometry()
            .map_err(|e| SpecError::new(format!("/subject/mesh/phantom/{}", e.field), e.reason))?;
        let (by_name, warnings) = convert_materials("/subject/materials", &self.subject.materials)?;
        if let Some(r) = mesh.regions.iter().find(|r| !by_name.contains_key(*r)) {
            return Err(SpecError::new(
                "/subject/materials",
                format!("no material for mesh region '{r}'"),
            ));
        }
        if let Some(name) = by_name.keys().find(|n| mesh.region_index(n).is_none()) {
            return Err(SpecError::new(
                format!("/subject/materials/{}", pointer_key(name)),
                format!(
                    "the mesh has no region '{name}' (regions: {:?})",
                    mesh.regions
                ),
            ));
        }
        let mut body = standing_body(
            mesh,
            |r| by_name.get(r).copied(),
            self.subject.element.formulation(),
        )
        .map_err(|e| SpecError::new("/subject/mesh", e))?;
        if let Some(sk) = &self.subject.skin {
            let skin = sk.membrane(&body.model.mesh, "/subject")?;
            body.model.membranes.push(skin);
        }
        let bra = parametric_bra(&geometry, &style)
            .map_err(|e| SpecError::new(format!("/bra/style/{}", e.field), e.reason))?;
        let mut with_bra = body.model.clone();
        add_bra(&mut with_bra, &body.skin, &bra, &settings);
        let facts = facts("bra_fit", &with_bra, &warnings);
        Ok((
            BraFitPlan {
                body: body.model,
                skin: body.skin,
                nipples: body.nipples,
                bra,
                settings,
                warnings,
            },
            facts,
        ))
    }
}

impl BraFitPlan {
    pub(crate) fn run(self, observer: &dyn Observer) -> Result<JobOutput, RunError> {
        let mut outcome = run_bra_fit(
            self.body,
            &self.skin,
            &self.bra,
            self.nipples,
            &self.settings,
            observer,
        )
        .map_err(solve_error)?;
        outcome.report.warnings = self.warnings;
        let artifacts = artifacts::bra_fit(&outcome, &self.skin)
            .map_err(|e| RunError::Failed(e.to_string()))?;
        Ok(JobOutput {
            kind: "bra_fit",
            report: Report::BraFit(outcome.report),
            artifacts,
        })
    }
}
