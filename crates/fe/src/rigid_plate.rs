//! Frictionless rigid plates (the compression and immobilization paddles of an MRI biopsy or a
//! mammogram) by a node-to-plane penalty.
//!
//! A plate is the plane through `p(t) = point + travel * curve(t)` with unit normal `n`
//! pointing into the admissible side (towards the breast). A slave node at current position
//! `x` has the signed gap `g = (x - p(t)) . n`; where `g < 0` it has crossed the plate and
//! the penalty energy `k g^2 / 2` pushes it back along `n`:
//!
//! * residual (internal minus external force) `r = k g n`, i.e. a contact force `-k g n`,
//! * tangent `k n n^T` (exact: the plane does not turn),
//!
//! and nothing where `g >= 0`. Frictionless, so the breast slides freely along the plate. The
//! penalty leaves a penetration `f / k` for a nodal contact force `f`; [`auto_penalty`] picks
//! `k` from the stiffest material and the mesh size so that it stays far below the element
//! size while the system stays well conditioned. The Newton iteration converges
//! semi-smoothly while the set of nodes in contact changes, and quadratically once it is
//! fixed.

use crate::load_curve::LoadCurve;
use crate::mesh::quadratic::QuadraticTets;
use nalgebra::{Matrix3, Vector3};

/// A rigid, frictionless plane moving by `travel_mm * curve(t)`.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidPlate {
    pub name: String,
    /// Slave nodes (the nodes the plate may touch).
    pub nodes: Vec<usize>,
    /// A point of the plane at `t = 0`, mm.
    pub point_mm: [f64; 3],
    /// Unit normal, pointing into the admissible side (towards the body).
    pub normal: [f64; 3],
    /// Displacement of the plane at `curve = 1`, mm.
    pub travel_mm: [f64; 3],
    pub curve: LoadCurve,
    /// Penalty stiffness per node, mN/mm.
    pub penalty_mn_per_mm: f64,
}

/// One node's contact with a plate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeContact {
    pub energy: f64,
    /// Residual contribution (`k g n`), mN.
    pub residual: Vector3<f64>,
    /// Tangent contribution (`k n n^T`), mN/mm.
    pub tangent: Matrix3<f64>,
}

impl RigidPlate {
    /// A point of the plane at pseudo-time `t`, mm.
    pub fn position(&self, t: f64) -> Vector3<f64> {
        Vector3::from(self.point_mm) + Vector3::from(self.travel_mm) * self.curve.value(t)
    }

    pub fn unit_normal(&self) -> Vector3<f64> {
        let n = Vector3::from(self.normal);
        let len = n.norm();
        if len > 0.0 {
            n / len
        } else {
            n
        }
    }

    /// Signed gap of the current position `x` (negative: crossed the plate), mm.
    pub fn gap(&self, x: &Vector3<f64>, t: f64) -> f64 {
        (x - self.position(t)).dot(&self.unit_normal())
    }

    /// The penalty response of a node at current position `x`, or `None` out of contact.
    pub fn node_response(&self, x: &Vector3<f64>, t: f64) -> Option<NodeContact> {
        let g = self.gap(x, t);
        if g >= 0.0 || !g.is_finite() {
            return None;
        }
        let n = self.unit_normal();
        let k = self.penalty_mn_per_mm;
        Some(NodeContact {
            energy: 0.5 * k * g * g,
            residual: n * (k * g),
            tangent: n * n.transpose() * k,
        })
    }

    /// The slave nodes as the solver sees them: for the quadratic element `q` also the edge
    /// nodes of the slave surface (both vertices slaves), which would otherwise pass through
    /// the plate while the vertices carry all of its force.
    pub fn solver_slaves(&self, q: Option<&QuadraticTets>) -> Vec<usize> {
        match q {
            Some(q) => q.with_edge_nodes(&self.nodes),
            None => self.nodes.clone(),
        }
    }

    /// The force the plate exerts on the body (mN, sum over the nodes in contact), the number
    /// of nodes in contact and the largest penetration (mm), at the current `positions`.
    pub fn reaction(&self, positions: &[Vector3<f64>], t: f64) -> ([f64; 3], usize, f64) {
        let mut force = Vector3::zeros();
        let (mut count, mut depth) = (0, 0.0f64);
        for &node in &self.nodes {
            if let Some(x) = positions.get(node) {
                if let Some(c) = self.node_response(x, t) {
                    force -= c.residual;
                    count += 1;
                    depth = depth.max(-self.gap(x, t));
                }
            }
        }
        (force.into(), count, depth)
    }
}

/// Current positions of displacement nodes: `reference` plus the first `3 n` entries of a
/// solver state `x` (mm).
pub fn current_positions(reference: &[[f64; 3]], x: &[f64]) -> Vec<Vector3<f64>> {
    reference
        .iter()
        .enumerate()
        .map(|(a, p)| Vector3::from_fn(|k, _| p[k] + x.get(3 * a + k).copied().unwrap_or(0.0)))
        .collect()
}

/// A penalty stiffness per node (mN/mm) for a body of initial shear modulus `mu_kpa` and
/// typical edge length `h_mm`: `factor * mu * h` (the stiffness of one element of that size is
/// about `mu h`). With `factor = 100` a nodal force of `mu h^2` penetrates `h / 100`.
pub fn auto_penalty(mu_kpa: f64, h_mm: f64, factor: f64) -> f64 {
    factor * mu_kpa * h_mm
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plate() -> RigidPlate {
        RigidPlate {
            name: "paddle".into(),
            nodes: vec![0],
            point_mm: [0.0, 10.0, 0.0],
            normal: [0.0, -2.0, 0.0],
            travel_mm: [0.0, -4.0, 0.0],
            curve: LoadCurve::ramp(),
            penalty_mn_per_mm: 50.0,
        }
    }

    /// The residual is the derivative of the energy and the tangent that of the residual
    /// (central differences), inside contact; outside there is no response.
    #[test]
    fn penalty_response_is_consistent() {
        let p = plate();
        let t = 0.5; // plane at y = 8, admissible side y < 8
        assert!(p.node_response(&Vector3::new(1.0, 7.9, 3.0), t).is_none());
        let x = Vector3::new(1.0, 8.3, 3.0);
        let c = p.node_response(&x, t).expect("in contact");
        assert!((p.gap(&x, t) + 0.3).abs() < 1e-12);
        let h = 1e-6;
        for i in 0..3 {
            let mut xp = x;
            let mut xm = x;
            xp[i] += h;
            xm[i] -= h;
            let (ep, em) = (
                p.node_response(&xp, t).unwrap(),
                p.node_response(&xm, t).unwrap(),
            );
            let de = (ep.energy - em.energy) / (2.0 * h);
            assert!(
                (de - c.residual[i]).abs() < 1e-6,
                "dE/dx{i} {de} vs {}",
                c.residual[i]
            );
            for j in 0..3 {
                let dr = (ep.residual[j] - em.residual[j]) / (2.0 * h);
                assert!((dr - c.tangent[(j, i)]).abs() < 1e-6);
            }
        }
        // the force pushes the node back to the admissible side (-y)
        let (f, count, depth) = p.reaction(&[x], t);
        assert_eq!(count, 1);
        assert!(
            (f[1] + 50.0 * 0.3).abs() < 1e-9 && (depth - 0.3).abs() < 1e-12,
            "{f:?}"
        );
    }
}
