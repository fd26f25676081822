//! The `implant` kind compiled and run: the pockets cut into the subject's mesh and the model
//! built on it once, with a volume-controlled cavity per pocket; the run inflates them.

use crate::artifacts;
use crate::implant_spec::{Breast, FillSpec, FootprintSpec, ImplantSpec, DEFAULT_FRACTION};
use crate::inputs::Inputs;
use crate::outcome::{facts, solve_error, JobOutput, PlanFacts, Report, RunError};
use crate::spec_error::SpecError;
use mammasim_fe::dofs::DofMap;
use mammasim_fe::mesh::pocket::Pocket;
use mammasim_fe::solver::{Observer, SolveError};
use mammasim_fe::surface::Surface;
use mammasim_fe::{Formulation, Model};
use mammasim_study::budget::{BudgetStop, LastIncrement};
use mammasim_study::implant::{
    compare_post_op, open_pockets, pocket_cavities, run_implant, Fill, Footprint, ImplantReport,
    ImplantRun, ImplantRunError, Planned, PocketPlan, PostOp,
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
    /// The clinical budget, seconds.
    budget_s: f64,
    fill: Fill,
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
                let at = format!("/implants/{i}/implant");
                let mut faces_of_set = None;
                let shape = match &p.implant {
                    None => None,
                    Some(c) => c.resolve(Some(inputs), &at)?,
                };
                let volume_ml = p.volume(shape.as_ref());
                crate::implant_spec::check_volume(volume_ml, &at)?;
                let footprint = match &p.footprint {
                    FootprintSpec::Breast { breast, fraction } => match &geometry {
                        Some(g) => {
                            // the implant's width, unless a fraction is given
                            let fraction = match (fraction, &shape) {
                                (Some(f), _) => *f,
                                (None, Some(s)) => {
                                    let f = 0.5 * s.width_mm / g.base_radius;
                                    if f > 1.0 {
                                        return Err(SpecError::new(
                                            format!("/implants/{i}/implant"),
                                            format!(
                                                "the implant is {} mm wide, the breast's base {:.0} \
                                                 mm: choose a narrower one",
                                                s.width_mm,
                                                2.0 * g.base_radius
                                            ),
                                        ));
                                    }
                                    f
                                }
                                (None, None) => DEFAULT_FRACTION,
                            };
                            Footprint::under_phantom_breast(g, *breast == Breast::Left, fraction)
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
                    FootprintSpec::FacetSet { facet_set } => {
                        let faces = mesh.facet_sets.get(facet_set).ok_or_else(|| {
                            SpecError::new(
                                format!("/implants/{i}/footprint/facet_set"),
                                format!(
                                    "the subject's mesh has no facet set '{facet_set}' (it has {:?})",
                                    mesh.facet_sets.keys().collect::<Vec<_>>()
                                ),
                            )
                        })?;
                        faces_of_set = Some(faces.clone());
                        // measured on the cut (Footprint::of_cut)
                        Footprint {
                            centre_mm: [0.0; 3],
                            normal: [0.0, 0.0, 1.0],
                            radii_mm: [1.0, 1.0],
                            depth_mm: 1.0,
                        }
                    }
                };
                Ok(PocketPlan {
                    name: p.name.clone(),
                    lower: p.lower_region.clone(),
                    upper: p.upper_region.clone(),
                    footprint,
                    volume_ml,
                    shape,
                    faces: faces_of_set,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut plans = plans;
        let pockets = open_pockets(&mut mesh, &mut plans).map_err(|e| {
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
        let fill = match &self.fill {
            FillSpec::None => Fill::Empty,
            FillSpec::Gel { bulk_modulus_kpa } => Fill::Gel {
                bulk_modulus_kpa: *bulk_modulus_kpa,
            },
            FillSpec::Solid { material, layers } => Fill::Solid {
                material: material.to_material("/fill/material")?.0,
                layers: *layers,
            },
        };
        model.cavities = pocket_cavities(&model.mesh, &plans, &pockets, &fill);
        let mut facts = facts("implant", &model, &warnings);
        let solver = self.subject.solver_options();
        let steps = mammasim_study::budget::load_steps(solver.steps, solver.max_increment);
        let mut estimate =
            mammasim_study::budget::estimate_bordered(facts.equations, facts.tets, steps);
        if let FillSpec::Solid { layers, .. } = &self.fill {
            // the settling solve: each implant's nodes (3 displacements and a pressure each)
            // and its wall's pressures on top of the tissue's; about three tets per layer
            // and wall triangle
            let layers = if *layers == 0 { 4 } else { *layers };
            let (mut equations, mut tets) = (facts.equations, facts.tets);
            for p in &pockets {
                equations += 4 * p.split.len() * (layers - 1) + p.wall.len() / 2;
                tets += 3 * layers * p.wall.len() / 2;
            }
            // the settling's symmetric factorization costs about what the inflation's LU does
            // per equation squared on these meshes (benches/implant.rs: 53 s against 104 s at
            // seed 003's size, with 10 % more equations)
            let settle = mammasim_study::budget::estimate_bordered(equations, tets, steps);
            estimate.minutes += settle.minutes;
        }
        if estimate.minutes > self.budget_minutes {
            return Err(SpecError::new(
                "/budget_minutes",
                format!(
                    "the solve is estimated at {:.1} min ({} equations, {:.0} iterations of \
                     {:.2} s), over the budget of {} min: coarsen the mesh or raise the budget",
                    estimate.minutes,
                    estimate.equations,
                    estimate.iterations,
                    estimate.seconds_per_iteration,
                    self.budget_minutes
                ),
            ));
        }
        facts.estimate_minutes = Some(estimate.minutes);
        Ok((
            ImplantPlan {
                model,
                plans,
                pockets,
                warnings,
                settings: self.subject.posture_settings(),
                post_op,
                budget_s: 60.0 * self.budget_minutes,
                fill,
            },
            facts,
        ))
    }
}

impl ImplantPlan {
    /// Runs the job, stopped at `budget_s` seconds instead of the spec's budget when given.
    pub(crate) fn run(
        self,
        observer: &dyn Observer,
        budget_s: Option<f64>,
    ) -> Result<JobOutput, RunError> {
        let start = Instant::now();
        let stop = BudgetStop::new(observer, start, budget_s.unwrap_or(self.budget_s));
        let (nodes, tets) = (self.model.mesh.nodes.clone(), self.model.mesh.tets.clone());
        let n_cavities = self.model.cavities.len();
        let names: Vec<String> = self.model.cavities.iter().map(|c| c.name.clone()).collect();
        let inflation_unknowns = DofMap::new(&self.model).n_dofs;
        let targets: Vec<(String, f64)> = self
            .plans
            .iter()
            .map(|p| (p.name.clone(), p.volume_ml))
            .collect();
        let run = match run_implant(
            self.model,
            Planned {
                plans: &self.plans,
                pockets: &self.pockets,
            },
            &self.fill,
            &self.settings,
            self.warnings,
            start,
            &stop,
        ) {
            Ok(done) => done,
            Err(e) if stop.stopped() && matches!(e.solve(), Some(SolveError::Cancelled)) => {
                let LastIncrement {
                    t,
                    increments,
                    state,
                } = stop.last();
                // the inflation's state ends with the pockets' pressures; the settling's
                // (solid implants set in) releases them
                let stage = if state.len() == inflation_unknowns {
                    let pressures = &state[state.len().saturating_sub(n_cavities)..];
                    let held: Vec<String> = names
                        .iter()
                        .zip(pressures)
                        .map(|(n, p)| format!("{n} {p:.3} kPa"))
                        .collect();
                    format!("inflating the pockets: {}", held.join(", "))
                } else {
                    "the implants settling as the pockets' pressure is released".to_string()
                };
                let message = format!(
                    "stopped at its budget of {:.1} min after {increments} increments, at load \
                     fraction {t:.3} ({stage})",
                    stop.budget_s() / 60.0,
                );
                let partial = artifacts::partial_state(&nodes, &tets, &state, t, increments)
                    .map_err(|e| RunError::Failed(e.to_string()))?;
                return Err(RunError::OverBudget { message, partial });
            }
            Err(ImplantRunError::Inflate(
                e @ (SolveError::NonConvergence { t, .. } | SolveError::ElementInversion { t, .. }),
            )) => {
                // the volume follows the load fraction: t of each target was reached
                let reached: Vec<String> = targets
                    .iter()
                    .map(|(n, v)| format!("{n} {:.0} of {v:.0} mL", t * v))
                    .collect();
                return Err(RunError::Failed(format!(
                    "the pockets could not be inflated past {} ({e}): the tissue around them \
                     gives way before the volume is reached; a larger footprint or a smaller \
                     implant may fit",
                    reached.join(", ")
                )));
            }
            Err(ImplantRunError::Inflate(e) | ImplantRunError::Settle(e)) => {
                return Err(solve_error(e))
            }
            Err(e @ ImplantRunError::Fill { .. }) => return Err(RunError::Failed(e.to_string())),
        };
        let ImplantRun {
            pockets,
            implants,
            inflation,
            outcome,
        } = run;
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
        let artifacts = artifacts::implant(&outcome, &pockets, &implants, post_op.as_ref())
            .map_err(|e| RunError::Failed(e.to_string()))?;
        Ok(JobOutput {
            kind: "implant",
            report: Report::Implant(ImplantReport {
                pockets,
                implants,
                solve: outcome.report,
                inflation,
                post_op,
            }),
            artifacts,
        })
    }
}
