//! The `bra_fit` kind compiled and run: the standing subject, the bra (parametric on the
//! phantom's shape, or a designer's surface checked against the body) and the settings are
//! built once; the run solves without and with the bra
//! and writes the pressure map, the bra and the report.

use crate::artifacts;
use crate::bra_fit_spec::{BraFitSpec, BraSpec, BraStyleSpec};
use crate::inputs::Inputs;
use crate::material_spec::convert_materials;
use crate::outcome::{facts, solve_error, JobOutput, PlanFacts, Report, RunError};
use crate::spec_error::{pointer_key, SpecError};
use mammasim_fe::mesh::generate::{parametric_bra, BraStyle, BraSurface, ComponentKind};
use mammasim_fe::solver::Observer;
use mammasim_fe::surface::{GroupedSurface, Surface};
use mammasim_fe::Model;
use mammasim_study::bra_fit::{add_bra, run_bra_fit, standing_body, BraFitSettings, StandingBody};
use mammasim_study::bra_upload::{bra_from_upload, UploadFault};
use mammasim_study::target_surface::TargetSurface;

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
        let uploaded = self.bra.surface.is_some();
        let phantom = self.subject.mesh.torso_phantom();
        if uploaded {
            if self.bra.style != BraStyleSpec::default() {
                return Err(SpecError::new(
                    "/bra/style",
                    "a bra given as a surface has no parametric style: drop `style`",
                ));
            }
        } else if phantom.is_none() {
            return Err(SpecError::new(
                "/subject/mesh",
                "the parametric bra is generated on the torso phantom's shape: give \"phantom\", \
                 \"phantom_coarse\" or {\"phantom\": {...}}, or give the bra as a surface \
                 (`bra.surface`)",
            ));
        } else if !self.bra.components.is_empty() || !self.bra.anchors.is_empty() {
            return Err(SpecError::new(
                if self.bra.components.is_empty() {
                    "/bra/anchors"
                } else {
                    "/bra/components"
                },
                "components and anchors describe a bra given as a surface (`bra.surface`)",
            ));
        }
        let style = BraStyle::from(self.bra.style);
        style
            .validate()
            .map_err(|e| SpecError::new(format!("/bra/style/{}", e.field), e.reason))?;
        let mesh = inputs.mesh(&self.subject.mesh, "/subject/mesh")?;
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
        let bra = match (&self.bra.surface, phantom) {
            (Some(source), _) => {
                let surface = inputs.grouped_surface(source, "/bra/surface")?;
                uploaded_bra(&surface, &self.bra, &body)?
            }
            (None, Some(phantom)) => {
                let geometry = phantom.phantom().geometry().map_err(|e| {
                    SpecError::new(format!("/subject/mesh/phantom/{}", e.field), e.reason)
                })?;
                parametric_bra(&geometry, &style)
                    .map_err(|e| SpecError::new(format!("/bra/style/{}", e.field), e.reason))?
            }
            (None, None) => {
                return Err(SpecError::new(
                    "/subject/mesh",
                    "the parametric bra needs the torso phantom as the subject",
                ))
            }
        };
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

/// A designer's bra on the standing body: each fault a 422 naming the component, at the
/// field it comes from (`/bra/components/{name}`, `/bra/anchors/{name}/{i}`, or the surface).
fn uploaded_bra(
    surface: &GroupedSurface,
    spec: &BraSpec,
    body: &StandingBody,
) -> Result<BraSurface, SpecError> {
    let kinds: Vec<(String, ComponentKind)> = spec
        .components
        .iter()
        .map(|(n, k)| (n.clone(), ComponentKind::from(*k)))
        .collect();
    let anchors: Vec<(String, Vec<[f64; 3]>)> = spec
        .anchors
        .iter()
        .map(|(n, a)| (n.clone(), a.clone()))
        .collect();
    let skin = TargetSurface::new(&Surface {
        vertices: body.model.mesh.nodes.clone(),
        triangles: body.skin.clone(),
    })
    .map_err(|e| SpecError::new("/subject/mesh", format!("the skin: {e}")))?;
    bra_from_upload(surface, &kinds, &anchors, &skin).map_err(|e| {
        let name = pointer_key(&e.component);
        let pointer = match e.fault {
            UploadFault::Material => format!("/bra/components/{name}"),
            UploadFault::Anchor(i) if spec.anchors.contains_key(&e.component) => {
                format!("/bra/anchors/{name}/{i}")
            }
            UploadFault::Anchor(_) => format!("/bra/anchors/{name}"),
            _ => "/bra/surface".to_string(),
        };
        SpecError::new(pointer, e.to_string())
    })
}
