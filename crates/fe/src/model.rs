//! The boundary-value problem handed to the solver: a validated mesh, one material per
//! region, the element formulation, constraints and loads.

pub use super::element::beam::BeamSection;
pub use super::element::membrane::Fabric;
use super::load_curve::LoadCurve;
use super::material::Material;
use super::mesh::Mesh;
pub use super::rigid_plate::RigidPlate;

/// The element formulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Formulation {
    /// Plain displacement tet4 (locks for nearly incompressible tissue).
    Tet4,
    /// Herrmann / MINI mixed u–p tet with a condensed bubble (locking-free; the default).
    #[default]
    Mini,
    /// Quadratic 10-node tet built from the tet4 mesh, with linear pressure (Taylor–Hood).
    Tet10,
}

impl Formulation {
    /// The name in job specs and reports: `tet4`, `mini`, `tet10`.
    pub fn name(self) -> &'static str {
        match self {
            Formulation::Tet4 => "tet4",
            Formulation::Mini => "mini",
            Formulation::Tet10 => "tet10",
        }
    }
}

/// Prescribed displacement of a node set: the components marked in `components` follow
/// `displacement_mm * curve(t)`; a fixed set has zero displacement.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraint {
    pub name: String,
    pub nodes: Vec<usize>,
    pub components: [bool; 3],
    pub displacement_mm: [f64; 3],
    pub curve: LoadCurve,
}

impl Constraint {
    pub fn fixed(name: &str, nodes: Vec<usize>) -> Self {
        Self {
            name: name.to_string(),
            nodes,
            components: [true; 3],
            displacement_mm: [0.0; 3],
            curve: LoadCurve::ramp(),
        }
    }
}

/// Follower pressure (kPa) on outward-oriented surface triangles, `pressure_kpa * curve(t)`,
/// acting against the current outward normal (positive pushes into the body).
#[derive(Debug, Clone, PartialEq)]
pub struct Pressure {
    pub name: String,
    pub facets: Vec<[usize; 3]>,
    pub pressure_kpa: f64,
    pub curve: LoadCurve,
}

/// Dead traction (kPa, per unit reference area) on surface triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct Traction {
    pub name: String,
    pub facets: Vec<[usize; 3]>,
    pub traction_kpa: [f64; 3],
    pub curve: LoadCurve,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub mesh: Mesh,
    /// One material per mesh region, in the order of `mesh.regions`.
    pub materials: Vec<Material>,
    pub formulation: Formulation,
    /// Gravitational acceleration (m/s^2), scaled by `gravity_curve(t)`.
    pub gravity_m_s2: [f64; 3],
    pub gravity_curve: LoadCurve,
    pub constraints: Vec<Constraint>,
    pub pressures: Vec<Pressure>,
    pub tractions: Vec<Traction>,
    /// Frictionless rigid plates acting on their slave (vertex) nodes by penalty.
    pub plates: Vec<RigidPlate>,
    /// Independent tet meshes tied into the host mesh (embedded-element method).
    pub embedded: Vec<EmbeddedBody>,
    /// Axes along which the mass centre stays in place (a translation only inertia holds;
    /// see [`super::mass_centre`]). A constraint pins one node along them during the solve.
    pub mass_centre_held: [bool; 3],
    /// Fabric parts with their own nodes (a bra's cups, band and straps; a skin membrane),
    /// numbered after the mesh's displacement nodes ([`super::dofs::DofMap::part_node`]).
    pub membranes: Vec<MembranePart>,
    /// Deformable–deformable contact between surfaces of the mesh and of the parts.
    pub contacts: Vec<ContactPair>,
    /// Beam parts (a bra's under-wire and gore) with their own nodes, each with a position
    /// and a rotation (see [`super::element::beam`]).
    pub beams: Vec<BeamPart>,
    /// Dead point forces on single nodes.
    pub point_loads: Vec<PointLoad>,
    /// Cavities held at a prescribed volume, each with its pressure as an unknown
    /// ([`crate::cavity`]).
    pub cavities: Vec<crate::cavity::Cavity>,
    /// Tets stress-free where they were set in, not at the reference (an implant placed in
    /// its inflated pocket; [`crate::placement`]).
    pub placements: Vec<crate::placement::Placement>,
}

/// A node of the model: a mesh vertex, or a node of a membrane or beam part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeRef {
    Mesh(usize),
    Membrane { part: usize, node: usize },
    Beam { part: usize, node: usize },
}

/// A dead force (mN) on one node, `force_mn * curve(t)`.
#[derive(Debug, Clone, PartialEq)]
pub struct PointLoad {
    pub name: String,
    pub node: NodeRef,
    pub force_mn: [f64; 3],
    pub curve: LoadCurve,
}

/// A chain of straight 2-node beams with its own nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamPart {
    pub name: String,
    /// Reference node positions, mm.
    pub nodes: Vec<[f64; 3]>,
    pub elements: Vec<[usize; 2]>,
    pub section: BeamSection,
    /// Fixes each element's section axis `d2` (its part normal to the element).
    pub up: [f64; 3],
    /// Nodes (of this part) clamped: position and rotation held.
    pub fixed: Vec<usize>,
    /// Nodes of this part that share the position of another node (a wire sewn into a cup
    /// or band); their rotations stay their own (a pin joint).
    pub tied: Vec<(usize, NodeRef)>,
}

/// A membrane of flat triangles with its own nodes (see [`super::element::membrane`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MembranePart {
    pub name: String,
    /// Reference node positions, mm.
    pub nodes: Vec<[f64; 3]>,
    /// Triangles over `nodes`; their orientation gives the side a contact normal points to.
    pub triangles: Vec<[usize; 3]>,
    pub fabric: Fabric,
    /// The reference is the fabric stretched by `pre_stretch` from rest (1: no pre-tension;
    /// 1.2: the 20 % of a bra band), reached as `1 + (pre_stretch - 1) curve(t)`.
    pub pre_stretch: f64,
    /// Per triangle, the direction of the pre-stretch (the band's length); empty: the
    /// pre-stretch is equibiaxial.
    pub pre_stretch_directions: Vec<[f64; 3]>,
    pub pre_stretch_curve: LoadCurve,
    /// Nodes (of this part) held in place: anchors on a rigid body (strap ends at the
    /// shoulders, a skin membrane's edge on the chest wall).
    pub fixed: Vec<usize>,
    /// Nodes of this part tied to another node (`(part node, node)`): a mesh vertex (a skin
    /// membrane on the breast surface) or a node of an earlier membrane part (a cup sewn to
    /// the band); they share its displacement.
    pub tied: Vec<(usize, NodeRef)>,
    /// Bending stiffness from the fabric's thickness by discrete-shell hinges on the part's
    /// interior edges ([`super::element::discrete_shell`]); `false`: a pure membrane.
    pub bending: bool,
}

impl MembranePart {
    /// A membrane over surface triangles of `mesh` whose every node is a mesh vertex (a skin
    /// on the breast's outer surface): no unknowns of its own, it adds the fabric's in-plane
    /// stiffness to the surface it covers. No pre-stretch.
    pub fn on_surface(name: &str, mesh: &Mesh, facets: &[[usize; 3]], fabric: Fabric) -> Self {
        let mut local = std::collections::BTreeMap::new();
        for f in facets {
            for &v in f {
                let next = local.len();
                local.entry(v).or_insert(next);
            }
        }
        let mut nodes = vec![[0.0; 3]; local.len()];
        let mut tied = Vec::with_capacity(local.len());
        for (&v, &i) in &local {
            nodes[i] = mesh.nodes.get(v).copied().unwrap_or([f64::NAN; 3]);
            tied.push((i, NodeRef::Mesh(v)));
        }
        Self {
            name: name.to_string(),
            nodes,
            triangles: facets.iter().map(|f| f.map(|v| local[&v])).collect(),
            fabric,
            pre_stretch: 1.0,
            pre_stretch_directions: Vec::new(),
            pre_stretch_curve: LoadCurve::ramp(),
            fixed: Vec::new(),
            tied,
            bending: false,
        }
    }
}

/// One side of a contact pair.
#[derive(Debug, Clone, PartialEq)]
pub enum ContactSurface {
    /// Outward-oriented boundary triangles of the mesh (vertex indices).
    Mesh(Vec<[usize; 3]>),
    /// The triangles of a membrane part (by index in [`Model::membranes`]); its normal is
    /// that of the triangles' orientation.
    Membrane(usize),
    /// The triangles of several membrane parts as one surface (a bra's components, which
    /// share their seams): a node meets the one triangle nearest it whatever its part.
    Membranes(Vec<usize>),
}

/// Penalty contact (see [`super::contact::segment`]), frictionless or with Coulomb friction:
/// the points of `slave`
/// ([`SlavePoints`]) may not cross the triangles of `master` against their normal. With
/// `two_pass` the roles are also swapped, and each pass carries half the penalty.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactPair {
    pub name: String,
    pub slave: ContactSurface,
    pub master: ContactSurface,
    /// Contact pressure per millimetre of penetration, kPa/mm (the nodal penalty is this
    /// times the slave node's tributary area).
    pub penalty_kpa_per_mm: f64,
    /// Master triangles within this distance of a slave node's reference position are its
    /// candidates for the whole solve (how far the surfaces may slide), mm.
    pub search_radius_mm: f64,
    /// Where the slave side meets the master: at its nodes, or at points spread over its
    /// facets.
    pub slave_points: SlavePoints,
    /// A slave node further than this behind a master plane (beyond any interference it
    /// started with) is on the far side of that surface, not in contact with it, mm.
    pub depth_limit_mm: f64,
    /// Width over which the penalty's stiffness ramps up (0: it jumps at first touch), mm
    /// ([`super::contact::segment::Penalty`]).
    pub smoothing_mm: f64,
    pub two_pass: bool,
    /// Coulomb friction coefficient (0: frictionless), its tangential penalty the normal one.
    pub friction: f64,
    /// Augmented Lagrangian (Uzawa) at full load: the converged state is re-solved with each
    /// point's multiplier raised by its penalty force until no point penetrates deeper than
    /// this, mm (0: penalty only).
    pub augmentation_tol_mm: f64,
}

/// Where a contact pair's slave side is kept out of the master surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlavePoints {
    /// At the slave nodes, each with its tributary area (node-to-segment).
    Nodes,
    /// At the centroids of the `n x n` sub-triangles of every slave facet, each with its
    /// share of the facet's area (segment-to-segment by quadrature, "Gauss point to
    /// segment"): the contact pressure is integrated over the facets, so a uniform pressure
    /// gives consistent nodal forces whichever side is the finer.
    Facets(usize),
}

/// A tet mesh that overlaps the host mesh and is tied to it: every node follows the host's
/// displacement at its reference position (the embedded lesion of seed 002, model 4). Its
/// material replaces the host's in the overlap (see [`super::element::embedded`]).
#[derive(Debug, Clone, PartialEq)]
pub struct EmbeddedBody {
    pub name: String,
    /// Reference node positions, mm; every node must lie inside the host mesh.
    pub nodes: Vec<[f64; 3]>,
    pub tets: Vec<[usize; 4]>,
    pub material: Material,
}

impl Model {
    /// The plates as the solver applies them ([`RigidPlate::solver_slaves`]), with the
    /// reference positions of the displacement nodes their slave ids refer to (none without
    /// plates).
    pub fn solver_plates(&self) -> (Vec<RigidPlate>, Vec<[f64; 3]>) {
        if self.plates.is_empty() {
            return (Vec::new(), Vec::new());
        }
        if self.formulation != Formulation::Tet10 {
            return (self.plates.clone(), self.mesh.nodes.clone());
        }
        let q = crate::mesh::quadratic::QuadraticTets::new(&self.mesh);
        let plates = self
            .plates
            .iter()
            .map(|p| RigidPlate {
                nodes: p.solver_slaves(Some(&q)),
                ..p.clone()
            })
            .collect();
        (plates, q.positions(&self.mesh))
    }

    pub fn new(mesh: Mesh, materials: Vec<Material>, formulation: Formulation) -> Self {
        Self {
            mesh,
            materials,
            formulation,
            gravity_m_s2: [0.0; 3],
            gravity_curve: LoadCurve::ramp(),
            constraints: Vec::new(),
            pressures: Vec::new(),
            tractions: Vec::new(),
            plates: Vec::new(),
            embedded: Vec::new(),
            mass_centre_held: [false; 3],
            membranes: Vec::new(),
            contacts: Vec::new(),
            beams: Vec::new(),
            point_loads: Vec::new(),
            cavities: Vec::new(),
            placements: Vec::new(),
        }
    }

    pub fn material_of(&self, tet: usize) -> &Material {
        &self.materials[self.mesh.tet_region[tet]]
    }

    /// Holds every load, prescribed motion and pre-stretch at its value at the end of the
    /// load path (`t = 1`): the start of a second solve from a converged first (an implant
    /// set into the breast its pocket's inflation deformed).
    pub fn hold_loads(&mut self) {
        let hold = |c: &mut LoadCurve| *c = LoadCurve::constant(c.value(1.0));
        hold(&mut self.gravity_curve);
        self.constraints.iter_mut().for_each(|c| hold(&mut c.curve));
        self.pressures.iter_mut().for_each(|c| hold(&mut c.curve));
        self.tractions.iter_mut().for_each(|c| hold(&mut c.curve));
        self.plates.iter_mut().for_each(|c| hold(&mut c.curve));
        self.point_loads.iter_mut().for_each(|c| hold(&mut c.curve));
        self.cavities.iter_mut().for_each(|c| hold(&mut c.curve));
        self.membranes
            .iter_mut()
            .for_each(|c| hold(&mut c.pre_stretch_curve));
    }

    /// Moves the stress-free reference of the mesh to `nodes` (an unloaded shape), and with
    /// it the rest position of every membrane node tied to a mesh node (a skin on the
    /// surface), so that the reference stays stress-free for the membranes too.
    pub fn set_reference_nodes(&mut self, nodes: Vec<[f64; 3]>) {
        self.mesh.nodes = nodes;
        for part in &mut self.membranes {
            for &(i, to) in &part.tied {
                if let NodeRef::Mesh(v) = to {
                    if let (Some(x), Some(rest)) = (self.mesh.nodes.get(v), part.nodes.get_mut(i)) {
                        *rest = *x;
                    }
                }
            }
        }
    }
}
