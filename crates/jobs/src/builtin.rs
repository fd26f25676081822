//! Built-in subjects a job may name instead of a mesh: `"phantom"` (the torso with two breasts
//! of issue 3, 80C, ptosis 0.3, 20 mm edges), `"phantom_coarse"` (the same body at 40 mm with
//! 4 cells per breast-patch side, 2 880 tets: for quick trials and twin experiments) and
//! `"breast_on_slab"` (the one-breast test body of the FE verification tests) and
//! `"twin_breasts_on_slab"` (two forward-pointing breasts on a flat slab, 5 376 tets: the body on
//! which a lean cannot identify the material from nipple distance); and the lesion phantom of
//! the `compression` job (seed 002): `"lesion_phantom"` (a 10 mm lesion as its own region of
//! a graded mesh: the conformal model), `"lesion_phantom_host"` (the plain breast it sits in)
//! and `"lesion_phantom_lesion"` (the lesion meshed on its own, for the embedded model).

use mammasim_fe::mesh::generate::{
    breast_on_slab, conformal_lesion_phantom, lesion_host_phantom, lesion_mesh,
    twin_breasts_on_slab, BreastOnSlab, LesionPhantom, TorsoPhantom,
};
use mammasim_fe::mesh::Mesh;

pub const NAMES: [&str; 7] = [
    "phantom",
    "phantom_coarse",
    "breast_on_slab",
    "twin_breasts_on_slab",
    "lesion_phantom",
    "lesion_phantom_host",
    "lesion_phantom_lesion",
];

/// Edge length and breast-patch cells of `"phantom_coarse"`.
pub const COARSE_PHANTOM_EDGE_MM: f64 = 40.0;
pub const COARSE_PHANTOM_RIM_CELLS: usize = 4;

/// Elements across the independent lesion mesh of `"lesion_phantom_lesion"`.
pub const LESION_CELLS: usize = 6;

/// The built-in mesh of that name.
pub fn builtin_mesh(name: &str) -> Option<Mesh> {
    match name {
        "phantom" => TorsoPhantom::default().mesh().ok(),
        "phantom_coarse" => TorsoPhantom {
            edge_mm: COARSE_PHANTOM_EDGE_MM,
            ..Default::default()
        }
        .coarse_mesh(COARSE_PHANTOM_RIM_CELLS)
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

/// The built-in meshes, each generated the first time it is asked for and kept (the service
/// keeps them for its lifetime; the command line makes only the one it runs on).
#[derive(Debug, Default)]
pub struct Builtins {
    meshes: [std::sync::OnceLock<Option<Mesh>>; NAMES.len()],
}

impl Builtins {
    pub fn new() -> Self {
        Self::default()
    }

    /// Generates every built-in mesh now (a service warms them at start).
    pub fn generate() -> Self {
        let b = Self::new();
        for name in NAMES {
            b.get(name);
        }
        b
    }

    pub fn get(&self, name: &str) -> Option<&Mesh> {
        let i = NAMES.iter().position(|&n| n == name)?;
        self.meshes[i].get_or_init(|| builtin_mesh(name)).as_ref()
    }
}
