//! A translation that only inertia holds, fixed the way a dynamic solver fixes it.
//!
//! A body constrained in some directions only (the public NiftySim breast is fixed in z at the
//! chest wall and squeezed between frictionless plates normal to y) can slide freely along
//! the remaining axis: the static problem fixes its shape but not its position along it. An
//! explicit dynamic solver started at rest keeps the mass centre in place along such an axis
//! (no external force acts along it, so the momentum stays zero). The static solve pins one
//! node along the axis and, once converged, translates the whole body so that its mass
//! centre has not moved:
//!
//! `u_k <- u_k - (sum_a m_a u_a,k) / (sum_a m_a)`, with `m_a` the lumped nodal masses
//! (`rho V / 4` per tet and node, the row sums of the consistent mass).
//!
//! The pin carries no reaction, so the translated field is an equally exact solution, as
//! long as nothing else acts along the axis: no other support or prescribed motion in that
//! component, no gravity along it, every plate normal orthogonal to it, and no surface loads
//! (the spec layer checks these).

use super::model::Model;

/// Lumped nodal masses, kg (`rho V / 4` per tet and node).
pub fn lumped_masses(model: &Model) -> Vec<f64> {
    let mesh = &model.mesh;
    let mut m = vec![0.0; mesh.n_nodes()];
    for (e, t) in mesh.tets.iter().enumerate() {
        let share = model.material_of(e).density_kg_m3 * 1e-9 * mesh.tet_volume(e) / 4.0;
        for &a in t {
            m[a] += share;
        }
    }
    m
}

/// Displacement of the mass centre, mm, of the nodal field `x` (`3 a + k`).
pub fn mass_centre_displacement(masses: &[f64], x: &[f64]) -> [f64; 3] {
    let total: f64 = masses.iter().sum();
    let mut c = [0.0; 3];
    if total <= 0.0 {
        return c;
    }
    for (a, &m) in masses.iter().enumerate() {
        for (k, ck) in c.iter_mut().enumerate() {
            *ck += m * x[3 * a + k];
        }
    }
    c.map(|v| v / total)
}

/// Translates the nodal displacements in `x` along the held axes so that the mass centre
/// does not move. Returns the translation removed, mm.
pub fn hold_mass_centre(model: &Model, x: &mut [f64]) -> [f64; 3] {
    if !model.mass_centre_held.iter().any(|&h| h) {
        return [0.0; 3];
    }
    let masses = lumped_masses(model);
    let mut c = mass_centre_displacement(&masses, x);
    for (k, ck) in c.iter_mut().enumerate() {
        if !model.mass_centre_held[k] {
            *ck = 0.0;
            continue;
        }
        for a in 0..masses.len() {
            x[3 * a + k] -= *ck;
        }
    }
    c
}

/// The node that carries the pin of a held axis: the one nearest the mass centre.
pub fn pin_node(model: &Model) -> usize {
    let masses = lumped_masses(model);
    let total: f64 = masses.iter().sum::<f64>().max(1e-300);
    let mut centre = [0.0; 3];
    for (p, &m) in model.mesh.nodes.iter().zip(&masses) {
        for k in 0..3 {
            centre[k] += m * p[k] / total;
        }
    }
    let d2 = |p: &[f64; 3]| (0..3).map(|k| (p[k] - centre[k]).powi(2)).sum::<f64>();
    (0..model.mesh.n_nodes())
        .filter(|&a| masses[a] > 0.0)
        .min_by(|&a, &b| d2(&model.mesh.nodes[a]).total_cmp(&d2(&model.mesh.nodes[b])))
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::Material;
    use crate::mesh::generate::box_mesh;
    use crate::model::Formulation;

    #[test]
    fn lumped_masses_sum_to_the_body_mass_and_the_shift_zeroes_the_mass_centre() {
        let mesh = box_mesh(10.0, 20.0, 30.0, [2, 3, 4]);
        let volume = mesh.volume();
        let mut model = Model::new(
            mesh,
            vec![Material::elastic(3.0, 0.45, 1100.0)],
            Formulation::Tet4,
        );
        let m = lumped_masses(&model);
        let rho = model.materials[0].density_kg_m3 * 1e-9;
        assert!((m.iter().sum::<f64>() - rho * volume).abs() < 1e-12 * rho * volume);
        model.mass_centre_held = [true, false, false];
        let n = model.mesh.n_nodes();
        let mut x: Vec<f64> = (0..3 * n).map(|i| (i as f64 * 0.37).sin()).collect();
        let before = x.clone();
        let removed = hold_mass_centre(&model, &mut x);
        let c = mass_centre_displacement(&m, &x);
        assert!(c[0].abs() < 1e-12, "{c:?}");
        for a in 0..n {
            assert!((before[3 * a] - x[3 * a] - removed[0]).abs() < 1e-14);
            assert_eq!(before[3 * a + 1], x[3 * a + 1]);
            assert_eq!(before[3 * a + 2], x[3 * a + 2]);
        }
        let p = pin_node(&model);
        let q = model.mesh.nodes[p];
        assert!((q[0] - 5.0).abs() <= 2.5 && (q[1] - 10.0).abs() <= 3.4);
    }
}
