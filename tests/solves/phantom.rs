//! The two-breast torso phantom (`torso_phantom`): validity, conformity, element quality,
//! volume against an independent quadrature of the analytic shape, named sets, cup sizes, and
//! a gravity static job.

use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim::fe::mesh::generate::{torso_phantom, TorsoGeometry, TorsoPhantom};
use mammasim::fe::mesh::{boundary_faces, quality, Mesh};
use mammasim::fe::solver::Silent;
use mammasim::fe::{solve_static, Constraint, Formulation, Model, StaticOptions};
use std::collections::HashSet;
use std::f64::consts::PI;

fn phantom(edge_mm: f64) -> TorsoPhantom {
    TorsoPhantom {
        edge_mm,
        ..Default::default()
    }
}

// ---- independent quadrature of the analytic shape (see the module docs of `torso`) ----

fn speed(g: &TorsoGeometry, t: f64) -> f64 {
    let (s, c) = t.sin_cos();
    (g.half_width.powi(2) * c * c + g.half_depth.powi(2) * s * s).sqrt()
}

/// Arc length of the skin ellipse from the midline, composite Simpson.
fn arc(g: &TorsoGeometry, theta: f64) -> f64 {
    let n = 2000;
    let h = theta / n as f64;
    let mut sum = speed(g, 0.0) + speed(g, theta);
    for i in 1..n {
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * speed(g, i as f64 * h);
    }
    sum * h / 3.0
}

/// Ellipse angle at arc length `s` by bisection.
fn theta_of(g: &TorsoGeometry, s: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, PI);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if arc(g, mid) < s {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Chest wall: 2 (y_top - y_bottom) (T S - T^2/2 phi(S)), phi = turning angle of the normal.
fn chest_volume(g: &TorsoGeometry) -> f64 {
    let th = theta_of(g, g.arc_extent);
    let phi = (g.half_depth * th.sin()).atan2(g.half_width * th.cos());
    let t = g.thickness;
    2.0 * (g.y_top - g.y_bottom) * (t * g.arc_extent - 0.5 * t * t * phi)
}

/// One breast: int over the base disk of h + kappa h^2 / 2 (the ptosis shear preserves
/// volume); the y integral is done in closed form, the s integral with s = s_c + R sin(psi).
fn breast_volume(g: &TorsoGeometry) -> f64 {
    let (r, h) = (g.base_radius, g.projection);
    let n = 400;
    let dpsi = PI / n as f64;
    let mut sum = 0.0;
    for i in 0..=n {
        let psi = -0.5 * PI + i as f64 * dpsi;
        let a = r * psi.cos();
        let s = g.breast_arc + r * psi.sin();
        let th = theta_of(g, s.abs()) * s.signum();
        let kappa = g.half_width * g.half_depth / speed(g, th).powi(3);
        let f = PI * h * a * a / (2.0 * r) + kappa * (2.0 / 3.0) * (h * h / (r * r)) * a.powi(3);
        let wgt = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sum += wgt * f * r * psi.cos();
    }
    sum * dpsi / 3.0
}

// ---- mesh checks ----

/// Euler characteristic V - E + F - T of the tet complex (1 for a solid without holes); a
/// non-conforming split adds faces and edges and changes it.
fn euler_characteristic(m: &Mesh) -> i64 {
    let mut edges = HashSet::new();
    let mut faces = HashSet::new();
    for t in &m.tets {
        for a in 0..4 {
            for b in a + 1..4 {
                let mut e = [t[a], t[b]];
                e.sort_unstable();
                edges.insert(e);
                for c in b + 1..4 {
                    let mut f = [t[a], t[b], t[c]];
                    f.sort_unstable();
                    faces.insert(f);
                }
            }
        }
    }
    m.n_nodes() as i64 - edges.len() as i64 + faces.len() as i64 - m.n_tets() as i64
}

fn check_mesh(p: &TorsoPhantom) -> (Mesh, f64) {
    let m = torso_phantom(p);
    let g = p.geometry().unwrap();
    m.validate().expect("valid mesh");
    let q = quality(&m);
    assert!(q.min_volume_mm3 > 0.0);
    // Every boundary face is skin, posterior or cut, and the complex is a solid ball.
    let nb = boundary_faces(&m).len();
    let covered: usize = ["skin", "posterior", "cut"]
        .iter()
        .map(|s| m.facet_sets[*s].len())
        .sum();
    assert_eq!(
        nb, covered,
        "boundary faces not on the outer/inner surfaces"
    );
    assert_eq!(euler_characteristic(&m), 1);
    let vb = 2.0 * breast_volume(&g);
    let vc = chest_volume(&g);
    let (mb, mc) = (m.region_volume("breast"), m.region_volume("chestwall"));
    let err = |a: f64, b: f64| 100.0 * (a - b) / b;
    println!(
        "edge {:>4} mm: {:>6} nodes {:>7} tets  min dihedral {:5.2} deg  max dihedral {:6.2} \
         deg  max aspect {:5.2}  volume {:.1} mL vs {:.1} ({:+.3}%)  breasts {:.1} vs {:.1} \
         ({:+.3}%)  chest wall {:.1} vs {:.1} ({:+.3}%)",
        p.edge_mm,
        m.n_nodes(),
        m.n_tets(),
        q.min_dihedral_deg,
        q.max_dihedral_deg,
        q.max_aspect_ratio,
        m.volume() / 1e3,
        (vb + vc) / 1e3,
        err(m.volume(), vb + vc),
        mb / 1e3,
        vb / 1e3,
        err(mb, vb),
        mc / 1e3,
        vc / 1e3,
        err(mc, vc)
    );
    assert!(err(m.volume(), vb + vc).abs() < 1.0);
    (m, q.min_dihedral_deg)
}

#[test]
fn valid_good_quality_and_right_volume_at_30_20_10_mm() {
    crate::one_solver_thread();
    for edge in [30.0, 20.0, 10.0] {
        let (_, min_dihedral) = check_mesh(&phantom(edge));
        assert!(
            min_dihedral > 10.0,
            "edge {edge}: min dihedral {min_dihedral}"
        );
    }
}

#[test]
fn other_sizes_are_valid() {
    crate::one_solver_thread();
    for (band_cm, cup, ptosis) in [(65.0, 'E', 1.0), (100.0, 'A', 0.0), (70.0, 'D', 0.6)] {
        for edge in [30.0, 15.0] {
            let p = TorsoPhantom {
                band_cm,
                cup,
                ptosis,
                edge_mm: edge,
            };
            let (_, min_dihedral) = check_mesh(&p);
            assert!(min_dihedral > 5.0, "{p:?}: min dihedral {min_dihedral}");
        }
    }
}

#[test]
fn named_sets_and_symmetric_nipples() {
    crate::one_solver_thread();
    let m = torso_phantom(&phantom(20.0));
    for name in ["posterior", "skin", "nipple_left", "nipple_right"] {
        assert!(!m.node_sets[name].is_empty(), "node set {name}");
    }
    for name in ["skin", "posterior"] {
        assert!(!m.facet_sets[name].is_empty(), "facet set {name}");
    }
    for name in [
        "L1",
        "T7",
        "LPSIS",
        "RPSIS",
        "clavicle",
        "sternum",
        "upper_pole_left",
        "upper_pole_right",
        "lower_pole_left",
        "lower_pole_right",
        "medial_left",
        "medial_right",
        "lateral_left",
        "lateral_right",
    ] {
        assert!(m.landmarks.contains_key(name), "landmark {name}");
    }
    assert_eq!(m.node_sets["nipple_left"].len(), 1);
    assert_eq!(m.node_sets["nipple_right"].len(), 1);
    let l = m.landmark("nipple_left").unwrap();
    let r = m.landmark("nipple_right").unwrap();
    assert!(l[0] > 0.0);
    assert!((l[0] + r[0]).abs() < 1e-9 && (l[1] - r[1]).abs() < 1e-9);
    assert!((l[2] - r[2]).abs() < 1e-9);
    let g = TorsoPhantom::default().geometry().unwrap();
    let apex = g.nipple_left();
    assert!((0..3).all(|i| (apex[i] - l[i]).abs() < 1e-9));
    // Landmark layout: the nipple is below the upper pole and above the lower pole, medial is
    // nearer the midline than lateral, T7 above L1 on the back, the PSIS lateral of L1.
    let lm = |n: &str| m.landmarks[n];
    assert!(lm("upper_pole_left")[1] > l[1] && lm("lower_pole_left")[1] < l[1]);
    assert!(lm("medial_left")[0] < l[0] && lm("lateral_left")[0] > l[0]);
    assert!(lm("medial_right")[0] > r[0] && lm("lateral_right")[0] < r[0]);
    assert!(lm("T7")[1] > lm("L1")[1] && lm("T7")[2] < 0.0);
    assert!(lm("LPSIS")[0] > 0.0 && lm("RPSIS")[0] < 0.0);
    let l1 = lm("L1");
    let mid = [
        0.5 * (lm("LPSIS")[0] + lm("RPSIS")[0]),
        0.5 * (lm("LPSIS")[1] + lm("RPSIS")[1]),
        0.5 * (lm("LPSIS")[2] + lm("RPSIS")[2]),
    ];
    assert!((0..3).all(|i| (mid[i] - l1[i]).abs() < 1e-9));
    // The posterior set is the whole rib-cage surface: every posterior facet's nodes are in it.
    let post: HashSet<usize> = m.node_sets["posterior"].iter().copied().collect();
    assert!(m.facet_sets["posterior"]
        .iter()
        .all(|f| f.iter().all(|n| post.contains(n))));
    let skin: HashSet<usize> = m.node_sets["skin"].iter().copied().collect();
    assert!(skin.contains(&m.node_sets["nipple_left"][0]));
}

#[test]
fn cup_size_is_monotone() {
    crate::one_solver_thread();
    let v: Vec<f64> = ['A', 'C', 'E']
        .iter()
        .map(|&cup| {
            let p = TorsoPhantom {
                cup,
                ..phantom(20.0)
            };
            let m = torso_phantom(&p);
            let v = m.region_volume("breast") / 2e3;
            let g = p.geometry().unwrap();
            let exact = breast_volume(&g) / 1e3;
            println!(
                "cup {cup}: mesh {v:.1} mL per breast, analytic {exact:.1} mL, table {}",
                g.nominal_volume_ml
            );
            // The cup table is the exact volume of the shape.
            assert!((exact - g.nominal_volume_ml).abs() < 1e-3 * g.nominal_volume_ml);
            v
        })
        .collect();
    assert!(v[0] < v[1] && v[1] < v[2], "{v:?}");
}

#[test]
fn gravity_static_job_converges_on_the_10_mm_phantom() {
    crate::one_solver_thread();
    let mesh = torso_phantom(&phantom(10.0));
    let breast = Material::new(
        Law::NeoHookean(NeoHookean { c10: 0.54 }),
        bulk_modulus_from_nu(1.08, 0.495),
        1000.0,
    );
    let chest = Material::new(
        Law::NeoHookean(NeoHookean { c10: 5.0 }),
        bulk_modulus_from_nu(10.0, 0.495),
        1000.0,
    );
    let mut materials = vec![breast; mesh.regions.len()];
    materials[mesh.region_index("breast").unwrap()] = breast;
    materials[mesh.region_index("chestwall").unwrap()] = chest;
    let posterior = mesh.node_sets["posterior"].clone();
    let (nl, nr) = (
        mesh.node_sets["nipple_left"][0],
        mesh.node_sets["nipple_right"][0],
    );
    let mut model = Model::new(mesh, materials, Formulation::Mini);
    model.gravity_m_s2 = [0.0, -9.81, 0.0];
    model
        .constraints
        .push(Constraint::fixed("posterior", posterior));
    let opts = StaticOptions {
        steps: 2,
        ..Default::default()
    };
    let s = solve_static(&model, &opts, &Silent).expect("gravity job converges");
    let (ul, ur) = (s.displacement[nl], s.displacement[nr]);
    println!(
        "{} tets, {} increments; nipple displacement left {ul:?} right {ur:?} mm",
        model.mesh.n_tets(),
        s.increments
    );
    assert!(ul[1] < -1.0 && ur[1] < -1.0);
    assert!((ul[0] + ur[0]).abs() < 1e-6 * ul[1].abs().max(1.0));
}
