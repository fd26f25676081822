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
//! The XML is parsed by the small hand-written parser of the `.vtu` reader (`crate::xml`:
//! elements, attributes and text only), which is all a NiftySim model uses.
//!
//! # Files
//!
//! `model.rs` has the model types, `read.rs` the reader, `to_mesh.rs` the conversion to the
//! mesh model and `error.rs` the error type; this file re-exports them.
//!
//! [`Mesh::fix_orientation`]: mammasim_fe::mesh::Mesh::fix_orientation
//! [`Mesh::validate`]: mammasim_fe::mesh::Mesh::validate
//! [`Location`]: crate::diagnostics::Location

mod error;
mod model;
mod read;
mod to_mesh;

pub use error::NiftySimError;
pub use model::{
    Constraint, ConstraintKind, ContactPlate, Dof, ElementSet, NiftyMaterial, NiftySimModel,
    SystemParams,
};
pub use read::{read_niftysim, read_niftysim_file};

#[cfg(test)]
mod tests;
