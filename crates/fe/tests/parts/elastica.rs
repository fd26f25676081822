//! The large-deflection cantilever (Euler's elastica): a straight wire clamped at one end and
//! loaded at the other by a dead force `P` normal to its axis. With `k = P L^2 / EI` the
//! inextensible, shear-rigid solution follows `theta'' = -k cos(theta)` on `s in [0, 1]`,
//! `theta(0) = 0`, `theta'(1) = 0`; the tip sits at `(int cos theta, int sin theta) L`.
//! The reference is that boundary-value problem solved by shooting with RK4 (checked
//! against Mattiasson's 1981 table); the beam is seed 001's under-wire (3 mm steel), 20
//! elements, solved by Newton with the element's exact tangent. Tip within 1 % of `L`.

use mammasim_fe::element::beam::{beam, BeamGeometry, BeamSection, NDOF};
use nalgebra::{DMatrix, DVector};

/// `(x_tip, -y_tip) / L` of the elastica for load parameter `k` (the deflection positive).
fn elastica_tip(k: f64) -> (f64, f64) {
    let n = 20_000;
    let h = 1.0 / n as f64;
    // state (theta, theta', x, y); theta'' = -k cos(theta)
    let run = |m: f64| {
        let f = |s: [f64; 4]| [s[1], -k * s[0].cos(), s[0].cos(), s[0].sin()];
        let mut y = [0.0, m, 0.0, 0.0];
        for _ in 0..n {
            let k1 = f(y);
            let k2 = f(std::array::from_fn(|i| y[i] + 0.5 * h * k1[i]));
            let k3 = f(std::array::from_fn(|i| y[i] + 0.5 * h * k2[i]));
            let k4 = f(std::array::from_fn(|i| y[i] + h * k3[i]));
            y = std::array::from_fn(|i| {
                y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        y
    };
    // theta'(1) as a function of the root curvature m: bisection on [0, k]
    let (mut lo, mut hi) = (0.0, k);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if run(mid)[1] > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let y = run(0.5 * (lo + hi));
    (y[2], y[3])
}

/// Tip `(x, y) / L` of the discretized cantilever under `P = k EI / L^2` along -y.
fn beam_tip(k: f64, n_el: usize) -> (f64, f64) {
    let l = 100.0;
    let section = BeamSection::circular(3.0, 2e8, 0.3);
    let p = k * section.ei3 / (l * l);
    let h = l / n_el as f64;
    let geom = BeamGeometry::new([0.0; 3], [h, 0.0, 0.0], [0.0, 1.0, 0.0]).unwrap();
    let n_nodes = n_el + 1;
    // unknowns: per node position then rotation vector; node 0 clamped
    let mut q = vec![0.0; 6 * n_nodes];
    for i in 0..n_nodes {
        q[6 * i] = i as f64 * h;
    }
    let free: Vec<usize> = (6..6 * n_nodes).collect();
    let steps = 10;
    for step in 1..=steps {
        let load = p * step as f64 / steps as f64;
        for it in 0..40 {
            let mut r = DVector::<f64>::zeros(6 * n_nodes);
            let mut kk = DMatrix::<f64>::zeros(6 * n_nodes, 6 * n_nodes);
            for e in 0..n_el {
                let qe: [f64; NDOF] = std::array::from_fn(|j| q[6 * e + j]);
                let (_, re, ke) = beam(&geom, &section, &qe);
                for a in 0..NDOF {
                    r[6 * e + a] += re[a];
                    for b in 0..NDOF {
                        kk[(6 * e + a, 6 * e + b)] += ke[a][b];
                    }
                }
            }
            // the dead tip force along -y: residual = internal - external
            r[6 * n_el + 1] += load;
            let rf = DVector::from_iterator(free.len(), free.iter().map(|&d| r[d]));
            if rf.norm() < 1e-9 * p.max(1.0) {
                break;
            }
            assert!(
                it < 39,
                "Newton did not converge at step {step} (|r| = {:e})",
                rf.norm()
            );
            let kf = DMatrix::from_fn(free.len(), free.len(), |i, j| kk[(free[i], free[j])]);
            let dq = kf.lu().solve(&(-rf)).expect("nonsingular tangent");
            for (i, &d) in free.iter().enumerate() {
                q[d] += dq[i];
            }
        }
    }
    (q[6 * n_el] / l, q[6 * n_el + 1] / l)
}

#[test]
fn cantilever_tip_follows_the_elastica() {
    // Mattiasson (1981), Table 1: k -> tip deflection / L (and at k = 1 the shortening
    // u / L = 0.05643)
    for (k, v_pub) in [(1.0, 0.30172), (3.0, 0.60325), (10.0, 0.81061)] {
        let (xe, ye) = elastica_tip(k);
        assert!(
            (ye - v_pub).abs() < 2e-5 && (k != 1.0 || (1.0 - xe - 0.05643).abs() < 2e-5),
            "the shooting reference agrees with the published table: {xe} {ye}"
        );
        let (xb, yb) = beam_tip(k, 20);
        println!(
            "elastica k = {k}: tip ({xe:.5}, {:.5}) L, beam ({xb:.5}, {yb:.5}) L",
            -ye
        );
        let err = ((xb - xe).powi(2) + (yb + ye).powi(2)).sqrt();
        assert!(err < 0.01, "k = {k}: tip off by {:.3} % of L", 100.0 * err);
    }
}

/// The same cantilever as a beam part of a model, solved by the static solver (load steps,
/// Newton, the sparse factorization): the assembled system reaches the same tip.
#[test]
fn the_static_solver_bends_a_beam_part_alike() {
    use mammasim_fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
    use mammasim_fe::mesh::generate::box_mesh;
    use mammasim_fe::model::{BeamPart, NodeRef, PointLoad};
    use mammasim_fe::solver::Silent;
    use mammasim_fe::{solve_static, Constraint, Formulation, Model, StaticOptions};

    let (l, n_el, k) = (100.0, 20, 3.0);
    let section = BeamSection::circular(3.0, 2e8, 0.3);
    // a held block stands in for the body the wire is not attached to here
    let block = box_mesh(1.0, 1.0, 1.0, [1, 1, 1]);
    let all: Vec<usize> = (0..block.n_nodes()).collect();
    let soft = Material::new(
        Law::NeoHookean(NeoHookean { c10: 1.0 }),
        bulk_modulus_from_nu(2.0, 0.3),
        1000.0,
    );
    let mut model = Model::new(block, vec![soft], Formulation::Tet4);
    model.constraints.push(Constraint::fixed("block", all));
    model.beams.push(BeamPart {
        name: "wire".into(),
        nodes: (0..=n_el)
            .map(|i| [10.0 + l * i as f64 / n_el as f64, 0.0, 0.0])
            .collect(),
        elements: (0..n_el).map(|e| [e, e + 1]).collect(),
        section,
        up: [0.0, 1.0, 0.0],
        fixed: vec![0],
        tied: Vec::new(),
    });
    model.point_loads.push(PointLoad {
        name: "tip".into(),
        node: NodeRef::Beam {
            part: 0,
            node: n_el,
        },
        force_mn: [0.0, -k * section.ei3 / (l * l), 0.0],
        curve: Default::default(),
    });
    let sol = solve_static(
        &model,
        &StaticOptions {
            steps: 10,
            ..Default::default()
        },
        &Silent,
    )
    .expect("the cantilever converges");
    let (u, _) = sol.beam_state[0][n_el];
    let (xe, ye) = elastica_tip(k);
    let (xb, yb) = (1.0 + u[0] / l, u[1] / l);
    println!(
        "assembled k = {k}: tip ({xb:.5}, {yb:.5}) L, elastica ({xe:.5}, {:.5}) L",
        -ye
    );
    let err = ((xb - xe).powi(2) + (yb + ye).powi(2)).sqrt();
    assert!(err < 0.01, "tip off by {:.3} % of L", 100.0 * err);
    // statics: the first element's mid-section carries the moment of the dead tip force about
    // it, P times the horizontal lever arm from its middle to the tip
    let p = k * section.ei3 / (l * l);
    let h = l / n_el as f64;
    let (u1, _) = sol.beam_state[0][1];
    let arm = (l + u[0]) - 0.5 * (h + u1[0]);
    let m = sol.beam_forces[0].moment_mn_mm[2].abs();
    assert!(
        (m - p * arm).abs() < 5e-3 * p * arm,
        "root moment {m} vs {}",
        p * arm
    );
}
