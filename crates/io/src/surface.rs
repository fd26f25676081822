//! Triangle surfaces: STL (ASCII and binary) and Wavefront OBJ, read and written.
//!
//! Readers weld duplicate vertices: two vertices closer than [`WELD_TOLERANCE`] times the
//! bounding-box diagonal become one (the first seen), found with a hash grid whose cell is the
//! tolerance (each vertex checks the 27 cells around it), so welding is O(n) expected. Triangles
//! that collapse (two corners welded together) are removed. An STL file is binary when its size
//! is exactly `84 + 50 n`, `n` being the little-endian `u32` at byte 80; otherwise it must be
//! ASCII (`solid ... endsolid`). OBJ `f` statements take `v`, `v/vt`, `v//vn` and `v/vt/vn`
//! references (1-based, or negative = relative to the last vertex read); polygons are
//! fan-triangulated `(0, i, i + 1)`. `g` and `o` name the group of the faces after them
//! ([`read_obj_groups`]: a bra's components); other OBJ statements (`vt`, `vn`, `usemtl`,
//! ...) are ignored; an unknown statement is an error.

use std::fmt::Write as _;
use std::path::Path;

use crate::diagnostics::{read_by_extension, show, FileError};

pub use mammasim_fe::surface::{GroupedSurface, Surface, WELD_TOLERANCE};

/// Where in the input a problem is: a 1-based line (text formats) or a byte offset (binary).
pub use crate::diagnostics::LineOrByte as Pos;

/// Error reading a surface file: the file (when read from a path) and what went wrong.
pub type SurfaceError = FileError<SurfaceErrorKind>;

/// What went wrong reading a surface.
#[derive(Debug, thiserror::Error)]
pub enum SurfaceErrorKind {
    #[error("cannot read file: {0}")]
    Io(#[source] std::io::Error),
    #[error("unknown extension '{extension}' (expected .stl or .obj)")]
    UnknownExtension { extension: String },
    #[error("{at}: expected {expected}, found {found}")]
    Syntax {
        at: Pos,
        expected: String,
        found: String,
    },
    #[error("{at}: coordinate {value} is not finite")]
    NonFinite { at: Pos, value: f64 },
    #[error("{at}: vertex index {index} out of range ({n_vertices} vertices)")]
    IndexOutOfRange {
        at: Pos,
        index: i64,
        n_vertices: usize,
    },
}

fn syntax(at: Pos, expected: impl Into<String>, found: impl Into<String>) -> SurfaceErrorKind {
    SurfaceErrorKind::Syntax {
        at,
        expected: expected.into(),
        found: found.into(),
    }
}

/// Reads a `.stl` or `.obj` file, chosen by the extension (case-insensitive).
pub fn read_surface_file(path: &Path) -> Result<Surface, SurfaceError> {
    read_by_extension(
        path,
        &[("stl", read_stl), ("obj", read_obj)],
        |extension| SurfaceErrorKind::UnknownExtension { extension },
        SurfaceErrorKind::Io,
    )
}

/// Reads an STL surface, binary or ASCII (see the module docs), and welds it.
pub fn read_stl(bytes: &[u8]) -> Result<Surface, SurfaceError> {
    let n = bytes
        .get(80..84)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as u64);
    let mut s = match n {
        Some(n) if bytes.len() as u64 == 84 + 50 * n => read_stl_binary(bytes)?,
        _ => read_stl_ascii(bytes, n)?,
    };
    s.weld(WELD_TOLERANCE);
    Ok(s)
}

fn read_stl_binary(bytes: &[u8]) -> Result<Surface, SurfaceErrorKind> {
    let body = bytes.get(84..).unwrap_or(&[]);
    let mut s = Surface {
        vertices: Vec::with_capacity(body.len() / 50 * 3),
        triangles: Vec::with_capacity(body.len() / 50),
    };
    for (i, rec) in body.chunks_exact(50).enumerate() {
        for k in 0..3 {
            let mut p = [0.0; 3];
            for (c, slot) in p.iter_mut().enumerate() {
                let off = 12 + 12 * k + 4 * c;
                let v = f32::from_le_bytes([rec[off], rec[off + 1], rec[off + 2], rec[off + 3]]);
                if !v.is_finite() {
                    return Err(SurfaceErrorKind::NonFinite {
                        at: Pos::Byte(84 + 50 * i + off),
                        value: v as f64,
                    });
                }
                *slot = v as f64;
            }
            s.vertices.push(p);
        }
        s.triangles.push([3 * i, 3 * i + 1, 3 * i + 2]);
    }
    Ok(s)
}

/// Parses three numbers from `toks` (finite), for error messages naming `what` on `line`.
fn three(toks: &[&[u8]], line: usize, what: &str) -> Result<[f64; 3], SurfaceErrorKind> {
    let mut p = [0.0; 3];
    for (k, slot) in p.iter_mut().enumerate() {
        let tok = toks.get(k).copied().ok_or_else(|| {
            syntax(
                Pos::Line(line),
                format!("3 coordinates after '{what}'"),
                format!("{k}"),
            )
        })?;
        let v = std::str::from_utf8(tok)
            .ok()
            .and_then(|t| t.parse::<f64>().ok())
            .ok_or_else(|| syntax(Pos::Line(line), "a number", show(tok)))?;
        if !v.is_finite() {
            return Err(SurfaceErrorKind::NonFinite {
                at: Pos::Line(line),
                value: v,
            });
        }
        *slot = v;
    }
    Ok(p)
}

/// Splits `bytes` into lines (1-based numbers) of whitespace-separated tokens.
fn lines(bytes: &[u8]) -> impl Iterator<Item = (usize, Vec<&[u8]>)> {
    bytes.split(|&c| c == b'\n').enumerate().map(|(i, l)| {
        (
            i + 1,
            l.split(|c| c.is_ascii_whitespace())
                .filter(|t| !t.is_empty())
                .collect(),
        )
    })
}

fn read_stl_ascii(bytes: &[u8], binary_n: Option<u64>) -> Result<Surface, SurfaceErrorKind> {
    #[derive(PartialEq, Clone, Copy)]
    enum State {
        Start,
        Solid,
        Facet,
        Loop,
        EndLoop,
        Done,
    }
    let mut state = State::Start;
    let mut s = Surface::default();
    let mut in_loop = 0usize;
    let mut last_line = 1;
    for (line, toks) in lines(bytes) {
        last_line = line;
        let Some(first) = toks.first() else { continue };
        let kw = first.to_ascii_lowercase();
        let at = Pos::Line(line);
        let expected = match state {
            State::Start => "'solid'",
            State::Solid | State::Done => "'facet' or 'endsolid'",
            State::Facet => "'outer loop'",
            State::Loop => "'vertex x y z' or 'endloop'",
            State::EndLoop => "'endfacet'",
        };
        let bad = || {
            if state == State::Start {
                let hint = match binary_n {
                    Some(n) => format!(
                        " (or a binary STL: its header claims {n} triangles, i.e. {} bytes, \
                         but the input has {})",
                        84 + 50 * n,
                        bytes.len()
                    ),
                    None => String::new(),
                };
                syntax(at, format!("{expected}{hint}"), show(first))
            } else {
                syntax(at, expected, show(first))
            }
        };
        match (state, kw.as_slice()) {
            (State::Start | State::Done, b"solid") => state = State::Solid,
            (State::Solid, b"facet") => state = State::Facet,
            (State::Solid, b"endsolid") => state = State::Done,
            (State::Facet, b"outer") => {
                if toks.get(1).map(|t| t.to_ascii_lowercase()).as_deref() != Some(b"loop") {
                    return Err(syntax(
                        at,
                        "'outer loop'",
                        show(toks.get(1).copied().unwrap_or(b"")),
                    ));
                }
                state = State::Loop;
                in_loop = 0;
            }
            (State::Loop, b"vertex") => {
                if in_loop == 3 {
                    return Err(syntax(at, "'endloop' after 3 vertices", "a 4th vertex"));
                }
                s.vertices.push(three(&toks[1..], line, "vertex")?);
                in_loop += 1;
            }
            (State::Loop, b"endloop") => {
                if in_loop != 3 {
                    return Err(syntax(at, "3 vertices per facet", format!("{in_loop}")));
                }
                let n = s.vertices.len();
                s.triangles.push([n - 3, n - 2, n - 1]);
                state = State::EndLoop;
            }
            (State::EndLoop, b"endfacet") => state = State::Solid,
            _ => return Err(bad()),
        }
    }
    match state {
        State::Done => Ok(s),
        State::Start => Err(syntax(
            Pos::Line(last_line),
            "'solid' (ASCII STL) or a binary STL",
            "no content",
        )),
        _ => Err(syntax(Pos::Line(last_line), "'endsolid'", "end of file")),
    }
}

/// OBJ statements other than `v` and `f`, accepted and ignored.
const OBJ_IGNORED: [&str; 35] = [
    "vt",
    "vn",
    "vp",
    "l",
    "p",
    "g",
    "o",
    "s",
    "mg",
    "usemtl",
    "mtllib",
    "cstype",
    "deg",
    "bmat",
    "step",
    "curv",
    "curv2",
    "surf",
    "parm",
    "trim",
    "hole",
    "scrv",
    "sp",
    "end",
    "con",
    "bevel",
    "c_interp",
    "d_interp",
    "lod",
    "maplib",
    "usemap",
    "shadow_obj",
    "trace_obj",
    "ctech",
    "stech",
];

/// Reads a Wavefront OBJ surface (see the module docs) and welds it.
pub fn read_obj(bytes: &[u8]) -> Result<Surface, SurfaceError> {
    Ok(read_obj_groups(bytes)?.surface)
}

/// Reads a Wavefront OBJ surface with its groups: each face belongs to the group of the
/// last `g` (its first name) or `o` statement before it. Welded as [`read_obj`], seams
/// between groups shared.
pub fn read_obj_groups(bytes: &[u8]) -> Result<GroupedSurface, SurfaceError> {
    let mut s = Surface::default();
    let mut groups: Vec<String> = Vec::new();
    let mut current: Option<usize> = None;
    let mut face_group: Vec<usize> = Vec::new();
    // (line, vertex index or unresolved positive 1-based index) per polygon corner.
    let mut pending: Vec<(usize, [i64; 3])> = Vec::new();
    for (line, raw_toks) in lines(bytes) {
        // Strip a comment.
        let mut toks = Vec::with_capacity(raw_toks.len());
        for t in raw_toks {
            if let Some(h) = t.iter().position(|&c| c == b'#') {
                if h > 0 {
                    toks.push(&t[..h]);
                }
                break;
            }
            toks.push(t);
        }
        let Some(first) = toks.first() else { continue };
        let at = Pos::Line(line);
        match *first {
            b"v" => s.vertices.push(three(&toks[1..], line, "v")?),
            b"f" | b"fo" => {
                let refs = &toks[1..];
                if refs.len() < 3 {
                    return Err(syntax(
                        at,
                        "a face with at least 3 vertices",
                        format!("{}", refs.len()),
                    )
                    .into());
                }
                let mut ids = Vec::with_capacity(refs.len());
                for r in refs {
                    let v = r.split(|&c| c == b'/').next().unwrap_or(b"");
                    let i = std::str::from_utf8(v)
                        .ok()
                        .and_then(|x| x.parse::<i64>().ok())
                        .filter(|&i| i != 0)
                        .ok_or_else(|| {
                            syntax(
                                at,
                                "a vertex reference 'v', 'v/vt', 'v//vn' or 'v/vt/vn'",
                                show(r),
                            )
                        })?;
                    let idx = if i < 0 {
                        let n = s.vertices.len() as i64;
                        if i < -n {
                            return Err(SurfaceErrorKind::IndexOutOfRange {
                                at,
                                index: i,
                                n_vertices: s.vertices.len(),
                            }
                            .into());
                        }
                        n + i + 1
                    } else {
                        i
                    };
                    ids.push(idx);
                }
                let g = match current {
                    Some(g) => g,
                    None => {
                        groups.push("default".into());
                        current = Some(groups.len() - 1);
                        groups.len() - 1
                    }
                };
                for k in 1..ids.len() - 1 {
                    pending.push((line, [ids[0], ids[k], ids[k + 1]]));
                    face_group.push(g);
                }
            }
            b"g" | b"o" => {
                let name = toks.get(1).map_or_else(
                    || "default".to_string(),
                    |t| String::from_utf8_lossy(t).into(),
                );
                current = Some(match groups.iter().position(|g| *g == name) {
                    Some(i) => i,
                    None => {
                        groups.push(name);
                        groups.len() - 1
                    }
                });
            }
            other => {
                let name = String::from_utf8_lossy(other);
                if !OBJ_IGNORED.contains(&name.as_ref()) {
                    return Err(syntax(
                        at,
                        "an OBJ statement (v, f, vt, vn, g, o, ...)",
                        show(other),
                    )
                    .into());
                }
            }
        }
    }
    let n = s.vertices.len();
    for (line, t) in pending {
        let mut tri = [0usize; 3];
        for (slot, &i) in tri.iter_mut().zip(&t) {
            *slot = usize::try_from(i - 1).ok().filter(|&v| v < n).ok_or(
                SurfaceErrorKind::IndexOutOfRange {
                    at: Pos::Line(line),
                    index: i,
                    n_vertices: n,
                },
            )?;
        }
        s.triangles.push(tri);
    }
    let (_, kept) = s.weld_tracked(WELD_TOLERANCE);
    Ok(GroupedSurface {
        group: kept.iter().map(|&t| face_group[t]).collect(),
        surface: s,
        groups,
    })
}

/// Binary STL: 80-byte header, `u32` triangle count, 50 bytes per triangle (normal and corners
/// as `f32`, attribute 0). Coordinates are rounded to `f32`; corners of triangles referencing
/// missing vertices are written as NaN.
pub fn write_stl_binary(surface: &Surface) -> Vec<u8> {
    let mut out = Vec::with_capacity(84 + 50 * surface.triangles.len());
    let mut header = [b' '; 80];
    let text = b"binary STL written by mammasim";
    header[..text.len()].copy_from_slice(text);
    out.extend_from_slice(&header);
    out.extend_from_slice(&(surface.triangles.len() as u32).to_le_bytes());
    for &t in &surface.triangles {
        for c in surface.normal(t) {
            out.extend_from_slice(&(c as f32).to_le_bytes());
        }
        for p in surface.corners(t) {
            for c in p {
                out.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

/// ASCII STL (solid name `mammasim`), coordinates in shortest round-trip form, so reading it
/// back reproduces them exactly. Corners of triangles referencing missing vertices are NaN.
pub fn write_stl_ascii(surface: &Surface) -> String {
    let mut out = String::with_capacity(200 * surface.triangles.len() + 40);
    out.push_str("solid mammasim\n");
    for &t in &surface.triangles {
        let n = surface.normal(t);
        let _ = writeln!(out, "  facet normal {:e} {:e} {:e}", n[0], n[1], n[2]);
        out.push_str("    outer loop\n");
        for p in surface.corners(t) {
            let _ = writeln!(out, "      vertex {:e} {:e} {:e}", p[0], p[1], p[2]);
        }
        out.push_str("    endloop\n  endfacet\n");
    }
    out.push_str("endsolid mammasim\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weld_uses_relative_tolerance() {
        let mut s = Surface {
            vertices: vec![
                [0.0, 0.0, 0.0],
                [100.0, 0.0, 0.0],
                [0.0, 100.0, 0.0],
                [100.0 + 5e-8, 0.0, 0.0],
                [0.0, 100.0 + 5e-6, 0.0],
            ],
            triangles: vec![[0, 1, 2], [0, 3, 4], [1, 3, 2]],
        };
        // diag = 100 sqrt(2), tol ~ 1.4e-7: vertex 3 welds to 1, vertex 4 does not weld to 2.
        assert_eq!(s.weld(WELD_TOLERANCE), 1);
        assert_eq!(s.vertices.len(), 4);
        assert_eq!(s.triangles, vec![[0, 1, 2], [0, 1, 3]]);
    }

    #[test]
    fn stl_ascii_errors_name_lines() {
        let text = "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0\n";
        match read_stl(text.as_bytes()).unwrap_err().kind {
            SurfaceErrorKind::Syntax { at, .. } => assert_eq!(at, Pos::Line(5)),
            other => panic!("unexpected {other:?}"),
        }
        let text = "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 nan\n";
        assert!(matches!(
            read_stl(text.as_bytes()).unwrap_err().kind,
            SurfaceErrorKind::NonFinite {
                at: Pos::Line(4),
                ..
            }
        ));
        assert!(read_stl(b"solid x\n").is_err(), "missing endsolid");
        assert_eq!(
            read_stl(b"solid x\nendsolid x\n").unwrap(),
            Surface::default()
        );
    }

    #[test]
    fn obj_negative_indices_and_errors() {
        let s = read_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1 # comment\n").unwrap();
        assert_eq!(s.triangles, vec![[0, 1, 2]]);
        let err = read_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n").unwrap_err();
        assert!(matches!(
            err.kind,
            SurfaceErrorKind::IndexOutOfRange {
                at: Pos::Line(4),
                index: 4,
                n_vertices: 3
            }
        ));
        assert!(read_obj(b"v 0 0 0\nf 1 -5 1\n").is_err());
        assert!(read_obj(b"v 0 0\n").is_err());
        assert!(read_obj(b"bogus 1 2 3\n").is_err());
        assert!(read_obj(b"f 1 2\n").is_err());
    }

    /// Groups follow their faces through the welding: two groups exported with their own
    /// copies of the seam's vertices share them after it, and a collapsed face's group goes.
    #[test]
    fn obj_groups_survive_welding() {
        let text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\n\
            g cup_left\nf 1 2 3\n\
            v 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 1 0\n\
            g band extra\nf 4 5 6\nf 6 7 4\n\
            o cup_left\nf 2 5 3\n";
        let g = read_obj_groups(text).unwrap();
        assert_eq!(g.groups, ["cup_left", "band"]);
        assert_eq!(g.surface.vertices.len(), 4, "the seam welded");
        // the face 6-7-4 collapsed (6 and 7 coincide) and went with its group entry
        assert_eq!(g.surface.triangles.len(), 3);
        assert_eq!(g.group, [0, 1, 0]);
        assert_eq!(g.surface.triangles[1], [1, 3, 2]);
        // faces before any group are `default`
        let d = read_obj_groups(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        assert_eq!(d.groups, ["default"]);
        assert_eq!(d.group, [0]);
    }
}
