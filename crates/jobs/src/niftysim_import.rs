//! A NiftySim model as a mammasim `static` experiment with rigid plates: the same mesh (read
//! from the model file itself, regions `set_<i>`), neo-Hookean materials `(mu, K)` as
//! `c10 = mu / 2` and `d1 = 2 / K`, the fixed DOFs, gravity, and each contact plate as a
//! frictionless rigid plate with the plate's own normal (NiftySim's `(b - a) x (c - a)`, which
//! points into the body) and travel.
//!
//! NiftySim solves the explicit dynamics of the loading and takes its end state as
//! quasi-static; mammasim solves the static problem along the same ramp. A static problem
//! needs its rigid-body modes held: where the model leaves some free (the breast of the
//! public case is fixed only in z at the chest wall; plates normal to y hold y and the turn
//! about z, and nothing holds x), the mass centre is held along the free axis, as NiftySim's
//! dynamics holds it (`{"mass_centre": ["x"]}`, see [`mammasim_fe::mass_centre`]).

use crate::compression_spec::{CompressionSpec, LesionSpec, ReferenceSpec};
use crate::material_spec::MaterialSpec;
use crate::static_spec::{Axis, ElementChoice, FixedSpec, PlateSpec, SolverSpec, StaticSpec};
use mammasim_io::niftysim::{ConstraintKind, NiftyMaterial, NiftySimModel};
use std::collections::BTreeMap;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImportError {
    #[error("element set {set}: material {name} is not supported (only NH)")]
    Material { set: usize, name: String },
    #[error("constraint {index}: {kind} constraints are not imported")]
    Constraint { index: usize, kind: String },
    #[error("the model has no fixed DOF: the body would be free to move")]
    NothingFixed,
}

/// The static spec for `model`, whose mesh is read from `mesh_file` (a path relative to the
/// spec's folder; the model file itself serves). `steps`: initial load increments.
pub fn static_spec_from_niftysim(
    model: &NiftySimModel,
    mesh_file: &str,
    steps: usize,
) -> Result<StaticSpec, ImportError> {
    let density_kg_m3 = model.system.density.map_or(1000.0, |d| d * 1e9);
    let mut materials = BTreeMap::new();
    for (i, set) in model.element_sets.iter().enumerate() {
        if set.elements.is_empty() {
            continue;
        }
        let rho = set.density.map_or(density_kg_m3, |d| d * 1e9);
        match &set.material {
            NiftyMaterial::NeoHookean { mu, k } => {
                materials.insert(
                    format!("set_{i}"),
                    MaterialSpec::NeoHookean {
                        c10_kpa: 0.5 * mu,
                        nu: None,
                        d1_per_kpa: Some(2.0 / k),
                        density_kg_m3: rho,
                    },
                );
            }
            NiftyMaterial::Other { name, .. } => {
                return Err(ImportError::Material {
                    set: i,
                    name: name.clone(),
                })
            }
        }
    }
    let mut gravity = [0.0; 3];
    let mut fixed = Vec::new();
    let mut held = [false; 3];
    for (i, c) in model.constraints.iter().enumerate() {
        match &c.kind {
            ConstraintKind::Fix { dof } => {
                let components: Vec<Axis> = dof
                    .components()
                    .iter()
                    .map(|&k| [Axis::X, Axis::Y, Axis::Z][k])
                    .collect();
                for &k in dof.components() {
                    held[k] = true;
                }
                fixed.push(FixedSpec::Components {
                    set: format!("constraint_{i}_fix"),
                    components,
                });
            }
            ConstraintKind::Gravity {
                magnitude,
                direction,
            } => {
                // mm/s^2 -> m/s^2
                for (g, d) in gravity.iter_mut().zip(direction) {
                    *g += magnitude * 1e-3 * d;
                }
            }
            other => {
                return Err(ImportError::Constraint {
                    index: i,
                    kind: other.type_name().to_string(),
                })
            }
        }
    }
    if fixed.is_empty() {
        return Err(ImportError::NothingFixed);
    }
    // Fixing a single component on a flat patch (the public case: z at the chest wall)
    // leaves the translation along the other two axes to the plates and to inertia. Plates
    // normal to y hold y (and the turn about z); x is held by nothing but the mass, which
    // NiftySim's dynamics keeps in place, so the static solve holds the mass centre in x.
    if held == [false, false, true]
        && model
            .plates
            .iter()
            .all(|p| p.normal()[0].abs() < 1e-9 && p.normal()[1].abs() > 1e-9)
        && gravity[0] == 0.0
    {
        fixed.push(FixedSpec::MassCentre {
            mass_centre: vec![Axis::X],
        });
    }
    let centroid: [f64; 3] = {
        let n = model.nodes.len().max(1) as f64;
        let mut c = [0.0; 3];
        for p in &model.nodes {
            for (ck, pk) in c.iter_mut().zip(p) {
                *ck += pk / n;
            }
        }
        c
    };
    let plates = model
        .plates
        .iter()
        .enumerate()
        .map(|(j, p)| PlateSpec {
            name: format!("plate_{j}"),
            nodes: format!("plate_{j}_slaves"),
            point_mm: p.a,
            normal: p.normal_toward(centroid),
            travel_mm: p.disp,
            curve: None,
            penalty_mn_per_mm: None,
            smoothing_mm: None,
        })
        .collect();
    let spec = StaticSpec {
        mesh: super::MeshSource::File {
            file: mesh_file.to_string(),
        },
        // NiftySim's `T4` is the constant-strain tet: the same element, so that the two
        // answers differ by the solvers and not by the discretization (both lock alike at
        // K/mu = 500; see the note in examples/README.md).
        element: if model.element_type == "T4" {
            ElementChoice::Tet4
        } else {
            ElementChoice::Default
        },
        materials,
        gravity_m_s2: gravity,
        fixed,
        prescribed: Vec::new(),
        pressures: Vec::new(),
        tractions: Vec::new(),
        plates,
        skin: None,
        landmarks: Vec::new(),
        steps,
        solver: SolverSpec {
            // the breast is held in y by the plates alone, which first touch it at a point
            stabilization: Some(0.01),
            predictor: true,
            // most increments then converge in 4-6 iterations; from 0.1 on about half of
            // them stalled and were cut back (measured on the public case)
            max_increment: Some(0.06),
            // NiftySim's explicit answer is settled to about this (its kinetic energy is not
            // zero at the end); tighter costs iterations without changing the shape
            residual_tol: 1e-6,
            // the energy of the last correction only confirms the residual: at the default
            // 1e-14 it is met one iteration after the residual (it lags by a correction)
            energy_tol: 1e-6,
            ..Default::default()
        },
    };
    Ok(spec)
}

/// The NiftySim model as a `compression` job: the static breast of
/// [`static_spec_from_niftysim`] with a tracked point at its centroid (the data carry no
/// lesion; seed 002's single-node model) and, when given, the peer's compressed mesh as the
/// `reference` to report the nodal distance to.
pub fn compression_spec_from_niftysim(
    model: &NiftySimModel,
    mesh_file: &str,
    reference_file: Option<&str>,
    steps: usize,
) -> Result<CompressionSpec, ImportError> {
    let breast = static_spec_from_niftysim(model, mesh_file, steps)?;
    let n = model.nodes.len().max(1) as f64;
    let mut centroid = [0.0; 3];
    for p in &model.nodes {
        for k in 0..3 {
            centroid[k] += p[k] / n;
        }
    }
    Ok(CompressionSpec {
        breast,
        lesion: LesionSpec::SingleNode {
            center_mm: centroid,
        },
        target_surface: None,
        observed: None,
        budget_minutes: 30.0,
        reference: reference_file.map(|f| ReferenceSpec {
            mesh: super::MeshSource::File {
                file: f.to_string(),
            },
        }),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use mammasim_io::niftysim::read_niftysim_file;

    const CASE: &str = "../../../shared/data/niftysim-breast-compression/volmesh3-model.xml";

    /// The public case becomes a spec with the model's materials, gravity, fixed DOFs and
    /// plates (normals into the breast), and the spec builds a model on the model's own mesh.
    #[test]
    fn the_public_case_imports_as_a_plate_compression() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(CASE);
        if !path.exists() {
            eprintln!("skipped: {} not found", path.display());
            return;
        }
        let m = read_niftysim_file(&path).unwrap();
        let spec = static_spec_from_niftysim(&m, CASE, 20).unwrap();
        assert_eq!(spec.materials.len(), 3);
        for (i, set) in m.element_sets.iter().enumerate() {
            let NiftyMaterial::NeoHookean { mu, k } = set.material else {
                panic!("NH expected")
            };
            let (model_mat, _) = spec.materials[&format!("set_{i}")]
                .to_material("/")
                .unwrap();
            assert!((model_mat.initial_shear_modulus() - mu).abs() < 1e-12 * mu);
            assert!((model_mat.bulk_modulus - k).abs() < 1e-9 * k);
        }
        assert!((spec.gravity_m_s2[1] - 4.905).abs() < 1e-12);
        assert_eq!(spec.plates.len(), 2);
        let (model, _) = spec.to_model(m.to_mesh().unwrap()).unwrap();
        // z fixed at 1171 chest-wall nodes; x held at the mass centre by one pinned node
        assert_eq!(model.constraints[0].nodes.len(), 1171);
        assert_eq!(model.constraints[0].components, [false, false, true]);
        assert_eq!(model.mass_centre_held, [true, false, false]);
        assert_eq!(model.constraints[1].name, "mass_centre_pin");
        assert_eq!(model.constraints[1].nodes.len(), 1);
        assert_eq!(model.constraints[1].components, [true, false, false]);
        // each plate's normal points from the plate to every node
        for p in &model.plates {
            let n = p.unit_normal();
            let below = model
                .mesh
                .nodes
                .iter()
                .filter(|x| p.gap(&nalgebra::Vector3::from(**x), 0.0) < -1e-9)
                .count();
            assert_eq!(below, 0, "{}: {n:?}", p.name);
            assert_eq!(p.nodes.len(), 17595);
        }
        let travel: f64 = model.plates.iter().map(|p| p.travel_mm[1].abs()).sum();
        assert!((travel - 61.638).abs() < 1e-9);
        // NiftySim's T4 is mammasim's tet4
        assert_eq!(model.formulation, mammasim_fe::Formulation::Tet4);
        assert!(spec.solver.stabilization.is_some_and(|c| c > 0.0));
        // as a compression job: the centroid tracked, the peer's answer as the reference
        let job = compression_spec_from_niftysim(&m, CASE, Some("compressed.vtk"), 20).unwrap();
        job.check().unwrap();
        let LesionSpec::SingleNode { center_mm } = job.lesion else {
            panic!("a tracked point expected")
        };
        assert!(center_mm[1] > 39.95 && center_mm[1] < 166.66);
        assert_eq!(
            job.reference.map(|r| r.mesh),
            Some(crate::MeshSource::File {
                file: "compressed.vtk".into()
            })
        );
    }
}
