//! Abaqus `.inp` meshes: a reader of the mesh part of an input deck and a mesh-only writer.
//!
//! # What is read
//!
//! Keywords and parameter names are case-insensitive (`*Solid Section` = `*SOLID SECTION`);
//! lines starting with `**` are comments; a keyword line ending with a comma continues on the
//! next line; set, part and instance names are matched case-insensitively (as in Abaqus) and
//! keep the spelling of their first definition; double quotes around names are removed.
//!
//! * `*NODE` (`NSET=` optional): `id, x, y, z` (up to 3 more values, e.g. normals, are
//!   ignored). Only rectangular coordinates (`SYSTEM=R`, the default).
//! * `*ELEMENT, TYPE=...` (`ELSET=` optional): `C3D4` and `C3D10` and their variants
//!   (`C3D4H`, `C3D10M`, `C3D10MH`, ...). Of a 10-node tet only the 4 corners are kept (Abaqus
//!   lists them first); its edge nodes, used by no corner, are then dropped with every other
//!   node that no tet uses. Element lines may continue on the next line after a trailing
//!   comma. Known lower-dimensional types (trusses, beams, shells, membranes, rigid and
//!   surface elements, springs, masses, ...) are read and ignored; other 3-D types (hexahedra,
//!   wedges, ...) are [`InpError::Unsupported`]; anything else is
//!   [`InpError::UnknownElementType`].
//! * `*NSET, NSET=...` and `*ELSET, ELSET=...`, as id lists or with `GENERATE`
//!   (`first, last[, step]`); a data item that is not a number names a set defined before,
//!   whose members are added. Repeated definitions of a set add to it. Node sets keep the
//!   order of the file (duplicates removed). Element sets that are not regions are not kept.
//! * `*SURFACE, TYPE=ELEMENT` (the default type), `NAME=...`, in element-face form:
//!   `elset-or-element-id, S1..S4`, with Abaqus' face numbering of C3D4 (and of the corners of
//!   C3D10): S1 = (1, 2, 3), S2 = (1, 4, 2), S3 = (2, 4, 3), S4 = (3, 4, 1). Each becomes a
//!   facet set (oriented outward after reading). Surfaces of other types are ignored.
//! * Regions: each element set named by a `*SOLID SECTION, ELSET=...` becomes a region, in the
//!   order of the sections (a tet in two section sets goes to the first). If there is no solid
//!   section, each element set given by `ELSET=` on an `*ELEMENT` line becomes a region, in
//!   order of first appearance. Tets in none of them form a last region `"tissue"` (the only
//!   region if neither exists).
//! * `*PART` / `*END PART`, `*ASSEMBLY` / `*END ASSEMBLY`, `*INSTANCE, NAME=, PART=` /
//!   `*END INSTANCE` are flattened: each instance contributes a copy of its part's nodes (with
//!   the instance's translation and rotation data lines applied), tets and sets; sets defined at
//!   assembly level may use `INSTANCE=` or refer to `instance.set`. If the file has parts but
//!   no instance, every part is used once. Names of sets, surfaces and regions defined in parts
//!   are kept as they are, unless the same name occurs in two instances (or an instance and the
//!   model level): then each instance's copy is named `instance.name`.
//! * Everything else (`*HEADING`, `*MATERIAL`, `*STEP`, `*BOUNDARY`, ...) is skipped, except
//!   `*INCLUDE`, which is [`InpError::Unsupported`] (the included file would be missing).
//!
//! Node ids are mapped to 0-based indices in the order the nodes are listed, then nodes used
//! by no tet are removed (keeping the order of the rest). The mesh is then finished like a
//! Gmsh mesh: orientation repair ([`Mesh::fix_orientation`]), facet sets that are not on the
//! boundary dropped, facet sets oriented outward, [`Mesh::validate`]; see
//! [`MeshReadReport`].
//!
//! # Errors
//!
//! The reader never panics on malformed input. Every parse error carries the 1-based line
//! number, what was expected and what was found; errors from [`read_inp_file`] carry the path.
//!
//! # Writing
//!
//! [`write_inp`] writes a mesh-only deck: `*NODE`, one `*ELEMENT, TYPE=C3D4` block in tet
//! order, an `*ELSET` and a `*SOLID SECTION` per region (material named like the region but not
//! defined), an `*NSET` per node set and a `*SURFACE, TYPE=ELEMENT` per facet set (one
//! `element, Sk` line per triangle, in order). Floats use Rust's shortest round-trip form, so
//! [`read_inp`] gives back the nodes bit for bit, the tets, regions, node sets and facet sets in
//! order; each facet comes back as the same oriented triangle, though possibly starting at
//! another of its vertices (the vertex order Abaqus' face numbering implies). Landmarks are not
//! written. Names that are not plain Abaqus labels are quoted, with `"`, `,` and line breaks
//! replaced by `_`; names differing only in case merge on reading.

use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::diagnostics::{line_of, quoted_path_prefix, show_escaped};
use crate::mesh_read::{finish_mesh, MeshReadReport};
use mammasim_fe::mesh::{Mesh, MeshError};

/// Error reading an Abaqus input file.
#[derive(Debug, thiserror::Error)]
pub enum InpError {
    #[error("cannot read input file '{}': {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Malformed line, wrong number of values, non-finite coordinate, duplicate id, ...
    #[error("{}line {line}: expected {expected}, found {found}", quoted_path_prefix(.path))]
    Syntax {
        path: Option<PathBuf>,
        line: usize,
        expected: String,
        found: String,
    },
    #[error(
        "{}line {line}: expected an Abaqus element type, found unknown type {element_type:?}",
        quoted_path_prefix(.path)
    )]
    UnknownElementType {
        path: Option<PathBuf>,
        line: usize,
        element_type: String,
    },
    /// A reference to a node, element, set, part or instance that is not defined.
    #[error("{}line {line}: expected a defined {kind}, found undefined {kind} {name}", quoted_path_prefix(.path))]
    Undefined {
        path: Option<PathBuf>,
        line: usize,
        kind: &'static str,
        name: String,
    },
    /// Valid Abaqus that this reader does not handle.
    #[error("{}line {line}: unsupported: {what}", quoted_path_prefix(.path))]
    Unsupported {
        path: Option<PathBuf>,
        line: usize,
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

impl InpError {
    /// The 1-based line of a parse error.
    pub fn line(&self) -> Option<usize> {
        match self {
            InpError::Syntax { line, .. }
            | InpError::UnknownElementType { line, .. }
            | InpError::Undefined { line, .. }
            | InpError::Unsupported { line, .. } => Some(*line),
            InpError::Io { .. } | InpError::Invalid { .. } => None,
        }
    }

    /// The file the error is about, when read with [`read_inp_file`].
    pub fn path(&self) -> Option<&Path> {
        match self {
            InpError::Io { path, .. } => Some(path),
            InpError::Syntax { path, .. }
            | InpError::UnknownElementType { path, .. }
            | InpError::Undefined { path, .. }
            | InpError::Unsupported { path, .. }
            | InpError::Invalid { path, .. } => path.as_deref(),
        }
    }

    fn with_path(mut self, p: &Path) -> Self {
        match &mut self {
            InpError::Io { .. } => {}
            InpError::Syntax { path, .. }
            | InpError::UnknownElementType { path, .. }
            | InpError::Undefined { path, .. }
            | InpError::Unsupported { path, .. }
            | InpError::Invalid { path, .. } => *path = Some(p.to_owned()),
        }
        self
    }
}

fn syntax(line: usize, expected: &str, found: impl Into<String>) -> InpError {
    InpError::Syntax {
        path: None,
        line,
        expected: expected.to_owned(),
        found: found.into(),
    }
}

fn undefined(line: usize, kind: &'static str, name: impl Into<String>) -> InpError {
    InpError::Undefined {
        path: None,
        line,
        kind,
        name: name.into(),
    }
}

fn unsupported(line: usize, what: impl Into<String>) -> InpError {
    InpError::Unsupported {
        path: None,
        line,
        what: what.into(),
    }
}

fn q(s: &str) -> String {
    show_escaped(s.as_bytes())
}

/// Parses an Abaqus input deck and builds a validated [`Mesh`] (see the module docs).
pub fn read_inp(text: &str) -> Result<Mesh, InpError> {
    read_inp_with_report(text).map(|(m, _)| m)
}

/// [`read_inp`], also returning what the reader did.
pub fn read_inp_with_report(text: &str) -> Result<(Mesh, MeshReadReport), InpError> {
    let model = parse(text)?;
    let mut report = MeshReadReport::default();
    let raw = flatten(&model, &mut report)?;
    let mesh =
        finish_mesh(raw, &mut report).map_err(|source| InpError::Invalid { path: None, source })?;
    if report.reoriented_tets > 0 {
        tracing::info!("inp: reoriented {} tets", report.reoriented_tets);
    }
    Ok((mesh, report))
}

/// Reads a file and parses it with [`read_inp`]; errors carry the path.
pub fn read_inp_file(path: &Path) -> Result<Mesh, InpError> {
    read_inp_file_with_report(path).map(|(m, _)| m)
}

/// [`read_inp_file`] with the [`MeshReadReport`].
pub fn read_inp_file_with_report(path: &Path) -> Result<(Mesh, MeshReadReport), InpError> {
    let bytes = std::fs::read(path).map_err(|source| InpError::Io {
        path: path.to_owned(),
        source,
    })?;
    let text = match std::str::from_utf8(&bytes) {
        Ok(t) => t,
        Err(e) => {
            let line = line_of(&bytes, e.valid_up_to());
            return Err(syntax(line, "UTF-8 text", "invalid UTF-8").with_path(path));
        }
    };
    read_inp_with_report(text).map_err(|e| e.with_path(path))
}

// ---------------------------------------------------------------------------------------------
// Parsing into a model of parts, instances and sets.

/// A set member: an id, local to a part, or to instance `inst` (an index into
/// `Model::instances`) when given (assembly-level sets).
#[derive(Clone)]
struct Entry {
    inst: Option<usize>,
    id: u64,
    line: usize,
}

#[derive(Default)]
struct Set {
    name: String,
    entries: Vec<Entry>,
}

/// Named sets of one kind, looked up case-insensitively.
#[derive(Default)]
struct Sets {
    list: Vec<Set>,
    index: HashMap<String, usize>,
}

impl Sets {
    /// The set `name`, created empty if new.
    fn get_mut(&mut self, name: &str) -> &mut Set {
        let list = &mut self.list;
        let i = *self.index.entry(name.to_uppercase()).or_insert_with(|| {
            list.push(Set {
                name: name.to_owned(),
                entries: Vec::new(),
            });
            list.len() - 1
        });
        // `i` indexes `list` by construction (sets are never removed).
        &mut list[i]
    }

    fn get(&self, name: &str) -> Option<&Set> {
        self.index
            .get(&name.to_uppercase())
            .and_then(|&i| self.list.get(i))
    }
}

#[derive(Clone, Copy)]
enum ElemKind {
    /// Corner node ids; `true` for a 10-node tet.
    Tet([u64; 4], bool),
    Other,
}

struct Elem {
    kind: ElemKind,
    line: usize,
}

/// One element face of a surface.
struct Face {
    elem: Entry,
    /// Abaqus face number 1..=4.
    face: usize,
    line: usize,
}

#[derive(Default)]
struct Surface {
    name: String,
    faces: Vec<Face>,
}

/// A part, or (index 0) the model / assembly level.
#[derive(Default)]
struct Part {
    name: String,
    nodes: Vec<[f64; 3]>,
    node_index: HashMap<u64, usize>,
    elems: Vec<Elem>,
    elem_index: HashMap<u64, usize>,
    nsets: Sets,
    elsets: Sets,
    surfaces: Vec<Surface>,
    surface_index: HashMap<String, usize>,
    /// Element sets of solid sections (as written) and the line.
    sections: Vec<(String, usize)>,
    /// Element sets named on `*ELEMENT` lines, in order of first appearance.
    element_elsets: Vec<String>,
}

impl Part {
    /// The surface `name`, created empty if new.
    fn surface_mut(&mut self, name: &str) -> &mut Surface {
        let list = &mut self.surfaces;
        let i = *self
            .surface_index
            .entry(name.to_uppercase())
            .or_insert_with(|| {
                list.push(Surface {
                    name: name.to_owned(),
                    faces: Vec::new(),
                });
                list.len() - 1
            });
        // `i` indexes `surfaces` by construction (surfaces are never removed).
        &mut list[i]
    }
}

/// Rigid motion of an instance: `x' = R (x + t)` about the axis through `a`.
#[derive(Clone, Copy)]
struct Transform {
    t: [f64; 3],
    /// Axis point, unit direction and angle (radians).
    rot: Option<([f64; 3], [f64; 3], f64)>,
}

impl Transform {
    const IDENTITY: Transform = Transform {
        t: [0.0; 3],
        rot: None,
    };

    fn apply(&self, x: [f64; 3]) -> [f64; 3] {
        let p = [x[0] + self.t[0], x[1] + self.t[1], x[2] + self.t[2]];
        let Some((a, k, th)) = self.rot else {
            return p;
        };
        // Rodrigues: v' = v cos + (k x v) sin + k (k . v)(1 - cos), v = p - a.
        let v = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
        let (s, c) = th.sin_cos();
        let kv = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
        let kxv = [
            k[1] * v[2] - k[2] * v[1],
            k[2] * v[0] - k[0] * v[2],
            k[0] * v[1] - k[1] * v[0],
        ];
        let mut out = [0.0; 3];
        for d in 0..3 {
            out[d] = a[d] + v[d] * c + kxv[d] * s + k[d] * kv * (1.0 - c);
        }
        out
    }
}

struct Instance {
    name: String,
    part: usize,
    transform: Transform,
}

#[derive(Default)]
struct Model {
    /// `parts[0]` is the model / assembly level.
    parts: Vec<Part>,
    part_index: HashMap<String, usize>,
    instances: Vec<Instance>,
    instance_index: HashMap<String, usize>,
}

/// A keyword line: upper-case keyword, parameters (upper-case key, value), line number.
struct Keyword {
    name: String,
    params: Vec<(String, String)>,
    line: usize,
}

impl Keyword {
    fn param(&self, key: &str) -> Option<&str> {
        self.params
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn flag(&self, key: &str) -> bool {
        self.params.iter().any(|(k, _)| k == key)
    }

    fn required(&self, key: &str) -> Result<&str, InpError> {
        match self.param(key) {
            Some(v) if !v.is_empty() => Ok(v),
            _ => Err(syntax(
                self.line,
                &format!("parameter {key}= on *{}", self.name),
                "none",
            )),
        }
    }
}

/// A data line: line number, fields (trimmed; a trailing empty field removed) and whether it
/// ended with a comma.
struct Data<'a> {
    line: usize,
    fields: Vec<&'a str>,
    continued: bool,
}

fn unquote(s: &str) -> &str {
    let s = s.trim();
    s.strip_prefix('"')
        .and_then(|r| r.strip_suffix('"'))
        .unwrap_or(s)
}

fn is_comment(t: &str) -> bool {
    t.starts_with("**")
}

fn is_keyword(t: &str) -> bool {
    t.starts_with('*') && !is_comment(t)
}

fn parse_keyword(text: &str, line: usize) -> Keyword {
    let body = text.strip_prefix('*').unwrap_or(text);
    let mut parts = body.split(',');
    let name = parts
        .next()
        .unwrap_or_default()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .to_uppercase();
    let params = parts
        .filter(|p| !p.trim().is_empty())
        .map(|p| match p.split_once('=') {
            Some((k, v)) => (k.trim().to_uppercase(), unquote(v).to_owned()),
            None => (p.trim().to_uppercase(), String::new()),
        })
        .collect();
    Keyword { name, params, line }
}

fn data_line(text: &str, line: usize) -> Data<'_> {
    let t = text.trim();
    let continued = t.ends_with(',');
    let mut fields: Vec<&str> = t.split(',').map(str::trim).collect();
    if continued {
        fields.pop();
    }
    Data {
        line,
        fields,
        continued,
    }
}

fn parse_u64(s: &str, line: usize, expected: &str) -> Result<u64, InpError> {
    s.parse::<u64>().map_err(|_| syntax(line, expected, q(s)))
}

fn parse_f64(s: &str, line: usize, expected: &str) -> Result<f64, InpError> {
    let v = s
        .parse::<f64>()
        .ok()
        .or_else(|| s.replace(['d', 'D'], "e").parse::<f64>().ok());
    match v {
        Some(v) if v.is_finite() => Ok(v),
        _ => Err(syntax(line, &format!("a finite {expected}"), q(s))),
    }
}

/// How an element type is read.
enum ElemType {
    Tet { nodes: usize },
    Ignored,
}

fn element_type(t: &str, line: usize) -> Result<ElemType, InpError> {
    let u = t.to_uppercase();
    let suffix_ok = |p: &str| {
        u.strip_prefix(p)
            .is_some_and(|s| s.chars().all(|c| c.is_ascii_alphabetic()))
    };
    if suffix_ok("C3D4") {
        return Ok(ElemType::Tet { nodes: 4 });
    }
    if suffix_ok("C3D10") {
        return Ok(ElemType::Tet { nodes: 10 });
    }
    const SOLID_3D: [&str; 7] = ["C3D", "DC3D", "AC3D", "COH3D", "SC6", "SC8", "GK3D"];
    if SOLID_3D.iter().any(|p| u.starts_with(p)) {
        return Err(unsupported(
            line,
            format!("3-D element type {t}: only tetrahedra (C3D4, C3D10) are read"),
        ));
    }
    const LOWER_DIM: [&str; 28] = [
        "T2D", "T3D", "B21", "B22", "B23", "B31", "B32", "B33", "PIPE", "S3", "S4", "S8", "S9",
        "STRI", "M3D", "CPS", "CPE", "CAX", "CGAX", "SAX", "R2D", "R3D", "RAX", "SFM", "SPRING",
        "DASHPOT", "MASS", "ROTARYI",
    ];
    if LOWER_DIM.iter().any(|p| u.starts_with(p)) || u.starts_with("CONN") {
        return Ok(ElemType::Ignored);
    }
    Err(InpError::UnknownElementType {
        path: None,
        line,
        element_type: t.to_owned(),
    })
}

/// Abaqus C3D4 faces as local corner indices: S1 = (1, 2, 3), S2 = (1, 4, 2), S3 = (2, 4, 3),
/// S4 = (3, 4, 1).
const ABAQUS_FACES: [[usize; 3]; 4] = [[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]];

struct Parser {
    model: Model,
    current: usize,
    /// Remaining number of ids that `GENERATE` and references to sets may produce, bounded by
    /// a multiple of the input size (a valid file cannot refer to many more ids than it
    /// defines) so that hostile input cannot exhaust memory.
    budget: usize,
}

fn parse(text: &str) -> Result<Model, InpError> {
    let lines: Vec<&str> = text.lines().collect();
    let mut p = Parser {
        model: Model::default(),
        current: 0,
        budget: text.len().saturating_mul(4).saturating_add(1024),
    };
    p.model.parts.push(Part::default());
    let mut i = 0;
    while let Some(&raw) = lines.get(i) {
        let t = raw.trim();
        let line = i + 1;
        i += 1;
        if t.is_empty() || is_comment(t) {
            continue;
        }
        if !is_keyword(t) {
            return Err(syntax(line, "a keyword line starting with '*'", q(t)));
        }
        // Keyword line, continued after a trailing comma.
        let mut kw_text = t.to_owned();
        while kw_text.ends_with(',') {
            match lines.get(i) {
                Some(next) if !is_keyword(next.trim()) && !is_comment(next.trim()) => {
                    kw_text.push_str(next.trim());
                    i += 1;
                }
                _ => break,
            }
        }
        let kw = parse_keyword(&kw_text, line);
        let mut data = Vec::new();
        while let Some(&raw) = lines.get(i) {
            let t = raw.trim();
            if is_keyword(t) {
                break;
            }
            if !t.is_empty() && !is_comment(t) {
                data.push(data_line(t, i + 1));
            }
            i += 1;
        }
        p.keyword(&kw, &data)?;
    }
    Ok(p.model)
}

impl Parser {
    /// The part being read (`current` always indexes `parts`, which is never empty).
    fn part(&mut self) -> &mut Part {
        &mut self.model.parts[self.current]
    }

    fn keyword(&mut self, kw: &Keyword, data: &[Data]) -> Result<(), InpError> {
        match kw.name.as_str() {
            "NODE" => self.nodes(kw, data),
            "ELEMENT" => self.elements(kw, data),
            "NSET" => self.set(kw, data, true),
            "ELSET" => self.set(kw, data, false),
            "SURFACE" => self.surface(kw, data),
            "SOLID SECTION" => {
                let elset = kw.required("ELSET")?.to_owned();
                self.part().sections.push((elset, kw.line));
                Ok(())
            }
            "PART" => {
                let name = kw.required("NAME")?.to_owned();
                let key = name.to_uppercase();
                if self.model.part_index.contains_key(&key) {
                    return Err(syntax(kw.line, "a part name not used before", q(&name)));
                }
                self.model.parts.push(Part {
                    name,
                    ..Part::default()
                });
                self.current = self.model.parts.len() - 1;
                self.model.part_index.insert(key, self.current);
                Ok(())
            }
            "END PART" | "ASSEMBLY" | "END ASSEMBLY" => {
                self.current = 0;
                Ok(())
            }
            "INSTANCE" => self.instance(kw, data),
            "INCLUDE" => Err(unsupported(
                kw.line,
                "*INCLUDE (merge the included file into the deck)",
            )),
            _ => Ok(()),
        }
    }

    fn nodes(&mut self, kw: &Keyword, data: &[Data]) -> Result<(), InpError> {
        if let Some(sys) = kw.param("SYSTEM") {
            if !sys.eq_ignore_ascii_case("R") {
                return Err(unsupported(
                    kw.line,
                    format!("*NODE, SYSTEM={sys} (only rectangular coordinates)"),
                ));
            }
        }
        let nset = kw.param("NSET").map(str::to_owned);
        let mut ids = Vec::new();
        for d in data {
            let f = &d.fields;
            if f.len() < 4 || f.len() > 7 {
                return Err(syntax(
                    d.line,
                    "a node line 'id, x, y, z'",
                    format!("{} values", f.len()),
                ));
            }
            let get = |k: usize| f.get(k).copied().unwrap_or_default();
            let id = parse_u64(get(0), d.line, "a node id")?;
            let x = [
                parse_f64(get(1), d.line, "x coordinate")?,
                parse_f64(get(2), d.line, "y coordinate")?,
                parse_f64(get(3), d.line, "z coordinate")?,
            ];
            let part = self.part();
            let idx = part.nodes.len();
            if part.node_index.insert(id, idx).is_some() {
                return Err(syntax(
                    d.line,
                    "a node id not defined before",
                    format!("node {id} again"),
                ));
            }
            part.nodes.push(x);
            ids.push(Entry {
                inst: None,
                id,
                line: d.line,
            });
        }
        if let Some(name) = nset {
            self.part().nsets.get_mut(&name).entries.extend(ids);
        }
        Ok(())
    }

    fn elements(&mut self, kw: &Keyword, data: &[Data]) -> Result<(), InpError> {
        let t = kw.required("TYPE")?.to_owned();
        let ty = element_type(&t, kw.line)?;
        let elset = kw
            .param("ELSET")
            .filter(|s| !s.is_empty())
            .map(str::to_owned);
        let mut ids = Vec::new();
        let mut k = 0;
        while let Some(d) = data.get(k) {
            k += 1;
            let line = d.line;
            let mut fields: Vec<&str> = d.fields.clone();
            let mut continued = d.continued;
            let want = match ty {
                ElemType::Tet { nodes } => Some(nodes + 1),
                ElemType::Ignored => None,
            };
            while continued && want.is_none_or(|w| fields.len() < w) {
                match data.get(k) {
                    Some(next) => {
                        fields.extend(next.fields.iter().copied());
                        continued = next.continued;
                        k += 1;
                    }
                    None => break,
                }
            }
            let id = parse_u64(
                fields.first().copied().unwrap_or_default(),
                line,
                "an element id",
            )?;
            let kind = match ty {
                ElemType::Tet { nodes } => {
                    if fields.len() != nodes + 1 {
                        return Err(syntax(
                            line,
                            &format!("{nodes} node ids after the element id of a {t}"),
                            format!("{}", fields.len().saturating_sub(1)),
                        ));
                    }
                    let mut c = [0u64; 4];
                    for (j, s) in fields.iter().skip(1).enumerate() {
                        let n = parse_u64(s, line, "a node id")?;
                        if let Some(slot) = c.get_mut(j) {
                            *slot = n;
                        }
                    }
                    ElemKind::Tet(c, nodes == 10)
                }
                ElemType::Ignored => {
                    for s in fields.iter().skip(1) {
                        parse_u64(s, line, "a node id")?;
                    }
                    ElemKind::Other
                }
            };
            let part = self.part();
            let idx = part.elems.len();
            if part.elem_index.insert(id, idx).is_some() {
                return Err(syntax(
                    line,
                    "an element id not defined before",
                    format!("element {id} again"),
                ));
            }
            part.elems.push(Elem { kind, line });
            ids.push(Entry {
                inst: None,
                id,
                line,
            });
        }
        if let Some(name) = elset {
            let part = self.part();
            let key = name.to_uppercase();
            if !part.element_elsets.iter().any(|e| e.to_uppercase() == key) {
                part.element_elsets.push(name.clone());
            }
            part.elsets.get_mut(&name).entries.extend(ids);
        }
        Ok(())
    }

    /// Members of a set named in a data line: `name` in the current part, or `inst.name` of an
    /// instance's part.
    fn named_set(&mut self, name: &str, nodes: bool, line: usize) -> Result<Vec<Entry>, InpError> {
        let members = self.lookup_set(name, nodes, line)?;
        self.charge(members.len(), line)?;
        Ok(members)
    }

    /// Counts `n` ids copied from a set reference or made by GENERATE against the budget.
    fn charge(&mut self, n: usize, line: usize) -> Result<(), InpError> {
        match self.budget.checked_sub(n) {
            Some(rest) => {
                self.budget = rest;
                Ok(())
            }
            None => Err(syntax(
                line,
                &format!(
                    "at most {} more ids from GENERATE and set references (input size bound)",
                    self.budget
                ),
                format!("{n} ids"),
            )),
        }
    }

    fn instance_id(&self, name: &str, line: usize) -> Result<usize, InpError> {
        self.model
            .instance_index
            .get(&name.to_uppercase())
            .copied()
            .ok_or_else(|| undefined(line, "instance", q(name)))
    }

    fn lookup_set(&self, name: &str, nodes: bool, line: usize) -> Result<Vec<Entry>, InpError> {
        let kind = if nodes { "node set" } else { "element set" };
        let part = self.model.parts.get(self.current);
        fn sets(p: &Part, nodes: bool) -> &Sets {
            if nodes {
                &p.nsets
            } else {
                &p.elsets
            }
        }
        if let Some(set) = part.and_then(|p| sets(p, nodes).get(name)) {
            return Ok(set.entries.clone());
        }
        if let Some((inst, rest)) = name.split_once('.') {
            let index = self.model.instance_index.get(&inst.to_uppercase()).copied();
            let found = index
                .and_then(|i| self.model.instances.get(i))
                .and_then(|ins| self.model.parts.get(ins.part))
                .and_then(|p| sets(p, nodes).get(rest));
            if let Some(set) = found {
                return Ok(set
                    .entries
                    .iter()
                    .map(|e| Entry {
                        inst: e.inst.or(index),
                        ..e.clone()
                    })
                    .collect());
            }
        }
        Err(undefined(line, kind, q(name)))
    }

    fn set(&mut self, kw: &Keyword, data: &[Data], nodes: bool) -> Result<(), InpError> {
        let key = if nodes { "NSET" } else { "ELSET" };
        let name = kw.required(key)?.to_owned();
        if nodes && kw.param("ELSET").is_some() {
            return Err(unsupported(kw.line, "*NSET, ELSET= (list the nodes)"));
        }
        let inst = match kw.param("INSTANCE") {
            Some(n) => Some(self.instance_id(n, kw.line)?),
            None => None,
        };
        let generate = kw.flag("GENERATE");
        let mut entries = Vec::new();
        for d in data {
            if generate {
                let f = &d.fields;
                if f.len() < 2 || f.len() > 3 {
                    return Err(syntax(
                        d.line,
                        "'first, last[, step]' after GENERATE",
                        format!("{} values", f.len()),
                    ));
                }
                let get = |k: usize| f.get(k).copied().unwrap_or_default();
                let first = parse_u64(get(0), d.line, "the first id")?;
                let last = parse_u64(get(1), d.line, "the last id")?;
                let step = if f.len() == 3 {
                    parse_u64(get(2), d.line, "the step")?
                } else {
                    1
                };
                if step == 0 || last < first {
                    return Err(syntax(
                        d.line,
                        "first <= last and step >= 1",
                        format!("{first}, {last}, {step}"),
                    ));
                }
                let count = ((last - first) / step).saturating_add(1);
                self.charge(usize::try_from(count).unwrap_or(usize::MAX), d.line)?;
                let mut id = first;
                while id <= last {
                    entries.push(Entry {
                        inst,
                        id,
                        line: d.line,
                    });
                    match id.checked_add(step) {
                        Some(n) => id = n,
                        None => break,
                    }
                }
            } else {
                for s in &d.fields {
                    if s.is_empty() {
                        continue;
                    }
                    if s.bytes().all(|b| b.is_ascii_digit()) {
                        entries.push(Entry {
                            inst,
                            id: parse_u64(s, d.line, "an id")?,
                            line: d.line,
                        });
                    } else {
                        let mut members = self.named_set(unquote(s), nodes, d.line)?;
                        for m in &mut members {
                            m.inst = m.inst.or(inst);
                        }
                        entries.extend(members);
                    }
                }
            }
        }
        let part = self.part();
        let sets = if nodes {
            &mut part.nsets
        } else {
            &mut part.elsets
        };
        sets.get_mut(&name).entries.extend(entries);
        Ok(())
    }

    fn surface(&mut self, kw: &Keyword, data: &[Data]) -> Result<(), InpError> {
        let ty = kw.param("TYPE").unwrap_or("ELEMENT");
        if !ty.eq_ignore_ascii_case("ELEMENT") {
            tracing::debug!("inp: *SURFACE, TYPE={ty} ignored (line {})", kw.line);
            return Ok(());
        }
        let name = kw.required("NAME")?.to_owned();
        let mut faces = Vec::new();
        for d in data {
            let f = &d.fields;
            let target = f.first().copied().unwrap_or_default();
            let Some(label) = f.get(1).copied() else {
                return Err(unsupported(
                    d.line,
                    format!("surface item {} without a face label S1-S4", q(target)),
                ));
            };
            let face = match label.to_uppercase().as_str() {
                "S1" => 1,
                "S2" => 2,
                "S3" => 3,
                "S4" => 4,
                _ => return Err(syntax(d.line, "a tet face label S1-S4", q(label))),
            };
            if target.is_empty() {
                return Err(syntax(d.line, "an element set or element id", q(target)));
            }
            let members = if target.bytes().all(|b| b.is_ascii_digit()) {
                vec![Entry {
                    inst: None,
                    id: parse_u64(target, d.line, "an element id")?,
                    line: d.line,
                }]
            } else {
                // Resolved now: the set must be defined before the surface.
                self.named_set(unquote(target), false, d.line)?
            };
            faces.extend(members.into_iter().map(|elem| Face {
                elem,
                face,
                line: d.line,
            }));
        }
        self.part().surface_mut(&name).faces.extend(faces);
        Ok(())
    }

    fn instance(&mut self, kw: &Keyword, data: &[Data]) -> Result<(), InpError> {
        let name = kw.required("NAME")?.to_owned();
        let part_name = kw.required("PART")?;
        let Some(&part) = self.model.part_index.get(&part_name.to_uppercase()) else {
            return Err(undefined(kw.line, "part", q(part_name)));
        };
        let mut transform = Transform::IDENTITY;
        for (k, d) in data.iter().enumerate() {
            let vals: Vec<f64> = d
                .fields
                .iter()
                .map(|s| parse_f64(s, d.line, "instance transformation value"))
                .collect::<Result<_, _>>()?;
            match (k, vals.as_slice()) {
                (0, [x, y, z]) => transform.t = [*x, *y, *z],
                (1, [ax, ay, az, bx, by, bz, angle]) => {
                    let dir = [bx - ax, by - ay, bz - az];
                    let len = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
                    if !(len > 0.0 && len.is_finite()) {
                        return Err(syntax(
                            d.line,
                            "two distinct points on the rotation axis",
                            "coincident points",
                        ));
                    }
                    transform.rot = Some((
                        [*ax, *ay, *az],
                        [dir[0] / len, dir[1] / len, dir[2] / len],
                        angle.to_radians(),
                    ));
                }
                (0, _) => {
                    return Err(syntax(
                        d.line,
                        "a translation 'dx, dy, dz'",
                        format!("{} values", vals.len()),
                    ))
                }
                (1, _) => {
                    return Err(syntax(
                        d.line,
                        "a rotation 'ax, ay, az, bx, by, bz, angle'",
                        format!("{} values", vals.len()),
                    ))
                }
                _ => {
                    return Err(syntax(
                        d.line,
                        "*END INSTANCE after at most two data lines",
                        "a third data line",
                    ))
                }
            }
        }
        let key = name.to_uppercase();
        if self.model.instance_index.contains_key(&key) {
            return Err(syntax(
                kw.line,
                "an instance name not used before",
                q(&name),
            ));
        }
        self.model.instances.push(Instance {
            name,
            part,
            transform,
        });
        self.model
            .instance_index
            .insert(key, self.model.instances.len() - 1);
        self.current = 0;
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Flattening into one mesh.

/// One copy of a part in the flattened mesh.
struct Flat<'m> {
    /// Instance name (`None` for the model level).
    name: Option<&'m str>,
    part: &'m Part,
    node_offset: usize,
    /// Global tet index of each element of the part (None for other element types).
    tet_of_elem: Vec<Option<usize>>,
}

/// Display names per kind: `inst.name` for names occurring in several copies.
fn collisions<'m>(
    flats: &[Flat<'m>],
    names: impl Fn(&'m Part) -> Vec<&'m str>,
) -> HashMap<String, usize> {
    let mut count: HashMap<String, usize> = HashMap::new();
    for f in flats {
        let mut seen: Vec<String> = names(f.part).iter().map(|n| n.to_uppercase()).collect();
        seen.sort_unstable();
        seen.dedup();
        for n in seen {
            *count.entry(n).or_default() += 1;
        }
    }
    count
}

fn display(f: &Flat, name: &str, count: &HashMap<String, usize>) -> String {
    match f.name {
        Some(inst) if count.get(&name.to_uppercase()).copied().unwrap_or(0) > 1 => {
            format!("{inst}.{name}")
        }
        _ => name.to_owned(),
    }
}

fn flatten(model: &Model, report: &mut MeshReadReport) -> Result<Mesh, InpError> {
    let mut copies: Vec<(Option<&str>, usize, Transform)> = vec![(None, 0, Transform::IDENTITY)];
    if model.instances.is_empty() {
        for (k, p) in model.parts.iter().enumerate().skip(1) {
            copies.push((Some(p.name.as_str()), k, Transform::IDENTITY));
        }
    } else {
        for ins in &model.instances {
            copies.push((Some(ins.name.as_str()), ins.part, ins.transform));
        }
    }

    let mut mesh = Mesh::default();
    let mut flats: Vec<Flat> = Vec::new();
    // Flat copy of each instance (`Entry::inst` indexes `model.instances`).
    let mut flat_of_instance: Vec<Option<usize>> = Vec::new();
    for (c, &(name, k, transform)) in copies.iter().enumerate() {
        let Some(part) = model.parts.get(k) else {
            continue;
        };
        if c > 0 && !model.instances.is_empty() {
            flat_of_instance.resize(c - 1, None);
            flat_of_instance.push(Some(flats.len()));
        }
        let node_offset = mesh.nodes.len();
        mesh.nodes
            .extend(part.nodes.iter().map(|&x| transform.apply(x)));
        flats.push(Flat {
            name,
            part,
            node_offset,
            tet_of_elem: Vec::new(),
        });
    }
    // Tets (after all nodes, so that indices are final).
    for fi in 0..flats.len() {
        let mut tet_of_elem = Vec::with_capacity(flats[fi].part.elems.len());
        for el in &flats[fi].part.elems {
            match el.kind {
                ElemKind::Tet(ids, quadratic) => {
                    let mut t = [0usize; 4];
                    for (slot, &id) in t.iter_mut().zip(&ids) {
                        let Some(&local) = flats[fi].part.node_index.get(&id) else {
                            return Err(undefined(el.line, "node", id.to_string()));
                        };
                        *slot = flats[fi].node_offset + local;
                    }
                    tet_of_elem.push(Some(mesh.tets.len()));
                    mesh.tets.push(t);
                    if quadratic {
                        report.quadratic_tets += 1;
                    }
                }
                ElemKind::Other => {
                    report.ignored_elements += 1;
                    tet_of_elem.push(None);
                }
            }
        }
        flats[fi].tet_of_elem = tet_of_elem;
    }

    // Resolution of set members: the flat copy an entry refers to.
    let flat_of = |fi: usize, e: &Entry| -> Result<&Flat, InpError> {
        let fi = match e.inst {
            Some(i) => flat_of_instance.get(i).copied().flatten(),
            None => Some(fi),
        };
        fi.and_then(|fi| flats.get(fi))
            .ok_or_else(|| undefined(e.line, "instance", format!("#{}", e.inst.unwrap_or(0))))
    };
    let node_of = |fi: usize, e: &Entry| -> Result<usize, InpError> {
        let f = flat_of(fi, e)?;
        f.part
            .node_index
            .get(&e.id)
            .map(|&l| f.node_offset + l)
            .ok_or_else(|| undefined(e.line, "node", e.id.to_string()))
    };
    // Global tet index of an element entry (None: not a tet).
    let tet_of = |fi: usize, e: &Entry| -> Result<Option<usize>, InpError> {
        let f = flat_of(fi, e)?;
        let local = f
            .part
            .elem_index
            .get(&e.id)
            .ok_or_else(|| undefined(e.line, "element", e.id.to_string()))?;
        Ok(f.tet_of_elem.get(*local).copied().flatten())
    };

    // Regions.
    let elset_count = collisions(&flats, |p| {
        p.elsets.list.iter().map(|s| s.name.as_str()).collect()
    });
    let any_sections = flats.iter().any(|f| !f.part.sections.is_empty());
    let mut region_of_tet: Vec<Option<usize>> = vec![None; mesh.tets.len()];
    let mut region_index: HashMap<String, usize> = HashMap::new();
    let mut done: HashSet<(usize, String)> = HashSet::new();
    for (fi, f) in flats.iter().enumerate() {
        let sources: Vec<(&str, usize)> = if any_sections {
            f.part
                .sections
                .iter()
                .map(|(s, l)| (s.as_str(), *l))
                .collect()
        } else {
            f.part
                .element_elsets
                .iter()
                .map(|s| (s.as_str(), 0))
                .collect()
        };
        for (elset, line) in sources {
            // The set's members are resolved in copy `ctx`.
            let (ctx, set, shown) = match f.part.elsets.get(elset) {
                Some(set) => (fi, set, display(f, &set.name, &elset_count)),
                None => {
                    // `instance.set` at model level.
                    let found = elset.split_once('.').and_then(|(inst, rest)| {
                        let i = model.instance_index.get(&inst.to_uppercase())?;
                        let ci = flat_of_instance.get(*i).copied().flatten()?;
                        let g = flats.get(ci)?;
                        let set = g.part.elsets.get(rest)?;
                        Some((ci, set, display(g, &set.name, &elset_count)))
                    });
                    match found {
                        Some(x) if f.name.is_none() => x,
                        _ => return Err(undefined(line, "element set", q(elset))),
                    }
                }
            };
            if !done.insert((ctx, set.name.to_uppercase())) {
                continue;
            }
            let entries = &set.entries;
            let r = *region_index.entry(shown.to_uppercase()).or_insert_with(|| {
                mesh.regions.push(shown.clone());
                mesh.regions.len() - 1
            });
            for e in entries {
                if let Some(t) = tet_of(ctx, e)? {
                    if let Some(slot) = region_of_tet.get_mut(t) {
                        if slot.is_none() {
                            *slot = Some(r);
                        }
                    }
                }
            }
        }
    }
    let mut tissue = None;
    for slot in region_of_tet {
        let r = match slot {
            Some(r) => r,
            None => *tissue.get_or_insert_with(|| {
                *region_index.entry("TISSUE".to_owned()).or_insert_with(|| {
                    mesh.regions.push("tissue".to_owned());
                    mesh.regions.len() - 1
                })
            }),
        };
        mesh.tet_region.push(r);
    }

    // Node sets.
    let nset_count = collisions(&flats, |p| {
        p.nsets.list.iter().map(|s| s.name.as_str()).collect()
    });
    for (fi, f) in flats.iter().enumerate() {
        for set in &f.part.nsets.list {
            let name = display(f, &set.name, &nset_count);
            let ids = mesh.node_sets.entry(name).or_default();
            let mut seen: HashSet<usize> = ids.iter().copied().collect();
            for e in &set.entries {
                let n = node_of(fi, e)?;
                if seen.insert(n) {
                    ids.push(n);
                }
            }
        }
    }

    // Facet sets.
    let surf_count = collisions(&flats, |p| {
        p.surfaces.iter().map(|s| s.name.as_str()).collect()
    });
    for (fi, f) in flats.iter().enumerate() {
        for s in &f.part.surfaces {
            let name = display(f, &s.name, &surf_count);
            let mut facets = Vec::with_capacity(s.faces.len());
            for face in &s.faces {
                let e = &face.elem;
                let Some(t) = tet_of(fi, e)? else {
                    return Err(syntax(
                        face.line,
                        &format!("a C3D4/C3D10 element for face S{}", face.face),
                        format!("element {} of another type", e.id),
                    ));
                };
                let (Some(tet), Some(local)) = (
                    mesh.tets.get(t),
                    ABAQUS_FACES.get(face.face.saturating_sub(1)),
                ) else {
                    continue;
                };
                facets.push([tet[local[0]], tet[local[1]], tet[local[2]]]);
            }
            mesh.facet_sets.entry(name).or_default().extend(facets);
        }
    }
    Ok(mesh)
}

// ---------------------------------------------------------------------------------------------
// Writing.

/// A name as an Abaqus label: plain labels as they are, others quoted.
fn inp_name(name: &str) -> String {
    let plain = name
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if plain {
        name.to_owned()
    } else {
        let clean: String = name
            .chars()
            .map(|c| match c {
                '"' | ',' | '\n' | '\r' => '_',
                c => c,
            })
            .collect();
        format!("\"{clean}\"")
    }
}

/// Writes ids 16 per line.
fn push_ids(out: &mut String, ids: impl Iterator<Item = usize>) {
    let mut k = 0;
    for id in ids {
        if k > 0 {
            out.push_str(if k % 16 == 0 { ",\n" } else { ", " });
        }
        let _ = write!(out, "{id}");
        k += 1;
    }
    if k > 0 {
        out.push('\n');
    }
}

/// Serializes `mesh` as a mesh-only Abaqus deck (see the module docs).
pub fn write_inp(mesh: &Mesh) -> String {
    let mut out = String::with_capacity(64 * (mesh.nodes.len() + mesh.tets.len()) + 512);
    let _ = writeln!(
        out,
        "** Abaqus input written by mammasim: {} nodes, {} C3D4 tets.\n\
         ** Mesh only: the materials named by the sections are not defined here.\n\
         *HEADING\nmammasim mesh\n*NODE",
        mesh.nodes.len(),
        mesh.tets.len()
    );
    for (i, x) in mesh.nodes.iter().enumerate() {
        let _ = writeln!(out, "{}, {:?}, {:?}, {:?}", i + 1, x[0], x[1], x[2]);
    }
    out.push_str("*ELEMENT, TYPE=C3D4\n");
    for (e, t) in mesh.tets.iter().enumerate() {
        let _ = writeln!(
            out,
            "{}, {}, {}, {}, {}",
            e + 1,
            t[0] + 1,
            t[1] + 1,
            t[2] + 1,
            t[3] + 1
        );
    }
    for (r, name) in mesh.regions.iter().enumerate() {
        let n = inp_name(name);
        let _ = writeln!(out, "*ELSET, ELSET={n}");
        push_ids(
            &mut out,
            mesh.tet_region
                .iter()
                .enumerate()
                .filter(|&(_, &x)| x == r)
                .map(|(e, _)| e + 1),
        );
        let _ = writeln!(out, "*SOLID SECTION, ELSET={n}, MATERIAL={n}");
    }
    for (name, set) in &mesh.node_sets {
        let _ = writeln!(out, "*NSET, NSET={}", inp_name(name));
        push_ids(&mut out, set.iter().map(|&i| i + 1));
    }
    if !mesh.facet_sets.is_empty() {
        // Every tet face -> (tet, Abaqus face number); the first tet wins for shared faces.
        let mut faces: HashMap<[usize; 3], (usize, usize)> = HashMap::new();
        for (e, t) in mesh.tets.iter().enumerate() {
            for (k, f) in ABAQUS_FACES.iter().enumerate() {
                let mut key = [t[f[0]], t[f[1]], t[f[2]]];
                key.sort_unstable();
                faces.entry(key).or_insert((e, k + 1));
            }
        }
        for (name, set) in &mesh.facet_sets {
            let _ = writeln!(out, "*SURFACE, TYPE=ELEMENT, NAME={}", inp_name(name));
            for f in set {
                let mut key = *f;
                key.sort_unstable();
                match faces.get(&key) {
                    Some((e, k)) => {
                        let _ = writeln!(out, "{}, S{k}", e + 1);
                    }
                    None => {
                        let _ = writeln!(out, "** skipped: {f:?} is not a tet face");
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keyword_lines() {
        let kw = parse_keyword(
            "*Solid  section, ELSET=\"left breast\", material=fat, GENERATE",
            3,
        );
        assert_eq!(kw.name, "SOLID SECTION");
        assert_eq!(kw.param("ELSET"), Some("left breast"));
        assert_eq!(kw.param("MATERIAL"), Some("fat"));
        assert!(kw.flag("GENERATE"));
        assert_eq!(kw.line, 3);
        let d = data_line("1, 2,  3,", 9);
        assert_eq!(d.fields, vec!["1", "2", "3"]);
        assert!(d.continued);
    }

    #[test]
    fn names_and_numbers() {
        assert_eq!(inp_name("breast_L-1.a"), "breast_L-1.a");
        assert_eq!(inp_name("left breast"), "\"left breast\"");
        assert_eq!(inp_name("1st, \"x\""), "\"1st_ _x_\"");
        assert_eq!(parse_f64("1.5D+01", 1, "x").unwrap(), 15.0);
        assert!(parse_f64("inf", 1, "x").is_err());
        let r = Transform {
            t: [1.0, 0.0, 0.0],
            rot: Some(([0.0; 3], [0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_2)),
        };
        let p = r.apply([1.0, 0.0, 2.0]);
        assert!(p[0].abs() < 1e-15 && (p[1] - 2.0).abs() < 1e-15 && p[2] == 2.0);
    }
}
