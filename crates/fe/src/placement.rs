//! Tets set into a body that had already deformed: an implant placed in its inflated pocket
//! (seed 003's Ω₁ → Ω₂). Such a tet is stress-free with its corners at `X + s`, where it was
//! built, not at the reference `X` of the nodes it shares with the body; its deformation
//! gradient is measured from there,
//!
//! ```text
//! F = ∂x/∂Y = I + Σ_a (u_a − s_a) ⊗ ∇_Y N_a,     Y_a = X_a + s_a,                  (1)
//! ```
//!
//! so its kernel sees the displacement from the placement, `u − s`, on the geometry of `Y`.
//! The shift is a constant: residual and tangent are the kernel's own.

use crate::mesh::Mesh;
use nalgebra::Vector3;

/// Tets stress-free at their corners' reference positions moved by `shift_mm`.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    pub name: String,
    pub tets: Vec<usize>,
    /// Per tet (in `tets` order), the shift `s` of Eq. 1 of each corner, mm.
    pub shift_mm: Vec<[[f64; 3]; 4]>,
}

/// Every placed tet's shift, looked up by tet.
#[derive(Debug, Clone, Default)]
pub struct TetShifts {
    /// Per tet, its index in `shift` or [`u32::MAX`].
    index: Vec<u32>,
    shift: Vec<[Vector3<f64>; 4]>,
}

/// A placement that does not fit its mesh.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlacementError {
    #[error("placement '{0}': its tets and shifts differ in number")]
    Count(String),
    #[error("placement '{name}': tet {tet} is not in the mesh or placed twice")]
    Tet { name: String, tet: usize },
}

impl TetShifts {
    pub fn new(n_tets: usize, placements: &[Placement]) -> Result<Self, PlacementError> {
        let mut out = Self {
            index: vec![u32::MAX; if placements.is_empty() { 0 } else { n_tets }],
            shift: Vec::new(),
        };
        for p in placements {
            if p.tets.len() != p.shift_mm.len() {
                return Err(PlacementError::Count(p.name.clone()));
            }
            for (&e, s) in p.tets.iter().zip(&p.shift_mm) {
                match out.index.get_mut(e) {
                    Some(i) if *i == u32::MAX => *i = out.shift.len() as u32,
                    _ => {
                        return Err(PlacementError::Tet {
                            name: p.name.clone(),
                            tet: e,
                        })
                    }
                }
                out.shift.push(s.map(Vector3::from));
            }
        }
        Ok(out)
    }

    /// The shifts of tet `e`'s corners, if it is placed.
    #[inline]
    pub fn get(&self, e: usize) -> Option<&[Vector3<f64>; 4]> {
        match self.index.get(e) {
            Some(&i) if i != u32::MAX => self.shift.get(i as usize),
            _ => None,
        }
    }

    /// The corners at which tet `e` is stress-free (`Y` of Eq. 1).
    pub fn corners(&self, mesh: &Mesh, e: usize) -> [[f64; 3]; 4] {
        let t = mesh.tets[e];
        let x = t.map(|n| mesh.nodes[n]);
        match self.get(e) {
            None => x,
            Some(s) => std::array::from_fn(|a| std::array::from_fn(|k| x[a][k] + s[a][k])),
        }
    }

    /// The displacement from the placement, `u − s`, that tet `e`'s kernel takes.
    #[inline]
    pub fn from_placement(&self, e: usize, u: [Vector3<f64>; 4]) -> [Vector3<f64>; 4] {
        match self.get(e) {
            None => u,
            Some(s) => std::array::from_fn(|a| u[a] - s[a]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::Material;
    use crate::mesh::generate::box_mesh;
    use crate::model::{Formulation, Model};
    use crate::system::System;

    /// Residual and energy of `model` at displacement `u` per node (pressures zero).
    fn residual(model: &Model, u: &[[f64; 3]]) -> (Vec<f64>, f64) {
        let mut sys = System::new(model).unwrap();
        let mut x = vec![0.0; sys.dofs.n_dofs];
        for (n, d) in u.iter().enumerate() {
            x[3 * n..3 * n + 3].copy_from_slice(d);
        }
        let mut state = sys.initial_state();
        let mut r = vec![0.0; sys.dofs.n_dofs];
        let w = sys.evaluate(&x, &mut state, 1.0, &mut r, None).unwrap();
        (r, w)
    }

    #[test]
    fn a_placed_body_is_stress_free_where_it_was_set_and_strains_from_there() {
        let mesh = box_mesh(2.0, 3.0, 1.5, [2, 2, 2]);
        // where the tets were set in: the block sheared and stretched, then moved
        let at = |x: [f64; 3]| {
            [
                0.3 * x[1] + 0.1 * x[0] + 1.0,
                -0.05 * x[1],
                0.2 * x[2] * x[0],
            ]
        };
        let s: Vec<[f64; 3]> = mesh.nodes.iter().map(|&x| at(x)).collect();
        let w: Vec<[f64; 3]> = mesh
            .nodes
            .iter()
            .map(|x| [0.02 * x[2], 0.03 * x[0] * x[1], -0.04 * x[1]])
            .collect();
        for formulation in [Formulation::Tet4, Formulation::Mini] {
            let material = Material::elastic(3.0, 0.45, 1000.0);
            let mut placed = Model::new(mesh.clone(), vec![material], formulation);
            placed.placements = vec![Placement {
                name: "implant".into(),
                tets: (0..mesh.n_tets()).collect(),
                shift_mm: mesh.tets.iter().map(|t| t.map(|n| s[n])).collect(),
            }];
            let (r, energy) = residual(&placed, &s);
            assert!(r.iter().all(|v| v.abs() < 1e-13), "{formulation:?}");
            assert!(energy.abs() < 1e-13);
            // moved on by w: the residual of the same body built at X + s and moved by w
            let moved: Vec<[f64; 3]> = s
                .iter()
                .zip(&w)
                .map(|(a, b)| std::array::from_fn(|k| a[k] + b[k]))
                .collect();
            let (r, energy) = residual(&placed, &moved);
            let mut built = mesh.clone();
            built.nodes = built
                .nodes
                .iter()
                .zip(&s)
                .map(|(x, d)| std::array::from_fn(|k| x[k] + d[k]))
                .collect();
            let plain = Model::new(built, vec![material], formulation);
            let (q, plain_energy) = residual(&plain, &w);
            let scale = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(scale > 1e-3);
            for (a, b) in r.iter().zip(&q) {
                assert!((a - b).abs() < 1e-12 * scale, "{formulation:?}: {a} vs {b}");
            }
            assert!((energy - plain_energy).abs() < 1e-12 * plain_energy.abs());
        }
    }

    #[test]
    fn a_placed_tet_is_looked_up_and_a_bad_one_refused() {
        let p = Placement {
            name: "implant".into(),
            tets: vec![2],
            shift_mm: vec![[[1.0, 0.0, 0.0]; 4]],
        };
        let s = TetShifts::new(3, std::slice::from_ref(&p)).unwrap();
        assert!(s.get(0).is_none());
        assert_eq!(s.get(2).unwrap()[3], Vector3::new(1.0, 0.0, 0.0));
        let u = s.from_placement(2, [Vector3::new(1.5, 2.0, 0.0); 4]);
        assert_eq!(u[0], Vector3::new(0.5, 2.0, 0.0));
        let twice = Placement {
            tets: vec![2, 2],
            shift_mm: vec![[[0.0; 3]; 4]; 2],
            ..p.clone()
        };
        assert!(TetShifts::new(3, &[twice]).is_err());
        let outside = Placement {
            tets: vec![3],
            ..p.clone()
        };
        assert!(TetShifts::new(3, &[outside]).is_err());
        let count = Placement {
            shift_mm: vec![],
            ..p
        };
        assert_eq!(
            TetShifts::new(3, &[count]).err(),
            Some(PlacementError::Count("implant".into()))
        );
    }
}
