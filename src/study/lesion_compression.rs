//! The `compression` job (seed 002): the breast with its lesion (one of the four lesion models
//! of Table 1) compressed by plates or onto a target surface, and where the lesion went.

use super::budget::{estimate, CostEstimate};
use super::lesion::{
    centroid_error, lesion_report, overlap, CentroidError, LesionGeometry, LesionReport, Overlap,
    OverlapOptions,
};
use super::static_posture::{run_static_model, StaticOutcome, StudyError};
use super::target_surface::{
    closest_point_displacements, surface_distance, to_constraints, SurfaceFit, TargetSurface,
};
use crate::fe::embedding::{embed_points, Embedded, HostIndex, DEFAULT_TOL};
use crate::fe::load_curve::LoadCurve;
use crate::fe::mesh::Mesh;
use crate::fe::model::EmbeddedBody;
use crate::fe::solver::{Observer, Progress};
use crate::fe::{Formulation, Model};
use crate::io::surface::Surface;
use crate::jobs::compression_spec::{nested, CompressionSpec, LesionSpec};
use crate::jobs::SpecError;
use serde::Serialize;
use std::sync::Mutex;
use std::time::Instant;

/// The meshes and surfaces a compression job refers to, loaded by the caller (files for the
/// CLI, uploads or inline data for the service).
#[derive(Debug, Clone, Default)]
pub struct CompressionInputs {
    /// The independent lesion mesh of the `embedded` model.
    pub lesion_mesh: Option<Mesh>,
    /// The observed (segmented, compressed) lesion.
    pub observed_mesh: Option<Mesh>,
    /// The registered target surface.
    pub target: Option<Surface>,
    /// Another solver's compressed breast, node for node.
    pub reference_mesh: Option<Mesh>,
    /// The observed lesion as a closed surface (instead of `observed_mesh`).
    pub observed_surface: Option<Surface>,
}

/// The compressed breast against another answer on the same mesh (a peer solver's).
#[derive(Debug, Clone, Serialize)]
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
#[derive(Debug, Clone, Serialize)]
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
}

/// How the lesion is represented in the model.
enum Tracked {
    Region(usize),
    /// The point and where it sits in the breast mesh.
    Point([f64; 3], Embedded),
    Embedded(usize),
}

/// What the model build finds out that the report needs again.
struct Prepared {
    tracked: Tracked,
    /// The indexed target surface and the nodes loaded onto it.
    target: Option<(TargetSurface, Vec<usize>)>,
    /// The lesion's centroid before compression, its host tet's nodes and weights: where the
    /// lesion has gone in a partial state (the point that follows the breast).
    probe: ([f64; 3], [usize; 4], [f64; 4]),
}

/// What a compression stopped by its budget had reached: the last converged increment.
#[derive(Debug, Clone, Serialize)]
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

fn lesion_error(pointer: &str, e: impl std::fmt::Display) -> StudyError {
    StudyError::Spec(SpecError::new(pointer, e.to_string()))
}

/// Builds the model of a compression job and checks it against its budget, without solving.
pub fn compression_model(
    spec: &CompressionSpec,
    breast: Mesh,
    inputs: &CompressionInputs,
) -> Result<(Model, Vec<String>, CostEstimate), StudyError> {
    let (model, warnings, _, estimate) = build(spec, breast, inputs)?;
    Ok((model, warnings, estimate))
}

fn build(
    spec: &CompressionSpec,
    breast: Mesh,
    inputs: &CompressionInputs,
) -> Result<(Model, Vec<String>, Prepared, CostEstimate), StudyError> {
    spec.validate()?;
    let (mut model, warnings) = spec
        .breast
        .to_model(breast)
        .map_err(|e| nested("/breast", e))?;
    // lesion points outside the breast: a clear 422 before anything is solved (the lesion
    // models change regions and add bodies, never the breast's geometry)
    let index = HostIndex::from_mesh(&model.mesh).map_err(|e| lesion_error("/breast/mesh", e))?;
    let tracked = match &spec.lesion {
        LesionSpec::SpecificElements {
            center_mm,
            radius_mm,
            material,
        } => {
            let (mat, _) = material.to_material("/lesion/material")?;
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
                return Err(lesion_error(
                    "/lesion/radius_mm",
                    "no breast tet has its centroid inside the lesion sphere",
                ));
            }
            mesh.regions.push(name);
            model.materials.push(mat);
            Tracked::Region(region)
        }
        LesionSpec::SingleNode { center_mm } => {
            let at = embed_points(&index, &[*center_mm], DEFAULT_TOL)
                .map_err(|e| lesion_error("/lesion/center_mm", e))?;
            Tracked::Point(*center_mm, at[0])
        }
        LesionSpec::Conformal { region } => {
            let r = model
                .mesh
                .region_index(region)
                .ok_or_else(|| lesion_error("/lesion/region", "no such region in the mesh"))?;
            Tracked::Region(r)
        }
        LesionSpec::Embedded { material, .. } => {
            let mesh = inputs
                .lesion_mesh
                .as_ref()
                .ok_or_else(|| lesion_error("/lesion/mesh", "the lesion mesh is missing"))?;
            let (mat, _) = material.to_material("/lesion/material")?;
            if model.formulation == Formulation::Tet10 {
                return Err(lesion_error(
                    "/breast/element",
                    "an embedded lesion needs a linear breast element (mini or tet4)",
                ));
            }
            model.embedded.push(EmbeddedBody {
                name: "lesion".into(),
                nodes: mesh.nodes.clone(),
                tets: mesh.tets.clone(),
                material: mat,
            });
            Tracked::Embedded(0)
        }
    };
    if let Tracked::Embedded(b) = &tracked {
        embed_points(&index, &model.embedded[*b].nodes, DEFAULT_TOL)
            .map_err(|e| lesion_error("/lesion/mesh", e))?;
    }
    let centroid = match (&spec.lesion, &tracked) {
        (
            LesionSpec::SpecificElements { center_mm, .. } | LesionSpec::SingleNode { center_mm },
            _,
        ) => *center_mm,
        (_, Tracked::Region(r)) => LesionGeometry::from_region(&model.mesh, *r)
            .map_err(|e| lesion_error("/lesion/region", e))?
            .centroid(),
        (_, Tracked::Embedded(b)) => {
            let body = &model.embedded[*b];
            LesionGeometry::new(body.nodes.clone(), body.tets.clone())
                .map_err(|e| lesion_error("/lesion/mesh", e))?
                .centroid()
        }
        (_, Tracked::Point(p, _)) => *p,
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
    if let Some(t) = &spec.target_surface {
        let surface = inputs.target.as_ref().ok_or_else(|| {
            lesion_error("/target_surface/surface", "the target surface is missing")
        })?;
        let target =
            TargetSurface::new(surface).map_err(|e| lesion_error("/target_surface/surface", e))?;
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
                .map_err(|e| lesion_error("/target_surface/nodes", e))?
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
    let equations = {
        let dofs = crate::fe::dofs::DofMap::new(&model);
        dofs.n_eq
    };
    let tets = model.mesh.n_tets() + model.embedded.iter().map(|b| b.tets.len()).sum::<usize>();
    let cost = estimate(
        equations,
        tets,
        super::budget::load_steps(spec.breast.steps, spec.breast.solver.max_increment),
        model.formulation != crate::fe::Formulation::Tet4,
    );
    if cost.minutes > spec.budget_minutes {
        return Err(StudyError::Spec(SpecError::new(
            "/budget_minutes",
            format!(
                "the solve is estimated at {:.1} min ({} equations, {} tets, {} steps), over \
                 the budget of {} min: coarsen the mesh, use fewer steps or raise the budget",
                cost.minutes, equations, tets, spec.breast.steps, spec.budget_minutes
            ),
        )));
    }
    let prepared = Prepared {
        tracked,
        target: target_loading,
        probe,
    };
    Ok((model, warnings, prepared, cost))
}

/// Stops the solve at the budget and keeps the last converged increment.
struct Budgeted<'a> {
    inner: &'a dyn Observer,
    start: Instant,
    budget_s: f64,
    last: Mutex<(f64, usize)>,
    /// Displacements (`3 n` nodal) of the last converged increment.
    last_state: Mutex<Vec<f64>>,
    n_nodes: usize,
}

impl Budgeted<'_> {
    fn over(&self) -> bool {
        self.start.elapsed().as_secs_f64() > self.budget_s
    }
}

impl Observer for Budgeted<'_> {
    fn progress(&self, p: &Progress) {
        self.inner.progress(p)
    }
    fn increment_converged(&self, t: f64, state: &[f64]) {
        if let Ok(mut l) = self.last.lock() {
            l.0 = t;
            l.1 += 1;
        }
        if let Ok(mut s) = self.last_state.lock() {
            s.clear();
            s.extend_from_slice(&state[..(3 * self.n_nodes).min(state.len())]);
        }
        self.inner.increment_converged(t, state)
    }
    fn cancelled(&self) -> bool {
        self.inner.cancelled() || self.over()
    }
}

/// Runs a compression job: builds the model (checking the budget), solves it, and measures
/// the lesion.
pub fn run_compression(
    spec: &CompressionSpec,
    breast: Mesh,
    inputs: &CompressionInputs,
    observer: &dyn Observer,
) -> Result<CompressionOutcome, StudyError> {
    run_compression_within(spec, breast, inputs, observer, spec.budget_minutes * 60.0)
}

/// [`run_compression`] stopped after `budget_s` seconds of wall time instead of the spec's
/// budget (which still decides whether the job is accepted at all).
pub fn run_compression_within(
    spec: &CompressionSpec,
    breast: Mesh,
    inputs: &CompressionInputs,
    observer: &dyn Observer,
    budget_s: f64,
) -> Result<CompressionOutcome, StudyError> {
    let start = Instant::now();
    let (model, warnings, prepared, cost) = build(spec, breast, inputs)?;
    if let Some(r) = &inputs.reference_mesh {
        if r.n_nodes() != model.mesh.n_nodes() {
            return Err(lesion_error(
                "/reference/mesh",
                format!(
                    "the reference has {} nodes, the breast mesh {}: not the same mesh",
                    r.n_nodes(),
                    model.mesh.n_nodes()
                ),
            ));
        }
    }
    let span = tracing::info_span!("compression", lesion = spec.lesion.model_name());
    let _guard = span.enter();
    let budgeted = Budgeted {
        inner: observer,
        start,
        budget_s,
        last: Mutex::new((0.0, 0)),
        last_state: Mutex::new(Vec::new()),
        n_nodes: model.mesh.n_nodes(),
    };
    let probe = prepared.probe;
    let outcome = match run_static_model(&spec.breast, model, warnings, start, &budgeted) {
        Err(StudyError::Solve(crate::fe::solver::SolveError::Cancelled))
            if budgeted.over() && !observer.cancelled() =>
        {
            let (t, increments) = budgeted.last.lock().map(|l| *l).unwrap_or((0.0, 0));
            let state = budgeted
                .last_state
                .lock()
                .map(|s| s.clone())
                .unwrap_or_default();
            let n = budgeted.n_nodes;
            let displacement: Vec<[f64; 3]> = (0..n)
                .map(|a| std::array::from_fn(|k| state.get(3 * a + k).copied().unwrap_or(0.0)))
                .collect();
            let (c, nodes, w) = probe;
            let lesion_centroid_mm = std::array::from_fn(|k| {
                c[k] + (0..4)
                    .map(|a| w[a] * displacement[nodes[a]][k])
                    .sum::<f64>()
            });
            return Err(StudyError::OverBudget {
                budget_minutes: spec.budget_minutes,
                t_reached: t,
                increments,
                partial: Some(Box::new(PartialCompression {
                    t,
                    increments,
                    lesion_centroid_mm,
                    displacement,
                })),
            });
        }
        other => other?,
    };
    let model = &outcome.model;
    let u = &outcome.solution.displacement;
    let (lesion, before, after, lesion_elements) = match prepared.tracked {
        Tracked::Region(r) => {
            let before = LesionGeometry::from_region(&model.mesh, r)
                .map_err(|e| lesion_error("/lesion", e))?;
            let after = before
                .deformed_by_mesh_field(u)
                .map_err(|e| lesion_error("/lesion", e))?;
            let n = before.tets.len();
            (lesion_report(&before, &after), Some(before), Some(after), n)
        }
        Tracked::Embedded(b) => {
            let body = &model.embedded[b];
            let before = LesionGeometry::new(body.nodes.clone(), body.tets.clone())
                .map_err(|e| lesion_error("/lesion/mesh", e))?;
            let after = before
                .deformed(&outcome.solution.embedded_displacement[b])
                .map_err(|e| lesion_error("/lesion/mesh", e))?;
            let n = before.tets.len();
            (lesion_report(&before, &after), Some(before), Some(after), n)
        }
        Tracked::Point(p, at) => {
            let d = at.interpolate(&model.mesh.tets, u);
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
    let observed = spec.observed.as_ref();
    let centroid_error = observed
        .and_then(|o| o.centroid_mm)
        .map(|c| centroid_error(lesion.centroid_after_mm, c));
    let observed_geometry = match (&inputs.observed_mesh, &inputs.observed_surface) {
        (Some(obs), _) => Some((
            LesionGeometry::new(obs.nodes.clone(), obs.tets.clone())
                .map_err(|e| lesion_error("/observed/mesh", e))?,
            "/observed/mesh",
        )),
        (None, Some(surface)) => Some((
            LesionGeometry::from_closed_surface(surface)
                .map_err(|e| lesion_error("/observed/surface", e))?,
            "/observed/surface",
        )),
        (None, None) => None,
    };
    let overlap = match (&observed_geometry, &after) {
        (Some((obs, pointer)), Some(pred)) => Some(
            overlap(obs, pred, &OverlapOptions::default()).map_err(|e| lesion_error(pointer, e))?,
        ),
        _ => None,
    };
    let target_fit = prepared.target.as_ref().map(|(target, nodes)| {
        let deformed: Vec<[f64; 3]> = super::compression::deformed_positions(&model.mesh.nodes, u)
            .iter()
            .map(|x| [x[0], x[1], x[2]])
            .collect();
        surface_distance(&deformed, nodes, target)
    });
    let reference = inputs.reference_mesh.as_ref().map(|r| {
        let x: Vec<[f64; 3]> = super::compression::deformed_positions(&model.mesh.nodes, u)
            .iter()
            .map(|x| [x[0], x[1], x[2]])
            .collect();
        compare_with_reference(&x, &r.nodes)
    });
    let total_elements = cost.tets;
    let report = CompressionReport {
        lesion_model: spec.lesion.model_name(),
        lesion,
        lesion_elements,
        total_elements,
        centroid_error,
        overlap,
        target_fit,
        reference,
        budget_minutes: spec.budget_minutes,
        estimate: cost,
        solve: outcome.report.clone(),
    };
    Ok(CompressionOutcome {
        report,
        outcome,
        lesion_before: before,
        lesion_after: after,
    })
}
