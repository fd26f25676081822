//! Built-in subjects a job may name instead of a mesh: `"phantom"` (the torso with two breasts
//! of issue 3, 80C, ptosis 0.3, 20 mm edges), `"phantom_coarse"` (the same body at 40 mm with
//! 4 cells per breast-patch side, 2 880 tets: for quick trials and twin experiments) and
//! `"breast_on_slab"` (the one-breast test body of the FE verification tests) and
//! `"twin_breasts_on_slab"` (two forward-pointing breasts on a flat slab, 5 376 tets: the body on
//! which a lean cannot identify the material from nipple distance).

use crate::fe::mesh::generate::{breast_on_slab, twin_breasts_on_slab, BreastOnSlab, TorsoPhantom};
use crate::fe::mesh::Mesh;

pub const NAMES: [&str; 4] = [
    "phantom",
    "phantom_coarse",
    "breast_on_slab",
    "twin_breasts_on_slab",
];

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
