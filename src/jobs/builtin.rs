//! Built-in subjects a job may name instead of a mesh: `"phantom"` (the torso with two breasts
//! of issue 3, 80C, ptosis 0.3, 20 mm edges), `"phantom_coarse"` (the same body at 40 mm with
//! 4 cells per breast-patch side, 2 880 tets: for quick trials and twin experiments) and
//! `"breast_on_slab"` (the one-breast test body of the FE verification tests) and
//! `"twin_breasts_on_slab"` (two forward-pointing breasts on a flat slab, 5 376 tets: the body on
//! which a lean cannot identify the material from nipple distance); and the lesion phantom of
//! the `compression` job (seed 002): `"lesion_phantom"` (a 10 mm lesion as its own region of
//! a graded mesh: the conformal model), `"lesion_phantom_host"` (the plain breast it sits in)
//! and `"lesion_phantom_lesion"` (the lesion meshed on its own, for the embedded model).

use crate::fe::mesh::generate::{
    breast_on_slab, conformal_lesion_phantom, lesion_host_phantom, lesion_mesh,
    twin_breasts_on_slab, BreastOnSlab, LesionPhantom, TorsoPhantom,
};
use crate::fe::mesh::Mesh;

pub const NAMES: [&str; 7] = [
    "phantom",
    "phantom_coarse",
    "breast_on_slab",
    "twin_breasts_on_slab",
    "lesion_phantom",
    "lesion_phantom_host",
    "lesion_phantom_lesion",
];

/// Elements across the independent lesion mesh of `"lesion_phantom_lesion"`.
pub const LESION_CELLS: usize = 6;

/// The built-in mesh of that name.
pub fn builtin_mesh(name: &str) -> Option<Mesh> {
    match name {
        "phantom" => TorsoPhantom::default().mesh().ok(),
        "phantom_coarse" => TorsoPhantom {
            edge_mm: 40.0,
            ..Default::default()
        }
        .coarse_mesh(4)
        .ok(),
        "breast_on_slab" => Some(breast_on_slab(&Default::default())),
        "twin_breasts_on_slab" => Some(twin_breasts_on_slab(&BreastOnSlab {
            n: 8,
            n_breast: 4,
            ..Default::default()
        })),
        "lesion_phantom" => Some(conformal_lesion_phantom(&LesionPhantom::default())),
        "lesion_phantom_host" => Some(lesion_host_phantom(&LesionPhantom::default())),
        "lesion_phantom_lesion" => Some(lesion_mesh(&LesionPhantom::default(), LESION_CELLS)),
        _ => None,
    }
}

/// All built-in meshes, generated once (the service keeps them for its lifetime).
#[derive(Debug, Clone)]
pub struct Builtins {
    meshes: Vec<(&'static str, std::sync::Arc<Mesh>)>,
}

impl Builtins {
    pub fn generate() -> Self {
        Self {
            meshes: NAMES
                .iter()
                .filter_map(|&n| builtin_mesh(n).map(|m| (n, std::sync::Arc::new(m))))
                .collect(),
        }
    }

    pub fn get(&self, name: &str) -> Option<&Mesh> {
        self.meshes
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, m)| m.as_ref())
    }
}
