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
//! XML is parsed by the small hand-written parser below rather than `quick-xml`: a `.vtu` uses
//! only elements, attributes and text, and `<AppendedData encoding="raw">` holds arbitrary bytes
//! after its `_` marker, which is not XML at all and has to be special-cased with any XML crate.
//! The parser stores elements in a flat arena (no recursion, so no stack overflow on deeply
//! nested garbage). The `vtkio` crate (0.7.0-rc2) was evaluated and not used: its default
//! features pull in lz4 and xz2 (C builds) plus quick-xml and serde, its input paths contain
//! `unwrap`/`expect` (this reader must not panic on any input), its errors carry no line or byte
//! position, and its model would still need converting to [`Mesh`]. Readers never allocate more
//! than a small multiple of the input size, whatever counts the file claims (zlib blocks are
//! inflated with a bounded output).

use std::collections::BTreeMap;
use std::fmt;
use std::io::Read as _;
use std::path::{Path, PathBuf};

use crate::fe::mesh::{boundary_faces, Mesh, MeshError, MeshWarning};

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

/// A position in the input: 1-based line and 0-based byte offset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    pub line: usize,
    pub byte: usize,
}

impl Location {
    /// The location of byte `byte` of `input` (clamped to its length).
    pub fn of(input: &[u8], byte: usize) -> Location {
        let end = byte.min(input.len());
        let line = 1 + input[..end].iter().filter(|&&c| c == b'\n').count();
        Location { line, byte }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {} (byte {})", self.line, self.byte)
    }
}

/// Error reading a VTK file: the file (when read from a path) and what went wrong.
#[derive(Debug, thiserror::Error)]
#[error("{}{kind}", path_prefix(.path))]
pub struct VtkError {
    /// The file, when the input came from [`read_vtk_file`].
    pub path: Option<PathBuf>,
    pub kind: VtkErrorKind,
}

fn path_prefix(path: &Option<PathBuf>) -> String {
    match path {
        Some(p) => format!("{}: ", p.display()),
        None => String::new(),
    }
}

impl From<VtkErrorKind> for VtkError {
    fn from(kind: VtkErrorKind) -> Self {
        VtkError { path: None, kind }
    }
}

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
    let with_path = |kind: VtkErrorKind| VtkError {
        path: Some(path.to_owned()),
        kind,
    };
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext != "vtu" && ext != "vtk" {
        return Err(with_path(VtkErrorKind::UnknownExtension { extension: ext }));
    }
    let bytes = std::fs::read(path).map_err(|e| with_path(VtkErrorKind::Io(e)))?;
    let result = if ext == "vtu" {
        read_vtu(&bytes)
    } else {
        read_legacy_vtk(&bytes)
    };
    result.map_err(|e| with_path(e.kind))
}

/// Reads an XML `.vtu` unstructured grid.
pub fn read_vtu(bytes: &[u8]) -> Result<VtkMesh, VtkError> {
    let grid = vtu::parse(bytes)?;
    Ok(assemble(grid)?)
}

/// Reads a legacy `.vtk` unstructured grid (ASCII or BINARY).
pub fn read_legacy_vtk(bytes: &[u8]) -> Result<VtkMesh, VtkError> {
    let grid = legacy::parse(bytes)?;
    Ok(assemble(grid)?)
}

// ---------------------------------------------------------------------------------------------
// Shared pieces
// ---------------------------------------------------------------------------------------------

/// Shorthand for a syntax error at byte `pos` of `input`.
fn syntax(
    input: &[u8],
    pos: usize,
    expected: impl Into<String>,
    found: impl Into<String>,
) -> VtkErrorKind {
    VtkErrorKind::Syntax {
        at: Location::of(input, pos),
        expected: expected.into(),
        found: found.into(),
    }
}

/// A short printable rendering of some input bytes, for messages.
fn show(bytes: &[u8]) -> String {
    let s = String::from_utf8_lossy(bytes);
    let mut out: String = s.chars().take(40).collect();
    if s.chars().count() > 40 {
        out.push_str("...");
    }
    format!("'{out}'")
}

/// A numeric element type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Scalar {
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    fn is_int(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// XML `type=` names.
    fn from_vtu(name: &str) -> Option<Scalar> {
        Some(match name {
            "Int8" | "Char" => Scalar::I8,
            "UInt8" => Scalar::U8,
            "Int16" => Scalar::I16,
            "UInt16" => Scalar::U16,
            "Int32" => Scalar::I32,
            "UInt32" => Scalar::U32,
            "Int64" => Scalar::I64,
            "UInt64" => Scalar::U64,
            "Float32" => Scalar::F32,
            "Float64" => Scalar::F64,
            _ => return None,
        })
    }

    /// Legacy type names (lower-cased); `bit` is handled by the caller.
    fn from_legacy(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "signed_char" | "vtktypeint8" => Scalar::I8,
            "unsigned_char" | "vtktypeuint8" => Scalar::U8,
            "short" | "vtktypeint16" => Scalar::I16,
            "unsigned_short" | "vtktypeuint16" => Scalar::U16,
            "int" | "vtktypeint32" => Scalar::I32,
            "unsigned_int" | "vtktypeuint32" => Scalar::U32,
            "long" | "vtktypeint64" | "vtkidtype" | "long_long" => Scalar::I64,
            "unsigned_long" | "vtktypeuint64" | "unsigned_long_long" => Scalar::U64,
            "float" | "vtktypefloat32" => Scalar::F32,
            "double" | "vtktypefloat64" => Scalar::F64,
            _ => return None,
        })
    }
}

/// One decoded binary element.
enum Num {
    I(i64),
    U(u64),
    F(f64),
}

fn num(c: &[u8], ty: Scalar, big_endian: bool) -> Num {
    let mut b = [0u8; 8];
    let n = ty.size().min(c.len());
    b[..n].copy_from_slice(&c[..n]);
    if big_endian {
        b[..n].reverse();
    }
    // `b[..n]` is now little-endian.
    match ty {
        Scalar::I8 => Num::I(b[0] as i8 as i64),
        Scalar::U8 => Num::U(b[0] as u64),
        Scalar::I16 => Num::I(i16::from_le_bytes([b[0], b[1]]) as i64),
        Scalar::U16 => Num::U(u16::from_le_bytes([b[0], b[1]]) as u64),
        Scalar::I32 => Num::I(i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as i64),
        Scalar::U32 => Num::U(u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as u64),
        Scalar::I64 => Num::I(i64::from_le_bytes(b)),
        Scalar::U64 => Num::U(u64::from_le_bytes(b)),
        Scalar::F32 => Num::F(f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64),
        Scalar::F64 => Num::F(f64::from_le_bytes(b)),
    }
}

/// Decodes packed binary integers; `at` locates the array for errors.
fn decode_ints(
    bytes: &[u8],
    ty: Scalar,
    big_endian: bool,
    at: impl Fn() -> Location,
    what: &str,
) -> Result<Vec<i64>, VtkErrorKind> {
    let mut out = Vec::with_capacity(bytes.len() / ty.size());
    for c in bytes.chunks_exact(ty.size()) {
        match num(c, ty, big_endian) {
            Num::I(v) => out.push(v),
            Num::U(v) => out.push(i64::try_from(v).map_err(|_| VtkErrorKind::Syntax {
                at: at(),
                expected: format!("{what}: integers below 2^63"),
                found: v.to_string(),
            })?),
            Num::F(_) => {
                return Err(VtkErrorKind::Syntax {
                    at: at(),
                    expected: format!("{what}: an integer type"),
                    found: format!("{ty:?}"),
                })
            }
        }
    }
    Ok(out)
}

fn decode_floats(bytes: &[u8], ty: Scalar, big_endian: bool) -> Vec<f64> {
    bytes
        .chunks_exact(ty.size())
        .map(|c| match num(c, ty, big_endian) {
            Num::I(v) => v as f64,
            Num::U(v) => v as f64,
            Num::F(v) => v,
        })
        .collect()
}

/// A point, cell or field array as read.
#[derive(Debug, Clone)]
struct Array {
    name: String,
    ncomp: usize,
    values: Vec<f64>,
    /// Declared with an integer type.
    integer: bool,
}

/// A grid as read from either format, before conversion to the mesh model.
#[derive(Debug, Default)]
struct Grid {
    points: Vec<[f64; 3]>,
    /// Concatenated cell point ids.
    conn: Vec<i64>,
    /// Per cell, the range of its ids in `conn` (checked to lie inside `conn`).
    ranges: Vec<(usize, usize)>,
    types: Vec<i64>,
    /// Where the connectivity and the cell types were read, for cell errors.
    conn_at: Option<Location>,
    types_at: Option<Location>,
    point_arrays: Vec<Array>,
    cell_arrays: Vec<Array>,
    field_arrays: Vec<Array>,
}

/// Cell ranges from offsets `offsets` into a connectivity of length `conn_len`: `leading_zero`
/// for the legacy 5.x layout (`n + 1` offsets starting at 0), else VTU (`n` end offsets).
fn ranges_from_offsets(
    offsets: &[i64],
    conn_len: usize,
    leading_zero: bool,
    at: Location,
) -> Result<Vec<(usize, usize)>, VtkErrorKind> {
    let bad = |expected: &str, found: String| VtkErrorKind::Syntax {
        at,
        expected: expected.to_owned(),
        found,
    };
    let mut ranges = Vec::with_capacity(offsets.len());
    let (mut start, rest) = if leading_zero {
        match offsets.split_first() {
            None => (0usize, offsets),
            Some((&first, rest)) => {
                if first != 0 {
                    return Err(bad("offsets starting at 0", first.to_string()));
                }
                (0, rest)
            }
        }
    } else {
        (0, offsets)
    };
    for (i, &o) in rest.iter().enumerate() {
        let end = usize::try_from(o)
            .ok()
            .filter(|&e| e >= start && e <= conn_len)
            .ok_or_else(|| {
                bad(
                    &format!(
                        "offset {i} non-decreasing and within the connectivity \
                         (0..={conn_len}, previous {start})"
                    ),
                    o.to_string(),
                )
            })?;
        ranges.push((start, end));
        start = end;
    }
    if start != conn_len {
        return Err(VtkErrorKind::Count {
            at,
            what: "connectivity length (last offset)".into(),
            expected: start,
            found: conn_len,
        });
    }
    Ok(ranges)
}

/// How a VTK cell type maps onto the tet mesh.
enum CellClass {
    /// Becomes a tet from its first 4 ids; needs exactly this many ids.
    Tet(usize),
    /// A triangle for the surface from its first 3 ids; needs exactly this many ids.
    Triangle(usize),
    /// Skipped; needs at least / exactly this many ids.
    Skip {
        min: usize,
        exact: bool,
    },
    /// A volume cell that cannot be represented.
    Volume(&'static str),
    Unknown,
}

fn classify(t: i64) -> CellClass {
    use CellClass::*;
    let exact = |n| Skip {
        min: n,
        exact: true,
    };
    let at_least = |n| Skip {
        min: n,
        exact: false,
    };
    match t {
        10 => Tet(4),
        24 => Tet(10),
        5 => Triangle(3),
        22 => Triangle(6),
        0 => exact(0),
        1 => exact(1),
        2 => at_least(1),
        3 => exact(2),
        4 => at_least(2),
        6 | 7 => at_least(3),
        8 | 9 => exact(4),
        21 => exact(3),
        23 => exact(8),
        28 => exact(9),
        30 => at_least(6),
        34 => exact(7),
        35 => exact(4),
        36 => exact(6),
        68 | 75 => at_least(2),
        69 | 76 => at_least(3),
        70 | 77 => at_least(4),
        11 => Volume("voxel"),
        12 => Volume("hexahedron"),
        13 => Volume("wedge"),
        14 => Volume("pyramid"),
        15 => Volume("pentagonal prism"),
        16 => Volume("hexagonal prism"),
        25 => Volume("quadratic hexahedron"),
        26 => Volume("quadratic wedge"),
        27 => Volume("quadratic pyramid"),
        29 => Volume("triquadratic hexahedron"),
        31 => Volume("quadratic-linear wedge"),
        32 => Volume("biquadratic-quadratic wedge"),
        33 => Volume("biquadratic-quadratic hexahedron"),
        37 => Volume("triquadratic pyramid"),
        42 => Volume("polyhedron"),
        71 => Volume("Lagrange tetrahedron"),
        72 => Volume("Lagrange hexahedron"),
        73 => Volume("Lagrange wedge"),
        74 => Volume("Lagrange pyramid"),
        78 => Volume("Bezier tetrahedron"),
        79 => Volume("Bezier hexahedron"),
        80 => Volume("Bezier wedge"),
        81 => Volume("Bezier pyramid"),
        _ => Unknown,
    }
}

/// Cell-array names that name regions, in order of preference (compared case-insensitively).
const REGION_NAMES: [&str; 5] = [
    "region",
    "material",
    "materialids",
    "gmsh:physical",
    "cellentityids",
];

/// Whether an array can hold region ids: one component, all values finite integers.
fn integer_valued(a: &Array) -> bool {
    a.ncomp == 1
        && a.values
            .iter()
            .all(|v| v.is_finite() && v.fract() == 0.0 && v.abs() <= 9.007_199_254_740_992e15)
}

/// Converts the grid to the mesh model (see the module docs), then orients and validates.
fn assemble(g: Grid) -> Result<VtkMesh, VtkErrorKind> {
    let n_points = g.points.len();
    let conn_at = g.conn_at.unwrap_or(Location { line: 0, byte: 0 });
    let types_at = g.types_at.unwrap_or(conn_at);
    if g.types.len() != g.ranges.len() {
        return Err(VtkErrorKind::Count {
            at: types_at,
            what: "cell types (one per cell)".into(),
            expected: g.ranges.len(),
            found: g.types.len(),
        });
    }
    let mut tets = Vec::new();
    let mut tet_cells = Vec::new();
    let mut triangles = Vec::new();
    let mut skipped: BTreeMap<u8, usize> = BTreeMap::new();
    for (cell, (&t, &(s, e))) in g.types.iter().zip(&g.ranges).enumerate() {
        let ids = g.conn.get(s..e).unwrap_or(&[]);
        let size_err = |expected: String| VtkErrorKind::CellSize {
            at: conn_at,
            cell,
            cell_type: t,
            expected,
            found: ids.len(),
        };
        let class = classify(t);
        match class {
            CellClass::Tet(n) | CellClass::Triangle(n) if ids.len() != n => {
                return Err(size_err(n.to_string()))
            }
            CellClass::Skip { min, exact } => {
                if exact && ids.len() != min {
                    return Err(size_err(min.to_string()));
                }
                if ids.len() < min {
                    return Err(size_err(format!("at least {min}")));
                }
            }
            CellClass::Volume(name) => {
                return Err(VtkErrorKind::UnsupportedCellType {
                    at: types_at,
                    cell,
                    cell_type: t,
                    name,
                })
            }
            CellClass::Unknown => {
                return Err(VtkErrorKind::UnknownCellType {
                    at: types_at,
                    cell,
                    cell_type: t,
                })
            }
            _ => {}
        }
        let mut idx = [0usize; 4];
        for (k, &id) in ids.iter().enumerate() {
            let v = usize::try_from(id).ok().filter(|&v| v < n_points).ok_or(
                VtkErrorKind::PointIdOutOfRange {
                    at: conn_at,
                    cell,
                    id,
                    n_points,
                },
            )?;
            if let Some(slot) = idx.get_mut(k) {
                *slot = v;
            }
        }
        match class {
            CellClass::Tet(_) => {
                tets.push(idx);
                tet_cells.push(cell);
            }
            CellClass::Triangle(_) => {
                triangles.push([idx[0], idx[1], idx[2]]);
                *skipped.entry(t as u8).or_default() += 1;
            }
            _ => *skipped.entry(t as u8).or_default() += 1,
        }
    }

    // Cell arrays restricted to the tets.
    let n_cells = g.ranges.len();
    let mut cell_arrays = Vec::with_capacity(g.cell_arrays.len());
    for a in g.cell_arrays {
        let nc = a.ncomp;
        if a.values.len() != n_cells * nc {
            // Guarded by the parsers; keep the invariant without panicking.
            continue;
        }
        let mut values = Vec::with_capacity(tet_cells.len() * nc);
        for &c in &tet_cells {
            values.extend_from_slice(a.values.get(c * nc..(c + 1) * nc).unwrap_or(&[]));
        }
        cell_arrays.push(Array { values, ..a });
    }

    // Regions.
    let chosen = REGION_NAMES
        .iter()
        .find_map(|want| {
            cell_arrays
                .iter()
                .position(|a| a.name.eq_ignore_ascii_case(want) && integer_valued(a))
        })
        .or_else(|| {
            cell_arrays
                .iter()
                .position(|a| a.integer && integer_valued(a))
        });
    let (regions, tet_region, region_array) = match chosen {
        Some(i) => {
            let a = &cell_arrays[i];
            let mut distinct: Vec<i64> = a.values.iter().map(|&v| v as i64).collect();
            distinct.sort_unstable();
            distinct.dedup();
            let tet_region = a
                .values
                .iter()
                .map(|&v| distinct.binary_search(&(v as i64)).unwrap_or(0))
                .collect();
            let regions = distinct.iter().map(|v| format!("region_{v}")).collect();
            (regions, tet_region, Some(a.name.clone()))
        }
        None => (vec!["tissue".to_owned()], vec![0; tets.len()], None),
    };

    let mut mesh = Mesh {
        nodes: g.points,
        tets,
        regions,
        tet_region,
        ..Default::default()
    };
    let reoriented_tets = mesh.fix_orientation();

    // Keep the triangles that are boundary faces.
    let dropped_triangles = if !triangles.is_empty() && !mesh.tets.is_empty() {
        let mut keys: Vec<[usize; 3]> = boundary_faces(&mesh)
            .iter()
            .map(|b| {
                let mut k = b.nodes;
                k.sort_unstable();
                k
            })
            .collect();
        keys.sort_unstable();
        let before = triangles.len();
        triangles.retain(|f| {
            let mut k = *f;
            k.sort_unstable();
            keys.binary_search(&k).is_ok()
        });
        before - triangles.len()
    } else {
        let n = triangles.len();
        triangles.clear();
        n
    };
    if dropped_triangles > 0 {
        tracing::warn!(
            "{dropped_triangles} triangles are not boundary faces of the tet mesh; \
             left out of the 'surface' facet set"
        );
    }
    if !triangles.is_empty() {
        mesh.facet_sets.insert("surface".to_owned(), triangles);
    }

    let warnings = mesh.validate()?;
    for w in &warnings {
        tracing::warn!("mesh: {w}");
    }
    mesh.orient_facet_sets_outward();

    let out = |v: Vec<Array>| -> Vec<NamedArray> {
        v.into_iter().map(|a| (a.name, a.ncomp, a.values)).collect()
    };
    Ok(VtkMesh {
        mesh,
        point_data: out(g.point_arrays),
        cell_data: out(cell_arrays),
        field_data: out(g.field_arrays),
        region_array,
        skipped_cells: skipped,
        dropped_triangles,
        reoriented_tets,
        warnings,
    })
}

// ---------------------------------------------------------------------------------------------
// Legacy .vtk
// ---------------------------------------------------------------------------------------------

mod legacy {
    use super::*;

    /// Cursor over the input; `binary` selects how data blocks are read.
    struct Lex<'a> {
        b: &'a [u8],
        pos: usize,
        binary: bool,
    }

    fn is_ws(c: u8) -> bool {
        c.is_ascii_whitespace()
    }

    /// Decodes `%XX` escapes (VTK 5 writes spaces in names as `%20`).
    fn decode_name(raw: &[u8]) -> String {
        let mut out = Vec::with_capacity(raw.len());
        let mut i = 0;
        while i < raw.len() {
            if raw[i] == b'%' {
                if let Some(h) = raw
                    .get(i + 1..i + 3)
                    .and_then(|h| std::str::from_utf8(h).ok())
                    .and_then(|h| u8::from_str_radix(h, 16).ok())
                {
                    out.push(h);
                    i += 3;
                    continue;
                }
            }
            out.push(raw[i]);
            i += 1;
        }
        String::from_utf8_lossy(&out).into_owned()
    }

    impl<'a> Lex<'a> {
        fn err(
            &self,
            pos: usize,
            expected: impl Into<String>,
            found: impl Into<String>,
        ) -> VtkErrorKind {
            syntax(self.b, pos, expected, found)
        }

        fn loc(&self, pos: usize) -> Location {
            Location::of(self.b, pos)
        }

        fn eof(&self) -> bool {
            self.pos >= self.b.len()
        }

        fn skip_ws(&mut self) {
            while self.pos < self.b.len() && is_ws(self.b[self.pos]) {
                self.pos += 1;
            }
        }

        /// The rest of the current line (without `\r\n`), advancing past the newline.
        fn raw_line(&mut self) -> Option<(usize, &'a [u8])> {
            if self.eof() {
                return None;
            }
            let start = self.pos;
            let rest = &self.b[start..];
            let (line, next) = match rest.iter().position(|&c| c == b'\n') {
                Some(n) => (&rest[..n], start + n + 1),
                None => (rest, self.b.len()),
            };
            self.pos = next;
            let line = line.strip_suffix(b"\r").unwrap_or(line);
            Some((start, line))
        }

        /// The next non-blank line split into whitespace-separated tokens.
        fn header(&mut self) -> Option<(usize, Vec<&'a [u8]>)> {
            self.skip_ws();
            let (pos, line) = self.raw_line()?;
            let toks = line
                .split(|&c| is_ws(c))
                .filter(|t| !t.is_empty())
                .collect();
            Some((pos, toks))
        }

        /// Whether the next non-blank text starts with keyword `kw` (case-insensitive).
        fn peek_keyword(&self, kw: &str) -> bool {
            let mut p = self.pos;
            while p < self.b.len() && is_ws(self.b[p]) {
                p += 1;
            }
            let end = p + kw.len();
            match self.b.get(p..end) {
                Some(t) => {
                    t.eq_ignore_ascii_case(kw.as_bytes())
                        && self.b.get(end).is_none_or(|&c| is_ws(c))
                }
                None => false,
            }
        }

        /// The next whitespace-separated token (ASCII data).
        fn token(&mut self) -> Option<(usize, &'a [u8])> {
            self.skip_ws();
            if self.eof() {
                return None;
            }
            let start = self.pos;
            while self.pos < self.b.len() && !is_ws(self.b[self.pos]) {
                self.pos += 1;
            }
            Some((start, &self.b[start..self.pos]))
        }

        /// `count` raw bytes (binary data), or a count error.
        fn bytes(
            &mut self,
            count: usize,
            size: usize,
            what: &str,
        ) -> Result<&'a [u8], VtkErrorKind> {
            let start = self.pos;
            let available = self.b.len() - start.min(self.b.len());
            let need = count.checked_mul(size).filter(|&n| n <= available);
            match need {
                Some(n) => {
                    self.pos = start + n;
                    Ok(&self.b[start..start + n])
                }
                None => Err(VtkErrorKind::Count {
                    at: self.loc(start),
                    what: format!("{what} (binary, {count} values of {size} bytes)"),
                    expected: count.saturating_mul(size),
                    found: available,
                }),
            }
        }

        fn read_ints(
            &mut self,
            count: usize,
            ty: Scalar,
            what: &str,
        ) -> Result<Vec<i64>, VtkErrorKind> {
            if self.binary {
                let start = self.pos;
                let raw = self.bytes(count, ty.size(), what)?;
                return decode_ints(raw, ty, true, || self.loc(start), what);
            }
            let mut out = Vec::with_capacity(count.min(self.b.len() / 2 + 1));
            for i in 0..count {
                let (pos, tok) = self.token().ok_or_else(|| VtkErrorKind::Count {
                    at: self.loc(self.b.len()),
                    what: format!("{what} values"),
                    expected: count,
                    found: i,
                })?;
                let v = std::str::from_utf8(tok)
                    .ok()
                    .and_then(|s| s.parse::<i64>().ok())
                    .ok_or_else(|| self.err(pos, format!("an integer ({what})"), show(tok)))?;
                out.push(v);
            }
            Ok(out)
        }

        fn read_floats(
            &mut self,
            count: usize,
            ty: Scalar,
            what: &str,
        ) -> Result<Vec<f64>, VtkErrorKind> {
            if self.binary {
                let raw = self.bytes(count, ty.size(), what)?;
                return Ok(decode_floats(raw, ty, true));
            }
            let mut out = Vec::with_capacity(count.min(self.b.len() / 2 + 1));
            for i in 0..count {
                let (pos, tok) = self.token().ok_or_else(|| VtkErrorKind::Count {
                    at: self.loc(self.b.len()),
                    what: format!("{what} values"),
                    expected: count,
                    found: i,
                })?;
                let v = std::str::from_utf8(tok)
                    .ok()
                    .and_then(|s| s.parse::<f64>().ok())
                    .ok_or_else(|| self.err(pos, format!("a number ({what})"), show(tok)))?;
                out.push(v);
            }
            Ok(out)
        }

        /// `a * b`, or an error when the counts overflow.
        fn mul(&self, pos: usize, a: usize, b: usize) -> Result<usize, VtkErrorKind> {
            a.checked_mul(b).ok_or_else(|| {
                self.err(
                    pos,
                    "counts whose product fits in memory",
                    format!("{a} x {b}"),
                )
            })
        }

        /// Parses a count token.
        fn count(
            &self,
            pos: usize,
            tok: Option<&&[u8]>,
            what: &str,
        ) -> Result<usize, VtkErrorKind> {
            let tok =
                tok.ok_or_else(|| self.err(pos, format!("{what} (a count)"), "end of line"))?;
            std::str::from_utf8(tok)
                .ok()
                .and_then(|s| s.parse::<usize>().ok())
                .ok_or_else(|| self.err(pos, format!("{what} (a non-negative count)"), show(tok)))
        }

        /// Parses a data-type token.
        fn scalar(&self, pos: usize, tok: Option<&&[u8]>) -> Result<Scalar, VtkErrorKind> {
            let tok = tok.ok_or_else(|| {
                self.err(pos, "a data type (float, double, int, ...)", "end of line")
            })?;
            let name = String::from_utf8_lossy(tok).to_ascii_lowercase();
            if name == "bit" {
                if self.binary {
                    return Err(VtkErrorKind::Unsupported {
                        at: self.loc(pos),
                        what: "binary data type".into(),
                        value: name,
                    });
                }
                return Ok(Scalar::U8);
            }
            Scalar::from_legacy(&name).ok_or_else(|| {
                if name == "string" || name == "utf8_string" {
                    VtkErrorKind::Unsupported {
                        at: self.loc(pos),
                        what: "data type".into(),
                        value: name,
                    }
                } else {
                    self.err(pos, "a data type (float, double, int, ...)", show(tok))
                }
            })
        }

        /// Skips a `METADATA` block: its header line, then lines up to a blank line.
        fn skip_metadata(&mut self) {
            let _ = self.header();
            while let Some((_, line)) = self.raw_line() {
                if line.iter().all(|&c| is_ws(c)) {
                    break;
                }
            }
        }

        fn skip_metadata_if_any(&mut self) {
            while self.peek_keyword("METADATA") {
                self.skip_metadata();
            }
        }
    }

    /// Which attribute section the following arrays belong to.
    #[derive(Clone, Copy, PartialEq)]
    enum Section {
        Dataset,
        Point(usize),
        Cell(usize),
    }

    pub(super) fn parse(b: &[u8]) -> Result<Grid, VtkErrorKind> {
        let mut p = Lex {
            b,
            pos: 0,
            binary: false,
        };
        let magic = "# vtk DataFile Version";
        let (pos, l1) = p
            .raw_line()
            .ok_or_else(|| p.err(0, format!("'{magic} x.y'"), "end of file"))?;
        let l1s = String::from_utf8_lossy(l1);
        if !l1s
            .trim_start()
            .to_ascii_lowercase()
            .starts_with(&magic.to_ascii_lowercase())
        {
            return Err(p.err(pos, format!("'{magic} x.y'"), show(l1)));
        }
        // Title line.
        p.raw_line()
            .ok_or_else(|| p.err(b.len(), "a title line", "end of file"))?;
        let (pos, toks) = p
            .header()
            .ok_or_else(|| p.err(b.len(), "ASCII or BINARY", "end of file"))?;
        match toks.first().map(|t| t.to_ascii_uppercase()) {
            Some(t) if t == b"ASCII" => p.binary = false,
            Some(t) if t == b"BINARY" => p.binary = true,
            _ => return Err(p.err(pos, "ASCII or BINARY", show(&toks.concat()))),
        }
        let (pos, toks) = p
            .header()
            .ok_or_else(|| p.err(b.len(), "DATASET UNSTRUCTURED_GRID", "end of file"))?;
        let kw = toks.first().map(|t| t.to_ascii_uppercase());
        if kw.as_deref() != Some(b"DATASET".as_slice()) {
            return Err(p.err(
                pos,
                "DATASET UNSTRUCTURED_GRID",
                show(toks.first().copied().unwrap_or(b"")),
            ));
        }
        match toks.get(1).map(|t| t.to_ascii_uppercase()) {
            Some(t) if t == b"UNSTRUCTURED_GRID" => {}
            Some(t) => {
                return Err(VtkErrorKind::Unsupported {
                    at: p.loc(pos),
                    what: "dataset type".into(),
                    value: String::from_utf8_lossy(&t).into_owned(),
                })
            }
            None => return Err(p.err(pos, "DATASET UNSTRUCTURED_GRID", "end of line")),
        }

        let mut g = Grid::default();
        let mut have_points = false;
        let mut have_cells = false;
        let mut section = Section::Dataset;
        while let Some((pos, toks)) = p.header() {
            let Some(first) = toks.first() else { continue };
            let kw = String::from_utf8_lossy(first).to_ascii_uppercase();
            match kw.as_str() {
                "POINTS" => {
                    if have_points {
                        return Err(p.err(pos, "a single POINTS section", "a second one"));
                    }
                    let n = p.count(pos, toks.get(1), "POINTS n")?;
                    let ty = p.scalar(pos, toks.get(2))?;
                    let n3 = p.mul(pos, n, 3)?;
                    let v = p.read_floats(n3, ty, "POINTS")?;
                    g.points = v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
                    have_points = true;
                    p.skip_metadata_if_any();
                }
                "CELLS" => {
                    if have_cells {
                        return Err(p.err(pos, "a single CELLS section", "a second one"));
                    }
                    let a = p.count(pos, toks.get(1), "CELLS n")?;
                    let size = p.count(pos, toks.get(2), "CELLS size")?;
                    g.conn_at = Some(p.loc(pos));
                    if p.peek_keyword("OFFSETS") {
                        // 5.x: OFFSETS (a values) and CONNECTIVITY (size values).
                        let (opos, otoks) = p.header().unwrap_or((pos, Vec::new()));
                        let oty = p.scalar(opos, otoks.get(1))?;
                        let offsets = p.read_ints(a, oty, "OFFSETS")?;
                        p.skip_metadata_if_any();
                        if !p.peek_keyword("CONNECTIVITY") {
                            let at = p.pos;
                            let found = p.token().map(|(_, t)| show(t));
                            let found = found.unwrap_or_else(|| "end of file".into());
                            return Err(p.err(at, "CONNECTIVITY", found));
                        }
                        let (cpos, ctoks) = p.header().unwrap_or((pos, Vec::new()));
                        let cty = p.scalar(cpos, ctoks.get(1))?;
                        let conn = p.read_ints(size, cty, "CONNECTIVITY")?;
                        p.skip_metadata_if_any();
                        g.ranges = ranges_from_offsets(&offsets, conn.len(), true, p.loc(opos))?;
                        g.conn = conn;
                    } else {
                        // 4.x: per cell, a count then the ids.
                        let list = p.read_ints(size, Scalar::I32, "CELLS")?;
                        let at = p.loc(pos);
                        let mut conn = Vec::with_capacity(list.len());
                        let mut ranges = Vec::with_capacity(a.min(list.len()));
                        let mut i = 0usize;
                        for c in 0..a {
                            let k = list.get(i).copied().ok_or(VtkErrorKind::Count {
                                at,
                                what: format!("CELLS list (ran out at cell {c} of {a})"),
                                expected: size + 1,
                                found: size,
                            })?;
                            let k = usize::try_from(k).map_err(|_| VtkErrorKind::Syntax {
                                at,
                                expected: format!("a non-negative point count for cell {c}"),
                                found: k.to_string(),
                            })?;
                            let ids = list.get(i + 1..).and_then(|r| r.get(..k)).ok_or(
                                VtkErrorKind::Count {
                                    at,
                                    what: format!("CELLS list (cell {c} claims {k} points)"),
                                    expected: i.saturating_add(1).saturating_add(k),
                                    found: size,
                                },
                            )?;
                            let start = conn.len();
                            conn.extend_from_slice(ids);
                            ranges.push((start, conn.len()));
                            i += 1 + k;
                        }
                        if i != list.len() {
                            return Err(VtkErrorKind::Count {
                                at,
                                what: format!("CELLS size (sum of 1 + points over {a} cells)"),
                                expected: i,
                                found: size,
                            });
                        }
                        g.conn = conn;
                        g.ranges = ranges;
                    }
                    have_cells = true;
                }
                "CELL_TYPES" => {
                    let n = p.count(pos, toks.get(1), "CELL_TYPES n")?;
                    if !have_cells || n != g.ranges.len() {
                        return Err(VtkErrorKind::Count {
                            at: p.loc(pos),
                            what: "CELL_TYPES (one per cell of CELLS)".into(),
                            expected: g.ranges.len(),
                            found: n,
                        });
                    }
                    g.types_at = Some(p.loc(pos));
                    g.types = p.read_ints(n, Scalar::I32, "CELL_TYPES")?;
                }
                "POINT_DATA" | "CELL_DATA" => {
                    let n = p.count(pos, toks.get(1), &format!("{kw} n"))?;
                    let (expected, ok) = if kw == "POINT_DATA" {
                        (g.points.len(), have_points)
                    } else {
                        (g.ranges.len(), have_cells)
                    };
                    if !ok || n != expected {
                        return Err(VtkErrorKind::Count {
                            at: p.loc(pos),
                            what: format!(
                                "{kw} (one per {} read before it)",
                                if kw == "POINT_DATA" {
                                    "point of POINTS"
                                } else {
                                    "cell of CELLS"
                                }
                            ),
                            expected,
                            found: n,
                        });
                    }
                    section = if kw == "POINT_DATA" {
                        Section::Point(n)
                    } else {
                        Section::Cell(n)
                    };
                }
                "SCALARS"
                | "VECTORS"
                | "NORMALS"
                | "TENSORS"
                | "TENSORS6"
                | "TEXTURE_COORDINATES"
                | "COLOR_SCALARS"
                | "LOOKUP_TABLE" => {
                    let n = match section {
                        Section::Point(n) | Section::Cell(n) => n,
                        Section::Dataset => {
                            let expected = "POINT_DATA or CELL_DATA before attribute data";
                            return Err(p.err(pos, expected, show(first)));
                        }
                    };
                    let name_tok = toks
                        .get(1)
                        .ok_or_else(|| p.err(pos, format!("{kw} name ..."), "end of line"))?;
                    let name = decode_name(name_tok);
                    let array = match kw.as_str() {
                        "LOOKUP_TABLE" => {
                            // A stand-alone colour table: size RGBA entries, skipped.
                            let size = p.count(pos, toks.get(2), "LOOKUP_TABLE size")?;
                            let m = p.mul(pos, size, 4)?;
                            if p.binary {
                                p.bytes(m, 1, "LOOKUP_TABLE")?;
                            } else {
                                p.read_floats(m, Scalar::F32, "LOOKUP_TABLE")?;
                            }
                            None
                        }
                        "COLOR_SCALARS" => {
                            let nc = p.count(pos, toks.get(2), "COLOR_SCALARS nValues")?;
                            let m = p.mul(pos, n, nc)?;
                            let values = if p.binary {
                                p.bytes(m, 1, "COLOR_SCALARS")?
                                    .iter()
                                    .map(|&c| c as f64 / 255.0)
                                    .collect()
                            } else {
                                p.read_floats(m, Scalar::F32, "COLOR_SCALARS")?
                            };
                            Some((nc, values, false))
                        }
                        _ => {
                            let (nc, ty) = match kw.as_str() {
                                "SCALARS" => {
                                    let ty = p.scalar(pos, toks.get(2))?;
                                    let nc = match toks.get(3) {
                                        Some(_) => p.count(pos, toks.get(3), "SCALARS numComp")?,
                                        None => 1,
                                    };
                                    if nc == 0 {
                                        return Err(p.err(pos, "SCALARS numComp >= 1", "0"));
                                    }
                                    if p.peek_keyword("LOOKUP_TABLE") {
                                        let _ = p.header();
                                    }
                                    (nc, ty)
                                }
                                "TEXTURE_COORDINATES" => {
                                    let dim =
                                        p.count(pos, toks.get(2), "TEXTURE_COORDINATES dim")?;
                                    (dim, p.scalar(pos, toks.get(3))?)
                                }
                                "TENSORS" => (9, p.scalar(pos, toks.get(2))?),
                                "TENSORS6" => (6, p.scalar(pos, toks.get(2))?),
                                _ => (3, p.scalar(pos, toks.get(2))?),
                            };
                            let m = p.mul(pos, n, nc)?;
                            Some((nc, p.read_floats(m, ty, &kw)?, ty.is_int()))
                        }
                    };
                    p.skip_metadata_if_any();
                    if let Some((ncomp, values, integer)) = array {
                        let a = Array {
                            name,
                            ncomp,
                            values,
                            integer,
                        };
                        match section {
                            Section::Point(_) => g.point_arrays.push(a),
                            _ => g.cell_arrays.push(a),
                        }
                    }
                }
                "FIELD" => {
                    let k = p.count(pos, toks.get(2), "FIELD name numArrays")?;
                    for _ in 0..k {
                        let (apos, atoks) = p.header().ok_or_else(|| {
                            p.err(
                                b.len(),
                                "a field array 'name numComp numTuples type'",
                                "end of file",
                            )
                        })?;
                        if atoks.len() == 1 && atoks[0].eq_ignore_ascii_case(b"NULL_ARRAY") {
                            continue;
                        }
                        let name = decode_name(atoks.first().copied().unwrap_or(b""));
                        let nc = p.count(apos, atoks.get(1), "field array numComponents")?;
                        let nt = p.count(apos, atoks.get(2), "field array numTuples")?;
                        let ty = p.scalar(apos, atoks.get(3))?;
                        let m = p.mul(apos, nc, nt)?;
                        let values = p.read_floats(m, ty, "field array")?;
                        p.skip_metadata_if_any();
                        let a = Array {
                            name,
                            ncomp: nc,
                            values,
                            integer: ty.is_int(),
                        };
                        match section {
                            Section::Dataset => g.field_arrays.push(a),
                            Section::Point(n) | Section::Cell(n) => {
                                if nt != n {
                                    return Err(VtkErrorKind::Count {
                                        at: p.loc(apos),
                                        what: format!("tuples of field array '{}'", a.name),
                                        expected: n,
                                        found: nt,
                                    });
                                }
                                if nc == 0 {
                                    continue;
                                }
                                if matches!(section, Section::Point(_)) {
                                    g.point_arrays.push(a);
                                } else {
                                    g.cell_arrays.push(a);
                                }
                            }
                        }
                    }
                }
                "METADATA" => {
                    // Header already consumed: skip to the blank line.
                    while let Some((_, line)) = p.raw_line() {
                        if line.iter().all(|&c| is_ws(c)) {
                            break;
                        }
                    }
                }
                _ => {
                    return Err(p.err(
                        pos,
                        "a section keyword (POINTS, CELLS, CELL_TYPES, POINT_DATA, CELL_DATA, \
                         SCALARS, VECTORS, FIELD, ...)",
                        show(first),
                    ))
                }
            }
        }
        if !have_points {
            return Err(p.err(b.len(), "a POINTS section", "end of file"));
        }
        if have_cells && g.types_at.is_none() {
            return Err(p.err(b.len(), "a CELL_TYPES section", "end of file"));
        }
        Ok(g)
    }
}

// ---------------------------------------------------------------------------------------------
// XML .vtu
// ---------------------------------------------------------------------------------------------

/// The small XML parser (elements, attributes, text; no DTD), shared with
/// [`crate::io::niftysim`].
pub(crate) mod xml {
    use super::*;

    /// An element: name, attributes (entities decoded), children (arena ids), text ranges.
    #[derive(Debug)]
    pub(crate) struct Elem {
        pub name: String,
        pub attrs: Vec<(String, String)>,
        pub children: Vec<usize>,
        pub text: Vec<(usize, usize)>,
        /// Byte offset of the `<` of the start tag.
        pub pos: usize,
    }

    impl Elem {
        pub fn attr(&self, name: &str) -> Option<&str> {
            self.attrs
                .iter()
                .find(|(k, _)| k == name)
                .map(|(_, v)| v.as_str())
        }
    }

    /// A parsed document: the arena (index 0 is the root element when present) and, when an
    /// `<AppendedData>` element was found, its encoding attribute and the offset just after `_`.
    pub(crate) struct Doc {
        pub elems: Vec<Elem>,
        pub roots: Vec<usize>,
        pub appended: Option<(String, usize, usize)>,
    }

    impl Doc {
        pub fn children<'d>(&'d self, e: usize, name: &'d str) -> impl Iterator<Item = usize> + 'd {
            self.elems
                .get(e)
                .map(|el| el.children.as_slice())
                .unwrap_or(&[])
                .iter()
                .copied()
                .filter(move |&c| self.elems.get(c).is_some_and(|x| x.name == name))
        }

        pub fn child(&self, e: usize, name: &str) -> Option<usize> {
            self.children(e, name).next()
        }
    }

    fn decode_entities(raw: &str) -> String {
        if !raw.contains('&') {
            return raw.to_owned();
        }
        let mut out = String::with_capacity(raw.len());
        let mut rest = raw;
        while let Some(i) = rest.find('&') {
            out.push_str(&rest[..i]);
            let after = &rest[i..];
            let end = after.find(';').filter(|&e| e <= 12);
            let decoded = end.and_then(|e| {
                let ent = &after[1..e];
                let c = match ent {
                    "lt" => Some('<'),
                    "gt" => Some('>'),
                    "amp" => Some('&'),
                    "quot" => Some('"'),
                    "apos" => Some('\''),
                    _ => {
                        let code = if let Some(h) =
                            ent.strip_prefix("#x").or_else(|| ent.strip_prefix("#X"))
                        {
                            u32::from_str_radix(h, 16).ok()
                        } else {
                            ent.strip_prefix('#').and_then(|d| d.parse::<u32>().ok())
                        };
                        code.and_then(char::from_u32)
                    }
                };
                c.map(|c| (c, e))
            });
            match decoded {
                Some((c, e)) => {
                    out.push(c);
                    rest = &after[e + 1..];
                }
                None => {
                    out.push('&');
                    rest = &after[1..];
                }
            }
        }
        out.push_str(rest);
        out
    }

    fn find(b: &[u8], from: usize, pat: &[u8]) -> Option<usize> {
        b.get(from..)?
            .windows(pat.len())
            .position(|w| w == pat)
            .map(|p| p + from)
    }

    fn is_name_char(c: u8) -> bool {
        c.is_ascii_alphanumeric() || matches!(c, b'_' | b':' | b'-' | b'.') || c >= 0x80
    }

    pub(crate) fn parse(b: &[u8]) -> Result<Doc, VtkErrorKind> {
        let mut elems: Vec<Elem> = Vec::new();
        let mut roots = Vec::new();
        let mut stack: Vec<usize> = Vec::new();
        let mut appended = None;
        let mut pos = 0;
        let unterminated = |at: usize, what: &str, close: &str| {
            syntax(b, at, format!("{what} closed by '{close}'"), "end of file")
        };
        while pos < b.len() {
            let Some(lt) = b[pos..].iter().position(|&c| c == b'<').map(|p| p + pos) else {
                if let Some(&top) = stack.last() {
                    elems[top].text.push((pos, b.len()));
                }
                break;
            };
            if lt > pos {
                if let Some(&top) = stack.last() {
                    elems[top].text.push((pos, lt));
                } else if b[pos..lt].iter().any(|c| !c.is_ascii_whitespace()) {
                    // Tolerate a byte-order mark before the prolog.
                    let t = &b[pos..lt];
                    if !(pos == 0 && t == b"\xEF\xBB\xBF") {
                        return Err(syntax(b, pos, "'<'", show(t)));
                    }
                }
            }
            let rest = &b[lt..];
            if rest.starts_with(b"<?") {
                let end = find(b, lt + 2, b"?>").ok_or_else(|| unterminated(lt, "'<?'", "?>"))?;
                pos = end + 2;
            } else if rest.starts_with(b"<!--") {
                let end =
                    find(b, lt + 4, b"-->").ok_or_else(|| unterminated(lt, "comment", "-->"))?;
                pos = end + 3;
            } else if rest.starts_with(b"<![CDATA[") {
                let end =
                    find(b, lt + 9, b"]]>").ok_or_else(|| unterminated(lt, "CDATA", "]]>"))?;
                if let Some(&top) = stack.last() {
                    elems[top].text.push((lt + 9, end));
                }
                pos = end + 3;
            } else if rest.starts_with(b"<!") {
                let end = find(b, lt + 2, b">").ok_or_else(|| unterminated(lt, "'<!'", ">"))?;
                pos = end + 1;
            } else if rest.starts_with(b"</") {
                let end = find(b, lt + 2, b">").ok_or_else(|| unterminated(lt, "end tag", ">"))?;
                let name = String::from_utf8_lossy(&b[lt + 2..end]).trim().to_owned();
                match stack.pop() {
                    Some(top) if elems[top].name == name => {}
                    Some(top) => {
                        return Err(syntax(
                            b,
                            lt,
                            format!("</{}>", elems[top].name),
                            format!("</{name}>"),
                        ))
                    }
                    None => {
                        return Err(syntax(
                            b,
                            lt,
                            "no end tag after the root",
                            format!("</{name}>"),
                        ))
                    }
                }
                pos = end + 1;
            } else {
                // Start tag.
                let mut i = lt + 1;
                while i < b.len() && is_name_char(b[i]) {
                    i += 1;
                }
                if i == lt + 1 {
                    return Err(syntax(
                        b,
                        lt,
                        "an element name after '<'",
                        show(&b[lt..(lt + 10).min(b.len())]),
                    ));
                }
                let name = String::from_utf8_lossy(&b[lt + 1..i]).into_owned();
                let mut attrs = Vec::new();
                let self_closing;
                loop {
                    while i < b.len() && b[i].is_ascii_whitespace() {
                        i += 1;
                    }
                    match b.get(i) {
                        None => return Err(unterminated(lt, &format!("start tag <{name}"), ">")),
                        Some(b'>') => {
                            self_closing = false;
                            i += 1;
                            break;
                        }
                        Some(b'/') => {
                            if b.get(i + 1) != Some(&b'>') {
                                return Err(syntax(
                                    b,
                                    i,
                                    "'/>'",
                                    show(&b[i..(i + 2).min(b.len())]),
                                ));
                            }
                            self_closing = true;
                            i += 2;
                            break;
                        }
                        Some(_) => {
                            let k0 = i;
                            while i < b.len() && is_name_char(b[i]) {
                                i += 1;
                            }
                            if i == k0 {
                                return Err(syntax(
                                    b,
                                    i,
                                    "an attribute name",
                                    show(&b[i..(i + 1).min(b.len())]),
                                ));
                            }
                            let key = String::from_utf8_lossy(&b[k0..i]).into_owned();
                            while i < b.len() && b[i].is_ascii_whitespace() {
                                i += 1;
                            }
                            if b.get(i) != Some(&b'=') {
                                return Err(syntax(
                                    b,
                                    i,
                                    format!("'=' after attribute {key}"),
                                    show(b.get(i..(i + 1).min(b.len())).unwrap_or(b"")),
                                ));
                            }
                            i += 1;
                            while i < b.len() && b[i].is_ascii_whitespace() {
                                i += 1;
                            }
                            let q = match b.get(i) {
                                Some(&q) if q == b'"' || q == b'\'' => q,
                                other => {
                                    return Err(syntax(
                                        b,
                                        i,
                                        format!("a quoted value for attribute {key}"),
                                        other
                                            .map(|c| show(&[*c]))
                                            .unwrap_or_else(|| "end of file".into()),
                                    ))
                                }
                            };
                            let v0 = i + 1;
                            let v1 = b[v0.min(b.len())..]
                                .iter()
                                .position(|&c| c == q)
                                .map(|p| p + v0)
                                .ok_or_else(|| {
                                    unterminated(i, &format!("value of attribute {key}"), "a quote")
                                })?;
                            let value = decode_entities(&String::from_utf8_lossy(&b[v0..v1]));
                            attrs.push((key, value));
                            i = v1 + 1;
                        }
                    }
                }
                let id = elems.len();
                elems.push(Elem {
                    name,
                    attrs,
                    children: Vec::new(),
                    text: Vec::new(),
                    pos: lt,
                });
                match stack.last() {
                    Some(&parent) => elems[parent].children.push(id),
                    None => {
                        if !roots.is_empty() {
                            return Err(syntax(
                                b,
                                lt,
                                "a single root element",
                                format!("<{}>", elems[id].name),
                            ));
                        }
                        roots.push(id)
                    }
                }
                pos = i;
                if elems[id].name == "AppendedData" && !self_closing {
                    // The rest may be raw bytes: stop parsing XML here.
                    let mut j = i;
                    while j < b.len() && b[j].is_ascii_whitespace() {
                        j += 1;
                    }
                    let encoding = elems[id].attr("encoding").unwrap_or("raw").to_owned();
                    if b.get(j) != Some(&b'_') {
                        return Err(syntax(
                            b,
                            j,
                            "'_' starting the appended data",
                            show(&b[j.min(b.len())..(j + 1).min(b.len())]),
                        ));
                    }
                    appended = Some((encoding, j + 1, lt));
                    stack.clear();
                    break;
                }
                if !self_closing {
                    stack.push(id);
                }
            }
        }
        if let Some(&top) = stack.last() {
            return Err(unterminated(
                elems[top].pos,
                &format!("<{}>", elems[top].name),
                &format!("</{}>", elems[top].name),
            ));
        }
        if roots.is_empty() {
            return Err(syntax(
                b,
                b.len(),
                "a root element <VTKFile>",
                "end of file",
            ));
        }
        Ok(Doc {
            elems,
            roots,
            appended,
        })
    }
}

mod vtu {
    use super::xml::Doc;
    use super::*;

    /// Streaming base64 decoder over `b[pos..]`, skipping ASCII whitespace; each 4-character
    /// group may end in its own padding.
    pub(super) struct B64<'a> {
        b: &'a [u8],
        pos: usize,
        buf: [u8; 3],
        nbuf: usize,
        ibuf: usize,
    }

    impl<'a> B64<'a> {
        pub(super) fn new(b: &'a [u8], pos: usize) -> Self {
            B64 {
                b,
                pos,
                buf: [0; 3],
                nbuf: 0,
                ibuf: 0,
            }
        }
    }

    fn b64_value(c: u8) -> Option<u8> {
        match c {
            b'A'..=b'Z' => Some(c - b'A'),
            b'a'..=b'z' => Some(c - b'a' + 26),
            b'0'..=b'9' => Some(c - b'0' + 52),
            b'+' => Some(62),
            b'/' => Some(63),
            _ => None,
        }
    }

    impl B64<'_> {
        /// Decodes the next group into `buf`; false at the end of the base64 text.
        fn refill(&mut self) -> Result<bool, String> {
            let mut q = [0u8; 4];
            let mut n = 0;
            while n < 4 {
                match self.b.get(self.pos) {
                    None => break,
                    Some(c) if c.is_ascii_whitespace() => self.pos += 1,
                    Some(&c) if c == b'=' || b64_value(c).is_some() => {
                        q[n] = c;
                        n += 1;
                        self.pos += 1;
                    }
                    Some(&c) => {
                        if n == 0 {
                            return Ok(false);
                        }
                        return Err(format!("invalid base64 character {}", show(&[c])));
                    }
                }
            }
            if n == 0 {
                return Ok(false);
            }
            if n == 1 {
                return Err("truncated base64 group".into());
            }
            let v: Vec<Option<u8>> = q[..n].iter().map(|&c| b64_value(c)).collect();
            let (a, bb) = match (v[0], v[1]) {
                (Some(a), Some(bb)) => (a, bb),
                _ => return Err("misplaced base64 padding".into()),
            };
            let c = if n > 2 { v[2] } else { None };
            let d = if n > 3 { v[3] } else { None };
            if n > 2 && c.is_none() && (n < 4 || q[3] != b'=') {
                return Err("misplaced base64 padding".into());
            }
            self.buf[0] = (a << 2) | (bb >> 4);
            self.nbuf = 1;
            if let Some(c) = c {
                self.buf[1] = (bb << 4) | (c >> 2);
                self.nbuf = 2;
                if let Some(d) = d {
                    self.buf[2] = (c << 6) | d;
                    self.nbuf = 3;
                }
            } else if n > 3 && d.is_some() {
                return Err("misplaced base64 padding".into());
            }
            self.ibuf = 0;
            Ok(true)
        }
    }

    /// Where array bytes come from.
    pub(super) enum Src<'a> {
        Raw { b: &'a [u8], pos: usize },
        B64(B64<'a>),
    }

    impl Src<'_> {
        pub(super) fn take(&mut self, n: usize) -> Result<Vec<u8>, String> {
            match self {
                Src::Raw { b, pos } => {
                    let avail = b.len() - (*pos).min(b.len());
                    if n > avail {
                        return Err(format!("needs {n} bytes, only {avail} left"));
                    }
                    let out = b[*pos..*pos + n].to_vec();
                    *pos += n;
                    Ok(out)
                }
                Src::B64(d) => {
                    let avail = (d.b.len() - d.pos.min(d.b.len())) / 4 * 3 + 3 + (d.nbuf - d.ibuf);
                    if n > avail {
                        return Err(format!(
                            "needs {n} bytes, at most {avail} left in the base64 text"
                        ));
                    }
                    let mut out = Vec::with_capacity(n);
                    while out.len() < n {
                        if d.ibuf == d.nbuf && !d.refill()? {
                            return Err(format!(
                                "base64 text ends after {} of {n} bytes",
                                out.len()
                            ));
                        }
                        let k = (d.nbuf - d.ibuf).min(n - out.len());
                        out.extend_from_slice(&d.buf[d.ibuf..d.ibuf + k]);
                        d.ibuf += k;
                    }
                    Ok(out)
                }
            }
        }
    }

    /// Shared settings of one document.
    struct Ctx<'a> {
        b: &'a [u8],
        /// Byte offsets of the newlines, for cheap [`Location`]s.
        newlines: Vec<usize>,
        doc: Doc,
        big_endian: bool,
        header: usize,
        compressed: bool,
    }

    /// Maximum zlib expansion ratio (deflate's theoretical limit is about 1032:1).
    const MAX_INFLATE_RATIO: usize = 1100;

    impl Ctx<'_> {
        fn attr(&self, e: usize, name: &str) -> Option<&str> {
            self.doc.elems.get(e).and_then(|el| el.attr(name))
        }

        fn loc(&self, e: usize) -> Location {
            let byte = self.doc.elems.get(e).map(|el| el.pos).unwrap_or(0);
            let line = 1 + self.newlines.partition_point(|&n| n < byte);
            Location { line, byte }
        }

        fn uint(&self, bytes: &[u8]) -> usize {
            let v = match num(
                bytes,
                if self.header == 4 {
                    Scalar::U32
                } else {
                    Scalar::U64
                },
                self.big_endian,
            ) {
                Num::U(v) => v,
                _ => 0,
            };
            usize::try_from(v).unwrap_or(usize::MAX)
        }

        /// Reads one binary block (header + data, possibly compressed) of `expected` bytes.
        fn block(
            &self,
            src: &mut Src,
            expected: usize,
            at: Location,
            what: &str,
        ) -> Result<Vec<u8>, VtkErrorKind> {
            let dec = |detail: String| VtkErrorKind::Decode {
                at,
                what: what.to_owned(),
                detail,
            };
            let hs = self.header;
            if !self.compressed {
                let n = self.uint(&src.take(hs).map_err(&dec)?);
                if n != expected {
                    return Err(VtkErrorKind::Count {
                        at,
                        what: format!("{what} byte count in the binary header"),
                        expected,
                        found: n,
                    });
                }
                return src.take(n).map_err(dec);
            }
            let nblocks = self.uint(&src.take(hs).map_err(&dec)?);
            let block_size = self.uint(&src.take(hs).map_err(&dec)?);
            let last_size = self.uint(&src.take(hs).map_err(&dec)?);
            let total = if nblocks == 0 {
                Some(0)
            } else {
                let last = if last_size == 0 {
                    block_size
                } else {
                    last_size
                };
                block_size
                    .checked_mul(nblocks - 1)
                    .and_then(|t| t.checked_add(last))
            };
            if last_size > block_size {
                return Err(dec(format!(
                    "last block size {last_size} exceeds the block size {block_size}"
                )));
            }
            if total != Some(expected) {
                return Err(VtkErrorKind::Count {
                    at,
                    what: format!("{what} uncompressed byte count in the compression header"),
                    expected,
                    found: total.unwrap_or(usize::MAX),
                });
            }
            let sizes_bytes = nblocks
                .checked_mul(hs)
                .ok_or_else(|| dec(format!("{nblocks} blocks")))?;
            let sizes = src.take(sizes_bytes).map_err(&dec)?;
            // `expected` comes from the file's counts: do not trust it for the allocation.
            let mut out = Vec::with_capacity(expected.min(1 << 20));
            for (i, c) in sizes.chunks_exact(hs).enumerate() {
                let csize = self.uint(c);
                let want = if i + 1 == nblocks && last_size != 0 {
                    last_size
                } else {
                    block_size
                };
                if want > csize.saturating_mul(MAX_INFLATE_RATIO).saturating_add(64) {
                    return Err(dec(format!(
                        "block {i}: {csize} compressed bytes cannot inflate to {want}"
                    )));
                }
                let data = src.take(csize).map_err(&dec)?;
                let before = out.len();
                flate2::read::ZlibDecoder::new(data.as_slice())
                    .take(want as u64 + 1)
                    .read_to_end(&mut out)
                    .map_err(|e| dec(format!("zlib block {i}: {e}")))?;
                if out.len() - before != want {
                    return Err(dec(format!(
                        "zlib block {i} inflates to {} bytes, expected {want}",
                        out.len() - before
                    )));
                }
            }
            Ok(out)
        }

        /// The raw elements of DataArray `e`: `count` values of its type.
        fn payload(
            &self,
            e: usize,
            count: usize,
            what: &str,
        ) -> Result<(Scalar, Payload), VtkErrorKind> {
            let at = self.loc(e);
            let tyname = self.attr(e, "type").unwrap_or("");
            let ty = Scalar::from_vtu(tyname).ok_or_else(|| VtkErrorKind::Unsupported {
                at,
                what: format!("data type of {what}"),
                value: tyname.to_owned(),
            })?;
            let format = self.attr(e, "format").unwrap_or("");
            let el = &self.doc.elems[e];
            match format {
                "ascii" => {
                    let mut toks = Vec::with_capacity(count.min(self.b.len() / 2 + 1));
                    for &(s, t) in &el.text {
                        let text = self.b.get(s..t).unwrap_or(b"");
                        let mut i = 0;
                        while i < text.len() {
                            while i < text.len() && text[i].is_ascii_whitespace() {
                                i += 1;
                            }
                            let j0 = i;
                            while i < text.len() && !text[i].is_ascii_whitespace() {
                                i += 1;
                            }
                            if i > j0 {
                                if toks.len() == count {
                                    return Err(VtkErrorKind::Count {
                                        at,
                                        what: format!("{what} values"),
                                        expected: count,
                                        found: count + 1,
                                    });
                                }
                                toks.push((s + j0, s + i));
                            }
                        }
                    }
                    if toks.len() != count {
                        return Err(VtkErrorKind::Count {
                            at,
                            what: format!("{what} values"),
                            expected: count,
                            found: toks.len(),
                        });
                    }
                    Ok((ty, Payload::Ascii(toks)))
                }
                "binary" | "appended" => {
                    let expected =
                        count
                            .checked_mul(ty.size())
                            .ok_or_else(|| VtkErrorKind::Count {
                                at,
                                what: format!("{what} values"),
                                expected: usize::MAX,
                                found: 0,
                            })?;
                    let text: Vec<u8>;
                    let mut src = if format == "binary" {
                        text = el
                            .text
                            .iter()
                            .flat_map(|&(s, t)| self.b.get(s..t).unwrap_or(b"").iter().copied())
                            .filter(|c| !c.is_ascii_whitespace())
                            .collect();
                        Src::B64(B64::new(&text, 0))
                    } else {
                        let (enc, start, _) = self.doc.appended.as_ref().ok_or_else(|| {
                            syntax(
                                self.b,
                                el.pos,
                                "an <AppendedData> section for format=\"appended\"",
                                "none",
                            )
                        })?;
                        let off_s = self.attr(e, "offset").unwrap_or("");
                        let off = off_s.trim().parse::<usize>().map_err(|_| {
                            syntax(
                                self.b,
                                el.pos,
                                format!("an offset=\"N\" attribute on {what}"),
                                format!("'{off_s}'"),
                            )
                        })?;
                        let p = start
                            .checked_add(off)
                            .filter(|&p| p <= self.b.len())
                            .ok_or_else(|| VtkErrorKind::Count {
                                at,
                                what: format!("{what}: appended offset (past the end of the file)"),
                                expected: self.b.len().saturating_sub(*start),
                                found: off,
                            })?;
                        match enc.as_str() {
                            "raw" => Src::Raw { b: self.b, pos: p },
                            "base64" => Src::B64(B64::new(self.b, p)),
                            other => {
                                return Err(VtkErrorKind::Unsupported {
                                    at,
                                    what: "AppendedData encoding".into(),
                                    value: other.to_owned(),
                                })
                            }
                        }
                    };
                    let bytes = self.block(&mut src, expected, at, what)?;
                    Ok((ty, Payload::Bin(bytes)))
                }
                other => Err(VtkErrorKind::Unsupported {
                    at,
                    what: format!("format of {what}"),
                    value: other.to_owned(),
                }),
            }
        }

        fn ints(&self, e: usize, count: usize, what: &str) -> Result<Vec<i64>, VtkErrorKind> {
            let at = self.loc(e);
            match self.payload(e, count, what)? {
                (ty, Payload::Bin(bytes)) => decode_ints(&bytes, ty, self.big_endian, || at, what),
                (ty, Payload::Ascii(toks)) => {
                    if !ty.is_int() {
                        return Err(VtkErrorKind::Syntax {
                            at,
                            expected: format!("{what}: an integer type"),
                            found: format!("{ty:?}"),
                        });
                    }
                    toks.iter()
                        .map(|&(s, t)| {
                            let tok = self.b.get(s..t).unwrap_or(b"");
                            std::str::from_utf8(tok)
                                .ok()
                                .and_then(|x| x.parse::<i64>().ok())
                                .ok_or_else(|| {
                                    syntax(self.b, s, format!("an integer ({what})"), show(tok))
                                })
                        })
                        .collect()
                }
            }
        }

        fn floats(
            &self,
            e: usize,
            count: usize,
            what: &str,
        ) -> Result<(Vec<f64>, bool), VtkErrorKind> {
            match self.payload(e, count, what)? {
                (ty, Payload::Bin(bytes)) => {
                    Ok((decode_floats(&bytes, ty, self.big_endian), ty.is_int()))
                }
                (ty, Payload::Ascii(toks)) => {
                    let v = toks
                        .iter()
                        .map(|&(s, t)| {
                            let tok = self.b.get(s..t).unwrap_or(b"");
                            std::str::from_utf8(tok)
                                .ok()
                                .and_then(|x| x.parse::<f64>().ok())
                                .ok_or_else(|| {
                                    syntax(self.b, s, format!("a number ({what})"), show(tok))
                                })
                        })
                        .collect::<Result<Vec<f64>, _>>()?;
                    Ok((v, ty.is_int()))
                }
            }
        }

        fn usize_attr(
            &self,
            e: usize,
            name: &str,
            default: Option<usize>,
        ) -> Result<usize, VtkErrorKind> {
            match (self.attr(e, name), default) {
                (None, Some(d)) => Ok(d),
                (v, _) => v
                    .and_then(|s| s.trim().parse::<usize>().ok())
                    .ok_or_else(|| {
                        let el_name = self.doc.elems.get(e).map(|x| x.name.as_str()).unwrap_or("");
                        syntax(
                            self.b,
                            self.doc.elems.get(e).map(|x| x.pos).unwrap_or(0),
                            format!("a non-negative integer attribute {name}=\"N\" on <{el_name}>"),
                            v.map(|s| format!("'{s}'")).unwrap_or_else(|| "none".into()),
                        )
                    }),
            }
        }

        /// The numeric `DataArray`s under `parent`, `n` tuples each (`None`: per `NumberOfTuples`).
        fn data_arrays(
            &self,
            parent: usize,
            n: Option<usize>,
            what: &str,
        ) -> Result<Vec<Array>, VtkErrorKind> {
            let mut out = Vec::new();
            for e in self.doc.children(parent, "DataArray") {
                let ty = self.attr(e, "type").unwrap_or("");
                if Scalar::from_vtu(ty).is_none() && (ty == "String" || ty == "Bit") {
                    continue;
                }
                let name = self.attr(e, "Name").unwrap_or("").to_owned();
                let ncomp = self.usize_attr(e, "NumberOfComponents", Some(1))?;
                let n = match n {
                    Some(n) => n,
                    None => self.usize_attr(e, "NumberOfTuples", None)?,
                };
                let count = n.checked_mul(ncomp).ok_or_else(|| {
                    syntax(
                        self.b,
                        self.doc.elems[e].pos,
                        "a sane NumberOfComponents",
                        ncomp.to_string(),
                    )
                })?;
                let (values, integer) = self.floats(e, count, &format!("{what} array '{name}'"))?;
                out.push(Array {
                    name,
                    ncomp,
                    values,
                    integer,
                });
            }
            Ok(out)
        }

        fn named_array(&self, parent: usize, name: &str) -> Result<usize, VtkErrorKind> {
            self.doc
                .children(parent, "DataArray")
                .find(|&e| self.attr(e, "Name") == Some(name))
                .ok_or_else(|| {
                    syntax(
                        self.b,
                        self.doc.elems[parent].pos,
                        format!("a DataArray Name=\"{name}\" in <Cells>"),
                        "none",
                    )
                })
        }
    }

    enum Payload {
        Ascii(Vec<(usize, usize)>),
        Bin(Vec<u8>),
    }

    /// Appends the arrays of a later piece to those of the earlier ones (matched by name).
    fn merge_arrays(
        acc: &mut Vec<Array>,
        new: Vec<Array>,
        first: bool,
        b: &[u8],
        at: usize,
    ) -> Result<(), VtkErrorKind> {
        if first {
            *acc = new;
            return Ok(());
        }
        if new.len() != acc.len() {
            return Err(syntax(
                b,
                at,
                format!("the same {} data arrays in every Piece", acc.len()),
                new.len().to_string(),
            ));
        }
        for (a, n) in acc.iter_mut().zip(new) {
            if a.name != n.name || a.ncomp != n.ncomp {
                return Err(syntax(
                    b,
                    at,
                    format!(
                        "array '{}' ({} components) as in the first Piece",
                        a.name, a.ncomp
                    ),
                    format!("'{}' ({} components)", n.name, n.ncomp),
                ));
            }
            a.values.extend(n.values);
            a.integer &= n.integer;
        }
        Ok(())
    }

    pub(super) fn parse(b: &[u8]) -> Result<Grid, VtkErrorKind> {
        let doc = xml::parse(b)?;
        let root = doc.roots[0];
        let rel = &doc.elems[root];
        if rel.name != "VTKFile" {
            return Err(syntax(
                b,
                rel.pos,
                "root element <VTKFile>",
                format!("<{}>", rel.name),
            ));
        }
        let at = Location::of(b, rel.pos);
        let unsupported = |what: &str, value: &str| VtkErrorKind::Unsupported {
            at,
            what: what.to_owned(),
            value: value.to_owned(),
        };
        match rel.attr("type") {
            Some("UnstructuredGrid") => {}
            other => return Err(unsupported("VTKFile type", other.unwrap_or("(none)"))),
        }
        let big_endian = match rel.attr("byte_order") {
            None | Some("LittleEndian") => false,
            Some("BigEndian") => true,
            Some(o) => return Err(unsupported("byte_order", o)),
        };
        let header = match rel.attr("header_type") {
            None | Some("UInt32") => 4,
            Some("UInt64") => 8,
            Some(o) => return Err(unsupported("header_type", o)),
        };
        let compressed = match rel.attr("compressor") {
            None | Some("") => false,
            Some("vtkZLibDataCompressor") => true,
            Some(o) => return Err(unsupported("compressor", o)),
        };
        let ctx = Ctx {
            b,
            newlines: b
                .iter()
                .enumerate()
                .filter(|(_, &c)| c == b'\n')
                .map(|(i, _)| i)
                .collect(),
            doc,
            big_endian,
            header,
            compressed,
        };
        let doc = &ctx.doc;
        let ug = doc.child(root, "UnstructuredGrid").ok_or_else(|| {
            syntax(
                b,
                rel_pos(doc, root),
                "an <UnstructuredGrid> element",
                "none",
            )
        })?;
        let mut g = Grid::default();
        if let Some(fd) = doc.child(ug, "FieldData") {
            g.field_arrays = ctx.data_arrays(fd, None, "field")?;
        }
        let mut first = true;
        for piece in doc.children(ug, "Piece") {
            let pat = rel_pos(doc, piece);
            let np = ctx.usize_attr(piece, "NumberOfPoints", None)?;
            let nc = ctx.usize_attr(piece, "NumberOfCells", None)?;
            let base = g.points.len();

            // Points.
            let pts = doc.child(piece, "Points");
            let points: Vec<[f64; 3]> = match pts.and_then(|p| doc.child(p, "DataArray")) {
                Some(e) => {
                    let ncomp = ctx.usize_attr(e, "NumberOfComponents", Some(1))?;
                    if ncomp != 3 {
                        return Err(syntax(
                            b,
                            rel_pos(doc, e),
                            "NumberOfComponents=\"3\" for Points",
                            ncomp.to_string(),
                        ));
                    }
                    let count = np
                        .checked_mul(3)
                        .ok_or_else(|| syntax(b, pat, "a sane NumberOfPoints", np.to_string()))?;
                    let (v, _) = ctx.floats(e, count, "Points")?;
                    v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
                }
                None if np == 0 => Vec::new(),
                None => return Err(syntax(b, pat, "<Points> with a DataArray", "none")),
            };

            // Cells.
            let (conn, ranges, types) = match doc.child(piece, "Cells") {
                Some(cells) => {
                    let eo = ctx.named_array(cells, "offsets")?;
                    let offsets = ctx.ints(eo, nc, "offsets")?;
                    let total = offsets.last().copied().unwrap_or(0);
                    let total = usize::try_from(total).map_err(|_| {
                        syntax(
                            b,
                            rel_pos(doc, eo),
                            "a non-negative last offset",
                            total.to_string(),
                        )
                    })?;
                    let ec = ctx.named_array(cells, "connectivity")?;
                    let conn = ctx.ints(ec, total, "connectivity")?;
                    let ranges = ranges_from_offsets(&offsets, conn.len(), false, ctx.loc(eo))?;
                    let et = ctx.named_array(cells, "types")?;
                    let types = ctx.ints(et, nc, "types")?;
                    if g.conn_at.is_none() {
                        g.conn_at = Some(ctx.loc(ec));
                        g.types_at = Some(ctx.loc(et));
                    }
                    (conn, ranges, types)
                }
                None if nc == 0 => (Vec::new(), Vec::new(), Vec::new()),
                None => return Err(syntax(b, pat, "a <Cells> element", "none")),
            };

            let pd = match doc.child(piece, "PointData") {
                Some(e) => ctx.data_arrays(e, Some(np), "point")?,
                None => Vec::new(),
            };
            let cd = match doc.child(piece, "CellData") {
                Some(e) => ctx.data_arrays(e, Some(nc), "cell")?,
                None => Vec::new(),
            };
            merge_arrays(&mut g.point_arrays, pd, first, b, pat)?;
            merge_arrays(&mut g.cell_arrays, cd, first, b, pat)?;
            first = false;

            let shift = base as i64;
            let cbase = g.conn.len();
            g.points.extend(points);
            g.conn.extend(
                conn.iter()
                    .map(|&v| if v >= 0 { v.saturating_add(shift) } else { v }),
            );
            g.ranges
                .extend(ranges.iter().map(|&(s, e)| (s + cbase, e + cbase)));
            g.types.extend(types);
        }
        Ok(g)
    }

    fn rel_pos(doc: &Doc, e: usize) -> usize {
        doc.elems.get(e).map(|x| x.pos).unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LEGACY_42: &str =
        "# vtk DataFile Version 4.2\nunit tets\nASCII\nDATASET UNSTRUCTURED_GRID\n\
POINTS 5 double\n0 0 0 1 0 0 0 1 0\n0 0 1 1 1 1\n\
CELLS 3 14\n4 0 1 2 3\n4 4 1 2 3\n3 0 2 1\n\
CELL_TYPES 3\n10\n10\n5\n\
CELL_DATA 3\nSCALARS material int 1\nLOOKUP_TABLE default\n7 3 7\n\
POINT_DATA 5\nVECTORS disp float\n0 0 0 1 1 1 2 2 2 3 3 3 4 4 4\n";

    #[test]
    fn legacy_42_ascii() {
        let m = read_legacy_vtk(LEGACY_42.as_bytes()).expect("valid");
        assert_eq!(m.mesh.n_nodes(), 5);
        assert_eq!(m.mesh.n_tets(), 2);
        // Tet 1 [4,1,2,3] is inverted and gets fixed.
        assert_eq!(m.mesh.tets[1], [4, 1, 3, 2]);
        assert_eq!(m.mesh.regions, vec!["region_3", "region_7"]);
        assert_eq!(m.mesh.tet_region, vec![1, 0]);
        assert_eq!(m.region_array.as_deref(), Some("material"));
        assert_eq!(m.mesh.facet_sets["surface"], vec![[0, 2, 1]]);
        assert_eq!(m.skipped_cells.get(&5), Some(&1));
        assert_eq!(m.point_data[0].0, "disp");
        assert_eq!(m.point_data[0].1, 3);
        assert_eq!(m.point_data[0].2[14], 4.0);
        assert_eq!(m.cell_data[0].2, vec![7.0, 3.0]);
    }

    #[test]
    fn legacy_errors_have_lines() {
        let bad = LEGACY_42.replace("4 4 1 2 3", "4 4 1 x 3");
        let err = read_legacy_vtk(bad.as_bytes()).unwrap_err();
        match &err.kind {
            VtkErrorKind::Syntax { at, found, .. } => {
                assert_eq!(at.line, 10);
                assert_eq!(found, "'x'");
            }
            other => panic!("unexpected {other:?}"),
        }
        let bad = LEGACY_42.replace("4 4 1 2 3", "4 4 1 2 9");
        assert!(matches!(
            read_legacy_vtk(bad.as_bytes()).unwrap_err().kind,
            VtkErrorKind::PointIdOutOfRange {
                cell: 1,
                id: 9,
                n_points: 5,
                ..
            }
        ));
        let bad = LEGACY_42.replace("10\n10\n5", "10\n12\n5");
        assert!(matches!(
            read_legacy_vtk(bad.as_bytes()).unwrap_err().kind,
            VtkErrorKind::UnsupportedCellType {
                cell: 1,
                cell_type: 12,
                ..
            }
        ));
        let bad = LEGACY_42.replace("10\n10\n5", "10\n99\n5");
        assert!(matches!(
            read_legacy_vtk(bad.as_bytes()).unwrap_err().kind,
            VtkErrorKind::UnknownCellType {
                cell: 1,
                cell_type: 99,
                ..
            }
        ));
        let bad = &LEGACY_42[..LEGACY_42.len() - 20];
        assert!(matches!(
            read_legacy_vtk(bad.as_bytes()).unwrap_err().kind,
            VtkErrorKind::Count { expected: 15, .. }
        ));
    }

    #[test]
    fn legacy_attribute_kinds() {
        let text = LEGACY_42.replace(
            "POINT_DATA 5\n",
            "POINT_DATA 5\nCOLOR_SCALARS rgb 3\n0 0 0 1 1 1 0 0 0 1 1 1 0.5 0.5 0.5\n\
             LOOKUP_TABLE mine 2\n0 0 0 1 1 1 1 1\n\
             TEXTURE_COORDINATES uv 2 float\n0 0 1 0 0 1 0 0 1 1\n\
             NORMALS n float\n0 0 1 0 0 1 0 0 1 0 0 1 0 0 1\n\
             TENSORS6 s6 double\n1 2 3 4 5 6 1 2 3 4 5 6 1 2 3 4 5 6 1 2 3 4 5 6 1 2 3 4 5 6\n\
             FIELD f 1\nmy%20array 2 5 int\n1 2 3 4 5 6 7 8 9 10\n",
        );
        let m = read_legacy_vtk(text.as_bytes()).expect("valid");
        let names: Vec<(&str, usize, usize)> = m
            .point_data
            .iter()
            .map(|(n, c, v)| (n.as_str(), *c, v.len()))
            .collect();
        assert_eq!(
            names,
            vec![
                ("rgb", 3, 15),
                ("uv", 2, 10),
                ("n", 3, 15),
                ("s6", 6, 30),
                ("my array", 2, 10),
                ("disp", 3, 15)
            ]
        );
        // A FIELD array with the wrong tuple count is a count error.
        let bad = text.replace("my%20array 2 5 int", "my%20array 2 4 int");
        assert!(matches!(
            read_legacy_vtk(bad.as_bytes()).unwrap_err().kind,
            VtkErrorKind::Count {
                expected: 5,
                found: 4,
                ..
            }
        ));
    }

    #[test]
    fn base64_groups_with_inner_padding() {
        // "ab" encoded alone ("YWI=") followed by "cd" ("Y2Q=").
        let text = b"YWI= Y2Q=";
        let mut s = Src::B64(vtu_b64(text));
        assert_eq!(s.take(4).unwrap(), b"abcd");
        assert!(s.take(1).is_err());
    }

    fn vtu_b64(text: &[u8]) -> vtu::B64<'_> {
        vtu::B64::new(text, 0)
    }

    use vtu::Src;
}
