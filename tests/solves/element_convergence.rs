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
use mammasim::jobs::builtin::Builtins;
use mammasim::jobs::compression_spec::CompressionSpec;
use mammasim::jobs::Resolver;
use mammasim::study::lesion_compression::CompressionOutcome;
use serde_json::json;

fn squeeze(element: &str, refinements: usize) -> CompressionOutcome {
    let mut mesh = conformal_lesion_phantom(&LesionPhantom::coarse());
    for _ in 0..refinements {
        mesh = refine_uniform(&mesh);
    }
    let m = |c10: f64| json!({"model": "neo_hookean", "c10_kpa": c10, "nu": 0.495});
    let spec: CompressionSpec = serde_json::from_value(json!({
        "breast": {"mesh": {"id": "breast"}, "element": element,
            "materials": {"breast": m(1.1), "chestwall": m(5.0), "lesion": m(4.2)},
            "fixed": ["posterior"],
            "plates": [
                {"name": "compression", "nodes": "breast_surface_nodes", "point_mm": [60, 0, 0],
                 "normal": [-1, 0, 0], "travel_mm": [-23, 0, 0]},
                {"name": "immobilization", "nodes": "breast_surface_nodes",
                 "point_mm": [-60, 0, 0], "normal": [1, 0, 0], "travel_mm": [7.5, 0, 0]}],
            "steps": 10, "solver": {"residual_tol": 1e-6}},
        "lesion": {"model": "conformal", "region": "lesion"},
        "budget_minutes": 60
    }))
    .expect("a valid compression spec");
    let builtins = Builtins::new();
    let mut inputs = Resolver::uploads(&builtins);
    inputs.with_mesh("breast", mesh);
    spec.problem(&inputs)
        .expect("a valid compression")
        .run(&Silent, Some(f64::INFINITY))
        .expect("the compression converges")
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// The quadratic element between plates: its midside nodes on the skin are slaves of the
/// plates too (without them they passed through the plate and the solve stalled at
/// t = 0.71), and the plates' reported forces, summed over vertices and edge nodes, balance
/// the chest wall's reaction (no gravity here).
#[test]
fn tet10_between_plates_balances_the_chest_wall() {
    let o = squeeze("tet10", 0);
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
