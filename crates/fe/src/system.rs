//! The discrete system of a [`Model`]: unknown numbering, reference geometry, sparsity
//! pattern, and the evaluation of residual and tangent at a state.

use super::assembly::{current_position, Assembler, BlockSink};
use super::beams::{BeamError, BeamSet, SectionForces};
use super::contact::{ContactError, ContactSet, FrictionState, NodeTouch, Uzawa};
use super::dofs::DofMap;
use super::element::embedded::{self, embedded_tet, EmbeddedTet};
use super::element::mini::{mini_linearized, BubbleState};
use super::element::ElementOutput;
use super::element::{tet10::tet10, tet4::tet4, ElementFailure, TetGeometry};
use super::embedding::{embed_points, Embedded, HostIndex, DEFAULT_TOL};
use super::fabric::{FabricError, FabricSet, TriangleStress};
use super::loads::{dead_traction, dead_traction6, follower_pressure, follower_pressure6};
use super::model::{Formulation, Model};
use super::placement::TetShifts;
use super::units::body_force_mn_per_mm3;
use nalgebra::Vector3;

#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum SetupError {
    #[error("tet {0} is degenerate")]
    DegenerateTet(usize),
    #[error("{0} materials given for {1} regions")]
    MaterialCount(usize, usize),
    #[error("the problem has no free unknowns")]
    NoUnknowns,
    #[error("facet {facet} of surface load '{set}' is not a face of the mesh")]
    UnknownFacet { set: String, facet: usize },
    #[error("embedded body '{body}': {message}")]
    Embedding { body: String, message: String },
    #[error(transparent)]
    Fabric(#[from] FabricError),
    #[error(transparent)]
    Contact(#[from] ContactError),
    #[error(transparent)]
    Beam(#[from] BeamError),
    #[error("point load '{0}' names a missing node")]
    PointLoad(String),
    #[error("cavity '{name}': {message}")]
    Cavity { name: String, message: String },
    #[error(transparent)]
    Placement(#[from] crate::placement::PlacementError),
    #[error("placed tets need a linear element (tet4 or mini)")]
    PlacementOrder,
}

/// Per-element local unknown lists for either formulation.
#[derive(Debug, Clone)]
enum ElementDofs {
    Tet4(Vec<[usize; 12]>),
    Mini(Vec<[usize; 16]>),
    Tet10(Vec<[usize; 34]>),
}

pub struct System<'m> {
    pub model: &'m Model,
    pub dofs: DofMap,
    pub geometry: Vec<TetGeometry>,
    element_dofs: ElementDofs,
    pub assembler: Assembler,
    /// Per region: body force per unit gravity scale, mN/mm^3.
    body_force: Vec<Vector3<f64>>,
    units: Vec<()>,
    /// Reference positions of all displacement nodes (vertices, then edge nodes).
    positions: Vec<[f64; 3]>,
    /// For quadratic elements: 6-node triangles of every pressure and traction facet set.
    pressure_facets6: Vec<Vec<[usize; 6]>>,
    traction_facets6: Vec<Vec<[usize; 6]>>,
    embedded: EmbeddedSystem,
    fabric: FabricSet,
    contact: ContactSet,
    beams: BeamSet,
    /// Each point load's displacement node.
    point_load_nodes: Vec<usize>,
    /// Each cavity's reference volume `V_0` (Eq. 1 of [`crate::cavity`]), mm³.
    cavity_v0: Vec<f64>,
    /// The placed tets' shifts ([`crate::placement`]).
    shifts: TetShifts,
    /// Each rigid plate's slave nodes as displacement nodes ([`crate::rigid_plate::RigidPlate::solver_slaves`]).
    plate_slaves: Vec<Vec<usize>>,
    /// Per slave of every plate in turn (the order of [`System::plate_gaps`]): held in
    /// contact ([`crate::rigid_plate::held_penalty_law`]); empty when none is.
    plate_held: Vec<bool>,
}

/// A plate slave's signed gap and its plate's smoothing band and penalty
/// ([`System::plate_gaps`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateGap {
    pub gap_mm: f64,
    pub band_mm: f64,
    pub penalty_mn_per_mm: f64,
}

/// The embedded bodies written on the host: their tets as [`EmbeddedTet`]s and where each of
/// their nodes sits in the host.
#[derive(Debug, Default)]
struct EmbeddedSystem {
    tets: Vec<EmbeddedTet>,
    dofs: Vec<[usize; embedded::NDOF]>,
    /// Per embedded tet: its body and the host region whose law it replaces.
    body: Vec<usize>,
    host_region: Vec<usize>,
    /// Per body: the host tet and barycentric coordinates of each node.
    nodes: Vec<Vec<Embedded>>,
    out: Box<ElementOutput<{ embedded::NDOF }>>,
}

impl EmbeddedSystem {
    fn new(model: &Model) -> Result<Self, SetupError> {
        let mut sys = Self::default();
        if model.embedded.is_empty() {
            return Ok(sys);
        }
        let mesh = &model.mesh;
        let fail = |body: &str, message: String| SetupError::Embedding {
            body: body.to_string(),
            message,
        };
        if model.formulation == Formulation::Tet10 {
            return Err(fail(
                &model.embedded[0].name,
                "an embedded body needs a linear host element (tet4 or mini)".into(),
            ));
        }
        let index = HostIndex::from_mesh(mesh).map_err(|e| fail("host", e.to_string()))?;
        for (b, body) in model.embedded.iter().enumerate() {
            let located = embed_points(&index, &body.nodes, DEFAULT_TOL)
                .map_err(|e| fail(&body.name, e.to_string()))?;
            for (e, tet) in body.tets.iter().enumerate() {
                if tet.iter().any(|&n| n >= body.nodes.len()) {
                    return Err(fail(&body.name, format!("tet {e} names a missing node")));
                }
                let geom = TetGeometry::new(tet.map(|n| body.nodes[n]))
                    .filter(|g| g.volume > 0.0)
                    .ok_or_else(|| {
                        fail(&body.name, format!("tet {e} is degenerate or inverted"))
                    })?;
                let ties = tet.map(|n| (mesh.tets[located[n].tet], located[n].bary));
                let et = EmbeddedTet::new(&geom, ties);
                // the law replaced is that of the host tet holding the tet's centroid
                let c = (0..3).map(|k| tet.iter().map(|&n| body.nodes[n][k]).sum::<f64>() / 4.0);
                let c: Vec<f64> = c.collect();
                let host = index
                    .locate([c[0], c[1], c[2]], DEFAULT_TOL)
                    .map_or(located[tet[0]].tet, |h| h.tet);
                sys.dofs.push(et.dofs());
                sys.tets.push(et);
                sys.body.push(b);
                sys.host_region.push(mesh.tet_region[host]);
            }
            sys.nodes.push(located);
        }
        Ok(sys)
    }
}
/// Per-element state carried between evaluations: the bubble of each mixed element and the
/// linearization of its equation at the last evaluation (static condensation inside the
/// global Newton iteration; see [`mini_linearized`]).
#[derive(Debug, Clone)]
pub struct ElementState {
    pub bubbles: Vec<BubbleState>,
}

impl<'m> System<'m> {
    pub fn new(model: &'m Model) -> Result<Self, SetupError> {
        let mesh = &model.mesh;
        if model.materials.len() != mesh.regions.len() {
            return Err(SetupError::MaterialCount(
                model.materials.len(),
                mesh.regions.len(),
            ));
        }
        let shifts = TetShifts::new(mesh.n_tets(), &model.placements)?;
        if !model.placements.is_empty() && model.formulation == Formulation::Tet10 {
            return Err(SetupError::PlacementOrder);
        }
        let geometry = (0..mesh.n_tets())
            .map(|e| TetGeometry::new(shifts.corners(mesh, e)).ok_or(SetupError::DegenerateTet(e)))
            .collect::<Result<Vec<_>, _>>()?;
        let dofs = DofMap::new(model);
        if dofs.n_eq == 0 {
            return Err(SetupError::NoUnknowns);
        }
        let embedded = EmbeddedSystem::new(model)?;
        let ext = &embedded.dofs;
        // reference positions of all displacement nodes: vertices, edge nodes, part nodes
        let mut positions = match &dofs.quadratic {
            Some(q) => q.positions(mesh),
            None => mesh.nodes.clone(),
        };
        let membrane_nodes = model
            .membranes
            .iter()
            .map(|p| &p.nodes)
            .zip(&dofs.part_nodes);
        let beam_nodes = model.beams.iter().map(|p| &p.nodes).zip(&dofs.beam_nodes);
        for (nodes, map) in membrane_nodes.chain(beam_nodes) {
            for (i, &n) in map.iter().enumerate() {
                if n == positions.len() {
                    positions.push(nodes[i]);
                }
            }
        }
        let fabric = FabricSet::new(model, &dofs)?;
        let contact = ContactSet::new(model, &dofs, &positions)?;
        let beams = BeamSet::new(model, &dofs)?;
        let point_load_nodes = model
            .point_loads
            .iter()
            .map(|l| {
                dofs.node(&l.node)
                    .ok_or_else(|| SetupError::PointLoad(l.name.clone()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let cavity_v0 = cavity_reference_volumes(model)?;
        let mut couplings = fabric.couplings();
        couplings.extend(contact.couplings());
        couplings.extend(beams.couplings());
        // a cavity's pressure couples with the nodes of each of its wall triangles
        for (c, &pd) in model.cavities.iter().zip(&dofs.cavity_dofs) {
            for f in &c.facets {
                couplings.push(std::array::from_fn(|i| {
                    if i < 9 {
                        3 * f[i / 3] + i % 3
                    } else {
                        pd
                    }
                }));
            }
        }
        let (element_dofs, assembler) = match model.formulation {
            Formulation::Tet4 => {
                let ed: Vec<[usize; 12]> = mesh.tets.iter().map(|t| dofs.tet4_dofs(t)).collect();
                let a = Assembler::with_couplings(&dofs, &ed, ext, &couplings);
                (ElementDofs::Tet4(ed), a)
            }
            Formulation::Mini => {
                let ed: Vec<[usize; 16]> = mesh
                    .tets
                    .iter()
                    .enumerate()
                    .map(|(e, t)| dofs.mini_dofs(e, t))
                    .collect();
                let a = Assembler::with_couplings(&dofs, &ed, ext, &couplings);
                (ElementDofs::Mini(ed), a)
            }
            Formulation::Tet10 => {
                let q = dofs.quadratic.as_ref().ok_or(SetupError::NoUnknowns)?;
                let ed: Vec<[usize; 34]> = q
                    .tets
                    .iter()
                    .enumerate()
                    .map(|(e, t)| dofs.tet10_dofs(e, t))
                    .collect();
                let a = Assembler::with_couplings::<34, 1>(&dofs, &ed, &[], &couplings);
                (ElementDofs::Tet10(ed), a)
            }
        };
        let to6 = |set: &str, facets: &[[usize; 3]]| -> Result<Vec<[usize; 6]>, SetupError> {
            match &dofs.quadratic {
                None => Ok(Vec::new()),
                Some(q) => facets
                    .iter()
                    .enumerate()
                    .map(|(i, f)| {
                        q.triangle6(f).ok_or(SetupError::UnknownFacet {
                            set: set.to_string(),
                            facet: i,
                        })
                    })
                    .collect(),
            }
        };
        let pressure_facets6 = model
            .pressures
            .iter()
            .map(|l| to6(&l.name, &l.facets))
            .collect::<Result<Vec<_>, _>>()?;
        let traction_facets6 = model
            .tractions
            .iter()
            .map(|l| to6(&l.name, &l.facets))
            .collect::<Result<Vec<_>, _>>()?;
        let g = model.gravity_m_s2;
        let body_force = model
            .materials
            .iter()
            .map(|m| {
                Vector3::new(
                    body_force_mn_per_mm3(m.density_kg_m3, g[0]),
                    body_force_mn_per_mm3(m.density_kg_m3, g[1]),
                    body_force_mn_per_mm3(m.density_kg_m3, g[2]),
                )
            })
            .collect();
        let n = mesh.n_tets();
        let plate_slaves = model
            .plates
            .iter()
            .map(|p| p.solver_slaves(dofs.quadratic.as_ref()))
            .collect();
        Ok(Self {
            model,
            dofs,
            geometry,
            element_dofs,
            assembler,
            body_force,
            units: vec![(); n],
            positions,
            pressure_facets6,
            traction_facets6,
            embedded,
            fabric,
            contact,
            beams,
            point_load_nodes,
            cavity_v0,
            shifts,
            plate_slaves,
            plate_held: Vec::new(),
        })
    }

    /// Every plate slave's gap at state `x` and pseudo-time `t`, plate by plate, into `out`.
    pub fn plate_gaps(&self, x: &[f64], t: f64, out: &mut Vec<PlateGap>) {
        out.clear();
        for (plate, slaves) in self.model.plates.iter().zip(&self.plate_slaves) {
            for &n in slaves {
                let gap_mm = match self.positions.get(n) {
                    Some(_) => plate.gap(&current_position(&self.positions, x, n), t),
                    None => f64::INFINITY,
                };
                out.push(PlateGap {
                    gap_mm,
                    band_mm: plate.smoothing_mm.max(0.0),
                    penalty_mn_per_mm: plate.penalty_mn_per_mm,
                });
            }
        }
    }

    /// Holds the plate slaves flagged in `held` (the order of [`System::plate_gaps`]) in
    /// contact whatever their gap; an empty slice lets every one go.
    pub fn hold_plate_contacts(&mut self, held: &[bool]) {
        self.plate_held.clear();
        if held.iter().any(|&h| h) {
            self.plate_held.extend_from_slice(held);
        }
    }

    /// Each cavity's pressure, volume and target at state `x` and pseudo-time `t`.
    pub fn cavity_states(&self, x: &[f64], t: f64) -> Vec<crate::cavity::CavityState> {
        let at = |n: usize| current_position(&self.positions, x, n);
        self.model
            .cavities
            .iter()
            .zip(&self.dofs.cavity_dofs)
            .zip(&self.cavity_v0)
            .map(|((c, &pd), &v0)| crate::cavity::CavityState {
                name: c.name.clone(),
                pressure_kpa: x[pd],
                volume_mm3: c.volume(at),
                target_mm3: c.target_at(v0, t),
            })
            .collect()
    }

    /// The forces a correction `du` (over the equations) changes through the cavities'
    /// pressures, `‖Σ_c Δp_c ∂V_c/∂x‖` over the free displacement equations at state `x`:
    /// what a pressure-controlled increment of the same pressure change would start with.
    /// A volume-controlled increment starts in equilibrium with only its volume off, so this
    /// is its force scale (see `Newton::increment`).
    pub fn cavity_force_change(&self, x: &[f64], du: &[f64]) -> f64 {
        use crate::cavity::cone_volume_gradient;
        let mut f = vec![0.0; self.dofs.n_eq];
        for (c, &pd) in self.model.cavities.iter().zip(&self.dofs.cavity_dofs) {
            let q = self.dofs.eq[pd];
            if q == super::dofs::NONE {
                continue;
            }
            let dp = du[q as usize];
            let apex = Vector3::from(c.apex_mm);
            for t in &c.facets {
                let xc = t.map(|n| current_position(&self.positions, x, n) - apex);
                let g = cone_volume_gradient(&xc);
                for a in 0..3 {
                    for k in 0..3 {
                        let e = self.dofs.eq[3 * t[a] + k];
                        if e != super::dofs::NONE {
                            f[e as usize] += dp * g[a][k];
                        }
                    }
                }
            }
        }
        f.iter().map(|v| v * v).sum::<f64>().sqrt()
    }

    /// Adds each cavity's follower pressure, volume constraint and their tangent (Eq. 2 of
    /// [`crate::cavity`]); returns their share of the potential, `−p (V − V_t)`.
    fn cavity_contribution(
        &self,
        x: &[f64],
        t: f64,
        residual: &mut [f64],
        mut values: Option<&mut [f64]>,
    ) -> f64 {
        use crate::cavity::{cone_volume, cone_volume_gradient, cone_volume_hessian};
        let mut energy = 0.0;
        for ((c, &pd), &v0) in self
            .model
            .cavities
            .iter()
            .zip(&self.dofs.cavity_dofs)
            .zip(&self.cavity_v0)
        {
            let p = x[pd];
            let apex = Vector3::from(c.apex_mm);
            let mut volume = 0.0;
            for f in &c.facets {
                let xc = f.map(|n| current_position(&self.positions, x, n) - apex);
                volume += cone_volume(&xc);
                let g = cone_volume_gradient(&xc);
                for a in 0..3 {
                    for k in 0..3 {
                        residual[3 * f[a] + k] -= p * g[a][k];
                    }
                }
                if let Some(v) = values.as_deref_mut() {
                    let h = cone_volume_hessian(&xc);
                    let mut block = nalgebra::SMatrix::<f64, 10, 10>::zeros();
                    for i in 0..9 {
                        for j in 0..9 {
                            block[(i, j)] = -p * h[(i, j)];
                        }
                        block[(i, 9)] = -g[i / 3][i % 3];
                        block[(9, i)] = -g[i / 3][i % 3];
                    }
                    let gd: [usize; 10] =
                        std::array::from_fn(|i| if i < 9 { 3 * f[i / 3] + i % 3 } else { pd });
                    self.assembler.add_block(&self.dofs, &gd, &block, v);
                }
            }
            let gap = volume - c.target_at(v0, t);
            let compliance = c.compliance_mm3_per_kpa;
            residual[pd] -= gap + compliance * p;
            energy -= p * gap + 0.5 * compliance * p * p;
            if compliance != 0.0 {
                if let Some(v) = values.as_deref_mut() {
                    let block = nalgebra::SMatrix::<f64, 1, 1>::new(-compliance);
                    self.assembler.add_block(&self.dofs, &[pd], &block, v);
                }
            }
        }
        energy
    }

    /// Displacement of every node of every embedded body (in model order), interpolated from
    /// the host displacements in `x`.
    pub fn embedded_displacements(&self, x: &[f64]) -> Vec<Vec<[f64; 3]>> {
        let tets = &self.model.mesh.tets;
        let disp: Vec<[f64; 3]> = (0..self.model.mesh.n_nodes())
            .map(|n| [x[3 * n], x[3 * n + 1], x[3 * n + 2]])
            .collect();
        self.embedded
            .nodes
            .iter()
            .map(|nodes| nodes.iter().map(|e| e.interpolate(tets, &disp)).collect())
            .collect()
    }

    /// Adds the embedded tets' residual and tangent; returns their energy or the first
    /// failing one (numbered after the host tets).
    fn embedded_contribution(
        &mut self,
        x: &[f64],
        residual: &mut [f64],
        mut values: Option<&mut [f64]>,
    ) -> Result<f64, (usize, ElementFailure)> {
        let model = self.model;
        let n_host = model.mesh.n_tets();
        let es = &mut self.embedded;
        let mut energy = 0.0;
        for (e, et) in es.tets.iter().enumerate() {
            let u = std::array::from_fn(|m| {
                let n = et.hosts[m];
                Vector3::new(x[3 * n], x[3 * n + 1], x[3 * n + 2])
            });
            let lesion = &model.embedded[es.body[e]].material;
            let host = &model.materials[es.host_region[e]];
            embedded_tet(et, &u, lesion, host, &mut es.out).map_err(|f| (n_host + e, f))?;
            energy += es.out.energy;
            self.assembler
                .add_embedded(e, &es.dofs[e], &es.out, residual, values.as_deref_mut());
        }
        Ok(energy)
    }

    /// Displacement of every node of every membrane part (model order), mm.
    pub fn part_displacements(&self, x: &[f64]) -> Vec<Vec<[f64; 3]>> {
        self.dofs
            .part_nodes
            .iter()
            .map(|map| {
                map.iter()
                    .map(|&n| [x[3 * n], x[3 * n + 1], x[3 * n + 2]])
                    .collect()
            })
            .collect()
    }

    /// Displacement and rotation vector of every node of every beam part (model order).
    pub fn beam_states(&self, x: &[f64]) -> Vec<Vec<([f64; 3], [f64; 3])>> {
        self.dofs
            .beam_nodes
            .iter()
            .zip(&self.dofs.beam_rotations)
            .map(|(map, rot)| {
                map.iter()
                    .zip(rot)
                    .map(|(&n, &r)| {
                        (
                            [x[3 * n], x[3 * n + 1], x[3 * n + 2]],
                            [x[r], x[r + 1], x[r + 2]],
                        )
                    })
                    .collect()
            })
            .collect()
    }

    /// Section forces of every beam element at state `x`.
    pub fn beam_forces(&self, x: &[f64]) -> Vec<SectionForces> {
        self.beams.section_forces(self.model, &self.positions, x)
    }

    /// Every slave node in contact at state `x`, pseudo-time `t`.
    pub fn contact_touches(&self, x: &[f64], t: f64) -> Vec<NodeTouch> {
        self.contact.touches(&self.positions, x, t)
    }

    /// Ends an increment converged at state `x`, pseudo-time `t`: the friction anchors and
    /// normal forces of the contact pairs move on to it ([`ContactSet::commit`]). Returns
    /// the relative change of the normal forces (0 without friction).
    pub fn commit(&mut self, x: &[f64], t: f64) -> f64 {
        self.contact.commit(&self.positions, x, t)
    }

    /// Friction's staggering within an increment: the anchored points' normal forces become
    /// those of state `x` ([`ContactSet::refresh_normal_forces`]); their relative change.
    pub fn refresh_normal_forces(&mut self, x: &[f64], t: f64) -> f64 {
        self.contact.refresh_normal_forces(&self.positions, x, t)
    }

    /// One Uzawa step of the contact pairs' augmented multipliers at state `x`
    /// ([`ContactSet::augment`]); `None` without augmentation.
    pub fn augment(&mut self, x: &[f64], t: f64) -> Option<Uzawa> {
        self.contact.augment(&self.positions, x, t)
    }

    pub fn set_contact_multipliers(&mut self, m: Vec<Vec<f64>>) {
        self.contact.set_multipliers(m);
    }

    /// The contact pairs' friction anchors, to go back to with [`System::restore`].
    pub fn friction_state(&self) -> FrictionState {
        self.contact.friction_state()
    }

    pub fn restore(&mut self, state: FrictionState) {
        self.contact.restore(state);
    }

    /// Strain and membrane force of every membrane triangle at state `x`, pseudo-time `t`.
    pub fn fabric_stresses(&self, x: &[f64], t: f64) -> Vec<TriangleStress> {
        self.fabric.stresses(self.model, &self.positions, x, t)
    }

    pub fn initial_state(&self) -> ElementState {
        let n = match self.model.formulation {
            Formulation::Tet4 | Formulation::Tet10 => 0,
            Formulation::Mini => self.model.mesh.n_tets(),
        };
        ElementState {
            bubbles: vec![BubbleState::default(); n],
        }
    }

    /// Location of the node of every equation (pressures sit at their vertex).
    pub fn equation_positions(&self) -> Vec<[f64; 3]> {
        let mut out = vec![[0.0; 3]; self.dofs.n_eq];
        let nd = 3 * self.dofs.n_disp_nodes;
        let np = self.dofs.pressure_node.len();
        // a beam node's rotations sit at its position
        let mut rotation_node = vec![0; self.dofs.n_dofs - nd - np];
        for (map, rot) in self.dofs.beam_nodes.iter().zip(&self.dofs.beam_rotations) {
            for (&n, &r) in map.iter().zip(rot) {
                rotation_node[r - nd - np..r - nd - np + 3].fill(n);
            }
        }
        for (d, &q) in self.dofs.eq.iter().enumerate() {
            if q != super::dofs::NONE {
                let node = if d < nd {
                    d / 3
                } else if d < nd + np {
                    self.dofs.pressure_node[d - nd]
                } else {
                    rotation_node[d - nd - np]
                };
                out[q as usize] = self.positions[node];
            }
        }
        out
    }

    /// Adds the penalty response of every rigid plate at its slave nodes (for the quadratic
    /// element with the edge nodes of its slave surface); returns the penalty energy.
    fn plate_contact(
        &self,
        x: &[f64],
        t: f64,
        residual: &mut [f64],
        mut values: Option<&mut [f64]>,
    ) -> f64 {
        let mut energy = 0.0;
        let nodes = &self.positions;
        let mut pair = 0;
        for (plate, slaves) in self.model.plates.iter().zip(&self.plate_slaves) {
            for &n in slaves {
                let held = self.plate_held.get(pair).copied().unwrap_or(false);
                pair += 1;
                if n >= nodes.len() {
                    continue;
                }
                let cur = current_position(nodes, x, n);
                let response = if held {
                    Some(plate.held_response(&cur, t))
                } else {
                    plate.node_response(&cur, t)
                };
                if let Some(c) = response {
                    energy += c.energy;
                    for i in 0..3 {
                        residual[3 * n + i] += c.residual[i];
                    }
                    if let Some(v) = values.as_deref_mut() {
                        let g = [3 * n, 3 * n + 1, 3 * n + 2];
                        self.assembler.add_block(&self.dofs, &g, &c.tangent, v);
                    }
                }
            }
        }
        energy
    }

    /// True when the tangent is symmetric and a factorization without pivoting serves it
    /// (no follower pressure on an open surface; no cavity, whose bordered system has a
    /// zero diagonal and is factored by LU).
    pub fn is_symmetric(&self) -> bool {
        self.model.pressures.is_empty() && self.model.cavities.is_empty()
    }

    /// Residual (all unknowns, reactions at constrained ones) and optionally the tangent on
    /// the free equations, at state `x` and pseudo-time `t`. Returns the energy or the first
    /// failing element.
    pub fn evaluate(
        &mut self,
        x: &[f64],
        state: &mut ElementState,
        t: f64,
        residual: &mut [f64],
        mut values: Option<&mut [f64]>,
    ) -> Result<f64, (usize, ElementFailure)> {
        residual.iter_mut().for_each(|r| *r = 0.0);
        if let Some(v) = values.as_deref_mut() {
            v.iter_mut().for_each(|a| *a = 0.0);
        }
        let model = self.model;
        let mesh = &model.mesh;
        // placed tets pulled towards a rest shape of their own move their geometry with t
        if self.shifts.set_time(t) {
            for e in self.shifts.moving_tets() {
                match TetGeometry::new(self.shifts.corners(mesh, e)).filter(|g| g.volume > 0.0) {
                    Some(g) => self.geometry[e] = g,
                    None => return Err((e, ElementFailure::Inverted { jacobian: 0.0 })),
                }
            }
        }
        let gscale = model.gravity_curve.value(t);
        let body: Vec<Vector3<f64>> = self.body_force.iter().map(|b| b * gscale).collect();
        let dofs = &self.dofs;
        let disp = |n: usize| Vector3::new(x[3 * n], x[3 * n + 1], x[3 * n + 2]);
        let geometry = &self.geometry;
        let shifts = &self.shifts;
        let mut energy = match &self.element_dofs {
            ElementDofs::Tet4(ed) => self.assembler.assemble(
                ed,
                &mut self.units,
                |e, _, out| {
                    let tet = &mesh.tets[e];
                    let u = shifts.from_placement(e, tet.map(disp));
                    let r = mesh.tet_region[e];
                    tet4(&geometry[e], &u, &model.materials[r], &body[r], out)
                },
                residual,
                values.as_deref_mut(),
            )?,
            ElementDofs::Mini(ed) => {
                let tp = &self.dofs.tet_pressure;
                self.assembler.assemble(
                    ed,
                    &mut state.bubbles,
                    |e, b, out| {
                        let tet = &mesh.tets[e];
                        let u = shifts.from_placement(e, tet.map(disp));
                        let p = tp[e].map(|q| x[dofs.pressure_dof(q)]);
                        let r = mesh.tet_region[e];
                        mini_linearized(&geometry[e], &u, &p, b, &model.materials[r], &body[r], out)
                    },
                    residual,
                    values.as_deref_mut(),
                )?
            }
            ElementDofs::Tet10(ed) => {
                let tp = &self.dofs.tet_pressure;
                let q10 = match &self.dofs.quadratic {
                    Some(q) => &q.tets,
                    None => return Ok(0.0),
                };
                self.assembler.assemble(
                    ed,
                    &mut self.units,
                    |e, _, out| {
                        let u = q10[e].map(disp);
                        let p = tp[e].map(|q| x[dofs.pressure_dof(q)]);
                        let r = mesh.tet_region[e];
                        tet10(&geometry[e], &u, &p, &model.materials[r], &body[r], out)
                    },
                    residual,
                    values.as_deref_mut(),
                )?
            }
        };
        energy += self.embedded_contribution(x, residual, values.as_deref_mut())?;
        energy += self.plate_contact(x, t, residual, values.as_deref_mut());
        energy += self.cavity_contribution(x, t, residual, values.as_deref_mut());
        for (load, &n) in model.point_loads.iter().zip(&self.point_load_nodes) {
            let f = load.curve.value(t);
            for k in 0..3 {
                residual[3 * n + k] -= load.force_mn[k] * f;
                energy -= load.force_mn[k] * f * x[3 * n + k];
            }
        }
        if !self.fabric.is_empty() || !self.contact.is_empty() || !self.beams.is_empty() {
            let mut sink = BlockSink {
                assembler: &self.assembler,
                dofs: &self.dofs,
                residual: &mut *residual,
                values: values.as_deref_mut(),
            };
            energy += self
                .fabric
                .contribution(model, &self.positions, x, t, &mut sink);
            energy += self.contact.contribution(&self.positions, x, t, &mut sink);
            energy += self
                .beams
                .contribution(model, &self.positions, x, &mut sink);
        }
        if self.dofs.quadratic.is_some() {
            let pos = &self.positions;
            for (load, facets) in model.pressures.iter().zip(&self.pressure_facets6) {
                let p = load.pressure_kpa * load.curve.value(t);
                for f in facets {
                    let xc = f.map(|n| Vector3::from(pos[n]) + disp(n));
                    let (r, k) = follower_pressure6(&xc, p);
                    for a in 0..6 {
                        for i in 0..3 {
                            residual[3 * f[a] + i] += r[a][i];
                        }
                    }
                    if let Some(v) = values.as_deref_mut() {
                        let g: [usize; 18] = std::array::from_fn(|i| 3 * f[i / 3] + i % 3);
                        self.assembler.add_block(&self.dofs, &g, &k, v);
                    }
                }
            }
            for (load, facets) in model.tractions.iter().zip(&self.traction_facets6) {
                let tr = Vector3::from(load.traction_kpa) * load.curve.value(t);
                for f in facets {
                    let x0 = f.map(|n| Vector3::from(pos[n]));
                    let fa = dead_traction6(&x0, &tr);
                    for a in 0..6 {
                        for i in 0..3 {
                            residual[3 * f[a] + i] -= fa[a][i];
                        }
                        energy -= fa[a].dot(&disp(f[a]));
                    }
                }
            }
            return Ok(energy);
        }
        for load in &model.pressures {
            let p = load.pressure_kpa * load.curve.value(t);
            for f in &load.facets {
                let xc = f.map(|n| Vector3::from(mesh.nodes[n]) + disp(n));
                let (r, k) = follower_pressure(&xc, p);
                for a in 0..3 {
                    for i in 0..3 {
                        residual[3 * f[a] + i] += r[a][i];
                    }
                }
                if let Some(v) = values.as_deref_mut() {
                    let g: [usize; 9] = std::array::from_fn(|i| 3 * f[i / 3] + i % 3);
                    self.assembler.add_block(&self.dofs, &g, &k, v);
                }
            }
        }
        for load in &model.tractions {
            let tr = Vector3::from(load.traction_kpa) * load.curve.value(t);
            for f in &load.facets {
                let x0 = f.map(|n| Vector3::from(mesh.nodes[n]));
                let fa = dead_traction(&x0, &tr);
                for &n in f {
                    for i in 0..3 {
                        residual[3 * n + i] -= fa[i];
                    }
                    energy -= fa.dot(&disp(n));
                }
            }
        }
        Ok(energy)
    }
}

/// Each cavity's volume in the reference configuration, after checking its wall: vertex
/// triangles (a quadratic mesh's curved faces are not yet cavity walls) and a finite target.
fn cavity_reference_volumes(model: &Model) -> Result<Vec<f64>, SetupError> {
    let nodes = &model.mesh.nodes;
    model
        .cavities
        .iter()
        .map(|c| {
            let fail = |message: String| SetupError::Cavity {
                name: c.name.clone(),
                message,
            };
            if model.formulation == Formulation::Tet10 {
                return Err(fail(
                    "a cavity needs a linear element (tet4 or mini)".into(),
                ));
            }
            if c.facets.is_empty() {
                return Err(fail("the cavity has no wall triangles".into()));
            }
            if let Some(f) = c
                .facets
                .iter()
                .position(|f| f.iter().any(|&n| n >= nodes.len()))
            {
                return Err(fail(format!("wall triangle {f} names a missing node")));
            }
            if !c.target_mm3.is_finite() || c.target_mm3 < 0.0 {
                return Err(fail(format!(
                    "target volume {} mm3 is not a volume",
                    c.target_mm3
                )));
            }
            if !c.compliance_mm3_per_kpa.is_finite() || c.compliance_mm3_per_kpa < 0.0 {
                return Err(fail(format!(
                    "compliance {} mm3/kPa is not a compliance",
                    c.compliance_mm3_per_kpa
                )));
            }
            Ok(c.volume(|n| Vector3::from(nodes[n])))
        })
        .collect()
}
