//! The contact patch test: an elastic block pressed by a uniform pressure `p0` onto a much
//! stiffer slab, frictionless, the two meshed independently (non-matching grids). The exact
//! solution is a homogeneous uniaxial compression, so the contact pressure is the same
//! everywhere under the block: the total force `p0 A_0` (a dead load on the top's reference
//! area `A_0`) over the bottom's current area. Pointwise for the block's (finer) bottom as
//! the slave side; in total force for the slab as the slave side and for two passes.

use mammasim_fe::contact::NodeTouch;
use mammasim_fe::load_curve::LoadCurve;
use mammasim_fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim_fe::mesh::generate::{merge_blocks, structured_block};
use mammasim_fe::mesh::{boundary_faces, Mesh};
use mammasim_fe::model::{ContactPair, ContactSurface, SlavePoints, Traction};
use mammasim_fe::solver::Silent;
use mammasim_fe::{solve_static, Constraint, Formulation, Model, StaticOptions};

const P0: f64 = 0.1; // kPa (a 2 % compression of the block)

/// Block `[2, 10]^2 x [0, 6]` (4 x 4 x 3 cells) on slab `[0, 12]^2 x [-3, 0]` (5 x 5 x 2),
/// as two regions with separate nodes. Returns the mesh, the block's node count.
fn block_on_slab() -> (Mesh, usize) {
    let block = merge_blocks(
        vec![structured_block(4, 4, 3, |u, v, w| {
            [2.0 + 8.0 * u, 2.0 + 8.0 * v, 6.0 * w]
        })],
        1e-9,
    );
    let slab = merge_blocks(
        vec![structured_block(5, 5, 2, |u, v, w| {
            [12.0 * u, 12.0 * v, -3.0 + 3.0 * w]
        })],
        1e-9,
    );
    let nb = block.n_nodes();
    let mut mesh = block.clone();
    mesh.nodes.extend(&slab.nodes);
    mesh.tets
        .extend(slab.tets.iter().map(|t| t.map(|n| n + nb)));
    mesh.regions = vec!["block".into(), "slab".into()];
    mesh.tet_region = vec![0; block.n_tets()];
    mesh.tet_region.extend(vec![1; slab.n_tets()]);
    (mesh, nb)
}

fn solve(
    slave_is_block: Option<bool>,
    points: SlavePoints,
) -> (Vec<NodeTouch>, Mesh, usize, Vec<[f64; 3]>) {
    solve_rubbing(slave_is_block, points, Rub::default())
}

/// Friction in a patch test: the Coulomb coefficient and how far the block's top is pushed
/// along x once the load is on (0: not pushed).
#[derive(Debug, Clone, Copy, Default)]
struct Rub {
    mu: f64,
    slide_mm: f64,
    /// The block's Poisson ratio instead of 0.3.
    block_nu: Option<f64>,
    /// The penalty instead of 1000 kPa/mm, and the augmentation's tolerance (0: off).
    penalty: Option<f64>,
    augmentation_tol_mm: f64,
}

/// The pressing load's curve: on over the first 30 % of the path, then held while the top is
/// pushed.
fn press_then_push() -> [LoadCurve; 2] {
    [
        LoadCurve {
            points: vec![[0.0, 0.0], [0.3, 1.0]],
        },
        LoadCurve {
            points: vec![[0.0, 0.0], [0.3, 0.0], [1.0, 1.0]],
        },
    ]
}

fn solve_rubbing(
    slave_is_block: Option<bool>,
    points: SlavePoints,
    rub: Rub,
) -> (Vec<NodeTouch>, Mesh, usize, Vec<[f64; 3]>) {
    let (mesh, nb) = block_on_slab();
    let faces = boundary_faces(&mesh);
    let on = |f: &[usize; 3], block: bool, z: f64| {
        f.iter()
            .all(|&n| (n < nb) == block && (mesh.nodes[n][2] - z).abs() < 1e-9)
    };
    let bottom: Vec<[usize; 3]> = faces
        .iter()
        .map(|f| f.nodes)
        .filter(|f| on(f, true, 0.0))
        .collect();
    let top: Vec<[usize; 3]> = faces
        .iter()
        .map(|f| f.nodes)
        .filter(|f| on(f, false, 0.0))
        .collect();
    let loaded: Vec<[usize; 3]> = faces
        .iter()
        .map(|f| f.nodes)
        .filter(|f| on(f, true, 6.0))
        .collect();
    assert_eq!(bottom.len(), 32);
    assert_eq!(top.len(), 50);
    let soft = Material::new(
        Law::NeoHookean(NeoHookean { c10: 1.0 }),
        bulk_modulus_from_nu(2.0, rub.block_nu.unwrap_or(0.3)),
        1000.0,
    );
    let stiff = Material::new(
        Law::NeoHookean(NeoHookean { c10: 1000.0 }),
        bulk_modulus_from_nu(2000.0, 0.3),
        1000.0,
    );
    let mut model = Model::new(mesh.clone(), vec![soft, stiff], Formulation::Tet4);
    let slab_bottom: Vec<usize> = (nb..mesh.n_nodes())
        .filter(|&n| (mesh.nodes[n][2] + 3.0).abs() < 1e-9)
        .collect();
    model
        .constraints
        .push(Constraint::fixed("slab bottom", slab_bottom));
    // symmetry planes of the block hold its sliding and spinning, not its expansion; a
    // pushed block slides along x, its top held there
    let pushed = rub.slide_mm != 0.0;
    let [press, push] = press_then_push();
    if pushed {
        let top: Vec<usize> = (0..nb)
            .filter(|&n| (mesh.nodes[n][2] - 6.0).abs() < 1e-9)
            .collect();
        model.constraints.push(Constraint {
            name: "top pushed".into(),
            nodes: top,
            components: [true, false, false],
            displacement_mm: [rub.slide_mm, 0.0, 0.0],
            curve: push,
        });
    }
    for (axis, name) in [(0, "x = 6"), (1, "y = 6")] {
        if pushed && axis == 0 {
            continue;
        }
        let nodes: Vec<usize> = (0..nb)
            .filter(|&n| (mesh.nodes[n][axis] - 6.0).abs() < 1e-9)
            .collect();
        let mut c = Constraint::fixed(name, nodes);
        c.components = [axis == 0, axis == 1, false];
        model.constraints.push(c);
    }
    model.tractions.push(Traction {
        name: "top".into(),
        facets: loaded,
        traction_kpa: [0.0, 0.0, -P0],
        curve: if pushed { press } else { LoadCurve::ramp() },
    });
    let (slave, master, two_pass) = match slave_is_block {
        Some(true) => (bottom, top, false),
        Some(false) => (top, bottom, false),
        None => (bottom, top, true),
    };
    model.contacts.push(ContactPair {
        name: "block on slab".into(),
        slave: ContactSurface::Mesh(slave),
        master: ContactSurface::Mesh(master),
        penalty_kpa_per_mm: rub.penalty.unwrap_or(1000.0),
        search_radius_mm: 1.0,
        slave_points: points,
        depth_limit_mm: 1.0,
        smoothing_mm: 0.0,
        two_pass,
        friction: rub.mu,
        augmentation_tol_mm: rub.augmentation_tol_mm,
    });
    let opts = StaticOptions {
        steps: if pushed { 10 } else { 2 },
        ..StaticOptions::default()
    };
    let sol = solve_static(&model, &opts, &Silent).expect("the patch test converges");
    (sol.contact, mesh, nb, sol.displacement)
}

/// The exact contact pressure: the load `p0 A_0` over the block bottom's current area, from
/// its corners (it stays a square).
fn exact_pressure(mesh: &Mesh, nb: usize, u: &[[f64; 3]]) -> f64 {
    let corner = |x: f64, y: f64| {
        (0..nb)
            .find(|&n| {
                let p = mesh.nodes[n];
                (p[0] - x).abs() + (p[1] - y).abs() + p[2].abs() < 1e-9
            })
            .expect("corner node")
    };
    let (a, b) = (corner(2.0, 2.0), corner(10.0, 10.0));
    let side = |k: usize| 8.0 + u[b][k] - u[a][k];
    P0 * 64.0 / (side(0) * side(1))
}

#[test]
fn block_on_slab_carries_uniform_pressure_either_pass() {
    // slave = the block's bottom: the pressure at every slave node
    let (touch, mesh, nb, u) = solve(Some(true), SlavePoints::Nodes);
    let p_exact = exact_pressure(&mesh, nb, &u);
    assert_eq!(touch.len(), 25, "every bottom node of the block touches");
    for t in &touch {
        assert!(t.node < nb);
        let err = (t.pressure_kpa - p_exact).abs() / p_exact;
        assert!(
            err < 0.02,
            "node {}: {} kPa vs {p_exact}",
            t.node,
            t.pressure_kpa
        );
    }
    // the block is compressed uniformly: every top node moved down alike
    let tops: Vec<f64> = (0..nb)
        .filter(|&n| (mesh.nodes[n][2] - 6.0).abs() < 1e-9)
        .map(|n| u[n][2])
        .collect();
    let mean = tops.iter().sum::<f64>() / tops.len() as f64;
    assert!(
        tops.iter().all(|z| (z - mean).abs() < 0.02 * mean.abs()),
        "{tops:?}"
    );

    // slave = the slab's top (the coarser, stiffer side), and both passes: the total force
    // is carried exactly, but node-to-segment contact does not pass the pointwise patch test
    // with the coarse side as slave (measured: 0.095 to 0.149 kPa against 0.099 at the four
    // slab nodes under the block; two passes 0.047 against 0.049 per pass): the block's
    // bottom nodes between the slab's sag. With node-to-segment contact the slave side must
    // be the finer one (the skin against a bra, the block here); facet points lift that
    // (the next test).
    for (label, slave_is_block) in [("slab as slave", Some(false)), ("two passes", None)] {
        let (touch, _, nb, _) = solve(slave_is_block, SlavePoints::Nodes);
        // each touch's force acts on its slave node; the opposite acts on the other side
        let on_block: f64 = touch
            .iter()
            .map(|t| {
                if t.node < nb {
                    t.force_mn[2]
                } else {
                    -t.force_mn[2]
                }
            })
            .sum();
        let expected = P0 * 64.0; // mN on the 8 x 8 mm footprint
        assert!(
            (on_block - expected).abs() < 0.02 * expected,
            "{label}: force on the block {on_block} mN vs {expected}"
        );
    }
}

/// With the contact integrated over the slave facets (3 x 3 points each), the pressure is
/// uniform pointwise whichever side is the slave and with both passes: at every slave node
/// whose facets all lie under the block (the slab's four inner top nodes; the block's nine
/// inner bottom nodes), within 2 % of the exact pressure (half of it per pass with two).
#[test]
fn facet_points_carry_uniform_pressure_for_either_side_and_both_passes() {
    for (label, slave_is_block) in [
        ("block as slave", Some(true)),
        ("slab as slave", Some(false)),
        ("two passes", None),
    ] {
        let (touch, mesh, nb, u) = solve(slave_is_block, SlavePoints::Facets(3));
        let per_pass = if slave_is_block.is_none() { 0.5 } else { 1.0 };
        let p_exact = per_pass * exact_pressure(&mesh, nb, &u);
        // inner nodes: the block's bottom at 4, 6, 8; the slab's top at 4.8, 7.2
        let inner = |n: usize| {
            let p = mesh.nodes[n];
            let ok = |c: f64| {
                if n < nb {
                    (3.0..=9.0).contains(&c)
                } else {
                    (4.0..=8.0).contains(&c)
                }
            };
            ok(p[0]) && ok(p[1])
        };
        let checked: Vec<&NodeTouch> = touch.iter().filter(|t| inner(t.node)).collect();
        let expected_count = match slave_is_block {
            Some(true) => 9,
            Some(false) => 4,
            None => 13,
        };
        assert_eq!(
            checked.len(),
            expected_count,
            "{label}: inner slave nodes in contact"
        );
        for t in checked {
            let err = (t.pressure_kpa - p_exact).abs() / p_exact;
            assert!(
                err < 0.02,
                "{label}: node {}: {} kPa vs {p_exact}",
                t.node,
                t.pressure_kpa
            );
        }
    }
}

/// With Coulomb friction on (mu 0.3) the patch test still holds: a block that does not
/// expand sideways as it is pressed (Poisson 0, so the exact state is uniform with no slip
/// and no friction) carries the same uniform pressure within 2 % at every inner slave node,
/// block or slab as the slave side, and the friction stays far below its limit (what there
/// is holds the finite-strain remnant of the sideways expansion). With two passes the
/// pressure is carried by both, and how it splits between them at a node is set by
/// penetrations of 1e-4 mm that friction's 1e-6 mm shifts move: the two passes' mean
/// pressures add up to the exact one within 2 %, each node within 3 % of its half.
/// (With Poisson 0.3 the slab's friction holds the block's bottom from spreading and the
/// pressure rises toward the rim: 6 % at the inner nodes, physics, not the patch test.)
#[test]
fn friction_keeps_the_patch_test() {
    let rub = Rub {
        mu: 0.3,
        slide_mm: 0.0,
        block_nu: Some(0.0),
        ..Rub::default()
    };
    for (label, slave_is_block) in [
        ("block as slave", Some(true)),
        ("slab as slave", Some(false)),
        ("two passes", None),
    ] {
        let (touch, mesh, nb, u) = solve_rubbing(slave_is_block, SlavePoints::Facets(3), rub);
        let per_pass = if slave_is_block.is_none() { 0.5 } else { 1.0 };
        let p_exact = per_pass * exact_pressure(&mesh, nb, &u);
        let inner = |n: usize| {
            let p = mesh.nodes[n];
            let r = if n < nb { 3.0..=9.0 } else { 4.0..=8.0 };
            r.contains(&p[0]) && r.contains(&p[1])
        };
        let (mut worst, mut shear) = (0.0f64, 0.0f64);
        let mut means = [(0.0, 0); 2];
        for t in touch.iter().filter(|t| inner(t.node)) {
            worst = worst.max((t.pressure_kpa - p_exact).abs() / p_exact);
            shear = shear.max(t.shear_kpa / t.pressure_kpa);
            let m = &mut means[usize::from(t.node >= nb)];
            *m = (m.0 + t.pressure_kpa, m.1 + 1);
        }
        println!(
            "{label}: worst pressure error {:.3} %, largest shear / pressure {shear:.2e}",
            100.0 * worst
        );
        if slave_is_block.is_none() {
            let sum: f64 = means.iter().map(|(p, n)| p / *n as f64).sum();
            assert!(
                (sum - 2.0 * p_exact).abs() < 0.02 * 2.0 * p_exact,
                "{label}: the passes' mean pressures add up to {sum}"
            );
            assert!(worst < 0.03, "{label}: {worst}");
        } else {
            assert!(worst < 0.02, "{label}: {worst}");
        }
        assert!(shear < 0.1 * rub.mu, "{label}: spurious friction {shear}");
    }
}

/// The block pushed 0.5 mm along the slab under the pressing load (mu 0.3): the whole
/// bottom slides, so at every slave node the friction traction is mu times the pressure
/// (Coulomb's law in slip) within 2 %, opposing the sliding, and the push's reaction is mu
/// times the pressing force.
#[test]
fn a_pushed_block_slides_with_coulomb_friction() {
    let mu = 0.3;
    let rub = Rub {
        mu,
        slide_mm: 0.5,
        block_nu: None,
        ..Rub::default()
    };
    for (label, slave_is_block) in [("block as slave", Some(true)), ("two passes", None)] {
        let (touch, _, nb, u) = solve_rubbing(slave_is_block, SlavePoints::Facets(3), rub);
        // the block slid: its bottom moved along x by most of the push
        let on_block: Vec<&NodeTouch> = touch.iter().filter(|t| t.node < nb).collect();
        assert!(!on_block.is_empty());
        let slid = on_block
            .iter()
            .map(|t| u[t.node][0])
            .fold(f64::INFINITY, f64::min);
        assert!(slid > 0.3, "{label}: the bottom slid only {slid} mm");
        let (mut normal, mut tangential) = (0.0, 0.0);
        let mut worst = 0.0f64;
        for t in &on_block {
            if t.pressure_kpa > 0.2 * P0 {
                worst = worst.max((t.shear_kpa / t.pressure_kpa - mu).abs() / mu);
            }
            normal += t.force_mn[2];
            tangential += t.force_mn[0];
        }
        // the slab's slave nodes (two passes) push back on the block
        for t in touch.iter().filter(|t| t.node >= nb) {
            normal -= t.force_mn[2];
            tangential -= t.force_mn[0];
        }
        println!(
            "{label}: shear / pressure within {:.3} % of mu; friction {tangential:.4} mN \
             on a normal force {normal:.4} mN",
            100.0 * worst
        );
        assert!(
            worst < 0.02,
            "{label}: shear over pressure off mu by {worst}"
        );
        assert!(tangential < 0.0, "friction opposes the sliding");
        assert!(
            (-tangential / normal - mu).abs() < 0.02 * mu,
            "{label}: {tangential} / {normal}"
        );
        assert!((normal - P0 * 64.0).abs() < 0.02 * P0 * 64.0);
    }
}

/// The augmented Lagrangian: with a soft penalty (1 kPa/mm, so the 0.1 kPa pressure sinks the
/// block 0.1 mm into the slab), Uzawa updates at full load take the penetration below the
/// tolerance at every slave node while the pressure stays the exact, uniform one.
#[test]
fn augmented_contact_keeps_the_patch_and_takes_the_penetration_away() {
    let soft = Rub {
        penalty: Some(1.0),
        ..Rub::default()
    };
    let deepest = |touch: &[NodeTouch]| touch.iter().map(|t| t.penetration_mm).fold(0.0, f64::max);
    let (penalty_only, ..) = solve_rubbing(Some(true), SlavePoints::Nodes, soft);
    let before = deepest(&penalty_only);
    assert!(
        before > 0.05,
        "the soft penalty lets the block sink: {before} mm"
    );
    let tol = 1e-4;
    let (touch, mesh, nb, u) = solve_rubbing(
        Some(true),
        SlavePoints::Nodes,
        Rub {
            augmentation_tol_mm: tol,
            ..soft
        },
    );
    let p_exact = exact_pressure(&mesh, nb, &u);
    assert_eq!(touch.len(), 25, "every bottom node of the block touches");
    let after = deepest(&touch);
    let worst = touch
        .iter()
        .map(|t| (t.pressure_kpa - p_exact).abs() / p_exact)
        .fold(0.0, f64::max);
    println!(
        "augmented patch: penetration {before:.4} -> {after:.2e} mm, pressure within {:.3} % of {p_exact:.5} kPa",
        100.0 * worst
    );
    assert!(after <= tol, "penetration {after} mm after augmentation");
    assert!(worst < 0.02, "pressure off by {:.2} %", 100.0 * worst);
}
