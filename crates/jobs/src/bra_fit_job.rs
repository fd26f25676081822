//! The `bra_fit` kind compiled and run: the standing subject, the bra (parametric on the
//! phantom's shape, or a designer's surface checked against the body) and the settings are
//! built once; the run solves without and with the bra
//! and writes the pressure map, the bra and the report.

use crate::artifacts::{self, Artifact};
use crate::bra_fit_spec::{BraFitSpec, BraMotionSpec, BraSpec, BraStyleSpec};
use crate::inputs::Inputs;
use crate::lean_jobs::{lean_error, walking_trace};
use crate::material_spec::convert_materials;
use crate::outcome::{facts, solve_error, JobOutput, PlanFacts, Report, RunError};
use crate::spec_error::{pointer_key, SpecError};
use mammasim_fe::mesh::generate::{parametric_bra, BraStyle, BraSurface, ComponentKind};
use mammasim_fe::solver::Observer;
use mammasim_fe::surface::{GroupedSurface, Surface};
use mammasim_fe::Model;
use mammasim_io::curves::write_curves_csv;
use mammasim_study::bra_fit::{
    add_bra, nipple_relative_to_torso, run_bra_fit, standing_body, walk_in_bra, BraFitSettings,
    BraMotionReport, StandingBody,
};
use mammasim_study::bra_upload::{bra_from_upload, UploadFault};
use mammasim_study::target_surface::TargetSurface;
use mammasim_study::walking::WalkingTrace;

pub(crate) struct BraFitPlan {
    body: Model,
    skin: Vec<[usize; 3]>,
    nipples: [usize; 2],
    bra: BraSurface,
    settings: BraFitSettings,
    warnings: Vec<String>,
    /// The walking drive and its settings, when the spec asks for the bra in motion.
    motion: Option<(WalkingTrace, BraMotionSpec)>,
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
        let motion = match &self.motion {
            Some(m) => Some((
                walking_trace(inputs, &m.walking, "/motion/walking")?,
                m.clone(),
            )),
            None => None,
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
                motion,
            },
            facts,
        ))
    }
}

impl BraFitPlan {
    pub(crate) fn run(self, observer: &dyn Observer) -> Result<JobOutput, RunError> {
        let bare = self.motion.as_ref().map(|_| self.body.clone());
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
        let mut artifacts = artifacts::bra_fit(&outcome, &self.skin)
            .map_err(|e| RunError::Failed(e.to_string()))?;
        if let (Some((trace, m)), Some(bare)) = (&self.motion, &bare) {
            let r = walk_in_bra(
                bare,
                &outcome,
                self.nipples,
                trace,
                m.filter_window,
                &m.dynamics,
                observer,
            )
            .map_err(lean_error)?;
            artifacts.push(Artifact::csv("walking.csv", bra_walking_csv(&r)));
            outcome.report.motion = Some(r);
        }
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

/// `walking.csv` of a bra in motion: the drive, and the nipple's displacement relative to
/// the torso without and with the bra (what [`BraMotionReport`]'s amplitudes are taken of).
fn bra_walking_csv(r: &BraMotionReport) -> String {
    let col = |v: &[[f64; 3]], k: usize| v.iter().map(|p| p[k]).collect::<Vec<_>>();
    let clav = &r.with_bra.clavicle_displacement_mm;
    let (bare, dressed) = (
        nipple_relative_to_torso(&r.without_bra),
        nipple_relative_to_torso(&r.with_bra),
    );
    let cols: Vec<(&str, Vec<f64>)> = vec![
        ("t_s", r.with_bra.times.clone()),
        ("clavicle_x_mm", col(clav, 0)),
        ("clavicle_y_mm", col(clav, 1)),
        ("clavicle_z_mm", col(clav, 2)),
        ("nipple_rel_x_without_bra_mm", col(&bare, 0)),
        ("nipple_rel_y_without_bra_mm", col(&bare, 1)),
        ("nipple_rel_z_without_bra_mm", col(&bare, 2)),
        ("nipple_rel_x_with_bra_mm", col(&dressed, 0)),
        ("nipple_rel_y_with_bra_mm", col(&dressed, 1)),
        ("nipple_rel_z_with_bra_mm", col(&dressed, 2)),
    ];
    let refs: Vec<(&str, &[f64])> = cols.iter().map(|(n, v)| (*n, v.as_slice())).collect();
    write_curves_csv(&refs)
}
