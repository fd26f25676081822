//! NiftySim XML model files (`<Model>`): a reader into [`NiftySimModel`] and its conversion to
//! the mesh model ([`NiftySimModel::to_mesh`]).
//!
//! NiftySim (Z. Taylor et al.; an explicit total-Lagrangian FE solver, mostly run on GPUs)
//! describes a whole analysis in one XML file: system parameters, nodes, elements, element sets
//! with their materials, constraints (fixed and prescribed DOFs, forces, gravity) and rigid
//! contact objects. The file carries no units; breast models use mm, kg and s, so stresses and
//! the material parameters are in kPa, forces in mN (kg mm s^-2), accelerations in mm/s^2 and
//! densities in kg/mm^3. The doc comments below state units in that system.
//!
//! # What is read
//!
//! The children of `<Model>` are looked up by name, in any order (as NiftySim does); numbers are
//! whitespace-separated in the text of an element, and every index is **0-based** (NiftySim
//! indexes its arrays with them directly).
//!
//! * `<SystemParams>`: `TimeStep` and `TotalTime` (required, as in NiftySim), `DampingCoeff`,
//!   `Density`, `DoDeformableCollision`; any other child is kept by name with its text
//!   ([`SystemParams::other`]).
//! * `<Nodes DOF="3" NumNodes="n">`: `3 n` coordinates. `DOF`, when present, must be 3.
//! * `<Elements Type="T4" NumEls="m">`: `4 m` node indices. `T4` and `T4ANP` (NiftySim's
//!   average-nodal-pressure variant of the same linear tet) are read; any other type, e.g. `H8`
//!   hexahedra, is [`NiftySimError::UnsupportedElementType`].
//! * `<ElementSet Size="k">`: a `<Material Type="..">` with `<ElasticParams NumParams="p">`
//!   (optionally `<ViscoParams>` and a per-set `<Density>`), and the element indices as the
//!   set's own text, before or after the `<Material>`. `Size="all"` means every element, and a
//!   single index with `Size="k"`, `k > 1`, means the `k` consecutive elements from it (both
//!   NiftySim conventions). `Type="NH"` (neo-Hookean, parameters `mu K`) becomes
//!   [`NiftyMaterial::NeoHookean`]; every other type (`LE`, `NHV`, `TI`, `TIV`, `AB`, `PY`, ...)
//!   is kept by name with its raw parameters ([`NiftyMaterial::Other`]).
//! * `<Constraint Type=".." NumNodes=".." [DOF=".."] [LoadShape=".."]>` with `<Nodes>`:
//!   `Fix`, `Disp` and `Force` (with `DOF` 0, 1, 2 or `all`; absent means all, as in NiftySim;
//!   `Disp`/`Force` with `<Magnitudes Type="UNIFORM">` (one value for all nodes) or
//!   `Type="DIFFORM"` (one per node), when present) and `Gravity` (`<AccelerationMagnitude>`,
//!   `<AccelerationDirection>`, normalised on reading as NiftySim does). `NumNodes="all"` means
//!   every node and a single node index with `NumNodes="k"`, `k > 1`, the `k` consecutive nodes
//!   from it. Other types (`Pressure`, `Traction`, ...) are kept by name
//!   ([`ConstraintKind::Other`]) with their `<Nodes>` when they have a `NumNodes`, else none.
//!   Nodes selected by a surface normal (`SpecType="NORMAL"`) are not supported.
//! * `<ContactPlate>`: the corners `<a>`, `<b>`, `<c>`, the displacement `<Disp>` (reached at the
//!   end of the analysis along the load shape) and the slave nodes `<SlvNodes>` (a `NumNodes`
//!   attribute, when present, must match the list).
//! * Any other child of `<Model>` (`Output`, `ContactCylinder`, `ContactUSProbe`,
//!   `ContactSurface`, shell element sets, ...) is not read; its name is listed in
//!   [`NiftySimModel::ignored`]. Meshes loaded from another file (`<VTKMesh>`, `<MSHMesh>`) and
//!   `<SubModel>`s are [`NiftySimError::Unsupported`].
//!
//! # Contact plates
//!
//! A NiftySim plate is the parallelogram `a + s (b - a) + t (c - a)`, `s, t <= 1`. Its normal
//! `N = (b - a) x (c - a) / |..|` ([`ContactPlate::normal`]) points to the side the slave nodes
//! must stay on: NiftySim's kernel treats a slave node `p` with `N . (p - a) < 0` as having
//! penetrated and projects it back onto the plane. So `N` points from the plate into the body.
//! In the shared breast compression model both plates follow that convention (the upper plate at
//! `y = 166.66` has `N = -y`, the lower one at `y = 39.952` has `N = +y`; every node is on the
//! positive side, the extreme nodes on the planes), and each plate's `Disp` is along its normal,
//! toward the breast. [`ContactPlate::normal_toward`] orients the normal toward a given point
//! for files written with the other winding.
//!
//! # Mapping to the mesh
//!
//! [`NiftySimModel::to_mesh`] keeps the nodes and the tets in file order. Each non-empty element
//! set `i` (index among the `<ElementSet>`s of the file) becomes the region `set_<i>`; every
//! element must be in exactly one set ([`NiftySimError::ElementInNoSet`],
//! [`NiftySimError::ElementInTwoSets`]). Node sets (sorted, without duplicates; empty ones are
//! left out): `constraint_<i>_<type>` for constraint `i` (type lower-cased, e.g.
//! `constraint_0_fix`, `constraint_1_gravity`), `plate_<j>_slaves` for plate `j`, and `fixed_x`,
//! `fixed_y`, `fixed_z`: the nodes with that DOF fixed by a `Fix` constraint. The mesh is then
//! reoriented ([`Mesh::fix_orientation`]; a tet with negative volume has its nodes 2 and 3
//! swapped) and validated ([`Mesh::validate`], warnings logged with `tracing`), as the VTK reader
//! does. Material parameters, constraints' DOFs and magnitudes and the plates stay in the
//! [`NiftySimModel`]. Note that NiftySim's NH strain energy is
//! `mu/2 (I1bar - 3) + K/2 (J - 1)^2` (the volumetric part of `tledMaterialNH`).
//!
//! # The shared breast compression model
//!
//! `volmesh3-model.xml` (17,595 nodes, 95,865 T4 tets, three NH sets, one z-fix, ramped gravity,
//! two plates; see the tests) has the node order and the tets of `volmesh3.vtk`: the tets are
//! identical, the coordinates agree to 5e-4 mm (the XML rounds them to 3 decimals), element sets
//! 0, 1, 2 are the cells with `materials` 1, 2, 3, and the fixed nodes are those with
//! `boundaryConditions` 1. Every tet is positively oriented, so [`NiftySimModel::to_mesh`] keeps
//! them as they are.
//!
//! # Errors
//!
//! The reader never panics on malformed input. Each [`NiftySimError`] but the file and mesh ones
//! names the element by its path from the root, with the 0-based index among same-named
//! siblings (e.g. `Model/Constraint[1]/Nodes`), and a [`Location`] (line, byte) of the start tag
//! or of the offending number. Malformed numbers (non-finite values, negative or fractional
//! indices included), counts that disagree with `NumNodes`, `NumEls`, `Size` or `NumParams`, and
//! indices out of range are errors, as are missing required elements and attributes. Nothing is
//! allocated from a count the file claims before the data backing it has been read.
//!
//! # Implementation
//!
//! The XML is parsed by the small hand-written parser of [`crate::io::vtk`] (elements,
//! attributes and text only), which is all a NiftySim model uses.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::fe::mesh::{cross, dot, sub, Mesh, MeshError};
use crate::io::vtk::xml::{self, Doc};
use crate::io::vtk::{Location, VtkErrorKind};

// ---------------------------------------------------------------------------------------------
// The model
// ---------------------------------------------------------------------------------------------

/// A NiftySim model as read (see the module docs). Units mm, kg, s; indices 0-based.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NiftySimModel {
    /// `<SystemParams>`.
    pub system: SystemParams,
    /// The `Type` of `<Elements>`: `"T4"` or `"T4ANP"` (both 4-node linear tets).
    pub element_type: String,
    /// Node coordinates, mm, in file order.
    pub nodes: Vec<[f64; 3]>,
    /// Tets as node indices, in file order and file node order (not reoriented).
    pub tets: Vec<[usize; 4]>,
    /// The `<ElementSet>`s, in file order.
    pub element_sets: Vec<ElementSet>,
    /// The `<Constraint>`s, in file order.
    pub constraints: Vec<Constraint>,
    /// The `<ContactPlate>`s, in file order.
    pub plates: Vec<ContactPlate>,
    /// Names of the children of `<Model>` that were not read (each name once, in file order).
    pub ignored: Vec<String>,
}

/// `<SystemParams>`: the explicit-dynamics settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SystemParams {
    /// Time step of the central-difference integration, s.
    pub time_step: f64,
    /// Total simulated time, s (loads follow their load shape over it).
    pub total_time: f64,
    /// Mass-proportional damping coefficient (damping matrix `C = alpha M`), 1/s.
    pub damping_coeff: Option<f64>,
    /// Default mass density, kg/mm^3 (1e-6 kg/mm^3 = 1000 kg/m^3); an element set's own
    /// density ([`ElementSet::density`]) overrides it.
    pub density: Option<f64>,
    /// Whether deformable-deformable (self) contact is handled (`<DoDeformableCollision>`
    /// nonzero), `None` when absent.
    pub do_deformable_collision: Option<bool>,
    /// Other children by name, with their text (whitespace-normalised).
    pub other: BTreeMap<String, String>,
}

/// An `<ElementSet>`: elements sharing a material.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ElementSet {
    pub material: NiftyMaterial,
    /// Mass density of the set, kg/mm^3, when its `<Material>` has a `<Density>`; otherwise
    /// [`SystemParams::density`] applies.
    pub density: Option<f64>,
    /// 0-based element (tet) indices, in file order.
    pub elements: Vec<usize>,
}

/// The `<Material>` of an element set.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type")]
pub enum NiftyMaterial {
    /// `Type="NH"`: neo-Hookean, `W = mu/2 (I1bar - 3) + K/2 (J - 1)^2`.
    NeoHookean {
        /// Shear modulus, kPa.
        mu: f64,
        /// Bulk modulus, kPa.
        k: f64,
    },
    /// Any other material type, kept as written (units depend on the model).
    Other {
        /// The `Type` attribute, e.g. `"LE"`, `"NHV"`, `"TI"`.
        name: String,
        /// The `<ElasticParams>` values.
        elastic_params: Vec<f64>,
        /// The `<ViscoParams>` values (empty when absent).
        visco_params: Vec<f64>,
    },
}

/// A `<Constraint>`: what it does and the nodes it acts on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Constraint {
    pub kind: ConstraintKind,
    /// 0-based node indices, in file order (empty for face-based constraints).
    pub nodes: Vec<usize>,
    /// The `LoadShape` attribute (`"RAMP"`, `"STEP"`, `"POLY345"`, ...), when present.
    pub load_shape: Option<String>,
}

/// The `Type` of a constraint with its parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type")]
pub enum ConstraintKind {
    /// `Type="Fix"`: zero displacement of `dof` at the nodes.
    Fix { dof: Dof },
    /// `Type="Disp"`: prescribed displacement of `dof`, mm, reached at the end of the analysis.
    Disp {
        dof: Dof,
        /// One value per node (a `UNIFORM` value repeated), mm; `None` without `<Magnitudes>`.
        /// With `dof` [`Dof::All`] the same value applies to each component.
        magnitudes: Option<Vec<f64>>,
    },
    /// `Type="Force"`: nodal force along `dof`.
    Force {
        dof: Dof,
        /// One value per node (a `UNIFORM` value repeated), mN; `None` without `<Magnitudes>`.
        magnitudes: Option<Vec<f64>>,
    },
    /// `Type="Gravity"`: body acceleration on the nodes (NiftySim applies it to the lumped
    /// nodal masses).
    Gravity {
        /// Acceleration magnitude, mm/s^2.
        magnitude: f64,
        /// Unit direction (the file's `<AccelerationDirection>`, normalised).
        direction: [f64; 3],
    },
    /// Any other type (`Pressure`, `Traction`, ...), not interpreted.
    Other {
        /// The `Type` attribute.
        name: String,
    },
}

impl ConstraintKind {
    /// The `Type` attribute this kind was read from.
    pub fn type_name(&self) -> &str {
        match self {
            ConstraintKind::Fix { .. } => "Fix",
            ConstraintKind::Disp { .. } => "Disp",
            ConstraintKind::Force { .. } => "Force",
            ConstraintKind::Gravity { .. } => "Gravity",
            ConstraintKind::Other { name } => name,
        }
    }
}

/// The `DOF` attribute of a constraint: one displacement component or all three.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Dof {
    /// `DOF="0"`.
    X,
    /// `DOF="1"`.
    Y,
    /// `DOF="2"`.
    Z,
    /// `DOF="all"` or no `DOF` attribute.
    All,
}

impl Dof {
    /// The components (0 = x, 1 = y, 2 = z) this DOF covers.
    pub fn components(self) -> &'static [usize] {
        match self {
            Dof::X => &[0],
            Dof::Y => &[1],
            Dof::Z => &[2],
            Dof::All => &[0, 1, 2],
        }
    }
}

/// A `<ContactPlate>`: a rigid, moving parallelogram `a + s (b - a) + t (c - a)`, `s, t <= 1`,
/// in frictionless contact with its slave nodes. Coordinates mm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactPlate {
    /// Corner `<a>`, mm.
    pub a: [f64; 3],
    /// Corner `<b>`, mm.
    pub b: [f64; 3],
    /// Corner `<c>`, mm.
    pub c: [f64; 3],
    /// Displacement of the plate over the analysis (`<Disp>`), mm.
    pub disp: [f64; 3],
    /// 0-based indices of the slave nodes (`<SlvNodes>`; empty when absent).
    pub slaves: Vec<usize>,
}

impl ContactPlate {
    /// Unit normal `(b - a) x (c - a) / |(b - a) x (c - a)|` of the plate's plane. In
    /// NiftySim's convention it points from the plate into the body (toward the side the slave
    /// nodes stay on); see the module docs. The zero vector for collinear corners (the reader
    /// rejects such plates).
    pub fn normal(&self) -> [f64; 3] {
        let n = cross(sub(self.b, self.a), sub(self.c, self.a));
        let len = dot(n, n).sqrt();
        if len > 0.0 && len.is_finite() {
            [n[0] / len, n[1] / len, n[2] / len]
        } else {
            [0.0; 3]
        }
    }

    /// [`ContactPlate::normal`], flipped if needed so that it points toward `p` (e.g. the
    /// centroid of the body); unchanged when `p` is on the plane.
    pub fn normal_toward(&self, p: [f64; 3]) -> [f64; 3] {
        let n = self.normal();
        if dot(n, sub(p, self.a)) < 0.0 {
            [-n[0], -n[1], -n[2]]
        } else {
            n
        }
    }

    /// Signed distance of `p` from the plate's plane, mm, positive on the side
    /// [`ContactPlate::normal`] points to (where slave nodes must stay).
    pub fn signed_distance(&self, p: [f64; 3]) -> f64 {
        dot(self.normal(), sub(p, self.a))
    }
}

impl NiftySimModel {
    /// The `(node, component)` pairs fixed by `Fix` constraints (component 0 = x, 1 = y,
    /// 2 = z), sorted, without duplicates.
    pub fn fixed_dofs(&self) -> Vec<(usize, usize)> {
        let mut out: Vec<(usize, usize)> = self
            .constraints
            .iter()
            .filter_map(|c| match c.kind {
                ConstraintKind::Fix { dof } => Some((c, dof)),
                _ => None,
            })
            .flat_map(|(c, dof)| {
                c.nodes
                    .iter()
                    .flat_map(move |&n| dof.components().iter().map(move |&d| (n, d)))
            })
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Converts to the mesh model (see the module docs): regions `set_<i>` from the element
    /// sets, node sets from the constraints and plates, then orientation repair and validation.
    pub fn to_mesh(&self) -> Result<Mesh, NiftySimError> {
        let n_tets = self.tets.len();
        let mut owner = vec![usize::MAX; n_tets];
        for (s, set) in self.element_sets.iter().enumerate() {
            for &e in &set.elements {
                let slot = owner.get_mut(e).ok_or(NiftySimError::ElementOutOfRange {
                    set: s,
                    element: e,
                    n_elements: n_tets,
                })?;
                if *slot != usize::MAX && *slot != s {
                    return Err(NiftySimError::ElementInTwoSets {
                        element: e,
                        first: *slot,
                        second: s,
                    });
                }
                *slot = s;
            }
        }
        if let Some(e) = owner.iter().position(|&s| s == usize::MAX) {
            return Err(NiftySimError::ElementInNoSet { element: e });
        }
        let mut region_of_set = vec![usize::MAX; self.element_sets.len()];
        let mut regions = Vec::new();
        for (s, set) in self.element_sets.iter().enumerate() {
            if !set.elements.is_empty() {
                region_of_set[s] = regions.len();
                regions.push(format!("set_{s}"));
            }
        }
        let tet_region = owner
            .iter()
            .map(|&s| region_of_set.get(s).copied().unwrap_or(0))
            .collect();

        let mut node_sets = BTreeMap::new();
        let mut insert = |name: String, nodes: &[usize]| {
            let set: BTreeSet<usize> = nodes.iter().copied().collect();
            if !set.is_empty() {
                node_sets.insert(name, set.into_iter().collect::<Vec<usize>>());
            }
        };
        for (i, c) in self.constraints.iter().enumerate() {
            let name = format!("constraint_{i}_{}", c.kind.type_name().to_lowercase());
            insert(name, &c.nodes);
        }
        for (j, p) in self.plates.iter().enumerate() {
            insert(format!("plate_{j}_slaves"), &p.slaves);
        }
        let fixed = self.fixed_dofs();
        for (d, name) in ["fixed_x", "fixed_y", "fixed_z"].iter().enumerate() {
            let nodes: Vec<usize> = fixed
                .iter()
                .filter(|&&(_, c)| c == d)
                .map(|&(n, _)| n)
                .collect();
            insert((*name).to_owned(), &nodes);
        }

        let mut mesh = Mesh {
            nodes: self.nodes.clone(),
            tets: self.tets.clone(),
            regions,
            tet_region,
            node_sets,
            ..Default::default()
        };
        let reoriented = mesh.fix_orientation();
        if reoriented > 0 {
            tracing::info!("NiftySim model: {reoriented} tets reoriented to positive volume");
        }
        let warnings = mesh.validate()?;
        for w in &warnings {
            tracing::warn!("mesh: {w}");
        }
        Ok(mesh)
    }
}

// ---------------------------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------------------------

/// Error reading a NiftySim model or converting it to a mesh. `element` is the path of the
/// offending XML element from the root (e.g. `Model/ElementSet[2]/Material`).
#[derive(Debug, thiserror::Error)]
pub enum NiftySimError {
    #[error("cannot read NiftySim model '{}': {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// An error in the file `path` (from [`read_niftysim_file`]).
    #[error("'{}': {source}", path.display())]
    InFile {
        path: PathBuf,
        #[source]
        source: Box<NiftySimError>,
    },
    /// Not well-formed XML.
    #[error("malformed XML: {0}")]
    Xml(#[source] VtkErrorKind),
    #[error("{at}: expected the root element <Model>, found {found}")]
    NotAModel { at: Location, found: String },
    #[error("{at}: {element}: missing child element <{child}>")]
    MissingElement {
        at: Location,
        element: String,
        child: &'static str,
    },
    #[error("{at}: {element}: missing attribute {attribute}")]
    MissingAttribute {
        at: Location,
        element: String,
        attribute: &'static str,
    },
    #[error("{at}: {element}: attribute {attribute}=\"{value}\": expected {expected}")]
    BadAttribute {
        at: Location,
        element: String,
        attribute: &'static str,
        value: String,
        expected: String,
    },
    /// A token of an element's text that is not the number expected (`index` is its 0-based
    /// position in the text).
    #[error("{at}: {element}: value {index}: expected {expected}, found '{found}'")]
    BadNumber {
        at: Location,
        element: String,
        index: usize,
        expected: &'static str,
        found: String,
    },
    /// A list whose length disagrees with its count attribute (or with the fixed length of
    /// a vector or scalar).
    #[error("{at}: {element}: {what}: expected {expected}, found {found}")]
    Count {
        at: Location,
        element: String,
        what: String,
        expected: usize,
        found: usize,
    },
    /// A node or element index past the end (`index` is the position of the value in the
    /// element's text).
    #[error(
        "{at}: {element}: value {index}: {kind} index {value} is out of range \
         (the model has {limit} {kind}s)"
    )]
    IndexOutOfRange {
        at: Location,
        element: String,
        index: usize,
        kind: &'static str,
        value: usize,
        limit: usize,
    },
    #[error(
        "{at}: Model/Elements: element type '{element_type}' is not supported \
         (only the linear tetrahedra T4 and T4ANP)"
    )]
    UnsupportedElementType { at: Location, element_type: String },
    /// A valid NiftySim feature this reader does not handle.
    #[error("{at}: {element}: {what} is not supported")]
    Unsupported {
        at: Location,
        element: String,
        what: String,
    },
    /// A value that parsed but makes no sense (a zero direction, a wrong parameter count).
    #[error("{at}: {element}: expected {expected}, found {found}")]
    BadValue {
        at: Location,
        element: String,
        expected: String,
        found: String,
    },
    #[error("{at}: {element}: the corners a, b, c are collinear and do not span a plate")]
    DegeneratePlate { at: Location, element: String },
    #[error("element set {set} lists element {element}, but the model has {n_elements} elements")]
    ElementOutOfRange {
        set: usize,
        element: usize,
        n_elements: usize,
    },
    #[error("element {element} is in element sets {first} and {second}")]
    ElementInTwoSets {
        element: usize,
        first: usize,
        second: usize,
    },
    #[error("element {element} is in no element set (so it has no material)")]
    ElementInNoSet { element: usize },
    /// The model was read but its mesh failed [`Mesh::validate`].
    #[error("invalid mesh: {0}")]
    Invalid(#[from] MeshError),
}

// ---------------------------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------------------------

/// Reads a NiftySim model file; errors in the content carry the path
/// ([`NiftySimError::InFile`]).
pub fn read_niftysim_file(path: &Path) -> Result<NiftySimModel, NiftySimError> {
    let bytes = std::fs::read(path).map_err(|source| NiftySimError::Io {
        path: path.to_owned(),
        source,
    })?;
    read_niftysim(&bytes).map_err(|e| NiftySimError::InFile {
        path: path.to_owned(),
        source: Box::new(e),
    })
}

/// Reads a NiftySim model from the bytes of its XML file.
pub fn read_niftysim(bytes: &[u8]) -> Result<NiftySimModel, NiftySimError> {
    let no_root = || NiftySimError::NotAModel {
        at: Location::of(bytes, bytes.len()),
        found: "no element".into(),
    };
    if bytes.iter().all(|c| c.is_ascii_whitespace()) {
        return Err(no_root());
    }
    let doc = xml::parse(bytes).map_err(NiftySimError::Xml)?;
    let ctx = Ctx { b: bytes, doc };
    let root = *ctx.doc.roots.first().ok_or_else(no_root)?;
    if ctx.name(root) != "Model" {
        return Err(NiftySimError::NotAModel {
            at: ctx.at(root),
            found: format!("<{}>", ctx.name(root)),
        });
    }
    for (name, what) in [
        ("VTKMesh", "a mesh read from a VTK file (<VTKMesh>)"),
        ("MSHMesh", "a mesh read from a .msh file (<MSHMesh>)"),
        ("SubModel", "a model assembled from sub-models (<SubModel>)"),
    ] {
        if let Some(e) = ctx.doc.child(root, name) {
            return Err(NiftySimError::Unsupported {
                at: ctx.at(e),
                element: "Model".into(),
                what: what.into(),
            });
        }
    }

    let system = ctx.system_params(root)?;
    let nodes = ctx.nodes(root)?;
    let (element_type, tets) = ctx.elements(root, nodes.len())?;
    let set_ids: Vec<usize> = ctx.doc.children(root, "ElementSet").collect();
    let element_sets = set_ids
        .iter()
        .enumerate()
        .map(|(i, &e)| ctx.element_set(e, i, tets.len()))
        .collect::<Result<Vec<_>, _>>()?;
    let constraint_ids: Vec<usize> = ctx.doc.children(root, "Constraint").collect();
    let constraints = constraint_ids
        .iter()
        .enumerate()
        .map(|(i, &e)| ctx.constraint(e, i, nodes.len()))
        .collect::<Result<Vec<_>, _>>()?;
    let plate_ids: Vec<usize> = ctx.doc.children(root, "ContactPlate").collect();
    let plates = plate_ids
        .iter()
        .enumerate()
        .map(|(j, &e)| ctx.plate(e, j, nodes.len()))
        .collect::<Result<Vec<_>, _>>()?;

    const READ: [&str; 6] = [
        "SystemParams",
        "Nodes",
        "Elements",
        "ElementSet",
        "Constraint",
        "ContactPlate",
    ];
    let mut ignored: Vec<String> = Vec::new();
    for &c in ctx.children(root) {
        let name = ctx.name(c);
        if !READ.contains(&name) && !ignored.iter().any(|n| n == name) {
            ignored.push(name.to_owned());
        }
    }

    Ok(NiftySimModel {
        system,
        element_type,
        nodes,
        tets,
        element_sets,
        constraints,
        plates,
        ignored,
    })
}

/// A count attribute: a number or `"all"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Count {
    All,
    N(usize),
}

/// Whitespace-separated tokens of the direct text of an element, with their byte offsets.
struct Tokens<'a> {
    b: &'a [u8],
    ranges: &'a [(usize, usize)],
    range: usize,
    pos: usize,
}

impl<'a> Iterator for Tokens<'a> {
    type Item = (usize, &'a [u8]);

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let &(start, end) = self.ranges.get(self.range)?;
            let end = end.min(self.b.len());
            let mut p = self.pos.max(start);
            while p < end && self.b[p].is_ascii_whitespace() {
                p += 1;
            }
            if p >= end {
                self.range += 1;
                self.pos = 0;
                continue;
            }
            let s = p;
            while p < end && !self.b[p].is_ascii_whitespace() {
                p += 1;
            }
            self.pos = p;
            return Some((s, &self.b[s..p]));
        }
    }
}

/// A short printable rendering of a token, for messages.
fn show(tok: &[u8]) -> String {
    let s = String::from_utf8_lossy(tok);
    let mut out: String = s.chars().take(40).collect();
    if s.chars().count() > 40 {
        out.push_str("...");
    }
    out
}

/// The parsed document and the input it points into.
struct Ctx<'a> {
    b: &'a [u8],
    doc: Doc,
}

impl Ctx<'_> {
    fn name(&self, e: usize) -> &str {
        self.doc.elems.get(e).map(|x| x.name.as_str()).unwrap_or("")
    }

    fn at(&self, e: usize) -> Location {
        Location::of(self.b, self.doc.elems.get(e).map(|x| x.pos).unwrap_or(0))
    }

    fn children(&self, e: usize) -> &[usize] {
        self.doc
            .elems
            .get(e)
            .map(|x| x.children.as_slice())
            .unwrap_or(&[])
    }

    fn attr(&self, e: usize, name: &str) -> Option<&str> {
        self.doc.elems.get(e).and_then(|x| x.attr(name))
    }

    fn tokens(&self, e: usize) -> Tokens<'_> {
        Tokens {
            b: self.b,
            ranges: self
                .doc
                .elems
                .get(e)
                .map(|x| x.text.as_slice())
                .unwrap_or(&[]),
            range: 0,
            pos: 0,
        }
    }

    fn need_child(
        &self,
        e: usize,
        path: &str,
        child: &'static str,
    ) -> Result<usize, NiftySimError> {
        self.doc
            .child(e, child)
            .ok_or_else(|| NiftySimError::MissingElement {
                at: self.at(e),
                element: path.to_owned(),
                child,
            })
    }

    fn need_attr(
        &self,
        e: usize,
        path: &str,
        attribute: &'static str,
    ) -> Result<&str, NiftySimError> {
        self.attr(e, attribute)
            .ok_or_else(|| NiftySimError::MissingAttribute {
                at: self.at(e),
                element: path.to_owned(),
                attribute,
            })
    }

    fn bad_attr(
        &self,
        e: usize,
        path: &str,
        attribute: &'static str,
        value: &str,
        expected: &str,
    ) -> NiftySimError {
        NiftySimError::BadAttribute {
            at: self.at(e),
            element: path.to_owned(),
            attribute,
            value: value.to_owned(),
            expected: expected.to_owned(),
        }
    }

    /// A count attribute (`"all"` or a non-negative integer), `None` when absent.
    fn count_attr(
        &self,
        e: usize,
        path: &str,
        attribute: &'static str,
    ) -> Result<Option<Count>, NiftySimError> {
        match self.attr(e, attribute) {
            None => Ok(None),
            Some(v) if v.trim() == "all" => Ok(Some(Count::All)),
            Some(v) => v
                .trim()
                .parse::<usize>()
                .map(|n| Some(Count::N(n)))
                .map_err(|_| {
                    self.bad_attr(e, path, attribute, v, "a non-negative integer or \"all\"")
                }),
        }
    }

    /// A required numeric count attribute.
    fn number_attr(
        &self,
        e: usize,
        path: &str,
        attribute: &'static str,
    ) -> Result<usize, NiftySimError> {
        let v = self.need_attr(e, path, attribute)?;
        v.trim()
            .parse::<usize>()
            .map_err(|_| self.bad_attr(e, path, attribute, v, "a non-negative integer"))
    }

    /// All numbers of the element's text (finite).
    fn floats(&self, e: usize, path: &str) -> Result<Vec<f64>, NiftySimError> {
        self.tokens(e)
            .enumerate()
            .map(|(i, (pos, tok))| {
                std::str::from_utf8(tok)
                    .ok()
                    .and_then(|s| s.parse::<f64>().ok())
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| NiftySimError::BadNumber {
                        at: Location::of(self.b, pos),
                        element: path.to_owned(),
                        index: i,
                        expected: "a finite number",
                        found: show(tok),
                    })
            })
            .collect()
    }

    /// All indices of the element's text (non-negative integers).
    fn indices(&self, e: usize, path: &str) -> Result<Vec<usize>, NiftySimError> {
        self.tokens(e)
            .enumerate()
            .map(|(i, (pos, tok))| {
                std::str::from_utf8(tok)
                    .ok()
                    .and_then(|s| s.parse::<usize>().ok())
                    .ok_or_else(|| NiftySimError::BadNumber {
                        at: Location::of(self.b, pos),
                        element: path.to_owned(),
                        index: i,
                        expected: "a non-negative integer index",
                        found: show(tok),
                    })
            })
            .collect()
    }

    /// Exactly `N` numbers.
    fn fixed<const N: usize>(
        &self,
        e: usize,
        path: &str,
        what: &str,
    ) -> Result<[f64; N], NiftySimError> {
        let v = self.floats(e, path)?;
        <[f64; N]>::try_from(v.as_slice()).map_err(|_| NiftySimError::Count {
            at: self.at(e),
            element: path.to_owned(),
            what: what.to_owned(),
            expected: N,
            found: v.len(),
        })
    }

    /// Exactly one number in the required child `child` of `e`.
    fn scalar_child(
        &self,
        e: usize,
        path: &str,
        child: &'static str,
    ) -> Result<f64, NiftySimError> {
        let c = self.need_child(e, path, child)?;
        let [v] = self.fixed::<1>(c, &format!("{path}/{child}"), "numbers")?;
        Ok(v)
    }

    /// Exactly one number in the child `child` of `e`, when present.
    fn opt_scalar_child(
        &self,
        e: usize,
        path: &str,
        child: &'static str,
    ) -> Result<Option<f64>, NiftySimError> {
        match self.doc.child(e, child) {
            None => Ok(None),
            Some(_) => self.scalar_child(e, path, child).map(Some),
        }
    }

    /// A 3-vector in the required child `child` of `e`.
    fn vec3_child(
        &self,
        e: usize,
        path: &str,
        child: &'static str,
    ) -> Result<[f64; 3], NiftySimError> {
        let c = self.need_child(e, path, child)?;
        self.fixed::<3>(c, &format!("{path}/{child}"), "vector components")
    }

    /// Checks `ids` (read from the text of `e`, in order) against `limit`.
    fn check_range(
        &self,
        e: usize,
        path: &str,
        ids: &[usize],
        limit: usize,
        kind: &'static str,
    ) -> Result<(), NiftySimError> {
        match ids.iter().position(|&v| v >= limit) {
            None => Ok(()),
            Some(i) => {
                let pos = self.tokens(e).nth(i).map(|(p, _)| p).unwrap_or(0);
                Err(NiftySimError::IndexOutOfRange {
                    at: Location::of(self.b, pos),
                    element: path.to_owned(),
                    index: i,
                    kind,
                    value: ids[i],
                    limit,
                })
            }
        }
    }

    /// The ids of a list with count attribute `attribute` = `count` on `owner`, whose values are
    /// the text of `list` (`None`: no list element, which must then be a `<Nodes>` child of
    /// `owner`): all ids, explicit ids, or `count` consecutive ids from a single given one.
    #[allow(clippy::too_many_arguments)]
    fn id_list(
        &self,
        owner: usize,
        owner_path: &str,
        list: Option<(usize, &str)>,
        attribute: &'static str,
        count: Count,
        limit: usize,
        kind: &'static str,
    ) -> Result<Vec<usize>, NiftySimError> {
        let n = match count {
            // NiftySim ignores a listing when the count is "all".
            Count::All => return Ok((0..limit).collect()),
            Count::N(n) => n,
        };
        let (e, path) = match list {
            Some((e, path)) => (e, path),
            None if n == 0 => return Ok(Vec::new()),
            None => {
                return Err(NiftySimError::MissingElement {
                    at: self.at(owner),
                    element: owner_path.to_owned(),
                    child: "Nodes",
                })
            }
        };
        let ids = self.indices(e, path)?;
        if ids.len() == n {
            self.check_range(e, path, &ids, limit, kind)?;
            return Ok(ids);
        }
        if ids.len() == 1 && n > 1 {
            let start = ids[0];
            return match start.checked_add(n).filter(|&end| end <= limit) {
                Some(end) => Ok((start..end).collect()),
                None => {
                    let pos = self.tokens(e).next().map(|(p, _)| p).unwrap_or(0);
                    Err(NiftySimError::IndexOutOfRange {
                        at: Location::of(self.b, pos),
                        element: path.to_owned(),
                        index: 0,
                        kind,
                        value: start.saturating_add(n - 1),
                        limit,
                    })
                }
            };
        }
        Err(NiftySimError::Count {
            at: self.at(e),
            element: path.to_owned(),
            what: format!("{kind} indices ({attribute}=\"{n}\")"),
            expected: n,
            found: ids.len(),
        })
    }

    fn system_params(&self, root: usize) -> Result<SystemParams, NiftySimError> {
        let sp = self.need_child(root, "Model", "SystemParams")?;
        let path = "Model/SystemParams";
        let do_deformable_collision = self
            .opt_scalar_child(sp, path, "DoDeformableCollision")?
            .map(|v| v != 0.0);
        const KNOWN: [&str; 5] = [
            "TimeStep",
            "TotalTime",
            "DampingCoeff",
            "Density",
            "DoDeformableCollision",
        ];
        let mut other = BTreeMap::new();
        for &c in self.children(sp) {
            let name = self.name(c);
            if !KNOWN.contains(&name) {
                let text: Vec<String> = self
                    .tokens(c)
                    .map(|(_, t)| String::from_utf8_lossy(t).into_owned())
                    .collect();
                other.insert(name.to_owned(), text.join(" "));
            }
        }
        Ok(SystemParams {
            time_step: self.scalar_child(sp, path, "TimeStep")?,
            total_time: self.scalar_child(sp, path, "TotalTime")?,
            damping_coeff: self.opt_scalar_child(sp, path, "DampingCoeff")?,
            density: self.opt_scalar_child(sp, path, "Density")?,
            do_deformable_collision,
            other,
        })
    }

    fn nodes(&self, root: usize) -> Result<Vec<[f64; 3]>, NiftySimError> {
        let e = self.need_child(root, "Model", "Nodes")?;
        let path = "Model/Nodes";
        match self.attr(e, "DOF") {
            Some(d) if d.trim() != "3" => {
                return Err(self.bad_attr(e, path, "DOF", d, "3 (solid elements)"))
            }
            _ => {}
        }
        let n = self.number_attr(e, path, "NumNodes")?;
        let v = self.floats(e, path)?;
        if v.len() % 3 != 0 || v.len() / 3 != n {
            return Err(NiftySimError::Count {
                at: self.at(e),
                element: path.into(),
                what: format!("coordinates (3 per node, NumNodes=\"{n}\")"),
                expected: n.saturating_mul(3),
                found: v.len(),
            });
        }
        Ok(v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
    }

    fn elements(
        &self,
        root: usize,
        n_nodes: usize,
    ) -> Result<(String, Vec<[usize; 4]>), NiftySimError> {
        let e = self.need_child(root, "Model", "Elements")?;
        let path = "Model/Elements";
        let ty = self.need_attr(e, path, "Type")?.trim().to_owned();
        if ty != "T4" && ty != "T4ANP" {
            return Err(NiftySimError::UnsupportedElementType {
                at: self.at(e),
                element_type: ty,
            });
        }
        let n = self.number_attr(e, path, "NumEls")?;
        let ids = self.indices(e, path)?;
        if ids.len() % 4 != 0 || ids.len() / 4 != n {
            return Err(NiftySimError::Count {
                at: self.at(e),
                element: path.into(),
                what: format!("node indices (4 per {ty} element, NumEls=\"{n}\")"),
                expected: n.saturating_mul(4),
                found: ids.len(),
            });
        }
        self.check_range(e, path, &ids, n_nodes, "node")?;
        let tets = ids
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect();
        Ok((ty, tets))
    }

    fn element_set(
        &self,
        e: usize,
        i: usize,
        n_elements: usize,
    ) -> Result<ElementSet, NiftySimError> {
        let path = format!("Model/ElementSet[{i}]");
        let size =
            self.count_attr(e, &path, "Size")?
                .ok_or_else(|| NiftySimError::MissingAttribute {
                    at: self.at(e),
                    element: path.clone(),
                    attribute: "Size",
                })?;
        if let Count::N(n) = size {
            if n > n_elements {
                return Err(self.bad_attr(
                    e,
                    &path,
                    "Size",
                    &n.to_string(),
                    &format!("at most the number of elements, {n_elements}"),
                ));
            }
        }
        let m = self.need_child(e, &path, "Material")?;
        let mpath = format!("{path}/Material");
        let material = self.material(m, &mpath)?;
        let density = self.opt_scalar_child(m, &mpath, "Density")?;
        let elements = self.id_list(
            e,
            &path,
            Some((e, path.as_str())),
            "Size",
            size,
            n_elements,
            "element",
        )?;
        Ok(ElementSet {
            material,
            density,
            elements,
        })
    }

    fn material(&self, m: usize, path: &str) -> Result<NiftyMaterial, NiftySimError> {
        let ty = self.need_attr(m, path, "Type")?.trim().to_owned();
        let ep = self.need_child(m, path, "ElasticParams")?;
        let ep_path = format!("{path}/ElasticParams");
        let params = self.floats(ep, &ep_path)?;
        if let Some(np) = self.attr(ep, "NumParams") {
            let n = np.trim().parse::<usize>().map_err(|_| {
                self.bad_attr(ep, &ep_path, "NumParams", np, "a non-negative integer")
            })?;
            if n != params.len() {
                return Err(NiftySimError::Count {
                    at: self.at(ep),
                    element: ep_path,
                    what: format!("elastic parameters (NumParams=\"{n}\")"),
                    expected: n,
                    found: params.len(),
                });
            }
        }
        if ty == "NH" {
            return match params.as_slice() {
                &[mu, k] => Ok(NiftyMaterial::NeoHookean { mu, k }),
                _ => Err(NiftySimError::BadValue {
                    at: self.at(ep),
                    element: ep_path,
                    expected: "2 elastic parameters (mu, K) for Type=\"NH\"".into(),
                    found: format!("{} parameters", params.len()),
                }),
            };
        }
        let visco_params = match self.doc.child(m, "ViscoParams") {
            Some(v) => self.floats(v, &format!("{path}/ViscoParams"))?,
            None => Vec::new(),
        };
        Ok(NiftyMaterial::Other {
            name: ty,
            elastic_params: params,
            visco_params,
        })
    }

    /// The nodes of a constraint with a `NumNodes` attribute and a `<Nodes>` child.
    fn constraint_nodes(
        &self,
        c: usize,
        path: &str,
        n_nodes: usize,
    ) -> Result<Vec<usize>, NiftySimError> {
        let count = self.count_attr(c, path, "NumNodes")?.ok_or_else(|| {
            NiftySimError::MissingAttribute {
                at: self.at(c),
                element: path.to_owned(),
                attribute: "NumNodes",
            }
        })?;
        let npath = format!("{path}/Nodes");
        let list = self.doc.child(c, "Nodes").map(|e| (e, npath.as_str()));
        self.id_list(c, path, list, "NumNodes", count, n_nodes, "node")
    }

    fn dof(&self, c: usize, path: &str) -> Result<Dof, NiftySimError> {
        match self.attr(c, "DOF").map(str::trim) {
            None | Some("all") => Ok(Dof::All),
            Some("0") => Ok(Dof::X),
            Some("1") => Ok(Dof::Y),
            Some("2") => Ok(Dof::Z),
            Some(v) => Err(self.bad_attr(c, path, "DOF", v, "0, 1, 2 or \"all\"")),
        }
    }

    /// `<Magnitudes>` of a Disp or Force constraint on `n` nodes, when present.
    fn magnitudes(
        &self,
        c: usize,
        path: &str,
        n: usize,
    ) -> Result<Option<Vec<f64>>, NiftySimError> {
        let Some(m) = self.doc.child(c, "Magnitudes") else {
            return Ok(None);
        };
        let mpath = format!("{path}/Magnitudes");
        let ty = self.need_attr(m, &mpath, "Type")?.trim().to_owned();
        let (what, expected) = match ty.as_str() {
            "UNIFORM" => ("values (Type=\"UNIFORM\")", 1),
            "DIFFORM" => ("values (Type=\"DIFFORM\", one per node)", n),
            other => {
                return Err(NiftySimError::Unsupported {
                    at: self.at(m),
                    element: mpath,
                    what: format!("Type=\"{other}\" (only UNIFORM and DIFFORM)"),
                })
            }
        };
        let values = self.floats(m, &mpath)?;
        if values.len() != expected {
            return Err(NiftySimError::Count {
                at: self.at(m),
                element: mpath,
                what: what.to_owned(),
                expected,
                found: values.len(),
            });
        }
        Ok(Some(if ty == "UNIFORM" {
            vec![values[0]; n]
        } else {
            values
        }))
    }

    fn constraint(&self, c: usize, i: usize, n_nodes: usize) -> Result<Constraint, NiftySimError> {
        let path = format!("Model/Constraint[{i}]");
        let ty = self.need_attr(c, &path, "Type")?.trim().to_owned();
        let load_shape = self.attr(c, "LoadShape").map(|s| s.trim().to_owned());
        let node_based = matches!(ty.as_str(), "Fix" | "Disp" | "Force" | "Gravity");
        let nodes = if node_based {
            if self.attr(c, "SpecType").map(str::trim) == Some("NORMAL") {
                return Err(NiftySimError::Unsupported {
                    at: self.at(c),
                    element: path,
                    what: "SpecType=\"NORMAL\" (nodes selected by a surface normal)".into(),
                });
            }
            self.constraint_nodes(c, &path, n_nodes)?
        } else if self.attr(c, "NumNodes").is_some() {
            self.constraint_nodes(c, &path, n_nodes)?
        } else {
            Vec::new()
        };
        let kind = match ty.as_str() {
            "Fix" => ConstraintKind::Fix {
                dof: self.dof(c, &path)?,
            },
            "Disp" => ConstraintKind::Disp {
                dof: self.dof(c, &path)?,
                magnitudes: self.magnitudes(c, &path, nodes.len())?,
            },
            "Force" => ConstraintKind::Force {
                dof: self.dof(c, &path)?,
                magnitudes: self.magnitudes(c, &path, nodes.len())?,
            },
            "Gravity" => {
                let magnitude = self.scalar_child(c, &path, "AccelerationMagnitude")?;
                let d = self.vec3_child(c, &path, "AccelerationDirection")?;
                let len = dot(d, d).sqrt();
                let nonzero = len > 0.0 && len.is_finite();
                if !nonzero {
                    let e = self.need_child(c, &path, "AccelerationDirection")?;
                    return Err(NiftySimError::BadValue {
                        at: self.at(e),
                        element: format!("{path}/AccelerationDirection"),
                        expected: "a nonzero direction".into(),
                        found: format!("{d:?}"),
                    });
                }
                ConstraintKind::Gravity {
                    magnitude,
                    direction: [d[0] / len, d[1] / len, d[2] / len],
                }
            }
            _ => ConstraintKind::Other { name: ty },
        };
        Ok(Constraint {
            kind,
            nodes,
            load_shape,
        })
    }

    fn plate(&self, p: usize, j: usize, n_nodes: usize) -> Result<ContactPlate, NiftySimError> {
        let path = format!("Model/ContactPlate[{j}]");
        let a = self.vec3_child(p, &path, "a")?;
        let b = self.vec3_child(p, &path, "b")?;
        let c = self.vec3_child(p, &path, "c")?;
        let disp = self.vec3_child(p, &path, "Disp")?;
        let ab = sub(b, a);
        let ac = sub(c, a);
        let n = cross(ab, ac);
        let scale = dot(ab, ab).sqrt() * dot(ac, ac).sqrt();
        let spans = dot(n, n).sqrt() > 1e-12 * scale;
        if !spans {
            return Err(NiftySimError::DegeneratePlate {
                at: self.at(p),
                element: path,
            });
        }
        let slaves = match self.doc.child(p, "SlvNodes") {
            None => Vec::new(),
            Some(s) => {
                let spath = format!("{path}/SlvNodes");
                let ids = self.indices(s, &spath)?;
                if let Some(v) = self.attr(s, "NumNodes") {
                    let n = v.trim().parse::<usize>().map_err(|_| {
                        self.bad_attr(s, &spath, "NumNodes", v, "a non-negative integer")
                    })?;
                    if n != ids.len() {
                        return Err(NiftySimError::Count {
                            at: self.at(s),
                            element: spath,
                            what: format!("node indices (NumNodes=\"{n}\")"),
                            expected: n,
                            found: ids.len(),
                        });
                    }
                }
                self.check_range(s, &spath, &ids, n_nodes, "node")?;
                ids
            }
        };
        Ok(ContactPlate {
            a,
            b,
            c,
            disp,
            slaves,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SYSTEM: &str = "<SystemParams><TimeStep>1e-5</TimeStep><TotalTime>1</TotalTime>\
        <DampingCoeff>0.065</DampingCoeff><Density>1e-6</Density>\
        <DoDeformableCollision>0</DoDeformableCollision><HGKappa> 0.075 </HGKappa></SystemParams>";

    /// Five nodes, two positively oriented tets sharing the face (1, 2, 3).
    const MESH: &str =
        "<Nodes DOF=\"3\" NumNodes=\"5\">\n 0 0 0\n 1 0 0\n 0 1 0\n 0 0 1\n 1 1 1\n</Nodes>\n\
        <Elements Type=\"T4\" NumEls=\"2\">\n0 1 2 3\n4 1 3 2\n</Elements>\n";

    const SETS: &str = "<ElementSet Size=\"1\">0<Material Type=\"NH\">\
        <ElasticParams NumParams=\"2\">1.5 750</ElasticParams></Material></ElementSet>\
        <ElementSet Size=\"1\"><Material Type=\"LE\"><ElasticParams NumParams=\"2\">3 0.49\
        </ElasticParams><Density>2e-6</Density></Material>\n1\n</ElementSet>\n";

    fn model(body: &str) -> String {
        format!("<?xml version=\"1.0\"?>\n<Model>\n<!-- test -->\n{SYSTEM}\n{body}</Model>\n")
    }

    fn full() -> String {
        model(&format!(
            "{MESH}{SETS}\
             <Constraint DOF=\"2\" Type=\"Fix\" NumNodes=\"2\"><Nodes>0 3</Nodes></Constraint>\n\
             <Constraint Type=\"Fix\" NumNodes=\"1\"><Nodes>1</Nodes></Constraint>\n\
             <Constraint DOF=\"0\" LoadShape=\"RAMP\" NumNodes=\"3\" Type=\"Disp\"><Nodes>0\n2\n3\
             </Nodes><Magnitudes Type=\"UNIFORM\">0.3</Magnitudes></Constraint>\n\
             <Constraint DOF=\"1\" LoadShape=\"STEP\" NumNodes=\"2\" Type=\"Force\"><Nodes>4 2\
             </Nodes><Magnitudes Type=\"DIFFORM\">1 -2</Magnitudes></Constraint>\n\
             <Constraint LoadShape=\"RAMP\" NumNodes=\"all\" Type=\"Gravity\"><Nodes>0</Nodes>\
             <AccelerationMagnitude>4905.0</AccelerationMagnitude>\
             <AccelerationDirection>0 2 0</AccelerationDirection></Constraint>\n\
             <Constraint Type=\"Pressure\" NumFaces=\"1\" FaceType=\"Tri\" LoadShape=\"RAMP\">\
             <Faces>0 1 2</Faces><Magnitude>1</Magnitude></Constraint>\n\
             <ContactPlate><a>-10 2 -10</a><b>10 2 -10</b><c>-10 2 10</c><Disp>0 -0.5 0</Disp>\
             <SlvNodes NumNodes=\"5\">0 1 2 3 4</SlvNodes></ContactPlate>\n\
             <ContactPlate><a>-10 -1 -10</a><b>-10 -1 10</b><c>10 -1 -10</c><Disp>0 0.5 0</Disp>\
             <SlvNodes>4 2</SlvNodes></ContactPlate>\n\
             <Output Freq=\"100\"><Variable>U</Variable></Output>\n"
        ))
    }

    fn read(text: &str) -> Result<NiftySimModel, NiftySimError> {
        read_niftysim(text.as_bytes())
    }

    fn err(text: &str) -> NiftySimError {
        match read(text) {
            Ok(m) => panic!("expected an error, read {m:?}"),
            Err(e) => e,
        }
    }

    #[test]
    fn reads_every_part() {
        let m = read(&full()).expect("valid model");
        let s = &m.system;
        assert_eq!((s.time_step, s.total_time), (1e-5, 1.0));
        assert_eq!(s.damping_coeff, Some(0.065));
        assert_eq!(s.density, Some(1e-6));
        assert_eq!(s.do_deformable_collision, Some(false));
        assert_eq!(s.other.get("HGKappa").map(String::as_str), Some("0.075"));
        assert_eq!(m.element_type, "T4");
        assert_eq!(m.nodes.len(), 5);
        assert_eq!(m.nodes[4], [1.0, 1.0, 1.0]);
        assert_eq!(m.tets, vec![[0, 1, 2, 3], [4, 1, 3, 2]]);

        assert_eq!(m.element_sets.len(), 2);
        assert_eq!(
            m.element_sets[0].material,
            NiftyMaterial::NeoHookean { mu: 1.5, k: 750.0 }
        );
        assert_eq!(m.element_sets[0].elements, vec![0]);
        assert_eq!(m.element_sets[0].density, None);
        assert_eq!(
            m.element_sets[1].material,
            NiftyMaterial::Other {
                name: "LE".into(),
                elastic_params: vec![3.0, 0.49],
                visco_params: vec![],
            }
        );
        assert_eq!(m.element_sets[1].elements, vec![1]);
        assert_eq!(m.element_sets[1].density, Some(2e-6));

        let c = &m.constraints;
        assert_eq!(c.len(), 6);
        assert_eq!(c[0].kind, ConstraintKind::Fix { dof: Dof::Z });
        assert_eq!(c[0].nodes, vec![0, 3]);
        assert_eq!(c[0].load_shape, None);
        assert_eq!(c[1].kind, ConstraintKind::Fix { dof: Dof::All });
        assert_eq!(
            c[2].kind,
            ConstraintKind::Disp {
                dof: Dof::X,
                magnitudes: Some(vec![0.3; 3])
            }
        );
        assert_eq!(c[2].nodes, vec![0, 2, 3]);
        assert_eq!(c[2].load_shape.as_deref(), Some("RAMP"));
        assert_eq!(
            c[3].kind,
            ConstraintKind::Force {
                dof: Dof::Y,
                magnitudes: Some(vec![1.0, -2.0])
            }
        );
        assert_eq!(
            c[4].kind,
            ConstraintKind::Gravity {
                magnitude: 4905.0,
                direction: [0.0, 1.0, 0.0]
            }
        );
        assert_eq!(c[4].nodes, vec![0, 1, 2, 3, 4], "NumNodes=\"all\"");
        assert_eq!(
            c[5].kind,
            ConstraintKind::Other {
                name: "Pressure".into()
            }
        );
        assert!(c[5].nodes.is_empty());

        assert_eq!(m.plates.len(), 2);
        assert_eq!(m.plates[0].disp, [0.0, -0.5, 0.0]);
        assert_eq!(m.plates[0].slaves, vec![0, 1, 2, 3, 4]);
        assert_eq!(m.plates[1].slaves, vec![4, 2]);
        assert_eq!(m.ignored, vec!["Output"]);

        // Node 1 fixed in all three DOFs, nodes 0 and 3 in z.
        assert_eq!(m.fixed_dofs(), vec![(0, 2), (1, 0), (1, 1), (1, 2), (3, 2)]);

        // Serializes (e.g. for a job record).
        let json = serde_json::to_value(&m).expect("serializable");
        assert_eq!(json["element_sets"][0]["material"]["type"], "NeoHookean");
        assert_eq!(json["constraints"][0]["kind"]["dof"], "z");
    }

    #[test]
    fn plate_normals_point_into_the_body() {
        let m = read(&full()).expect("valid model");
        // Upper plate at y = 2: (b - a) x (c - a) = (20, 0, 0) x (0, 0, 20) points -y.
        assert_eq!(m.plates[0].normal(), [0.0, -1.0, 0.0]);
        // Lower plate at y = -1, corners wound the other way: +y.
        assert_eq!(m.plates[1].normal(), [0.0, 1.0, 0.0]);
        for p in &m.plates {
            for &x in &m.nodes {
                assert!(p.signed_distance(x) > 0.0);
            }
            // Each plate moves along its normal, toward the body.
            assert!(dot(p.normal(), p.disp) > 0.0);
        }
        assert_eq!(m.plates[0].signed_distance([0.0, 0.0, 0.0]), 2.0);
        // normal_toward flips when the point is behind the plate.
        assert_eq!(m.plates[0].normal_toward([0.0, 5.0, 0.0]), [0.0, 1.0, 0.0]);
        assert_eq!(
            m.plates[0].normal_toward([0.0, -5.0, 0.0]),
            [0.0, -1.0, 0.0]
        );
        let degenerate = ContactPlate {
            a: [0.0; 3],
            b: [1.0, 0.0, 0.0],
            c: [2.0, 0.0, 0.0],
            disp: [0.0; 3],
            slaves: vec![],
        };
        assert_eq!(degenerate.normal(), [0.0; 3]);
    }

    #[test]
    fn converts_to_a_mesh() {
        let m = read(&full()).expect("valid model");
        let mesh = m.to_mesh().expect("valid mesh");
        assert_eq!(mesh.nodes, m.nodes);
        assert_eq!(mesh.tets, m.tets);
        assert_eq!(mesh.regions, vec!["set_0", "set_1"]);
        assert_eq!(mesh.tet_region, vec![0, 1]);
        let names: Vec<&str> = mesh.node_sets.keys().map(String::as_str).collect();
        assert_eq!(
            names,
            vec![
                "constraint_0_fix",
                "constraint_1_fix",
                "constraint_2_disp",
                "constraint_3_force",
                "constraint_4_gravity",
                "fixed_x",
                "fixed_y",
                "fixed_z",
                "plate_0_slaves",
                "plate_1_slaves",
            ]
        );
        assert_eq!(mesh.node_sets["constraint_3_force"], vec![2, 4]);
        assert_eq!(mesh.node_sets["plate_1_slaves"], vec![2, 4]);
        assert_eq!(mesh.node_sets["fixed_x"], vec![1]);
        assert_eq!(mesh.node_sets["fixed_z"], vec![0, 1, 3]);
    }

    #[test]
    fn inverted_tets_are_reoriented() {
        let text = full().replace("4 1 3 2", "4 1 2 3");
        let m = read(&text).expect("valid model");
        assert_eq!(m.tets[1], [4, 1, 2, 3], "the model keeps the file order");
        let mesh = m.to_mesh().expect("valid mesh");
        assert_eq!(mesh.tets[1], [4, 1, 3, 2]);
    }

    #[test]
    fn shorthand_lists() {
        let sets = "<ElementSet Size=\"all\"><Material Type=\"NH\"><ElasticParams>1 2\
            </ElasticParams></Material></ElementSet>";
        let m = read(&model(&format!(
            "{MESH}{sets}<Constraint Type=\"Fix\" DOF=\"all\" NumNodes=\"3\"><Nodes>2</Nodes>\
             </Constraint>"
        )))
        .expect("valid");
        assert_eq!(m.element_sets[0].elements, vec![0, 1]);
        assert_eq!(m.constraints[0].nodes, vec![2, 3, 4]);
        assert_eq!(m.to_mesh().expect("valid").regions, vec!["set_0"]);

        // Size="2" with one index: the 2 elements from it (NiftySim's shorthand).
        let sets = "<ElementSet Size=\"2\"><Material Type=\"NH\"><ElasticParams>1 2\
            </ElasticParams></Material>0</ElementSet>";
        let m = read(&model(&format!("{MESH}{sets}"))).expect("valid");
        assert_eq!(m.element_sets[0].elements, vec![0, 1]);
        // ... which must stay in range.
        let sets = sets.replace(">0<", ">1<");
        assert!(matches!(
            err(&model(&format!("{MESH}{sets}"))),
            NiftySimError::IndexOutOfRange {
                kind: "element",
                value: 2,
                limit: 2,
                ..
            }
        ));
        // NumNodes="0" needs no list; an element set of size 0 gives no region.
        let sets = format!(
            "{SETS}<ElementSet Size=\"0\"><Material Type=\"NH\"><ElasticParams>1 2\
             </ElasticParams></Material></ElementSet><Constraint Type=\"Fix\" NumNodes=\"0\"/>"
        );
        let m = read(&model(&format!("{MESH}{sets}"))).expect("valid");
        assert!(m.element_sets[2].elements.is_empty());
        assert!(m.constraints[0].nodes.is_empty());
        assert_eq!(m.to_mesh().expect("valid").regions, vec!["set_0", "set_1"]);
    }

    #[test]
    fn t4anp_and_other_materials() {
        let text = model(&format!(
            "{}<ElementSet Size=\"2\">0 1<Material Type=\"NHV\"><ElasticParams NumParams=\"2\">\
             1 2</ElasticParams><ViscoParams NumIsoTerms=\"1\" NumVolTerms=\"0\">0.5 0.1\
             </ViscoParams></Material></ElementSet>",
            MESH.replace("\"T4\"", "\"T4ANP\"")
        ));
        let m = read(&text).expect("valid");
        assert_eq!(m.element_type, "T4ANP");
        assert_eq!(
            m.element_sets[0].material,
            NiftyMaterial::Other {
                name: "NHV".into(),
                elastic_params: vec![1.0, 2.0],
                visco_params: vec![0.5, 0.1],
            }
        );
    }

    #[test]
    fn malformed_numbers_name_element_and_line() {
        let text = full().replace(" 0 1 0\n", " 0 x 0\n");
        match err(&text) {
            NiftySimError::BadNumber {
                at,
                element,
                index,
                found,
                ..
            } => {
                assert_eq!(element, "Model/Nodes");
                assert_eq!(index, 7);
                assert_eq!(found, "x");
                assert_eq!(at.line, 8);
            }
            other => panic!("unexpected {other:?}"),
        }
        let text = full().replace("<TimeStep>1e-5", "<TimeStep>nan");
        assert!(matches!(
            err(&text),
            NiftySimError::BadNumber { ref element, .. } if element == "Model/SystemParams/TimeStep"
        ));
        let text = full().replace("<Nodes>0 3</Nodes>", "<Nodes>0 -3</Nodes>");
        assert!(matches!(
            err(&text),
            NiftySimError::BadNumber { ref element, index: 1, .. }
                if element == "Model/Constraint[0]/Nodes"
        ));
        let text = full().replace("4 1 3 2", "4 1 3 2.0");
        assert!(matches!(err(&text), NiftySimError::BadNumber { .. }));
        let text = full().replace("<Disp>0 -0.5 0</Disp>", "<Disp>0 -0.5</Disp>");
        assert!(matches!(
            err(&text),
            NiftySimError::Count { ref element, expected: 3, found: 2, .. }
                if element == "Model/ContactPlate[0]/Disp"
        ));
    }

    #[test]
    fn counts_must_agree() {
        let e = err(&full().replace("NumNodes=\"5\">\n", "NumNodes=\"6\">\n"));
        assert!(
            matches!(e, NiftySimError::Count { ref element, expected: 18, found: 15, .. }
                if element == "Model/Nodes"),
            "{e}"
        );
        let e = err(&full().replace("NumEls=\"2\"", "NumEls=\"3\""));
        assert!(matches!(
            e,
            NiftySimError::Count {
                expected: 12,
                found: 8,
                ..
            }
        ));
        let e = err(&full().replace("<ElementSet Size=\"1\">0", "<ElementSet Size=\"1\">0 1"));
        assert!(
            matches!(e, NiftySimError::Count { ref element, expected: 1, found: 2, .. }
                if element == "Model/ElementSet[0]"),
            "{e}"
        );
        let e = err(&full().replace("Type=\"Fix\" NumNodes=\"2\"", "Type=\"Fix\" NumNodes=\"3\""));
        assert!(
            matches!(e, NiftySimError::Count { ref element, expected: 3, found: 2, .. }
                if element == "Model/Constraint[0]/Nodes"),
            "{e}"
        );
        let e = err(&full().replace("NumParams=\"2\">1.5", "NumParams=\"3\">1.5"));
        assert!(matches!(
            e,
            NiftySimError::Count {
                expected: 3,
                found: 2,
                ..
            }
        ));
        let e = err(&full().replace("NumParams=\"2\">1.5 750", "NumParams=\"3\">1.5 750 1"));
        assert!(
            matches!(e, NiftySimError::BadValue { ref element, .. }
                if element == "Model/ElementSet[0]/Material/ElasticParams"),
            "{e}"
        );
        let e = err(&full().replace("UNIFORM\">0.3", "UNIFORM\">0.3 0.4"));
        assert!(matches!(
            e,
            NiftySimError::Count {
                expected: 1,
                found: 2,
                ..
            }
        ));
        let e = err(&full().replace("DIFFORM\">1 -2", "DIFFORM\">1 -2 3"));
        assert!(matches!(
            e,
            NiftySimError::Count {
                expected: 2,
                found: 3,
                ..
            }
        ));
        let e = err(&full().replace("<SlvNodes NumNodes=\"5\">", "<SlvNodes NumNodes=\"4\">"));
        assert!(matches!(
            e,
            NiftySimError::Count {
                expected: 4,
                found: 5,
                ..
            }
        ));
        let e = err(&full().replace("<ElementSet Size=\"1\">0", "<ElementSet Size=\"3\">0"));
        assert!(matches!(
            e,
            NiftySimError::BadAttribute {
                attribute: "Size",
                ..
            }
        ));
    }

    #[test]
    fn indices_must_be_in_range() {
        match err(&full().replace("4 1 3 2", "4 1 3 5")) {
            NiftySimError::IndexOutOfRange {
                at,
                element,
                index,
                kind,
                value,
                limit,
            } => {
                assert_eq!(element, "Model/Elements");
                assert_eq!((index, kind, value, limit), (7, "node", 5, 5));
                assert_eq!(at.line, 14);
            }
            other => panic!("unexpected {other:?}"),
        }
        let e = err(&full().replace("\n1\n</ElementSet>", "\n2\n</ElementSet>"));
        assert!(
            matches!(e, NiftySimError::IndexOutOfRange { ref element, kind: "element", value: 2, .. }
                if element == "Model/ElementSet[1]"),
            "{e}"
        );
        let e = err(&full().replace("<Nodes>0 3</Nodes>", "<Nodes>0 7</Nodes>"));
        assert!(matches!(
            e,
            NiftySimError::IndexOutOfRange {
                kind: "node",
                value: 7,
                index: 1,
                ..
            }
        ));
        let e = err(&full().replace("<SlvNodes>4 2</SlvNodes>", "<SlvNodes>4 5</SlvNodes>"));
        assert!(
            matches!(e, NiftySimError::IndexOutOfRange { ref element, .. }
                if element == "Model/ContactPlate[1]/SlvNodes"),
            "{e}"
        );
    }

    #[test]
    fn unsupported_and_missing_parts() {
        let e = err(&full().replace("Type=\"T4\"", "Type=\"H8\""));
        assert!(
            matches!(e, NiftySimError::UnsupportedElementType { ref element_type, .. }
                if element_type == "H8"),
            "{e}"
        );
        let e = err(&model("<VTKMesh Type=\"T4\">mesh.vtk</VTKMesh>"));
        assert!(matches!(e, NiftySimError::Unsupported { .. }), "{e}");
        let e = err(&full().replace(
            "<Constraint DOF=\"2\" Type=\"Fix\"",
            "<Constraint SpecType=\"NORMAL\" DOF=\"2\" Type=\"Fix\"",
        ));
        assert!(matches!(e, NiftySimError::Unsupported { .. }), "{e}");
        let e = err(&full().replace("UNIFORM\">0.3", "FILE\">disp.txt"));
        assert!(matches!(e, NiftySimError::Unsupported { .. }), "{e}");
        let e = err(&full().replace("DOF=\"2\"", "DOF=\"3\""));
        assert!(
            matches!(e, NiftySimError::BadAttribute { attribute: "DOF", ref value, .. }
                if value == "3"),
            "{e}"
        );
        let e = err(&full().replace("<TimeStep>1e-5</TimeStep>", ""));
        assert!(
            matches!(e, NiftySimError::MissingElement { child: "TimeStep", ref element, .. }
                if element == "Model/SystemParams"),
            "{e}"
        );
        let e = err(&full().replace(" NumEls=\"2\"", ""));
        assert!(
            matches!(
                e,
                NiftySimError::MissingAttribute {
                    attribute: "NumEls",
                    ..
                }
            ),
            "{e}"
        );
        let e = err(&full().replace("<Material Type=\"NH\">", "<Material>"));
        assert!(
            matches!(
                e,
                NiftySimError::MissingAttribute {
                    attribute: "Type",
                    ..
                }
            ),
            "{e}"
        );
        let e = err(&full().replace("<Nodes>0 3</Nodes>", ""));
        assert!(
            matches!(e, NiftySimError::MissingElement { child: "Nodes", ref element, .. }
                if element == "Model/Constraint[0]"),
            "{e}"
        );
        let e = err(&full().replace(
            "<AccelerationDirection>0 2 0",
            "<AccelerationDirection>0 0 0",
        ));
        assert!(matches!(e, NiftySimError::BadValue { .. }), "{e}");
        let e = err(&full().replace("<c>-10 2 10</c>", "<c>20 2 -10</c>"));
        assert!(
            matches!(e, NiftySimError::DegeneratePlate { ref element, .. }
                if element == "Model/ContactPlate[0]"),
            "{e}"
        );
        let e = err("<VTKFile/>");
        assert!(matches!(e, NiftySimError::NotAModel { .. }), "{e}");
        let e = err(&full().replace("</Elements>", ""));
        assert!(matches!(e, NiftySimError::Xml(_)), "{e}");
    }

    #[test]
    fn element_sets_must_partition_the_elements() {
        let m = read(&full().replace("\n1\n</ElementSet>", "\n0\n</ElementSet>")).expect("reads");
        assert!(matches!(
            m.to_mesh(),
            Err(NiftySimError::ElementInTwoSets {
                element: 0,
                first: 0,
                second: 1
            })
        ));
        let mut m = read(&full()).expect("reads");
        m.element_sets.truncate(1);
        assert!(matches!(
            m.to_mesh(),
            Err(NiftySimError::ElementInNoSet { element: 1 })
        ));
        m.element_sets[0].elements.push(9);
        assert!(matches!(
            m.to_mesh(),
            Err(NiftySimError::ElementOutOfRange { element: 9, .. })
        ));
        // A degenerate tet fails validation.
        let m = read(&full().replace(" 1 1 1\n", " 0.5 0.5 0\n")).expect("reads");
        assert!(matches!(m.to_mesh(), Err(NiftySimError::Invalid(_))));
    }

    #[test]
    fn truncated_input_never_panics() {
        let text = full();
        let bytes = text.as_bytes();
        for end in (0..bytes.len()).step_by(7) {
            let _ = read_niftysim(&bytes[..end]);
        }
        assert!(matches!(
            read_niftysim(b" \n"),
            Err(NiftySimError::NotAModel { .. })
        ));
        assert!(read_niftysim(&[0xff, 0xfe, b'<']).is_err());
    }

    #[test]
    fn file_errors_carry_the_path() {
        let path = Path::new("/nonexistent/dir/model.xml");
        assert!(matches!(
            read_niftysim_file(path),
            Err(NiftySimError::Io { .. })
        ));
    }

    const SHARED: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/niftysim-breast-compression/"
    );

    #[test]
    fn real_breast_compression_model() {
        let path = Path::new(SHARED).join("volmesh3-model.xml");
        if !path.exists() {
            eprintln!(
                "note: {} absent; skipping the real-model test",
                path.display()
            );
            return;
        }
        let m = read_niftysim_file(&path).expect("real model reads");
        assert_eq!(m.system.time_step, 1e-5);
        assert_eq!(m.system.total_time, 1.0);
        assert_eq!(m.system.damping_coeff, Some(0.065));
        assert_eq!(m.system.density, Some(1e-6));
        assert_eq!(m.system.do_deformable_collision, Some(false));
        assert_eq!(m.element_type, "T4");
        assert_eq!(m.nodes.len(), 17_595);
        assert_eq!(m.tets.len(), 95_865);
        assert!(m.ignored.is_empty());

        // Three NH sets (in some order): (size, mu, K, Young's modulus E), kPa; nu = 0.499
        // exactly, so K/mu = 499.67 (about 500).
        let expected = [
            (73_903, 1.4877, 743.33, 4.46),
            (15_119, 5.0367, 2516.67, 15.1),
            (6_843, 6.6711, 3333.33, 20.0),
        ];
        assert_eq!(m.element_sets.len(), 3);
        for &(size, mu_want, k_want, e_want) in &expected {
            let set = m
                .element_sets
                .iter()
                .find(|s| s.elements.len() == size)
                .expect("set of that size");
            match set.material {
                NiftyMaterial::NeoHookean { mu, k } => {
                    assert!((mu - mu_want).abs() < 1e-4, "{mu}");
                    assert!((k - k_want).abs() < 1e-2, "{k}");
                    let nu = (3.0 * k - 2.0 * mu) / (2.0 * (3.0 * k + mu));
                    assert!((nu - 0.499).abs() < 1e-9, "{nu}");
                    assert!((9.0 * k * mu / (3.0 * k + mu) - e_want).abs() < 1e-9);
                }
                ref other => panic!("unexpected material {other:?}"),
            }
            assert_eq!(set.density, None);
        }

        // 1,171 nodes fixed in z, at the chest wall (z about 0).
        let fixed = m.fixed_dofs();
        assert_eq!(fixed.len(), 1_171);
        assert!(fixed.iter().all(|&(_, d)| d == 2));
        assert!(fixed.iter().all(|&(n, _)| m.nodes[n][2].abs() < 1.5));

        // Ramped gravity, 4905 mm/s^2 along +y, on every node.
        let gravity: Vec<&Constraint> = m
            .constraints
            .iter()
            .filter(|c| matches!(c.kind, ConstraintKind::Gravity { .. }))
            .collect();
        assert_eq!(gravity.len(), 1);
        assert_eq!(
            gravity[0].kind,
            ConstraintKind::Gravity {
                magnitude: 4905.0,
                direction: [0.0, 1.0, 0.0]
            }
        );
        assert_eq!(gravity[0].nodes.len(), 17_595);
        assert_eq!(gravity[0].load_shape.as_deref(), Some("RAMP"));
        assert_eq!(m.constraints.len(), 2);

        // Two plates, every node a slave of each, both normals pointing into the breast.
        assert_eq!(m.plates.len(), 2);
        assert_eq!(m.plates[0].disp, [0.0, -15.0, 0.0]);
        assert_eq!(m.plates[1].disp, [0.0, 46.638, 0.0]);
        assert_eq!(m.plates[0].a, [-468.181, 166.66, -500.063]);
        assert_eq!(m.plates[1].a, [-468.181, 39.952, -500.063]);
        assert_eq!(m.plates[0].normal(), [0.0, -1.0, 0.0]);
        assert_eq!(m.plates[1].normal(), [0.0, 1.0, 0.0]);
        let n = m.nodes.len() as f64;
        let centroid = m.nodes.iter().fold([0.0; 3], |acc, p| {
            [acc[0] + p[0] / n, acc[1] + p[1] / n, acc[2] + p[2] / n]
        });
        for p in &m.plates {
            assert_eq!(p.slaves.len(), 17_595);
            assert_eq!(p.normal_toward(centroid), p.normal());
            let min = m
                .nodes
                .iter()
                .map(|&x| p.signed_distance(x))
                .fold(f64::MAX, f64::min);
            // Every node on the body side, the extreme ones touching the plate.
            assert!(min.abs() < 1e-9, "{min}");
            assert!(
                dot(p.normal(), p.disp) > 0.0,
                "the plate moves toward the breast"
            );
        }
        // 61.6 mm of compression in total.
        let closing: f64 = m.plates.iter().map(|p| dot(p.normal(), p.disp)).sum();
        assert!((closing - 61.638).abs() < 1e-9);

        let mesh = m
            .to_mesh()
            .expect("the real model converts to a valid mesh");
        assert_eq!(mesh.tets, m.tets, "no tet needs reorienting");
        assert_eq!(mesh.regions, vec!["set_0", "set_1", "set_2"]);
        assert_eq!(mesh.node_sets["fixed_z"].len(), 1_171);
        assert_eq!(mesh.node_sets["constraint_0_fix"].len(), 1_171);
        assert_eq!(mesh.node_sets["plate_1_slaves"].len(), 17_595);
        assert!(mesh.volume() > 0.0);

        // Same node order and tets as volmesh3.vtk; sets 0, 1, 2 = materials 1, 2, 3.
        let vtk_path = Path::new(SHARED).join("volmesh3.vtk");
        if !vtk_path.exists() {
            eprintln!(
                "note: {} absent; skipping the comparison",
                vtk_path.display()
            );
            return;
        }
        let v = crate::io::vtk::read_vtk_file(&vtk_path).expect("volmesh3.vtk reads");
        assert_eq!(v.mesh.tets, mesh.tets);
        assert_eq!(v.mesh.tet_region, mesh.tet_region);
        assert_eq!(v.mesh.regions, vec!["region_1", "region_2", "region_3"]);
        let max_dx = v
            .mesh
            .nodes
            .iter()
            .zip(&mesh.nodes)
            .flat_map(|(a, b)| (0..3).map(move |k| (a[k] - b[k]).abs()))
            .fold(0.0, f64::max);
        assert!(max_dx < 1e-3, "{max_dx}");
        let (_, _, bc) = &v.point_data[0];
        let bc_fixed: Vec<usize> = (0..bc.len()).filter(|&i| bc[i] == 1.0).collect();
        assert_eq!(bc_fixed, mesh.node_sets["fixed_z"]);
    }
}
