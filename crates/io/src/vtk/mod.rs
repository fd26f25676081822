//! VTK unstructured-grid readers: XML `.vtu` and legacy `.vtk` into the [`Mesh`] model.
//!
//! # Formats
//!
//! * XML `.vtu` (`<VTKFile type="UnstructuredGrid">`, one or more `Piece`s): `DataArray`s in
//!   `format="ascii"`, inline `format="binary"` (base64; `header_type` `UInt32` (default) or
//!   `UInt64`; optionally zlib-compressed when `compressor="vtkZLibDataCompressor"`, with the
//!   `[#blocks][block size][last block size][compressed sizes...]` header), and
//!   `format="appended"` with `offset=` into `<AppendedData encoding="raw">` or
//!   `encoding="base64"`. Either `byte_order`. Numeric types `Int8` ... `UInt64`, `Float32`,
//!   `Float64`. Base64 is decoded as a stream of 4-character groups, each of which may carry
//!   its own `=` padding, so the header may be encoded together with the data (uncompressed
//!   VTK output) or separately (compressed VTK output).
//! * Legacy `.vtk` `DATASET UNSTRUCTURED_GRID`, `ASCII` or `BINARY` (big-endian), with the 4.x
//!   cell layout (`CELLS n size`, each cell prefixed by its point count) or the 5.x layout
//!   (`CELLS n+1 m`, `OFFSETS type`, `CONNECTIVITY type`); `CELL_TYPES`; `POINT_DATA` /
//!   `CELL_DATA` with `SCALARS name type [ncomp]` (+ `LOOKUP_TABLE`), `VECTORS`, `NORMALS`,
//!   `TENSORS`, `TENSORS6`, `TEXTURE_COORDINATES`, `COLOR_SCALARS`, `FIELD` arrays; dataset-level
//!   `FIELD FieldData n`; `METADATA` blocks are skipped. Keywords are case-insensitive.
//!
//! # Mapping to the mesh
//!
//! Cell type 10 (tet) becomes a tet; 24 (quadratic tet) keeps its 4 corner nodes (the mid-edge
//! nodes stay in `nodes`, unused; see [`VtkMesh::remove_unused_nodes`]). Triangles (5, and the
//! corners of quadratic triangles 22) that are boundary faces of the tet mesh form the facet set
//! `"surface"`; other 0-D, 1-D and 2-D cells are skipped and counted in
//! [`VtkMesh::skipped_cells`]. Any other 3-D cell type is an error (the tet mesh cannot hold it),
//! and so is an unknown cell type. Regions come from a single-component integer-valued cell
//! array: the first of `region`, `material`, `MaterialIds`, `gmsh:physical`, `CellEntityIds`
//! (matched case-insensitively) present, else the first integer-typed cell array; its distinct
//! values over the tets, in increasing order, become regions `region_<value>`. Without such an
//! array every tet is in the single region `"tissue"`. The mesh is then reoriented
//! ([`Mesh::fix_orientation`]), validated ([`Mesh::validate`]) and its facet sets turned outward.
//!
//! # Implementation choices
//!
//! XML is parsed by the small hand-written parser of `crate::xml` rather than `quick-xml`: a
//! `.vtu` uses
//! only elements, attributes and text, and `<AppendedData encoding="raw">` holds arbitrary bytes
//! after its `_` marker, which is not XML at all and has to be special-cased with any XML crate.
//! The parser stores elements in a flat arena (no recursion, so no stack overflow on deeply
//! nested garbage). The `vtkio` crate (0.7.0-rc2) was evaluated and not used: its default
//! features pull in lz4 and xz2 (C builds) plus quick-xml and serde, its input paths contain
//! `unwrap`/`expect` (this reader must not panic on any input), its errors carry no line or byte
//! position, and its model would still need converting to [`Mesh`]. Readers never allocate more
//! than a small multiple of the input size, whatever counts the file claims (zlib blocks are
//! inflated with a bounded output).
//!
//! # Files
//!
//! This file has the read result, the errors and the entry points; `legacy` and `xml_vtu`
//! parse the two formats into a `grid::Grid`, `data_array` decodes the binary `.vtu`
//! payloads, `scalar` the numeric types of both formats, `cells` classifies VTK cell types,
//! and `grid` turns a grid into the mesh.

mod cells;
mod data_array;
mod grid;
mod legacy;
mod scalar;
mod xml_vtu;

use std::collections::BTreeMap;
use std::path::Path;

use crate::diagnostics::{read_by_extension, FileError, SyntaxError};
use mammasim_fe::mesh::{Mesh, MeshError, MeshWarning};

/// A position in the input: 1-based line and 0-based byte offset.
pub use crate::diagnostics::Location;

/// A named array: `(name, components, values)`, entity-major (`values[i * components + c]`).
pub type NamedArray = (String, usize, Vec<f64>);

/// A VTK grid read into the mesh model, with the data arrays that came with it.
#[derive(Debug, Clone, PartialEq)]
pub struct VtkMesh {
    /// The validated tet mesh (nodes in file units, assumed mm).
    pub mesh: Mesh,
    /// Point arrays, one tuple per node of `mesh.nodes`.
    pub point_data: Vec<NamedArray>,
    /// Cell arrays restricted to the tets, one tuple per tet of `mesh.tets` (in order).
    pub cell_data: Vec<NamedArray>,
    /// Dataset-level field arrays (`FieldData`), with their own tuple counts.
    pub field_data: Vec<NamedArray>,
    /// Name of the cell array the regions were taken from, if any.
    pub region_array: Option<String>,
    /// Cells not turned into tets, by VTK cell type: count (triangles included).
    pub skipped_cells: BTreeMap<u8, usize>,
    /// Triangles left out of the `"surface"` facet set because they are not boundary faces of
    /// the tet mesh (e.g. interfaces between regions).
    pub dropped_triangles: usize,
    /// Tets whose node order was flipped to make their volume positive.
    pub reoriented_tets: usize,
    /// Non-fatal findings of [`Mesh::validate`] (also logged with `tracing`).
    pub warnings: Vec<MeshWarning>,
}

impl VtkMesh {
    /// Removes the nodes that no tet uses (e.g. the mid-edge nodes of quadratic tets),
    /// renumbering tets, facet sets, node sets and point data. Returns how many were removed.
    pub fn remove_unused_nodes(&mut self) -> usize {
        let n = self.mesh.nodes.len();
        let mut new_id = vec![usize::MAX; n];
        for t in &self.mesh.tets {
            for &v in t {
                if let Some(slot) = new_id.get_mut(v) {
                    *slot = 0;
                }
            }
        }
        let mut kept = Vec::new();
        for (i, slot) in new_id.iter_mut().enumerate() {
            if *slot == 0 {
                *slot = kept.len();
                kept.push(i);
            }
        }
        let removed = n - kept.len();
        if removed == 0 {
            return 0;
        }
        let map = |v: usize| new_id.get(v).copied().unwrap_or(usize::MAX);
        let mesh = &mut self.mesh;
        mesh.nodes = kept.iter().map(|&i| mesh.nodes[i]).collect();
        for t in &mut mesh.tets {
            for v in t.iter_mut() {
                *v = map(*v);
            }
        }
        for set in mesh.facet_sets.values_mut() {
            set.retain(|f| f.iter().all(|&v| map(v) != usize::MAX));
            for f in set.iter_mut() {
                for v in f.iter_mut() {
                    *v = map(*v);
                }
            }
        }
        for set in mesh.node_sets.values_mut() {
            set.retain(|&v| map(v) != usize::MAX);
            for v in set.iter_mut() {
                *v = map(*v);
            }
        }
        for (_, nc, values) in &mut self.point_data {
            let nc = *nc;
            let mut out = Vec::with_capacity(kept.len() * nc);
            for &i in &kept {
                out.extend_from_slice(values.get(i * nc..(i + 1) * nc).unwrap_or(&[]));
            }
            *values = out;
        }
        self.warnings
            .retain(|w| !matches!(w, MeshWarning::UnusedNodes { .. }));
        removed
    }
}

/// Error reading a VTK file: the file (when read from [`read_vtk_file`]) and what went wrong.
pub type VtkError = FileError<VtkErrorKind>;

/// What went wrong reading a VTK file. Positions name the offending token, element or array.
#[derive(Debug, thiserror::Error)]
pub enum VtkErrorKind {
    #[error("cannot read file: {0}")]
    Io(#[source] std::io::Error),
    #[error("unknown extension '{extension}' (expected .vtu or .vtk)")]
    UnknownExtension { extension: String },
    /// Malformed input: what the reader expected and what it found.
    #[error("{at}: expected {expected}, found {found}")]
    Syntax {
        at: Location,
        expected: String,
        found: String,
    },
    /// An array or section with the wrong number of values (or bytes).
    #[error("{at}: {what}: expected {expected}, found {found}")]
    Count {
        at: Location,
        what: String,
        expected: usize,
        found: usize,
    },
    /// Base64, zlib or binary-header data that cannot be decoded.
    #[error("{at}: cannot decode {what}: {detail}")]
    Decode {
        at: Location,
        what: String,
        detail: String,
    },
    /// A valid VTK feature this reader does not handle (data type, compressor, dataset type).
    #[error("{at}: unsupported {what} '{value}'")]
    Unsupported {
        at: Location,
        what: String,
        value: String,
    },
    #[error("{at}: cell {cell} has unknown VTK cell type {cell_type}")]
    UnknownCellType {
        at: Location,
        cell: usize,
        cell_type: i64,
    },
    #[error(
        "{at}: cell {cell} has cell type {cell_type} ({name}), \
         a volume cell the tet mesh cannot hold"
    )]
    UnsupportedCellType {
        at: Location,
        cell: usize,
        cell_type: i64,
        name: &'static str,
    },
    #[error("{at}: cell {cell} of type {cell_type} needs {expected} points, found {found}")]
    CellSize {
        at: Location,
        cell: usize,
        cell_type: i64,
        expected: String,
        found: usize,
    },
    #[error("{at}: cell {cell} references point {id}, but the grid has {n_points} points")]
    PointIdOutOfRange {
        at: Location,
        cell: usize,
        id: i64,
        n_points: usize,
    },
    /// The grid was read but the mesh failed [`Mesh::validate`].
    #[error("invalid mesh: {0}")]
    Invalid(#[from] MeshError),
}

/// Reads a `.vtu` (XML) or `.vtk` (legacy) file, chosen by the extension (case-insensitive).
pub fn read_vtk_file(path: &Path) -> Result<VtkMesh, VtkError> {
    read_by_extension(
        path,
        &[("vtu", read_vtu), ("vtk", read_legacy_vtk)],
        |extension| VtkErrorKind::UnknownExtension { extension },
        VtkErrorKind::Io,
    )
}

/// Reads an XML `.vtu` unstructured grid.
pub fn read_vtu(bytes: &[u8]) -> Result<VtkMesh, VtkError> {
    let grid = xml_vtu::parse(bytes)?;
    Ok(grid::assemble(grid)?)
}

/// Reads a legacy `.vtk` unstructured grid (ASCII or BINARY).
pub fn read_legacy_vtk(bytes: &[u8]) -> Result<VtkMesh, VtkError> {
    let grid = legacy::parse(bytes)?;
    Ok(grid::assemble(grid)?)
}

/// Shorthand for a syntax error at byte `pos` of `input`.
fn syntax(
    input: &[u8],
    pos: usize,
    expected: impl Into<String>,
    found: impl Into<String>,
) -> VtkErrorKind {
    SyntaxError::new(input, pos, expected, found).into()
}

impl From<SyntaxError> for VtkErrorKind {
    fn from(e: SyntaxError) -> Self {
        VtkErrorKind::Syntax {
            at: e.at,
            expected: e.expected,
            found: e.found,
        }
    }
}
