//! Plain displacement tet4: one-point (exact) integration, constant strain. Locks for nearly
//! incompressible materials; kept as `"element": "tet4"` for comparison and for compressible
//! regions.

use super::kinematics::{geometric_factor, strain_displacement};
use super::{deformation_gradient, ElementFailure, ElementOutput, TetGeometry};
use crate::material::Material;
use nalgebra::{Matrix3, Vector3};

/// Local unknowns: 4 nodes x 3 displacement components, node-major.
pub const NDOF: usize = 12;

/// Energy, residual and tangent of a tet4 under the dead body force `body_force`
/// (per unit reference volume, mN/mm^3).
#[inline]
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
    let b = geom.grad.map(|g| strain_displacement(&f, &g));
    out.energy = v * r.energy;
    for a in 0..4 {
        let fa = b[a].transpose() * r.stress * v - body_force * (0.25 * v);
        out.energy -= 0.25 * v * body_force.dot(&u[a]);
        for k in 0..3 {
            out.residual[3 * a + k] = fa[k];
        }
        let cb = r.tangent * b[a];
        for bb in 0..4 {
            let kab = b[bb].transpose() * cb * v;
            let geo = v * geometric_factor(&geom.grad[bb], &r.stress, &geom.grad[a]);
            for i in 0..3 {
                for k in 0..3 {
                    // row: node bb comp i; column: node a comp k
                    out.tangent[(3 * bb + i, 3 * a + k)] =
                        kab[(i, k)] + if i == k { geo } else { 0.0 };
                }
            }
        }
    }
    Ok(())
}
