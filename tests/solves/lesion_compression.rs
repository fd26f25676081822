//! The `compression` job on the lesion phantom (seed 002): the four lesion models of Table 1
//! under 61 mm of plate travel, the closest-point loading onto a target surface, the budget.

use mammasim::fe::mesh::boundary_faces;
use mammasim::fe::mesh::generate::{lesion_host_phantom, lesion_mesh, BreastOnSlab, LesionPhantom};
use mammasim::fe::mesh::Mesh;
use mammasim::fe::solver::Silent;
use mammasim::io::surface::Surface;
use mammasim::jobs::builtin::Builtins;
use mammasim::jobs::compression_spec::CompressionSpec;
use mammasim::jobs::static_spec::ElementChoice;
use mammasim::jobs::{JobSpec, Resolver, SpecError};
use mammasim::study::lesion::LesionGeometry;
use mammasim::study::lesion_compression::{
    CompressionError, CompressionOutcome, CompressionProblem, CompressionReport,
};
use mammasim::study::target_surface::TargetSurface;
use serde_json::{json, Value};
use std::sync::OnceLock;

/// The built-in subjects, generated once for all tests of this file.
fn builtins() -> &'static Builtins {
    static B: OnceLock<Builtins> = OnceLock::new();
    B.get_or_init(Builtins::new)
}

/// The prepared problem of `spec`, its meshes built-in or given as uploads by id.
fn problem(
    spec: &CompressionSpec,
    uploads: &[(&str, &Mesh)],
) -> Result<CompressionProblem, SpecError> {
    let mut r = Resolver::uploads(builtins());
    for (id, m) in uploads {
        r.with_mesh(id, (*m).clone());
    }
    spec.problem(&r)
}

/// Solves `spec` to the end: no wall-clock stop in a test (the budget has its own tests).
fn run(spec: &CompressionSpec, uploads: &[(&str, &Mesh)]) -> CompressionOutcome {
    problem(spec, uploads)
        .expect("a valid compression")
        .run(&Silent, Some(f64::INFINITY))
        .expect("compression converges")
}

fn material(c10: f64) -> Value {
    json!({"model": "neo_hookean", "c10_kpa": c10, "nu": 0.495})
}

/// The plates of seed 002: 46 mm of compression and 15 mm of immobilization travel.
fn spec(lesion: Value, with_lesion_region: bool) -> CompressionSpec {
    spec_scaled(lesion, with_lesion_region, 1.0)
}

/// [`spec`] with the plate travel scaled by `scale`.
fn spec_scaled(lesion: Value, with_lesion_region: bool, scale: f64) -> CompressionSpec {
    let mut materials = json!({"breast": material(1.1), "chestwall": material(5.0)});
    if with_lesion_region {
        materials["lesion"] = material(4.2);
    }
    // the conformal model's lesion is a region of its own mesh; the others sit in the host
    let mesh = if with_lesion_region {
        "lesion_phantom"
    } else {
        "lesion_phantom_host"
    };
    serde_json::from_value(json!({
        "breast": {
            "mesh": mesh, "materials": materials, "fixed": ["posterior"],
            "plates": [
                {"name": "compression", "nodes": "breast_surface_nodes", "point_mm": [60, 0, 0],
                 "normal": [-1, 0, 0], "travel_mm": [-46.0 * scale, 0, 0]},
                {"name": "immobilization", "nodes": "breast_surface_nodes",
                 "point_mm": [-60, 0, 0], "normal": [1, 0, 0], "travel_mm": [15.0 * scale, 0, 0]}],
            // ten first increments: the hyperelastic, frictionless end state is the same as
            // with twenty (measured: every Table-1 centroid equal to 0.01 mm), in 0.6 of the time
            "steps": 10, "solver": {"residual_tol": 1e-6}},
        "lesion": lesion,
    }))
    .expect("a valid compression spec")
}

/// `spec` on MINI: Table 1 compares the lesion models on one element, and the embedded one
/// needs a linear host (the others would get the compression default, tet10).
fn mini(mut spec: CompressionSpec) -> CompressionSpec {
    spec.breast.element = ElementChoice::Mini;
    spec
}

fn solve(spec: &CompressionSpec) -> CompressionReport {
    let r = run(spec, &[]).report;
    assert!(
        r.solve.min_jacobian > 0.0,
        "{}: no inverted element (smallest J {})",
        r.lesion_model,
        r.solve.min_jacobian
    );
    let travel: f64 = r.solve.plates.iter().map(|p| p.travel_mm[0].abs()).sum();
    assert!((travel - 61.0).abs() < 1e-9, "61 mm of plate travel");
    r
}

#[test]
fn table_1_the_four_lesion_models_under_61_mm_of_compression() {
    crate::one_solver_thread();
    let p = LesionPhantom::default();
    let centre = json!(p.center);
    // the embedded model is `examples/compression_embedded.json` (the same plates, host,
    // materials and steps as the others here)
    let example = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/compression_embedded.json"
    ))
    .unwrap();
    let JobSpec::Compression(embedded_spec) = serde_json::from_str(&example).unwrap() else {
        panic!("the example is a compression");
    };
    assert_eq!(
        embedded_spec,
        spec(
            json!({"model": "embedded", "mesh": "lesion_phantom_lesion", "material": material(4.2)}),
            false
        )
    );
    // the conformal mesh (24 458 equations) would take the lagged tangent; under the plates'
    // changing contact its GMRES mostly fails and refactorizes, so the full tangent reaches
    // the same equilibrium sooner (measured: 340 s against 477 s, the same centroid)
    let mut conformal_spec = mini(spec(
        json!({"model": "conformal", "region": "lesion"}),
        true,
    ));
    conformal_spec.breast.solver.tangent = mammasim::fe::solver::TangentUpdate::Full;
    let conformal = solve(&conformal_spec);
    let embedded = solve(&embedded_spec);
    // the sphere of the lesion's volume (10 mm cube: r = 6.2 mm)
    let elements = solve(&mini(spec(
        json!({"model": "specific_elements", "center_mm": centre, "radius_mm": 6.2,
               "material": material(4.2)}),
        false,
    )));
    let node = solve(&mini(spec(
        json!({"model": "single_node", "center_mm": centre}),
        false,
    )));
    println!("model              | tets   | lesion tets | centroid after (mm)        | travel (mm) | wall (s)");
    for r in [&elements, &node, &conformal, &embedded] {
        let c = r.lesion.centroid_after_mm;
        println!(
            "{:<18} | {:>6} | {:>11} | [{:7.2}, {:7.2}, {:7.2}] | {:11.2} | {:8.1}",
            r.lesion_model,
            r.total_elements,
            r.lesion_elements,
            c[0],
            c[1],
            c[2],
            r.lesion.displacement_magnitude_mm,
            r.solve.wall_s
        );
    }
    let gap = |a: &CompressionReport, b: &CompressionReport| {
        let (x, y) = (a.lesion.centroid_after_mm, b.lesion.centroid_after_mm);
        ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt()
    };
    let d = gap(&embedded, &conformal);
    println!("embedded vs conformal: {d:.3} mm");
    assert!(
        conformal.lesion.displacement_magnitude_mm > 5.0,
        "the lesion moves under the plates"
    );
    assert!(d < 0.5, "embedded and conformal centroids agree ({d} mm)");
    assert!(
        (embedded.total_elements as f64) < 0.6 * conformal.total_elements as f64,
        "the embedded model needs markedly fewer elements ({} vs {})",
        embedded.total_elements,
        conformal.total_elements
    );
    // the lesion is about the same body in both models
    let (v3, v4) = (
        conformal.lesion.volume_before_mm3,
        embedded.lesion.volume_before_mm3,
    );
    assert!((v3 - v4).abs() < 0.01 * v3, "{v3} vs {v4}");
}

#[test]
fn closest_point_loading_reproduces_the_target_surface() {
    crate::one_solver_thread();
    // the target: a compressed breast surface from another mesh (the lesion phantom's host,
    // 11 mm cells), solved with plates closing by 30.5 mm; the loaded mesh is the same body
    // at 16 mm
    let p = LesionPhantom::default();
    // both solves on MINI: what is compared is the loading, on two meshes (tet10's
    // convergence under compression is `element_convergence`'s)
    let target_run = run(
        &mini(spec_scaled(
            json!({"model": "single_node", "center_mm": p.center}),
            false,
            0.5,
        )),
        &[],
    );
    let o = &target_run.outcome;
    let target = Surface::deformed_boundary(&o.model.mesh, &o.solution.displacement);
    // the plates' force against travel, increment by increment: it ends at the plate
    // report's force and full travel, and the compressing plate's force grows as it closes
    let path = &target_run.report.plate_path;
    let plates = &target_run.report.solve.plates;
    assert_eq!(path.len() % plates.len(), 0);
    assert_eq!(
        path.len() / plates.len(),
        target_run.report.solve.increments
    );
    for (k, p) in plates.iter().enumerate() {
        let last = &path[path.len() - plates.len() + k];
        assert_eq!((last.name.as_str(), last.t), (p.name.as_str(), 1.0));
        let f = p.force_mn.iter().map(|x| x * x).sum::<f64>().sqrt() / 1000.0;
        assert!(
            (last.force_n - f).abs() <= 1e-12 * f.max(1.0),
            "{} vs {f}",
            last.force_n
        );
        let travel = p.travel_mm.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((last.travel_mm - travel).abs() < 1e-9);
        let own: Vec<_> = path.iter().filter(|s| s.name == p.name).collect();
        for w in own.windows(2) {
            assert!(w[1].travel_mm > w[0].travel_mm);
        }
    }
    let pushing: Vec<f64> = path
        .iter()
        .filter(|s| s.name == plates[0].name)
        .map(|s| s.force_n)
        .collect();
    assert!(
        pushing.windows(2).all(|w| w[1] >= w[0] * 0.999),
        "the compressing plate's force falls as it closes: {pushing:?}"
    );

    // the breast in front of the chest follows the target; the skin layer over the slab and
    // the slab's sides are left free, as the plates left them
    let coarse = LesionPhantom {
        breast: BreastOnSlab::default(),
        ..p
    };
    let mesh = lesion_host_phantom(&coarse);
    let mut s: Value = json!({
        "breast": {
            "mesh": {"id": "coarse"},
            "materials": {"breast": material(1.1), "chestwall": material(5.0)},
            "fixed": ["posterior"], "steps": 10},
        "lesion": {"model": "single_node", "center_mm": p.center},
        "target_surface": {"surface": {"vertices": target.vertices, "triangles": target.triangles},
                           "nodes": "breast_surface_nodes"},
    });
    s["breast"]["solver"] = json!({"residual_tol": 1e-6});
    s["breast"]["element"] = json!("mini");
    let spec: CompressionSpec = serde_json::from_value(s).unwrap();
    let run = run(&spec, &[("coarse", &mesh)]);
    let r = &run.report;
    let fit = r.target_fit.expect("a target fit");
    // the nodal distance the 3D view colours by is the fit's, node by node
    let nodal = run.target_distance_mm.as_ref().expect("nodal distances");
    let measured: Vec<f64> = nodal.iter().copied().filter(|d| d.is_finite()).collect();
    assert_eq!(measured.len(), fit.n);
    let rms = (measured.iter().map(|d| d * d).sum::<f64>() / fit.n as f64).sqrt();
    assert!((rms - fit.rms_mm).abs() < 1e-12, "{rms} vs {}", fit.rms_mm);
    // between the nodes: the deformed surface triangles of the loaded nodes, sampled at their
    // centroids, against the target (the nodes themselves sit on it by construction)
    let m = &run.outcome.model.mesh;
    let u = &run.outcome.solution.displacement;
    let front = &m.node_sets["breast_surface_nodes"];
    let index = TargetSurface::new(&target).unwrap();
    let (mut sum, mut count, mut worst) = (0.0, 0usize, 0.0f64);
    for f in boundary_faces(m) {
        if f.nodes.iter().all(|n| front.contains(n)) {
            let c: [f64; 3] = std::array::from_fn(|k| {
                f.nodes
                    .iter()
                    .map(|&n| m.nodes[n][k] + u[n][k])
                    .sum::<f64>()
                    / 3.0
            });
            let d = index.closest_point(c).distance_mm;
            sum += d * d;
            count += 1;
            worst = worst.max(d);
        }
    }
    let facet_rms = (sum / count as f64).sqrt();
    println!(
        "closest-point loading: {} surface nodes, RMS {:.4} mm (max {:.4}); {count} facet \
         centroids RMS {facet_rms:.3} mm (max {worst:.3}); smallest J {:.3}",
        fit.n, fit.rms_mm, fit.max_mm, r.solve.min_jacobian
    );
    assert!(fit.n > 40 && count > 40);
    assert!(fit.rms_mm < 0.5, "RMS {} mm", fit.rms_mm);
    // the facets of the 16 mm mesh are chords of the 11 mm mesh's curved surface: their
    // centroids sit inside it by about the sagitta l^2 / (8 R), 1-3 mm for l = 16 mm where the
    // plates bent the skin to R = 10-30 mm (measured RMS 1.6 mm); a node that missed its
    // target would show at the nodes (checked above) and move the lesion (below)
    assert!(facet_rms < 0.5 * 16.0, "facet RMS {facet_rms} mm");
    assert!(r.solve.min_jacobian > 0.0);
    // the lesion moved the way the plates moved it (within the meshes' difference)
    let a = target_run.report.lesion.centroid_after_mm;
    let b = r.lesion.centroid_after_mm;
    let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    println!("lesion point: plates {a:?}, target surface {b:?}, {d:.2} mm apart");
    assert!(d < 1.0, "{d} mm");
}

#[test]
fn a_spec_over_its_budget_is_refused_before_any_solve() {
    crate::one_solver_thread();
    let mut s = spec(json!({"model": "conformal", "region": "lesion"}), true);
    s.budget_minutes = 0.01;
    match problem(&s, &[]) {
        Err(e) => {
            assert_eq!(e.pointer, "/budget_minutes");
            assert!(e.message.contains("estimated"), "{}", e.message);
            println!("{}", e.message);
        }
        Ok(p) => panic!("expected a budget refusal, got {:?}", p.estimate()),
    }
    s.budget_minutes = 30.0;
    let prepared = problem(&s, &[]).expect("within 30 minutes");
    let estimate = prepared.estimate();
    assert!(estimate.minutes > 0.01 && estimate.minutes < 30.0);
}

/// Past its budget a running job stops with the state it reached: here a budget of no time
/// at all stops it before its first increment, so the partial state is the undeformed breast
/// and the lesion centroid is where the lesion mesh has it.
#[test]
fn a_job_past_its_budget_stops_with_its_partial_state() {
    crate::one_solver_thread();
    let p = LesionPhantom::default();
    let lesion = lesion_mesh(&p, 6);
    let s = spec(
        json!({"model": "embedded", "mesh": "lesion_phantom_lesion",
                        "material": material(4.2)}),
        false,
    );
    let n = lesion_host_phantom(&p).n_nodes();
    match problem(&s, &[]).unwrap().run(&Silent, Some(0.0)) {
        Err(CompressionError::OverBudget { partial, .. }) => {
            assert_eq!((partial.t, partial.increments), (0.0, 0));
            assert_eq!(partial.displacement.len(), n);
            assert!(partial.displacement.iter().flatten().all(|&u| u == 0.0));
            let before = LesionGeometry::new(lesion.nodes.clone(), lesion.tets.clone())
                .unwrap()
                .centroid();
            for (c, b) in partial.lesion_centroid_mm.iter().zip(before) {
                assert!((c - b).abs() < 1e-9, "{c} vs {b}");
            }
        }
        other => panic!("expected a budget stop, got {:?}", other.map(|o| o.report)),
    }
}

#[test]
fn a_lesion_outside_the_breast_is_refused_with_its_field() {
    crate::one_solver_thread();
    let p = LesionPhantom::default();
    let s = spec(
        json!({"model": "single_node", "center_mm": [0, 0, 200]}),
        false,
    );
    match problem(&s, &[]) {
        Err(e) => {
            assert_eq!(e.pointer, "/lesion/center_mm");
            println!("{}", e.message);
        }
        Ok(_) => panic!("expected a refusal"),
    }
    let mut lesion = lesion_mesh(&p, 2);
    lesion.nodes.iter_mut().for_each(|x| x[2] += 100.0);
    let s = spec(
        json!({"model": "embedded", "mesh": {"id": "outside"}, "material": material(4.2)}),
        false,
    );
    match problem(&s, &[("outside", &lesion)]) {
        Err(e) => assert_eq!(e.pointer, "/lesion/mesh"),
        Ok(_) => panic!("expected a refusal"),
    }
}

/// An observed lesion given as a closed surface goes through the whole job: observing the
/// predicted compressed lesion itself scores Dice 1 and full surface overlap (to the
/// sampling error), while the diagnostic (uncompressed) lesion, which the plates moved away
/// from, scores far less.
#[test]
fn an_observed_lesion_surface_is_scored_through_the_whole_job() {
    crate::one_solver_thread();
    let mut spec = spec_scaled(
        json!({"model": "embedded", "mesh": "lesion_phantom_lesion", "material": material(4.2)}),
        false,
        0.5,
    );
    let first = run(&spec, &[]);
    assert!(first.report.overlap.is_none());
    let predicted = first.lesion_after.clone().unwrap();
    let before = first.lesion_before.clone().unwrap();
    let observed = predicted.to_surface();
    spec.observed = serde_json::from_value(json!({"surface": {
        "vertices": observed.vertices, "triangles": observed.triangles}}))
    .unwrap();
    let second = run(&spec, &[]);
    let o = second
        .report
        .overlap
        .as_ref()
        .expect("an overlap against the surface");
    assert!(o.dice > 0.98, "Dice {}", o.dice);
    assert!(
        o.overlap_area_pct > 98.0,
        "overlap {} %",
        o.overlap_area_pct
    );
    let moved = first.report.lesion.displacement_magnitude_mm;
    assert!(
        moved > 3.0,
        "the lesion moves under the plates ({moved} mm)"
    );
    // the same scoring against where the lesion was before the compression
    let stale = mammasim::study::lesion::overlap(
        &LesionGeometry::from_closed_surface(&before.to_surface()).unwrap(),
        &predicted,
        &Default::default(),
    )
    .unwrap();
    assert!(stale.dice < 0.9 * o.dice, "{} vs {}", stale.dice, o.dice);
}

/// The compression default (tet10) cannot hold an embedded lesion, whose nodes are tied to a
/// linear host: the job keeps MINI and says why.
#[test]
fn an_embedded_lesion_keeps_a_linear_host_and_says_so() {
    crate::one_solver_thread();
    let p = LesionPhantom::default();
    let s = spec(
        json!({"model": "embedded", "mesh": {"id": "lesion"}, "material": material(4.2)}),
        false,
    );
    let prepared = problem(&s, &[("lesion", &lesion_mesh(&p, 6))]).expect("a valid spec");
    assert_eq!(
        prepared.model().formulation,
        mammasim::fe::Formulation::Mini
    );
    assert!(
        prepared
            .warnings()
            .iter()
            .any(|w| w.contains("the embedded lesion needs a linear host")),
        "{:?}",
        prepared.warnings()
    );
}
