//! Readers of issue 3: VTK unstructured grids (XML `.vtu` in every encoding, legacy `.vtk`
//! ASCII/BINARY in the 4.2 and 5.1 layouts), STL/OBJ surfaces and motion-capture traces.
//! Round trips, the shared real NiftySim mesh, malformed inputs, and a deterministic
//! no-panic fuzz run over every reader.

use std::io::Write as _;
use std::path::Path;

use base64::engine::general_purpose::STANDARD;
use base64::Engine as _;

use mammasim::fe::mesh::generate::box_mesh;
use mammasim::fe::mesh::MeshError;
use mammasim::io::surface::{
    read_obj, read_stl, read_surface_file, write_stl_ascii, write_stl_binary, Pos, Surface,
    SurfaceErrorKind,
};
use mammasim::io::trace::{
    read_trace_csv, read_trace_file, read_trc, write_trace_csv, Gap, TraceErrorKind,
};
use mammasim::io::vtk::{read_legacy_vtk, read_vtk_file, read_vtu, VtkErrorKind, VtkMesh};
use mammasim::io::vtu::{write_vtu, VtuField};

const SHARED: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/niftysim-breast-compression/"
);

// ---------------------------------------------------------------------------------------------
// The real mesh
// ---------------------------------------------------------------------------------------------

#[test]
fn real_niftysim_mesh_counts() {
    let path = Path::new(SHARED).join("volmesh3.vtk");
    if !path.exists() {
        eprintln!(
            "note: {} absent; skipping the real-mesh test",
            path.display()
        );
        return;
    }
    let m = read_vtk_file(&path).expect("real mesh reads");
    assert_eq!(m.mesh.n_nodes(), 17_595);
    assert_eq!(m.mesh.n_tets(), 95_865);
    // Regions come from the integer cell scalars "materials" (values 1, 2, 3), the NiftySim
    // element sets of volmesh3-model.xml.
    assert_eq!(m.region_array.as_deref(), Some("materials"));
    assert_eq!(m.mesh.regions, vec!["region_1", "region_2", "region_3"]);
    let count = |r: usize| m.mesh.tet_region.iter().filter(|&&x| x == r).count();
    assert_eq!((count(0), count(1), count(2)), (73_903, 15_119, 6_843));
    assert!(m.skipped_cells.is_empty());
    assert!(m.mesh.facet_sets.is_empty());
    // Point scalars: 1,171 nodes with a fixed z displacement (the chest wall).
    assert_eq!(m.point_data.len(), 1);
    let (name, nc, bc) = &m.point_data[0];
    assert_eq!(
        (name.as_str(), *nc, bc.len()),
        ("boundaryConditions", 1, 17_595)
    );
    assert_eq!(bc.iter().filter(|&&v| v == 1.0).count(), 1_171);
    assert!(m.mesh.volume() > 0.0);
    eprintln!(
        "volmesh3.vtk: {} tets reoriented, volume {:.0} mm^3, warnings {:?}",
        m.reoriented_tets,
        m.mesh.volume(),
        m.warnings
    );

    let c = read_vtk_file(&Path::new(SHARED).join("volmesh3_compressed.vtk"))
        .expect("compressed mesh reads");
    // NiftySim's result: the same tets, compressed node positions, and no cell data.
    assert!(c.mesh.tets == m.mesh.tets, "same topology");
    assert_eq!(c.region_array, None);
    assert_eq!(c.mesh.regions, vec!["tissue"]);
    let ys = |v: &VtkMesh| {
        v.mesh
            .nodes
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), p| {
                (lo.min(p[1]), hi.max(p[1]))
            })
    };
    let (lo, hi) = ys(&m);
    let (clo, chi) = ys(&c);
    assert!(
        (lo - 39.95).abs() < 0.01 && (hi - 166.66).abs() < 0.01,
        "{lo} {hi}"
    );
    assert!(
        (clo - 86.59).abs() < 0.01 && (chi - 151.66).abs() < 0.01,
        "{clo} {chi}"
    );
}

// ---------------------------------------------------------------------------------------------
// VTU
// ---------------------------------------------------------------------------------------------

#[test]
fn vtu_writer_round_trip_keeps_nodes_tets_regions() {
    let mut mesh = box_mesh(30.0, 20.0, 25.0, [3, 2, 3]);
    // Irrational-ish coordinates to check bit-exactness.
    for (i, p) in mesh.nodes.iter_mut().enumerate() {
        p[0] += (i as f64 * 0.37).sin() * 1e-3;
        p[2] -= 1.0 / 3.0;
    }
    mesh.regions = vec!["breast".into(), "pectoralis".into(), "lesion".into()];
    mesh.tet_region = (0..mesh.n_tets()).map(|e| e % 3).collect();
    mesh.validate().expect("valid source mesh");
    let region: Vec<f64> = mesh.tet_region.iter().map(|&r| r as f64).collect();
    let disp: Vec<f64> = (0..3 * mesh.n_nodes()).map(|i| i as f64 * 0.125).collect();
    let mut buf = Vec::new();
    write_vtu(
        &mut buf,
        &mesh.nodes,
        &mesh.tets,
        &[VtuField {
            name: "displacement",
            components: 3,
            values: &disp,
        }],
        &[VtuField {
            name: "region",
            components: 1,
            values: &region,
        }],
    )
    .expect("write");
    let back = read_vtu(&buf).expect("read back");
    assert_eq!(back.mesh.nodes, mesh.nodes, "bit-exact nodes");
    assert_eq!(back.mesh.tets, mesh.tets);
    assert_eq!(back.mesh.tet_region, mesh.tet_region);
    assert_eq!(back.mesh.regions, vec!["region_0", "region_1", "region_2"]);
    assert_eq!(back.region_array.as_deref(), Some("region"));
    assert_eq!(back.reoriented_tets, 0);
    assert_eq!(back.point_data, vec![("displacement".to_owned(), 3, disp)]);
    assert_eq!(back.cell_data, vec![("region".to_owned(), 1, region)]);

    // Through a file, dispatching on the extension.
    let path = std::env::temp_dir().join(format!("mammasim_io_rt_{}.vtu", std::process::id()));
    std::fs::write(&path, &buf).expect("write temp");
    let from_file = read_vtk_file(&path);
    let _ = std::fs::remove_file(&path);
    assert_eq!(from_file.expect("file reads"), back);
}

/// Typed array values for the hand-built test documents.
#[derive(Clone)]
enum Vals {
    F32(Vec<f32>),
    F64(Vec<f64>),
    I32(Vec<i32>),
    I64(Vec<i64>),
    U32(Vec<u32>),
    U64(Vec<u64>),
    U8(Vec<u8>),
}

impl Vals {
    fn ty(&self) -> &'static str {
        match self {
            Vals::F32(_) => "Float32",
            Vals::F64(_) => "Float64",
            Vals::I32(_) => "Int32",
            Vals::I64(_) => "Int64",
            Vals::U32(_) => "UInt32",
            Vals::U64(_) => "UInt64",
            Vals::U8(_) => "UInt8",
        }
    }

    fn bytes(&self, be: bool) -> Vec<u8> {
        macro_rules! enc {
            ($v:expr) => {
                $v.iter()
                    .flat_map(|x| {
                        if be {
                            x.to_be_bytes().to_vec()
                        } else {
                            x.to_le_bytes().to_vec()
                        }
                    })
                    .collect()
            };
        }
        match self {
            Vals::F32(v) => enc!(v),
            Vals::F64(v) => enc!(v),
            Vals::I32(v) => enc!(v),
            Vals::I64(v) => enc!(v),
            Vals::U32(v) => enc!(v),
            Vals::U64(v) => enc!(v),
            Vals::U8(v) => v.clone(),
        }
    }

    fn ascii(&self) -> String {
        fn join<T: std::fmt::Display>(v: &[T]) -> String {
            v.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        }
        match self {
            Vals::F32(v) => join(v),
            Vals::F64(v) => join(v),
            Vals::I32(v) => join(v),
            Vals::I64(v) => join(v),
            Vals::U32(v) => join(v),
            Vals::U64(v) => join(v),
            Vals::U8(v) => join(v),
        }
    }
}

#[derive(Clone, Copy, Debug)]
enum Enc {
    Ascii,
    Binary,
    AppendedRaw,
    AppendedBase64,
}

#[derive(Clone, Copy, Debug)]
struct VtuOpts {
    enc: Enc,
    header64: bool,
    /// zlib block size, `None` for uncompressed.
    zlib: Option<usize>,
    big_endian: bool,
}

fn uint(v: usize, opts: VtuOpts) -> Vec<u8> {
    match (opts.header64, opts.big_endian) {
        (true, false) => (v as u64).to_le_bytes().to_vec(),
        (true, true) => (v as u64).to_be_bytes().to_vec(),
        (false, false) => (v as u32).to_le_bytes().to_vec(),
        (false, true) => (v as u32).to_be_bytes().to_vec(),
    }
}

/// The binary payload of one array as VTK lays it out: `(header, body)`; uncompressed: the
/// byte count then the data; zlib: `[#blocks][block][last][csize...]` then the blocks.
fn payload(data: &[u8], opts: VtuOpts) -> (Vec<u8>, Vec<u8>) {
    match opts.zlib {
        None => (uint(data.len(), opts), data.to_vec()),
        Some(bs) => {
            let blocks: Vec<&[u8]> = data.chunks(bs).collect();
            let compressed: Vec<Vec<u8>> = blocks
                .iter()
                .map(|b| {
                    let mut z =
                        flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
                    z.write_all(b).expect("zlib");
                    z.finish().expect("zlib")
                })
                .collect();
            // Size of a partial last block, 0 when the last block is full.
            let last = data.len() % bs;
            let mut header = uint(blocks.len(), opts);
            header.extend(uint(bs, opts));
            header.extend(uint(last, opts));
            for c in &compressed {
                header.extend(uint(c.len(), opts));
            }
            (header, compressed.concat())
        }
    }
}

/// A VTU document with the given arrays. `cells` = (connectivity, offsets, types).
fn vtu_doc(
    opts: VtuOpts,
    n_points: usize,
    points: &Vals,
    cells: [&Vals; 3],
    point_data: &[(&str, usize, Vals)],
    cell_data: &[(&str, usize, Vals)],
) -> Vec<u8> {
    let mut appended: Vec<u8> = Vec::new();
    let n_cells = match cells[2] {
        Vals::U8(v) => v.len(),
        _ => panic!("types are UInt8 here"),
    };
    let mut array = |name: &str, ncomp: usize, v: &Vals| -> String {
        let head = format!(
            "<DataArray type=\"{}\" Name=\"{name}\" NumberOfComponents=\"{ncomp}\"",
            v.ty()
        );
        match opts.enc {
            Enc::Ascii => format!("{head} format=\"ascii\">\n{}\n</DataArray>\n", v.ascii()),
            Enc::Binary => {
                let (h, body) = payload(&v.bytes(opts.big_endian), opts);
                let text = if opts.zlib.is_some() || opts.big_endian {
                    // VTK encodes the compression header separately from the blocks (some
                    // writers do so for the uncompressed byte count too).
                    format!("{}{}", STANDARD.encode(h), STANDARD.encode(body))
                } else {
                    STANDARD.encode([h, body].concat())
                };
                format!("{head} format=\"binary\">\n  {text}\n</DataArray>\n")
            }
            Enc::AppendedRaw | Enc::AppendedBase64 => {
                let (h, body) = payload(&v.bytes(opts.big_endian), opts);
                let offset = appended.len();
                if matches!(opts.enc, Enc::AppendedRaw) {
                    appended.extend(h);
                    appended.extend(body);
                } else if opts.zlib.is_some() {
                    appended.extend(STANDARD.encode(h).bytes());
                    appended.extend(STANDARD.encode(body).bytes());
                } else {
                    appended.extend(STANDARD.encode([h, body].concat()).bytes());
                }
                format!("{head} format=\"appended\" offset=\"{offset}\"/>\n")
            }
        }
    };
    let mut xml = String::new();
    xml.push_str("<?xml version=\"1.0\"?>\n<!-- hand-built test grid -->\n");
    xml.push_str(&format!(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"{}\" header_type=\"{}\"{}>\n",
        if opts.big_endian { "BigEndian" } else { "LittleEndian" },
        if opts.header64 { "UInt64" } else { "UInt32" },
        if opts.zlib.is_some() { " compressor=\"vtkZLibDataCompressor\"" } else { "" }
    ));
    xml.push_str("<UnstructuredGrid>\n");
    xml.push_str(&format!(
        "<Piece NumberOfPoints=\"{n_points}\" NumberOfCells=\"{n_cells}\">\n"
    ));
    xml.push_str("<PointData>\n");
    for (name, nc, v) in point_data {
        xml.push_str(&array(name, *nc, v));
    }
    xml.push_str("</PointData>\n<CellData>\n");
    for (name, nc, v) in cell_data {
        xml.push_str(&array(name, *nc, v));
    }
    xml.push_str("</CellData>\n<Points>\n");
    xml.push_str(&array("Points", 3, points));
    xml.push_str("</Points>\n<Cells>\n");
    xml.push_str(&array("connectivity", 1, cells[0]));
    xml.push_str(&array("offsets", 1, cells[1]));
    xml.push_str(&array("types", 1, cells[2]));
    xml.push_str("</Cells>\n</Piece>\n</UnstructuredGrid>\n");
    let mut out = xml.into_bytes();
    match opts.enc {
        Enc::AppendedRaw => out.extend_from_slice(b"<AppendedData encoding=\"raw\">\n   _"),
        Enc::AppendedBase64 => out.extend_from_slice(b"<AppendedData encoding=\"base64\">\n   _"),
        _ => {}
    }
    if matches!(opts.enc, Enc::AppendedRaw | Enc::AppendedBase64) {
        out.extend(appended);
        out.extend_from_slice(b"\n</AppendedData>\n");
    }
    out.extend_from_slice(b"</VTKFile>\n");
    out
}

/// Two tets, a boundary triangle and a vertex cell, with point and cell data.
fn small_vtu(opts: VtuOpts) -> Vec<u8> {
    let points = Vals::F32(vec![
        0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0,
    ]);
    let conn = Vals::I64(vec![0, 1, 2, 3, 4, 1, 3, 2, 0, 2, 1, 4]);
    let offsets = Vals::I32(vec![4, 8, 11, 12]);
    let types = Vals::U8(vec![10, 10, 5, 1]);
    vtu_doc(
        opts,
        5,
        &points,
        [&conn, &offsets, &types],
        &[
            (
                "temperature",
                1,
                Vals::F64(vec![36.5, 36.6, 36.7, 36.8, 36.9]),
            ),
            ("id", 1, Vals::U64(vec![10, 11, 12, 13, 14])),
        ],
        &[
            ("pressure", 1, Vals::F64(vec![0.5, 1.5, 9.0, 9.0])),
            ("MaterialIds", 1, Vals::I32(vec![5, 9, 0, 0])),
            ("flags", 2, Vals::U32(vec![1, 2, 3, 4, 5, 6, 7, 8])),
        ],
    )
}

fn check_small(m: &VtkMesh, what: &str) {
    assert_eq!(m.mesh.n_nodes(), 5, "{what}");
    assert_eq!(m.mesh.tets, vec![[0, 1, 2, 3], [4, 1, 3, 2]], "{what}");
    assert_eq!(m.mesh.nodes[4], [1.0, 1.0, 1.0], "{what}");
    assert_eq!(m.mesh.regions, vec!["region_5", "region_9"], "{what}");
    assert_eq!(m.mesh.tet_region, vec![0, 1], "{what}");
    assert_eq!(m.region_array.as_deref(), Some("MaterialIds"), "{what}");
    assert_eq!(m.mesh.facet_sets["surface"], vec![[0, 2, 1]], "{what}");
    assert_eq!(m.skipped_cells.get(&5), Some(&1), "{what}");
    assert_eq!(m.skipped_cells.get(&1), Some(&1), "{what}");
    assert_eq!(m.point_data[0].0, "temperature", "{what}");
    assert_eq!(
        m.point_data[0].2,
        vec![36.5, 36.6, 36.7, 36.8, 36.9],
        "{what}"
    );
    assert_eq!(
        m.point_data[1].2,
        vec![10.0, 11.0, 12.0, 13.0, 14.0],
        "{what}"
    );
    assert_eq!(
        m.cell_data[0],
        ("pressure".to_owned(), 1, vec![0.5, 1.5]),
        "{what}"
    );
    assert_eq!(
        m.cell_data[2],
        ("flags".to_owned(), 2, vec![1.0, 2.0, 3.0, 4.0]),
        "{what}"
    );
}

fn all_vtu_options() -> Vec<VtuOpts> {
    let mut v = Vec::new();
    for enc in [
        Enc::Ascii,
        Enc::Binary,
        Enc::AppendedRaw,
        Enc::AppendedBase64,
    ] {
        for header64 in [false, true] {
            for zlib in [None, Some(16), Some(1 << 15)] {
                for big_endian in [false, true] {
                    if matches!(enc, Enc::Ascii) && (zlib.is_some() || header64 || big_endian) {
                        continue;
                    }
                    v.push(VtuOpts {
                        enc,
                        header64,
                        zlib,
                        big_endian,
                    });
                }
            }
        }
    }
    v
}

#[test]
fn vtu_every_encoding() {
    let opts = all_vtu_options();
    assert_eq!(opts.len(), 1 + 3 * 12);
    for o in opts {
        let doc = small_vtu(o);
        let m = read_vtu(&doc).unwrap_or_else(|e| panic!("{o:?}: {e}"));
        check_small(&m, &format!("{o:?}"));
    }
}

#[test]
fn vtu_zlib_compressed_multi_block() {
    // 60 bytes of Float32 points in 16-byte blocks: 3 full blocks and a 12-byte last one.
    let o = VtuOpts {
        enc: Enc::Binary,
        header64: false,
        zlib: Some(16),
        big_endian: false,
    };
    let doc = small_vtu(o);
    let text = String::from_utf8(doc.clone()).expect("utf8");
    assert!(text.contains("compressor=\"vtkZLibDataCompressor\""));
    check_small(&read_vtu(&doc).expect("compressed reads"), "zlib");

    // A corrupted zlib stream is a decode error naming the array.
    let o = VtuOpts {
        enc: Enc::AppendedRaw,
        ..o
    };
    let mut doc = small_vtu(o);
    let at = doc.len() - 30;
    doc[at] ^= 0xff;
    doc[at + 1] ^= 0xff;
    let err = read_vtu(&doc).unwrap_err();
    assert!(
        matches!(
            err.kind,
            VtkErrorKind::Decode { .. } | VtkErrorKind::Count { .. }
        ),
        "{err}"
    );
}

#[test]
fn vtu_quadratic_tets_keep_corners() {
    // One quadratic tet: 4 corners then 6 mid-edge nodes.
    let mut pts = vec![
        0.0f64, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 2.0,
    ];
    for (a, b) in [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)] {
        for k in 0..3 {
            pts.push(0.5 * (pts[3 * a + k] + pts[3 * b + k]));
        }
    }
    let o = VtuOpts {
        enc: Enc::Binary,
        header64: true,
        zlib: None,
        big_endian: false,
    };
    let doc = vtu_doc(
        o,
        10,
        &Vals::F64(pts),
        [
            &Vals::I64((0..10).collect()),
            &Vals::I64(vec![10]),
            &Vals::U8(vec![24]),
        ],
        &[("u", 1, Vals::F64((0..10).map(f64::from).collect()))],
        &[],
    );
    let mut m = read_vtu(&doc).expect("quadratic tet reads");
    assert_eq!(m.mesh.tets, vec![[0, 1, 2, 3]]);
    assert_eq!(m.mesh.regions, vec!["tissue"]);
    assert_eq!(m.mesh.n_nodes(), 10);
    assert!(!m.warnings.is_empty(), "unused mid-edge nodes are reported");
    assert_eq!(m.remove_unused_nodes(), 6);
    assert_eq!(m.mesh.n_nodes(), 4);
    assert_eq!(m.point_data[0].2, vec![0.0, 1.0, 2.0, 3.0]);
    assert!(m.warnings.is_empty());
    assert!(m.mesh.validate().expect("valid").is_empty());
}

#[test]
fn vtu_malformed() {
    let o = VtuOpts {
        enc: Enc::Ascii,
        header64: false,
        zlib: None,
        big_endian: false,
    };
    let good = String::from_utf8(small_vtu(o)).expect("utf8");
    let cases: Vec<(String, &str)> = vec![
        (good.replace("</Piece>", ""), "mismatched end tag"),
        (good[..good.len() / 2].to_owned(), "truncated"),
        (
            good.replace("NumberOfPoints=\"5\"", "NumberOfPoints=\"6\""),
            "wrong count",
        ),
        (
            good.replace("NumberOfCells=\"4\"", "NumberOfCells=\"x\""),
            "bad attribute",
        ),
        (good.replace("10 10 5 1", "10 10 5 99"), "unknown cell type"),
        (good.replace("10 10 5 1", "10 12 5 1"), "hexahedron"),
        (
            good.replace("0 1 2 3 4 1 3 2", "0 1 2 3 4 1 3 7"),
            "index out of range",
        ),
        (good.replace("4 8 11 12", "4 8 13 12"), "decreasing offsets"),
        (
            good.replace("type=\"Float32\"", "type=\"Float31\""),
            "unknown type",
        ),
        (
            good.replace("UnstructuredGrid\" version", "PolyData\" version"),
            "dataset type",
        ),
        (
            good.replace("0 0 1 1 1 1", "0 0 1 NaN 1 1"),
            "NaN coordinate",
        ),
        (good.replace("0 0 1 1 1 1", "0 0 1 0 0 1"), "degenerate tet"),
        ("garbage".to_owned(), "garbage"),
        (String::new(), "empty"),
    ];
    for (doc, what) in cases {
        let err = read_vtu(doc.as_bytes()).expect_err(what);
        eprintln!("{what}: {err}");
        match (what, &err.kind) {
            (
                "unknown cell type",
                VtkErrorKind::UnknownCellType {
                    cell: 3,
                    cell_type: 99,
                    ..
                },
            )
            | ("hexahedron", VtkErrorKind::UnsupportedCellType { cell: 1, .. })
            | ("index out of range", VtkErrorKind::PointIdOutOfRange { cell: 1, id: 7, .. })
            | ("wrong count", VtkErrorKind::Count { .. })
            | ("unknown type", VtkErrorKind::Unsupported { .. })
            | ("dataset type", VtkErrorKind::Unsupported { .. })
            | ("NaN coordinate", VtkErrorKind::Invalid(MeshError::NonFiniteCoordinate { .. }))
            | ("degenerate tet", VtkErrorKind::Invalid(MeshError::DegenerateTet { .. })) => {}
            ("mismatched end tag" | "truncated" | "bad attribute" | "garbage" | "empty", _)
            | ("decreasing offsets", _) => {
                assert!(
                    matches!(
                        err.kind,
                        VtkErrorKind::Syntax { .. } | VtkErrorKind::Count { .. }
                    ),
                    "{what}: {err}"
                );
            }
            _ => panic!("{what}: unexpected {err:?}"),
        }
    }
    // Positions: the bad attribute is on the <Piece> line.
    let doc = good.replace("NumberOfCells=\"4\"", "NumberOfCells=\"x\"");
    let line = 1 + doc[..doc.find("<Piece").expect("piece")]
        .matches('\n')
        .count();
    match read_vtu(doc.as_bytes()).unwrap_err().kind {
        VtkErrorKind::Syntax { at, .. } => assert_eq!(at.line, line),
        other => panic!("unexpected {other:?}"),
    }
}

// ---------------------------------------------------------------------------------------------
// Legacy VTK
// ---------------------------------------------------------------------------------------------

const LEGACY_42: &str = "# vtk DataFile Version 4.2
two tets, 4.2 layout
ASCII
DATASET UNSTRUCTURED_GRID
FIELD FieldData 1
TIME 1 1 double
0.25
POINTS 5 float
0 0 0 1 0 0 0 1 0
0 0 1 1 1 1
CELLS 4 16
4 0 1 2 3
4 4 1 2 3
3 0 2 1
1 4
CELL_TYPES 4
10
10
5
1
CELL_DATA 4
SCALARS MaterialIds int 1
LOOKUP_TABLE default
5 9 0 0
SCALARS pressure double
LOOKUP_TABLE default
0.5 1.5 9 9
POINT_DATA 5
SCALARS temperature double 1
LOOKUP_TABLE default
36.5 36.6 36.7 36.8 36.9
VECTORS displacement float
0 0 0 0.1 0 0 0 0.2 0 0 0 0.3 0.1 0.1 0.1
";

const LEGACY_51: &str = "# vtk DataFile Version 5.1
two tets, 5.1 layout
ASCII
DATASET UNSTRUCTURED_GRID
POINTS 5 double
0 0 0 1 0 0 0 1 0 
0 0 1 1 1 1 
METADATA
INFORMATION 0

CELLS 5 12
OFFSETS vtktypeint64
0 4 8 11 12 
CONNECTIVITY vtktypeint64
0 1 2 3 4 1 3 2 0 2 1 
4 
CELL_TYPES 4
10
10
5
1

CELL_DATA 4
FIELD FieldData 2
pressure 1 4 double
0.5 1.5 9 9 
METADATA
INFORMATION 0

MaterialIds 1 4 int
5 9 0 0 
POINT_DATA 5
SCALARS temperature double
LOOKUP_TABLE default
36.5 36.6 36.7 36.8 36.9 
VECTORS displacement float
0 0 0 0.1 0 0 0 0.2 0 0 0 0.3 0.1 0.1 0.1
";

fn check_legacy(m: &VtkMesh, what: &str) {
    assert_eq!(m.mesh.n_nodes(), 5, "{what}");
    // The 4.2 sample lists tet 1 inverted; it is reoriented.
    assert_eq!(m.mesh.tets, vec![[0, 1, 2, 3], [4, 1, 3, 2]], "{what}");
    assert_eq!(m.mesh.regions, vec!["region_5", "region_9"], "{what}");
    assert_eq!(m.mesh.tet_region, vec![0, 1], "{what}");
    assert_eq!(m.mesh.facet_sets["surface"], vec![[0, 2, 1]], "{what}");
    assert_eq!(m.skipped_cells.values().sum::<usize>(), 2, "{what}");
    let find = |name: &str, v: &[(String, usize, Vec<f64>)]| {
        v.iter()
            .find(|a| a.0 == name)
            .cloned()
            .unwrap_or_else(|| panic!("{what}: no array {name}"))
    };
    assert_eq!(find("pressure", &m.cell_data).2, vec![0.5, 1.5], "{what}");
    assert_eq!(find("temperature", &m.point_data).2[4], 36.9, "{what}");
    let d = find("displacement", &m.point_data);
    assert_eq!(d.1, 3, "{what}");
    assert!((d.2[14] - 0.1).abs() < 1e-7, "{what}");
}

#[test]
fn legacy_42_and_51_ascii() {
    let m = read_legacy_vtk(LEGACY_42.as_bytes()).expect("4.2");
    check_legacy(&m, "4.2");
    assert_eq!(m.reoriented_tets, 1);
    assert_eq!(m.field_data, vec![("TIME".to_owned(), 1, vec![0.25])]);
    let m = read_legacy_vtk(LEGACY_51.as_bytes()).expect("5.1");
    check_legacy(&m, "5.1");
    assert_eq!(m.reoriented_tets, 0);
    // Keywords are case-insensitive and CRLF line ends are accepted.
    let crlf = LEGACY_51
        .replace('\n', "\r\n")
        .replace("CELL_TYPES", "cell_types");
    check_legacy(&read_legacy_vtk(crlf.as_bytes()).expect("crlf"), "crlf");
}

/// The same grid as the ASCII samples, as BINARY (big-endian), in either cell layout.
fn legacy_binary(v5: bool) -> Vec<u8> {
    let mut out = Vec::new();
    let version = if v5 { "5.1" } else { "4.2" };
    out.extend(
        format!("# vtk DataFile Version {version}\nbinary\nBINARY\nDATASET UNSTRUCTURED_GRID\n")
            .bytes(),
    );
    out.extend(b"POINTS 5 double\n");
    for v in [
        0.0f64, 0., 0., 1., 0., 0., 0., 1., 0., 0., 0., 1., 1., 1., 1.,
    ] {
        out.extend(v.to_be_bytes());
    }
    if v5 {
        out.extend(b"\nCELLS 5 12\nOFFSETS vtktypeint64\n");
        for v in [0i64, 4, 8, 11, 12] {
            out.extend(v.to_be_bytes());
        }
        out.extend(b"\nCONNECTIVITY vtktypeint64\n");
        for v in [0i64, 1, 2, 3, 4, 1, 3, 2, 0, 2, 1, 4] {
            out.extend(v.to_be_bytes());
        }
    } else {
        out.extend(b"\nCELLS 4 16\n");
        for v in [4i32, 0, 1, 2, 3, 4, 4, 1, 3, 2, 3, 0, 2, 1, 1, 4] {
            out.extend(v.to_be_bytes());
        }
    }
    out.extend(b"\nCELL_TYPES 4\n");
    for v in [10i32, 10, 5, 1] {
        out.extend(v.to_be_bytes());
    }
    out.extend(b"\nCELL_DATA 4\nSCALARS MaterialIds int 1\nLOOKUP_TABLE default\n");
    for v in [5i32, 9, 0, 0] {
        out.extend(v.to_be_bytes());
    }
    out.extend(b"\nFIELD FieldData 1\npressure 1 4 float\n");
    for v in [0.5f32, 1.5, 9.0, 9.0] {
        out.extend(v.to_be_bytes());
    }
    out.extend(b"\nPOINT_DATA 5\nSCALARS temperature double\nLOOKUP_TABLE default\n");
    for v in [36.5f64, 36.6, 36.7, 36.8, 36.9] {
        out.extend(v.to_be_bytes());
    }
    out.extend(b"\nVECTORS displacement float\n");
    for v in [
        0f32, 0., 0., 0.1, 0., 0., 0., 0.2, 0., 0., 0., 0.3, 0.1, 0.1, 0.1,
    ] {
        out.extend(v.to_be_bytes());
    }
    out.extend(b"\n");
    out
}

#[test]
fn legacy_binary_both_layouts() {
    for v5 in [false, true] {
        let m = read_legacy_vtk(&legacy_binary(v5)).expect("binary");
        check_legacy(&m, if v5 { "binary 5.1" } else { "binary 4.2" });
    }
    // Truncated binary data: a count error with the byte offset of the block.
    let b = legacy_binary(true);
    let cut = b.len() - 40;
    match read_legacy_vtk(&b[..cut]).unwrap_err().kind {
        VtkErrorKind::Count { at, found, .. } => {
            assert!(at.byte < cut);
            assert!(found < 60);
        }
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn legacy_malformed() {
    let cases: Vec<(String, &str)> = vec![
        (
            LEGACY_42.replace("# vtk DataFile", "# vtk DataFiel"),
            "magic",
        ),
        (LEGACY_42.replace("ASCII", "TEXT"), "format"),
        (
            LEGACY_42.replace("UNSTRUCTURED_GRID", "POLYDATA"),
            "dataset",
        ),
        (LEGACY_42.replace("CELLS 4 16", "CELLS 4 17"), "cells size"),
        (LEGACY_42.replace("CELLS 4 16", "CELLS 5 16"), "cells count"),
        (
            LEGACY_42.replace("CELL_TYPES 4", "CELL_TYPES 3"),
            "types count",
        ),
        (
            LEGACY_42.replace("CELL_DATA 4", "CELL_DATA 5"),
            "cell data count",
        ),
        (LEGACY_42.replace("4 4 1 2 3", "4 4 1 2 5"), "index"),
        (
            LEGACY_42.replace("4 4 1 2 3", "4 4 1 2 -1"),
            "negative index",
        ),
        (LEGACY_42.replace("10\n10\n5", "10\n13\n5"), "wedge"),
        (
            LEGACY_42.replace("10\n10\n5", "10\n10\n77777"),
            "unknown type",
        ),
        (LEGACY_42.replace("0 0 1 1 1 1", "0 0 1 1 nan 1"), "nan"),
        (
            LEGACY_42.replace("POINTS 5 float", "POINTS 5 floot"),
            "data type",
        ),
        (
            LEGACY_42.replace("POINTS 5 float", "POINTS 99999999999999999 float"),
            "huge",
        ),
        (LEGACY_42.replace("VECTORS", "VECTOR"), "keyword"),
        (LEGACY_51.replace("0 4 8 11 12", "0 4 8 13 12"), "offsets"),
        (
            LEGACY_51.replace("0 4 8 11 12", "1 4 8 11 12"),
            "offset zero",
        ),
        (
            LEGACY_51.replace("CONNECTIVITY", "CONNECTIVITIES"),
            "connectivity",
        ),
        (LEGACY_42[..300].to_owned(), "truncated"),
        ("\u{0}\u{1}\u{2}".to_owned(), "garbage"),
    ];
    for (doc, what) in cases {
        let err = read_legacy_vtk(doc.as_bytes()).expect_err(what);
        eprintln!("{what}: {err}");
        let ok = match what {
            "index" | "negative index" => {
                matches!(err.kind, VtkErrorKind::PointIdOutOfRange { .. })
            }
            "wedge" => matches!(
                err.kind,
                VtkErrorKind::UnsupportedCellType { cell_type: 13, .. }
            ),
            "unknown type" => {
                matches!(
                    err.kind,
                    VtkErrorKind::UnknownCellType {
                        cell_type: 77777,
                        ..
                    }
                )
            }
            "nan" => matches!(
                err.kind,
                VtkErrorKind::Invalid(MeshError::NonFiniteCoordinate { .. })
            ),
            "dataset" => matches!(err.kind, VtkErrorKind::Unsupported { .. }),
            _ => matches!(
                err.kind,
                VtkErrorKind::Syntax { .. } | VtkErrorKind::Count { .. }
            ),
        };
        assert!(ok, "{what}: {err:?}");
    }
    // The line of a bad token.
    let doc = LEGACY_42.replace("0.5 1.5 9 9", "0.5 1.5 nine 9");
    match read_legacy_vtk(doc.as_bytes()).unwrap_err().kind {
        VtkErrorKind::Syntax { at, found, .. } => {
            assert_eq!(at.line, 27);
            assert_eq!(found, "'nine'");
        }
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn file_errors_name_the_path() {
    let err = read_vtk_file(Path::new("/nonexistent/mesh.vtk")).unwrap_err();
    assert!(matches!(err.kind, VtkErrorKind::Io(_)));
    assert!(
        err.to_string().starts_with("/nonexistent/mesh.vtk: "),
        "{err}"
    );
    let err = read_vtk_file(Path::new("mesh.msh")).unwrap_err();
    assert!(matches!(err.kind, VtkErrorKind::UnknownExtension { .. }));
    let path = std::env::temp_dir().join(format!("mammasim_io_bad_{}.vtk", std::process::id()));
    std::fs::write(&path, LEGACY_42.replace("4 4 1 2 3", "4 4 1 2 x")).expect("write temp");
    let err = read_vtk_file(&path).unwrap_err();
    let _ = std::fs::remove_file(&path);
    assert_eq!(err.path.as_deref(), Some(path.as_path()));
    let msg = err.to_string();
    assert!(msg.contains("line 13"), "{msg}");
    assert!(msg.contains(&path.display().to_string()), "{msg}");

    assert!(read_surface_file(Path::new("/nonexistent/a.stl")).is_err());
    assert!(read_trace_file(Path::new("/nonexistent/a.trc"))
        .unwrap_err()
        .to_string()
        .contains("/nonexistent/a.trc"));
}

// ---------------------------------------------------------------------------------------------
// Surfaces
// ---------------------------------------------------------------------------------------------

fn cube(scale: f64, offset: f64) -> Surface {
    let mut vertices = Vec::new();
    for z in [0.0, 1.0] {
        for (x, y) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            vertices.push([x * scale + offset, y * scale + offset, z * scale + offset]);
        }
    }
    Surface {
        vertices,
        triangles: vec![
            [0, 2, 1],
            [0, 3, 2],
            [4, 5, 6],
            [4, 6, 7],
            [0, 1, 5],
            [0, 5, 4],
            [3, 7, 6],
            [3, 6, 2],
            [0, 4, 7],
            [0, 7, 3],
            [1, 2, 6],
            [1, 6, 5],
        ],
    }
}

/// Triangles as coordinate triples, each rotated to start at its smallest corner (keeping the
/// orientation), sorted: comparable across vertex numberings.
fn canonical(s: &Surface) -> Vec<[[f64; 3]; 3]> {
    let mut out: Vec<[[f64; 3]; 3]> = s
        .triangles
        .iter()
        .map(|t| {
            let c = t.map(|v| s.vertices[v]);
            let k = (0..3)
                .min_by(|&a, &b| c[a].partial_cmp(&c[b]).expect("finite"))
                .expect("3 corners");
            [c[k], c[(k + 1) % 3], c[(k + 2) % 3]]
        })
        .collect();
    out.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    out
}

#[test]
fn stl_round_trips_weld_the_cube() {
    let c = cube(0.1, 1.0 / 3.0);
    let ascii = write_stl_ascii(&c);
    assert!(ascii.starts_with("solid mammasim\n"));
    let back = read_stl(ascii.as_bytes()).expect("ascii");
    assert_eq!(back.vertices.len(), 8);
    assert_eq!(back.triangles.len(), 12);
    assert_eq!(canonical(&back), canonical(&c), "ascii is exact");

    let bin = write_stl_binary(&c);
    assert_eq!(bin.len(), 84 + 50 * 12);
    let back = read_stl(&bin).expect("binary");
    assert_eq!(back.vertices.len(), 8);
    assert_eq!(back.triangles.len(), 12);
    let mut c32 = c.clone();
    for p in &mut c32.vertices {
        *p = p.map(|x| x as f32 as f64);
    }
    assert_eq!(canonical(&back), canonical(&c32), "binary is exact to f32");
    // Normals are written: the first facet of the cube points down.
    let nz = f32::from_le_bytes([bin[92], bin[93], bin[94], bin[95]]);
    assert_eq!(nz, -1.0);

    // A binary file whose header starts with "solid" is still binary (size rule).
    let mut tricky = bin.clone();
    tricky[..5].copy_from_slice(b"solid");
    assert_eq!(read_stl(&tricky).expect("binary").triangles.len(), 12);

    // Near-duplicates within 1e-9 of the diagonal weld; farther ones do not.
    let near = ascii.replacen(
        "vertex 3.333333333333333e-1",
        "vertex 3.3333333333333337e-1",
        1,
    );
    assert_ne!(near, ascii);
    assert_eq!(read_stl(near.as_bytes()).expect("near").vertices.len(), 8);
    let mut far = c.clone();
    far.vertices
        .push([c.vertices[0][0] + 1e-6, c.vertices[0][1], c.vertices[0][2]]);
    far.triangles[0][0] = 8;
    let back = read_stl(write_stl_ascii(&far).as_bytes()).expect("far");
    assert_eq!(back.vertices.len(), 9);
}

#[test]
fn obj_quads_and_reference_forms() {
    let obj = "# cube as quads\n\
mtllib cube.mtl\n\
o cube\n\
v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
v 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
v 1 0 0\n\
vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
vn 0 0 1\n\
usemtl skin\ns off\n\
f 1/1/1 4/4/1 3/3/1 2/2/1\n\
f 5/1/1 6/2/1 7/3/1 8/4/1\n\
f 1//1 9//1 6//1 5//1\n\
f 4/1 8/2 7/3 3/4\n\
f -9 -5 -2 -6\n\
f 2 3 7 6 # trailing comment\n";
    let s = read_obj(obj.as_bytes()).expect("obj");
    assert_eq!(s.vertices.len(), 8, "duplicate vertex 9 welds to vertex 2");
    assert_eq!(s.triangles.len(), 12);
    assert_eq!(canonical(&s), canonical(&cube(1.0, 0.0)));
    // Fan triangulation of the first quad (1 4 3 2): (1 4 3), (1 3 2).
    assert_eq!(s.triangles[0], [0, 3, 2]);
    assert_eq!(s.triangles[1], [0, 2, 1]);
    // "f 1/1/1 2/2/2 3/3/3 4/4/4" exactly.
    let q =
        read_obj(b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1/1/1 2/2/2 3/3/3 4/4/4\n").expect("quad");
    assert_eq!(q.triangles, vec![[0, 1, 2], [0, 2, 3]]);
}

#[test]
fn surface_malformed() {
    let stl_cases: Vec<(Vec<u8>, &str)> = vec![
        (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\n".to_vec(), "2 vertices"),
        (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nvertex 1 1 0\n".to_vec(), "4 vertices"),
        (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 e 0\n".to_vec(), "bad number"),
        (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 inf 0\n".to_vec(), "inf"),
        (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n".to_vec(), "truncated"),
        (b"hello world".to_vec(), "garbage"),
        (write_stl_binary(&cube(1.0, 0.0))[..500].to_vec(), "truncated binary"),
        (Vec::new(), "empty"),
    ];
    for (bytes, what) in stl_cases {
        let err = read_stl(&bytes).expect_err(what);
        eprintln!("stl {what}: {err}");
        match (what, &err.kind) {
            (
                "inf",
                SurfaceErrorKind::NonFinite {
                    at: Pos::Line(5), ..
                },
            ) => {}
            ("inf", _) => panic!("{what}: {err:?}"),
            (_, SurfaceErrorKind::Syntax { .. }) => {}
            _ => panic!("{what}: {err:?}"),
        }
    }
    let mut nan = write_stl_binary(&cube(1.0, 0.0));
    nan[84 + 50 + 12..84 + 50 + 16].copy_from_slice(&f32::NAN.to_le_bytes());
    assert!(matches!(
        read_stl(&nan).unwrap_err().kind,
        SurfaceErrorKind::NonFinite {
            at: Pos::Byte(146),
            ..
        }
    ));
    let obj_cases: [(&[u8], &str); 6] = [
        (b"v 0 0 0\nv 1 0 0\nf 1 2 3\n", "index"),
        (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", "zero index"),
        (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x/1\n", "bad ref"),
        (b"v 0 zero 0\n", "bad vertex"),
        (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "short face"),
        (b"\xff\xfe garbage\n", "garbage"),
    ];
    for (bytes, what) in obj_cases {
        let err = read_obj(bytes).expect_err(what);
        eprintln!("obj {what}: {err}");
        if what == "index" {
            assert!(matches!(
                err.kind,
                SurfaceErrorKind::IndexOutOfRange {
                    at: Pos::Line(3),
                    index: 3,
                    n_vertices: 2
                }
            ));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Traces
// ---------------------------------------------------------------------------------------------

const TRC: &str = "PathFileType\t4\t(X/Y/Z)\tbreast.trc\n\
DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n\
100.00\t100.00\t6\t2\tm\t100.00\t1\t6\n\
Frame#\tTime\tNIP_L\t\t\tSTRN\t\t\n\
\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\
\n\
1\t0.00\t0.1\t0.2\t0.3\t0\t0\t0\n\
2\t0.01\t\t\t\t0\t0\t0.001\n\
3\t0.02\t\t\t\t0\t0\t0.002\n\
4\t0.03\t0.1\t0.2\t0.3\t0\t0\n\
5\t0.04\t0.1\t0.2\t0.35\n\
6\t0.05\t0.1\t0.2\t0.4\t0\t0\t0.005\n";

#[test]
fn trc_with_gaps() {
    let t = read_trc(TRC.as_bytes()).expect("trc");
    assert_eq!(t.rate_hz, 100.0);
    assert_eq!(t.markers, vec!["NIP_L", "STRN"]);
    assert_eq!(t.time_s, vec![0.0, 0.01, 0.02, 0.03, 0.04, 0.05]);
    // Units m -> mm.
    assert_eq!(t.positions_mm[0][0], [100.0, 200.0, 300.0]);
    assert_eq!(t.positions_mm[1][5], [0.0, 0.0, 5.0]);
    // Empty cells are NaN, not zero.
    assert!(t.positions_mm[0][1].iter().all(|c| c.is_nan()));
    assert!(
        t.positions_mm[1][3].iter().all(|c| c.is_nan()),
        "partial marker is missing"
    );
    assert_eq!(
        t.gaps,
        vec![
            Gap {
                marker: 0,
                first_frame: 1,
                last_frame: 2
            },
            Gap {
                marker: 1,
                first_frame: 3,
                last_frame: 4
            },
        ]
    );

    // CSV round trip keeps everything (the rate is recomputed from the times).
    let csv = write_trace_csv(&t);
    assert!(csv.starts_with("time,NIP_L_x,NIP_L_y,NIP_L_z,STRN_x,STRN_y,STRN_z\n"));
    assert!(csv.contains("\n0.01,,,,0,0,1\n"), "{csv}");
    let back = read_trace_csv(csv.as_bytes()).expect("csv");
    assert_eq!(back.markers, t.markers);
    assert_eq!(back.time_s, t.time_s);
    assert_eq!(back.gaps, t.gaps);
    assert!((back.rate_hz - 100.0).abs() < 1e-9);
    for (a, b) in back
        .positions_mm
        .iter()
        .flatten()
        .zip(t.positions_mm.iter().flatten())
    {
        for k in 0..3 {
            assert!(a[k] == b[k] || (a[k].is_nan() && b[k].is_nan()));
        }
    }
}

#[test]
fn csv_trace_columns() {
    let csv = "Frame,T,a_Z,a_x,a_y,b_x,b_y,b_z\n\
0,0.0,3,1,2,,,\n\
1,0.5,6,4,5,7,8,9\n";
    let t = read_trace_csv(csv.as_bytes()).expect("csv");
    assert_eq!(t.markers, vec!["a", "b"]);
    assert_eq!(t.rate_hz, 2.0);
    assert_eq!(t.positions_mm[0], vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
    assert_eq!(
        t.gaps,
        vec![Gap {
            marker: 1,
            first_frame: 0,
            last_frame: 0
        }]
    );
}

#[test]
fn trace_malformed() {
    let trc_cases: Vec<(String, &str)> = vec![
        (TRC.replace("PathFileType", "PathType"), "magic"),
        (TRC.replace("\t6\t2\tm", "\t7\t2\tm"), "frames"),
        (TRC.replace("\t6\t2\tm", "\t6\t3\tm"), "markers"),
        (TRC.replace("\t6\t2\tm", "\t6\t2\tinch"), "units"),
        (TRC.replace("100.00\t100.00", "fast\t100.00"), "rate"),
        (
            TRC.replace("0.1\t0.2\t0.3\t0\t0\t0\n", "0.1\t0.2\tx\t0\t0\t0\n"),
            "coordinate",
        ),
        (TRC.replace("4\t0.03", "4\t0.01"), "time order"),
        (
            TRC.replace("6\t0.05\t0.1", "6\t0.05\t0.1\t0\t0\t0\t0\t9\t0.1"),
            "extra columns",
        ),
        (TRC[..200].to_owned(), "truncated"),
        ("\u{1}\u{2}".to_owned(), "garbage"),
    ];
    for (doc, what) in trc_cases {
        let err = read_trc(doc.as_bytes()).expect_err(what);
        eprintln!("trc {what}: {err}");
        let ok = match what {
            "frames" | "markers" => matches!(err.kind, TraceErrorKind::Count { .. }),
            "units" => matches!(err.kind, TraceErrorKind::UnknownUnits { line: 3, .. }),
            "coordinate" => matches!(
                err.kind,
                TraceErrorKind::Syntax {
                    line: 7,
                    column: 5,
                    ..
                }
            ),
            _ => matches!(
                err.kind,
                TraceErrorKind::Syntax { .. } | TraceErrorKind::Count { .. }
            ),
        };
        assert!(ok, "{what}: {err:?}");
    }
    let csv_cases: [(&str, &str); 7] = [
        ("a_x,a_y,a_z\n1,2,3\n", "no time"),
        ("time,a_x,a_y\n0,1,2\n", "missing axis"),
        ("time,a_x,a_y,a_z,a_x\n0,1,2,3,4\n", "duplicate"),
        ("time,weird\n0,1\n", "unknown column"),
        ("time,a_x,a_y,a_z\n0,1,2,3\n0,1,2,3\n", "time order"),
        ("time,a_x,a_y,a_z\nnope,1,2,3\n", "bad time"),
        ("time,a_x,a_y,a_z\n0,1,2,3,4\n", "extra cell"),
    ];
    for (doc, what) in csv_cases {
        let err = read_trace_csv(doc.as_bytes()).expect_err(what);
        eprintln!("csv {what}: {err}");
        assert!(
            matches!(err.kind, TraceErrorKind::Syntax { .. }),
            "{what}: {err:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Fuzz: no reader panics on any input
// ---------------------------------------------------------------------------------------------

struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Tokens that steer random inputs into the parsers' deeper paths.
const DICTIONARY: &[&str] = &[
    "# vtk DataFile Version 5.1\n",
    "ASCII\n",
    "BINARY\n",
    "DATASET UNSTRUCTURED_GRID\n",
    "POINTS ",
    "CELLS ",
    "OFFSETS vtktypeint64\n",
    "CONNECTIVITY vtktypeint64\n",
    "CELL_TYPES ",
    "CELL_DATA ",
    "POINT_DATA ",
    "SCALARS s int 1\n",
    "LOOKUP_TABLE default\n",
    "FIELD F 1\n",
    "VECTORS v float\n",
    "METADATA\n",
    " float\n",
    " double\n",
    "<VTKFile type=\"UnstructuredGrid\"",
    " header_type=\"UInt64\"",
    " compressor=\"vtkZLibDataCompressor\"",
    "<Piece",
    " NumberOfPoints=\"",
    " NumberOfCells=\"",
    "<Points>",
    "<Cells>",
    "<DataArray",
    " type=\"Float32\"",
    " type=\"Int64\"",
    " type=\"UInt8\"",
    " format=\"ascii\"",
    " format=\"binary\"",
    " format=\"appended\"",
    " offset=\"0\"",
    " Name=\"connectivity\"",
    " Name=\"offsets\"",
    " Name=\"types\"",
    "</DataArray>",
    "<AppendedData encoding=\"raw\">_",
    "/>",
    ">",
    "\"",
    "solid s\n",
    "facet normal 0 0 1\n",
    "outer loop\n",
    "vertex ",
    "endloop\n",
    "endfacet\n",
    "endsolid\n",
    "v ",
    "f ",
    "/",
    "//",
    "PathFileType\t4\n",
    "DataRate\tNumFrames\tNumMarkers\tUnits\n",
    "Frame#\tTime\t",
    "time,",
    "_x,",
    "_y,",
    "_z\n",
    "\t",
    ",",
    "\n",
    " ",
    "0",
    "1",
    "4",
    "10",
    "24",
    "-1",
    "nan",
    "inf",
    "1e308",
    "4294967295",
    "18446744073709551615",
    "99999999999999999999",
    "AAAA",
    "====",
];

fn random_input(rng: &mut XorShift) -> Vec<u8> {
    let len = rng.below(400);
    let mut out = Vec::with_capacity(len);
    if rng.below(2) == 0 {
        out.extend((0..len).map(|_| rng.next() as u8));
    } else {
        while out.len() < len {
            if rng.below(4) == 0 {
                out.push(rng.next() as u8);
            } else {
                out.extend_from_slice(DICTIONARY[rng.below(DICTIONARY.len())].as_bytes());
            }
        }
    }
    out
}

fn mutate(valid: &[u8], rng: &mut XorShift) -> Vec<u8> {
    let mut b = valid.to_vec();
    for _ in 0..1 + rng.below(4) {
        let n = b.len();
        let at = rng.below(n + 1);
        match rng.below(8) {
            0 if n > 0 => b[at.min(n - 1)] ^= 1 << rng.below(8),
            1 if n > 0 => b[at.min(n - 1)] = rng.next() as u8,
            2 => {
                let tok = DICTIONARY[rng.below(DICTIONARY.len())].as_bytes();
                b.splice(at..at, tok.iter().copied());
            }
            3 => {
                let end = (at + rng.below(64)).min(n);
                b.drain(at..end);
            }
            4 => {
                let end = (at + rng.below(64)).min(n);
                let dup: Vec<u8> = b[at..end].to_vec();
                b.splice(at..at, dup);
            }
            5 => b.truncate(at),
            6 => {
                // Replace a digit with a huge or negative number.
                if let Some(p) = b.iter().skip(at).position(|c| c.is_ascii_digit()) {
                    let big: &[u8] = match rng.below(3) {
                        0 => b"99999999999",
                        1 => b"-7",
                        _ => b"18446744073709551615",
                    };
                    let p = at + p;
                    b.splice(p..p + 1, big.iter().copied());
                }
            }
            _ => {
                if n > 0 {
                    b[at.min(n - 1)] = {
                        let set = b"0123456789 \n\t,</>=\"_";
                        set[rng.below(set.len())]
                    };
                }
            }
        }
    }
    b
}

type Reader = (&'static str, fn(&[u8]));

#[test]
fn fuzz_no_reader_panics() {
    let readers: [Reader; 6] = [
        ("vtu", |b| {
            let _ = read_vtu(b);
        }),
        ("legacy", |b| {
            let _ = read_legacy_vtk(b);
        }),
        ("stl", |b| {
            let _ = read_stl(b);
        }),
        ("obj", |b| {
            let _ = read_obj(b);
        }),
        ("trc", |b| {
            let _ = read_trc(b);
        }),
        ("csv", |b| {
            let _ = read_trace_csv(b);
        }),
    ];
    let mut valid: Vec<(usize, Vec<u8>)> = Vec::new();
    for o in all_vtu_options().into_iter().step_by(3) {
        valid.push((0, small_vtu(o)));
    }
    valid.push((1, LEGACY_42.as_bytes().to_vec()));
    valid.push((1, LEGACY_51.as_bytes().to_vec()));
    valid.push((1, legacy_binary(false)));
    valid.push((1, legacy_binary(true)));
    valid.push((2, write_stl_ascii(&cube(1.0, 0.0)).into_bytes()));
    valid.push((2, write_stl_binary(&cube(1.0, 0.0))));
    valid.push((
        3,
        b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1/1 2/2/2 3/3/3 4/4/4\nf -1 -2 -3\n"
            .to_vec(),
    ));
    valid.push((4, TRC.as_bytes().to_vec()));
    valid.push((
        5,
        b"time,a_x,a_y,a_z\n0,1,2,3\n0.1,,,\n0.2,4,5,6\n".to_vec(),
    ));
    for (r, v) in &valid {
        readers[*r].1(v);
    }

    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
    let mut failures: Vec<String> = Vec::new();
    let mut run = |name: &str, f: fn(&[u8]), input: &[u8]| {
        if std::panic::catch_unwind(|| f(input)).is_err() && failures.len() < 5 {
            failures.push(format!(
                "{name} panicked on {:?}",
                String::from_utf8_lossy(input)
            ));
        }
    };
    let mut calls = 0;
    for _ in 0..2000 {
        let input = random_input(&mut rng);
        for (name, f) in readers {
            run(name, f, &input);
            calls += 1;
        }
    }
    // 2000 mutations per reader, spread over its valid samples.
    for (r, (name, f)) in readers.iter().enumerate() {
        let samples: Vec<&Vec<u8>> = valid
            .iter()
            .filter(|(k, _)| *k == r)
            .map(|(_, v)| v)
            .collect();
        for i in 0..2000 {
            let input = mutate(samples[i % samples.len()], &mut rng);
            run(name, *f, &input);
            calls += 1;
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
    assert_eq!(calls, 6 * 2000 + 6 * 2000);
}
