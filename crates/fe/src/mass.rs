//! The consistent mass matrix of the linear tetrahedron: `M_ab = rho V (1 + delta_ab) / 20`
//! per element (times the 3x3 identity), stored node by node. Units: kg (density kg/m^3 and
//! lengths in mm), so that `M a` with `a` in mm/s^2 is a force in mN.
//!
//! The bubble of the mixed element carries no mass: it is condensed statically (its inertia
//! is of higher order in the element size).

use super::dofs::NONE;
use super::model::Model;
use super::pattern::Pattern;

/// Node-by-node consistent mass in compressed rows (`rows[a]..rows[a+1]` index `cols`/`mass`).
#[derive(Debug, Clone)]
pub struct NodalMass {
    pub rows: Vec<usize>,
    pub cols: Vec<usize>,
    pub mass: Vec<f64>,
}

impl NodalMass {
    pub fn new(model: &Model) -> Self {
        let mesh = &model.mesh;
        let n = mesh.n_nodes();
        let mut adj: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        for (e, t) in mesh.tets.iter().enumerate() {
            let rho = model.material_of(e).density_kg_m3 * 1e-9; // kg/mm^3
            let m = rho * mesh.tet_volume(e) / 20.0;
            for a in 0..4 {
                for b in 0..4 {
                    let v = if a == b { 2.0 * m } else { m };
                    adj[t[a]].push((t[b], v));
                }
            }
        }
        let mut rows = Vec::with_capacity(n + 1);
        let mut cols = Vec::new();
        let mut mass = Vec::new();
        rows.push(0);
        for row in &mut adj {
            row.sort_by_key(|p| p.0);
            let mut last = usize::MAX;
            for &(c, v) in row.iter() {
                if c == last {
                    if let Some(m) = mass.last_mut() {
                        *m += v;
                    }
                } else {
                    cols.push(c);
                    mass.push(v);
                    last = c;
                }
            }
            rows.push(cols.len());
        }
        Self { rows, cols, mass }
    }

    /// `y = M x` for nodal 3-vectors stored as `3 n + k`.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        for a in 0..self.rows.len() - 1 {
            let mut s = [0.0; 3];
            for p in self.rows[a]..self.rows[a + 1] {
                let b = self.cols[p];
                let m = self.mass[p];
                for k in 0..3 {
                    s[k] += m * x[3 * b + k];
                }
            }
            y[3 * a..3 * a + 3].copy_from_slice(&s);
        }
    }

    /// Where the free–free entries of `M` (times the 3x3 identity) sit among the values of
    /// the tangent `pattern` whose equation numbers are `eq` (`3 n + k`, `NONE` when
    /// constrained), with their mass.
    pub fn value_positions(&self, eq: &[u32], pattern: &Pattern) -> Vec<(usize, f64)> {
        let mut out = Vec::new();
        for a in 0..self.rows.len() - 1 {
            for p in self.rows[a]..self.rows[a + 1] {
                let b = self.cols[p];
                for k in 0..3 {
                    let (qi, qj) = (eq[3 * a + k], eq[3 * b + k]);
                    if qi == NONE || qj == NONE {
                        continue;
                    }
                    let (lo, hi) = (
                        pattern.col_ptr[qj as usize],
                        pattern.col_ptr[qj as usize + 1],
                    );
                    if let Ok(pos) = pattern.row_idx[lo..hi].binary_search(&(qi as usize)) {
                        out.push((lo + pos, self.mass[p]));
                    }
                }
            }
        }
        out
    }

    /// Total mass, kg.
    pub fn total(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// `x . M x / 2`.
    pub fn kinetic_energy(&self, v: &[f64]) -> f64 {
        let mut mv = vec![0.0; 3 * (self.rows.len() - 1)];
        self.apply(v, &mut mv);
        0.5 * v.iter().zip(&mv).map(|(a, b)| a * b).sum::<f64>()
    }
}
