//! Plain displacement tet4: one-point (exact) integration, constant strain. Locks for nearly
//! incompressible materials; kept as `"element": "tet4"` for comparison and for compressible
//! regions.

use super::kinematics::strain_displacement;
use super::{deformation_gradient, ElementFailure, ElementOutput, TetGeometry};
use crate::material::Material;
use crate::tensor::from_voigt;
use multiversion::multiversion;
use nalgebra::{Matrix3, SMatrix, Vector3};

/// Local unknowns: 4 nodes x 3 displacement components, node-major.
pub const NDOF: usize = 12;

/// Energy, residual and tangent of a tet4 under the dead body force `body_force`
/// (per unit reference volume, mN/mm^3).
#[multiversion(targets("x86_64+avx2+fma"))]
pub fn tet4(
    geom: &TetGeometry,
    u: &[Vector3<f64>; 4],
    material: &Material,
    body_force: &Vector3<f64>,
    out: &mut ElementOutput<NDOF>,
) -> Result<(), ElementFailure> {
    let f = deformation_gradient(u, &geom.grad);
    let j = f.determinant();
    if j.is_nan() || j <= 0.0 {
        return Err(ElementFailure::Inverted { jacobian: j });
    }
    let c: Matrix3<f64> = f.transpose() * f;
    let r = material.response(&c);
    let v = geom.volume;
    let cc_v = r.tangent * v;
    let s_v = from_voigt(&r.stress) * v;
    // (explicit loops: `[T; 4]::map` copies its elements through memcpy here)
    let mut b = [SMatrix::<f64, 6, 3>::zeros(); 4];
    let mut cb = [SMatrix::<f64, 6, 3>::zeros(); 4];
    let mut s_grads = [Vector3::<f64>::zeros(); 4];
    for a in 0..4 {
        b[a] = strain_displacement(&f, &geom.grad[a]);
        cb[a] = cc_v * b[a];
        s_grads[a] = s_v * geom.grad[a];
    }
    out.energy = v * r.energy;
    for a in 0..4 {
        let bt = b[a].transpose();
        let fa = bt * r.stress * v - body_force * (0.25 * v);
        out.energy -= 0.25 * v * body_force.dot(&u[a]);
        for k in 0..3 {
            out.residual[3 * a + k] = fa[k];
        }
        // the block (a, bb) = B_a^T CC B_bb V + (g_a . S g_bb) V I, and (bb, a) its transpose
        for bb in a..4 {
            let geo = geom.grad[a].dot(&s_grads[bb]);
            let kab = bt * cb[bb];
            for i in 0..3 {
                for k in 0..3 {
                    let val = kab[(i, k)] + if i == k { geo } else { 0.0 };
                    out.tangent[(3 * a + i, 3 * bb + k)] = val;
                    out.tangent[(3 * bb + k, 3 * a + i)] = val;
                }
            }
        }
    }
    Ok(())
}
