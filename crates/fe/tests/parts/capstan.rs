//! A pre-tensioned band over a rigid cylinder (the capstan problem). Frictionless, a band of
//! membrane force `N` (per unit width) wrapped on a cylinder of radius `R` presses on it
//! with `p = N / R` (`= T / (R w)` for the band's tension `T` and width `w`), uniform along
//! the wrap. With Coulomb friction `mu` and one end pulled until the band slides over the
//! whole wrap, the tension falls from the pulled end to the held one as `exp(mu theta)`.
//!
//! The band is a fabric membrane part (seed 001's strap: 0.75 mm, 1318 kPa, nu 0.34), 15 mm
//! wide, laid over the top half of a 50 mm cylinder and down both sides, its ends held; a 5 %
//! pre-stretch along its length tensions it. The cylinder is a tet mesh whose every node is
//! held (rigid), its outer surface the master side of a node-to-segment contact pair; the
//! pulled end is tied to a small rigid handle moved down.

use mammasim_fe::load_curve::LoadCurve;
use mammasim_fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim_fe::mesh::generate::{facets_where, merge_blocks, structured_block};
use mammasim_fe::model::{ContactPair, ContactSurface, Fabric, MembranePart, NodeRef};
use mammasim_fe::solver::Silent;
use mammasim_fe::{solve_static, Constraint, Formulation, Model, StaticOptions};
use std::f64::consts::PI;

const R: f64 = 50.0;
const WIDTH: f64 = 15.0;
const DROP: f64 = 20.0;

/// The band's centre line as (position in the x–z plane, unit tangent), from the right end
/// up, over the top, down to the left end: `n_side` segments per straight part, `n_arc` over
/// the half circle.
fn band_line(n_side: usize, n_arc: usize) -> Vec<([f64; 2], [f64; 2])> {
    let mut line = Vec::new();
    for i in 0..n_side {
        let z = -DROP + DROP * i as f64 / n_side as f64;
        line.push(([R, z], [0.0, 1.0]));
    }
    for i in 0..=n_arc {
        let th = PI * i as f64 / n_arc as f64;
        line.push(([R * th.cos(), R * th.sin()], [-th.sin(), th.cos()]));
    }
    for i in 1..=n_side {
        let z = -DROP * i as f64 / n_side as f64;
        line.push(([-R, z], [0.0, -1.0]));
    }
    line
}

/// The band over the rigid cylinder: the model and the band's reference nodes; `mu` the
/// Coulomb coefficient. Both ends are held; with `pull` the right one, once the
/// pre-stretch is on (`t = 0.3`), is pulled down by that many mm (at `t = 1`): it is tied
/// to a small rigid handle whose nodes move so.
fn band_model(mu: f64, pull: Option<f64>) -> (Model, Vec<[f64; 3]>) {
    // the rigid cylinder: a half annulus of 1-degree facets from -20.5 to 199.5 degrees (the
    // band's nodes, every 3 degrees, sit over facet middles, not on their ridges); the
    // handle: a 2 x 15 x 2 mm block whose inner edge holds the band's right end
    let cyl = merge_blocks(
        vec![
            structured_block(220, 1, 3, |u, v, w| {
                let th = (-20.5 + 220.0 * u) * PI / 180.0;
                let r = R - 4.0 + 4.0 * v;
                [r * th.cos(), -15.0 + 30.0 * w, r * th.sin()]
            }),
            structured_block(1, 2, 1, |u, v, w| {
                [R + 2.0 * u, WIDTH * (v - 0.5), -DROP - 2.0 * w]
            }),
        ],
        1e-9,
    );
    let on_handle = |p: [f64; 3]| p[2] < -DROP + 1e-9;
    let outer = facets_where(&cyl, |p| (p[0].hypot(p[2]) - R).abs() < 1e-6);
    assert!(!outer.is_empty());
    let (handle, all): (Vec<usize>, Vec<usize>) =
        (0..cyl.n_nodes()).partition(|&n| on_handle(cyl.nodes[n]));
    let handle_at = |p: [f64; 3]| {
        handle
            .iter()
            .copied()
            .find(|&n| (0..3).all(|k| (cyl.nodes[n][k] - p[k]).abs() < 1e-9))
            .expect("a handle node under the band's end")
    };
    // the band: 3 nodes across, 3-degree segments over the arc
    let line = band_line(8, 60);
    let across = [-WIDTH / 2.0, 0.0, WIDTH / 2.0];
    let mut nodes = Vec::new();
    for (p, _) in &line {
        for &y in &across {
            nodes.push([p[0], y, p[1]]);
        }
    }
    let id = |s: usize, j: usize| 3 * s + j;
    let mut triangles = Vec::new();
    let mut directions = Vec::new();
    for s in 0..line.len() - 1 {
        let t = line[s].1;
        let tn = line[s + 1].1;
        let d = [(t[0] + tn[0]) / 2.0, 0.0, (t[1] + tn[1]) / 2.0];
        for j in 0..2 {
            triangles.push([id(s, j), id(s + 1, j), id(s + 1, j + 1)]);
            triangles.push([id(s, j), id(s + 1, j + 1), id(s, j + 1)]);
            directions.extend([d, d]);
        }
    }
    let last = line.len() - 1;
    // the left end (the line's last row) is held; the right (its first) is tied to the
    // handle
    let fixed = vec![id(last, 0), id(last, 1), id(last, 2)];
    let tied: Vec<(usize, NodeRef)> = (0..3)
        .map(|j| (id(0, j), NodeRef::Mesh(handle_at(nodes[id(0, j)]))))
        .collect();
    let fabric = Fabric {
        young_kpa: 1318.0,
        poisson: 0.34,
        thickness_mm: 0.75,
        polynomial_kpa: None,
    };
    let stiff = Material::new(
        Law::NeoHookean(NeoHookean { c10: 1e4 }),
        bulk_modulus_from_nu(2e4, 0.3),
        1000.0,
    );
    let mut model = Model::new(cyl, vec![stiff], Formulation::Tet4);
    model.constraints.push(Constraint::fixed("cylinder", all));
    model.constraints.push(Constraint {
        name: "handle".into(),
        nodes: handle,
        components: [true; 3],
        displacement_mm: [0.0, 0.0, -pull.unwrap_or(0.0)],
        curve: LoadCurve {
            points: vec![[0.0, 0.0], [0.3, 0.0], [1.0, 1.0]],
        },
    });
    model.membranes.push(MembranePart {
        name: "band".into(),
        nodes: nodes.clone(),
        triangles,
        fabric,
        pre_stretch: 1.05,
        pre_stretch_directions: directions,
        pre_stretch_curve: if pull.is_some() {
            LoadCurve {
                points: vec![[0.0, 0.0], [0.3, 1.0]],
            }
        } else {
            LoadCurve::ramp()
        },
        fixed,
        tied,
        bending: false,
    });
    model.contacts.push(ContactPair {
        name: "band on cylinder".into(),
        slave: ContactSurface::Membrane(0),
        master: ContactSurface::Mesh(outer),
        penalty_kpa_per_mm: 1000.0,
        search_radius_mm: if pull.is_some() { 20.0 } else { 3.0 },
        slave_points: mammasim_fe::model::SlavePoints::Nodes,
        depth_limit_mm: 3.0,
        smoothing_mm: 0.0,
        two_pass: false,
        friction: mu,
        augmentation_tol_mm: 0.0,
    });
    (model, nodes)
}

/// Mean membrane force along the band (N/m) over its triangles whose centroid passes `keep`.
fn band_force(
    model: &Model,
    nodes: &[[f64; 3]],
    fabric: &[mammasim_fe::fabric::TriangleStress],
    keep: impl Fn([f64; 3]) -> bool,
) -> Vec<f64> {
    model.membranes[0]
        .triangles
        .iter()
        .zip(fabric)
        .filter(|(t, _)| {
            keep(t.iter().map(|&n| nodes[n]).fold([0.0; 3], |a, p| {
                [a[0] + p[0] / 3.0, a[1] + p[1] / 3.0, a[2] + p[2] / 3.0]
            }))
        })
        .map(|(_, s)| s.force_n_per_m[0])
        .collect()
}

#[test]
fn band_on_cylinder_presses_with_tension_over_radius() {
    let (model, nodes) = band_model(0.0, None);
    let opts = StaticOptions {
        steps: 4,
        ..StaticOptions::default()
    };
    let sol = solve_static(&model, &opts, &Silent).expect("the band settles on the cylinder");
    // the band's membrane force along its length over the middle of the wrap
    let n_arc_tri = band_force(&model, &nodes, &sol.fabric, |c| {
        let th = c[2].atan2(c[0]).to_degrees();
        c[2] > 0.0 && (30.0..150.0).contains(&th)
    });
    let n_mean = n_arc_tri.iter().sum::<f64>() / n_arc_tri.len() as f64;
    let spread = n_arc_tri
        .iter()
        .map(|n| (n - n_mean).abs())
        .fold(0.0, f64::max)
        / n_mean;
    println!(
        "capstan: tension spread over the wrap {:.2} %",
        100.0 * spread
    );
    assert!(
        spread < 0.02,
        "frictionless: the tension is uniform ({spread:.4})"
    );
    let p_exact = n_mean / R; // mN/mm / mm = kPa
    let mut pressures = Vec::new();
    for t in &sol.contact {
        let p = nodes[t.node - model.mesh.n_nodes()];
        let th = p[2].atan2(p[0]).to_degrees();
        if p[2] > 0.0 && (30.0..150.0).contains(&th) && p[1].abs() < 1.0 {
            pressures.push(t.pressure_kpa);
        }
    }
    assert!(
        pressures.len() > 30,
        "the middle of the wrap touches ({})",
        pressures.len()
    );
    let mean = pressures.iter().sum::<f64>() / pressures.len() as f64;
    println!(
        "capstan: N = {n_mean:.3} N/m, N/R = {p_exact:.5} kPa, mean contact pressure \
         {mean:.5} kPa over {} nodes",
        pressures.len()
    );
    for p in &pressures {
        assert!(
            (p - p_exact).abs() < 0.03 * p_exact,
            "contact pressure {p} kPa vs N/R = {p_exact} kPa"
        );
    }
}

/// The capstan equation: the pre-stretched band's right end pulled down 12 mm over a rigid
/// cylinder with Coulomb friction (mu 0.2), its left end held. Once the whole wrap slides,
/// the tension falls along the half turn as `T_1 / T_0 = exp(mu pi)` (1.874): measured
/// between the band's two straight, free-hanging parts, within 5 %.
#[test]
fn a_band_sliding_on_a_cylinder_follows_the_capstan_equation() {
    let mu = 0.2;
    let (model, nodes) = band_model(mu, Some(12.0));
    let opts = StaticOptions {
        steps: 20,
        ..StaticOptions::default()
    };
    let sol = solve_static(&model, &opts, &Silent).expect("the band slides on the cylinder");
    let hanging = |right: bool| {
        let f = band_force(&model, &nodes, &sol.fabric, |c| {
            c[2] < -2.0 && (c[0] > 0.0) == right
        });
        f.iter().sum::<f64>() / f.len() as f64
    };
    let (t1, t0) = (hanging(true), hanging(false));
    let ratio = t1 / t0;
    let exact = (mu * PI).exp();
    println!(
        "capstan with friction: N = {t1:.3} N/m pulled, {t0:.3} N/m held, ratio {ratio:.4} \
         vs exp(mu pi) = {exact:.4}"
    );
    assert!(
        (ratio - exact).abs() < 0.05 * exact,
        "tension ratio {ratio} vs exp(mu theta) {exact}"
    );
}
