//! Small fixed-size tensor helpers in Voigt notation.
//!
//! Ordering of symmetric second-order tensors: `[11, 22, 33, 12, 23, 13]`. Stress-like
//! quantities are stored without factors; strain-like increments carry engineering shear
//! (`2 E12`, ...), so that `S : dE = S_v . dE_v` and `dS_v = C_v dE_v`.

use nalgebra::{Matrix3, SMatrix, SVector};

pub type Vec6 = SVector<f64, 6>;
pub type Mat6 = SMatrix<f64, 6, 6>;

/// Index pairs of the Voigt components.
pub const VOIGT: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2)];

/// A symmetric 3x3 tensor as a Voigt vector (no factors).
#[inline]
pub fn to_voigt(a: &Matrix3<f64>) -> Vec6 {
    Vec6::new(
        a[(0, 0)],
        a[(1, 1)],
        a[(2, 2)],
        a[(0, 1)],
        a[(1, 2)],
        a[(0, 2)],
    )
}

/// The symmetric 3x3 tensor of a Voigt vector (no factors).
#[inline]
pub fn from_voigt(v: &Vec6) -> Matrix3<f64> {
    Matrix3::new(v[0], v[3], v[5], v[3], v[1], v[4], v[5], v[4], v[2])
}

/// `(A (.) A)_ijkl = (A_ik A_jl + A_il A_jk) / 2` in Voigt form, for symmetric `A`.
#[inline(always)]
pub fn symmetric_product(a: &Matrix3<f64>) -> Mat6 {
    let mut m = Mat6::zeros();
    for (p, &(i, j)) in VOIGT.iter().enumerate() {
        for (q, &(k, l)) in VOIGT.iter().enumerate() {
            m[(p, q)] = 0.5 * (a[(i, k)] * a[(j, l)] + a[(i, l)] * a[(j, k)]);
        }
    }
    m
}

/// The fourth-order symmetric identity in Voigt form: `diag(1, 1, 1, 1/2, 1/2, 1/2)`.
#[inline]
pub fn symmetric_identity() -> Mat6 {
    Mat6::from_diagonal(&Vec6::new(1.0, 1.0, 1.0, 0.5, 0.5, 0.5))
}
