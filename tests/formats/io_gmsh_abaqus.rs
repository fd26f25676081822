//! Gmsh `.msh` and Abaqus `.inp` readers and writers: fixtures made by the real tools
//! (tests/data/make_fixtures.py), round trips, malformed input and a deterministic fuzz run.

#![allow(clippy::needless_range_loop)]

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use mammasim::fe::mesh::{Mesh, MeshError};
use mammasim::io::abaqus::{read_inp, read_inp_file, read_inp_with_report, write_inp, InpError};
use mammasim::io::gmsh::{
    read_msh, read_msh_file, read_msh_file_with_report, read_msh_with_report, write_msh41,
    Location, MshError,
};

// Counts printed by tests/data/make_fixtures.py (gmsh 4.15.2, meshio 5.3.5) for the committed
// fixtures; see the script's docstring.
const NODES: usize = 263;
const TETS: usize = 830;
const BREAST_TETS: usize = 532;
const CHESTWALL_TETS: usize = 298;
const POSTERIOR_TRIANGLES: usize = 76;
const POSTERIOR_NODES: usize = 50;
/// Gmsh node tag 13 (tags run 1..=263 in file order and every node is used by a tet).
const NIPPLE_NODE: usize = 12;
const NIPPLE: [f64; 3] = [40.0, 30.0, 55.0];
/// Nodes in the second-order file (corners and edge nodes).
const O2_FILE_NODES: usize = 1570;
/// R3D3 triangles meshio wrote into box.inp (ignored by the reader).
const INP_TRIANGLES: usize = 76;
/// 80 x 60 x 55 mm.
const BOX_VOLUME: f64 = 264_000.0;

const MSH_FIXTURES: [&str; 3] = ["box.msh41.msh", "box.msh41bin.msh", "box.msh22.msh"];

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn bytes(name: &str) -> Vec<u8> {
    std::fs::read(data(name)).expect("fixture")
}

fn text(name: &str) -> String {
    std::fs::read_to_string(data(name)).expect("fixture")
}

fn region_counts(m: &Mesh) -> Vec<(String, usize)> {
    m.regions
        .iter()
        .enumerate()
        .map(|(r, name)| {
            (
                name.clone(),
                m.tet_region.iter().filter(|&&x| x == r).count(),
            )
        })
        .collect()
}

/// A triangle rotated to start at its smallest node (same orientation).
fn canonical(f: [usize; 3]) -> [usize; 3] {
    let k = (0..3).min_by_key(|&i| f[i]).unwrap();
    [f[k], f[(k + 1) % 3], f[(k + 2) % 3]]
}

fn canonical_sets(m: &Mesh) -> BTreeMap<String, Vec<[usize; 3]>> {
    m.facet_sets
        .iter()
        .map(|(k, v)| (k.clone(), v.iter().map(|&f| canonical(f)).collect()))
        .collect()
}

fn assert_nodes_bitwise(a: &Mesh, b: &Mesh) {
    assert_eq!(a.nodes.len(), b.nodes.len());
    for (i, (x, y)) in a.nodes.iter().zip(&b.nodes).enumerate() {
        for d in 0..3 {
            assert_eq!(x[d].to_bits(), y[d].to_bits(), "node {i}: {x:?} vs {y:?}");
        }
    }
}

fn assert_box_fixture(m: &Mesh) {
    assert_eq!(m.n_nodes(), NODES);
    assert_eq!(m.n_tets(), TETS);
    assert_eq!(
        region_counts(m),
        vec![
            ("breast".to_owned(), BREAST_TETS),
            ("chestwall".to_owned(), CHESTWALL_TETS)
        ]
    );
    assert_eq!(m.node_sets.len(), 2);
    assert_eq!(m.node_sets["posterior"].len(), POSTERIOR_NODES);
    assert_eq!(m.node_sets["nipple"], vec![NIPPLE_NODE]);
    assert_eq!(m.facet_sets.len(), 1);
    assert_eq!(m.facet_sets["posterior"].len(), POSTERIOR_TRIANGLES);
    // The posterior face is z = 0: 80 x 60 mm.
    assert!((m.surface_area(&m.facet_sets["posterior"]) - 4800.0).abs() < 1e-6);
    for f in &m.facet_sets["posterior"] {
        for &n in f {
            assert_eq!(m.nodes[n][2], 0.0);
        }
    }
    assert!((m.volume() - BOX_VOLUME).abs() < 1e-6 * BOX_VOLUME);
    assert!((m.region_volume("breast") - 80.0 * 60.0 * 40.0).abs() < 1e-6);
    assert_eq!(m.landmark("nipple"), Some(NIPPLE));
    assert!(m.validate().expect("valid").is_empty());
}

// ------------------------------------------------------------------------------------------
// Fixtures.

#[test]
fn gmsh_fixtures_counts() {
    for name in MSH_FIXTURES {
        let (m, report) = read_msh_file_with_report(&data(name)).expect(name);
        assert_box_fixture(&m);
        assert_eq!(m.landmarks.len(), 1, "{name}");
        assert_eq!(
            report.reoriented_tets, 0,
            "{name}: gmsh writes positive tets"
        );
        assert_eq!(report.quadratic_tets, 0);
        assert_eq!(report.dropped_nodes, 0);
        assert_eq!(report.ignored_elements, 0);
        assert!(report.dropped_facet_sets.is_empty());
    }
}

#[test]
fn gmsh_second_order_fixture_keeps_corners() {
    let (m, report) = read_msh_file_with_report(&data("box_o2.msh41.msh")).expect("o2");
    assert_box_fixture(&m);
    assert_eq!(report.quadratic_tets, TETS);
    assert_eq!(report.dropped_nodes, O2_FILE_NODES - NODES);
    // The corners are the first-order mesh.
    let first = read_msh(&bytes("box.msh41.msh")).unwrap();
    assert_mesh_eq(&m, &first);
}

#[test]
fn gmsh_formats_agree() {
    let ascii = read_msh(&bytes("box.msh41.msh")).unwrap();
    let v22 = read_msh(&bytes("box.msh22.msh")).unwrap();
    let binary = read_msh(&bytes("box.msh41bin.msh")).unwrap();
    assert_mesh_eq(&ascii, &v22);
    assert_eq!(binary.tets, ascii.tets);
    assert_eq!(binary.tet_region, ascii.tet_region);
    assert_eq!(binary.node_sets, ascii.node_sets);
    assert_eq!(binary.facet_sets, ascii.facet_sets);
    // ASCII prints 16 significant digits; binary is exact.
    for (x, y) in binary.nodes.iter().zip(&ascii.nodes) {
        for d in 0..3 {
            assert!((x[d] - y[d]).abs() <= 1e-13 * (1.0 + x[d].abs()));
        }
    }
}

#[test]
fn abaqus_fixture_counts() {
    let (m, report) = read_inp_with_report(&text("box.inp")).expect("box.inp");
    assert_box_fixture(&with_nipple(&m));
    assert!(m.landmarks.is_empty());
    assert_eq!(report.ignored_elements, INP_TRIANGLES);
    assert_eq!(report.reoriented_tets, 0);
    assert_eq!(report.dropped_nodes, 0);
    let from_file = read_inp_file(&data("box.inp")).unwrap();
    assert_mesh_eq(&from_file, &m);
}

/// The inp was written by meshio from box.msh41.msh: same nodes (meshio prints 17
/// significant digits), tets, regions, node sets and facet sets.
#[test]
fn abaqus_fixture_matches_gmsh() {
    let inp = read_inp(&text("box.inp")).unwrap();
    let msh = read_msh(&bytes("box.msh41.msh")).unwrap();
    assert_nodes_bitwise(&inp, &msh);
    assert_eq!(inp.tets, msh.tets);
    assert_eq!(inp.regions, msh.regions);
    assert_eq!(inp.tet_region, msh.tet_region);
    assert_eq!(inp.node_sets, msh.node_sets);
    let mut a = canonical_sets(&inp)["posterior"].clone();
    let mut b = canonical_sets(&msh)["posterior"].clone();
    a.sort_unstable();
    b.sort_unstable();
    assert_eq!(a, b);
}

/// The inp has no landmarks: add the nipple's for the shared assertions.
fn with_nipple(m: &Mesh) -> Mesh {
    let mut m = m.clone();
    m.landmarks.insert("nipple".into(), NIPPLE);
    m
}

// ------------------------------------------------------------------------------------------
// Round trips.

#[test]
fn msh_round_trip_keeps_fixtures() {
    for name in MSH_FIXTURES {
        let m = read_msh(&bytes(name)).unwrap();
        let text = write_msh41(&m);
        let back = read_msh(text.as_bytes()).expect("round trip");
        assert_mesh_eq(&back, &m);
    }
}

/// Perturbed coordinates that need 17 significant digits come back bit for bit.
fn awkward(mut m: Mesh) -> Mesh {
    for (i, x) in m.nodes.iter_mut().enumerate() {
        for d in 0..3 {
            x[d] += 1e-3 * ((i * 3 + d) as f64).sin();
            if i % 2 == 0 {
                x[d] = f64::from_bits(x[d].to_bits() + 1);
            }
        }
    }
    // Landmarks of one-node sets move with their node.
    for (name, p) in m.landmarks.iter_mut() {
        if let Some(&[n]) = m.node_sets.get(name).map(Vec::as_slice) {
            *p = m.nodes[n];
        }
    }
    m
}

/// Field by field, so that a failure does not print two whole meshes.
fn assert_mesh_eq(a: &Mesh, b: &Mesh) {
    assert_nodes_bitwise(a, b);
    assert!(a.tets == b.tets, "tets differ");
    assert_eq!(a.regions, b.regions);
    assert!(a.tet_region == b.tet_region, "tet_region differs");
    assert!(a.node_sets == b.node_sets, "node sets differ");
    assert!(a.facet_sets == b.facet_sets, "facet sets differ");
    assert_eq!(a.landmarks, b.landmarks);
    assert!(a == b);
}

#[test]
fn msh_round_trip_exact_floats_and_order() {
    let mut m = awkward(read_msh(&bytes("box.msh41.msh")).unwrap());
    // Interleave regions so that tets of one region are not contiguous.
    for e in (0..m.n_tets()).step_by(7) {
        m.tet_region[e] = 1 - m.tet_region[e];
    }
    m.facet_sets.get_mut("posterior").unwrap().reverse();
    assert!(m.validate().is_ok());
    let back = read_msh(write_msh41(&m).as_bytes()).unwrap();
    assert_mesh_eq(&back, &m);
}

/// A node set of several nodes (a phantom's `posterior`, say) comes back as it was: a job
/// that fixes it runs on the `.msh` as on the `.json` (issue 17, item 12); a landmark
/// that is no node set cannot be carried.
#[test]
fn msh_writer_keeps_node_sets_and_drops_free_landmarks() {
    let mut m = read_msh(&bytes("box.msh41.msh")).unwrap();
    m.node_sets.insert("anterior".into(), vec![1, 2, 3]);
    m.landmarks.insert("free point".into(), [1.0, 2.0, 3.0]);
    m.regions[0] = "left \"breast\"".into();
    let back = read_msh(write_msh41(&m).as_bytes()).unwrap();
    assert_eq!(back.node_sets.get("anterior"), Some(&vec![1, 2, 3]));
    assert!(
        !back.landmarks.contains_key("anterior"),
        "a set of three is no landmark"
    );
    assert!(!back.landmarks.contains_key("free point"));
    assert_eq!(back.regions[0], "left 'breast'");
    assert_eq!(back.tets, m.tets);
}

#[test]
fn inp_round_trip_keeps_fixture() {
    let m = read_inp(&text("box.inp")).unwrap();
    let out = write_inp(&m);
    let back = read_inp(&out).expect("round trip");
    assert_nodes_bitwise(&back, &m);
    assert_eq!(back.tets, m.tets);
    assert_eq!(back.regions, m.regions);
    assert_eq!(back.tet_region, m.tet_region);
    assert_eq!(back.node_sets, m.node_sets);
    assert_eq!(canonical_sets(&back), canonical_sets(&m));
    // And again: now exactly stable.
    assert_mesh_eq(&read_inp(&write_inp(&back)).unwrap(), &back);
}

#[test]
fn inp_round_trip_from_gmsh_with_awkward_names_and_floats() {
    let mut m = awkward(read_msh(&bytes("box.msh41.msh")).unwrap());
    m.regions = vec!["left breast".into(), "Chest-Wall.1".into()];
    for e in (0..m.n_tets()).step_by(5) {
        m.tet_region[e] = 1 - m.tet_region[e];
    }
    let skin = m.facet_sets.remove("posterior").unwrap();
    m.facet_sets.insert("back skin".into(), skin);
    let out = write_inp(&m);
    assert!(out.contains("*ELSET, ELSET=\"left breast\"\n"));
    assert!(out.contains("*SOLID SECTION, ELSET=Chest-Wall.1, MATERIAL=Chest-Wall.1\n"));
    let back = read_inp(&out).unwrap();
    assert_nodes_bitwise(&back, &m);
    assert_eq!(back.tets, m.tets);
    assert_eq!(back.regions, m.regions);
    assert_eq!(back.tet_region, m.tet_region);
    assert_eq!(back.node_sets, m.node_sets);
    assert_eq!(canonical_sets(&back), canonical_sets(&m));
    assert!(back.landmarks.is_empty(), "landmarks are not written");
}

// ------------------------------------------------------------------------------------------
// Abaqus features.

/// Two tets sharing the face (20, 30, 40), non-contiguous node ids, mixed keyword case,
/// comments, a continued element line, GENERATE and set references.
const TWO_TETS: &str = "** a comment
*Heading
two tets, *not* a keyword
*Node, nset=all
10, 0, 0, 0
20, 1., 0., 0.
30, 0, 1, 0
40, 0, 0, 1
50, 1D0, 1.0E0, 1
*Element, type=C3D4, elset=lower
7, 10, 20, 30, 40
*ELEMENT, TYPE=C3D4H, ELSET=Upper
9, 20, 30, 40,
50
*NSET, NSET=gen, GENERATE
10, 50, 20
*Nset, nset=base
10, 20,
30
*nset, nset=combined
BASE, 40, 10
*Elset, elset=both, generate
7, 9, 2
*Surface, name=bottom
lower, S1
";

#[test]
fn inp_element_line_elsets_are_regions() {
    let m = read_inp(TWO_TETS).unwrap();
    assert_eq!(m.n_nodes(), 5);
    assert_eq!(m.tets, vec![[0, 1, 2, 3], [1, 2, 3, 4]]);
    assert_eq!(m.regions, vec!["lower".to_owned(), "Upper".to_owned()]);
    assert_eq!(m.tet_region, vec![0, 1]);
    assert_eq!(m.node_sets["all"], vec![0, 1, 2, 3, 4]);
    assert_eq!(m.node_sets["gen"], vec![0, 2, 4]);
    assert_eq!(m.node_sets["base"], vec![0, 1, 2]);
    assert_eq!(m.node_sets["combined"], vec![0, 1, 2, 3]);
    // S1 = (1, 2, 3) of element 7: the z = 0 face, outward = -z.
    assert_eq!(canonical(m.facet_sets["bottom"][0]), [0, 2, 1]);
}

#[test]
fn inp_solid_sections_define_regions() {
    let m = read_inp(&format!(
        "{TWO_TETS}*Solid Section, elset=BOTH, material=fat\n1.0\n"
    ))
    .unwrap();
    assert_eq!(m.regions, vec!["both".to_owned()]);
    let m = read_inp(&format!(
        "{TWO_TETS}*SOLID SECTION, ELSET=upper, MATERIAL=fat\n"
    ))
    .unwrap();
    assert_eq!(m.regions, vec!["Upper".to_owned(), "tissue".to_owned()]);
    assert_eq!(m.tet_region, vec![1, 0]);
    let plain = TWO_TETS[..TWO_TETS.find("*Surface").unwrap()]
        .replace(", elset=lower", "")
        .replace(", ELSET=Upper", "");
    let m = read_inp(&plain).unwrap();
    assert_eq!(m.regions, vec!["tissue".to_owned()]);
}

#[test]
fn inp_face_numbering() {
    let deck = "*NODE
1, 0, 0, 0
2, 1, 0, 0
3, 0, 1, 0
4, 0, 0, 1
*ELEMENT, TYPE=C3D4
1, 1, 2, 3, 4
*SURFACE, NAME=s1
1, S1
*SURFACE, NAME=s2
1, S2
*SURFACE, NAME=s3
1, s3
*SURFACE, NAME=s4
1, S4
";
    let m = read_inp(deck).unwrap();
    // Abaqus: S1 = (1, 2, 3), S2 = (1, 4, 2), S3 = (2, 4, 3), S4 = (3, 4, 1), outward.
    let expect = [
        ("s1", [0, 2, 1]),
        ("s2", [0, 1, 3]),
        ("s3", [1, 2, 3]),
        ("s4", [0, 3, 2]),
    ];
    for (name, tri) in expect {
        assert_eq!(canonical(m.facet_sets[name][0]), tri, "{name}");
    }
}

#[test]
fn inp_c3d10_keeps_corners() {
    let deck = "*NODE
1, 0, 0, 0
2, 1, 0, 0
3, 0, 1, 0
4, 0, 0, 1
5, 0.5, 0, 0
6, 0.5, 0.5, 0
7, 0, 0.5, 0
8, 0, 0, 0.5
9, 0.5, 0, 0.5
10, 0, 0.5, 0.5
*ELEMENT, TYPE=C3D10M, ELSET=breast
1, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10
";
    let (m, report) = read_inp_with_report(deck).unwrap();
    assert_eq!(m.n_nodes(), 4);
    assert_eq!(m.tets, vec![[0, 1, 2, 3]]);
    assert_eq!(report.quadratic_tets, 1);
    assert_eq!(report.dropped_nodes, 6);
    assert_eq!(m.regions, vec!["breast".to_owned()]);
}

/// The two-tet mesh as a part.
fn part(name: &str) -> String {
    format!(
        "*Part, name={name}
*Node
10, 0, 0, 0
20, 1, 0, 0
30, 0, 1, 0
40, 0, 0, 1
50, 1, 1, 1
*Element, type=C3D4
7, 10, 20, 30, 40
9, 20, 30, 40, 50
*Elset, elset=tissue_{name}
7, 9
*Elset, elset=low
7
*Nset, nset=base
10, 20, 30
*Surface, type=ELEMENT, name=bottom
low, S1
*Solid Section, elset=tissue_{name}, material=fat
,
*End Part
"
    )
}

#[test]
fn inp_instances_of_one_part_are_prefixed() {
    let deck = format!(
        "{}*Assembly, name=Assembly
*Instance, name=left, part=half
*End Instance
*Instance, name=right, part=HALF
2.0, 0.0, 0.0
*End Instance
*Nset, nset=tip, instance=right
50
*End Assembly
*Material, name=fat
*Hyperelastic, neo hooke
0.5, 0.1
",
        part("half")
    );
    let m = read_inp(&deck).unwrap();
    assert_eq!(m.n_nodes(), 10);
    assert_eq!(m.n_tets(), 4);
    assert_eq!(m.nodes[5], [2.0, 0.0, 0.0]);
    assert_eq!(
        m.regions,
        vec![
            "left.tissue_half".to_owned(),
            "right.tissue_half".to_owned()
        ]
    );
    assert_eq!(m.tet_region, vec![0, 0, 1, 1]);
    assert_eq!(m.node_sets["left.base"], vec![0, 1, 2]);
    assert_eq!(m.node_sets["right.base"], vec![5, 6, 7]);
    assert_eq!(m.node_sets["tip"], vec![9]);
    assert_eq!(canonical(m.facet_sets["right.bottom"][0]), [5, 7, 6]);
    // Each copy: 1/6 + 1/3 mm^3.
    assert!((m.volume() - 1.0).abs() < 1e-12);
}

#[test]
fn inp_distinct_parts_keep_names() {
    let deck = format!(
        "{}{}*Assembly, name=A
*Instance, name=a1, part=one
*End Instance
*Instance, name=b1, part=two
0, 0, 5
0, 0, 0, 0, 0, 1, 90
*End Instance
*End Assembly
",
        part("one").replace("base", "base_one"),
        part("two")
            .replace("base", "base_two")
            .replace("bottom", "bottom_two")
            .replace("elset=low", "elset=low2")
            .replace("low, S1", "low2, S1")
    );
    let m = read_inp(&deck).unwrap();
    assert_eq!(
        m.regions,
        vec!["tissue_one".to_owned(), "tissue_two".to_owned()]
    );
    assert!(m.node_sets.contains_key("base_one") && m.node_sets.contains_key("base_two"));
    assert!(m.facet_sets.contains_key("bottom") && m.facet_sets.contains_key("bottom_two"));
    // Node 20 of b1: (1, 0, 0) translated to (1, 0, 5), then turned 90 degrees about z.
    let p = m.nodes[6];
    assert!(p[0].abs() < 1e-12 && (p[1] - 1.0).abs() < 1e-12 && (p[2] - 5.0).abs() < 1e-12);
}

// ------------------------------------------------------------------------------------------
// Malformed input: errors with a location, never a panic.

fn msh_err(input: &[u8]) -> MshError {
    match read_msh(input) {
        Ok(_) => panic!("accepted malformed input"),
        Err(e) => e,
    }
}

fn inp_err(input: &str) -> InpError {
    match read_inp(input) {
        Ok(_) => panic!("accepted malformed input"),
        Err(e) => e,
    }
}

fn replace_once(s: &str, from: &str, to: &str) -> String {
    assert_eq!(s.matches(from).count(), 1, "{from:?} must occur once");
    s.replacen(from, to, 1)
}

#[test]
fn msh_truncated() {
    for name in MSH_FIXTURES {
        let b = bytes(name);
        for cut in [0, b.len() / 3, b.len() / 2, b.len() - 20] {
            let e = msh_err(&b[..cut]);
            assert!(e.location().is_some(), "{name} cut at {cut}: {e}");
            assert!(e.to_string().contains("end of file"), "{e}");
        }
    }
    // Binary: locations are byte offsets.
    let b = bytes("box.msh41bin.msh");
    let e = msh_err(&b[..b.len() / 2]);
    assert!(matches!(e.location(), Some(Location::Byte(_))), "{e}");
}

#[test]
fn msh_wrong_counts() {
    let t = text("box.msh41.msh");
    let e = msh_err(replace_once(&t, "$Nodes\n46 263 1 263", "$Nodes\n46 264 1 263").as_bytes());
    assert_eq!(e.location(), Some(Location::Line(61)), "{e}");
    assert!(e.to_string().contains("expected 264 nodes"), "{e}");
    // One element too many in the first tet block: the next block header is read as an
    // element whose last node tag, 532, does not exist.
    let e = msh_err(replace_once(&t, "\n3 1 4 298\n", "\n3 1 4 299\n").as_bytes());
    assert!(matches!(e, MshError::UndefinedNode { tag: 532, .. }), "{e}");
    assert_eq!(e.location(), Some(Location::Line(1015)), "{e}");
    // One too many in the last block: $EndElements is read as an element tag.
    let e = msh_err(replace_once(&t, "\n3 2 4 532\n", "\n3 2 4 533\n").as_bytes());
    assert!(e.to_string().contains("found \"$EndElements\""), "{e}");
    assert_eq!(e.location(), Some(Location::Line(1548)), "{e}");
    let e = msh_err(replace_once(&t, "$Elements\n4 907", "$Elements\n4 906").as_bytes());
    assert_eq!(e.location(), Some(Location::Line(636)), "{e}");

    let t = text("box.msh22.msh");
    let e = msh_err(replace_once(&t, "$Nodes\n263\n", "$Nodes\n262\n").as_bytes());
    assert_eq!(e.location(), Some(Location::Line(275)), "{e}");
    assert!(e.to_string().contains("expected $EndNodes"), "{e}");
}

#[test]
fn msh_node_out_of_range() {
    let t = text("box.msh41.msh");
    let e = msh_err(replace_once(&t, "\n78 128 140 156 139", "\n78 128 140 156 999").as_bytes());
    match e {
        MshError::UndefinedNode { at, tag: 999, .. } => assert_eq!(at, Location::Line(717)),
        other => panic!("{other}"),
    }
    let t = text("box.msh22.msh");
    let e = msh_err(replace_once(&t, "\n102 4 2 2 1 155", "\n102 4 2 2 1 0").as_bytes());
    assert!(matches!(e, MshError::UndefinedNode { tag: 0, .. }), "{e}");
    assert_eq!(e.location(), Some(Location::Line(380)));
}

#[test]
fn msh_unknown_and_unsupported_element_types() {
    let t = text("box.msh41.msh");
    let e = msh_err(replace_once(&t, "\n3 1 4 298\n", "\n3 1 99 298\n").as_bytes());
    assert!(
        matches!(
            e,
            MshError::UnknownElementType {
                element_type: 99,
                at: Location::Line(716),
                ..
            }
        ),
        "{e}"
    );
    let e = msh_err(replace_once(&t, "\n3 1 4 298\n", "\n3 1 5 298\n").as_bytes());
    assert!(matches!(e, MshError::Unsupported { .. }), "{e}");
    let e = msh_err(replace_once(&t, "4.1 0 8", "4.0 0 8").as_bytes());
    assert!(
        matches!(
            e,
            MshError::Unsupported {
                at: Location::Line(2),
                ..
            }
        ),
        "{e}"
    );
    let t = text("box.msh22.msh");
    let e = msh_err(replace_once(&t, "\n102 4 2 2 1", "\n102 77 2 2 1").as_bytes());
    assert_eq!(e.location(), Some(Location::Line(380)), "{e}");
}

#[test]
fn msh_nan_coordinates() {
    let t = text("box.msh41.msh");
    let e = msh_err(replace_once(&t, "\n1\n0 0 0\n", "\n1\n0 NaN 0\n").as_bytes());
    assert_eq!(e.location(), Some(Location::Line(64)), "{e}");
    assert!(e.to_string().contains("a finite y coordinate"), "{e}");
    let t = text("box.msh22.msh");
    let e = msh_err(replace_once(&t, "\n2 0 0 15\n", "\n2 0 0 inf\n").as_bytes());
    assert_eq!(e.location(), Some(Location::Line(14)), "{e}");

    // Binary: the x coordinate of the first node. $Nodes header: 4 size_t; block header:
    // 3 ints and a size_t; then the node tag (size_t) and the coordinates.
    let mut b = bytes("box.msh41bin.msh");
    let start = b.windows(7).position(|w| w == b"$Nodes\n").unwrap() + 7;
    let x = start + 32 + 20 + 8;
    assert_eq!(&b[x..x + 8], &0.0f64.to_le_bytes());
    b[x..x + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    let e = msh_err(&b);
    assert_eq!(e.location(), Some(Location::Byte(x)), "{e}");
}

#[test]
fn msh_garbage() {
    let e = msh_err(b"hello world");
    assert_eq!(e.location(), Some(Location::Line(1)));
    let e = msh_err(b"");
    assert!(e.location().is_some());
    let e = msh_err(b"$MeshFormat\n4.1 0 8\n$EndMeshFormat\n");
    assert!(e.to_string().contains("a $Nodes section"), "{e}");
    let e = msh_err(b"$MeshFormat\n4.1 1 8\n\x07\x00\x00\x00\n$EndMeshFormat\n");
    assert_eq!(e.location(), Some(Location::Line(3)), "{e}");
    let e = msh_err(b"$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n\xff\xfe\n");
    assert_eq!(e.location(), Some(Location::Line(5)), "{e}");
    let e = msh_err(b"$MeshFormat\n2.2 1 8\n");
    assert!(matches!(e, MshError::Unsupported { .. }), "{e}");
}

#[test]
fn msh_invalid_mesh_and_paths() {
    // A flat tet.
    let flat = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n\
                3 0 1 0\n4 1 1 0\n$EndNodes\n$Elements\n1\n1 4 0 1 2 3 4\n$EndElements\n";
    let e = msh_err(flat.as_bytes());
    assert!(matches!(
        e,
        MshError::Invalid {
            source: MeshError::DegenerateTet { .. },
            ..
        }
    ));

    let missing = Path::new("/nonexistent/mesh.msh");
    let e = read_msh_file(missing).unwrap_err();
    assert!(matches!(e, MshError::Io { .. }) && e.path() == Some(missing));

    let path = std::env::temp_dir().join(format!("mammasim_bad_{}.msh", std::process::id()));
    std::fs::write(&path, "$MeshFormat\n9.9 0 8\n").unwrap();
    let e = read_msh_file(&path).unwrap_err();
    let _ = std::fs::remove_file(&path);
    assert_eq!(e.path(), Some(path.as_path()));
    assert_eq!(
        e.to_string(),
        format!(
            "'{}': line 2: expected format version 4.1 or 2.2, found \"9.9\"",
            path.display()
        )
    );
}

#[test]
fn inp_truncated() {
    let t = text("box.inp");
    // In the middle of node 5's line: too few values.
    let cut = t.find("\n5, ").unwrap() + 10;
    let e = inp_err(&t[..cut]);
    assert_eq!(e.line(), Some(9), "{e}");
    // In the middle of an element line.
    let el = t.find("*ELEMENT, TYPE=C3D4").unwrap();
    let cut = el + t[el..].find("\n100,").unwrap() + 8;
    let e = inp_err(&t[..cut]);
    assert!(
        e.to_string().contains("4 node ids after the element id"),
        "{e}"
    );
    // Before the sections: no regions but sets referring to them, fine; before the
    // surface's elsets: undefined set.
    let cut = t.find("*SURFACE").unwrap();
    let without_elsets = t[..t.find("*ELSET, ELSET=_posterior_S1").unwrap()].to_owned() + &t[cut..];
    let e = inp_err(&without_elsets);
    assert!(
        matches!(
            e,
            InpError::Undefined {
                kind: "element set",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn inp_wrong_counts() {
    let e = inp_err(&replace_once(
        TWO_TETS,
        "7, 10, 20, 30, 40\n",
        "7, 10, 20, 30\n",
    ));
    assert_eq!(e.line(), Some(11), "{e}");
    let e = inp_err(&replace_once(TWO_TETS, "10, 50, 20\n", "10, 50, 20, 1\n"));
    assert_eq!(e.line(), Some(16), "{e}");
    let e = inp_err(&replace_once(
        TWO_TETS,
        "10, 50, 20\n",
        "10, 99999999999999, 1\n",
    ));
    assert!(e.to_string().contains("input size bound"), "{e}");
    assert_eq!(e.line(), Some(16));
    let e = inp_err(&replace_once(TWO_TETS, "30, 0, 1, 0\n", "30, 0, 1\n"));
    assert_eq!(e.line(), Some(7), "{e}");
}

#[test]
fn inp_out_of_range() {
    let e = inp_err(&replace_once(
        TWO_TETS,
        "7, 10, 20, 30, 40\n",
        "7, 10, 20, 30, 41\n",
    ));
    assert!(
        matches!(&e, InpError::Undefined { line: 11, kind: "node", name, .. } if name == "41"),
        "{e}"
    );
    let e = inp_err(&replace_once(TWO_TETS, "BASE, 40, 10", "BASE, 40, 11"));
    assert_eq!(e.line(), Some(21), "{e}");
    let e = inp_err(&replace_once(TWO_TETS, "lower, S1", "8, S1"));
    assert!(
        matches!(
            e,
            InpError::Undefined {
                kind: "element",
                line: 25,
                ..
            }
        ),
        "{e}"
    );
    let e = inp_err(&format!("{TWO_TETS}*Solid Section, elset=nope\n"));
    assert!(matches!(e, InpError::Undefined { line: 26, .. }), "{e}");
    let e = inp_err(&replace_once(TWO_TETS, "lower, S1", "lower, S5"));
    assert_eq!(e.line(), Some(25), "{e}");
    let e = inp_err(&replace_once(
        TWO_TETS,
        "20, 1., 0., 0.\n",
        "10, 1., 0., 0.\n",
    ));
    assert_eq!(e.line(), Some(6), "{e}");
}

#[test]
fn inp_unknown_element_types() {
    let e = inp_err(&replace_once(TWO_TETS, "type=C3D4,", "type=XYZ4,"));
    assert!(
        matches!(&e, InpError::UnknownElementType { line: 10, element_type, .. } if element_type == "XYZ4"),
        "{e}"
    );
    let e = inp_err(&replace_once(TWO_TETS, "type=C3D4,", "type=C3D8R,"));
    assert!(matches!(e, InpError::Unsupported { line: 10, .. }), "{e}");
    let e = inp_err(&replace_once(TWO_TETS, "*Element, type=C3D4,", "*Element,"));
    assert_eq!(e.line(), Some(10), "{e}");
    // A face of a triangle element.
    let t = text("box.inp");
    let e = inp_err(&format!("{t}*SURFACE, NAME=bad\n1, S1\n"));
    assert!(e.to_string().contains("a C3D4/C3D10 element"), "{e}");
}

#[test]
fn inp_nan_and_garbage() {
    let e = inp_err(&replace_once(TWO_TETS, "30, 0, 1, 0\n", "30, 0, nan, 0\n"));
    assert_eq!(e.line(), Some(7), "{e}");
    assert!(e.to_string().contains("a finite y coordinate"), "{e}");
    let e = inp_err(&replace_once(
        TWO_TETS,
        "30, 0, 1, 0\n",
        "30, 0, 1e999, 0\n",
    ));
    assert_eq!(e.line(), Some(7), "{e}");
    let e = inp_err("hello\n*NODE\n");
    assert_eq!(e.line(), Some(1), "{e}");
    let e = inp_err(&replace_once(
        TWO_TETS,
        "40, 0, 0, 1\n",
        "40, 0, 0, \u{1F600}\n",
    ));
    assert_eq!(e.line(), Some(8), "{e}");
    let e = inp_err("*INCLUDE, INPUT=mesh.inp\n");
    assert!(matches!(e, InpError::Unsupported { line: 1, .. }), "{e}");
    let e = inp_err("");
    assert!(matches!(e, InpError::Invalid { .. }), "{e}");

    let path = std::env::temp_dir().join(format!("mammasim_bad_{}.inp", std::process::id()));
    std::fs::write(&path, b"*NODE\n1, 0, 0, 0\n\xff\n").unwrap();
    let e = read_inp_file(&path).unwrap_err();
    let _ = std::fs::remove_file(&path);
    assert_eq!(e.path(), Some(path.as_path()));
    assert_eq!(e.line(), Some(3));
    assert!(e
        .to_string()
        .starts_with(&format!("'{}': line 3", path.display())));
}

// ------------------------------------------------------------------------------------------
// Fuzz-style robustness: random and mutated inputs must give Ok or Err, never a panic.

/// xorshift64*.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

const TOKENS: [&str; 24] = [
    "\n",
    " ",
    "0",
    "-1",
    "4",
    "11",
    "15",
    "nan",
    "1e308",
    "18446744073709551616",
    "9223372036854775807",
    "$EndNodes",
    "$Nodes\n",
    "$Elements\n",
    "$EndElements",
    "*NODE\n",
    "*ELEMENT, TYPE=C3D10\n",
    ", GENERATE\n",
    "*NSET, NSET=x\n",
    "S4",
    ",",
    "*PART, NAME=p\n",
    "*INSTANCE, NAME=i, PART=p\n",
    "\"",
];

fn mutate(rng: &mut Rng, base: &[u8]) -> Vec<u8> {
    let mut v = base.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = v.len();
        let at = rng.below(len + 1);
        match rng.below(8) {
            0 if len > 0 => v[at.min(len - 1)] ^= 1 << rng.below(8),
            1 if len > 0 => v[at.min(len - 1)] = rng.next() as u8,
            2 if len > 0 => v[at.min(len - 1)] = b'0' + rng.below(10) as u8,
            3 => {
                let end = (at + rng.below(64)).min(len);
                v.drain(at..end);
            }
            4 => {
                let n = rng.below(16);
                let ins: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
                v.splice(at..at, ins);
            }
            5 => {
                let end = (at + rng.below(256)).min(len);
                let dup = v[at..end].to_vec();
                let to = rng.below(v.len() + 1);
                v.splice(to..to, dup);
            }
            6 => v.truncate(at),
            _ => {
                let tok = TOKENS[rng.below(TOKENS.len())].as_bytes();
                v.splice(at..at, tok.iter().copied());
            }
        }
    }
    v
}

fn random_input(rng: &mut Rng, prefixes: &[&[u8]]) -> Vec<u8> {
    let mut v: Vec<u8> = match rng.below(3) {
        0 => Vec::new(),
        _ => prefixes[rng.below(prefixes.len())].to_vec(),
    };
    let n = rng.below(2048);
    for _ in 0..n {
        if rng.below(4) == 0 {
            v.extend_from_slice(TOKENS[rng.below(TOKENS.len())].as_bytes());
        } else {
            v.push(rng.next() as u8);
        }
    }
    v
}

fn assert_no_panic(what: &str, input: &[u8], read: &dyn Fn(&[u8])) {
    if catch_unwind(AssertUnwindSafe(|| read(input))).is_err() {
        let path = std::env::temp_dir().join(format!("mammasim_fuzz_{what}_{}.bin", input.len()));
        let _ = std::fs::write(&path, input);
        panic!(
            "{what} panicked on an input of {} bytes (saved to {})",
            input.len(),
            path.display()
        );
    }
}

/// Inputs per kind (random, mutated): 2000, or `MAMMASIM_FUZZ_ITERS` for a longer run.
fn fuzz_iters() -> usize {
    std::env::var("MAMMASIM_FUZZ_ITERS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000)
}

fn read_msh_any(b: &[u8]) {
    let _ = read_msh(b);
}

fn read_inp_any(b: &[u8]) {
    let _ = read_inp(&String::from_utf8_lossy(b));
}

#[test]
fn fuzz_gmsh_reader_never_panics() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let prefixes: [&[u8]; 3] = [
        b"$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n",
        b"$MeshFormat\n4.1 1 8\n\x01\x00\x00\x00\n$EndMeshFormat\n$Nodes\n",
        b"$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Elements\n",
    ];
    let iters = fuzz_iters();
    for _ in 0..iters {
        let input = random_input(&mut rng, &prefixes);
        assert_no_panic("msh_random", &input, &read_msh_any);
    }
    let fixtures: Vec<Vec<u8>> = MSH_FIXTURES.iter().map(|n| bytes(n)).collect();
    let mut ok = 0;
    for i in 0..iters {
        let input = mutate(&mut rng, &fixtures[i % fixtures.len()]);
        assert_no_panic("msh_mutated", &input, &read_msh_any);
        ok += usize::from(read_msh(&input).is_ok());
    }
    // Some mutations (e.g. in a bounding box) leave a valid mesh.
    assert!(ok > 0 && ok < iters, "{ok}");
}

#[test]
fn fuzz_abaqus_reader_never_panics() {
    let mut rng = Rng(0xD1B5_4A32_D192_ED03);
    let prefixes: [&[u8]; 3] = [
        b"*NODE\n1, 0, 0, 0\n",
        b"*ELEMENT, TYPE=C3D4, ELSET=a\n",
        b"*PART, NAME=p\n*NODE\n",
    ];
    let iters = fuzz_iters();
    for _ in 0..iters {
        let input = random_input(&mut rng, &prefixes);
        assert_no_panic("inp_random", &input, &read_inp_any);
    }
    let fixtures = [text("box.inp").into_bytes(), TWO_TETS.as_bytes().to_vec()];
    let mut ok = 0;
    for i in 0..iters {
        let base = &fixtures[usize::from(i % 4 == 3)];
        let input = mutate(&mut rng, base);
        assert_no_panic("inp_mutated", &input, &read_inp_any);
        ok += usize::from(read_inp(&String::from_utf8_lossy(&input)).is_ok());
    }
    assert!(ok > 0 && ok < iters, "{ok}");
}

#[test]
fn report_counts_reoriented_tets() {
    // Swap two nodes of every other tet in the text: the reader repairs and counts them.
    let m = read_msh(&bytes("box.msh41.msh")).unwrap();
    let mut flipped = m.clone();
    for t in flipped.tets.iter_mut().step_by(2) {
        t.swap(0, 1);
    }
    let (back, report) = read_msh_with_report(write_msh41(&flipped).as_bytes()).unwrap();
    assert_eq!(report.reoriented_tets, TETS / 2);
    assert!(back.validate().is_ok());
    assert_eq!(back.regions, m.regions);
    let (_, report) = read_inp_with_report(&write_inp(&flipped)).unwrap();
    assert_eq!(report.reoriented_tets, TETS / 2);
}

#[test]
fn inp_set_reference_blowup_is_bounded() {
    // Each definition adds 8 copies of the set to itself: 9^k ids after k of them.
    let mut deck = String::from("*NODE\n1, 0, 0, 0\n*NSET, NSET=a\n1\n");
    for _ in 0..40 {
        deck.push_str("*NSET, NSET=a\na, a, a, a, a, a, a, a\n");
    }
    let e = inp_err(&deck);
    assert!(e.to_string().contains("input size bound"), "{e}");
    assert!(e.line().is_some());
}
