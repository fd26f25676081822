//! Incremental stabilization: springs that tie each node to its last converged position
//! while the load is applied, and the settling at full load that removes them.
//!
//! A breast squeezed between frictionless plates is held along some modes (a sideways shear,
//! a rigid slide) by nothing but contact, and only once the contact has grown; a bra's
//! fabric is slack until its pre-tension and the breast's weight stretch it. With
//! [`StaticOptions::stabilization`](super::StaticOptions::stabilization) `= c > 0` every free
//! displacement unknown carries a spring `k = c μ_max h` (mN/mm; `μ_max` the largest initial
//! shear modulus, `h` the mean edge length) to its position at the start of the increment (the
//! mesh's vertices and the parts' own nodes):
//!
//! ```text
//! R_k(x) = R(x) + k (x − x_ref),        K_k = K + k I,
//! ```
//!
//! so the stabilized equilibrium carries the springs' forces `k (x − x_ref)`, proportional to
//! the last increment's motion (hence a short last increment,
//! [`FINAL_INCREMENT`](super::rules::FINAL_INCREMENT)).
//!
//! **Settling** (`settling.rs`). At full load, increments at fixed `t = 1` drop the springs
//! (`k = 0`), or if that does not converge step them down (a tenth, a hundredth, a
//! thousandth, none; [`SETTLING_FACTORS`](super::rules::SETTLING_FACTORS)). Their
//! corrections are capped at one element length per node
//! ([`cap_nodal_step`]): without the springs the tangent may be nearly singular or indefinite
//! along the mode they held, and a full Newton step along it lands far outside where its
//! contact set holds. When dropping the springs makes the residual grow
//! ([`SETTLING_GROWTH`](super::rules::SETTLING_GROWTH)), the springs were all that held that
//! mode (the state is unstable without them): the last settled state is kept, and its
//! residual without the springs reported.

use crate::dofs::{largest_move, NONE};
use crate::system::System;

/// The springs of [`StaticOptions::stabilization`](super::StaticOptions::stabilization):
/// residual `k (x - x_ref)` and tangent `k I` on every free displacement unknown.
pub(super) struct Stabilizer {
    /// Spring per node and direction, mN/mm.
    pub k: f64,
    /// Position of each equation's diagonal in the tangent values.
    diagonal: Vec<usize>,
    /// The last converged state.
    x_ref: Vec<f64>,
    /// The unknowns with springs: the vertices' displacements (`0..3 n_vertices`) and the
    /// parts' own nodes' (fabric and wire nodes not tied to the mesh, `parts`): a slack
    /// fabric has no stiffness across its surface until it is stretched or touches, and the
    /// springs hold it as they hold the body. Pressures, edge nodes of quadratic elements and
    /// rotations are left alone.
    n_displacement: usize,
    parts: std::ops::Range<usize>,
}

impl Stabilizer {
    /// The springs `k = stabilization * μ_max * h` of a system, or `None` when off.
    pub fn for_options(sys: &System, stabilization: f64) -> Option<Self> {
        if stabilization <= 0.0 {
            return None;
        }
        let model = sys.model;
        let mu = model
            .materials
            .iter()
            .map(|m| m.initial_shear_modulus())
            .fold(0.0, f64::max);
        let k = stabilization * mu * model.mesh.mean_edge_length();
        Some(Self::new(sys, k, sys.dofs.n_dofs))
    }

    fn new(sys: &System, k: f64, n_dofs: usize) -> Self {
        let p = &sys.assembler.pattern;
        let diagonal = (0..p.n)
            .map(|q| {
                let rows = &p.row_idx[p.col_ptr[q]..p.col_ptr[q + 1]];
                p.col_ptr[q] + rows.binary_search(&q).unwrap_or(0)
            })
            .collect();
        Self {
            k,
            diagonal,
            x_ref: vec![0.0; n_dofs],
            n_displacement: 3 * sys.model.mesh.n_nodes(),
            parts: 3 * sys
                .dofs
                .quadratic
                .as_ref()
                .map_or(sys.model.mesh.n_nodes(), |q| q.n_nodes())
                ..3 * sys.dofs.n_disp_nodes,
        }
    }

    /// Ties the springs to `x` (the last converged state).
    pub fn anchor(&mut self, x: &[f64]) {
        self.x_ref.copy_from_slice(x);
    }

    /// Adds the springs to a residual and tangent at `x`.
    pub fn apply(&self, eq: &[u32], x: &[f64], residual: &mut [f64], values: &mut [f64]) {
        if self.k == 0.0 {
            return;
        }
        let springs = (0..self.n_displacement).chain(self.parts.clone());
        for d in springs {
            let q = eq[d];
            if q != NONE {
                residual[d] += self.k * (x[d] - self.x_ref[d]);
                values[self.diagonal[q as usize]] += self.k;
            }
        }
    }
}

/// Scales the correction `du` (by equation; `eq` maps `3 n + k` to equations) so that no
/// node moves more than `cap` mm, and returns the factor. Without its springs the tangent
/// of a breast squeezed between frictionless plates is nearly singular, even indefinite,
/// along a sideways shear: the full Newton step there is tens of millimetres long and
/// lands far outside where the contact set it was computed with holds. Steps of at most an
/// element walk along that mode instead (a trust region in the max norm).
pub(super) fn cap_nodal_step(eq: &[u32], du: &mut [f64], cap: f64) -> f64 {
    let largest = largest_move(eq, du);
    if largest <= cap || !largest.is_finite() {
        return 1.0;
    }
    let scale = cap / largest;
    du.iter_mut().for_each(|v| *v *= scale);
    scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_capped_step_moves_no_node_farther_than_the_cap_and_keeps_its_direction() {
        // three nodes; node 1's y is constrained
        let eq = [0, 1, 2, 3, NONE, 4, 5, 6, 7];
        let mut du = vec![3.0, 4.0, 0.0, 1.0, 0.5, 0.2, 0.1, 0.0];
        let before = du.clone();
        let scale = cap_nodal_step(&eq, &mut du, 2.5);
        // the largest node moves |(3, 4, 0)| = 5
        assert!((scale - 0.5).abs() < 1e-15);
        for (a, b) in du.iter().zip(&before) {
            assert!((a - 0.5 * b).abs() < 1e-15);
        }
        let largest = eq
            .chunks_exact(3)
            .map(|n| {
                n.iter()
                    .filter(|&&q| q != NONE)
                    .map(|&q| du[q as usize].powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max);
        assert!((largest - 2.5).abs() < 1e-12);
        // a step within the cap is left alone
        let mut small = vec![0.1; 8];
        assert_eq!(cap_nodal_step(&eq, &mut small, 2.5), 1.0);
        assert!(small.iter().all(|&v| v == 0.1));
    }
}
