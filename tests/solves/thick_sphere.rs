//! Thick-walled sphere (A = 10 mm, B = 20 mm, neo-Hookean mu = 1 kPa, nu = 0.499) under
//! internal follower pressure, one octant with symmetry planes.
//!
//! Closed form (incompressible neo-Hookean, W = mu/2 (I1 - 3)): a material sphere of radius R
//! moves to r with r^3 - R^3 = a^3 - A^3, radial stretch l_r = R^2 / r^2, hoop stretch
//! l = r / R. Radial equilibrium d sigma_rr / dr + 2 (sigma_rr - sigma_tt) / r = 0 with
//! sigma_rr - sigma_tt = mu (l^-4 - l^2) and sigma_rr(a) = -P, sigma_rr(b) = 0 gives
//! P = int_a^b 2 mu (l^2 - l^-4) / r dr. Substituting l(r) (dl/dr = (1 - l^3) / (r l^... ))
//! turns this into P / mu = [2 / l + 1 / (2 l^4)] from l = l_a to l_b, with
//! l_b^3 = 1 + (l_a^3 - 1) (A / B)^3 (shared/reference/benchmarks.json). Integrated here
//! numerically as well, to check the antiderivative.

#![allow(clippy::needless_range_loop)]

use mammasim::fe::cavity::Cavity;
use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim::fe::mesh::generate::sphere_shell_octant;
use mammasim::fe::solver::Observer;
use mammasim::fe::{solve_static, Constraint, Formulation, Model, Pressure, StaticOptions};

const A: f64 = 10.0;
const B: f64 = 20.0;

/// P / mu as a function of the inner stretch.
fn closed_form(la: f64) -> f64 {
    let lb = (1.0 + (la.powi(3) - 1.0) * (A / B).powi(3)).cbrt();
    let f = |l: f64| 2.0 / l + 1.0 / (2.0 * l.powi(4));
    f(lb) - f(la)
}

/// The same by direct quadrature of the equilibrium integral, as a check of the formula.
fn by_quadrature(la: f64) -> f64 {
    let a = la * A;
    let b = (B.powi(3) + a.powi(3) - A.powi(3)).cbrt();
    let n = 20000;
    let mut s = 0.0;
    for i in 0..n {
        let r = a + (b - a) * (i as f64 + 0.5) / n as f64;
        let big_r = (r.powi(3) - a.powi(3) + A.powi(3)).cbrt();
        let l = r / big_r;
        s += 2.0 * (l * l - l.powi(-4)) / r * (b - a) / n as f64;
    }
    s
}

#[test]
fn closed_form_matches_published_checks_and_quadrature() {
    crate::one_solver_thread();
    for (la, p) in [(1.2, 0.480), (1.5, 0.755), (2.0, 0.807), (3.0, 0.635)] {
        assert!(
            (closed_form(la) - p).abs() < 6e-4,
            "{la}: {}",
            closed_form(la)
        );
        assert!((by_quadrature(la) - closed_form(la)).abs() < 1e-6);
    }
}

/// Inverse of the closed form on the rising branch: inner stretch for P / mu.
fn stretch_for(p: f64) -> f64 {
    let (mut lo, mut hi) = (1.0, 1.9);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if closed_form(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Records the mean deformed inner radius after every accepted increment.
struct Recorder<'a> {
    nodes: &'a [[f64; 3]],
    inner: &'a [usize],
    history: std::sync::Mutex<Vec<(f64, f64)>>,
}

impl Observer for Recorder<'_> {
    fn increment_converged(&self, t: f64, x: &[f64]) {
        let mean_r = self
            .inner
            .iter()
            .map(|&n| {
                let p = self.nodes[n];
                (0..3)
                    .map(|k| (p[k] + x[3 * n + k]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .sum::<f64>()
            / self.inner.len() as f64;
        self.history.lock().unwrap().push((t, mean_r));
    }
}

/// The sphere's octant (8 x 8 cells, MINI, neo-Hookean `mu`, nu = 0.499) on its three
/// symmetry planes, unloaded.
fn octant_model(mu: f64) -> (mammasim::fe::mesh::Mesh, Model) {
    let mesh = sphere_shell_octant(A, B, 8, 8);
    let mat = Material::new(
        Law::NeoHookean(NeoHookean { c10: 0.5 * mu }),
        bulk_modulus_from_nu(mu, 0.499),
        0.0,
    );
    let mut model = Model::new(mesh.clone(), vec![mat], Formulation::Mini);
    for (name, axis) in [("x0", 0), ("y0", 1), ("z0", 2)] {
        let mut c = Constraint::fixed(name, mesh.node_sets[name].clone());
        c.components = [axis == 0, axis == 1, axis == 2];
        model.constraints.push(c);
    }
    (mesh, model)
}

#[test]
fn inner_radius_follows_the_closed_form_up_to_stretch_1_5() {
    crate::one_solver_thread();
    let mu = 1.0;
    let (mesh, mut model) = octant_model(mu);
    let p_max = closed_form(1.5) * mu;
    model.pressures.push(Pressure {
        name: "inner".into(),
        facets: mesh.facet_sets["inner"].clone(),
        pressure_kpa: p_max,
        curve: Default::default(),
    });
    let rec = Recorder {
        nodes: &mesh.nodes,
        inner: &mesh.node_sets["inner"],
        history: Default::default(),
    };
    let sol = solve_static(
        &model,
        &StaticOptions {
            steps: 10,
            ..Default::default()
        },
        &rec,
    )
    .expect("sphere converges");
    println!("{:?}", sol.timings);
    let history = rec.history.into_inner().unwrap();
    assert!(history.len() >= 10);
    let mut worst = 0.0f64;
    for (t, a) in history {
        let p = p_max * t;
        let exact = stretch_for(p / mu) * A;
        let rel = (a - exact).abs() / exact;
        println!(
            "P/mu = {:.4}: a = {a:.4} mm, closed form {exact:.4} mm, error {:.3}%",
            p / mu,
            100.0 * rel
        );
        worst = worst.max(rel);
    }
    assert!(
        worst < 0.01,
        "inner radius within 1% of the closed form (worst {worst})"
    );
}

/// Records the cavity pressure (the last unknown) after every accepted increment.
struct PressureRecorder(std::sync::Mutex<Vec<(f64, f64)>>);

impl Observer for PressureRecorder {
    fn increment_converged(&self, t: f64, x: &[f64]) {
        if let Some(&p) = x.last() {
            self.0.lock().unwrap().push((t, p));
        }
    }
}

/// The same sphere inflated by volume instead of pressure (crates/fe/src/cavity.rs): the
/// cavity's volume is prescribed up to a stretch of 2.2 of its radius, past the pressure's
/// maximum (near 1.9 here), where pressure control cannot go, and the pressure the solve finds
/// follows the closed form within 2 %.
#[test]
fn a_volume_controlled_cavity_follows_the_closed_form_past_the_pressure_maximum() {
    crate::one_solver_thread();
    let mu = 1.0;
    let (mesh, mut model) = octant_model(mu);
    // the wall oriented out of the cavity; the symmetry planes meet at the apex, the centre
    let wall: Vec<[usize; 3]> = mesh.facet_sets["inner"]
        .iter()
        .map(|f| [f[0], f[2], f[1]])
        .collect();
    let stretch: f64 = 2.2;
    let mut cavity = Cavity::closed("cavity", wall, &mesh.nodes, 0.0);
    cavity.apex_mm = [0.0; 3];
    let v0 = cavity.volume(|n| mesh.nodes[n].into());
    let exact_octant = std::f64::consts::PI * A.powi(3) / 6.0;
    assert!(
        (v0 - exact_octant).abs() < 0.03 * exact_octant,
        "{v0} vs {exact_octant}"
    );
    cavity.target_mm3 = v0 * stretch.powi(3);
    model.cavities.push(cavity);
    let rec = PressureRecorder(Default::default());
    let sol = solve_static(
        &model,
        &StaticOptions {
            steps: 24,
            ..Default::default()
        },
        &rec,
    )
    .expect("the volume-controlled sphere converges");
    let state = &sol.cavities[0];
    assert!(
        (state.volume_mm3 - state.target_mm3).abs() < 1e-6 * state.target_mm3,
        "{state:?}"
    );
    let history = rec.0.into_inner().unwrap();
    assert!(history.len() >= 24);
    let mut worst = 0.0f64;
    let mut peak = (0.0, 0.0);
    for &(t, p) in &history {
        // the stretch of the faceted cavity's volume, as the closed form's of the sphere's
        let l = (1.0 + (stretch.powi(3) - 1.0) * t).cbrt();
        let exact = closed_form(l) * mu;
        let rel = (p - exact).abs() / exact;
        println!(
            "stretch {l:.3}: p = {p:.4} kPa, closed form {exact:.4} kPa, error {:.2}%",
            100.0 * rel
        );
        worst = worst.max(rel);
        if p > peak.1 {
            peak = (l, p);
        }
    }
    assert!(
        worst < 0.02,
        "cavity pressure within 2% of the closed form (worst {worst})"
    );
    // the solve went over the top: the last pressure is below the largest
    let last = history.last().unwrap().1;
    assert!(
        peak.0 < 2.1 && last < peak.1,
        "the pressure passed its maximum ({peak:?}, last {last})"
    );
    println!(
        "peak {:.4} kPa at stretch {:.3}; {} Newton iterations in {} increments",
        peak.1, peak.0, sol.newton_iterations, sol.increments
    );
}
