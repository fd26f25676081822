//! The membrane parts of a model on the discrete system: each triangle's reference geometry
//! and unknowns, its contribution at a state, and its strains and forces for the outputs.

use crate::assembly::{current_position, BlockSink, COUPLING};
use crate::element::discrete_shell::{hinge, plate_stiffness, Hinge, NDOF as HINGE_NDOF};
use crate::element::membrane::{membrane, membrane_stress, MembraneGeometry, NDOF};
use crate::element::ElementOutput;
use crate::model::{Model, NodeRef};
use nalgebra::{Vector2, Vector3};

/// Why a membrane part cannot be set up.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[error("membrane part '{part}': {message}")]
pub struct FabricError {
    pub part: String,
    pub message: String,
}

/// One membrane triangle on the system.
#[derive(Debug, Clone)]
struct FabricTriangle {
    part: usize,
    geom: MembraneGeometry,
    /// Pre-stretch direction (3D), or zero for equibiaxial.
    direction: Vector3<f64>,
    /// Displacement nodes of the corners.
    nodes: [usize; 3],
}

/// One bending hinge on the system.
#[derive(Debug, Clone)]
struct FabricHinge {
    hinge: Hinge,
    /// Displacement nodes in the order of [`crate::element::discrete_shell`] Eq. 1.
    nodes: [usize; 4],
}

/// Every membrane triangle and bending hinge of a model.
#[derive(Debug, Clone, Default)]
pub struct FabricSet {
    triangles: Vec<FabricTriangle>,
    hinges: Vec<FabricHinge>,
}

/// The hinges `(x_0, x_1, x_2, x_3)` of a triangle mesh's interior edges (Eq. 1 of
/// [`crate::element::discrete_shell`]), or why the mesh has none that make sense: an edge
/// shared by more than two triangles, or two triangles that traverse their shared edge the
/// same way (inconsistent normals).
pub fn interior_hinges(triangles: &[[usize; 3]]) -> Result<Vec<[usize; 4]>, String> {
    // per edge (low, high): each triangle on it, whether it runs low -> high, its third node
    type Sides = Vec<(usize, bool, usize)>;
    let mut edges: std::collections::HashMap<(usize, usize), Sides> =
        std::collections::HashMap::new();
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b, c) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
            edges
                .entry((a.min(b), a.max(b)))
                .or_default()
                .push((t, a < b, c));
        }
    }
    let mut keys: Vec<_> = edges.keys().copied().collect();
    keys.sort_unstable();
    let mut out = Vec::new();
    for key in keys {
        let sides = &edges[&key];
        match sides.as_slice() {
            [_] => {}
            [(t1, f1, c1), (t2, f2, c2)] => {
                if f1 == f2 {
                    return Err(format!(
                        "triangles {t1} and {t2} have inconsistent normals across edge ({}, {})",
                        key.0, key.1
                    ));
                }
                // x_0 -> x_1 is the edge as triangle 1 traverses it
                let (a, b) = if *f1 { key } else { (key.1, key.0) };
                out.push([a, b, *c1, *c2]);
            }
            _ => {
                return Err(format!(
                    "edge ({}, {}) is shared by {} triangles",
                    key.0,
                    key.1,
                    sides.len()
                ))
            }
        }
    }
    Ok(out)
}

/// Strain and force of one triangle at a state.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
pub struct TriangleStress {
    /// Largest principal Green strain measured from the fabric's rest state.
    pub strain: f64,
    /// Principal membrane forces (Cauchy stress times thickness), N/m, largest first.
    pub force_n_per_m: [f64; 2],
}

impl FabricSet {
    pub fn new(model: &Model, dofs: &crate::dofs::DofMap) -> Result<Self, FabricError> {
        let mut triangles = Vec::new();
        let mut hinges = Vec::new();
        for (p, part) in model.membranes.iter().enumerate() {
            let fail = |message: String| FabricError {
                part: part.name.clone(),
                message,
            };
            let f = &part.fabric;
            if !(f.young_kpa > 0.0 && f.thickness_mm > 0.0 && (0.0..0.5).contains(&f.poisson)) {
                return Err(fail(format!(
                    "E {} kPa, nu {}, thickness {} mm: E and the thickness must be positive and \
                     nu in [0, 0.5)",
                    f.young_kpa, f.poisson, f.thickness_mm
                )));
            }
            if !(part.pre_stretch >= 1.0 && part.pre_stretch < 2.0) {
                return Err(fail(format!(
                    "pre-stretch {} must be in [1, 2)",
                    part.pre_stretch
                )));
            }
            if !part.pre_stretch_directions.is_empty()
                && part.pre_stretch_directions.len() != part.triangles.len()
            {
                return Err(fail(format!(
                    "{} pre-stretch directions for {} triangles",
                    part.pre_stretch_directions.len(),
                    part.triangles.len()
                )));
            }
            for (i, r) in &part.tied {
                let earlier = match *r {
                    NodeRef::Mesh(_) => true,
                    NodeRef::Membrane { part: q, .. } => q < p,
                    NodeRef::Beam { .. } => false,
                };
                let resolved = dofs.part_nodes[p].get(*i).copied();
                if !earlier || resolved.is_none() || dofs.node(r) != resolved {
                    return Err(fail(format!(
                        "tie of node {i} to {r:?} names a missing node (or a node of a later \
                         part or a beam)"
                    )));
                }
            }
            if let Some(&i) = part.fixed.iter().find(|&&i| i >= part.nodes.len()) {
                return Err(fail(format!("fixed node {i} does not exist")));
            }
            let map = &dofs.part_nodes[p];
            for (t, tri) in part.triangles.iter().enumerate() {
                if tri.iter().any(|&n| n >= part.nodes.len()) {
                    return Err(fail(format!("triangle {t} names a missing node")));
                }
                let geom = MembraneGeometry::new(tri.map(|n| part.nodes[n]))
                    .ok_or_else(|| fail(format!("triangle {t} is degenerate")))?;
                let direction = part
                    .pre_stretch_directions
                    .get(t)
                    .map_or(Vector3::zeros(), |d| Vector3::from(*d));
                triangles.push(FabricTriangle {
                    part: p,
                    geom,
                    direction,
                    nodes: tri.map(|n| map[n]),
                });
            }
            if part.bending {
                let d = plate_stiffness(f.young_kpa, f.poisson, f.thickness_mm);
                for [a, b, c, e] in interior_hinges(&part.triangles).map_err(fail)? {
                    let hinge =
                        Hinge::new([a, b, c, e].map(|n| part.nodes[n]), d).ok_or_else(|| {
                            fail(format!("the hinge on edge ({a}, {b}) is degenerate"))
                        })?;
                    hinges.push(FabricHinge {
                        hinge,
                        nodes: [a, b, c, e].map(|n| map[n]),
                    });
                }
            }
        }
        Ok(Self { triangles, hinges })
    }

    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The unknowns of every triangle, padded to a [`COUPLING`] group, for the pattern.
    pub fn couplings(&self) -> Vec<[usize; COUPLING]> {
        self.triangles
            .iter()
            .map(|t| std::array::from_fn(|i| 3 * t.nodes[(i / 3).min(2)] + i % 3))
            .chain(
                self.hinges
                    .iter()
                    .map(|h| std::array::from_fn(|i| 3 * h.nodes[i / 3] + i % 3)),
            )
            .collect()
    }

    /// The rest-state gradients and area of triangle `t` at pseudo-time `s`.
    fn rest(&self, model: &Model, t: &FabricTriangle, s: f64) -> ([Vector2<f64>; 3], f64) {
        let part = &model.membranes[t.part];
        let lambda = 1.0 + (part.pre_stretch - 1.0) * part.pre_stretch_curve.value(s);
        if t.direction.norm_squared() > 0.0 {
            t.geom.rest(lambda, &t.direction)
        } else {
            // equibiaxial: F_0 = lambda I in the plane
            (
                t.geom.grad.map(|g| g * lambda),
                t.geom.area / (lambda * lambda),
            )
        }
    }

    /// Adds every triangle's residual and tangent at state `x` (`positions`: reference
    /// positions of the displacement nodes); returns their energy.
    pub fn contribution(
        &self,
        model: &Model,
        positions: &[[f64; 3]],
        x: &[f64],
        s: f64,
        sink: &mut BlockSink,
    ) -> f64 {
        let mut energy = 0.0;
        let mut out = ElementOutput::<NDOF>::zeros();
        for t in &self.triangles {
            let xc = current(positions, x, &t.nodes);
            let (grad, area) = self.rest(model, t, s);
            membrane(&grad, area, &xc, &model.membranes[t.part].fabric, &mut out);
            energy += out.energy;
            let g: [usize; NDOF] = std::array::from_fn(|i| 3 * t.nodes[i / 3] + i % 3);
            sink.add(&g, &out.residual, &out.tangent);
        }
        let mut bend = ElementOutput::<HINGE_NDOF>::zeros();
        for h in &self.hinges {
            let xc = h.nodes.map(|n| current_position(positions, x, n));
            hinge(&h.hinge, &xc, &mut bend);
            energy += bend.energy;
            let g: [usize; HINGE_NDOF] = std::array::from_fn(|i| 3 * h.nodes[i / 3] + i % 3);
            sink.add(&g, &bend.residual, &bend.tangent);
        }
        energy
    }

    /// Strain and membrane force of every triangle (model order of parts, then triangles)
    /// at state `x` and pseudo-time `s`.
    pub fn stresses(
        &self,
        model: &Model,
        positions: &[[f64; 3]],
        x: &[f64],
        s: f64,
    ) -> Vec<TriangleStress> {
        self.triangles
            .iter()
            .map(|t| {
                let xc = current(positions, x, &t.nodes);
                let (grad, _) = self.rest(model, t, s);
                let (force, strain) = membrane_stress(&grad, &xc, &model.membranes[t.part].fabric);
                // mN/mm is N/m
                TriangleStress {
                    strain,
                    force_n_per_m: force,
                }
            })
            .collect()
    }
}

fn current(positions: &[[f64; 3]], x: &[f64], nodes: &[usize; 3]) -> [Vector3<f64>; 3] {
    nodes.map(|n| current_position(positions, x, n))
}

#[cfg(test)]
mod tests {
    use super::interior_hinges;

    #[test]
    fn hinges_follow_the_orientation_and_catch_flipped_and_shared_edges() {
        // two triangles of a square, consistently oriented: one hinge on the diagonal 0-2
        let good = [[0, 1, 2], [0, 2, 3]];
        assert_eq!(interior_hinges(&good).unwrap(), vec![[2, 0, 1, 3]]);
        let flipped = [[0, 1, 2], [0, 3, 2]];
        let e = interior_hinges(&flipped).unwrap_err();
        assert!(e.contains("inconsistent normals"), "{e}");
        let fin = [[0, 1, 2], [0, 2, 3], [2, 0, 4]];
        assert!(interior_hinges(&fin).unwrap_err().contains("shared by 3"));
    }
}
