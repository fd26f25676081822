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
//! The shift does not depend on `u`: residual and tangent are the kernel's own.
//!
//! A placed body may also have a rest shape of its own, different from where it was built
//! (an implant of a catalogue's shape in a pocket inflated to its volume): its stress-free
//! corners then move from `X + s` to `X + s_rest` as `rest_curve(t)` goes from 0 to 1,
//! `s(t) = s + (s_rest − s) rest_curve(t)`, so the solve starts in equilibrium where it was
//! built and ends with the body pulling towards its own shape.

use crate::load_curve::LoadCurve;
use crate::mesh::Mesh;
use nalgebra::Vector3;

/// Tets stress-free at their corners' reference positions moved by `shift_mm`.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    pub name: String,
    pub tets: Vec<usize>,
    /// Per tet (in `tets` order), the shift `s` of Eq. 1 of each corner, mm.
    pub shift_mm: Vec<[[f64; 3]; 4]>,
    /// Per tet, the shift of its own rest shape, reached along `rest_curve` (`None`: it stays
    /// stress-free where it was built).
    pub rest_shift_mm: Option<Vec<[[f64; 3]; 4]>>,
    pub rest_curve: LoadCurve,
}

impl Placement {
    /// Tets stress-free where they were built (`shift_mm`), for good.
    pub fn built(name: &str, tets: Vec<usize>, shift_mm: Vec<[[f64; 3]; 4]>) -> Self {
        Self {
            name: name.to_string(),
            tets,
            shift_mm,
            rest_shift_mm: None,
            rest_curve: LoadCurve::ramp(),
        }
    }
}

/// Every placed tet's shift at the current pseudo-time, looked up by tet.
#[derive(Debug, Clone, Default)]
pub struct TetShifts {
    /// Per tet, its index in `shift` or [`u32::MAX`].
    index: Vec<u32>,
    shift: Vec<[Vector3<f64>; 4]>,
    /// The placed tets whose shift moves.
    moving: Vec<MovingShift>,
    curves: Vec<LoadCurve>,
    /// The pseudo-time `shift` is at.
    time: f64,
}

/// A placed tet whose shift moves from `start` to `end` along its placement's curve.
#[derive(Debug, Clone)]
struct MovingShift {
    /// Its index in [`TetShifts::shift`].
    slot: usize,
    tet: usize,
    start: [Vector3<f64>; 4],
    end: [Vector3<f64>; 4],
    placement: usize,
}

/// A placement that does not fit its mesh.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlacementError {
    #[error("placement '{0}': its tets and shifts differ in number")]
    Count(String),
    #[error("placement '{name}': tet {tet} is not in the mesh or placed twice")]
    Tet { name: String, tet: usize },
    #[error("placement '{0}': its rest shifts differ in number from its tets, or its curve is not valid")]
    Rest(String),
}

impl TetShifts {
    pub fn new(n_tets: usize, placements: &[Placement]) -> Result<Self, PlacementError> {
        let mut out = Self {
            index: vec![u32::MAX; if placements.is_empty() { 0 } else { n_tets }],
            ..Default::default()
        };
        for (k, p) in placements.iter().enumerate() {
            if p.tets.len() != p.shift_mm.len() {
                return Err(PlacementError::Count(p.name.clone()));
            }
            if let Some(rest) = &p.rest_shift_mm {
                if rest.len() != p.tets.len() || !p.rest_curve.is_valid() {
                    return Err(PlacementError::Rest(p.name.clone()));
                }
            }
            out.curves.push(p.rest_curve.clone());
            for (i, (&e, s)) in p.tets.iter().zip(&p.shift_mm).enumerate() {
                match out.index.get_mut(e) {
                    Some(i) if *i == u32::MAX => *i = out.shift.len() as u32,
                    _ => {
                        return Err(PlacementError::Tet {
                            name: p.name.clone(),
                            tet: e,
                        })
                    }
                }
                if let Some(rest) = &p.rest_shift_mm {
                    out.moving.push(MovingShift {
                        slot: out.shift.len(),
                        tet: e,
                        start: s.map(Vector3::from),
                        end: rest[i].map(Vector3::from),
                        placement: k,
                    });
                }
                out.shift.push(s.map(Vector3::from));
            }
        }
        Ok(out)
    }

    /// Moves the shifts to pseudo-time `t`; true when some changed (the geometry of
    /// [`Self::moving_tets`] must follow).
    pub fn set_time(&mut self, t: f64) -> bool {
        let changed = t != self.time && !self.moving.is_empty();
        self.time = t;
        if changed {
            for m in &self.moving {
                let c = self.curves[m.placement].value(t);
                self.shift[m.slot] =
                    std::array::from_fn(|j| m.start[j] + (m.end[j] - m.start[j]) * c);
            }
        }
        changed
    }

    /// The placed tets pulled towards a rest shape of their own.
    pub fn moving_tets(&self) -> impl Iterator<Item = usize> + '_ {
        self.moving.iter().map(|m| m.tet)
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

    /// Residual and energy of `model` at displacement `u` per node (pressures zero), at t = 1.
    fn residual(model: &Model, u: &[[f64; 3]]) -> (Vec<f64>, f64) {
        residual_at(model, u, 1.0)
    }

    fn residual_at(model: &Model, u: &[[f64; 3]], t: f64) -> (Vec<f64>, f64) {
        let mut sys = System::new(model).unwrap();
        let mut x = vec![0.0; sys.dofs.n_dofs];
        for (n, d) in u.iter().enumerate() {
            x[3 * n..3 * n + 3].copy_from_slice(d);
        }
        let mut state = sys.initial_state();
        let mut r = vec![0.0; sys.dofs.n_dofs];
        let w = sys.evaluate(&x, &mut state, t, &mut r, None).unwrap();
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
            placed.placements = vec![Placement::built(
                "implant",
                (0..mesh.n_tets()).collect(),
                mesh.tets.iter().map(|t| t.map(|n| s[n])).collect(),
            )];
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

    /// A body built at `X + s` with a rest shape at `X + s_rest`: along its curve it is the
    /// body built at `X + s + (s_rest − s) c(t)`, at the start stress-free where it was built.
    #[test]
    fn a_placed_body_with_a_rest_shape_of_its_own_moves_its_rest_along_the_curve() {
        let mesh = box_mesh(2.0, 3.0, 1.5, [2, 2, 2]);
        let s: Vec<[f64; 3]> = mesh
            .nodes
            .iter()
            .map(|x| [0.1 * x[1], 0.0, 0.05 * x[0]])
            .collect();
        let rest: Vec<[f64; 3]> = mesh.nodes.iter().map(|x| [0.0, 0.0, 0.2 * x[2]]).collect();
        let material = Material::elastic(3.0, 0.45, 1000.0);
        let mut placed = Model::new(mesh.clone(), vec![material], Formulation::Mini);
        placed.placements = vec![Placement {
            rest_shift_mm: Some(mesh.tets.iter().map(|t| t.map(|n| rest[n])).collect()),
            ..Placement::built(
                "implant",
                (0..mesh.n_tets()).collect(),
                mesh.tets.iter().map(|t| t.map(|n| s[n])).collect(),
            )
        }];
        let (r0, w0) = residual_at(&placed, &s, 0.0);
        assert!(r0.iter().all(|v| v.abs() < 1e-13) && w0.abs() < 1e-13);
        for t in [0.5, 1.0] {
            let (r, _) = residual_at(&placed, &s, t);
            let mut built = mesh.clone();
            for (n, x) in built.nodes.iter_mut().enumerate() {
                for k in 0..3 {
                    x[k] += s[n][k] + (rest[n][k] - s[n][k]) * t;
                }
            }
            let moved: Vec<[f64; 3]> = (0..mesh.n_nodes())
                .map(|n| std::array::from_fn(|k| (s[n][k] - rest[n][k]) * t))
                .collect();
            let plain = Model::new(built, vec![material], Formulation::Mini);
            let (q, _) = residual_at(&plain, &moved, t);
            let scale = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(scale > 1e-3);
            for (a, b) in r.iter().zip(&q) {
                assert!((a - b).abs() < 1e-12 * scale, "t {t}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn a_placed_tet_is_looked_up_and_a_bad_one_refused() {
        let p = Placement::built("implant", vec![2], vec![[[1.0, 0.0, 0.0]; 4]]);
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
