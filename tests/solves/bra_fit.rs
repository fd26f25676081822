//! The bra fit of seed 001 as a user runs it: `examples/bra_fit.json` through the command
//! line, as the README shows. The coarse torso phantom (40 mm, four cells per breast-patch
//! side), the parametric bra (20 mm fabric lattice), 20 % pre-tension in band and straps,
//! gravity standing, frictionless contact at facet points. It converges, presses, and holds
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
    for name in [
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
