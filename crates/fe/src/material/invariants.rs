//! The chain rule from an energy on `(I1_bar, I2_bar)` and `J` to the second Piola–Kirchhoff
//! stress `S = 2 dW/dC` and the material tangent `CC = 4 d2W/dC dC`.
//!
//! With `psi(I1, I2, J)` and the tensor derivatives
//! `dI1/dC = I`, `dI2/dC = I1 I - C`, `dJ/dC = J/2 C^-1`,
//! `d2I2/dCdC = I (x) I - II`, `d2J/dCdC = J/4 C^-1 (x) C^-1 - J/2 C^-1 (.) C^-1`,
//! `S = 2 sum_i psi_i A_i` and
//! `CC = 4 [sum_ij psi_ij A_i (x) A_j + psi_2 d2I2 + psi_J d2J]`.

use super::Hyperelastic;
use crate::tensor::{symmetric_identity, symmetric_product, to_voigt, Mat6, Vec6};
use nalgebra::{Matrix3, SMatrix, Vector3};

/// Energy density (kPa), second Piola–Kirchhoff stress (Voigt, kPa) and material tangent
/// (Voigt, kPa) at one material point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Response {
    pub energy: f64,
    pub stress: Vec6,
    pub tangent: Mat6,
}

/// Isochoric part: `W_iso(I1_bar, I2_bar)` with its dependence on `J` through the modified
/// invariants.
#[inline]
pub fn isochoric_response<L: Hyperelastic + ?Sized>(law: &L, c: &Matrix3<f64>) -> Response {
    decoupled_response(law, c, 0.0, 0.0)
}

/// The isochoric part plus a volumetric energy `U(J)` given by its derivatives
/// `psi_j = dU/dJ`, `psi_jj = d2U/dJ2`, in one pass of the chain rule (the volumetric
/// derivatives add to those in `J`). The energy field is `W_iso` alone (callers know `U`).
/// With `psi_j = p`, `psi_jj = 0` it is the material point of the two-field elements, whose
/// pressure term is `p J C^-1`.
#[inline(always)]
pub fn decoupled_response<L: Hyperelastic + ?Sized>(
    law: &L,
    c: &Matrix3<f64>,
    psi_j: f64,
    psi_jj: f64,
) -> Response {
    decoupled_point(law, c, psi_j, psi_jj).0
}

/// [`decoupled_response`] and the `C^-1` it was formed with (Voigt, no factors), for the
/// callers that need `C^-1` too (the two-field elements' `J C^-1`).
#[inline(always)]
pub fn decoupled_point<L: Hyperelastic + ?Sized>(
    law: &L,
    c: &Matrix3<f64>,
    psi_j: f64,
    psi_jj: f64,
) -> (Response, Vec6) {
    let i1 = c.trace();
    let c2 = c * c;
    let i2 = 0.5 * (i1 * i1 - c2.trace());
    let i3 = c.determinant();
    let j = i3.sqrt();
    // J^(-2/3) = I3^(-1/3)
    let a = 1.0 / i3.cbrt();
    let b = a * a;
    let i1b = i1 * a;
    let i2b = i2 * b;
    let e = law.isochoric(i1b, i2b);

    // Jacobian of (I1_bar, I2_bar) with respect to x = (I1, I2, J).
    let g = SMatrix::<f64, 2, 3>::new(
        a,
        0.0,
        -2.0 * i1b / (3.0 * j),
        0.0,
        b,
        -4.0 * i2b / (3.0 * j),
    );
    let dw = nalgebra::Vector2::new(e.dw[0], e.dw[1]);
    let d2w = nalgebra::Matrix2::new(e.d2w[0][0], e.d2w[0][1], e.d2w[1][0], e.d2w[1][1]);
    let grad: Vector3<f64> = g.transpose() * dw;
    let mut hess = g.transpose() * d2w * g;
    // Second derivatives of the modified invariants themselves.
    hess[(0, 2)] += e.dw[0] * (-2.0 * a / (3.0 * j));
    hess[(2, 0)] += e.dw[0] * (-2.0 * a / (3.0 * j));
    hess[(2, 2)] += e.dw[0] * (10.0 * i1b / (9.0 * j * j));
    hess[(1, 2)] += e.dw[1] * (-4.0 * b / (3.0 * j));
    hess[(2, 1)] += e.dw[1] * (-4.0 * b / (3.0 * j));
    hess[(2, 2)] += e.dw[1] * (28.0 * i2b / (9.0 * j * j));
    // the volumetric energy adds to the J-derivatives
    let grad = grad + Vector3::new(0.0, 0.0, psi_j);
    hess[(2, 2)] += psi_jj;

    invariant_chain_rule(c, i1, j, e.w, &grad, &hess)
}

#[inline(always)]
fn invariant_chain_rule(
    c: &Matrix3<f64>,
    i1: f64,
    j: f64,
    energy: f64,
    grad: &Vector3<f64>,
    hess: &nalgebra::Matrix3<f64>,
) -> (Response, Vec6) {
    let cinv = c.try_inverse().unwrap_or_else(Matrix3::zeros);
    let id = Vec6::new(1.0, 1.0, 1.0, 0.0, 0.0, 0.0);
    let cv = to_voigt(c);
    let civ = to_voigt(&cinv);
    let a = [id, id * i1 - cv, civ * (0.5 * j)];
    let stress = (a[0] * grad[0] + a[1] * grad[1] + a[2] * grad[2]) * 2.0;
    // sum_pq psi_pq A_p (x) A_q = sum_p A_p (x) (sum_q psi_pq A_q)
    let mut tangent = Mat6::zeros();
    for p in 0..3 {
        let t = a[0] * hess[(p, 0)] + a[1] * hess[(p, 1)] + a[2] * hess[(p, 2)];
        tangent += a[p] * t.transpose();
    }
    if grad[1] != 0.0 {
        tangent += (id * id.transpose() - symmetric_identity()) * grad[1];
    }
    if grad[2] != 0.0 {
        tangent +=
            (civ * civ.transpose() * (0.25 * j) - symmetric_product(&cinv) * (0.5 * j)) * grad[2];
    }
    (
        Response {
            energy,
            stress,
            tangent: tangent * 4.0,
        },
        civ,
    )
}
