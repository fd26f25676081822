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
    compare_post_op, open_pockets, phantom_pockets, pocket_cavities, run_implant, Fill, ImplantRun,
    Planned, PocketPlan, PostOp,
};
use mammasim::study::PostureSettings;
use mammasim::study::StaticOutcome;
use nalgebra::Vector3;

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
    crate::one_solver_thread();
    let start = std::time::Instant::now();
    let mesh = TorsoPhantom::default().coarse_mesh(6).unwrap();
    let (plans, pockets, run) = inflate(mesh, 150.0, [0.0, 0.0, -9.81], Fill::Empty);
    let (outcome, results) = (run.outcome, run.pockets);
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

/// An implant run's plans, the pockets cut for them, and the run.
type Inflated = (
    Vec<PocketPlan>,
    Vec<mammasim::fe::mesh::pocket::Pocket>,
    ImplantRun,
);

/// The pockets' job on `mesh` (cut there) with `fill`: its plans, pockets and run.
fn inflate(mesh: Mesh, volume_ml: f64, gravity: [f64; 3], fill: Fill) -> Inflated {
    let g = TorsoPhantom::default().geometry().unwrap();
    inflate_plans(mesh, phantom_pockets(&g, volume_ml), gravity, fill)
}

/// [`inflate`] with its plans given.
fn inflate_plans(
    mut mesh: Mesh,
    mut plans: Vec<PocketPlan>,
    gravity: [f64; 3],
    fill: Fill,
) -> Inflated {
    let pockets = open_pockets(&mut mesh, &mut plans).unwrap();
    let materials = mesh
        .regions
        .iter()
        .map(|r| match r.as_str() {
            "breast" => neo_hookean(0.54, 0.495),
            _ => neo_hookean(5.0, 0.495),
        })
        .collect();
    let cavities = pocket_cavities(&mesh, &plans, &pockets, &fill);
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
    let run = run_implant(
        model,
        Planned {
            plans: &plans,
            pockets: &pockets,
        },
        &fill,
        &settings,
        Vec::new(),
        std::time::Instant::now(),
        &mammasim::fe::solver::Silent,
    )
    .expect("the pockets inflate");
    (plans, pockets, run)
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
    crate::one_solver_thread();
    let coarse_mesh = TorsoPhantom::default().coarse_mesh(6).unwrap();
    let fine_mesh = refine_uniform(&coarse_mesh);
    let supine = [0.0, 0.0, -9.81];
    let t0 = std::time::Instant::now();
    let (plans, pockets, coarse) = inflate(coarse_mesh, 150.0, supine, solid());
    let coarse = coarse.outcome;
    let t1 = t0.elapsed().as_secs_f64();
    let (_, fine_pockets, fine) = inflate(fine_mesh, 150.0, supine, solid());
    let fine = fine.outcome;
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

/// Seed 003's implants: neo-Hookean C1 0.71 kPa, nu 0.495, as many layers as the pockets'
/// depth takes.
fn solid() -> Fill {
    Fill::Solid {
        material: neo_hookean(0.71, 0.495),
        layers: 0,
    }
}

/// Seed 003's Ω₁ → Ω₂: solid implants meshed in the inflated pockets, the pressure released.
/// The nearly incompressible implants keep their volume and now hold the pockets open with
/// a mean pressure near the pocket's (what the released pressure carried); an implant far
/// stiffer than the breast holds the inflated shape, one far softer lets it fall back.
#[test]
fn solid_implants_set_into_the_pockets_hold_them_open() {
    crate::one_solver_thread();
    let mesh = || TorsoPhantom::default().coarse_mesh(6).unwrap();
    let supine = [0.0, 0.0, -9.81];
    let t0 = std::time::Instant::now();
    let (_, _, run) = inflate(mesh(), 150.0, supine, solid());
    println!("solid: {:.1} s", t0.elapsed().as_secs_f64());
    let inflation = run.inflation.as_ref().expect("the inflation's report");
    assert!(inflation.newton_iterations > 0);
    assert_eq!(run.implants.len(), 2);
    let lift = |r: &ImplantRun| {
        let n = &r.outcome.report.landmarks["nipple_left"];
        n.distance_mm
    };
    for (p, i) in run.pockets.iter().zip(&run.implants) {
        println!("{p:?}\n{i:?}");
        assert!(i.tets > 0 && i.nodes > 0);
        assert!(
            (i.placed_volume_ml / p.volume_ml - 1.0).abs() < 1e-9,
            "{i:?}"
        );
        assert!(
            (i.volume_ml / i.placed_volume_ml - 1.0).abs() < 0.03,
            "{i:?}"
        );
        assert!(
            i.mean_pressure_kpa > 0.3 * p.pressure_kpa
                && i.mean_pressure_kpa < 1.2 * p.pressure_kpa,
            "implant {} kPa, pocket {} kPa",
            i.mean_pressure_kpa,
            p.pressure_kpa
        );
        assert!(i.settle_max_mm > 0.0);
        hydrostatic(i, &neo_hookean(0.71, 0.495));
    }
    // an implant 40 times stiffer than the breast and weightless: the breast stays near
    // where the inflation put it (a real implant's weight, 150 g here, moves it further)
    let (_, _, stiff) = inflate(
        mesh(),
        150.0,
        supine,
        Fill::Solid {
            material: Material {
                density_kg_m3: 0.0,
                ..neo_hookean(20.0, 0.495)
            },
            layers: 0,
        },
    );
    let settle = |r: &ImplantRun| {
        r.implants
            .iter()
            .map(|i| i.settle_max_mm)
            .fold(0.0, f64::max)
    };
    let (_, _, empty) = inflate(mesh(), 150.0, supine, Fill::Empty);
    let (a, b, c) = (lift(&stiff), lift(&run), lift(&empty));
    println!(
        "nipple moves: empty pocket {c:.2}, stiff {a:.2}, C1 0.71: {b:.2} mm; settling {:.3} \
         (stiff) and {:.3} mm",
        settle(&stiff),
        settle(&run)
    );
    assert!(settle(&stiff) < 0.02 * settle(&run));
    assert!((a - c).abs() < 0.02, "{a} vs {c}");
    // a very soft, compressible fill gives way: the breast falls back towards the chest
    let (_, _, soft) = inflate(
        mesh(),
        150.0,
        supine,
        Fill::Solid {
            material: neo_hookean(0.3, 0.45),
            layers: 0,
        },
    );
    for i in &soft.implants {
        println!("soft: {i:?}");
        assert!(i.volume_ml < 0.9 * i.placed_volume_ml, "{i:?}");
        hydrostatic(i, &neo_hookean(0.3, 0.45));
    }
    assert!(lift(&soft) < b, "{} vs {b}", lift(&soft));
}

/// An implant's mean pressure is its volumetric law's, `K (1 − V / V_placed)` for
/// `U = K/2 (J − 1)²` (exact for a uniform `J`; within 2 % here).
fn hydrostatic(i: &mammasim::study::implant::ImplantResult, m: &Material) {
    let p = m.bulk_modulus * (1.0 - i.volume_ml / i.placed_volume_ml);
    assert!(
        (i.mean_pressure_kpa - p).abs() < 0.02 * p,
        "{}: {} kPa against K (1 - V/V0) = {p} kPa",
        i.name,
        i.mean_pressure_kpa
    );
}

/// A gel is a solid without shear: the gel fill (the pocket's volume constraint with the
/// gel's compliance, `V = V_t (1 − p / K)`) and a solid implant of the same bulk modulus and
/// almost no shear stiffness, set in and settled, end at the same volume and pressure.
#[test]
fn a_gel_fill_and_a_shear_free_solid_implant_agree() {
    crate::one_solver_thread();
    let mesh = || TorsoPhantom::default().coarse_mesh(6).unwrap();
    let supine = [0.0, 0.0, -9.81];
    let k = 6.0;
    let (_, _, gel) = inflate(
        mesh(),
        150.0,
        supine,
        Fill::Gel {
            bulk_modulus_kpa: k,
        },
    );
    let (_, _, solid) = inflate(
        mesh(),
        150.0,
        supine,
        Fill::Solid {
            // weightless, as the gel's cavity is
            material: Material::new(Law::NeoHookean(NeoHookean { c10: 0.01 }), k, 0.0),
            layers: 0,
        },
    );
    for (g, s) in gel.pockets.iter().zip(&solid.implants) {
        println!("gel {g:?}\nsolid {s:?}");
        // the gel's own law, held exactly by the bordered solve
        let law = 150.0 * (1.0 - g.pressure_kpa / k);
        assert!(
            (g.volume_ml - law).abs() < 1e-9 * law,
            "{} vs {law}",
            g.volume_ml
        );
        assert!(g.volume_ml < 140.0, "{g:?}");
        assert!(
            (s.volume_ml - g.volume_ml).abs() < 0.01 * g.volume_ml,
            "solid {} mL, gel {} mL",
            s.volume_ml,
            g.volume_ml
        );
        assert!(
            (s.mean_pressure_kpa - g.pressure_kpa).abs() < 0.02 * g.pressure_kpa,
            "solid {} kPa, gel {} kPa",
            s.mean_pressure_kpa,
            g.pressure_kpa
        );
    }
}

/// Standing, which seed 003 could not do: the pockets fill the same, the breast hangs.
#[test]
fn standing_pockets_reach_their_volume_too() {
    crate::one_solver_thread();
    let mesh = TorsoPhantom::default().coarse_mesh(6).unwrap();
    let (_, _, run) = inflate(mesh, 150.0, [0.0, -9.81, 0.0], solid());
    for (p, i) in run.pockets.iter().zip(&run.implants) {
        assert!(p.volume_error.abs() < 0.005, "{p:?}");
        assert!(p.pressure_kpa > 0.0);
        assert!(
            (i.volume_ml / i.placed_volume_ml - 1.0).abs() < 0.03,
            "{i:?}"
        );
    }
    let outcome = run.outcome;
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
    crate::one_solver_thread();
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

/// A volume the pocket cannot take (1500 mL under a footprint a fifth of the breast's base,
/// ten times what the breast holds): the job fails and says why, it does not hang.
#[test]
fn an_unreachable_volume_fails_with_its_reason() {
    crate::one_solver_thread();
    let mut spec = example_spec();
    for i in 0..2 {
        spec["implants"][i]["volume_ml"] = serde_json::json!(1500);
        spec["implants"][i]["footprint"]["fraction"] = serde_json::json!(0.2);
    }
    let job = mammasim::jobs::JobSpec::from_json(spec.to_string().as_bytes()).unwrap();
    let builtins = mammasim::jobs::builtin::Builtins::new();
    let plan = job
        .compile(&mammasim::jobs::Resolver::uploads(&builtins))
        .unwrap();
    let t0 = std::time::Instant::now();
    match plan.run(&mammasim::fe::solver::Silent) {
        Err(mammasim::jobs::RunError::Failed(reason)) => {
            println!("{reason} after {:.1} s", t0.elapsed().as_secs_f64());
            assert!(
                reason.contains("could not be inflated past left"),
                "{reason}"
            );
            assert!(reason.contains("of 1500 mL"), "{reason}");
        }
        Ok(out) => panic!("1500 mL went in: {:?}", out.report),
        Err(e) => panic!("{e}"),
    }
}

/// Two catalogue implants of the same volume: the high profile is narrower (its pocket is cut
/// to its width) and taller than the moderate one, and the breast shows it: the settled
/// implant stands higher and the nipple comes further forward. Both keep their volume.
#[test]
fn a_high_profile_implant_projects_further_than_a_moderate_one_of_its_volume() {
    crate::one_solver_thread();
    let run = |id: &str| run_with_implant(serde_json::json!(id));
    let (moderate, high) = (run("round_moderate_200"), run("round_high_200"));
    let first = |r: &serde_json::Value, f: &str| r["implants"][0][f].as_f64().unwrap();
    for r in [&moderate, &high] {
        let i = &r["implants"][0];
        println!("{}", serde_json::to_string(i).unwrap());
        assert!((first(r, "volume_ml") / 200.0 - 1.0).abs() < 0.03, "{i}");
        assert_eq!(r["pockets"][0]["target_ml"].as_f64(), Some(200.0));
    }
    // forward: the phantom's breasts point along +z
    let lift = |r: &serde_json::Value| {
        r["solve"]["landmarks"]["nipple_left"]["displacement_mm"][2]
            .as_f64()
            .unwrap()
    };
    println!(
        "projection: moderate {:.1} mm (nominal {}), high {:.1} mm (nominal {}); nipple moves \
         {:.2} and {:.2} mm",
        first(&moderate, "projection_mm"),
        moderate["implants"][0]["shape"]["projection_mm"],
        first(&high, "projection_mm"),
        high["implants"][0]["shape"]["projection_mm"],
        lift(&moderate),
        lift(&high)
    );
    assert!(first(&high, "projection_mm") > first(&moderate, "projection_mm") + 1.0);
    // the breast over it flattens the dome a little
    for r in [&moderate, &high] {
        let nominal = r["implants"][0]["shape"]["projection_mm"].as_f64().unwrap();
        let p = first(r, "projection_mm") / nominal;
        assert!(
            (0.8..1.02).contains(&p),
            "settled at {p} of its nominal projection"
        );
    }
    assert!(lift(&high) > lift(&moderate));
}

/// Seed 003's size (the regular phantom at 8.5 mm, about 25k nodes) is planned inside the
/// 30-minute budget, both solves counted: it runs in 2.6 min (benches/implant.rs), so an
/// estimate over the budget would refuse a case the product handles.
#[test]
fn a_seed_003_sized_implant_is_planned_inside_the_clinical_budget() {
    crate::one_solver_thread();
    let m = |c10: f64| serde_json::json!({"model": "neo_hookean", "c10_kpa": c10, "nu": 0.495, "density_kg_m3": 1000});
    let pocket = |side: &str| serde_json::json!({"name": side, "footprint": {"breast": side}, "volume_ml": 150});
    let spec = serde_json::json!({
        "kind": "implant",
        "subject": {"mesh": {"phantom": {"edge_mm": 8.5}},
            "materials": {"breast": m(0.54), "chestwall": m(5.0)},
            "gravity_m_s2": [0, 0, -9.81], "fixed": ["posterior"], "steps": 10},
        "implants": [pocket("left"), pocket("right")]
    });
    let job = mammasim::jobs::JobSpec::from_json(spec.to_string().as_bytes()).unwrap();
    let builtins = mammasim::jobs::builtin::Builtins::new();
    let plan = job
        .compile(&mammasim::jobs::Resolver::uploads(&builtins))
        .expect("inside the budget");
    let facts = plan.facts();
    let minutes = facts.estimate_minutes.unwrap();
    println!("{} equations: estimated {minutes:.1} min", facts.equations);
    assert!(facts.equations > 80_000);
    // the estimate errs on the safe side of the measured 2.6 min
    assert!((2.6..30.0).contains(&minutes), "{minutes}");
}

/// examples/implant.json as JSON.
fn example_spec() -> serde_json::Value {
    serde_json::from_slice(
        &std::fs::read(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/implant.json"
        ))
        .unwrap(),
    )
    .unwrap()
}

/// examples/implant.json with both pockets' `implant` set to `implant` (in place of
/// `volume_ml`): the report as JSON.
fn run_with_implant(implant: serde_json::Value) -> serde_json::Value {
    let mut spec = example_spec();
    for i in 0..2 {
        let p = &mut spec["implants"][i];
        p.as_object_mut().unwrap().remove("volume_ml");
        p["implant"] = implant.clone();
    }
    let job = mammasim::jobs::JobSpec::from_json(spec.to_string().as_bytes()).unwrap();
    let builtins = mammasim::jobs::builtin::Builtins::new();
    let plan = job
        .compile(&mammasim::jobs::Resolver::uploads(&builtins))
        .unwrap();
    let out = plan.run(&mammasim::fe::solver::Silent).unwrap();
    serde_json::to_value(&out.report).unwrap()
}

/// An implant given by its surface (a designer's file, in its own frame): a faceted
/// half-ellipsoid as wide and high as the catalogue's round_moderate_200 (whose dome is that
/// half-ellipsoid) gives the same breast: volume, settled projection and nipple within 2 %.
#[test]
fn an_implant_given_by_its_surface_settles_as_the_dome_it_is() {
    crate::one_solver_thread();
    let dome = mammasim::jobs::implant_catalogue::catalogue_entry("round_moderate_200").unwrap();
    let mammasim::fe::surface::Surface {
        vertices,
        triangles,
    } = dome.dome_surface(24, 64);
    let scan = run_with_implant(
        serde_json::json!({"surface": {"vertices": vertices, "triangles": triangles}}),
    );
    let dome = run_with_implant(serde_json::json!(dome.id));
    let get = |r: &serde_json::Value, f: &str| r["implants"][0][f].as_f64().unwrap();
    let forward = |r: &serde_json::Value| {
        r["solve"]["landmarks"]["nipple_left"]["displacement_mm"][2]
            .as_f64()
            .unwrap()
    };
    println!(
        "surface: {} mL, projection {:.2} mm, nipple {:.2} mm; dome: {} mL, {:.2} mm, {:.2} mm",
        scan["pockets"][0]["target_ml"],
        get(&scan, "projection_mm"),
        forward(&scan),
        dome["pockets"][0]["target_ml"],
        get(&dome, "projection_mm"),
        forward(&dome)
    );
    let close = |a: f64, b: f64| (a - b).abs() < 0.02 * b.abs();
    assert!(close(get(&scan, "volume_ml"), get(&dome, "volume_ml")));
    assert!(close(
        get(&scan, "projection_mm"),
        get(&dome, "projection_mm")
    ));
    assert!(close(forward(&scan), forward(&dome)));
    assert_eq!(scan["implants"][0]["shape"]["profile"], "surface");
}

/// A pocket marked as a facet set of the mesh (as a planner would on a patient's mesh) cuts
/// the faces it names: marked as the faces under the phantom's footprints, it gives the same
/// pockets and pressures, and a footprint measured on the cut near the phantom's.
#[test]
fn a_pocket_marked_as_a_facet_set_cuts_the_faces_it_names() {
    crate::one_solver_thread();
    let mesh = TorsoPhantom::default().coarse_mesh(6).unwrap();
    let g = TorsoPhantom::default().geometry().unwrap();
    let plans = phantom_pockets(&g, 150.0);
    // the faces between chest wall and breast under each footprint, as facet sets
    let (cw, br) = (
        mesh.regions.iter().position(|r| r == "chestwall").unwrap(),
        mesh.regions.iter().position(|r| r == "breast").unwrap(),
    );
    let mut owners: std::collections::HashMap<[usize; 3], Vec<usize>> = Default::default();
    for (e, t) in mesh.tets.iter().enumerate() {
        for f in [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]] {
            let mut k = f.map(|a| t[a]);
            k.sort_unstable();
            owners.entry(k).or_default().push(mesh.tet_region[e]);
        }
    }
    let marked: Vec<PocketPlan> = plans
        .iter()
        .map(|p| {
            let faces: Vec<[usize; 3]> = owners
                .iter()
                .filter(|(_, r)| r.contains(&cw) && r.contains(&br))
                .map(|(k, _)| *k)
                .filter(|k| {
                    let c = std::array::from_fn(|d| {
                        k.iter().map(|&n| mesh.nodes[n][d]).sum::<f64>() / 3.0
                    });
                    p.footprint.contains(c)
                })
                .collect();
            assert!(faces.len() > 10);
            PocketPlan {
                faces: Some(faces),
                ..p.clone()
            }
        })
        .collect();
    let supine = [0.0, 0.0, -9.81];
    let (_, by_ellipse, a) = inflate_plans(mesh.clone(), plans.clone(), supine, Fill::Empty);
    let (cut_plans, by_set, b) = inflate_plans(mesh, marked, supine, Fill::Empty);
    for ((p, q), (e, f)) in by_ellipse
        .iter()
        .zip(&by_set)
        .zip(plans.iter().zip(&cut_plans))
    {
        assert_eq!(p.wall, q.wall);
        let d =
            (Vector3::from(e.footprint.centre_mm) - Vector3::from(f.footprint.centre_mm)).norm();
        let n = |x: &PocketPlan| Vector3::from(x.footprint.normal).normalize();
        let angle = n(e).dot(&n(f)).clamp(-1.0, 1.0).acos().to_degrees();
        println!(
            "{}: centre {d:.1} mm off, normal {angle:.1} deg, radius {:.1} mm",
            f.name, f.footprint.radii_mm[0]
        );
        assert!(d < 10.0 && angle < 10.0, "{d} mm, {angle} deg");
    }
    for (x, y) in a.pockets.iter().zip(&b.pockets) {
        assert!((x.pressure_kpa - y.pressure_kpa).abs() < 1e-9 * x.pressure_kpa);
    }
}
