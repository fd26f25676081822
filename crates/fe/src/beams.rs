//! The beam parts of a model on the discrete system: each element's reference geometry and
//! unknowns (positions and rotation vectors), its contribution at a state, and its section
//! forces for the outputs.

use crate::assembly::{BlockSink, COUPLING};
use crate::dofs::DofMap;
use crate::element::beam::{beam, strains, BeamGeometry, NDOF};
use crate::model::Model;
use nalgebra::{SMatrix, SVector};

/// Why a beam part cannot be set up.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[error("beam part '{part}': {message}")]
pub struct BeamError {
    pub part: String,
    pub message: String,
}

#[derive(Debug, Clone)]
struct BeamElement {
    part: usize,
    geom: BeamGeometry,
    /// Global unknowns: node 1's position and rotation, then node 2's.
    dofs: [usize; NDOF],
    /// Displacement nodes of the two ends (for the reference positions).
    nodes: [usize; 2],
}

/// Every beam element of a model.
#[derive(Debug, Clone, Default)]
pub struct BeamSet {
    elements: Vec<BeamElement>,
}

/// Section forces of one element at its middle, in its own frame `(t, d2, d3)`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
pub struct SectionForces {
    /// Axial force and the two shear forces, mN.
    pub force_mn: [f64; 3],
    /// Torque and the two bending moments, mN mm.
    pub moment_mn_mm: [f64; 3],
}

impl BeamSet {
    pub fn new(model: &Model, dofs: &DofMap) -> Result<Self, BeamError> {
        let mut elements = Vec::new();
        for (p, part) in model.beams.iter().enumerate() {
            let fail = |message: String| BeamError {
                part: part.name.clone(),
                message,
            };
            let s = &part.section;
            if [s.ea, s.kga, s.gj, s.ei2, s.ei3]
                .iter()
                .any(|v| v.is_nan() || *v <= 0.0 || v.is_infinite())
            {
                return Err(fail(format!("section stiffnesses must be positive: {s:?}")));
            }
            if let Some(&i) = part.fixed.iter().find(|&&i| i >= part.nodes.len()) {
                return Err(fail(format!("fixed node {i} does not exist")));
            }
            for (i, r) in &part.tied {
                let resolved = dofs.beam_nodes[p].get(*i).copied();
                if *i >= part.nodes.len() || resolved.is_none() || dofs.node(r) != resolved {
                    return Err(fail(format!(
                        "tie of node {i} to {r:?} names a missing node"
                    )));
                }
            }
            let (map, rot) = (&dofs.beam_nodes[p], &dofs.beam_rotations[p]);
            for (e, &[a, b]) in part.elements.iter().enumerate() {
                if a >= part.nodes.len() || b >= part.nodes.len() {
                    return Err(fail(format!("element {e} names a missing node")));
                }
                let geom = BeamGeometry::new(part.nodes[a], part.nodes[b], part.up)
                    .ok_or_else(|| fail(format!("element {e} has no length or lies along `up`")))?;
                let dofs = std::array::from_fn(|i| {
                    let (node, k) = (if i < 6 { a } else { b }, i % 6);
                    if k < 3 {
                        3 * map[node] + k
                    } else {
                        rot[node] + k - 3
                    }
                });
                elements.push(BeamElement {
                    part: p,
                    geom,
                    dofs,
                    nodes: [map[a], map[b]],
                });
            }
        }
        Ok(Self { elements })
    }

    pub fn is_empty(&self) -> bool {
        self.elements.is_empty()
    }

    /// The unknowns of every element, for the pattern.
    pub fn couplings(&self) -> Vec<[usize; COUPLING]> {
        self.elements.iter().map(|e| e.dofs).collect()
    }

    /// The element's unknowns as positions and rotation vectors at state `x`.
    fn unknowns(e: &BeamElement, positions: &[[f64; 3]], x: &[f64]) -> [f64; NDOF] {
        std::array::from_fn(|i| {
            let d = e.dofs[i];
            if i % 6 < 3 {
                positions[e.nodes[i / 6]][i % 6] + x[d]
            } else {
                x[d]
            }
        })
    }

    /// Adds every element's residual and tangent at state `x`; returns their energy.
    pub fn contribution(
        &self,
        model: &Model,
        positions: &[[f64; 3]],
        x: &[f64],
        sink: &mut BlockSink,
    ) -> f64 {
        let mut energy = 0.0;
        for e in &self.elements {
            let q = Self::unknowns(e, positions, x);
            let (w, r, k) = beam(&e.geom, &model.beams[e.part].section, &q);
            energy += w;
            let r = SVector::<f64, NDOF>::from_column_slice(&r);
            let k = SMatrix::<f64, NDOF, NDOF>::from_fn(|i, j| k[i][j]);
            sink.add(&e.dofs, &r, &k);
        }
        energy
    }

    /// Section forces of every element (parts in model order) at state `x`.
    pub fn section_forces(
        &self,
        model: &Model,
        positions: &[[f64; 3]],
        x: &[f64],
    ) -> Vec<SectionForces> {
        self.elements
            .iter()
            .map(|e| {
                let q = Self::unknowns(e, positions, x);
                let (g, k) = strains(&e.geom, &q);
                let s = &model.beams[e.part].section;
                SectionForces {
                    force_mn: [s.ea * g[0], s.kga * g[1], s.kga * g[2]],
                    moment_mn_mm: [s.gj * k[0], s.ei2 * k[1], s.ei3 * k[2]],
                }
            })
            .collect()
    }
}
