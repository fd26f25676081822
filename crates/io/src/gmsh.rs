//! Gmsh `.msh` meshes: a reader for format 4.1 (ASCII and binary) and 2.2 (ASCII, also 2.0 and
//! 2.1), and a writer for 4.1 ASCII.
//!
//! # What is read
//!
//! * **Tetrahedra**: element type 4 (4-node tet) and type 11 (10-node tet). Of a 10-node tet
//!   only the 4 corner nodes (Gmsh lists them first) are kept; its edge nodes, used by no
//!   corner, are then dropped with every other node that no tet uses (see below). Any other
//!   3-D element type (hexahedra, prisms, pyramids, higher-order tets) is an
//!   [`MshError::Unsupported`] error; an element type Gmsh does not define is
//!   [`MshError::UnknownElementType`].
//! * **Physical volumes** become regions, ordered by ascending physical tag. A region is named
//!   from `$PhysicalNames`, else `volume_<tag>`; physical volumes sharing a name are merged.
//!   Tets in no physical volume form a last region `"tissue"`. In format 4.1 a tet belongs to the
//!   physical groups of its volume entity (`$Entities`); if there are several, the first is
//!   used. In 2.x the first element tag is the physical tag (0 = none), and an element in
//!   several physical groups is listed once per group: a tet repeating the corners of an
//!   earlier one is skipped (it stays in the first group's region), while repeated triangles
//!   and points go to each group's set.
//! * **Physical surfaces** become facet sets of their triangles (type 2, and the corners of
//!   6-node triangles, type 9), named from `$PhysicalNames`, else `surface_<tag>`, and a node
//!   set of the same name (sorted node ids of those triangles). A facet set must consist of
//!   boundary faces of the tet mesh (see [`Mesh::validate`]); a physical surface with an
//!   interior triangle (e.g. an interface between two volumes) keeps its node set but its facet
//!   set is dropped and listed in [`MeshReadReport::dropped_facet_sets`].
//! * **Physical points** (type 15) become one-node node sets named from `$PhysicalNames`, else
//!   `point_<tag>`, and landmarks at the node's coordinates (a physical point group with several
//!   nodes gives a node set but no landmark).
//! * Lines, quadrangles and elements of lower dimension in no physical group are ignored
//!   (counted in [`MeshReadReport::ignored_elements`]). Physical curves are ignored.
//! * Node tags may be any non-contiguous positive numbers: nodes are numbered 0, 1, ... in the
//!   order the file lists them, after which nodes used by no tet are removed (keeping the order
//!   of the rest). Element tags are not used; tets keep their file order.
//!
//! After building, negatively oriented tets are repaired ([`Mesh::fix_orientation`], counted
//! in [`MeshReadReport::reoriented_tets`]), facet sets are oriented outward
//! ([`Mesh::orient_facet_sets_outward`]) and the mesh is validated ([`Mesh::validate`]; its
//! warnings are logged with `tracing` and returned in the report).
//!
//! Sections other than `$MeshFormat`, `$PhysicalNames`, `$Entities`, `$Nodes` and `$Elements`
//! are skipped, except `$PartitionedEntities` (partitioned meshes are not supported: re-save the
//! mesh unpartitioned) and binary 2.2 files, both [`MshError::Unsupported`].
//!
//! # Errors
//!
//! The reader never panics on malformed input. Every error but [`MshError::Io`] and
//! [`MshError::Invalid`] carries a [`Location`]: the 1-based line of the offending token in an
//! ASCII file, the byte offset of the offending value in a binary one, plus what was expected
//! and what was found. Errors from [`read_msh_file`] also carry the path.
//!
//! # Writing
//!
//! [`write_msh41`] writes ASCII 4.1 with `$PhysicalNames` for regions (dimension 3, physical
//! tag = region index + 1), facet sets (dimension 2) and node sets (dimension 0: a physical
//! point group with one point entity per node), one entity per physical group otherwise. Nodes
//! are written with tags 1..n in order, in Rust's shortest round-trip float representation, so
//! [`read_msh`] gives back the nodes bit for bit, the tets in order, the regions, the facet
//! sets (in order, as triangles) and the node sets (a one-node set also as a landmark at that
//! node). What `.msh` cannot carry is lost: a node set named like a facet set comes back as
//! the sorted node ids of its triangles; landmarks that are not one-node node sets are
//! dropped; a `"` in a name is written as `'`.

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::diagnostics::{quoted_path_prefix, show_escaped};
use crate::mesh_read::finish_mesh;
pub use crate::mesh_read::MeshReadReport;
use mammasim_fe::mesh::{Mesh, MeshError};

/// Where in the input an error was found: a line (ASCII files) or a byte offset (binary ones).
pub use crate::diagnostics::LineOrByte as Location;

/// Error reading a Gmsh mesh.
#[derive(Debug, thiserror::Error)]
pub enum MshError {
    #[error("cannot read mesh file '{}': {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Malformed or truncated input, a wrong count, a duplicate node tag, a non-finite
    /// coordinate.
    #[error("{}{at}: expected {expected}, found {found}", quoted_path_prefix(.path))]
    Syntax {
        path: Option<PathBuf>,
        at: Location,
        expected: String,
        found: String,
    },
    #[error(
        "{}{at}: expected a Gmsh element type, found unknown type {element_type}",
        quoted_path_prefix(.path)
    )]
    UnknownElementType {
        path: Option<PathBuf>,
        at: Location,
        element_type: i64,
    },
    /// An element references a node tag that `$Nodes` does not define.
    #[error(
        "{}{at}: expected a node tag defined in $Nodes, found undefined node tag {tag}",
        quoted_path_prefix(.path)
    )]
    UndefinedNode {
        path: Option<PathBuf>,
        at: Location,
        tag: u64,
    },
    /// Valid Gmsh that this reader does not handle (format 4.0, binary 2.2, hexahedra, ...).
    #[error("{}{at}: unsupported: {what}", quoted_path_prefix(.path))]
    Unsupported {
        path: Option<PathBuf>,
        at: Location,
        what: String,
    },
    /// The file parsed but the mesh failed [`Mesh::validate`].
    #[error("{}invalid mesh: {source}", quoted_path_prefix(.path))]
    Invalid {
        path: Option<PathBuf>,
        #[source]
        source: MeshError,
    },
}

impl MshError {
    /// Where the error was found, if it is a parse error.
    pub fn location(&self) -> Option<Location> {
        match self {
            MshError::Syntax { at, .. }
            | MshError::UnknownElementType { at, .. }
            | MshError::UndefinedNode { at, .. }
            | MshError::Unsupported { at, .. } => Some(*at),
            MshError::Io { .. } | MshError::Invalid { .. } => None,
        }
    }

    /// The file the error is about, when read with [`read_msh_file`].
    pub fn path(&self) -> Option<&Path> {
        match self {
            MshError::Io { path, .. } => Some(path),
            MshError::Syntax { path, .. }
            | MshError::UnknownElementType { path, .. }
            | MshError::UndefinedNode { path, .. }
            | MshError::Unsupported { path, .. }
            | MshError::Invalid { path, .. } => path.as_deref(),
        }
    }

    fn with_path(mut self, p: &Path) -> Self {
        match &mut self {
            MshError::Io { .. } => {}
            MshError::Syntax { path, .. }
            | MshError::UnknownElementType { path, .. }
            | MshError::UndefinedNode { path, .. }
            | MshError::Unsupported { path, .. }
            | MshError::Invalid { path, .. } => *path = Some(p.to_owned()),
        }
        self
    }
}

const EOF: &str = "end of file";

/// A read position in the file. Section headers, `$PhysicalNames` and ASCII payloads are read
/// as whitespace-separated tokens; binary payloads as raw values.
struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    /// 1-based line of `pos` (meaningful while reading text).
    line: usize,
    /// Binary file: payloads are raw values and locations are byte offsets.
    binary: bool,
    big_endian: bool,
    /// Bytes of a binary `size_t` (4 or 8).
    size_t: usize,
}

impl<'a> Cursor<'a> {
    fn new(data: &'a [u8]) -> Self {
        Cursor {
            data,
            pos: 0,
            line: 1,
            binary: false,
            big_endian: false,
            size_t: 8,
        }
    }

    fn at(&self) -> Location {
        if self.binary {
            Location::Byte(self.pos)
        } else {
            Location::Line(self.line)
        }
    }

    fn eof(&self) -> bool {
        self.pos >= self.data.len()
    }

    fn skip_ws(&mut self) {
        while let Some(&b) = self.data.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
    }

    /// The next whitespace-separated token and where it starts.
    fn token(&mut self, expected: &str) -> Result<(&'a [u8], Location), MshError> {
        self.skip_ws();
        let at = self.at();
        let start = self.pos;
        while let Some(&b) = self.data.get(self.pos) {
            if b.is_ascii_whitespace() {
                break;
            }
            self.pos += 1;
        }
        match self.data.get(start..self.pos) {
            Some(tok) if !tok.is_empty() => Ok((tok, at)),
            _ => Err(syntax(at, expected, EOF)),
        }
    }

    /// A token parsed as `T` (always text, even in a binary file).
    fn text<T: std::str::FromStr>(&mut self, expected: &str) -> Result<(T, Location), MshError> {
        let (tok, at) = self.token(expected)?;
        match std::str::from_utf8(tok).ok().and_then(|s| s.parse().ok()) {
            Some(v) => Ok((v, at)),
            None => Err(syntax(at, expected, show_escaped(tok))),
        }
    }

    /// Expects the exact token `word`.
    fn keyword(&mut self, word: &str) -> Result<(), MshError> {
        let (tok, at) = self.token(word)?;
        if tok == word.as_bytes() {
            Ok(())
        } else {
            Err(syntax(at, word, show_escaped(tok)))
        }
    }

    /// Moves past the next newline (the start of a binary payload).
    fn next_line(&mut self) {
        while let Some(&b) = self.data.get(self.pos) {
            self.pos += 1;
            if b == b'\n' {
                self.line += 1;
                break;
            }
        }
    }

    /// The rest of the current line (without the newline, which is consumed).
    fn rest_of_line(&mut self) -> &'a [u8] {
        let start = self.pos;
        while let Some(&b) = self.data.get(self.pos) {
            if b == b'\n' {
                break;
            }
            self.pos += 1;
        }
        let rest = self.data.get(start..self.pos).unwrap_or_default();
        self.next_line();
        rest
    }

    fn bytes(&mut self, n: usize, expected: &str) -> Result<(&'a [u8], Location), MshError> {
        let at = self.at();
        let end = self.pos.checked_add(n);
        match end.and_then(|e| self.data.get(self.pos..e)) {
            Some(b) => {
                self.pos += n;
                Ok((b, at))
            }
            None => Err(syntax(
                at,
                expected,
                format!(
                    "end of file ({} of {n} bytes left)",
                    self.data.len().saturating_sub(self.pos)
                ),
            )),
        }
    }

    fn raw_uint(&mut self, n: usize, expected: &str) -> Result<(u64, Location), MshError> {
        let (b, at) = self.bytes(n, expected)?;
        let mut v: u64 = 0;
        if self.big_endian {
            for &x in b {
                v = (v << 8) | u64::from(x);
            }
        } else {
            for &x in b.iter().rev() {
                v = (v << 8) | u64::from(x);
            }
        }
        Ok((v, at))
    }

    /// A count or tag: text, or a binary `size_t`.
    fn size(&mut self, expected: &str) -> Result<(u64, Location), MshError> {
        if self.binary {
            self.raw_uint(self.size_t, expected)
        } else {
            self.text(expected)
        }
    }

    /// An `int`: text, or a binary 4-byte int.
    fn int(&mut self, expected: &str) -> Result<(i64, Location), MshError> {
        if self.binary {
            let (v, at) = self.raw_uint(4, expected)?;
            Ok((i64::from(v as u32 as i32), at))
        } else {
            self.text(expected)
        }
    }

    /// A `double`: text, or a binary 8-byte float. Any value, NaN included.
    fn real(&mut self, expected: &str) -> Result<(f64, Location), MshError> {
        if self.binary {
            let (v, at) = self.raw_uint(8, expected)?;
            Ok((f64::from_bits(v), at))
        } else {
            self.text(expected)
        }
    }

    /// A finite coordinate.
    fn coord(&mut self, expected: &str) -> Result<f64, MshError> {
        let (v, at) = self.real(expected)?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(syntax(at, &format!("a finite {expected}"), format!("{v}")))
        }
    }

    /// An entity dimension 0..=3.
    fn dim(&mut self) -> Result<i64, MshError> {
        let (d, at) = self.int("entity dimension 0-3")?;
        if (0..=3).contains(&d) {
            Ok(d)
        } else {
            Err(syntax(at, "entity dimension 0-3", d.to_string()))
        }
    }

    /// Expects `$End<name>`.
    fn end(&mut self, name: &str) -> Result<(), MshError> {
        self.keyword(&format!("$End{name}"))
    }

    /// Skips an unknown section up to and including `$End<name>`.
    fn skip_section(&mut self, name: &[u8], at: Location) -> Result<(), MshError> {
        let mut pat = b"$End".to_vec();
        pat.extend_from_slice(name);
        let rest = self.data.get(self.pos..).unwrap_or_default();
        match rest.windows(pat.len()).position(|w| w == pat.as_slice()) {
            Some(k) => {
                let skipped = rest.get(..k).unwrap_or_default();
                self.line += skipped.iter().filter(|&&b| b == b'\n').count();
                self.pos += k + pat.len();
                Ok(())
            }
            None => Err(syntax(
                at,
                &format!("a section closed by {}", String::from_utf8_lossy(&pat)),
                EOF,
            )),
        }
    }
}

fn syntax(at: Location, expected: &str, found: impl Into<String>) -> MshError {
    MshError::Syntax {
        path: None,
        at,
        expected: expected.to_owned(),
        found: found.into(),
    }
}

fn unsupported(at: Location, what: impl Into<String>) -> MshError {
    MshError::Unsupported {
        path: None,
        at,
        what: what.into(),
    }
}

/// Number of nodes and dimension of the Gmsh element types (as in the Gmsh reference manual).
fn element_info(t: i64) -> Option<(usize, u8)> {
    Some(match t {
        1 => (2, 1),
        2 => (3, 2),
        3 => (4, 2),
        4 => (4, 3),
        5 => (8, 3),
        6 => (6, 3),
        7 => (5, 3),
        8 => (3, 1),
        9 => (6, 2),
        10 => (9, 2),
        11 => (10, 3),
        12 => (27, 3),
        13 => (18, 3),
        14 => (14, 3),
        15 => (1, 0),
        16 => (8, 2),
        17 => (20, 3),
        18 => (15, 3),
        19 => (13, 3),
        20 => (9, 2),
        21 => (10, 2),
        22 => (12, 2),
        23 => (15, 2),
        24 => (15, 2),
        25 => (21, 2),
        26 => (4, 1),
        27 => (5, 1),
        28 => (6, 1),
        29 => (20, 3),
        30 => (35, 3),
        31 => (56, 3),
        92 => (64, 3),
        93 => (125, 3),
        _ => return None,
    })
}

/// How an element type is used.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Tet { quadratic: bool },
    Triangle,
    Point,
    Ignored,
}

/// Looks up an element type: its node count and use. Errors for unknown and unsupported 3-D
/// types.
fn classify(t: i64, at: Location) -> Result<(usize, Kind), MshError> {
    let Some((n, dim)) = element_info(t) else {
        return Err(MshError::UnknownElementType {
            path: None,
            at,
            element_type: t,
        });
    };
    let kind = match t {
        4 => Kind::Tet { quadratic: false },
        11 => Kind::Tet { quadratic: true },
        2 | 9 => Kind::Triangle,
        15 => Kind::Point,
        _ if dim == 3 => {
            return Err(unsupported(
                at,
                format!(
                    "3-D element type {t} ({n} nodes): only tetrahedra (types 4 and 11) are read"
                ),
            ))
        }
        _ => Kind::Ignored,
    };
    Ok((n, kind))
}

#[derive(Clone, Copy, PartialEq)]
enum Version {
    V41,
    V2,
}

/// Everything gathered while parsing.
#[derive(Default)]
struct State {
    names: HashMap<(i64, i64), String>,
    entity_phys: HashMap<(i64, i64), Vec<i64>>,
    nodes: Vec<[f64; 3]>,
    node_index: HashMap<u64, usize>,
    saw_nodes: bool,
    saw_elements: bool,
    /// Tets and their physical volume tag.
    tets: Vec<([usize; 4], Option<i64>)>,
    /// Triangles per physical surface tag.
    surfaces: BTreeMap<i64, Vec<[usize; 3]>>,
    /// Nodes per physical point tag.
    points: BTreeMap<i64, Vec<usize>>,
    quadratic: usize,
    ignored: usize,
    /// Format 2.x writes an element once per physical group: sorted corners of the tets seen.
    seen_tets: Option<HashSet<[usize; 4]>>,
    /// Remaining (triangle or point, physical group) memberships: bounded by a multiple of the
    /// input size so that hostile input (many elements in an entity with many physical tags)
    /// cannot exhaust memory.
    budget: usize,
}

impl State {
    fn node(&self, tag: u64, at: Location) -> Result<usize, MshError> {
        self.node_index
            .get(&tag)
            .copied()
            .ok_or(MshError::UndefinedNode {
                path: None,
                at,
                tag,
            })
    }

    fn add_node(&mut self, tag: u64, at: Location, x: [f64; 3]) -> Result<(), MshError> {
        let idx = self.nodes.len();
        if self.node_index.insert(tag, idx).is_some() {
            return Err(syntax(
                at,
                "a node tag not defined before",
                format!("node tag {tag} again"),
            ));
        }
        self.nodes.push(x);
        Ok(())
    }

    /// Records one element with (the first up to 4 of) its node indices.
    fn add_element(
        &mut self,
        kind: Kind,
        nodes: &[usize; 4],
        phys: &[i64],
        at: Location,
    ) -> Result<(), MshError> {
        if matches!(kind, Kind::Triangle | Kind::Point) {
            match self.budget.checked_sub(phys.len()) {
                Some(rest) => self.budget = rest,
                None => {
                    return Err(syntax(
                        at,
                        "fewer physical-group memberships (input size bound)",
                        format!("{} more", phys.len()),
                    ))
                }
            }
        }
        match kind {
            Kind::Tet { quadratic } => {
                if let Some(seen) = &mut self.seen_tets {
                    let mut key = *nodes;
                    key.sort_unstable();
                    if !seen.insert(key) {
                        return Ok(());
                    }
                }
                self.tets.push((*nodes, phys.first().copied()));
                if quadratic {
                    self.quadratic += 1;
                }
            }
            Kind::Triangle if !phys.is_empty() => {
                for &p in phys {
                    self.surfaces
                        .entry(p)
                        .or_default()
                        .push([nodes[0], nodes[1], nodes[2]]);
                }
            }
            Kind::Point if !phys.is_empty() => {
                for &p in phys {
                    self.points.entry(p).or_default().push(nodes[0]);
                }
            }
            _ => self.ignored += 1,
        }
        Ok(())
    }

    /// Reads the node tags of one element of `n` nodes, keeping the first 4 indices.
    fn element_nodes(&self, c: &mut Cursor, n: usize) -> Result<[usize; 4], MshError> {
        let mut ids = [0usize; 4];
        for k in 0..n {
            let (tag, at) = c.size("node tag of an element")?;
            let idx = self.node(tag, at)?;
            if let Some(slot) = ids.get_mut(k) {
                *slot = idx;
            }
        }
        Ok(ids)
    }
}

/// Parses a Gmsh mesh (4.1 ASCII or binary, 2.x ASCII) from its bytes and builds a validated
/// [`Mesh`] (see the module docs).
pub fn read_msh(bytes: &[u8]) -> Result<Mesh, MshError> {
    read_msh_with_report(bytes).map(|(m, _)| m)
}

/// [`read_msh`], also returning what the reader did (reoriented tets, dropped nodes, ...).
pub fn read_msh_with_report(bytes: &[u8]) -> Result<(Mesh, MeshReadReport), MshError> {
    let st = parse(bytes)?;
    let mut report = MeshReadReport {
        quadratic_tets: st.quadratic,
        ignored_elements: st.ignored,
        ..MeshReadReport::default()
    };
    let raw = build(st);
    let mesh =
        finish_mesh(raw, &mut report).map_err(|source| MshError::Invalid { path: None, source })?;
    if report.reoriented_tets > 0 {
        tracing::info!("msh: reoriented {} tets", report.reoriented_tets);
    }
    Ok((mesh, report))
}

/// Reads a file and parses it with [`read_msh`]; errors carry the path.
pub fn read_msh_file(path: &Path) -> Result<Mesh, MshError> {
    read_msh_file_with_report(path).map(|(m, _)| m)
}

/// [`read_msh_file`] with the [`MeshReadReport`].
pub fn read_msh_file_with_report(path: &Path) -> Result<(Mesh, MeshReadReport), MshError> {
    let bytes = std::fs::read(path).map_err(|source| MshError::Io {
        path: path.to_owned(),
        source,
    })?;
    read_msh_with_report(&bytes).map_err(|e| e.with_path(path))
}

fn parse(data: &[u8]) -> Result<State, MshError> {
    let mut c = Cursor::new(data);
    let mut st = State {
        budget: data.len().saturating_mul(4).saturating_add(1024),
        ..State::default()
    };
    let mut version: Option<Version> = None;
    const HEADER: &str = "a section header such as $Nodes";
    loop {
        c.skip_ws();
        if c.eof() {
            break;
        }
        let (tok, at) = c.token(HEADER)?;
        let name = match tok.strip_prefix(b"$") {
            Some(n) if !n.is_empty() => n,
            _ => return Err(syntax(at, HEADER, show_escaped(tok))),
        };
        let Some(v) = version else {
            if name != b"MeshFormat" {
                return Err(syntax(
                    at,
                    "$MeshFormat (the first section)",
                    show_escaped(tok),
                ));
            }
            version = Some(parse_format(&mut c)?);
            continue;
        };
        match name {
            b"MeshFormat" => return Err(syntax(at, HEADER, "a second $MeshFormat")),
            b"PhysicalNames" => parse_physical_names(&mut c, &mut st)?,
            b"Entities" if v == Version::V41 => {
                c.begin_payload();
                parse_entities(&mut c, &mut st)?;
                c.end("Entities")?;
            }
            b"PartitionedEntities" => {
                return Err(unsupported(
                    at,
                    "partitioned mesh ($PartitionedEntities): save it unpartitioned",
                ))
            }
            b"Nodes" => {
                c.begin_payload();
                match v {
                    Version::V41 => parse_nodes41(&mut c, &mut st)?,
                    Version::V2 => parse_nodes2(&mut c, &mut st)?,
                }
                c.end("Nodes")?;
                st.saw_nodes = true;
            }
            b"Elements" => {
                c.begin_payload();
                match v {
                    Version::V41 => parse_elements41(&mut c, &mut st)?,
                    Version::V2 => parse_elements2(&mut c, &mut st)?,
                }
                c.end("Elements")?;
                st.saw_elements = true;
            }
            _ => c.skip_section(name, at)?,
        }
    }
    let at = c.at();
    if version.is_none() {
        return Err(syntax(at, "$MeshFormat", EOF));
    }
    if !st.saw_nodes {
        return Err(syntax(at, "a $Nodes section", EOF));
    }
    if !st.saw_elements {
        return Err(syntax(at, "an $Elements section", EOF));
    }
    Ok(st)
}

impl Cursor<'_> {
    /// After a section header: a binary payload starts after the newline.
    fn begin_payload(&mut self) {
        if self.binary {
            self.next_line();
        }
    }
}

fn parse_format(c: &mut Cursor) -> Result<Version, MshError> {
    const VERSION: &str = "format version 4.1 or 2.2";
    let (tok, at) = c.token(VERSION)?;
    let version = match tok {
        b"4.1" => Version::V41,
        b"2" | b"2.0" | b"2.1" | b"2.2" => Version::V2,
        b"4" | b"4.0" => {
            return Err(unsupported(
                at,
                "Gmsh format 4.0 (save as 4.1 or 2.2)".to_owned(),
            ))
        }
        _ => return Err(syntax(at, VERSION, show_escaped(tok))),
    };
    let (file_type, at) = c.text::<i64>("file type 0 (ASCII) or 1 (binary)")?;
    let binary = match file_type {
        0 => false,
        1 => true,
        _ => {
            return Err(syntax(
                at,
                "file type 0 (ASCII) or 1 (binary)",
                file_type.to_string(),
            ))
        }
    };
    let (data_size, at) = c.text::<i64>("data size")?;
    if binary {
        if version == Version::V2 {
            return Err(unsupported(at, "binary Gmsh 2.x (save as 4.1)"));
        }
        if data_size != 4 && data_size != 8 {
            return Err(syntax(at, "data size 4 or 8", data_size.to_string()));
        }
        c.next_line();
        let (b, at) = c.bytes(4, "the binary endianness marker (int 1)")?;
        let word = [
            b.first().copied().unwrap_or(0),
            b.get(1).copied().unwrap_or(0),
            b.get(2).copied().unwrap_or(0),
            b.get(3).copied().unwrap_or(0),
        ];
        c.big_endian = if i32::from_le_bytes(word) == 1 {
            false
        } else if i32::from_be_bytes(word) == 1 {
            true
        } else {
            return Err(syntax(
                at,
                "the binary endianness marker (int 1)",
                format!("bytes {word:02x?}"),
            ));
        };
        c.binary = true;
        c.size_t = if data_size == 4 { 4 } else { 8 };
    }
    c.end("MeshFormat")?;
    Ok(version)
}

fn parse_physical_names(c: &mut Cursor, st: &mut State) -> Result<(), MshError> {
    let (n, _) = c.text::<u64>("number of physical names")?;
    for _ in 0..n {
        let (dim, at) = c.text::<i64>("physical dimension 0-3")?;
        if !(0..=3).contains(&dim) {
            return Err(syntax(at, "physical dimension 0-3", dim.to_string()));
        }
        let (tag, _) = c.text::<i64>("physical tag")?;
        let at = c.at();
        let rest = c.rest_of_line();
        let trimmed = rest.trim_ascii();
        let inner = trimmed
            .strip_prefix(b"\"")
            .and_then(|s| s.strip_suffix(b"\""));
        let name = match inner.map(std::str::from_utf8) {
            Some(Ok(s)) => s.to_owned(),
            _ => {
                return Err(syntax(
                    at,
                    "a quoted UTF-8 physical name",
                    show_escaped(trimmed),
                ))
            }
        };
        st.names.insert((dim, tag), name);
    }
    c.end("PhysicalNames")
}

fn parse_entities(c: &mut Cursor, st: &mut State) -> Result<(), MshError> {
    let mut counts = [0u64; 4];
    for (d, slot) in counts.iter_mut().enumerate() {
        let what = ["points", "curves", "surfaces", "volumes"][d];
        *slot = c.size(&format!("number of {what}"))?.0;
    }
    for (dim, &count) in counts.iter().enumerate() {
        let dim = dim as i64;
        for _ in 0..count {
            let (tag, _) = c.int("entity tag")?;
            let n_real = if dim == 0 { 3 } else { 6 };
            for _ in 0..n_real {
                c.real("entity coordinate or bounding box")?;
            }
            let (n_phys, _) = c.size("number of physical tags")?;
            let mut phys = Vec::new();
            let mut seen = HashSet::new();
            for _ in 0..n_phys {
                let p = c.int("physical tag")?.0;
                if seen.insert(p) {
                    phys.push(p);
                }
            }
            if dim > 0 {
                let (n_bound, _) = c.size("number of bounding entities")?;
                for _ in 0..n_bound {
                    c.int("bounding entity tag")?;
                }
            }
            st.entity_phys.insert((dim, tag), phys);
        }
    }
    Ok(())
}

fn parse_nodes41(c: &mut Cursor, st: &mut State) -> Result<(), MshError> {
    let (n_blocks, _) = c.size("number of node blocks")?;
    let (n_nodes, at_n) = c.size("number of nodes")?;
    c.size("minimum node tag")?;
    c.size("maximum node tag")?;
    let start = st.nodes.len();
    for _ in 0..n_blocks {
        let dim = c.dim()?;
        c.int("entity tag")?;
        let (param, at) = c.int("parametric flag 0 or 1")?;
        if param != 0 && param != 1 {
            return Err(syntax(at, "parametric flag 0 or 1", param.to_string()));
        }
        let (n, _) = c.size("number of nodes in the block")?;
        let mut tags = Vec::new();
        for _ in 0..n {
            tags.push(c.size("node tag")?);
        }
        let n_param = if param == 1 { dim } else { 0 };
        for (tag, at) in tags {
            let x = [
                c.coord("x coordinate")?,
                c.coord("y coordinate")?,
                c.coord("z coordinate")?,
            ];
            for _ in 0..n_param {
                c.real("parametric coordinate")?;
            }
            st.add_node(tag, at, x)?;
        }
    }
    let read = (st.nodes.len() - start) as u64;
    if read != n_nodes {
        return Err(syntax(
            at_n,
            &format!("{n_nodes} nodes as the $Nodes header says"),
            format!("{read} nodes in {n_blocks} blocks"),
        ));
    }
    Ok(())
}

fn parse_elements41(c: &mut Cursor, st: &mut State) -> Result<(), MshError> {
    let (n_blocks, _) = c.size("number of element blocks")?;
    let (n_elements, at_n) = c.size("number of elements")?;
    c.size("minimum element tag")?;
    c.size("maximum element tag")?;
    let mut read: u64 = 0;
    for _ in 0..n_blocks {
        let dim = c.dim()?;
        let (tag, _) = c.int("entity tag")?;
        let (t, at) = c.int("element type")?;
        let (n_nodes, kind) = classify(t, at)?;
        let (n, _) = c.size("number of elements in the block")?;
        let phys = st.entity_phys.get(&(dim, tag)).cloned().unwrap_or_default();
        for _ in 0..n {
            let (_, at) = c.size("element tag")?;
            let ids = st.element_nodes(c, n_nodes)?;
            st.add_element(kind, &ids, &phys, at)?;
            read += 1;
        }
    }
    if read != n_elements {
        return Err(syntax(
            at_n,
            &format!("{n_elements} elements as the $Elements header says"),
            format!("{read} elements in {n_blocks} blocks"),
        ));
    }
    Ok(())
}

fn parse_nodes2(c: &mut Cursor, st: &mut State) -> Result<(), MshError> {
    let (n, _) = c.text::<u64>("number of nodes")?;
    for _ in 0..n {
        let (tag, at) = c.text::<u64>("node tag")?;
        let x = [
            c.coord("x coordinate")?,
            c.coord("y coordinate")?,
            c.coord("z coordinate")?,
        ];
        st.add_node(tag, at, x)?;
    }
    Ok(())
}

fn parse_elements2(c: &mut Cursor, st: &mut State) -> Result<(), MshError> {
    let (n, _) = c.text::<u64>("number of elements")?;
    st.seen_tets.get_or_insert_with(HashSet::new);
    for _ in 0..n {
        let (_, at_tag) = c.text::<u64>("element tag")?;
        let (t, at) = c.text::<i64>("element type")?;
        let (n_nodes, kind) = classify(t, at)?;
        let (n_tags, _) = c.text::<u64>("number of element tags")?;
        let mut physical = None;
        for k in 0..n_tags {
            let (v, _) = c.text::<i64>("element tag (physical, elementary, ...)")?;
            if k == 0 && v != 0 {
                physical = Some(v);
            }
        }
        let ids = st.element_nodes(c, n_nodes)?;
        let phys: Vec<i64> = physical.into_iter().collect();
        st.add_element(kind, &ids, &phys, at_tag)?;
    }
    Ok(())
}

/// Builds the (unfinished) mesh from the parsed state.
fn build(st: State) -> Mesh {
    let State {
        names,
        nodes,
        tets,
        surfaces,
        points,
        ..
    } = st;
    let mut m = Mesh {
        nodes,
        ..Mesh::default()
    };

    // Regions: physical volumes by ascending tag, then "tissue".
    let tags: BTreeSet<i64> = tets.iter().filter_map(|(_, p)| *p).collect();
    let mut region_of_tag: HashMap<i64, usize> = HashMap::new();
    let mut index_of_name: HashMap<String, usize> = HashMap::new();
    for t in tags {
        let name = names
            .get(&(3, t))
            .cloned()
            .unwrap_or_else(|| format!("volume_{t}"));
        let r = *index_of_name.entry(name.clone()).or_insert_with(|| {
            m.regions.push(name);
            m.regions.len() - 1
        });
        region_of_tag.insert(t, r);
    }
    let mut tissue = None;
    for (t, p) in tets {
        let r = match p.and_then(|p| region_of_tag.get(&p).copied()) {
            Some(r) => r,
            None => *tissue.get_or_insert_with(|| {
                let name = "tissue".to_owned();
                *index_of_name.entry(name.clone()).or_insert_with(|| {
                    m.regions.push(name);
                    m.regions.len() - 1
                })
            }),
        };
        m.tets.push(t);
        m.tet_region.push(r);
    }

    // Physical surfaces: facet sets and node sets.
    for (t, tris) in surfaces {
        let name = names
            .get(&(2, t))
            .cloned()
            .unwrap_or_else(|| format!("surface_{t}"));
        let set = m.node_sets.entry(name.clone()).or_default();
        set.extend(tris.iter().flatten());
        set.sort_unstable();
        set.dedup();
        m.facet_sets.entry(name).or_default().extend(tris);
    }

    // Physical points: node sets and landmarks.
    for (t, pts) in points {
        let name = names
            .get(&(0, t))
            .cloned()
            .unwrap_or_else(|| format!("point_{t}"));
        let mut unique = pts.clone();
        unique.sort_unstable();
        unique.dedup();
        if let [only] = unique.as_slice() {
            if let Some(x) = m.nodes.get(*only) {
                m.landmarks.insert(name.clone(), *x);
            }
        }
        let set = m.node_sets.entry(name).or_default();
        set.extend(unique);
        set.sort_unstable();
        set.dedup();
    }
    m
}

/// A physical name as Gmsh can store it (no double quote, no newline).
fn gmsh_name(name: &str) -> String {
    name.chars()
        .map(|ch| match ch {
            '"' => '\'',
            '\n' | '\r' => ' ',
            c => c,
        })
        .collect()
}

/// Serializes `mesh` as Gmsh 4.1 ASCII (see the module docs for what survives a round trip).
pub fn write_msh41(mesh: &Mesh) -> String {
    let n = mesh.nodes.len();
    // node sets as physical point groups (a facet set's node set comes back from its
    // triangles); each node of a set is a point entity of its group
    let groups: Vec<(&String, &[usize])> = mesh
        .node_sets
        .iter()
        .filter(|(name, set)| {
            !set.is_empty() && set.iter().all(|&i| i < n) && !mesh.facet_sets.contains_key(*name)
        })
        .map(|(name, set)| (name, set.as_slice()))
        .collect();
    let points: Vec<(usize, usize)> = groups
        .iter()
        .enumerate()
        .flat_map(|(g, (_, set))| set.iter().map(move |&i| (g, i)))
        .collect();
    let mut out = String::with_capacity(80 * (n + mesh.tets.len()) + 512);
    out.push_str("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n");

    let n_phys = mesh.regions.len() + mesh.facet_sets.len() + groups.len();
    let _ = writeln!(out, "$PhysicalNames\n{n_phys}");
    for (j, (name, _)) in groups.iter().enumerate() {
        let _ = writeln!(out, "0 {} \"{}\"", j + 1, gmsh_name(name));
    }
    for (k, name) in mesh.facet_sets.keys().enumerate() {
        let _ = writeln!(out, "2 {} \"{}\"", k + 1, gmsh_name(name));
    }
    for (r, name) in mesh.regions.iter().enumerate() {
        let _ = writeln!(out, "3 {} \"{}\"", r + 1, gmsh_name(name));
    }
    out.push_str("$EndPhysicalNames\n");

    // Entities: one per physical group, all with the bounding box of the whole mesh.
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for x in &mesh.nodes {
        for d in 0..3 {
            lo[d] = lo[d].min(x[d]);
            hi[d] = hi[d].max(x[d]);
        }
    }
    if n == 0 {
        lo = [0.0; 3];
        hi = [0.0; 3];
    }
    let bbox = format!(
        "{:?} {:?} {:?} {:?} {:?} {:?}",
        lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
    );
    let _ = writeln!(
        out,
        "$Entities\n{} 0 {} {}",
        points.len(),
        mesh.facet_sets.len(),
        mesh.regions.len()
    );
    for (j, &(g, i)) in points.iter().enumerate() {
        let x = mesh.nodes[i];
        let _ = writeln!(
            out,
            "{} {:?} {:?} {:?} 1 {}",
            j + 1,
            x[0],
            x[1],
            x[2],
            g + 1
        );
    }
    for k in 0..mesh.facet_sets.len() {
        let _ = writeln!(out, "{} {bbox} 1 {} 0", k + 1, k + 1);
    }
    for r in 0..mesh.regions.len() {
        let _ = writeln!(out, "{} {bbox} 1 {} 0", r + 1, r + 1);
    }
    out.push_str("$EndEntities\n");

    // Nodes: one block, classified on volume 1.
    let _ = writeln!(out, "$Nodes\n1 {n} 1 {n}\n3 1 0 {n}");
    for i in 1..=n {
        let _ = writeln!(out, "{i}");
    }
    for x in &mesh.nodes {
        let _ = writeln!(out, "{:?} {:?} {:?}", x[0], x[1], x[2]);
    }
    out.push_str("$EndNodes\n");

    // Elements: points (one per point entity), triangles per facet set, tets in runs of equal region (keeping order).
    let mut runs: Vec<(usize, &[[usize; 4]])> = Vec::new();
    let mut start = 0;
    for e in 1..=mesh.tets.len() {
        let r = mesh.tet_region.get(start).copied().unwrap_or(0);
        if e == mesh.tets.len() || mesh.tet_region.get(e).copied().unwrap_or(0) != r {
            runs.push((r, &mesh.tets[start..e]));
            start = e;
        }
    }
    let n_facets: usize = mesh.facet_sets.values().map(Vec::len).sum();
    let n_el = points.len() + n_facets + mesh.tets.len();
    let n_blocks = points.len() + mesh.facet_sets.len() + runs.len();
    let _ = writeln!(out, "$Elements\n{n_blocks} {n_el} 1 {n_el}");
    let mut tag = 0usize;
    for (j, &(_, i)) in points.iter().enumerate() {
        tag += 1;
        let _ = writeln!(out, "0 {} 15 1\n{tag} {}", j + 1, i + 1);
    }
    for (k, set) in mesh.facet_sets.values().enumerate() {
        let _ = writeln!(out, "2 {} 2 {}", k + 1, set.len());
        for f in set {
            tag += 1;
            let _ = writeln!(out, "{tag} {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1);
        }
    }
    for (r, tets) in runs {
        let _ = writeln!(out, "3 {} 4 {}", r + 1, tets.len());
        for t in tets {
            tag += 1;
            let _ = writeln!(
                out,
                "{tag} {} {} {} {}",
                t[0] + 1,
                t[1] + 1,
                t[2] + 1,
                t[3] + 1
            );
        }
    }
    out.push_str("$EndElements\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two tets sharing the face z = 0 (node tags 10, 20, 30), node tags non-contiguous; the
    /// second tet given inverted.
    const TWO_TETS_41: &str = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n\
$PhysicalNames\n3\n2 7 \"bottom face\"\n3 1 \"breast\"\n0 9 \"apex\"\n$EndPhysicalNames\n\
$Entities\n1 0 1 2\n\
5 0 0 1 1 9\n\
3 0 0 0 1 1 0 1 7 0\n\
1 0 0 0 1 1 1 1 1 0\n\
2 0 0 0 1 1 1 0 0\n\
$EndEntities\n\
$Nodes\n2 5 10 50\n\
3 1 0 3\n10\n20\n30\n0 0 0\n1 0 0\n0 1 0\n\
0 5 0 2\n40\n50\n0 0 1\n0 0 -1\n\
$EndNodes\n\
$Elements\n4 4 1 4\n\
0 5 15 1\n1 40\n\
2 3 2 1\n2 10 30 20\n\
3 1 4 1\n3 10 20 30 40\n\
3 2 4 1\n4 10 20 30 50\n\
$EndElements\n";

    #[test]
    fn reads_two_tets() {
        let (m, report) = read_msh_with_report(TWO_TETS_41.as_bytes()).expect("valid");
        assert_eq!(m.n_nodes(), 5);
        assert_eq!(m.tets, vec![[0, 1, 2, 3], [0, 1, 4, 2]]);
        assert_eq!(report.reoriented_tets, 1);
        assert_eq!(m.regions, vec!["breast".to_owned(), "tissue".to_owned()]);
        assert_eq!(m.tet_region, vec![0, 1]);
        // The bottom face z = 0 of tet 0 is not a boundary face: tet 1 lies below it.
        assert_eq!(report.dropped_facet_sets, vec!["bottom face".to_owned()]);
        assert_eq!(m.node_sets["bottom face"], vec![0, 1, 2]);
        assert_eq!(m.node_sets["apex"], vec![3]);
        assert_eq!(m.landmark("apex"), Some([0.0, 0.0, 1.0]));
    }

    #[test]
    fn locations_are_lines() {
        let text = TWO_TETS_41.replace("0 1 0\n0 5 0 2", "0 x 0\n0 5 0 2");
        let err = read_msh(text.as_bytes()).unwrap_err();
        assert_eq!(err.location(), Some(Location::Line(25)), "{err}");
        assert_eq!(
            err.to_string(),
            "line 25: expected y coordinate, found \"x\""
        );
    }

    #[test]
    fn v2_element_in_two_physical_volumes() {
        let text = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n\
$PhysicalNames\n2\n3 1 \"a\"\n3 2 \"b\"\n$EndPhysicalNames\n\
$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n$EndNodes\n\
$Elements\n4\n1 4 2 1 1 1 2 3 4\n2 4 2 2 1 1 2 3 4\n\
3 2 2 5 1 1 3 2\n4 2 2 6 1 1 3 2\n$EndElements\n";
        let m = read_msh(text.as_bytes()).expect("valid");
        assert_eq!(m.tets, vec![[0, 1, 2, 3]]);
        assert_eq!(m.regions, vec!["a".to_owned()]);
        assert_eq!(m.facet_sets["surface_5"], vec![[0, 2, 1]]);
        assert_eq!(m.facet_sets["surface_6"], vec![[0, 2, 1]]);
    }

    #[test]
    fn write_read_round_trip() {
        let mut m = read_msh(TWO_TETS_41.as_bytes()).expect("valid");
        // Not a facet-set node set and not a one-node set: .msh cannot carry it.
        m.node_sets.remove("bottom face");
        let text = write_msh41(&m);
        let back = read_msh(text.as_bytes()).expect("round trip");
        assert_eq!(back, m);
    }
}
