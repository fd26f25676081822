//! Total-Lagrangian kinematics shared by the kernels.

use crate::tensor::Vec6;
use nalgebra::{Matrix3, SMatrix, Vector3};

/// `F = I + sum_a u_a (x) dN_a/dX`.
#[inline(always)]
pub fn deformation_gradient(u: &[Vector3<f64>], grad: &[Vector3<f64>]) -> Matrix3<f64> {
    let mut f = Matrix3::identity();
    for (ua, ga) in u.iter().zip(grad) {
        f += ua * ga.transpose();
    }
    f
}

/// The 6x3 matrix `B_a` with `dE_v = B_a du_a` (engineering shear) for a shape function
/// with reference gradient `g`: rows `[11, 22, 33, 12, 23, 13]` of `sym(F^T (du (x) g))`.
#[inline(always)]
pub fn strain_displacement(f: &Matrix3<f64>, g: &Vector3<f64>) -> SMatrix<f64, 6, 3> {
    let mut b = SMatrix::<f64, 6, 3>::zeros();
    for k in 0..3 {
        b[(0, k)] = f[(k, 0)] * g[0];
        b[(1, k)] = f[(k, 1)] * g[1];
        b[(2, k)] = f[(k, 2)] * g[2];
        b[(3, k)] = f[(k, 0)] * g[1] + f[(k, 1)] * g[0];
        b[(4, k)] = f[(k, 1)] * g[2] + f[(k, 2)] * g[1];
        b[(5, k)] = f[(k, 0)] * g[2] + f[(k, 2)] * g[0];
    }
    b
}

/// The geometric stiffness factor `g_a . S g_b` for the Voigt stress `s`.
#[inline]
pub fn geometric_factor(ga: &Vector3<f64>, s: &Vec6, gb: &Vector3<f64>) -> f64 {
    let sm = crate::tensor::from_voigt(s);
    ga.dot(&(sm * gb))
}
