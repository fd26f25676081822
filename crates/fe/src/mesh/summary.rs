//! A report of a mesh for people and clients: counts, regions with volumes, sets, quality.

use super::{quality, Mesh, MeshQuality};
use std::collections::BTreeMap;

#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
pub struct RegionSummary {
    pub name: String,
    pub tets: usize,
    pub volume_ml: f64,
}

#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
pub struct MeshSummary {
    pub nodes: usize,
    pub tets: usize,
    pub regions: Vec<RegionSummary>,
    pub node_sets: BTreeMap<String, usize>,
    pub facet_sets: BTreeMap<String, usize>,
    pub landmarks: Vec<String>,
    pub quality: MeshQuality,
    pub warnings: Vec<String>,
}

impl MeshSummary {
    pub fn of(mesh: &Mesh) -> Self {
        let warnings = match mesh.validate() {
            Ok(w) => w.iter().map(|w| w.to_string()).collect(),
            Err(e) => vec![e.to_string()],
        };
        Self {
            nodes: mesh.n_nodes(),
            tets: mesh.n_tets(),
            regions: mesh
                .regions
                .iter()
                .enumerate()
                .map(|(r, name)| RegionSummary {
                    name: name.clone(),
                    tets: mesh.tet_region.iter().filter(|&&x| x == r).count(),
                    volume_ml: mesh.region_volume(name) / 1000.0,
                })
                .collect(),
            node_sets: mesh
                .node_sets
                .iter()
                .map(|(k, v)| (k.clone(), v.len()))
                .collect(),
            facet_sets: mesh
                .facet_sets
                .iter()
                .map(|(k, v)| (k.clone(), v.len()))
                .collect(),
            landmarks: mesh.landmarks.keys().cloned().collect(),
            quality: quality(mesh),
            warnings,
        }
    }
}
