//! The XML `.vtu` reader: the `VTKFile` document's pieces (points, cells, point, cell and field
//! data) into a [`Grid`], reading ascii `DataArray`s here and binary ones with
//! [`super::data_array`].

use std::str::FromStr;

use super::data_array::{BlockFormat, Src, B64};
use super::grid::{ranges_from_offsets, Array, Grid};
use super::scalar::{decode_floats, decode_ints, parse_ascii, Scalar};
use super::{syntax, Location, VtkErrorKind};
use crate::diagnostics::{show, LineIndex};
use crate::xml::{self, Doc};

/// Shared settings of one document.
struct Ctx<'a> {
    b: &'a [u8],
    /// For cheap [`Location`]s.
    lines: LineIndex,
    doc: Doc,
    blocks: BlockFormat,
}

impl Ctx<'_> {
    fn attr(&self, e: usize, name: &str) -> Option<&str> {
        self.doc.attr(e, name)
    }

    fn loc(&self, e: usize) -> Location {
        self.lines.location(self.doc.pos(e))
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
                for (s, tok) in self.doc.tokens(self.b, e) {
                    if toks.len() == count {
                        return Err(VtkErrorKind::Count {
                            at,
                            what: format!("{what} values"),
                            expected: count,
                            found: count + 1,
                        });
                    }
                    toks.push((s, s + tok.len()));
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
                let expected = count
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
                let bytes = self.blocks.read(&mut src, expected, at, what)?;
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
            (ty, Payload::Bin(bytes)) => {
                decode_ints(&bytes, ty, self.blocks.big_endian, || at, what)
            }
            (ty, Payload::Ascii(toks)) => {
                if !ty.is_int() {
                    return Err(VtkErrorKind::Syntax {
                        at,
                        expected: format!("{what}: an integer type"),
                        found: format!("{ty:?}"),
                    });
                }
                self.parse_tokens(&toks, "an integer", what)
            }
        }
    }

    fn floats(&self, e: usize, count: usize, what: &str) -> Result<(Vec<f64>, bool), VtkErrorKind> {
        match self.payload(e, count, what)? {
            (ty, Payload::Bin(bytes)) => Ok((
                decode_floats(&bytes, ty, self.blocks.big_endian),
                ty.is_int(),
            )),
            (ty, Payload::Ascii(toks)) => {
                let v = self.parse_tokens(&toks, "a number", what)?;
                Ok((v, ty.is_int()))
            }
        }
    }

    /// ASCII tokens (byte ranges of the input) parsed as `T`s (`kind` names them for errors).
    fn parse_tokens<T: FromStr>(
        &self,
        toks: &[(usize, usize)],
        kind: &str,
        what: &str,
    ) -> Result<Vec<T>, VtkErrorKind> {
        toks.iter()
            .map(|&(s, t)| {
                let tok = self.b.get(s..t).unwrap_or(b"");
                parse_ascii(tok)
                    .ok_or_else(|| syntax(self.b, s, format!("{kind} ({what})"), show(tok)))
            })
            .collect()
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
                    let el_name = self.doc.name(e);
                    syntax(
                        self.b,
                        self.doc.pos(e),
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

/// Parses a `.vtu` document into a grid (several pieces concatenated).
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
        lines: LineIndex::new(b),
        doc,
        blocks: BlockFormat {
            header,
            big_endian,
            compressed,
        },
    };
    let doc = &ctx.doc;
    let ug = doc
        .child(root, "UnstructuredGrid")
        .ok_or_else(|| syntax(b, doc.pos(root), "an <UnstructuredGrid> element", "none"))?;
    let mut g = Grid::default();
    if let Some(fd) = doc.child(ug, "FieldData") {
        g.field_arrays = ctx.data_arrays(fd, None, "field")?;
    }
    let mut first = true;
    for piece in doc.children(ug, "Piece") {
        let pat = doc.pos(piece);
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
                        doc.pos(e),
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
                        doc.pos(eo),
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
