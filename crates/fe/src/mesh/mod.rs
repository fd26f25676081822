//! The mesh model: nodes in mm, 4-node tetrahedra with a region per tet, named node sets,
//! named facet (surface triangle) sets and landmarks.
//!
//! Invariants after [`Mesh::validate`] succeeds: every index is in range, every coordinate is
//! finite, every tet has positive volume with the orientation
//! `det[x1 - x0, x2 - x0, x3 - x0] > 0`, every region has at least one tet.

mod boundary;
pub mod generate;
pub mod pocket;
pub mod pocket_fill;
pub mod quadratic;
mod quality;
pub mod refine;
mod summary;
mod validate;

pub use boundary::{boundary_faces, BoundaryFace};
pub use quality::{quality, MeshQuality};
pub use summary::{MeshSummary, RegionSummary};
pub use validate::{MeshError, MeshWarning};

use std::collections::BTreeMap;

/// A tetrahedral mesh in the reference (undeformed) configuration. Lengths in mm.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Node coordinates, mm.
    pub nodes: Vec<[f64; 3]>,
    /// Tetrahedra as 0-based node indices, positively oriented.
    pub tets: Vec<[usize; 4]>,
    /// Region names; `tet_region[e]` indexes into this list.
    pub regions: Vec<String>,
    /// Region index of each tet.
    pub tet_region: Vec<usize>,
    /// Named node sets (0-based node ids). A one-node set doubles as a landmark.
    pub node_sets: BTreeMap<String, Vec<usize>>,
    /// Named facet sets: surface triangles as node triples, ordered so that the right-hand
    /// normal points out of the body.
    pub facet_sets: BTreeMap<String, Vec<[usize; 3]>>,
    /// Named points (mm) that are not necessarily nodes.
    pub landmarks: BTreeMap<String, [f64; 3]>,
}

impl Mesh {
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    pub fn n_tets(&self) -> usize {
        self.tets.len()
    }

    /// Signed volume of tet `e` in mm^3 (positive for a valid tet).
    pub fn tet_volume(&self, e: usize) -> f64 {
        let t = self.tets[e];
        signed_volume(
            self.nodes[t[0]],
            self.nodes[t[1]],
            self.nodes[t[2]],
            self.nodes[t[3]],
        )
    }

    /// Total volume in mm^3.
    pub fn volume(&self) -> f64 {
        (0..self.n_tets()).map(|e| self.tet_volume(e)).sum()
    }

    /// Volume of one region in mm^3 (0 for an unknown name).
    pub fn region_volume(&self, name: &str) -> f64 {
        match self.regions.iter().position(|r| r == name) {
            Some(r) => (0..self.n_tets())
                .filter(|&e| self.tet_region[e] == r)
                .map(|e| self.tet_volume(e))
                .sum(),
            None => 0.0,
        }
    }

    /// Index of a region by name.
    pub fn region_index(&self, name: &str) -> Option<usize> {
        self.regions.iter().position(|r| r == name)
    }

    /// Position of a named landmark: an explicit landmark, or the node of a one-node set.
    pub fn landmark(&self, name: &str) -> Option<[f64; 3]> {
        if let Some(p) = self.landmarks.get(name) {
            return Some(*p);
        }
        match self.node_sets.get(name) {
            Some(set) if set.len() == 1 => self.nodes.get(set[0]).copied(),
            _ => None,
        }
    }
}

/// Signed volume of the tet (a, b, c, d): det[b - a, c - a, d - a] / 6.
pub fn signed_volume(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) -> f64 {
    let u = sub(b, a);
    let v = sub(c, a);
    let w = sub(d, a);
    dot(u, cross(v, w)) / 6.0
}

pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
