//! The material point of the two-field (u, p) elements: for a deformation gradient `F` and an
//! interpolated pressure `p`, the stress `S = S_iso + p J C^-1`, its tangent, the coupling
//! `J C^-1` (d S / d p) and the two-field energy density `W_iso + p (J - 1) - p^2 / (2K)`.

use super::ElementFailure;
use crate::material::{decoupled_point, Material};
use crate::tensor::{Mat6, Vec6};
use nalgebra::Matrix3;

pub struct MixedPoint {
    pub jacobian: f64,
    pub energy: f64,
    pub stress: Vec6,
    pub tangent: Mat6,
    /// `J C^-1` in Voigt form: the derivative of the stress with respect to `p`.
    pub j_cinv: Vec6,
}

#[inline(always)]
pub fn mixed_point(
    material: &Material,
    f: &Matrix3<f64>,
    p: f64,
) -> Result<MixedPoint, ElementFailure> {
    let j = f.determinant();
    if j.is_nan() || j <= 0.0 {
        return Err(ElementFailure::Inverted { jacobian: j });
    }
    let c = f.transpose() * f;
    let (r, cinv) = decoupled_point(&material.law, &c, p, 0.0);
    Ok(MixedPoint {
        jacobian: j,
        energy: r.energy + p * (j - 1.0) - 0.5 * p * p / material.bulk_modulus,
        stress: r.stress,
        tangent: r.tangent,
        j_cinv: cinv * j,
    })
}
