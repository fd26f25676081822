//! Seed 003's pockets on the torso phantom: cut under each breast and inflated by volume
//! control (crates/fe/src/cavity.rs, crates/study/src/implant.rs).

use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim::fe::mesh::boundary_faces;
use mammasim::fe::mesh::generate::TorsoPhantom;
use mammasim::fe::mesh::refine::refine_uniform;
use mammasim::fe::mesh::Mesh;
use mammasim::fe::surface::Surface;
use mammasim::fe::{Constraint, Formulation, Model, StaticOptions};
use mammasim::study::implant::{
    compare_post_op, open_pockets, phantom_pockets, pocket_cavities, run_implant, PocketPlan,
    PocketResult, PostOp,
};
use mammasim::study::PostureSettings;
use mammasim::study::StaticOutcome;

fn neo_hookean(c10: f64, nu: f64) -> Material {
    Material::new(
        Law::NeoHookean(NeoHookean { c10 }),
        bulk_modulus_from_nu(2.0 * c10, nu),
        1000.0,
    )
}

/// Two pockets under the coarse phantom's breasts, supine, each inflated to 150 mL: the
/// volume is reached, the pressure rises with it, and the symmetric body gives both the same.
#[test]
fn pockets_under_both_breasts_reach_their_volume_with_a_rising_pressure() {
    let start = std::time::Instant::now();
    let mesh = TorsoPhantom::default().coarse_mesh(6).unwrap();
    let (plans, pockets, outcome, results) = inflate(mesh, 150.0, [0.0, 0.0, -9.81]);
    for p in &pockets {
        assert!(
            p.split.len() >= 4 && !p.rim.is_empty(),
            "{} nodes split",
            p.split.len()
        );
    }
    for r in &results {
        println!(
            "{}: {:.4} kPa at {:.2} mL (target {:.1}), {} increments, {} nodes split",
            r.name,
            r.pressure_kpa,
            r.volume_ml,
            r.target_ml,
            r.curve.len(),
            r.split_nodes
        );
        for s in &r.curve {
            println!(
                "  t {:.3}: {:.2} mL, {:.4} kPa",
                s.t, s.volume_ml, s.pressure_kpa
            );
        }
        assert!(
            r.volume_error.abs() < 0.005,
            "{}: volume off by {}",
            r.name,
            r.volume_error
        );
        assert!(r.pressure_kpa > 0.0, "{}: {} kPa", r.name, r.pressure_kpa);
        for w in r.curve.windows(2) {
            assert!(w[1].volume_ml > w[0].volume_ml && w[1].pressure_kpa > w[0].pressure_kpa);
        }
    }
    let (l, r) = (results[0].pressure_kpa, results[1].pressure_kpa);
    assert!(
        (l - r).abs() < 0.01 * l,
        "the mirror-image pockets: {l} vs {r} kPa"
    );
    // the implant lifts the nipple off the chest, along the normal under the breast
    let nipple = &outcome.report.landmarks["nipple_left"];
    let n = plans[0].footprint.normal;
    let lift: f64 = (0..3)
        .map(|k| nipple.displacement_mm[k] * n[k])
        .sum::<f64>()
        / n.iter().map(|x| x * x).sum::<f64>().sqrt();
    println!(
        "nipple_left moves {:?} mm ({lift:.1} mm off the chest) in {:.1} s",
        nipple.displacement_mm,
        start.elapsed().as_secs_f64()
    );
    assert!(lift > 5.0, "{lift}");
}

/// The pockets' job on `mesh` (cut there): its plans, pockets and outcome.
fn inflate(
    mut mesh: Mesh,
    volume_ml: f64,
    gravity: [f64; 3],
) -> (
    Vec<PocketPlan>,
    Vec<mammasim::fe::mesh::pocket::Pocket>,
    StaticOutcome,
    Vec<PocketResult>,
) {
    let g = TorsoPhantom::default().geometry().unwrap();
    let plans = phantom_pockets(&g, volume_ml);
    let pockets = open_pockets(&mut mesh, &plans).unwrap();
    let materials = mesh
        .regions
        .iter()
        .map(|r| match r.as_str() {
            "breast" => neo_hookean(0.54, 0.495),
            _ => neo_hookean(5.0, 0.495),
        })
        .collect();
    let cavities = pocket_cavities(&mesh, &plans, &pockets);
    let mut model = Model::new(mesh.clone(), materials, Formulation::Mini);
    model.gravity_m_s2 = gravity;
    model.constraints.push(Constraint::fixed(
        "posterior",
        mesh.node_sets["posterior"].clone(),
    ));
    model.cavities = cavities;
    let settings = PostureSettings {
        solver: StaticOptions {
            steps: 10,
            ..Default::default()
        },
        landmarks: vec!["nipple_left".into(), "nipple_right".into()],
    };
    let (results, outcome) = run_implant(
        model,
        &pockets,
        &settings,
        Vec::new(),
        std::time::Instant::now(),
        &mammasim::fe::solver::Silent,
    )
    .expect("the pockets inflate");
    (plans, pockets, outcome, results)
}

/// The deformed skin of an outcome: its boundary without the pockets' walls.
fn skin_of(outcome: &StaticOutcome, pockets: &[mammasim::fe::mesh::pocket::Pocket]) -> Surface {
    let mesh = &outcome.model.mesh;
    let u = &outcome.solution.displacement;
    let key = |f: [usize; 3]| {
        let mut k = f;
        k.sort_unstable();
        k
    };
    let wall: std::collections::HashSet<[usize; 3]> = pockets
        .iter()
        .flat_map(|p| p.wall.iter().map(|&f| key(f)))
        .collect();
    let faces: Vec<[usize; 3]> = boundary_faces(mesh)
        .into_iter()
        .map(|f| f.nodes)
        .filter(|f| !wall.contains(&key(*f)))
        .collect();
    Surface {
        vertices: mesh
            .nodes
            .iter()
            .zip(u)
            .map(|(p, d)| [p[0] + d[0], p[1] + d[1], p[2] + d[2]])
            .collect(),
        triangles: faces,
    }
}

/// Seed 003's comparison as a twin: the "patient after surgery" is the same job on the
/// uniformly refined mesh (8 tets per tet), moved rigidly as a scan would be; the coarse
/// prediction lands within 1 mm RMS of it, and the alignment recovers the motion.
#[test]
fn the_coarse_prediction_lies_within_a_millimetre_of_the_refined_one() {
    let coarse_mesh = TorsoPhantom::default().coarse_mesh(6).unwrap();
    let fine_mesh = refine_uniform(&coarse_mesh);
    let supine = [0.0, 0.0, -9.81];
    let t0 = std::time::Instant::now();
    let (plans, pockets, coarse, _) = inflate(coarse_mesh, 150.0, supine);
    let t1 = t0.elapsed().as_secs_f64();
    let (_, fine_pockets, fine, _) = inflate(fine_mesh, 150.0, supine);
    let t2 = t0.elapsed().as_secs_f64() - t1;
    // the scan: the refined run's skin, moved as a scanner's frame would be
    let motion = |x: [f64; 3]| {
        let (c, s) = (0.05f64.cos(), 0.05f64.sin());
        [
            c * x[0] + s * x[2] + 3.0,
            x[1] - 4.0,
            -s * x[0] + c * x[2] + 2.5,
        ]
    };
    let mut scan = skin_of(&fine, &fine_pockets);
    scan.vertices.iter_mut().for_each(|v| *v = motion(*v));
    let landmarks: Vec<(String, [f64; 3])> = fine
        .report
        .landmarks
        .iter()
        .map(|(n, l)| (n.clone(), motion(l.final_mm)))
        .collect();
    let report = compare_post_op(
        &coarse,
        &plans,
        &pockets,
        &PostOp {
            surface: &scan,
            landmarks: &landmarks,
            align_nodes: None,
        },
    )
    .unwrap();
    let a = &report.comparison.alignment;
    println!(
        "coarse {t1:.1} s, refined {t2:.1} s; alignment {:.3} deg, {:.2} mm, chest RMS {:.3} mm",
        a.angle_deg, a.shift_mm, a.rms_mm
    );
    for g in &report.comparison.groups {
        println!("{g:?}");
    }
    for l in &report.landmarks {
        println!("{}: {:.2} mm", l.name, l.distance_mm);
    }
    assert!(
        (a.angle_deg - 0.05f64.to_degrees()).abs() < 0.05,
        "{}",
        a.angle_deg
    );
    let both = report.comparison.groups.last().unwrap();
    assert_eq!(both.name, "both");
    assert!(both.rms_mm < 1.0, "surface RMS {} mm", both.rms_mm);
    assert_eq!(report.landmarks.len(), 2);
    assert!(report.landmark_rms_mm < 3.0, "{}", report.landmark_rms_mm);
}

/// Standing, which seed 003 could not do: the pockets fill the same, the breast hangs.
#[test]
fn standing_pockets_reach_their_volume_too() {
    let mesh = TorsoPhantom::default().coarse_mesh(6).unwrap();
    let (_, _, outcome, _) = inflate(mesh, 150.0, [0.0, -9.81, 0.0]);
    for c in &outcome.solution.cavities {
        assert!(
            (c.volume_mm3 - c.target_mm3).abs() < 0.005 * c.target_mm3,
            "{c:?}"
        );
        assert!(c.pressure_kpa > 0.0);
    }
    let nipple = &outcome.report.landmarks["nipple_left"];
    assert!(
        nipple.displacement_mm[1] < 0.0,
        "standing, the nipple drops: {:?}",
        nipple.displacement_mm
    );
}

/// A run past its clinical budget stops with the state it reached and says where it was.
#[test]
fn an_implant_past_its_budget_stops_with_its_partial_state() {
    let text = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/implant.json"
    ))
    .unwrap();
    let job = mammasim::jobs::JobSpec::from_json(&text).unwrap();
    let builtins = mammasim::jobs::builtin::Builtins::new();
    let plan = job
        .compile(&mammasim::jobs::Resolver::uploads(&builtins))
        .unwrap();
    assert!(plan
        .facts()
        .estimate_minutes
        .is_some_and(|m| m > 0.0 && m < 30.0));
    match plan.run_within(&mammasim::fe::solver::Silent, 0.5) {
        Err(mammasim::jobs::RunError::OverBudget { message, partial }) => {
            assert!(message.contains("stopped at its budget"), "{message}");
            assert!(
                message.contains("left") && message.contains("kPa"),
                "{message}"
            );
            let names: Vec<&str> = partial.iter().map(|a| a.name).collect();
            assert_eq!(names, ["partial.vtu", "partial.json"]);
        }
        Ok(_) => panic!("the example finished inside half a second"),
        Err(e) => panic!("{e}"),
    }
}
