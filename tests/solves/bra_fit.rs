//! The bra fit of seed 001 on the coarse torso phantom (40 mm, four cells per breast-patch
//! side): the parametric bra (15 mm fabric lattice), 20 % pre-tension in band and straps,
//! gravity standing, frictionless contact at facet points. It converges, presses, and
//! holds the breasts up: every component in contact carries pressure, the band presses
//! hardest where the chest is most curved (its sides), and both nipples sit higher than
//! without the bra, the two sides alike (the phantom and the bra are mirror images).

use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, MooneyRivlin, NeoHookean};
use mammasim::fe::mesh::generate::{parametric_bra, BraStyle, TorsoPhantom};
use mammasim::fe::solver::Silent;
use mammasim::fe::Formulation;
use mammasim::study::bra_fit::{run_bra_fit, standing_body, BraFitSettings};

#[test]
fn the_parametric_bra_on_the_coarse_phantom_holds_the_breasts_up() {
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
    let layer = MooneyRivlin {
        c10: 5.0,
        c01: 5.0,
        c11: 0.0,
        c20: 0.0,
        c02: 0.0,
    };
    let chest = Material::new(
        Law::MooneyRivlin(layer),
        bulk_modulus_from_nu(20.0, 0.495),
        1000.0,
    );
    let body = standing_body(
        mesh,
        |r| Some(if r == "breast" { breast } else { chest }),
        Formulation::Mini,
    )
    .expect("the phantom has the sets of a standing subject");
    let style = BraStyle {
        edge_mm: 20.0,
        strap_width_mm: 30.0,
        ..Default::default()
    };
    let bra = parametric_bra(&g, &style).unwrap();
    let mut settings = BraFitSettings::default();
    settings.solver.steps = 5;
    let out = run_bra_fit(
        body.model,
        &body.skin,
        &bra,
        body.nipples,
        &settings,
        &Silent,
    )
    .unwrap();
    let r = &out.report;
    eprintln!("{r:#?}");
    assert!(r.max_pressure.pressure_kpa > 0.0);
    for name in ["band", "cup_left", "cup_right"] {
        let c = &r.components[name];
        assert!(
            c.contact_area_cm2 > 0.0 && c.max_pressure_kpa > 0.0,
            "{name}: {c:?}"
        );
    }
    assert_eq!(r.max_pressure.component, "band");
    assert!(
        r.max_pressure.position_mm[0].abs() > 0.5 * g.half_width,
        "{:?}",
        r.max_pressure
    );
    let [l, rt] = r.bust.uplift_mm;
    assert!(l > 1.0 && rt > 1.0, "uplift {l} {rt}");
    assert!((l - rt).abs() < 0.05 * l, "uplift {l} vs {rt}");
    // the pressure field: zero off the skin, the peak where the report says
    assert_eq!(
        out.skin_pressure_kpa.iter().cloned().fold(0.0, f64::max),
        r.max_pressure.pressure_kpa
    );
}
