//! Surface loads on triangles: follower pressure (with its load stiffness) and dead traction.

use nalgebra::{Matrix3, SMatrix, Vector3};

#[inline]
fn skew(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w[2], w[1], w[2], 0.0, -w[0], -w[1], w[0], 0.0)
}

/// Residual contribution (`-f_ext`) and its tangent for a follower pressure `p` (kPa) on the
/// current triangle `x` (outward oriented): `f_ext,a = -p/6 (x2 - x1) x (x3 - x1)` for each of
/// the three nodes, so `r_a = p/6 n2` and `dr_a/dx_b = p/6 [w_b]x` with
/// `w_1 = x3 - x2`, `w_2 = x1 - x3`, `w_3 = x2 - x1`. The block is unsymmetric unless the
/// loaded surface is closed.
#[inline]
pub fn follower_pressure(x: &[Vector3<f64>; 3], p: f64) -> ([Vector3<f64>; 3], SMatrix<f64, 9, 9>) {
    let n2 = (x[1] - x[0]).cross(&(x[2] - x[0]));
    let r = [n2 * (p / 6.0); 3];
    let w = [x[2] - x[1], x[0] - x[2], x[1] - x[0]];
    let mut k = SMatrix::<f64, 9, 9>::zeros();
    for b in 0..3 {
        let blk = skew(&w[b]) * (p / 6.0);
        for a in 0..3 {
            k.fixed_view_mut::<3, 3>(3 * a, 3 * b).copy_from(&blk);
        }
    }
    (r, k)
}

/// Nodal forces of a dead traction `t` (kPa) on the reference triangle `x0`: `t A0 / 3` each.
#[inline]
pub fn dead_traction(x0: &[Vector3<f64>; 3], t: &Vector3<f64>) -> Vector3<f64> {
    let area = 0.5 * (x0[1] - x0[0]).cross(&(x0[2] - x0[0])).norm();
    t * (area / 3.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follower_pressure_tangent_matches_finite_differences() {
        let x = [
            Vector3::new(0.1, 0.0, 0.2),
            Vector3::new(1.2, 0.1, -0.1),
            Vector3::new(0.2, 0.9, 0.3),
        ];
        let p = 0.7;
        let (r0, k) = follower_pressure(&x, p);
        let h = 1e-6;
        for b in 0..3 {
            for j in 0..3 {
                let (mut xp, mut xm) = (x, x);
                xp[b][j] += h;
                xm[b][j] -= h;
                let (rp, _) = follower_pressure(&xp, p);
                let (rm, _) = follower_pressure(&xm, p);
                for a in 0..3 {
                    for i in 0..3 {
                        let fd = (rp[a][i] - rm[a][i]) / (2.0 * h);
                        assert!((fd - k[(3 * a + i, 3 * b + j)]).abs() < 1e-8);
                    }
                }
            }
        }
        // total force = -p * area * normal
        let total: Vector3<f64> = r0.iter().sum();
        let n = (x[1] - x[0]).cross(&(x[2] - x[0]));
        assert!((total - n * (p / 2.0)).norm() < 1e-14);
    }

    #[test]
    fn dead_traction_totals_traction_times_area() {
        let x = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(0.0, 3.0, 0.0),
        ];
        let f = dead_traction(&x, &Vector3::new(0.0, 1.5, 0.0));
        assert!((3.0 * f[1] - 1.5 * 3.0).abs() < 1e-14);
    }
}
