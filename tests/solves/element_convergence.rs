//! The elements under compression, the coarse end of issue 20's convergence study
//! (`benches/convergence.rs`, the table in benches/README.md): the coarse conformal lesion
//! phantom (4,200 tets, a 10 mm lesion of C10 4.2 kPa two cells across in a C10 1.1 kPa
//! breast) squeezed by half of seed 002's plate travel (23 + 7.5 mm), solved with tet4, MINI
//! and tet10 on the mesh and on its uniform refinement (each tet split in eight, the faceted
//! geometry kept exactly).

use mammasim::fe::mesh::generate::{conformal_lesion_phantom, LesionPhantom};
use mammasim::fe::mesh::refine::refine_uniform;
use mammasim::fe::rigid_plate::{current_positions, RigidPlate};
use mammasim::fe::solver::Silent;
use mammasim::fe::Formulation;
use mammasim::jobs::builtin::Builtins;
use mammasim::jobs::compression_spec::CompressionSpec;
use mammasim::jobs::Resolver;
use mammasim::study::lesion_compression::{CompressionOutcome, CompressionProblem};
use serde_json::json;

fn squeeze(element: &str, refinements: usize) -> CompressionOutcome {
    squeeze_spec(element, refinements)
        .run(&Silent, Some(f64::INFINITY))
        .expect("the compression converges")
}

/// The prepared problem; `element` as a spec names it (`default` leaves it to the job).
fn squeeze_spec(element: &str, refinements: usize) -> CompressionProblem {
    let mut mesh = conformal_lesion_phantom(&LesionPhantom::coarse());
    for _ in 0..refinements {
        mesh = refine_uniform(&mesh);
    }
    // the bench's spec, at half of seed 002's travel
    let mut spec: serde_json::Value = serde_json::from_str(include_str!(
        "../../benches/data/convergence_compression.json"
    ))
    .expect("JSON");
    spec["breast"]["element"] = json!(element);
    for p in spec["breast"]["plates"].as_array_mut().expect("plates") {
        p["travel_mm"][0] = json!(0.5 * p["travel_mm"][0].as_f64().expect("travel"));
    }
    let spec: CompressionSpec = serde_json::from_value(spec).expect("a valid compression spec");
    let builtins = Builtins::new();
    let mut inputs = Resolver::uploads(&builtins);
    inputs.with_mesh("breast", mesh);
    spec.problem(&inputs).expect("a valid compression")
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// The quadratic element between plates: its midside nodes on the skin are slaves of the
/// plates too (without them they passed through the plate and the solve stalled at
/// t = 0.71), and the plates' reported forces, summed over vertices and edge nodes, balance
/// the chest wall's reaction (no gravity here). Checked on the tet10 solve of the test below.
fn assert_tet10_plates_balance_the_chest_wall(o: &CompressionOutcome) {
    let r = &o.report.solve;
    let mut total = r.reactions_mn["posterior"];
    let mut pushing = 0.0f64;
    for p in &r.plates {
        (0..3).for_each(|k| total[k] += p.force_mn[k]);
        pushing = pushing.max(norm(p.force_mn));
        println!(
            "{}: {:.1} mN, {} nodes in contact, {:.3} mm deepest",
            p.name,
            norm(p.force_mn),
            p.nodes_in_contact,
            p.max_penetration_mm
        );
    }
    println!("out of balance {total:?} mN");
    assert!(pushing > 1000.0, "the plates bear ({pushing} mN)");
    assert!(
        norm(total) < 1e-4 * pushing,
        "plates and chest wall balance: {total:?} of {pushing} mN"
    );
    // the edge nodes carry a good share of the contact force (measured: 52 to 58 %)
    let (plates, reference) = o.outcome.model.solver_plates();
    let x = current_positions(&reference, &o.outcome.solution.state);
    let n_vertices = o.outcome.model.mesh.n_nodes();
    for p in &plates {
        let vertices = RigidPlate {
            nodes: p
                .nodes
                .iter()
                .copied()
                .filter(|&n| n < n_vertices)
                .collect(),
            ..p.clone()
        };
        let (all, _, _) = p.reaction(&x, 1.0);
        let (at_vertices, _, _) = vertices.reaction(&x, 1.0);
        println!(
            "{}: {:.0} of {:.0} mN at vertices",
            p.name,
            norm(at_vertices),
            norm(all)
        );
        assert!(p.nodes.len() > vertices.nodes.len());
        assert!(norm(at_vertices) < 0.75 * norm(all));
    }
}

/// The lesion's travel converges to one answer from both sides: MINI from above, tet10 from
/// below; plain tet4 locks (refining the mesh hardly moves it, 40 % off). The converged value
/// here is MINI's Richardson extrapolation from h and h/2 at its order 1 (4.32 mm; the bench's
/// tet10 on h/2 extrapolated at order 2 gives 4.29). Measured: tet4 6.11 / 6.06 mm, MINI 5.03 /
/// 4.67, tet10 4.05 (h/2: 4.23).
#[test]
fn under_compression_tet10_is_the_closer_and_tet4_locks() {
    crate::one_solver_thread();
    let travel = |element: &str, level: usize| {
        squeeze(element, level)
            .report
            .lesion
            .displacement_magnitude_mm
    };
    let (tet4_h, tet4_h2) = (travel("tet4", 0), travel("tet4", 1));
    let (mini_h, mini_h2) = (travel("mini", 0), travel("mini", 1));
    let tet10 = squeeze("tet10", 0);
    assert_tet10_plates_balance_the_chest_wall(&tet10);
    let tet10_h = tet10.report.lesion.displacement_magnitude_mm;
    let converged = 2.0 * mini_h2 - mini_h;
    let err = |v: f64| 100.0 * (v - converged) / converged;
    println!(
        "lesion travel, mm (error vs {converged:.3}): tet4 {tet4_h:.3} ({:+.1} %), h/2 \
         {tet4_h2:.3} ({:+.1} %); mini {mini_h:.3} ({:+.1} %), h/2 {mini_h2:.3} ({:+.1} %); \
         tet10 {tet10_h:.3} ({:+.1} %)",
        err(tet4_h),
        err(tet4_h2),
        err(mini_h),
        err(mini_h2),
        err(tet10_h)
    );
    // MINI and tet10 close on the answer from opposite sides
    assert!(mini_h > mini_h2 && mini_h2 > converged);
    assert!(tet10_h < converged);
    // tet4 locks: the refinement moves it by 1 %, and it stays 30 % and more off
    assert!((tet4_h - tet4_h2).abs() < 0.02 * tet4_h);
    assert!(err(tet4_h2) > 30.0);
    // the compression default, tet10, against MINI on the same mesh
    assert!(err(tet10_h).abs() < 8.0, "tet10 {:.1} %", err(tet10_h));
    // measured: 16.3 % against 6.3 % (against the bench's tet10 reference, 17 % and 5.6 %)
    assert!(err(mini_h).abs() > 2.5 * err(tet10_h).abs());
}

/// A compression that leaves the element to the default gets tet10 when its lesion model and
/// the budget allow it; MINI with a warning that says why otherwise.
#[test]
fn the_compression_default_is_tet10_within_the_budget() {
    crate::one_solver_thread();
    let p = squeeze_spec("default", 0);
    assert_eq!(p.model().formulation, Formulation::Tet10);
    assert!(p.warnings().is_empty(), "{:?}", p.warnings());
    assert_eq!(
        squeeze_spec("mini", 0).model().formulation,
        Formulation::Mini
    );
    // h/2: 148k quadratic equations, estimated at hours, over the 60-minute budget
    let fine = squeeze_spec("default", 1);
    assert_eq!(fine.model().formulation, Formulation::Mini);
    assert!(
        fine.warnings()
            .iter()
            .any(|w| w.contains("over the 60 min budget")),
        "{:?}",
        fine.warnings()
    );
}
