//! Element fields for output: deformation-gradient determinant, Cauchy stress, von Mises
//! stress and strain-energy density at each tet's centroid, from the vertex displacements
//! (for the MINI element the bubble gradient vanishes at the centroid, so this is exact; for
//! the quadratic element it is the linear part of the field). For the mixed elements the
//! hydrostatic part uses the element's mean pressure unknown instead of `K (J - 1)`, which
//! is the accurate one for nearly incompressible tissue.

use super::element::{deformation_gradient, TetGeometry};
use super::material::decoupled_response;
use super::model::Model;
use super::placement::TetShifts;
use super::tensor::from_voigt;
use nalgebra::{Matrix3, Vector3};

#[derive(Debug, Clone, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
pub struct ElementFields {
    pub jacobian: Vec<f64>,
    /// Cauchy stress `[xx, yy, zz, xy, yz, xz]`, kPa.
    pub cauchy_kpa: Vec<[f64; 6]>,
    pub von_mises_kpa: Vec<f64>,
    /// Strain energy per unit reference volume, kPa (= mJ/mL... = kJ/m^3).
    pub strain_energy_kpa: Vec<f64>,
}

/// von Mises equivalent stress `sqrt(3/2 s:s)` of a Cauchy stress.
pub fn von_mises(s: &Matrix3<f64>) -> f64 {
    let dev = s - Matrix3::identity() * (s.trace() / 3.0);
    (1.5 * dev.component_mul(&dev).sum()).sqrt()
}

/// Fields of every tet; `element_pressure` is the mean pressure unknown per tet (mixed
/// elements) or `None` (displacement element).
pub fn element_fields(
    model: &Model,
    displacement: &[[f64; 3]],
    element_pressure: Option<&[f64]>,
) -> ElementFields {
    let mesh = &model.mesh;
    let mut out = ElementFields::default();
    // a placement that does not fit was refused by the solve; unplaced fields are the fallback
    let mut shifts = TetShifts::new(mesh.n_tets(), &model.placements).unwrap_or_default();
    // the fields of a converged solve: the placements at the end of the load path
    shifts.set_time(1.0);
    for (e, t) in mesh.tets.iter().enumerate() {
        let Some(geom) = TetGeometry::new(shifts.corners(mesh, e)) else {
            out.jacobian.push(f64::NAN);
            out.cauchy_kpa.push([f64::NAN; 6]);
            out.von_mises_kpa.push(f64::NAN);
            out.strain_energy_kpa.push(f64::NAN);
            continue;
        };
        let u = shifts.from_placement(e, t.map(|n| Vector3::from(displacement[n])));
        let f = deformation_gradient(&u, &geom.grad);
        let j = f.determinant();
        let c = f.transpose() * f;
        let mat = model.material_of(e);
        let (s, w) = match element_pressure {
            Some(p) => {
                let r = decoupled_response(&mat.law, &c, p[e], 0.0);
                (r.stress, r.energy + mat.volumetric(j).0)
            }
            None => {
                let r = mat.response(&c);
                (r.stress, r.energy)
            }
        };
        let sigma = f * from_voigt(&s) * f.transpose() / j;
        out.jacobian.push(j);
        out.cauchy_kpa.push([
            sigma[(0, 0)],
            sigma[(1, 1)],
            sigma[(2, 2)],
            sigma[(0, 1)],
            sigma[(1, 2)],
            sigma[(0, 2)],
        ]);
        out.von_mises_kpa.push(von_mises(&sigma));
        out.strain_energy_kpa.push(w);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn von_mises_of_uniaxial_and_hydrostatic_stress() {
        let uni = Matrix3::from_diagonal(&Vector3::new(3.0, 0.0, 0.0));
        assert!((von_mises(&uni) - 3.0).abs() < 1e-14);
        assert!(von_mises(&(Matrix3::identity() * 5.0)).abs() < 1e-14);
        let shear = Matrix3::new(0.0, 2.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        assert!((von_mises(&shear) - 2.0 * 3f64.sqrt()).abs() < 1e-14);
    }
}
