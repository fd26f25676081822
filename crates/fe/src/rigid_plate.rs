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
//! and nothing where `g >= 0`. With a smoothing width `ε > 0` the law's stiffness ramps from
//! 0 at `g = 0` to `k` at `g = −ε` instead of jumping at `g = 0` (a smoothed penalty, after
//! Wriggers, *Computational Contact Mechanics*, 2nd ed., §10.3):
//!
//! ```text
//! ψ(g) = k (−g)^3 / (6 ε)                  for −ε < g < 0,
//! ψ(g) = k (g + ε/2)^2 / 2 + k ε^2 / 24     for g <= −ε,
//! ```
//!
//! so that force and stiffness are continuous, both still vanish at `g = 0` (a node that
//! only touches the plate feels nothing), and past `−ε` the law is the sharp one shifted by
//! `ε / 2` of penetration. Newton's method no longer meets a jump of the tangent where a node
//! touches down.
//!
//! Frictionless, so the breast slides freely along the plate. The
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
    /// Width `ε` of the smoothed penalty, mm (0: the sharp law).
    pub smoothing_mm: f64,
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
        let law = penalty_law(self.gap(x, t), self.penalty_mn_per_mm, self.smoothing_mm)?;
        Some(self.along_normal(law))
    }

    /// The response of a node *held* in contact (see [`held_penalty_law`]) at current
    /// position `x`: the same as [`RigidPlate::node_response`] past the smoothing band, and
    /// the law continued past `g = −ε` (a spring to the plane that also pulls) elsewhere.
    pub fn held_response(&self, x: &Vector3<f64>, t: f64) -> NodeContact {
        self.along_normal(held_penalty_law(
            self.gap(x, t),
            self.penalty_mn_per_mm,
            self.smoothing_mm,
        ))
    }

    /// A law's `(ψ, dψ/dg, d²ψ/dg²)` as a node's energy, residual `ψ' n` and tangent
    /// `ψ'' n n^T`.
    fn along_normal(&self, (energy, force, stiffness): (f64, f64, f64)) -> NodeContact {
        let n = self.unit_normal();
        NodeContact {
            energy,
            residual: n * force,
            tangent: n * n.transpose() * stiffness,
        }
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

/// The penalty law at gap `g` for stiffness `k` and smoothing width `eps` (module docs):
/// `(ψ, dψ/dg, d²ψ/dg²)`, or `None` where it is zero (`g >= 0`, or `g` not finite).
pub fn penalty_law(g: f64, k: f64, eps: f64) -> Option<(f64, f64, f64)> {
    let eps = eps.max(0.0);
    if !g.is_finite() || g >= 0.0 {
        return None;
    }
    if g <= -eps {
        return Some(held_penalty_law(g, k, eps));
    }
    let d = -g;
    Some((
        k * d * d * d / (6.0 * eps),
        -k * d * d / (2.0 * eps),
        k * d / eps,
    ))
}

/// The penalty law of a node held in contact: the law past the band, `g <= −ε`,
/// continued to every gap,
///
/// ```text
/// ψ(g) = k (g + ε/2)^2 / 2 + k ε^2 / 24,
/// ```
///
/// so a held node that has left the plate is pulled back to it. The Newton iteration holds a
/// node that flips in and out of contact from one iterate to the next
/// (`solver::chatter`) and lets it go once the iterates have converged with it on the
/// pulling side. `(ψ, dψ/dg, d²ψ/dg²)`; all zero for a gap that is not finite.
pub fn held_penalty_law(g: f64, k: f64, eps: f64) -> (f64, f64, f64) {
    if !g.is_finite() {
        return (0.0, 0.0, 0.0);
    }
    let eps = eps.max(0.0);
    let s = g + 0.5 * eps;
    (0.5 * k * s * s + k * eps * eps / 24.0, k * s, k)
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
            smoothing_mm: 0.0,
        }
    }

    /// The held law is the law past the band, continued: equal to it for `g <= −ε`, a
    /// spring that pulls for `g > −ε`, with consistent derivatives.
    #[test]
    fn the_held_law_continues_the_law_past_the_band() {
        let (k, eps) = (40.0, 0.2);
        for g in [-0.7, -0.3, -0.2] {
            let (a, b) = (penalty_law(g, k, eps).unwrap(), held_penalty_law(g, k, eps));
            assert!((a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12 && a.2 == b.2);
        }
        let h = 1e-6;
        for g in [-0.15, 0.0, 0.05, 0.3] {
            let (e, f, s) = held_penalty_law(g, k, eps);
            let (ep, fp, _) = held_penalty_law(g + h, k, eps);
            let (em, fm, _) = held_penalty_law(g - h, k, eps);
            assert!(e > 0.0 && s == k);
            assert!(((ep - em) / (2.0 * h) - f).abs() < 1e-6, "dψ at {g}");
            assert!(((fp - fm) / (2.0 * h) - s).abs() < 1e-5, "d²ψ at {g}");
        }
        // past the band's middle it pulls the node back to the plate
        assert!(held_penalty_law(0.3, k, eps).1 > 0.0);
        assert!(held_penalty_law(0.3, k, 0.0).1 == k * 0.3);
        // a held node on the plate's free side feels the pull, the plate's own law nothing
        let p = plate();
        let x = Vector3::new(0.0, 9.0, 0.0); // 1 mm in front of the plane at t = 0
        assert!(p.node_response(&x, 0.0).is_none());
        let held = p.held_response(&x, 0.0);
        assert!((held.residual - Vector3::new(0.0, -50.0, 0.0)).norm() < 1e-9);
    }

    /// The smoothed law: its derivatives by central differences across the band and past it,
    /// continuity at both ends of the band, the sharp law shifted by `ε / 2` past `−ε`, and
    /// nothing from `g = 0` on.
    #[test]
    fn the_smoothed_penalty_is_consistent_and_joins_the_sharp_law() {
        let (k, eps) = (40.0, 0.2);
        let law = |g: f64| penalty_law(g, k, eps).unwrap_or((0.0, 0.0, 0.0));
        let h = 1e-6;
        for g in [-0.7, -0.25, -0.19, -0.1, -0.05, -0.01] {
            let (e, f, s) = law(g);
            let (ep, fp, _) = law(g + h);
            let (em, fm, _) = law(g - h);
            assert!(((ep - em) / (2.0 * h) - f).abs() < 1e-6, "dψ at {g}");
            assert!(((fp - fm) / (2.0 * h) - s).abs() < 1e-5, "d²ψ at {g}");
            assert!(e > 0.0 && f < 0.0 && s > 0.0);
        }
        for g in [-eps, 0.0] {
            let (a, b) = (law(g - 1e-9), law(g + 1e-9));
            assert!(
                (a.0 - b.0).abs() < 1e-7 && (a.1 - b.1).abs() < 1e-6,
                "C1 at {g}"
            );
            assert!((a.2 - b.2).abs() < 1e-6, "stiffness continuous at {g}");
        }
        let (_, f, s) = law(-0.5);
        assert!(
            (f - k * (-0.5 + eps / 2.0)).abs() < 1e-12 && s == k,
            "past -eps"
        );
        assert!(penalty_law(0.0, k, eps).is_none() && penalty_law(1.0, k, eps).is_none());
        assert!(penalty_law(f64::NAN, k, eps).is_none());
        // eps = 0 is the sharp law
        assert_eq!(
            penalty_law(-0.3, k, 0.0),
            Some((0.5 * k * 0.09, -0.3 * k, k))
        );
        assert!(penalty_law(0.0, k, 0.0).is_none());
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
