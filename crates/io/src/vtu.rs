//! VTK XML UnstructuredGrid (`.vtu`) writer for linear tetrahedra (and triangles, for
//! surfaces), readable by ParaView.
//!
//! Every `DataArray` is inline `format="binary"`: the base64 encoding (standard alphabet, one
//! continuous stream) of a little-endian `UInt64` byte count followed by the little-endian
//! array data, as VTK expects for `header_type="UInt64"` without compression. Points are
//! `Float64` with 3 components, connectivity and offsets `Int64`, cell types `UInt8` = 10
//! (`VTK_TETRA`, node order as in this crate: positive `det[x1 - x0, x2 - x0, x3 - x0]`).

use std::io::{self, Write};

use base64::engine::general_purpose::STANDARD;
use base64::Engine as _;

/// VTK cell type id of the linear tetrahedron.
pub const VTK_TETRA: u8 = 10;
/// VTK cell type id of the linear triangle.
pub const VTK_TRIANGLE: u8 = 5;
/// VTK's cell type of a 2-node line.
pub const VTK_LINE: u8 = 3;

/// A named point or cell array: `values.len() == components * n` (`n` = number of points or
/// cells), stored entity-major (`values[i * components + c]`).
#[derive(Debug, Clone, Copy)]
pub struct VtuField<'a> {
    pub name: &'a str,
    pub components: usize,
    pub values: &'a [f64],
}

/// Raw input bytes per chunk; a multiple of 3 so chunks encode without interior padding.
const CHUNK: usize = 3 * 1024;

/// Streams bytes through base64 in fixed chunks without heap allocation.
struct Base64Chunks<'w, W: Write> {
    w: &'w mut W,
    buf: [u8; CHUNK],
    len: usize,
    out: [u8; CHUNK / 3 * 4],
}

impl<'w, W: Write> Base64Chunks<'w, W> {
    fn new(w: &'w mut W) -> Self {
        Base64Chunks {
            w,
            buf: [0; CHUNK],
            len: 0,
            out: [0; CHUNK / 3 * 4],
        }
    }

    fn push(&mut self, mut bytes: &[u8]) -> io::Result<()> {
        while !bytes.is_empty() {
            let n = (CHUNK - self.len).min(bytes.len());
            self.buf[self.len..self.len + n].copy_from_slice(&bytes[..n]);
            self.len += n;
            bytes = &bytes[n..];
            if self.len == CHUNK {
                self.flush_buf()?;
            }
        }
        Ok(())
    }

    fn flush_buf(&mut self) -> io::Result<()> {
        let n = STANDARD
            .encode_slice(&self.buf[..self.len], &mut self.out)
            .map_err(io::Error::other)?;
        self.w.write_all(&self.out[..n])?;
        self.len = 0;
        Ok(())
    }

    /// Encodes the remaining bytes (with `=` padding).
    fn finish(mut self) -> io::Result<()> {
        if self.len > 0 {
            self.flush_buf()?;
        }
        Ok(())
    }
}

/// Escapes `& < > " '` for use in an XML attribute value.
fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// Writes one binary `DataArray` element: opening tag with `attrs`, base64 of the `u64`
/// byte count `n_bytes` followed by whatever `data` pushes, closing tag.
fn data_array<W: Write>(
    w: &mut W,
    attrs: &str,
    n_bytes: u64,
    data: impl FnOnce(&mut Base64Chunks<'_, W>) -> io::Result<()>,
) -> io::Result<()> {
    write!(w, "        <DataArray {attrs} format=\"binary\">")?;
    let mut enc = Base64Chunks::new(w);
    enc.push(&n_bytes.to_le_bytes())?;
    data(&mut enc)?;
    enc.finish()?;
    writeln!(w, "</DataArray>")
}

fn check_fields(fields: &[VtuField], n: usize, what: &str) -> io::Result<()> {
    for f in fields {
        if f.components == 0 {
            return Err(invalid(format!(
                "{what} field '{}' has 0 components",
                f.name
            )));
        }
        if f.values.len() != f.components * n {
            return Err(invalid(format!(
                "{what} field '{}' has {} values, expected {} ({} components x {n})",
                f.name,
                f.values.len(),
                f.components * n,
                f.components
            )));
        }
    }
    Ok(())
}

fn write_fields<W: Write>(w: &mut W, tag: &str, fields: &[VtuField]) -> io::Result<()> {
    if fields.is_empty() {
        return Ok(());
    }
    writeln!(w, "      <{tag}>")?;
    for f in fields {
        let attrs = format!(
            "type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\"",
            xml_escape(f.name),
            f.components
        );
        data_array(w, &attrs, 8 * f.values.len() as u64, |enc| {
            f.values.iter().try_for_each(|v| enc.push(&v.to_le_bytes()))
        })?;
    }
    writeln!(w, "      </{tag}>")
}

/// Writes a `.vtu` document with one piece holding `points` (mm), the tetrahedra `tets`, and
/// the given point and cell arrays. Fails with `InvalidInput` (before writing anything) when a
/// field length does not match `components * n` or a tet references a missing point.
/// `w` should be buffered (e.g. `BufWriter<File>`); output is written in ~4 KiB pieces.
pub fn write_vtu(
    w: &mut impl Write,
    points: &[[f64; 3]],
    tets: &[[usize; 4]],
    point_data: &[VtuField],
    cell_data: &[VtuField],
) -> io::Result<()> {
    write_cells(w, points, tets, VTK_TETRA, "tet", point_data, cell_data)
}

/// The same with 2-node lines (`VTK_LINE`) as cells: beams such as a bra's under-wires.
pub fn write_vtu_lines(
    w: &mut impl Write,
    points: &[[f64; 3]],
    lines: &[[usize; 2]],
    point_data: &[VtuField],
    cell_data: &[VtuField],
) -> io::Result<()> {
    write_cells(w, points, lines, VTK_LINE, "line", point_data, cell_data)
}

/// The same with triangles (`VTK_TRIANGLE`) as cells: a surface such as a skin or a bra's
/// fabric, its normals by the node order.
pub fn write_vtu_triangles(
    w: &mut impl Write,
    points: &[[f64; 3]],
    triangles: &[[usize; 3]],
    point_data: &[VtuField],
    cell_data: &[VtuField],
) -> io::Result<()> {
    write_cells(
        w,
        points,
        triangles,
        VTK_TRIANGLE,
        "triangle",
        point_data,
        cell_data,
    )
}

fn write_cells<const N: usize>(
    w: &mut impl Write,
    points: &[[f64; 3]],
    cells: &[[usize; N]],
    vtk_type: u8,
    what: &str,
    point_data: &[VtuField],
    cell_data: &[VtuField],
) -> io::Result<()> {
    check_fields(point_data, points.len(), "point")?;
    check_fields(cell_data, cells.len(), "cell")?;
    if let Some(e) = cells
        .iter()
        .position(|t| t.iter().any(|&n| n >= points.len()))
    {
        return Err(invalid(format!(
            "{what} {e} references a point >= {}",
            points.len()
        )));
    }

    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    )?;
    writeln!(w, "  <UnstructuredGrid>")?;
    writeln!(
        w,
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        points.len(),
        cells.len()
    )?;
    write_fields(w, "PointData", point_data)?;
    write_fields(w, "CellData", cell_data)?;

    writeln!(w, "      <Points>")?;
    data_array(
        w,
        "type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"",
        24 * points.len() as u64,
        |enc| {
            points
                .iter()
                .flatten()
                .try_for_each(|v| enc.push(&v.to_le_bytes()))
        },
    )?;
    writeln!(w, "      </Points>")?;

    writeln!(w, "      <Cells>")?;
    data_array(
        w,
        "type=\"Int64\" Name=\"connectivity\"",
        8 * (N * cells.len()) as u64,
        |enc| {
            cells
                .iter()
                .flatten()
                .try_for_each(|&n| enc.push(&(n as i64).to_le_bytes()))
        },
    )?;
    data_array(
        w,
        "type=\"Int64\" Name=\"offsets\"",
        8 * cells.len() as u64,
        |enc| (1..=cells.len()).try_for_each(|e| enc.push(&((N * e) as i64).to_le_bytes())),
    )?;
    data_array(
        w,
        "type=\"UInt8\" Name=\"types\"",
        cells.len() as u64,
        |enc| (0..cells.len()).try_for_each(|_| enc.push(&[vtk_type])),
    )?;
    writeln!(w, "      </Cells>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// Parsed `DataArray`: attributes and decoded payload (header checked and stripped).
    struct Array {
        attrs: BTreeMap<String, String>,
        data: Vec<u8>,
    }

    fn parse_attrs(s: &str) -> BTreeMap<String, String> {
        let mut out = BTreeMap::new();
        let mut rest = s.trim();
        while let Some(eq) = rest.find("=\"") {
            let key = rest[..eq].trim().to_owned();
            let after = &rest[eq + 2..];
            let end = after.find('"').expect("unterminated attribute");
            out.insert(key, after[..end].to_owned());
            rest = &after[end + 1..];
        }
        out
    }

    fn parse_arrays(xml: &str) -> Vec<Array> {
        let mut out = Vec::new();
        let mut rest = xml;
        while let Some(start) = rest.find("<DataArray") {
            let open_end = start + rest[start..].find('>').expect("unterminated tag");
            let attrs = parse_attrs(&rest[start + "<DataArray".len()..open_end]);
            let close = open_end + rest[open_end..].find("</DataArray>").expect("no close");
            let text = rest[open_end + 1..close].trim();
            let bytes = STANDARD.decode(text).expect("valid base64");
            let n = u64::from_le_bytes(bytes[..8].try_into().expect("header")) as usize;
            assert_eq!(n, bytes.len() - 8, "header byte count");
            out.push(Array {
                attrs,
                data: bytes[8..].to_vec(),
            });
            rest = &rest[close..];
        }
        out
    }

    fn f64s(b: &[u8]) -> Vec<f64> {
        b.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect()
    }

    fn i64s(b: &[u8]) -> Vec<i64> {
        b.chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect()
    }

    /// Checks that every open tag is closed in order (ignoring `<?...?>` and `<.../>`).
    fn assert_balanced(xml: &str) {
        let mut stack: Vec<&str> = Vec::new();
        let mut roots = 0;
        let mut rest = xml;
        while let Some(lt) = rest.find('<') {
            let gt = lt + rest[lt..].find('>').expect("unterminated tag");
            let tag = &rest[lt + 1..gt];
            rest = &rest[gt + 1..];
            if tag.starts_with('?') {
                assert!(tag.ends_with('?'));
                continue;
            }
            if let Some(name) = tag.strip_prefix('/') {
                assert_eq!(stack.pop(), Some(name.trim()), "mismatched </{name}>");
                continue;
            }
            if tag.ends_with('/') {
                continue;
            }
            let name = tag.split_whitespace().next().expect("tag name");
            if stack.is_empty() {
                roots += 1;
            }
            stack.push(name);
        }
        assert!(stack.is_empty(), "unclosed {stack:?}");
        assert_eq!(roots, 1);
        assert!(rest.trim().is_empty());
    }

    #[test]
    fn two_tets_round_trip() {
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
        ];
        let tets = [[0, 1, 2, 3], [4, 1, 3, 2]];
        let disp: Vec<f64> = (0..15).map(|i| i as f64 * 0.25 - 1.0).collect();
        let stress = [1.5e3, -f64::MAX];
        let mut buf = Vec::new();
        write_vtu(
            &mut buf,
            &points,
            &tets,
            &[VtuField {
                name: "displacement",
                components: 3,
                values: &disp,
            }],
            &[VtuField {
                name: "von Mises <MPa>",
                components: 1,
                values: &stress,
            }],
        )
        .expect("write");
        let xml = String::from_utf8(buf).expect("utf8");
        assert_balanced(&xml);
        assert!(xml.contains(
            "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
        ));
        assert!(xml.contains("<Piece NumberOfPoints=\"5\" NumberOfCells=\"2\">"));

        let arrays = parse_arrays(&xml);
        let by_name: BTreeMap<&str, &Array> = arrays
            .iter()
            .map(|a| (a.attrs["Name"].as_str(), a))
            .collect();
        assert_eq!(arrays.len(), 6);

        let d = by_name["displacement"];
        assert_eq!(d.attrs["type"], "Float64");
        assert_eq!(d.attrs["NumberOfComponents"], "3");
        assert_eq!(d.attrs["format"], "binary");
        assert_eq!(f64s(&d.data), disp);

        let s = by_name["von Mises &lt;MPa&gt;"];
        assert_eq!(s.attrs["NumberOfComponents"], "1");
        assert_eq!(f64s(&s.data), stress);

        let p = by_name["Points"];
        assert_eq!(p.attrs["NumberOfComponents"], "3");
        assert_eq!(
            f64s(&p.data),
            points.iter().flatten().copied().collect::<Vec<_>>()
        );

        let c = by_name["connectivity"];
        assert_eq!(c.attrs["type"], "Int64");
        assert_eq!(i64s(&c.data), vec![0, 1, 2, 3, 4, 1, 3, 2]);
        let o = by_name["offsets"];
        assert_eq!(i64s(&o.data), vec![4, 8]);
        let t = by_name["types"];
        assert_eq!(t.attrs["type"], "UInt8");
        assert_eq!(t.data, vec![VTK_TETRA, VTK_TETRA]);

        // Point data precedes cell data, which precedes the geometry.
        let pos = |s: &str| xml.find(s).expect(s);
        assert!(pos("<PointData>") < pos("<CellData>"));
        assert!(pos("</CellData>") < pos("<Points>"));
        assert!(pos("</Points>") < pos("<Cells>"));
    }

    #[test]
    fn triangles_carry_their_own_cell_type_and_offsets() {
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        let tris = [[0, 1, 2], [1, 3, 2]];
        let mut buf = Vec::new();
        let cell = [VtuField {
            name: "component",
            components: 1,
            values: &[0.0, 1.0],
        }];
        write_vtu_triangles(&mut buf, &points, &tris, &[], &cell).expect("write");
        let xml = String::from_utf8(buf).expect("utf8");
        assert_balanced(&xml);
        let arrays = parse_arrays(&xml);
        let by_name: BTreeMap<&str, &Array> = arrays
            .iter()
            .map(|a| (a.attrs["Name"].as_str(), a))
            .collect();
        assert_eq!(i64s(&by_name["connectivity"].data), vec![0, 1, 2, 1, 3, 2]);
        assert_eq!(i64s(&by_name["offsets"].data), vec![3, 6]);
        assert_eq!(by_name["types"].data, vec![VTK_TRIANGLE, VTK_TRIANGLE]);
        let mut bad = Vec::new();
        let err = write_vtu_triangles(&mut bad, &points, &[[0, 1, 4]], &[], &[]).unwrap_err();
        assert!(err.to_string().contains("triangle 0"), "{err}");
        assert!(bad.is_empty());
        // lines likewise
        let mut buf = Vec::new();
        write_vtu_lines(&mut buf, &points, &[[0, 1], [1, 3]], &[], &[]).expect("write");
        let xml = String::from_utf8(buf).expect("utf8");
        assert_balanced(&xml);
        let arrays = parse_arrays(&xml);
        let by_name: BTreeMap<&str, &Array> = arrays
            .iter()
            .map(|a| (a.attrs["Name"].as_str(), a))
            .collect();
        assert_eq!(i64s(&by_name["connectivity"].data), vec![0, 1, 1, 3]);
        assert_eq!(i64s(&by_name["offsets"].data), vec![2, 4]);
        assert_eq!(by_name["types"].data, vec![VTK_LINE, VTK_LINE]);
        let err = write_vtu_lines(&mut Vec::new(), &points, &[[0, 9]], &[], &[]).unwrap_err();
        assert!(err.to_string().contains("line 0"), "{err}");
    }

    #[test]
    fn large_array_spans_chunks() {
        // More than one base64 chunk, with a length that is not a multiple of 3 bytes.
        let n = 1000;
        let points: Vec<[f64; 3]> = (0..n)
            .map(|i| [i as f64, (i * i) as f64 * 1e-3, -(i as f64)])
            .collect();
        let tets: Vec<[usize; 4]> = (0..n - 3).map(|i| [i, i + 1, i + 2, i + 3]).collect();
        let mut buf = Vec::new();
        write_vtu(&mut buf, &points, &tets, &[], &[]).expect("write");
        let xml = String::from_utf8(buf).expect("utf8");
        assert_balanced(&xml);
        assert!(!xml.contains("PointData") && !xml.contains("CellData"));
        let arrays = parse_arrays(&xml);
        assert_eq!(
            f64s(&arrays[0].data),
            points.iter().flatten().copied().collect::<Vec<_>>()
        );
        assert_eq!(arrays[1].data.len(), 32 * (n - 3));
        assert_eq!(arrays[3].data.len(), n - 3);
    }

    #[test]
    fn empty_grid() {
        let mut buf = Vec::new();
        write_vtu(&mut buf, &[], &[], &[], &[]).expect("write");
        let xml = String::from_utf8(buf).expect("utf8");
        assert_balanced(&xml);
        assert!(parse_arrays(&xml).iter().all(|a| a.data.is_empty()));
    }

    #[test]
    fn rejects_bad_input() {
        let points = [[0.0; 3]; 4];
        let tets = [[0, 1, 2, 3]];
        let mut buf = Vec::new();
        let bad = [VtuField {
            name: "u",
            components: 3,
            values: &[0.0; 11],
        }];
        let err = write_vtu(&mut buf, &points, &tets, &bad, &[]).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        assert!(err.to_string().contains("'u' has 11 values, expected 12"));
        let zero = [VtuField {
            name: "z",
            components: 0,
            values: &[],
        }];
        assert!(write_vtu(&mut buf, &points, &tets, &[], &zero).is_err());
        assert!(write_vtu(&mut buf, &points, &[[0, 1, 2, 4]], &[], &[]).is_err());
        assert!(buf.is_empty(), "nothing written on invalid input");
    }
}
