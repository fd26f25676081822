//! Benchmark: the bra fit of seed 001 (the parametric bra on the torso phantom, 20 %
//! pre-tension in band and straps, gravity standing, MINI, 5 initial load steps) at three
//! phantom sizes: both solves (without and with the bra). Each size runs in its own process so
//! that its peak resident memory (VmHWM) is its own.
//!
//! `cargo bench --bench bra_fit` prints a markdown table; `-- --sizes 20mm` runs one size.

use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, MooneyRivlin, NeoHookean};
use mammasim::fe::mesh::generate::{parametric_bra, BraStyle, TorsoPhantom};
use mammasim::fe::solver::Silent;
use mammasim::fe::Formulation;
use mammasim::study::bra_fit::{run_bra_fit, standing_body, BraFitSettings};
mod common;
use common::peak_rss_mb;

/// (label, phantom edge mm, rim cells (0: the regular mesh), bra lattice edge mm, strap width mm)
const SIZES: [(&str, f64, usize, f64, f64); 3] = [
    ("40mm", 40.0, 4, 20.0, 30.0),
    ("30mm", 30.0, 0, 15.0, 20.0),
    ("20mm", 20.0, 0, 12.0, 18.0),
];

fn run_one(label: &str) {
    let Some(&(_, edge, rim, lattice, strap)) = SIZES.iter().find(|s| s.0 == label) else {
        eprintln!("unknown size {label}");
        std::process::exit(2);
    };
    let phantom = TorsoPhantom {
        edge_mm: edge,
        ..Default::default()
    };
    let mesh = if rim > 0 {
        phantom.coarse_mesh(rim)
    } else {
        phantom.mesh()
    }
    .expect("phantom");
    let g = phantom.geometry().expect("geometry");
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
    let tets = mesh.n_tets();
    let body = standing_body(
        mesh,
        |r| Some(if r == "breast" { breast } else { chest }),
        Formulation::Mini,
    )
    .expect("the phantom has the sets of a standing subject");
    let style = BraStyle {
        edge_mm: lattice,
        strap_width_mm: strap,
        ..Default::default()
    };
    let bra = parametric_bra(&g, &style).expect("bra");
    let triangles: usize = bra.components.iter().map(|c| c.triangles.len()).sum();
    let mut settings = BraFitSettings::default();
    settings.solver.steps = 5;
    let t0 = std::time::Instant::now();
    let out = match run_bra_fit(
        body.model,
        &body.skin,
        &bra,
        body.nipples,
        &settings,
        &Silent,
    ) {
        Ok(out) => out,
        Err(e) => {
            println!(
                "| {label} | {tets} | {triangles} | did not converge after {:.1} s: {e} |",
                t0.elapsed().as_secs_f64()
            );
            return;
        }
    };
    let wall = t0.elapsed().as_secs_f64();
    let r = &out.report;
    let t = &out.with_bra.timings;
    println!(
        "| {label} | {tets} | {triangles} | {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.0} | {:.2} | {} | {:.1} | {:.1} |",
        out.with_bra.equations,
        r.increments,
        r.newton_iterations,
        wall,
        t.assembly_s,
        t.factorization_s + t.solve_s,
        peak_rss_mb(),
        r.max_pressure.pressure_kpa,
        r.max_pressure.component,
        r.bust.uplift_mm[0],
        r.cup_gap_mm.get("cup_left").copied().unwrap_or(0.0),
    );
}

fn main() {
    let labels: Vec<&str> = SIZES.iter().map(|s| s.0).collect();
    common::run_sizes(
        &labels,
        "| size | tets | bra triangles | equations | increments | Newton iterations | wall s | assembly s (with bra) | factorization + solve s | peak RSS MB | max pressure kPa | where | nipple uplift mm | cup gap mm |",
        run_one,
    );
}
