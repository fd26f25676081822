//! Seed 003's pockets on the torso phantom: cut under each breast and inflated by volume
//! control (crates/fe/src/cavity.rs, crates/study/src/implant.rs).

use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim::fe::mesh::generate::TorsoPhantom;
use mammasim::fe::{Constraint, Formulation, Model, StaticOptions};
use mammasim::study::implant::{open_pockets, pocket_cavities, run_implant, Footprint, PocketPlan};
use mammasim::study::PostureSettings;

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
    let phantom = TorsoPhantom::default();
    let g = phantom.geometry().unwrap();
    let mut mesh = phantom.coarse_mesh(6).unwrap();
    let plans: Vec<PocketPlan> = [("left", true), ("right", false)]
        .into_iter()
        .map(|(name, left)| PocketPlan {
            name: name.into(),
            lower: "chestwall".into(),
            upper: "breast".into(),
            footprint: Footprint::under_phantom_breast(&g, left, 0.8),
            volume_ml: 150.0,
        })
        .collect();
    let pockets = open_pockets(&mut mesh, &plans).unwrap();
    for p in &pockets {
        assert!(
            p.split.len() >= 4 && !p.rim.is_empty(),
            "{} nodes split",
            p.split.len()
        );
    }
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
    model.gravity_m_s2 = [0.0, 0.0, -9.81];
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
    let start = std::time::Instant::now();
    let (results, outcome) = run_implant(
        model,
        &pockets,
        &settings,
        Vec::new(),
        start,
        &mammasim::fe::solver::Silent,
    )
    .expect("the pockets inflate");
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
