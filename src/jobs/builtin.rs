//! Built-in subjects a job may name instead of a mesh: `"phantom"` (the torso with two breasts
//! of issue 3, 80C, ptosis 0.3, 20 mm edges) and `"breast_on_slab"` (the one-breast test body
//! of the FE verification tests).

use crate::fe::mesh::generate::{breast_on_slab, TorsoPhantom};
use crate::fe::mesh::Mesh;

pub const NAMES: [&str; 2] = ["phantom", "breast_on_slab"];

/// The built-in mesh of that name.
pub fn builtin_mesh(name: &str) -> Option<Mesh> {
    match name {
        "phantom" => TorsoPhantom::default().mesh().ok(),
        "breast_on_slab" => Some(breast_on_slab(&Default::default())),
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
