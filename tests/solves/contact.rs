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

/// The closed form holds for either element, for the full tangent and for the lagged one
/// (GMRES on an older single-precision factor), and with the sharp or the smoothed penalty
/// (its band only changes where lightly loaded nodes sit).
#[test]
fn plate_compression_of_a_block_matches_uniaxial_stress() {
    crate::one_solver_thread();
    use mammasim::fe::solver::TangentUpdate;
    for (formulation, tangent, smoothing_mm) in [
        (Formulation::Mini, TangentUpdate::Full, 0.0),
        (Formulation::Tet4, TangentUpdate::Full, 0.0),
        (Formulation::Mini, TangentUpdate::Lagged, 0.004),
        (Formulation::Tet4, TangentUpdate::Lagged, 0.004),
    ] {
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
            smoothing_mm,
        });
        let opts = StaticOptions {
            steps: 4,
            tangent,
            ..Default::default()
        };
        let sol = solve_static(&m, &opts, &Silent).unwrap();
        let positions = deformed_positions(&mesh.nodes, &sol.displacement);
        let (force, count, depth) = m.plates[0].reaction(&positions, 1.0);
        let top_z: Vec<f64> = top.iter().map(|&n| positions[n][2]).collect();
        let lambda = top_z.iter().sum::<f64>() / top_z.len() as f64 / SIDE;
        let spread = top_z
            .iter()
            .fold(0.0f64, |a, z| a.max((z - lambda * SIDE).abs()));
        let expected = uniaxial_nominal_stress(lambda, k_bulk) * SIDE * SIDE;
        println!(
            "{formulation:?} {tangent:?} smoothing {smoothing_mm}: lambda {lambda:.6} (plate at {:.4}), {count} nodes in contact, \
             penetration {depth:.2e} mm, force {:.4} mN vs closed form {expected:.4} mN",
            (SIDE - 6.0) / SIDE,
            force[2]
        );
        assert_eq!(count, top.len(), "every top node touches the plate");
        // corner and edge nodes carry less force, so they penetrate less: the top is flat to
        // within the penetration
        assert!(
            spread <= depth + smoothing_mm + 1e-12,
            "the top stays flat: {spread}"
        );
        // the smoothed law presses a loaded node in by half its band more
        assert!(
            depth < 0.01 + 0.5 * smoothing_mm && depth > 0.0,
            "penetration {depth}"
        );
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
    crate::one_solver_thread();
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
            smoothing_mm: 0.0,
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

/// Hertz: an elastic body with a spherical face (radius `R`) pressed onto a rigid flat,
/// frictionless, in the small-strain limit (contact radius a twelfth of `R`). A quarter of a
/// square column (6 contact radii wide, 7 deep) whose bottom is the sphere's cap, the top
/// held, graded towards the axis; neo-Hookean at nu = 0.3. Measured: force 4.2 % under
/// Hertz, contact radius 2.7 %, central pressure 4.3 %. Hertz ties the force to the contact radius and the central
/// pressure, `a^3 = 3 F R / (4 E*)`, `p0 = 3 F / (2 pi a^2)` with `E* = E / (1 - nu^2)`;
/// the contact radius is read off the pressure's second moment (`<r^2> = 2 a^2 / 5` under
/// Hertz's `p0 sqrt(1 - r^2 / a^2)`) and, coarser, off the outermost node in contact. The
/// force is compared with Hertz's `F = 4/3 E* sqrt(R) d^(3/2)` for the approach `d` of the
/// plate less the column's own compression beyond the Hertz field: Boussinesq's on-axis
/// displacement at the held top's depth `H`, `(1 + nu)(3 - 2 nu) F / (2 pi E H)`.
#[test]
fn a_sphere_on_a_flat_follows_hertz() {
    crate::one_solver_thread();
    use mammasim::fe::mesh::generate::{merge_blocks, structured_block};
    const R: f64 = 50.0; // sphere radius, mm
    const L: f64 = 25.0; // half-width of the column, mm
    const H: f64 = 30.0; // height of the column above the pole, mm
    const GRADING: f64 = 1.7; // cells shrink towards the axis and the cap as s^1.7
    const D: f64 = 0.32; // plate travel, mm (Hertz: a = sqrt(R d) = 4 mm)
    const NU: f64 = 0.3;
    let (n, nh) = (20, 12);
    let block = structured_block(n, nh, n, |u, w, v| {
        let (x, z) = (L * u.powf(GRADING), L * v.powf(GRADING));
        let ys = R - (R * R - x * x - z * z).sqrt();
        [x, ys + (H - ys) * w.powf(GRADING), z]
    });
    let mesh = merge_blocks(vec![block], 1e-9);
    let mu = 2.0 * C10;
    let e = 2.0 * mu * (1.0 + NU);
    let e_star = e / (1.0 - NU * NU);
    let mat = Material::new(
        Law::NeoHookean(NeoHookean { c10: C10 }),
        bulk_modulus_from_nu(mu, NU),
        1000.0,
    );
    let on = |k: usize, v: f64| nodes_where(&mesh, move |p| (p[k] - v).abs() < 1e-9);
    let (x0, z0, top) = (on(0, 0.0), on(2, 0.0), on(1, H));
    let bottom = nodes_where(&mesh, |p| {
        (p[1] - (R - (R * R - p[0] * p[0] - p[2] * p[2]).sqrt())).abs() < 1e-9
    });
    // MINI: the plain tet's pressure at the pole is 9 % under Hertz's on this mesh (its
    // constant-strain cells are thin there), MINI's 4 %
    let mut m = Model::new(mesh.clone(), vec![mat], Formulation::Mini);
    m.constraints.push(roller("x0", x0, 0));
    m.constraints.push(roller("z0", z0, 2));
    m.constraints.push(Constraint::fixed("top", top));
    m.plates.push(RigidPlate {
        name: "flat".into(),
        nodes: bottom.clone(),
        point_mm: [0.0, 0.0, 0.0],
        normal: [0.0, 1.0, 0.0],
        travel_mm: [0.0, D, 0.0],
        curve: Default::default(),
        penalty_mn_per_mm: 100.0,
        smoothing_mm: 0.0,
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
    let x = deformed_positions(&mesh.nodes, &sol.displacement);
    // each bottom node's force (mN, along +y onto the body) and distance from the axis (mm)
    let touches: Vec<(f64, f64, usize)> = bottom
        .iter()
        .filter_map(|&v| {
            let c = m.plates[0].node_response(&x[v], 1.0)?;
            Some((-c.residual[1], x[v][0].hypot(x[v][2]), v))
        })
        .collect();
    let quarter: f64 = touches.iter().map(|t| t.0).sum();
    let force = 4.0 * quarter; // mN
    let a_hertz = (3.0 * force * R / (4.0 * e_star)).cbrt();
    let second_moment = touches.iter().map(|t| t.0 * t.1 * t.1).sum::<f64>() / quarter;
    let a_moment = (2.5 * second_moment).sqrt();
    let a_outer = touches.iter().map(|t| t.1).fold(0.0, f64::max);
    // the central node's pressure: its force over a third of its bottom facets' area
    let centre = touches
        .iter()
        .find(|t| t.1 < 1e-9)
        .expect("the pole touches");
    let facets = mammasim::fe::mesh::generate::facets_where(&mesh, |p| {
        (p[1] - (R - (R * R - p[0] * p[0] - p[2] * p[2]).sqrt())).abs() < 1e-9
    });
    let area: f64 = facets
        .iter()
        .filter(|f| f.contains(&centre.2))
        .map(|f| {
            let [a, b, c] = f.map(|v| x[v]);
            0.5 * (b - a).cross(&(c - a)).norm() / 3.0
        })
        .sum();
    let p_centre = centre.0 / area;
    let p0_hertz = 3.0 * force / (2.0 * std::f64::consts::PI * a_hertz * a_hertz);
    let column = (1.0 + NU) * (3.0 - 2.0 * NU) * force / (2.0 * std::f64::consts::PI * e * H);
    let f_hertz = 4.0 / 3.0 * e_star * R.sqrt() * (D + column).powf(1.5);
    println!(
        "Hertz: F {force:.4} mN (Hertz at d + column {:.4} mm: {f_hertz:.4}), a {a_moment:.3} mm \
         from the second moment, {a_outer:.3} outermost node (Hertz {a_hertz:.3}), p0 \
         {p_centre:.4} kPa (Hertz {p0_hertz:.4}), {} nodes touch",
        D + column,
        touches.len()
    );
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(rel(a_moment, a_hertz) < 0.10, "{a_moment} vs {a_hertz}");
    assert!(rel(p_centre, p0_hertz) < 0.10, "{p_centre} vs {p0_hertz}");
    assert!(rel(force, f_hertz) < 0.10, "{force} vs {f_hertz}");
    assert!(a_outer < 1.25 * a_hertz && a_outer > 0.75 * a_hertz);
}
