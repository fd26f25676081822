//! The bra fit of seed 001 as a user runs it: `examples/bra_fit.json` through the command
//! line, as the README shows. The coarse torso phantom (40 mm, four cells per breast-patch
//! side), the parametric bra (20 mm fabric lattice), 20 % pre-tension in band and straps,
//! under-wires and a gore (steel beams), gravity standing, frictionless contact at facet
//! points. It converges, presses, and holds
//! the breasts up: every component in contact carries pressure, the band presses hardest
//! where the chest is most curved (its sides), both nipples sit higher than without the bra,
//! the two sides alike (the phantom and the bra are mirror images), and the files carry the
//! same pressure map as the report.

use crate::common::{mammasim, succeeds, TempDir};
use mammasim::fe::mesh::generate::TorsoPhantom;
use serde_json::Value;

#[test]
fn the_bra_fit_example_holds_the_breasts_up_and_writes_the_pressure_map() {
    let out = TempDir::new("bra-fit");
    let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/bra_fit.json");
    succeeds(mammasim().args(["run", spec, "--out", out.0.to_str().unwrap()]));
    let read =
        |name: &str| std::fs::read(out.0.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let r: Value = serde_json::from_slice(&read("result.json")).unwrap();
    eprintln!("{r:#}");
    assert_eq!(r["kind"], "bra_fit");
    let peak = r["max_pressure"]["pressure_kpa"].as_f64().unwrap();
    assert!(peak > 0.0);
    for name in ["band", "cup_left", "cup_right"] {
        let c = &r["components"][name];
        assert!(
            c["contact_area_cm2"].as_f64().unwrap() > 0.0
                && c["max_pressure_kpa"].as_f64().unwrap() > 0.0,
            "{name}: {c}"
        );
    }
    assert_eq!(r["max_pressure"]["component"], "band");
    let g = TorsoPhantom {
        edge_mm: 40.0,
        ..Default::default()
    }
    .geometry()
    .unwrap();
    let x = r["max_pressure"]["position_mm"][0].as_f64().unwrap();
    assert!(x.abs() > 0.5 * g.half_width, "{}", r["max_pressure"]);
    let uplift = |k: usize| r["bust"]["uplift_mm"][k].as_f64().unwrap();
    let (l, rt) = (uplift(0), uplift(1));
    assert!(l > 1.0 && rt > 1.0, "uplift {l} {rt}");
    assert!((l - rt).abs() < 0.05 * l, "uplift {l} vs {rt}");

    // the pressure field: zero off the skin, the peak where the report says
    let m: Value = serde_json::from_slice(&read("deformed.json")).unwrap();
    let p: Vec<f64> = m["contact_pressure_kpa"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(p.len(), m["nodes"].as_array().unwrap().len());
    assert_eq!(p.iter().cloned().fold(0.0, f64::max), peak);
    let node = r["max_pressure"]["node"].as_u64().unwrap() as usize;
    assert_eq!(p[node], peak);
    let touching = p.iter().filter(|&&v| v > 0.0).count();
    assert_eq!(touching as u64, r["nodes_in_contact"].as_u64().unwrap());
    // the bra: every component's triangles, a strain per triangle, stretched band and straps
    let bra = &m["bra"];
    let components: Vec<&str> = bra["components"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert_eq!(
        components,
        ["band", "cup_left", "cup_right", "strap_left", "strap_right"]
    );
    let n_tri = bra["triangles"].as_array().unwrap().len();
    assert_eq!(bra["green_strain"].as_array().unwrap().len(), n_tri);
    assert_eq!(bra["triangle_component"].as_array().unwrap().len(), n_tri);
    for name in ["band", "strap_left", "strap_right"] {
        let c = &r["components"][name];
        assert!(
            c["max_force_n_per_m"].as_f64().unwrap() > 0.0,
            "{name}: {c}"
        );
    }
    // the under-wires and the gore carry the cups' load as beams, mirror images of each other
    let wires = &r["wires"];
    for name in ["wire_left", "wire_right", "gore"] {
        let w = &wires[name];
        let m = w["max_moment_n_mm"].as_f64().unwrap();
        assert!(m > 0.0, "{name}: {w}");
    }
    let side = |name: &str| wires[name]["max_moment_n_mm"].as_f64().unwrap();
    assert!(
        (side("wire_left") - side("wire_right")).abs() < 1e-3 * side("wire_left"),
        "{wires}"
    );
    let wire_json = &serde_json::from_slice::<Value>(&read("deformed.json")).unwrap()["wires"];
    assert_eq!(wire_json["names"].as_array().unwrap().len(), 3);
    assert_eq!(
        wire_json["axial_force_n"].as_array().unwrap().len(),
        wire_json["elements"].as_array().unwrap().len()
    );
    for name in [
        "wires.vtu",
        "deformed.vtu",
        "skin.vtu",
        "bra.vtu",
        "deformed_surface.stl",
        "bra.stl",
        "residual.csv",
    ] {
        assert!(!read(name).is_empty(), "{name}");
    }
}

/// The bra in motion: the coarse phantom walking (vertical bounce of 24 mm at the step
/// frequency 1.6 Hz, lateral sway 16 mm at half of it, for 0.65 s: one bounce) without and
/// with the example's bra (no wires; its anchors riding on the torso, contact on). The bra
/// holds the breast: the nipple's vertical motion relative to the torso is smaller in it;
/// both runs stay stable (the second half's peak kinetic energy no larger than the first's,
/// beyond 10 %, under the steady drive).
#[test]
fn a_bra_holds_the_breast_when_walking() {
    use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, MooneyRivlin, NeoHookean};
    use mammasim::fe::mesh::generate::{parametric_bra, BraStyle};
    use mammasim::fe::solver::Silent;
    use mammasim::fe::Formulation;
    use mammasim::study::bra_fit::{standing_body, walk_in_bra, BraFitSettings};
    use mammasim::study::lean::DynamicsSettings;
    use mammasim::study::walking::WalkingTrace;

    let phantom = TorsoPhantom {
        edge_mm: 40.0,
        ..Default::default()
    };
    let mesh = phantom.coarse_mesh(4).unwrap();
    let g = phantom.geometry().unwrap();
    let breast = Material::new(
        Law::NeoHookean(NeoHookean { c10: 0.54 }),
        bulk_modulus_from_nu(1.08, 0.495),
        1000.0,
    );
    let chest = Material::new(
        Law::MooneyRivlin(MooneyRivlin {
            c10: 5.0,
            c01: 5.0,
            c11: 0.0,
            c20: 0.0,
            c02: 0.0,
        }),
        bulk_modulus_from_nu(20.0, 0.495),
        1000.0,
    );
    let body = standing_body(
        mesh,
        |r| match r {
            "breast" => Some(breast),
            "chestwall" => Some(chest),
            _ => None,
        },
        Formulation::Mini,
    )
    .unwrap();
    let bra = parametric_bra(
        &g,
        &BraStyle {
            strap_width_mm: 30.0,
            edge_mm: 20.0,
            ..Default::default()
        },
    )
    .unwrap();
    let times: Vec<f64> = (0..=65).map(|i| i as f64 * 0.01).collect();
    let two_pi = 2.0 * std::f64::consts::PI;
    let clavicle: Vec<[f64; 3]> = times
        .iter()
        .map(|&t| {
            [
                8.0 * (two_pi * 0.8 * t).sin(),
                12.0 * (1.0 - (two_pi * 1.6 * t).cos()),
                0.0,
            ]
        })
        .collect();
    let trace = WalkingTrace {
        times,
        clavicle_mm: clavicle,
        nipple: None,
    };
    let dynamics = DynamicsSettings {
        dt_s: 0.01,
        drive_knot_s: 0.05,
        ..Default::default()
    };
    let settings = BraFitSettings {
        solver: mammasim::fe::StaticOptions {
            steps: 5,
            ..Default::default()
        },
        ..Default::default()
    };
    let r =
        walk_in_bra(&body, &bra, &settings, &trace, 5, &dynamics, &Silent).expect("both walks run");
    println!(
        "walking: nipple peak-to-peak without the bra {:.2?} mm, with {:.2?} mm, reduction \
         {:.1?} %; peak kinetic energy (first, second half) {:.1?} / {:.1?} uJ; {} + {} steps \
         in {:.1} + {:.1} s",
        r.amplitude_without_bra_mm,
        r.amplitude_with_bra_mm,
        r.reduction_pct,
        r.without_bra.peak_kinetic_energy_uj,
        r.with_bra.peak_kinetic_energy_uj,
        r.without_bra.steps,
        r.with_bra.steps,
        r.without_bra.wall_s,
        r.with_bra.wall_s
    );
    assert!(
        r.amplitude_without_bra_mm[1] > 1.0,
        "the breast bounces without a bra: {:?}",
        r.amplitude_without_bra_mm
    );
    assert!(
        r.reduction_pct[1] > 0.0,
        "the bra reduces the vertical motion: {:?}",
        r.reduction_pct
    );
    for (label, w) in [("without", &r.without_bra), ("with", &r.with_bra)] {
        let [first, second] = w.peak_kinetic_energy_uj;
        assert!(
            second <= 1.1 * first,
            "{label} the bra: kinetic energy grows ({first} then {second} uJ)"
        );
    }
}
