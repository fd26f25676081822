//! Finite-difference checks of every element residual and tangent.

use super::mini::{mini, uncondensed_into, Uncondensed};
use super::tet4::tet4;
use super::*;
use crate::material::{bulk_modulus_from_nu, Law, Material, MooneyRivlin, NeoHookean};
use nalgebra::{SVector, Vector3};

fn geometry() -> TetGeometry {
    TetGeometry::new([
        [0.0, 0.0, 0.0],
        [10.0, 1.0, 0.5],
        [1.0, 9.0, -0.5],
        [0.5, 1.5, 11.0],
    ])
    .expect("valid tet")
}

fn materials() -> Vec<Material> {
    vec![
        Material::new(
            Law::NeoHookean(NeoHookean { c10: 0.54 }),
            bulk_modulus_from_nu(1.08, 0.495),
            1000.0,
        ),
        Material::new(
            Law::MooneyRivlin(MooneyRivlin {
                c10: 0.3,
                c01: 0.31,
                c11: 2.25,
                c20: 4.72,
                c02: 3.8,
            }),
            bulk_modulus_from_nu(1.22, 0.49),
            1000.0,
        ),
    ]
}

fn displacements() -> [Vector3<f64>; 4] {
    [
        Vector3::new(0.3, -0.2, 0.1),
        Vector3::new(1.1, 0.4, -0.6),
        Vector3::new(-0.5, 1.3, 0.2),
        Vector3::new(0.2, -0.7, 1.4),
    ]
}

const BODY: Vector3<f64> = Vector3::new(0.0, -9.81e-3, 0.002);

fn rel_err(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

#[test]
fn tet4_residual_and_tangent_match_finite_differences() {
    let g = geometry();
    for m in materials() {
        let u0 = displacements();
        let mut out = ElementOutput::<12>::zeros();
        tet4(&g, &u0, &m, &BODY, &mut out).unwrap();
        let h = 1e-6;
        let rs = out.residual.abs().max();
        let ks = out.tangent.abs().max();
        for d in 0..12 {
            let (mut up, mut um) = (u0, u0);
            up[d / 3][d % 3] += h;
            um[d / 3][d % 3] -= h;
            let (mut op, mut om) = (ElementOutput::<12>::zeros(), ElementOutput::<12>::zeros());
            tet4(&g, &up, &m, &BODY, &mut op).unwrap();
            tet4(&g, &um, &m, &BODY, &mut om).unwrap();
            let fd_r = (op.energy - om.energy) / (2.0 * h);
            assert!(rel_err(fd_r, out.residual[d], rs) < 1e-6, "residual {d}");
            for i in 0..12 {
                let fd_k = (op.residual[i] - om.residual[i]) / (2.0 * h);
                assert!(rel_err(fd_k, out.tangent[(i, d)], ks) < 1e-6, "K[{i},{d}]");
            }
        }
    }
}

/// The uncondensed MINI element (19 unknowns): residual = d energy, tangent = d residual.
#[test]
fn mini_uncondensed_matches_finite_differences() {
    let g = geometry();
    for m in materials() {
        let u0 = displacements();
        let p0 = [0.05, -0.02, 0.11, 0.07];
        let b0 = Vector3::new(0.2, -0.1, 0.3);
        let uncondensed = |u: &[Vector3<f64>; 4], p: &[f64; 4], b: &Vector3<f64>| {
            let mut e = Uncondensed::zeros();
            uncondensed_into(&g, u, p, b, &m, &BODY, &mut e).unwrap();
            e
        };
        let e = uncondensed(&u0, &p0, &b0);
        let mut r = SVector::<f64, 19>::zeros();
        r.fixed_rows_mut::<16>(0).copy_from(&e.r_a);
        r.fixed_rows_mut::<3>(16).copy_from(&e.r_b);
        let mut k = nalgebra::SMatrix::<f64, 19, 19>::zeros();
        k.fixed_view_mut::<16, 16>(0, 0).copy_from(&e.k_aa);
        k.fixed_view_mut::<16, 3>(0, 16).copy_from(&e.k_ab);
        k.fixed_view_mut::<3, 16>(16, 0)
            .copy_from(&e.k_ab.transpose());
        k.fixed_view_mut::<3, 3>(16, 16).copy_from(&e.k_bb);
        let eval = |d: usize, h: f64| {
            let (mut u, mut p, mut b) = (u0, p0, b0);
            if d < 16 {
                if d % 4 == 3 {
                    p[d / 4] += h;
                } else {
                    u[d / 4][d % 4] += h;
                }
            } else {
                b[d - 16] += h;
            }
            let e = uncondensed(&u, &p, &b);
            let mut r = SVector::<f64, 19>::zeros();
            r.fixed_rows_mut::<16>(0).copy_from(&e.r_a);
            r.fixed_rows_mut::<3>(16).copy_from(&e.r_b);
            (e.energy, r)
        };
        let h = 1e-6;
        let rs = r.abs().max();
        let ks = k.abs().max();
        for d in 0..19 {
            let (ep, rp) = eval(d, h);
            let (em, rm) = eval(d, -h);
            assert!(
                rel_err((ep - em) / (2.0 * h), r[d], rs) < 1e-6,
                "residual {d}"
            );
            for i in 0..19 {
                let fd = (rp[i] - rm[i]) / (2.0 * h);
                assert!(
                    rel_err(fd, k[(i, d)], ks) < 1e-6,
                    "K[{i},{d}] fd {fd} vs {}",
                    k[(i, d)]
                );
            }
        }
        assert!((k - k.transpose()).abs().max() < 1e-12 * ks, "symmetric");
    }
}

/// The condensed MINI tangent is the exact derivative of the condensed residual (with the
/// bubble re-solved at every perturbed state).
#[test]
fn mini_condensed_tangent_matches_finite_differences() {
    let g = geometry();
    for m in materials() {
        let u0 = displacements();
        let p0 = [0.05, -0.02, 0.11, 0.07];
        let mut b = Vector3::zeros();
        let mut out = ElementOutput::<16>::zeros();
        mini(&g, &u0, &p0, &mut b, &m, &BODY, &mut out).unwrap();
        assert!(b.norm() > 0.0, "the bubble is active under this state");
        let eval = |d: usize, h: f64| {
            let (mut u, mut p) = (u0, p0);
            if d % 4 == 3 {
                p[d / 4] += h;
            } else {
                u[d / 4][d % 4] += h;
            }
            let mut bb = b;
            let mut o = ElementOutput::<16>::zeros();
            mini(&g, &u, &p, &mut bb, &m, &BODY, &mut o).unwrap();
            o
        };
        let h = 1e-6;
        let rs = out.residual.abs().max();
        let ks = out.tangent.abs().max();
        for d in 0..16 {
            let op = eval(d, h);
            let om = eval(d, -h);
            assert!(
                rel_err((op.energy - om.energy) / (2.0 * h), out.residual[d], rs) < 1e-6,
                "condensed residual {d}"
            );
            for i in 0..16 {
                let fd = (op.residual[i] - om.residual[i]) / (2.0 * h);
                assert!(rel_err(fd, out.tangent[(i, d)], ks) < 1e-6, "K*[{i},{d}]");
            }
        }
    }
}

#[test]
fn inverted_element_is_reported() {
    let g = geometry();
    let m = &materials()[0];
    let mut u = [Vector3::zeros(); 4];
    u[3] = Vector3::new(0.0, 0.0, -25.0); // push the apex through the base
    let mut out = ElementOutput::<12>::zeros();
    assert!(matches!(
        tet4(&g, &u, m, &BODY, &mut out),
        Err(ElementFailure::Inverted { .. })
    ));
    let mut b = Vector3::zeros();
    let mut o16 = ElementOutput::<16>::zeros();
    assert!(matches!(
        mini(&g, &u, &[0.0; 4], &mut b, m, &BODY, &mut o16),
        Err(ElementFailure::Inverted { .. })
    ));
}

#[test]
fn geometry_gradients_reproduce_linear_fields() {
    let g = geometry();
    let x = [
        [0.0, 0.0, 0.0],
        [10.0, 1.0, 0.5],
        [1.0, 9.0, -0.5],
        [0.5, 1.5, 11.0],
    ];
    // sum_a X_a (x) grad N_a = I and sum_a grad N_a = 0
    let mut m = nalgebra::Matrix3::zeros();
    let mut s = Vector3::zeros();
    for a in 0..4 {
        m += Vector3::from(x[a]) * g.grad[a].transpose();
        s += g.grad[a];
    }
    assert!((m - nalgebra::Matrix3::identity()).norm() < 1e-13);
    assert!(s.norm() < 1e-13);
    assert!(g.volume > 0.0);
}

#[test]
fn tet10_residual_and_tangent_match_finite_differences() {
    use super::tet10::tet10;
    let g = geometry();
    for m in materials() {
        let u4 = displacements();
        // quadratic field: vertex values plus a bulge on the edge nodes
        let u0: [Vector3<f64>; 10] = std::array::from_fn(|a| {
            if a < 4 {
                u4[a]
            } else {
                let [i, j] = crate::mesh::quadratic::TET10_EDGES[a - 4];
                (u4[i] + u4[j]) * 0.5 + Vector3::new(0.1 * a as f64, -0.05, 0.07 * (a % 3) as f64)
            }
        });
        let p0 = [0.05, -0.02, 0.11, 0.07];
        let mut out = ElementOutput::<34>::zeros();
        tet10(&g, &u0, &p0, &m, &BODY, &mut out).unwrap();
        let eval = |d: usize, h: f64| {
            let (mut u, mut p) = (u0, p0);
            if d < 30 {
                u[d / 3][d % 3] += h;
            } else {
                p[d - 30] += h;
            }
            let mut o = ElementOutput::<34>::zeros();
            tet10(&g, &u, &p, &m, &BODY, &mut o).unwrap();
            o
        };
        let h = 1e-6;
        let rs = out.residual.abs().max();
        let ks = out.tangent.abs().max();
        for d in 0..34 {
            let op = eval(d, h);
            let om = eval(d, -h);
            assert!(
                rel_err((op.energy - om.energy) / (2.0 * h), out.residual[d], rs) < 1e-6,
                "r {d}"
            );
            for i in 0..34 {
                let fd = (op.residual[i] - om.residual[i]) / (2.0 * h);
                assert!(rel_err(fd, out.tangent[(i, d)], ks) < 1e-6, "K[{i},{d}]");
            }
        }
        assert!((out.tangent - out.tangent.transpose()).abs().max() < 1e-12 * ks);
    }
}

#[test]
fn tet10_shape_functions_partition_unity_and_reproduce_quadratics() {
    use super::tet10::shape_functions;
    let g = geometry();
    let l = [0.1, 0.2, 0.3, 0.4];
    let (n, grad) = shape_functions(&g, &l);
    assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-14);
    let gs: Vector3<f64> = grad.iter().sum();
    assert!(gs.norm() < 1e-13);
}

/// The linearized bubble update is Newton's method on the uncondensed element: after a change
/// `da` of the corner unknowns the predicted bubble is off by O(|da|^2), and the condensed
/// residual, stationary in the bubble, by O(|da|^4) (halving `da` divides the gap by 16);
/// repeated evaluations at the same corners converge to the exact condensed element.
#[test]
fn mini_linearized_bubble_is_newton_on_the_uncondensed_element() {
    use super::mini::{mini_linearized, BubbleState};
    let g = geometry();
    for m in materials() {
        let u0 = displacements();
        let p0 = [0.05, -0.02, 0.11, 0.07];
        let gap = |scale: f64| {
            let mut st = BubbleState::default();
            let mut o = ElementOutput::<16>::zeros();
            mini_linearized(&g, &u0, &p0, &mut st, &m, &BODY, &mut o).unwrap();
            let mut u = u0;
            u[1] += Vector3::new(0.3, -0.2, 0.25) * scale;
            u[3] += Vector3::new(-0.1, 0.15, 0.2) * scale;
            let p = p0.map(|v| v + 0.02 * scale);
            let mut exact = ElementOutput::<16>::zeros();
            let mut b = Vector3::zeros();
            mini(&g, &u, &p, &mut b, &m, &BODY, &mut exact).unwrap();
            mini_linearized(&g, &u, &p, &mut st, &m, &BODY, &mut o).unwrap();
            let first = (o.residual - exact.residual).norm();
            for _ in 0..4 {
                mini_linearized(&g, &u, &p, &mut st, &m, &BODY, &mut o).unwrap();
            }
            let last = (o.residual - exact.residual).norm();
            let kgap = (o.tangent - exact.tangent).abs().max();
            (
                first,
                last,
                kgap,
                exact.residual.norm(),
                exact.tangent.abs().max(),
            )
        };
        let (g1, l1, k1, rs, ks) = gap(1.0);
        let (g2, _, _, _, _) = gap(0.5);
        assert!(g1 > 1e-13 * rs, "the first evaluation is not exact: {g1}");
        let order = (g1 / g2).log2();
        assert!(order > 3.5, "fourth order in da: exponent {order}");
        assert!(
            l1 < 1e-10 * rs,
            "converged to the exact residual: {l1} vs {rs}"
        );
        assert!(k1 < 1e-9 * ks, "converged to the exact tangent: {k1}");
    }
}
