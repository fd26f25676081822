//! The embedded element (lesion model 4 of seed 002, the embedded-element method of
//! Abaqus' `*EMBEDDED ELEMENT`): a tet of an independent mesh whose vertices are tied to the
//! host mesh by the host's shape functions, `u_p = sum_m w_pm u_m` ([`super::super::embedding`]).
//!
//! Through the tie the embedded tet's deformation gradient is a linear function of the host
//! displacements,
//!
//! ```text
//! F = I + sum_p u_p (x) dN_p/dX = I + sum_m u_m (x) G_m,     G_m = sum_p w_pm dN_p/dX,
//! ```
//!
//! so the element is a tet4 written on the (up to 16) host nodes its vertices lie in: residual
//! `r_m = V B_m^T S` and tangent `K_mn = V (B_m^T C B_n + (G_m . S G_n) I)`, which is the
//! transfer `T^T K T` of the embedded tet's stiffness onto the host through the constraint.
//!
//! # The overlap
//!
//! The host mesh already fills the lesion's volume with host tissue. To make the overlap
//! behave as lesion tissue the embedded element carries the *difference* of the isochoric
//! strain energies, `W_lesion,iso(C) - W_host,iso(C)`, and no volumetric term: host plus
//! embedded element then store `W_lesion,iso + U_host(J)` in the lesion's volume. The
//! near-incompressibility stays with the host's (mixed, locking-free) formulation; an embedded
//! volumetric term would re-impose `J = 1` on each host tet the lesion covers and lock it.
//! The lesion's weight is the host's (the density difference is neglected).

use super::kinematics::{geometric_factor, strain_displacement};
use super::{deformation_gradient, ElementFailure, ElementOutput, TetGeometry};
use crate::material::isochoric_response;
use crate::material::Material;
use nalgebra::{Matrix3, Vector3};

/// Most host nodes one embedded tet can touch (4 vertices in 4 different host tets).
pub const MAX_HOSTS: usize = 16;
/// Local unknowns: `MAX_HOSTS` host nodes x 3 displacement components, node-major.
pub const NDOF: usize = 3 * MAX_HOSTS;

/// One embedded tet written on its host nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmbeddedTet {
    /// Host nodes: the first `n_hosts` are distinct; the rest repeat the first (with zero
    /// gradient, so they contribute nothing).
    pub hosts: [usize; MAX_HOSTS],
    pub n_hosts: usize,
    /// `G_m`, the embedded tet's shape-function gradients carried to host node `m`.
    pub grad: [Vector3<f64>; MAX_HOSTS],
    /// Reference volume of the embedded tet, mm^3.
    pub volume: f64,
}

impl EmbeddedTet {
    /// `geom`: the embedded tet's reference geometry; `ties[p]`: host nodes and weights of
    /// its vertex `p`.
    pub fn new(geom: &TetGeometry, ties: [([usize; 4], [f64; 4]); 4]) -> Self {
        let mut hosts = [ties[0].0[0]; MAX_HOSTS];
        let mut grad = [Vector3::zeros(); MAX_HOSTS];
        let mut n_hosts = 0;
        for (p, (nodes, weights)) in ties.iter().enumerate() {
            for (&m, &w) in nodes.iter().zip(weights) {
                let slot = match hosts[..n_hosts].iter().position(|&h| h == m) {
                    Some(s) => s,
                    None => {
                        hosts[n_hosts] = m;
                        n_hosts += 1;
                        n_hosts - 1
                    }
                };
                grad[slot] += geom.grad[p] * w;
            }
        }
        Self {
            hosts,
            n_hosts,
            grad,
            volume: geom.volume,
        }
    }

    /// The 48 displacement unknowns, node-major.
    pub fn dofs(&self) -> [usize; NDOF] {
        std::array::from_fn(|i| 3 * self.hosts[i / 3] + i % 3)
    }
}

/// Energy, residual and tangent of an embedded tet at host displacements `u` (of
/// `et.hosts`), for the isochoric difference `embedded - host` of the two laws.
pub fn embedded_tet(
    et: &EmbeddedTet,
    u: &[Vector3<f64>; MAX_HOSTS],
    embedded: &Material,
    host: &Material,
    out: &mut ElementOutput<NDOF>,
) -> Result<(), ElementFailure> {
    let n = et.n_hosts;
    let f = deformation_gradient(&u[..n], &et.grad[..n]);
    let j = f.determinant();
    if j.is_nan() || j <= 0.0 {
        return Err(ElementFailure::Inverted { jacobian: j });
    }
    let c: Matrix3<f64> = f.transpose() * f;
    let re = isochoric_response(&embedded.law, &c);
    let rh = isochoric_response(&host.law, &c);
    let stress = re.stress - rh.stress;
    let tangent = re.tangent - rh.tangent;
    let v = et.volume;
    out.energy = v * (re.energy - rh.energy);
    out.residual.fill(0.0);
    out.tangent.fill(0.0);
    for a in 0..n {
        let ba = strain_displacement(&f, &et.grad[a]);
        let fa = ba.transpose() * stress * v;
        for k in 0..3 {
            out.residual[3 * a + k] = fa[k];
        }
        let cb = tangent * ba;
        for b in 0..n {
            let bb = strain_displacement(&f, &et.grad[b]);
            let kab = bb.transpose() * cb * v;
            let geo = v * geometric_factor(&et.grad[b], &stress, &et.grad[a]);
            for i in 0..3 {
                for k in 0..3 {
                    out.tangent[(3 * b + i, 3 * a + k)] =
                        kab[(i, k)] + if i == k { geo } else { 0.0 };
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{Law, NeoHookean};

    fn materials() -> (Material, Material) {
        let lesion = Material::new(Law::NeoHookean(NeoHookean { c10: 4.2 }), 400.0, 1000.0);
        let host = Material::new(Law::NeoHookean(NeoHookean { c10: 1.1 }), 100.0, 1000.0);
        (lesion, host)
    }

    /// An embedded tet whose vertices sit in two host tets sharing a face (5 host nodes).
    fn straddling() -> (EmbeddedTet, [Vector3<f64>; MAX_HOSTS]) {
        let geom = TetGeometry::new([
            [0.2, 0.2, 0.1],
            [0.6, 0.1, 0.2],
            [0.1, 0.5, 0.3],
            [0.3, 0.3, -0.4],
        ])
        .unwrap();
        // host tets (0,1,2,3) above z = 0 and (0,1,2,4) below; weights by hand-made barycentric
        // coordinates that sum to 1 (the kernel does not need them to be geometric)
        let up = |w: [f64; 4]| ([0, 1, 2, 3], w);
        let ties = [
            up([0.5, 0.2, 0.2, 0.1]),
            up([0.2, 0.6, 0.0, 0.2]),
            up([0.3, 0.1, 0.3, 0.3]),
            ([0, 1, 2, 4], [0.3, 0.3, 0.2, 0.2]),
        ];
        let et = EmbeddedTet::new(&geom, ties);
        let mut u = [Vector3::zeros(); MAX_HOSTS];
        for (m, um) in u.iter_mut().enumerate().take(et.n_hosts) {
            let s = m as f64;
            *um = Vector3::new(0.03 * s, -0.02 * s * s, 0.05 - 0.01 * s);
        }
        (et, u)
    }

    #[test]
    fn the_host_gradients_reproduce_the_tie_and_sum_to_zero() {
        let (et, _) = straddling();
        assert_eq!(et.n_hosts, 5);
        // sum_m G_m = sum_p dN_p/dX (the weights of each vertex sum to 1) = 0
        let s: Vector3<f64> = et.grad.iter().sum();
        assert!(s.norm() < 1e-12, "{s}");
        let (lesion, host) = materials();
        let mut out = ElementOutput::<NDOF>::zeros();
        let u0 = [Vector3::zeros(); MAX_HOSTS];
        embedded_tet(&et, &u0, &lesion, &host, &mut out).unwrap();
        assert!(
            out.residual.norm() < 1e-12,
            "no stress in the reference state"
        );
    }

    #[test]
    fn tangent_matches_finite_differences_of_the_residual() {
        let (et, u) = straddling();
        let (lesion, host) = materials();
        let mut out = ElementOutput::<NDOF>::zeros();
        embedded_tet(&et, &u, &lesion, &host, &mut out).unwrap();
        let k = out.tangent;
        let h = 1e-6;
        let mut worst: f64 = 0.0;
        for col in 0..3 * et.n_hosts {
            let (mut up, mut dn) = (u, u);
            up[col / 3][col % 3] += h;
            dn[col / 3][col % 3] -= h;
            let mut o1 = ElementOutput::<NDOF>::zeros();
            let mut o2 = ElementOutput::<NDOF>::zeros();
            embedded_tet(&et, &up, &lesion, &host, &mut o1).unwrap();
            embedded_tet(&et, &dn, &lesion, &host, &mut o2).unwrap();
            for row in 0..NDOF {
                let fd = (o1.residual[row] - o2.residual[row]) / (2.0 * h);
                worst = worst.max((fd - k[(row, col)]).abs());
            }
            // the residual is the derivative of the energy
            let fd_e = (o1.energy - o2.energy) / (2.0 * h);
            assert!(
                (fd_e - out.residual[col]).abs() < 1e-7 * (1.0 + out.residual[col].abs()),
                "dW/du {fd_e} vs residual {}",
                out.residual[col]
            );
        }
        let scale = k.abs().max();
        assert!(
            worst < 1e-6 * scale,
            "tangent error {worst} (scale {scale})"
        );
        // padding slots carry nothing
        for i in 3 * et.n_hosts..NDOF {
            assert_eq!(out.residual[i], 0.0);
        }
    }

    #[test]
    fn equal_laws_cancel() {
        let (et, u) = straddling();
        let (_, host) = materials();
        let mut out = ElementOutput::<NDOF>::zeros();
        embedded_tet(&et, &u, &host, &host, &mut out).unwrap();
        assert_eq!(out.energy, 0.0);
        assert!(out.residual.norm() == 0.0 && out.tangent.norm() == 0.0);
    }
}
