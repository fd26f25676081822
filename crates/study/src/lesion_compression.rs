//! The `compression` job (seed 002): the breast with its lesion (one of the four lesion models
//! of Table 1) compressed by plates or onto a target surface, and where the lesion went.
//!
//! [`CompressionProblem::prepare`] builds everything once (lesion tets or embedded body,
//! host location, closest-point loading, the cost estimate and the budget check); its errors
//! name the input they concern ([`CompressionError::input`]). [`CompressionProblem::run`]
//! solves and measures.

use super::budget::{estimate, BudgetStop, CostEstimate, LastIncrement};
use super::compression::{plate_samples, PlateSample};
use super::lesion::{
    centroid_error, lesion_report, overlap, CentroidError, LesionError, LesionGeometry,
    LesionReport, Overlap, OverlapOptions,
};
use super::static_posture::{run_static, PostureSettings, StaticOutcome};
use super::target_surface::{
    closest_point_displacements, distances_to, surface_distance, to_constraints, SurfaceFit,
    TargetSurface, TargetSurfaceError,
};
use mammasim_fe::embedding::{embed_points, Embedded, EmbeddingError, HostIndex, DEFAULT_TOL};
use mammasim_fe::load_curve::LoadCurve;
use mammasim_fe::material::Material;
use mammasim_fe::mesh::{Mesh, MeshError};
use mammasim_fe::model::EmbeddedBody;
use mammasim_fe::rigid_plate::{current_positions, RigidPlate};
use mammasim_fe::solver::{Observer, Progress, SolveError};
use mammasim_fe::surface::Surface;
use mammasim_fe::{Formulation, Model};
use serde::Serialize;
use std::sync::Mutex;
use std::time::Instant;

/// One of the four lesion models of seed 002's Table 1.
#[derive(Debug, Clone)]
pub enum LesionModel {
    /// The breast tets whose centroid lies in the sphere take the lesion's material.
    SpecificElements {
        center_mm: [f64; 3],
        radius_mm: f64,
        material: Material,
    },
    /// One tracked point, no stiffness of its own.
    SingleNode { center_mm: [f64; 3] },
    /// A region of the breast mesh (its material is the breast model's).
    Conformal { region: String },
    /// An independent tet mesh tied into the breast mesh.
    Embedded { mesh: Mesh, material: Material },
}

impl LesionModel {
    pub fn name(&self) -> &'static str {
        match self {
            LesionModel::SpecificElements { .. } => "specific_elements",
            LesionModel::SingleNode { .. } => "single_node",
            LesionModel::Conformal { .. } => "conformal",
            LesionModel::Embedded { .. } => "embedded",
        }
    }
}

/// The observed (segmented, compressed) lesion, for the overlap and Dice of Table 1.
#[derive(Debug, Clone)]
pub enum ObservedGeometry {
    Mesh(Mesh),
    /// A closed surface, star-shaped about its centroid.
    Surface(Surface),
}

/// Closest-point loading: the breast surface nodes (all boundary nodes or those of the node
/// set `nodes`, minus constrained ones) move onto `surface` along the load ramp (Fig. 8).
#[derive(Debug, Clone)]
pub struct TargetLoading {
    pub surface: Surface,
    pub nodes: Option<String>,
}

/// Everything a compression needs besides the breast model.
#[derive(Debug, Clone)]
pub struct CompressionSetup {
    pub lesion: LesionModel,
    pub target: Option<TargetLoading>,
    /// The lesion centroid seen in the compressed image.
    pub observed_centroid_mm: Option<[f64; 3]>,
    pub observed: Option<ObservedGeometry>,
    /// Another solver's compressed breast, node for node.
    pub reference: Option<Mesh>,
    /// Wall-clock budget of the solve, minutes.
    pub budget_minutes: f64,
    pub posture: PostureSettings,
    pub element: ElementPolicy,
}

/// How the breast's element is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ElementPolicy {
    /// The model's own: the spec named it.
    #[default]
    AsGiven,
    /// The spec left it to the default: the quadratic tet10 (P2–P1), whose lesion travel
    /// under compression errs a third as much as MINI's on the same mesh (5.6 % against 17 %
    /// on the coarse lesion phantom: benches/README.md, "Convergence under compression"),
    /// when the lesion model allows it (an embedded lesion needs a linear host) and its
    /// estimate fits the budget; otherwise the model's own, with a warning that says why.
    MostAccurateInBudget,
}

/// The input a [`CompressionError`] concerns, for the caller to name by its own path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CompressionInput {
    BreastMesh,
    BreastElement,
    LesionCenter,
    LesionRadius,
    LesionRegion,
    LesionMesh,
    Lesion,
    TargetSurface,
    TargetNodes,
    ObservedMesh,
    ObservedSurface,
    ReferenceMesh,
    Budget,
}

#[derive(Debug, thiserror::Error)]
pub enum CompressionError {
    #[error("the breast mesh cannot be indexed: {0}")]
    BreastIndex(EmbeddingError),
    #[error("no breast tet has its centroid inside the lesion sphere")]
    EmptySphere,
    #[error("{0}")]
    LesionPoint(EmbeddingError),
    #[error("no such region in the mesh")]
    NoRegion,
    #[error("{0}")]
    LesionOutside(EmbeddingError),
    #[error("{1}")]
    Lesion(CompressionInput, LesionError),
    #[error("an embedded lesion needs a linear breast element (mini or tet4)")]
    EmbeddedNeedsLinear,
    #[error("{0}")]
    TargetSurface(TargetSurfaceError),
    #[error("{0}")]
    TargetNodes(MeshError),
    #[error("the reference has {reference} nodes, the breast mesh {breast}: not the same mesh")]
    ReferenceNodes { reference: usize, breast: usize },
    #[error(
        "the solve is estimated at {:.1} min ({} equations, {} tets, {} increments), over the budget \
         of {budget_minutes} min: coarsen the mesh, use fewer steps or raise the budget",
        .estimate.minutes, .estimate.equations, .estimate.tets, .estimate.increments
    )]
    EstimateOverBudget {
        estimate: CostEstimate,
        budget_minutes: f64,
    },
    #[error(transparent)]
    Solve(#[from] SolveError),
    #[error(
        "the solve passed its budget of {budget_minutes} min at t = {:.3} of the load path \
         ({} increments converged) and was stopped", .partial.t, .partial.increments
    )]
    OverBudget {
        budget_minutes: f64,
        /// The state reached: the breast and the lesion centroid at the last converged
        /// increment, for the planner to see how far it got.
        partial: Box<PartialCompression>,
    },
}

impl CompressionError {
    /// The input this error is about (`None` for solver failures and the budget stop).
    pub fn input(&self) -> Option<CompressionInput> {
        use CompressionError as E;
        use CompressionInput as I;
        Some(match self {
            E::BreastIndex(_) => I::BreastMesh,
            E::EmptySphere => I::LesionRadius,
            E::LesionPoint(_) => I::LesionCenter,
            E::NoRegion => I::LesionRegion,
            E::LesionOutside(_) => I::LesionMesh,
            E::Lesion(at, _) => *at,
            E::EmbeddedNeedsLinear => I::BreastElement,
            E::TargetSurface(_) => I::TargetSurface,
            E::TargetNodes(_) => I::TargetNodes,
            E::ReferenceNodes { .. } => I::ReferenceMesh,
            E::EstimateOverBudget { .. } => I::Budget,
            E::Solve(_) | E::OverBudget { .. } => return None,
        })
    }
}

/// The compressed breast against another answer on the same mesh (a peer solver's).
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct ReferenceComparison {
    pub nodes: usize,
    pub rms_mm: f64,
    pub max_mm: f64,
    pub max_node: usize,
    /// RMS of each component of the difference (this solve minus the reference), mm.
    pub rms_axis_mm: [f64; 3],
    /// Mean of the difference, mm: a rigid offset between the two answers shows here.
    pub mean_offset_mm: [f64; 3],
}

/// Node-by-node comparison of the compressed positions `x` with `reference`.
pub fn compare_with_reference(x: &[[f64; 3]], reference: &[[f64; 3]]) -> ReferenceComparison {
    let d = super::compression::nodal_distance(x, reference);
    let n = x.len().min(reference.len());
    let mut sq = [0.0; 3];
    let mut mean = [0.0; 3];
    for (a, b) in x.iter().zip(reference) {
        for k in 0..3 {
            let e = a[k] - b[k];
            sq[k] += e * e;
            mean[k] += e;
        }
    }
    let nf = n.max(1) as f64;
    ReferenceComparison {
        nodes: n,
        rms_mm: d.rms_mm,
        max_mm: d.max_mm,
        max_node: d.max_node,
        rms_axis_mm: sq.map(|v| (v / nf).sqrt()),
        mean_offset_mm: mean.map(|v| v / nf),
    }
}

/// The result document of a `compression` job.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct CompressionReport {
    pub lesion_model: &'static str,
    /// Centroid travel, volume and surface area of the lesion (volume and area 0 for the
    /// single-node model).
    pub lesion: LesionReport,
    /// Tets that represent the lesion (its breast tets, or the embedded mesh's).
    pub lesion_elements: usize,
    /// All tets of the solve: breast plus embedded lesion.
    pub total_elements: usize,
    pub centroid_error: Option<CentroidError>,
    pub overlap: Option<Overlap>,
    /// Distance of the compressed breast surface to the target (closest-point loading).
    pub target_fit: Option<SurfaceFit>,
    /// Each plate at each converged increment, in increment order (the `plate_force` curve).
    pub plate_path: Vec<PlateSample>,
    /// Nodal distance to the `reference` answer, when one is given.
    pub reference: Option<ReferenceComparison>,
    pub budget_minutes: f64,
    pub estimate: CostEstimate,
    /// The breast solve: plates, reactions, smallest J, solver log and timings.
    pub solve: super::StaticReport,
}

pub struct CompressionOutcome {
    pub report: CompressionReport,
    pub outcome: StaticOutcome,
    /// The lesion before and after (`None` for the single-node model).
    pub lesion_before: Option<LesionGeometry>,
    pub lesion_after: Option<LesionGeometry>,
    /// Closest-point loading: each breast node's distance to the target after the solve, mm
    /// (NaN for the nodes not loaded onto it).
    pub target_distance_mm: Option<Vec<f64>>,
}

/// How the lesion is represented in the model.
enum Tracked {
    Region(usize),
    /// The point and where it sits in the breast mesh.
    Point([f64; 3], Embedded),
    Embedded(usize),
}

/// What a compression stopped by its budget had reached: the last converged increment.
#[derive(Clone, Serialize, schemars::JsonSchema)]
pub struct PartialCompression {
    /// Load fraction reached (`1` is the full plate travel).
    pub t: f64,
    pub increments: usize,
    /// The lesion centroid carried by the breast's displacement at `t`, mm.
    pub lesion_centroid_mm: [f64; 3],
    /// Breast node displacements at `t`, mm.
    #[serde(skip)]
    pub displacement: Vec<[f64; 3]>,
}

impl std::fmt::Debug for PartialCompression {
    /// The displacement field by its length (a breast has tens of thousands of nodes).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PartialCompression")
            .field("t", &self.t)
            .field("increments", &self.increments)
            .field("lesion_centroid_mm", &self.lesion_centroid_mm)
            .field(
                "displacement",
                &format_args!("[{} nodes]", self.displacement.len()),
            )
            .finish()
    }
}

/// Samples each plate at each converged increment (the force against travel curve).
struct PlateRecorder<'a> {
    inner: &'a dyn Observer,
    plates: Vec<RigidPlate>,
    reference: Vec<[f64; 3]>,
    path: Mutex<Vec<PlateSample>>,
}

impl Observer for PlateRecorder<'_> {
    fn progress(&self, p: &Progress) {
        self.inner.progress(p)
    }
    fn increment_converged(&self, t: f64, state: &[f64]) {
        if !self.plates.is_empty() {
            let positions = current_positions(&self.reference, state);
            if let Ok(mut path) = self.path.lock() {
                path.extend(plate_samples(&self.plates, &positions, t));
            }
        }
        self.inner.increment_converged(t, state)
    }
    fn cancelled(&self) -> bool {
        self.inner.cancelled()
    }
}

/// A compression job ready to solve: the breast model with its lesion and loading, and what
/// the report needs again.
pub struct CompressionProblem {
    model: Model,
    warnings: Vec<String>,
    tracked: Tracked,
    /// The indexed target surface and the nodes loaded onto it.
    target: Option<(TargetSurface, Vec<usize>)>,
    /// The lesion's centroid before compression, its host tet's nodes and weights: where the
    /// lesion has gone in a partial state (the point that follows the breast).
    probe: ([f64; 3], [usize; 4], [f64; 4]),
    estimate: CostEstimate,
    lesion_model: &'static str,
    observed_centroid_mm: Option<[f64; 3]>,
    observed: Option<ObservedGeometry>,
    reference: Option<Mesh>,
    budget_minutes: f64,
    posture: PostureSettings,
}

/// The cost estimate of solving `model` with `posture`'s load steps.
fn solve_estimate(model: &Model, posture: &PostureSettings) -> CostEstimate {
    let equations = mammasim_fe::dofs::DofMap::new(model).n_eq;
    let tets = model.mesh.n_tets() + model.embedded.iter().map(|b| b.tets.len()).sum::<usize>();
    estimate(
        equations,
        tets,
        super::budget::load_steps(posture.solver.steps, posture.solver.max_increment),
        model.formulation != Formulation::Tet4,
    )
}

/// What in `model` ties to the mesh's vertices and so needs a linear element, if anything.
fn linear_host_needed(model: &Model) -> Option<&'static str> {
    if !model.embedded.is_empty() {
        Some("the embedded lesion")
    } else if !model.membranes.is_empty() {
        Some("the skin membrane")
    } else if !model.beams.is_empty() || !model.contacts.is_empty() {
        Some("a part in contact")
    } else if !model.placements.is_empty() || !model.cavities.is_empty() {
        Some("an implant")
    } else {
        None
    }
}

impl CompressionProblem {
    /// Adds the lesion and the closest-point loading to the breast `model` (built with its
    /// plates and supports) and checks the cost estimate against the budget, without solving.
    pub fn prepare(
        mut model: Model,
        warnings: Vec<String>,
        setup: CompressionSetup,
    ) -> Result<Self, CompressionError> {
        let CompressionSetup {
            lesion,
            target,
            observed_centroid_mm,
            observed,
            reference,
            budget_minutes,
            posture,
            element,
        } = setup;
        let mut warnings = warnings;
        let lesion_model = lesion.name();
        if let Some(r) = &reference {
            if r.n_nodes() != model.mesh.n_nodes() {
                return Err(CompressionError::ReferenceNodes {
                    reference: r.n_nodes(),
                    breast: model.mesh.n_nodes(),
                });
            }
        }
        // lesion points outside the breast: a clear 422 before anything is solved (the lesion
        // models change regions and add bodies, never the breast's geometry)
        let index = HostIndex::from_mesh(&model.mesh).map_err(CompressionError::BreastIndex)?;
        let centre_given = match &lesion {
            LesionModel::SpecificElements { center_mm, .. }
            | LesionModel::SingleNode { center_mm } => Some(*center_mm),
            _ => None,
        };
        let tracked = match lesion {
            LesionModel::SpecificElements {
                center_mm,
                radius_mm,
                material,
            } => {
                let mesh = &mut model.mesh;
                let name = if mesh.regions.iter().any(|r| r == "lesion") {
                    "lesion_elements".to_string()
                } else {
                    "lesion".to_string()
                };
                let region = mesh.regions.len();
                let mut count = 0;
                for e in 0..mesh.n_tets() {
                    let c: [f64; 3] = std::array::from_fn(|k| {
                        mesh.tets[e].iter().map(|&n| mesh.nodes[n][k]).sum::<f64>() / 4.0
                    });
                    let d2: f64 = (0..3).map(|k| (c[k] - center_mm[k]).powi(2)).sum();
                    if d2 <= radius_mm * radius_mm {
                        mesh.tet_region[e] = region;
                        count += 1;
                    }
                }
                if count == 0 {
                    return Err(CompressionError::EmptySphere);
                }
                mesh.regions.push(name);
                model.materials.push(material);
                Tracked::Region(region)
            }
            LesionModel::SingleNode { center_mm } => {
                let at = embed_points(&index, &[center_mm], DEFAULT_TOL)
                    .map_err(CompressionError::LesionPoint)?;
                Tracked::Point(center_mm, at[0])
            }
            LesionModel::Conformal { region } => {
                let r = model
                    .mesh
                    .region_index(&region)
                    .ok_or(CompressionError::NoRegion)?;
                Tracked::Region(r)
            }
            LesionModel::Embedded { mesh, material } => {
                if model.formulation == Formulation::Tet10 {
                    return Err(CompressionError::EmbeddedNeedsLinear);
                }
                model.embedded.push(EmbeddedBody {
                    name: "lesion".into(),
                    nodes: mesh.nodes,
                    tets: mesh.tets,
                    material,
                });
                Tracked::Embedded(0)
            }
        };
        if let Tracked::Embedded(b) = &tracked {
            embed_points(&index, &model.embedded[*b].nodes, DEFAULT_TOL)
                .map_err(CompressionError::LesionOutside)?;
        }
        let centroid = match (centre_given, &tracked) {
            (Some(c), _) => c,
            (None, Tracked::Region(r)) => LesionGeometry::from_region(&model.mesh, *r)
                .map_err(|e| CompressionError::Lesion(CompressionInput::LesionRegion, e))?
                .centroid(),
            (None, Tracked::Embedded(b)) => {
                let body = &model.embedded[*b];
                LesionGeometry::new(body.nodes.clone(), body.tets.clone())
                    .map_err(|e| CompressionError::Lesion(CompressionInput::LesionMesh, e))?
                    .centroid()
            }
            (None, Tracked::Point(p, _)) => *p,
        };
        let probe = match index.locate(centroid, DEFAULT_TOL) {
            Some(at) => (centroid, index.tets()[at.tet], at.bary),
            // a concave lesion's centroid may lie outside the breast: follow its nearest node
            None => {
                let nearest = (0..model.mesh.n_nodes())
                    .min_by(|&a, &b| {
                        let d = |n: usize| {
                            (0..3)
                                .map(|k| (model.mesh.nodes[n][k] - centroid[k]).powi(2))
                                .sum::<f64>()
                        };
                        d(a).total_cmp(&d(b))
                    })
                    .unwrap_or(0);
                (centroid, [nearest; 4], [0.25; 4])
            }
        };
        // closest-point loading onto the target surface
        let mut target_loading = None;
        if let Some(t) = &target {
            let target = TargetSurface::new(&t.surface).map_err(CompressionError::TargetSurface)?;
            let mut constrained = vec![false; model.mesh.n_nodes()];
            for c in &model.constraints {
                for &n in &c.nodes {
                    constrained[n] = true;
                }
            }
            let candidates = match &t.nodes {
                Some(set) => model
                    .mesh
                    .node_set(set)
                    .map_err(CompressionError::TargetNodes)?
                    .to_vec(),
                None => model.mesh.boundary_node_ids(),
            };
            // only surface nodes can lie on a surface
            let mut on_boundary = vec![false; model.mesh.n_nodes()];
            for n in model.mesh.boundary_node_ids() {
                on_boundary[n] = true;
            }
            let target_nodes: Vec<usize> = candidates
                .into_iter()
                .filter(|&n| on_boundary[n] && !constrained[n])
                .collect();
            let moves = closest_point_displacements(&model.mesh.nodes, &target_nodes, &target);
            model
                .constraints
                .extend(to_constraints(&moves, LoadCurve::ramp()));
            target_loading = Some((target, target_nodes));
        }
        let mut cost = solve_estimate(&model, &posture);
        if element == ElementPolicy::MostAccurateInBudget && model.formulation != Formulation::Tet10
        {
            let given = model.formulation;
            if let Some(why) = linear_host_needed(&model) {
                warnings.push(format!(
                    "{why} needs a linear host: {} is used, whose lesion travel under \
                     compression was 17 % off on a coarse mesh where tet10's was 5.6 %",
                    given.name()
                ));
            } else {
                model.formulation = Formulation::Tet10;
                let quadratic = solve_estimate(&model, &posture);
                if quadratic.minutes <= budget_minutes {
                    cost = quadratic;
                } else {
                    model.formulation = given;
                    warnings.push(format!(
                        "tet10, the accurate element under compression, is estimated at \
                         {:.0} min, over the {budget_minutes} min budget: {} is used, whose \
                         lesion travel was 17 % off on a coarse mesh where tet10's was 5.6 %",
                        quadratic.minutes,
                        given.name()
                    ));
                }
            }
        }
        if cost.minutes > budget_minutes {
            return Err(CompressionError::EstimateOverBudget {
                estimate: cost,
                budget_minutes,
            });
        }
        Ok(Self {
            model,
            warnings,
            tracked,
            target: target_loading,
            probe,
            estimate: cost,
            lesion_model,
            observed_centroid_mm,
            observed,
            reference,
            budget_minutes,
            posture,
        })
    }

    /// The breast model as it will be solved (lesion and loading included).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The cost estimate the budget was checked against.
    pub fn estimate(&self) -> &CostEstimate {
        &self.estimate
    }

    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Solves, stopping at the budget (the job's own, or `budget_s` seconds of wall time when
    /// given), and measures the lesion.
    pub fn run(
        self,
        observer: &dyn Observer,
        budget_s: Option<f64>,
    ) -> Result<CompressionOutcome, CompressionError> {
        let start = Instant::now();
        let budget_s = budget_s.unwrap_or(self.budget_minutes * 60.0);
        let CompressionProblem {
            model,
            warnings,
            tracked,
            target,
            probe,
            estimate: cost,
            lesion_model,
            observed_centroid_mm,
            observed,
            reference,
            budget_minutes,
            posture,
        } = self;
        let span = tracing::info_span!("compression", lesion = lesion_model);
        let _guard = span.enter();
        let stop = BudgetStop::new(observer, start, budget_s);
        let (plates, node_positions) = model.solver_plates();
        let recorder = PlateRecorder {
            inner: &stop,
            plates,
            reference: node_positions,
            path: Mutex::new(Vec::new()),
        };
        let n = model.mesh.n_nodes();
        let outcome = match run_static(model, &posture, warnings, start, &recorder) {
            Err(SolveError::Cancelled) if stop.stopped() => {
                let LastIncrement {
                    t,
                    increments,
                    state,
                } = stop.last();
                let displacement: Vec<[f64; 3]> = (0..n)
                    .map(|a| std::array::from_fn(|k| state.get(3 * a + k).copied().unwrap_or(0.0)))
                    .collect();
                let (c, nodes, w) = probe;
                let lesion_centroid_mm = std::array::from_fn(|k| {
                    c[k] + (0..4)
                        .map(|a| w[a] * displacement[nodes[a]][k])
                        .sum::<f64>()
                });
                return Err(CompressionError::OverBudget {
                    budget_minutes,
                    partial: Box::new(PartialCompression {
                        t,
                        increments,
                        lesion_centroid_mm,
                        displacement,
                    }),
                });
            }
            other => other?,
        };
        let model = &outcome.model;
        let u = &outcome.solution.displacement;
        let lesion_err = |at| move |e| CompressionError::Lesion(at, e);
        let (lesion, before, after, lesion_elements) = match tracked {
            Tracked::Region(r) => {
                let before = LesionGeometry::from_region(&model.mesh, r)
                    .map_err(lesion_err(CompressionInput::Lesion))?;
                let after = before
                    .deformed_by_mesh_field(u)
                    .map_err(lesion_err(CompressionInput::Lesion))?;
                let n = before.tets.len();
                (lesion_report(&before, &after), Some(before), Some(after), n)
            }
            Tracked::Embedded(b) => {
                let body = &model.embedded[b];
                let before = LesionGeometry::new(body.nodes.clone(), body.tets.clone())
                    .map_err(lesion_err(CompressionInput::LesionMesh))?;
                let after = before
                    .deformed(&outcome.solution.embedded_displacement[b])
                    .map_err(lesion_err(CompressionInput::LesionMesh))?;
                let n = before.tets.len();
                (lesion_report(&before, &after), Some(before), Some(after), n)
            }
            Tracked::Point(p, at) => {
                let d = match model.formulation {
                    Formulation::Tet10 => {
                        let q = mammasim_fe::mesh::quadratic::QuadraticTets::new(&model.mesh);
                        at.interpolate_quadratic(&q, &outcome.solution.state)
                    }
                    _ => at.interpolate(&model.mesh.tets, u),
                };
                let after = [p[0] + d[0], p[1] + d[1], p[2] + d[2]];
                let report = LesionReport {
                    centroid_before_mm: p,
                    centroid_after_mm: after,
                    displacement_mm: d,
                    displacement_magnitude_mm: (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt(),
                    volume_before_mm3: 0.0,
                    volume_after_mm3: 0.0,
                    surface_area_before_mm2: 0.0,
                    surface_area_after_mm2: 0.0,
                };
                (report, None, None, 0)
            }
        };
        let centroid_error =
            observed_centroid_mm.map(|c| centroid_error(lesion.centroid_after_mm, c));
        let observed_geometry = match observed {
            Some(ObservedGeometry::Mesh(obs)) => Some((
                LesionGeometry::new(obs.nodes, obs.tets)
                    .map_err(lesion_err(CompressionInput::ObservedMesh))?,
                CompressionInput::ObservedMesh,
            )),
            Some(ObservedGeometry::Surface(surface)) => Some((
                LesionGeometry::from_closed_surface(&surface)
                    .map_err(lesion_err(CompressionInput::ObservedSurface))?,
                CompressionInput::ObservedSurface,
            )),
            None => None,
        };
        let overlap = match (&observed_geometry, &after) {
            (Some((obs, at)), Some(pred)) => {
                Some(overlap(obs, pred, &OverlapOptions::default()).map_err(lesion_err(*at))?)
            }
            _ => None,
        };
        let mut target_distance_mm = None;
        let target_fit = target.as_ref().map(|(target, nodes)| {
            let deformed: Vec<[f64; 3]> =
                super::compression::deformed_positions(&model.mesh.nodes, u)
                    .iter()
                    .map(|x| [x[0], x[1], x[2]])
                    .collect();
            let mut nodal = vec![f64::NAN; deformed.len()];
            for (&a, d) in nodes.iter().zip(distances_to(&deformed, nodes, target)) {
                nodal[a] = d;
            }
            target_distance_mm = Some(nodal);
            surface_distance(&deformed, nodes, target)
        });
        let reference = reference.as_ref().map(|r| {
            let x: Vec<[f64; 3]> = super::compression::deformed_positions(&model.mesh.nodes, u)
                .iter()
                .map(|x| [x[0], x[1], x[2]])
                .collect();
            compare_with_reference(&x, &r.nodes)
        });
        let total_elements = cost.tets;
        let report = CompressionReport {
            lesion_model,
            lesion,
            lesion_elements,
            total_elements,
            centroid_error,
            overlap,
            target_fit,
            plate_path: recorder.path.lock().map(|p| p.clone()).unwrap_or_default(),
            reference,
            budget_minutes,
            estimate: cost,
            solve: outcome.report.clone(),
        };
        Ok(CompressionOutcome {
            report,
            outcome,
            lesion_before: before,
            lesion_after: after,
            target_distance_mm,
        })
    }
}
