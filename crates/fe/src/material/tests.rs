use super::*;
use crate::tensor::{from_voigt, VOIGT};
use nalgebra::Matrix3;

fn mooney() -> Material {
    // seed 000 initial breast coefficients (kPa)
    let law = Law::MooneyRivlin(MooneyRivlin {
        c10: 0.3,
        c01: 0.31,
        c11: 2.25,
        c20: 4.72,
        c02: 3.8,
    });
    Material::new(law, bulk_modulus_from_nu(2.0 * 0.61, 0.45), 1000.0)
}

fn negative_mooney() -> Material {
    // seed 001 Table 4 breast
    let law = Law::MooneyRivlin(MooneyRivlin {
        c10: 0.09,
        c01: -0.06,
        c11: -0.02,
        c20: 0.04,
        c02: 0.01,
    });
    Material::new(law, bulk_modulus_from_d1(3.65), 1000.0)
}

fn neo() -> Material {
    Material::new(
        Law::NeoHookean(NeoHookean { c10: 0.54 }),
        bulk_modulus_from_nu(1.08, 0.3),
        1000.0,
    )
}

fn some_f() -> Matrix3<f64> {
    Matrix3::new(1.21, 0.13, -0.07, 0.05, 0.88, 0.11, -0.09, 0.17, 1.07)
}

/// Perturbs the symmetric tensor `c` in Voigt component `p` by `h` (both off-diagonal
/// entries for a shear component).
fn perturb(c: &Matrix3<f64>, p: usize, h: f64) -> Matrix3<f64> {
    let (i, j) = VOIGT[p];
    let mut d = *c;
    d[(i, j)] += h;
    if i != j {
        d[(j, i)] += h;
    }
    d
}

#[test]
fn stress_is_the_derivative_of_energy() {
    for m in [
        mooney(),
        negative_mooney(),
        neo(),
        Material::elastic(489.0, 0.3, 1000.0),
    ] {
        let f = some_f();
        let c = f.transpose() * f;
        let s = m.response(&c).stress;
        let h = 1e-6;
        for p in 0..6 {
            // dW = S : dC / 2; a shear perturbation moves two entries of C.
            let fd = (m.strain_energy(&perturb(&c, p, h)) - m.strain_energy(&perturb(&c, p, -h)))
                / (2.0 * h);
            let factor = if p < 3 { 0.5 } else { 1.0 };
            let exact = factor * s[p];
            let scale = s.abs().max().max(1e-8);
            assert!(
                (fd - exact).abs() / scale < 1e-6,
                "component {p}: fd {fd} exact {exact}"
            );
        }
    }
}

#[test]
fn tangent_is_the_derivative_of_stress() {
    for m in [
        mooney(),
        negative_mooney(),
        neo(),
        Material::elastic(650.0, 0.495, 1000.0),
    ] {
        let f = some_f();
        let c = f.transpose() * f;
        let r = m.response(&c);
        let h = 1e-6;
        let scale = r.tangent.abs().max();
        for q in 0..6 {
            // dS = CC : dE, dE = dC / 2; with engineering shear dE_v[q] = dC_q for q >= 3.
            let sp = m.response(&perturb(&c, q, h)).stress;
            let sm = m.response(&perturb(&c, q, -h)).stress;
            let fd = (sp - sm) / (2.0 * h);
            let factor = if q < 3 { 0.5 } else { 1.0 };
            for p in 0..6 {
                let exact = factor * r.tangent[(p, q)];
                assert!(
                    (fd[p] - exact).abs() / scale < 1e-6,
                    "({p},{q}): fd {} exact {exact}",
                    fd[p]
                );
            }
        }
        // major symmetry
        assert!((r.tangent - r.tangent.transpose()).abs().max() < 1e-10 * scale);
    }
}

#[test]
fn isochoric_response_is_deviatoric() {
    // S_iso : C = 0 for any isochoric energy (it cannot do work in a dilatation).
    let m = mooney();
    let f = some_f();
    let c = f.transpose() * f;
    let r = isochoric_response(&m.law, &c);
    let s = from_voigt(&r.stress);
    assert!((s.component_mul(&c)).sum().abs() < 1e-12 * s.norm());
}

#[test]
fn stress_free_and_linear_limit_at_reference() {
    for m in [mooney(), neo(), Material::elastic(489.0, 0.3, 1000.0)] {
        let r = m.response(&Matrix3::identity());
        assert!(r.stress.norm() < 1e-12);
        // C_1111 = K + 4/3 mu, C_1212 = mu, C_1122 = K - 2/3 mu
        let mu = m.initial_shear_modulus();
        let k = m.bulk_modulus;
        let t = r.tangent;
        assert!((t[(0, 0)] - (k + 4.0 / 3.0 * mu)).abs() < 1e-9 * k);
        assert!((t[(3, 3)] - mu).abs() < 1e-9 * k);
        assert!((t[(0, 1)] - (k - 2.0 / 3.0 * mu)).abs() < 1e-9 * k);
    }
}

#[test]
fn elastic_parameters_round_trip() {
    let m = Material::elastic(489.0, 0.3, 1000.0);
    assert!((m.poisson_ratio() - 0.3).abs() < 1e-12);
    let mu = m.initial_shear_modulus();
    assert!((mu - 489.0 / 2.6).abs() < 1e-9);
    assert!((bulk_modulus_from_nu(1.0, 0.495) - 2.0 * 1.495 / (3.0 * 0.01)).abs() < 1e-9);
    assert!((bulk_modulus_from_d1(3.65) - 2.0 / 3.65).abs() < 1e-15);
}

/// Closed-form derivatives of the 5-term polynomial, written out independently of the code.
fn w1_w2(coef: [f64; 5], i1: f64, i2: f64) -> (f64, f64) {
    let [c10, c01, c11, c20, c02] = coef;
    (
        c10 + c11 * (i2 - 3.0) + 2.0 * c20 * (i1 - 3.0),
        c01 + c11 * (i1 - 3.0) + 2.0 * c02 * (i2 - 3.0),
    )
}

fn invariants_of_b(f: &Matrix3<f64>) -> (f64, f64) {
    let b = f * f.transpose();
    let i1 = b.trace();
    (i1, 0.5 * (i1 * i1 - (b * b).trace()))
}

/// Incompressible closed forms (Ogden, Non-linear elastic deformations, ch. 7):
/// uniaxial `s11 - s22 = 2 (l^2 - 1/l)(W1 + W2/l)`,
/// equibiaxial `s11 - s33 = 2 (l^2 - l^-4)(W1 + l^2 W2)`,
/// simple shear `s12 = 2 g (W1 + W2)`, `s11 - s33 = 2 g^2 W1`, `s22 - s33 = -2 g^2 W2`.
/// At J = 1 the volumetric term is purely hydrostatic and drops out of stress differences.
#[test]
fn closed_form_cauchy_stress_uniaxial_equibiaxial_shear() {
    let coefs = [
        [0.3, 0.31, 2.25, 4.72, 3.8],
        [0.09, -0.06, -0.02, 0.04, 0.01],
        [0.54, 0.0, 0.0, 0.0, 0.0],
    ];
    for coef in coefs {
        let law = if coef[1..].iter().all(|&c| c == 0.0) {
            Law::NeoHookean(NeoHookean { c10: coef[0] })
        } else {
            Law::MooneyRivlin(MooneyRivlin {
                c10: coef[0],
                c01: coef[1],
                c11: coef[2],
                c20: coef[3],
                c02: coef[4],
            })
        };
        let m = Material::new(law, 1000.0, 1000.0);
        for k in 0..=20 {
            let l = 0.5 + 1.5 * k as f64 / 20.0; // 0.5 .. 2
            let scale = |s: &Matrix3<f64>| s.abs().max().max(1e-3);

            let f = Matrix3::from_diagonal(&nalgebra::Vector3::new(l, l.powf(-0.5), l.powf(-0.5)));
            let s = m.cauchy_stress(&f);
            let (i1, i2) = invariants_of_b(&f);
            let (w1, w2) = w1_w2(coef, i1, i2);
            let exact = 2.0 * (l * l - 1.0 / l) * (w1 + w2 / l);
            assert!(
                ((s[(0, 0)] - s[(1, 1)]) - exact).abs() < 1e-9 * scale(&s),
                "uniaxial {l}"
            );
            assert!((s[(1, 1)] - s[(2, 2)]).abs() < 1e-9 * scale(&s));

            let f = Matrix3::from_diagonal(&nalgebra::Vector3::new(l, l, 1.0 / (l * l)));
            let s = m.cauchy_stress(&f);
            let (i1, i2) = invariants_of_b(&f);
            let (w1, w2) = w1_w2(coef, i1, i2);
            let exact = 2.0 * (l * l - l.powi(-4)) * (w1 + l * l * w2);
            assert!(
                ((s[(0, 0)] - s[(2, 2)]) - exact).abs() < 1e-9 * scale(&s),
                "biaxial {l}"
            );

            let g = 2.0 * k as f64 / 20.0; // shear up to 2
            let f = Matrix3::new(1.0, g, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
            let s = m.cauchy_stress(&f);
            let (i1, i2) = invariants_of_b(&f);
            let (w1, w2) = w1_w2(coef, i1, i2);
            let tol = 1e-9 * scale(&s);
            assert!((s[(0, 1)] - 2.0 * g * (w1 + w2)).abs() < tol, "shear {g}");
            assert!(((s[(0, 0)] - s[(2, 2)]) - 2.0 * g * g * w1).abs() < tol);
            assert!(((s[(1, 1)] - s[(2, 2)]) + 2.0 * g * g * w2).abs() < tol);
        }
    }
}

#[test]
fn volumetric_pressure_closed_form() {
    // Pure dilatation F = s I: Cauchy stress is hydrostatic, sigma = U'(J) = K (J - 1).
    let m = mooney();
    let s = 1.05f64;
    let f = Matrix3::identity() * s;
    let sig = m.cauchy_stress(&f);
    let j = s * s * s;
    assert!((sig[(0, 0)] - m.bulk_modulus * (j - 1.0)).abs() < 1e-10 * m.bulk_modulus);
    assert!(sig[(0, 1)].abs() < 1e-12);
}

#[test]
fn drucker_check_separates_stable_and_unstable_laws() {
    assert!(drucker_check(&mooney().law).is_empty());
    assert!(drucker_check(&neo().law).is_empty());
    // Negative initial shear modulus: unstable at once on every path.
    let bad = Law::MooneyRivlin(MooneyRivlin {
        c10: 0.1,
        c01: -0.2,
        c11: 0.0,
        c20: 0.0,
        c02: 0.0,
    });
    let w = drucker_check(&bad);
    assert_eq!(w.len(), 6, "{w:?}");
    // Softening second-order term: stable near the reference, unstable in large tension.
    let soft = Law::MooneyRivlin(MooneyRivlin {
        c10: 1.0,
        c01: 0.0,
        c11: 0.0,
        c20: -0.05,
        c02: 0.0,
    });
    let w = drucker_check(&soft);
    assert!(
        w.iter().any(|w| w.path == "uniaxial" && w.stretch > 1.5),
        "{w:?}"
    );
    // Seed 001 Table 4 has C01, C11 < 0: flagged as negative (callers warn), and its check runs.
    if let Law::MooneyRivlin(m) = negative_mooney().law {
        assert!(m.has_negative_coefficient());
    }
    println!(
        "seed 001 breast: {:?}",
        drucker_check(&negative_mooney().law)
    );
}
