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
    crate::one_solver_thread();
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

/// The walking example (`examples/bra_walking.json`: the bra fit of the coarse example
/// without wires, then 0.65 s of a walking drive, the clavicle swaying 8 mm sideways at
/// 0.8 Hz and bouncing 12 mm at 1.6 Hz) through the command line: both fits walk from their
/// standing equilibria, the bra's anchors riding on the torso. The bra holds the breast:
/// the nipple's vertical motion relative to the torso is smaller in it; both runs stay
/// stable (the second half's peak kinetic energy no larger than the first's, beyond 10 %,
/// under the steady drive); `walking.csv` carries the curves the amplitudes come from.
#[test]
fn a_bra_holds_the_breast_when_walking() {
    crate::one_solver_thread();
    let out = TempDir::new("bra-walking");
    let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/bra_walking.json");
    succeeds(mammasim().args(["run", spec, "--out", out.0.to_str().unwrap()]));
    let r: Value =
        serde_json::from_slice(&std::fs::read(out.0.join("result.json")).unwrap()).unwrap();
    let m = &r["motion"];
    let v = |x: &Value| -> Vec<f64> {
        x.as_array()
            .unwrap()
            .iter()
            .map(|a| a.as_f64().unwrap())
            .collect()
    };
    let (a0, a1, red) = (
        v(&m["amplitude_without_bra_mm"]),
        v(&m["amplitude_with_bra_mm"]),
        v(&m["reduction_pct"]),
    );
    println!(
        "walking: nipple peak-to-peak without the bra {a0:.2?} mm, with {a1:.2?} mm, reduction \
         {red:.1?} %; peak kinetic energy (first, second half) {} / {} uJ; {} + {} steps",
        m["without_bra"]["peak_kinetic_energy_uj"],
        m["with_bra"]["peak_kinetic_energy_uj"],
        m["without_bra"]["steps"],
        m["with_bra"]["steps"],
    );
    assert!(a0[1] > 1.0, "the breast bounces without a bra: {a0:?}");
    assert!(red[1] > 0.0, "the bra reduces the vertical motion: {red:?}");
    assert!((red[1] - 100.0 * (a0[1] - a1[1]) / a0[1]).abs() < 1e-9);
    for label in ["without_bra", "with_bra"] {
        let e = v(&m[label]["peak_kinetic_energy_uj"]);
        assert!(
            e[1] <= 1.1 * e[0],
            "{label}: kinetic energy grows ({} then {} uJ)",
            e[0],
            e[1]
        );
    }
    // the curves: the vertical bounce of walking.csv is the reported amplitude
    let csv = std::fs::read_to_string(out.0.join("walking.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "nipple_rel_y_with_bra_mm")
        .unwrap();
    let y: Vec<f64> = lines
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    assert_eq!(y.len(), 66);
    let p2p =
        y.iter().cloned().fold(f64::MIN, f64::max) - y.iter().cloned().fold(f64::MAX, f64::min);
    assert!(
        (p2p - a1[1]).abs() < 1e-6 * a1[1].max(1.0),
        "{p2p} vs {}",
        a1[1]
    );
}
