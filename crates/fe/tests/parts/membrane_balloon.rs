//! Inflated spherical balloons against their closed forms: a St. Venant–Kirchhoff fabric and
//! an incompressible N = 2 polynomial sheet (seed 003's skin).
//!
//! A sphere of radius `R0` and thickness `t` inflated to radius `r = lambda R0` stretches
//! equibiaxially, `E = (lambda^2 - 1) / 2`, `S = E_y E / (1 - nu)` (plane stress), and carries
//! the membrane force `S t` per unit current length, so Laplace's law `p = 2 (S t) / r` gives
//!
//! ```text
//! p(lambda) = E_y t (lambda^2 - 1) / ((1 - nu) lambda R0)
//! ```
//!
//! The test meshes the sphere with flat membrane triangles (an icosphere), loads it with the
//! follower pressure of `fe::loads`, solves by Newton with the element's tangent, and compares
//! the mean radius with the closed form's at three pressures (within 2 %).

use mammasim_fe::element::membrane::{membrane, Fabric, MembraneGeometry, NDOF};
use mammasim_fe::element::ElementOutput;
use mammasim_fe::loads::follower_pressure;
use nalgebra::{DMatrix, DVector, Vector3};

/// An icosphere of radius `r`: the icosahedron subdivided `levels` times, projected.
fn icosphere(r: f64, levels: usize) -> (Vec<Vector3<f64>>, Vec<[usize; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut nodes: Vec<Vector3<f64>> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| Vector3::from(*p).normalize())
    .collect();
    let mut tris: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid = std::collections::HashMap::new();
        let mut midpoint = |a: usize, b: usize, nodes: &mut Vec<Vector3<f64>>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                nodes.push(((nodes[a] + nodes[b]) * 0.5).normalize());
                nodes.len() - 1
            })
        };
        let mut next = Vec::with_capacity(4 * tris.len());
        for [a, b, c] in tris {
            let ab = midpoint(a, b, &mut nodes);
            let bc = midpoint(b, c, &mut nodes);
            let ca = midpoint(c, a, &mut nodes);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    (nodes.into_iter().map(|p| p * r).collect(), tris)
}

/// Residual (internal minus pressure force) and dense tangent of the balloon at positions `x`.
fn evaluate(
    geom: &[MembraneGeometry],
    tris: &[[usize; 3]],
    x: &[Vector3<f64>],
    fabric: &Fabric,
    p: f64,
) -> (DVector<f64>, DMatrix<f64>) {
    let n = 3 * x.len();
    let (mut r, mut k) = (DVector::zeros(n), DMatrix::zeros(n, n));
    let mut out = ElementOutput::<NDOF>::zeros();
    for (g, t) in geom.iter().zip(tris) {
        let xe = t.map(|i| x[i]);
        membrane(&g.grad, g.area, &xe, fabric, &mut out);
        // the follower pressure acts outward on the outward-oriented triangle: f = +p n A,
        // i.e. a residual of -p n A / 3 per node (loads::follower_pressure pushes inward)
        let (rp, kp) = follower_pressure(&xe, -p);
        for a in 0..3 {
            for i in 0..3 {
                r[3 * t[a] + i] += out.residual[3 * a + i] + rp[a][i];
                for b in 0..3 {
                    for j in 0..3 {
                        k[(3 * t[a] + i, 3 * t[b] + j)] +=
                            out.tangent[(3 * a + i, 3 * b + j)] + kp[(3 * a + i, 3 * b + j)];
                    }
                }
            }
        }
    }
    (r, k)
}

#[test]
fn inflated_balloon_follows_laplace_law() {
    let r0 = 50.0;
    let fabric = Fabric::linear(3500.0, 0.32, 1.05);
    let closed_form = |lambda: f64| {
        fabric.young_kpa * fabric.thickness_mm * (lambda * lambda - 1.0)
            / ((1.0 - fabric.poisson) * lambda * r0)
    };
    inflate(r0, &fabric, &closed_form);
}

/// The incompressible N = 2 polynomial sheet (seed 003's skin, ten times thicker to keep the
/// pressures out of round-off): by energy, `p dV = d(W V_shell)` with
/// `W(λ) = W(I1 = 2 λ² + λ⁻⁴, I2 = λ⁴ + 2 λ⁻²)`, so `p = t W'(λ) / (R0 λ²)`.
#[test]
fn an_inflated_polynomial_skin_balloon_follows_its_closed_form() {
    let r0 = 50.0;
    let k = [0.031, 0.030, 0.0225, 0.050, 0.060];
    let fabric = Fabric::polynomial(k, 10.0);
    let closed_form = |l: f64| {
        let (i1, i2) = (2.0 * l * l + l.powi(-4), l.powi(4) + 2.0 * l.powi(-2));
        let w1 = k[0] + k[2] * (i2 - 3.0) + 2.0 * k[3] * (i1 - 3.0);
        let w2 = k[1] + k[2] * (i1 - 3.0) + 2.0 * k[4] * (i2 - 3.0);
        let dw = w1 * (4.0 * l - 4.0 * l.powi(-5)) + w2 * (4.0 * l.powi(3) - 4.0 * l.powi(-3));
        fabric.thickness_mm * dw / (r0 * l * l)
    };
    inflate(r0, &fabric, &closed_form);
}

/// Inflates the icosphere balloon of radius `r0` by pressure to three stretches of
/// `closed_form` (pressure against stretch) and checks it against it (2 %).
fn inflate(r0: f64, fabric: &Fabric, closed_form: &dyn Fn(f64) -> f64) {
    let (nodes, tris) = icosphere(r0, 2);
    // orient every triangle outward
    let tris: Vec<[usize; 3]> = tris
        .into_iter()
        .map(|[a, b, c]| {
            let n = (nodes[b] - nodes[a]).cross(&(nodes[c] - nodes[a]));
            if n.dot(&(nodes[a] + nodes[b] + nodes[c])) > 0.0 {
                [a, b, c]
            } else {
                [a, c, b]
            }
        })
        .collect();
    let geom: Vec<MembraneGeometry> = tris
        .iter()
        .map(|t| MembraneGeometry::new(t.map(|i| nodes[i].into())).expect("triangle"))
        .collect();
    // rigid modes held by symmetry-consistent constraints: nodes on the z axis keep x, y;
    // a node on the x axis keeps y and z (all hold under x = lambda X)
    let on = |axis: usize, sign: f64| {
        nodes
            .iter()
            .position(|p| (p[axis] - sign * r0).abs() < 1e-9)
            .expect("an icosphere has a node on this axis")
    };
    let (top, bottom, east) = (on(1, 1.0), on(1, -1.0), on(0, 1.0));
    let mut fixed = vec![false; 3 * nodes.len()];
    for n in [top, bottom] {
        fixed[3 * n] = true;
        fixed[3 * n + 2] = true;
    }
    fixed[3 * east + 1] = true;
    fixed[3 * east + 2] = true;
    let free: Vec<usize> = (0..fixed.len()).filter(|&d| !fixed[d]).collect();
    let mut x = nodes.clone();
    let mut p_prev = 0.0;
    for lambda_target in [1.05, 1.15, 1.3] {
        let p = closed_form(lambda_target);
        // continuation in pressure from the last converged state
        for sub in 1..=4 {
            let s = sub as f64 / 4.0;
            let ps = p * s + p_prev * (1.0 - s);
            for it in 0..30 {
                let (r, k) = evaluate(&geom, &tris, &x, fabric, ps);
                let rf = DVector::from_iterator(free.len(), free.iter().map(|&d| r[d]));
                let norm = rf.norm();
                if norm < 1e-9 * ps.max(1e-3) * r0 * r0 {
                    break;
                }
                assert!(
                    it < 29,
                    "Newton did not converge at p = {ps} (|r| = {norm:e})"
                );
                let kf = DMatrix::from_fn(free.len(), free.len(), |i, j| k[(free[i], free[j])]);
                let du = kf.lu().solve(&(-rf)).expect("nonsingular tangent");
                for (i, &d) in free.iter().enumerate() {
                    x[d / 3][d % 3] += du[i];
                }
            }
        }
        let mean_r = x.iter().map(|p| p.norm()).sum::<f64>() / x.len() as f64;
        let lambda = mean_r / r0;
        let p_exact = closed_form(lambda);
        let err = (p - p_exact).abs() / p_exact;
        println!(
            "balloon: p = {p:.4} kPa, stretch {lambda:.4} (target {lambda_target}), \
             closed-form p at that stretch {p_exact:.4} kPa, error {:.3} %",
            100.0 * err
        );
        assert!(err < 0.02, "pressure-stretch off by {:.2} %", 100.0 * err);
        p_prev = p;
    }
}
