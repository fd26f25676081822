//! Rigid-plate contact against a closed form: a block on a frictionless support compressed by
//! a frictionless plate deforms homogeneously (uniaxial stress), so the plate force must equal
//! the nominal stress of the material in uniaxial compression times the area, at the stretch
//! the block actually reached.

use mammasim::fe::contact::auto_penalty;
use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim::fe::mesh::generate::{box_mesh, nodes_where};
use mammasim::fe::solver::Silent;
use mammasim::fe::{solve_static, Constraint, Formulation, Model, RigidPlate, StaticOptions};
use mammasim::study::compression::deformed_positions;

const C10: f64 = 1.0;
const SIDE: f64 = 20.0;

fn roller(name: &str, nodes: Vec<usize>, k: usize) -> Constraint {
    let mut components = [false; 3];
    components[k] = true;
    Constraint {
        name: name.into(),
        nodes,
        components,
        displacement_mm: [0.0; 3],
        curve: Default::default(),
    }
}

/// `W = C10 (I1bar - 3) + K/2 (J - 1)^2` in uniaxial stress: the lateral stretch that makes
/// the lateral stress vanish (bisection on dW/dlt), then the nominal stress dW/dlambda (kPa).
fn uniaxial_nominal_stress(lambda: f64, k: f64) -> f64 {
    let dw_dlt = |lt: f64| {
        let j = lambda * lt * lt;
        let s = lambda * lambda + 2.0 * lt * lt;
        let di1 =
            j.powf(-2.0 / 3.0) * 4.0 * lt - 2.0 / 3.0 * j.powf(-5.0 / 3.0) * 2.0 * lambda * lt * s;
        C10 * di1 + k * (j - 1.0) * 2.0 * lambda * lt
    };
    let (mut a, mut b) = (0.5, 2.0);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if dw_dlt(a) * dw_dlt(m) <= 0.0 {
            b = m;
        } else {
            a = m;
        }
    }
    let lt = 0.5 * (a + b);
    let j = lambda * lt * lt;
    let s = lambda * lambda + 2.0 * lt * lt;
    C10 * (j.powf(-2.0 / 3.0) * 2.0 * lambda - 2.0 / 3.0 * j.powf(-5.0 / 3.0) * lt * lt * s)
        + k * (j - 1.0) * lt * lt
}

#[test]
fn plate_compression_of_a_block_matches_uniaxial_stress() {
    for formulation in [Formulation::Mini, Formulation::Tet4] {
        let mesh = box_mesh(SIDE, SIDE, SIDE, [3, 3, 3]);
        let k_bulk = bulk_modulus_from_nu(2.0 * C10, 0.45);
        let mat = Material::new(Law::NeoHookean(NeoHookean { c10: C10 }), k_bulk, 1000.0);
        let on = |k: usize, v: f64| nodes_where(&mesh, move |p| (p[k] - v).abs() < 1e-9);
        let (x0, y0, z0, top) = (on(0, 0.0), on(1, 0.0), on(2, 0.0), on(2, SIDE));
        let mut m = Model::new(mesh.clone(), vec![mat], formulation);
        m.constraints.push(roller("x0", x0, 0));
        m.constraints.push(roller("y0", y0, 1));
        m.constraints.push(roller("z0", z0, 2));
        let penalty = auto_penalty(C10 * 2.0, SIDE / 3.0, 1000.0);
        m.plates.push(RigidPlate {
            name: "paddle".into(),
            nodes: top.clone(),
            point_mm: [0.0, 0.0, SIDE],
            normal: [0.0, 0.0, -1.0],
            travel_mm: [0.0, 0.0, -6.0],
            curve: Default::default(),
            penalty_mn_per_mm: penalty,
        });
        let sol = solve_static(
            &m,
            &StaticOptions {
                steps: 4,
                ..Default::default()
            },
            &Silent,
        )
        .unwrap();
        let positions = deformed_positions(&mesh.nodes, &sol.displacement);
        let (force, count, depth) = m.plates[0].reaction(&positions, 1.0);
        let top_z: Vec<f64> = top.iter().map(|&n| positions[n][2]).collect();
        let lambda = top_z.iter().sum::<f64>() / top_z.len() as f64 / SIDE;
        let spread = top_z
            .iter()
            .fold(0.0f64, |a, z| a.max((z - lambda * SIDE).abs()));
        let expected = uniaxial_nominal_stress(lambda, k_bulk) * SIDE * SIDE;
        println!(
            "{formulation:?}: lambda {lambda:.6} (plate at {:.4}), {count} nodes in contact, \
             penetration {depth:.2e} mm, force {:.4} mN vs closed form {expected:.4} mN",
            (SIDE - 6.0) / SIDE,
            force[2]
        );
        assert_eq!(count, top.len(), "every top node touches the plate");
        // corner and edge nodes carry less force, so they penetrate less: the top is flat to
        // within the penetration
        assert!(spread <= depth + 1e-12, "the top stays flat: {spread}");
        assert!(depth < 0.01 && depth > 0.0, "penetration {depth}");
        assert!(force[0].abs() < 1e-6 * expected.abs() && force[1].abs() < 1e-6 * expected.abs());
        assert!(
            ((force[2] - expected) / expected).abs() < 1e-3,
            "{} vs {expected}",
            force[2]
        );
        assert!(expected < 0.0, "compression pushes on the body along -z");
    }
}

/// The public NiftySim breast's situation on a block: nothing but two frictionless plates
/// holds it along the squeeze axis (z), and nothing at all along x, where only the mass centre
/// is held (as an explicit dynamic solver holds it). With the incremental stabilization the
/// solve must still land on the unstabilized equilibrium: the plate force of uniaxial stress,
/// the two plates' forces equal and opposite, the mass centre not moved in x and the lateral
/// expansion symmetric about it. (Without the settling increment, the springs of the last
/// increment would carry part of the plate force: springs of 1.3 mN/mm on the 16 nodes of
/// each face that moved 1.5 mm in the last increment, about 3 % of it.)
#[test]
fn stabilized_squeeze_between_two_plates_settles_on_the_equilibrium() {
    use mammasim::fe::mass_centre::{lumped_masses, mass_centre_displacement, pin_node};
    for formulation in [Formulation::Tet4, Formulation::Mini] {
        let mesh = box_mesh(SIDE, SIDE, SIDE, [3, 3, 3]);
        let k_bulk = bulk_modulus_from_nu(2.0 * C10, 0.45);
        let mat = Material::new(Law::NeoHookean(NeoHookean { c10: C10 }), k_bulk, 1000.0);
        let on = |k: usize, v: f64| nodes_where(&mesh, move |p| (p[k] - v).abs() < 1e-9);
        let (y0, bottom, top, x0, x1) =
            (on(1, 0.0), on(2, 0.0), on(2, SIDE), on(0, 0.0), on(0, SIDE));
        let mut m = Model::new(mesh.clone(), vec![mat], formulation);
        m.constraints.push(roller("y0", y0, 1));
        m.mass_centre_held = [true, false, false];
        let pin = pin_node(&m);
        m.constraints.push(roller("mass_centre_pin", vec![pin], 0));
        let penalty = auto_penalty(C10 * 2.0, SIDE / 3.0, 1000.0);
        let plate = |name: &str, nodes: Vec<usize>, z: f64, n: f64, travel: f64| RigidPlate {
            name: name.into(),
            nodes,
            point_mm: [0.0, 0.0, z],
            normal: [0.0, 0.0, n],
            travel_mm: [0.0, 0.0, travel],
            curve: Default::default(),
            penalty_mn_per_mm: penalty,
        };
        m.plates.push(plate("lower", bottom, 0.0, 1.0, 2.0));
        m.plates.push(plate("upper", top.clone(), SIDE, -1.0, -4.0));
        let sol = solve_static(
            &m,
            &StaticOptions {
                steps: 4,
                stabilization: 0.1,
                ..Default::default()
            },
            &Silent,
        )
        .unwrap();
        let positions = deformed_positions(&mesh.nodes, &sol.displacement);
        let (upper, _, _) = m.plates[1].reaction(&positions, 1.0);
        let (lower, _, _) = m.plates[0].reaction(&positions, 1.0);
        let top_z = top.iter().map(|&n| positions[n][2]).sum::<f64>() / top.len() as f64;
        let bottom_z = m.plates[0]
            .nodes
            .iter()
            .map(|&n| positions[n][2])
            .sum::<f64>()
            / m.plates[0].nodes.len() as f64;
        let lambda = (top_z - bottom_z) / SIDE;
        let expected = uniaxial_nominal_stress(lambda, k_bulk) * SIDE * SIDE;
        let u: Vec<f64> = sol.displacement.iter().flatten().copied().collect();
        let c = mass_centre_displacement(&lumped_masses(&m), &u);
        let mean_x = |set: &[usize]| {
            set.iter().map(|&n| sol.displacement[n][0]).sum::<f64>() / set.len() as f64
        };
        let (left, right) = (mean_x(&x0), mean_x(&x1));
        println!(
            "{formulation:?}: lambda {lambda:.5}, upper {:.4} lower {:.4} closed form \
             {expected:.4} mN; mass centre x {:.2e}; lateral {left:.5} / {right:.5} mm; \
             {} increments",
            upper[2], lower[2], c[0], sol.increments
        );
        assert!(lambda < 0.75, "the plates squeezed the block: {lambda}");
        assert!(((upper[2] - expected) / expected).abs() < 2e-3);
        assert!(((lower[2] + expected) / expected).abs() < 2e-3);
        assert!(c[0].abs() < 1e-9, "mass centre moved by {} mm", c[0]);
        // symmetric to the penalty's unevenness (edge and corner nodes penetrate less)
        assert!(left < -0.5 && (left + right).abs() < 1e-4 * left.abs());
    }
}
