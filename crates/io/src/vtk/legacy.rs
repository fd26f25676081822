//! The legacy `.vtk` reader: `DATASET UNSTRUCTURED_GRID`, ASCII or BINARY (big-endian), 4.x or
//! 5.x cell layout, point, cell and field data, into a [`Grid`] (formats in the `vtk` module
//! docs).

use super::grid::{ranges_from_offsets, Array, Grid};
use std::str::FromStr;

use super::scalar::{decode_floats, decode_ints, parse_ascii, Scalar};
use super::{syntax, Location, VtkErrorKind};
use crate::diagnostics::show;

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
                t.eq_ignore_ascii_case(kw.as_bytes()) && self.b.get(end).is_none_or(|&c| is_ws(c))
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
    fn bytes(&mut self, count: usize, size: usize, what: &str) -> Result<&'a [u8], VtkErrorKind> {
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
        self.read_ascii(count, "an integer", what)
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
        self.read_ascii(count, "a number", what)
    }

    /// `count` ASCII tokens parsed as `T`s (`kind` names them for errors: "an integer", ...).
    fn read_ascii<T: FromStr>(
        &mut self,
        count: usize,
        kind: &str,
        what: &str,
    ) -> Result<Vec<T>, VtkErrorKind> {
        let mut out = Vec::with_capacity(count.min(self.b.len() / 2 + 1));
        for i in 0..count {
            let (pos, tok) = self.token().ok_or_else(|| VtkErrorKind::Count {
                at: self.loc(self.b.len()),
                what: format!("{what} values"),
                expected: count,
                found: i,
            })?;
            let v = parse_ascii(tok)
                .ok_or_else(|| self.err(pos, format!("{kind} ({what})"), show(tok)))?;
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
    fn count(&self, pos: usize, tok: Option<&&[u8]>, what: &str) -> Result<usize, VtkErrorKind> {
        let tok = tok.ok_or_else(|| self.err(pos, format!("{what} (a count)"), "end of line"))?;
        std::str::from_utf8(tok)
            .ok()
            .and_then(|s| s.parse::<usize>().ok())
            .ok_or_else(|| self.err(pos, format!("{what} (a non-negative count)"), show(tok)))
    }

    /// Parses a data-type token.
    fn scalar(&self, pos: usize, tok: Option<&&[u8]>) -> Result<Scalar, VtkErrorKind> {
        let tok = tok
            .ok_or_else(|| self.err(pos, "a data type (float, double, int, ...)", "end of line"))?;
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

/// Parses a legacy `.vtk` file into a grid.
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
        _ => return Err(p.err(pos, "ASCII or BINARY", show(toks.concat()))),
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
                                let dim = p.count(pos, toks.get(2), "TEXTURE_COORDINATES dim")?;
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

#[cfg(test)]
mod tests {
    use super::super::{read_legacy_vtk, VtkErrorKind};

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
}
