//! Tests of the NiftySim reader and of the conversion to a mesh.

use std::path::Path;

use super::*;
use mammasim_fe::mesh::dot;

const SYSTEM: &str = "<SystemParams><TimeStep>1e-5</TimeStep><TotalTime>1</TotalTime>\
    <DampingCoeff>0.065</DampingCoeff><Density>1e-6</Density>\
    <DoDeformableCollision>0</DoDeformableCollision><HGKappa> 0.075 </HGKappa></SystemParams>";

/// Five nodes, two positively oriented tets sharing the face (1, 2, 3).
const MESH: &str =
    "<Nodes DOF=\"3\" NumNodes=\"5\">\n 0 0 0\n 1 0 0\n 0 1 0\n 0 0 1\n 1 1 1\n</Nodes>\n\
    <Elements Type=\"T4\" NumEls=\"2\">\n0 1 2 3\n4 1 3 2\n</Elements>\n";

const SETS: &str = "<ElementSet Size=\"1\">0<Material Type=\"NH\">\
    <ElasticParams NumParams=\"2\">1.5 750</ElasticParams></Material></ElementSet>\
    <ElementSet Size=\"1\"><Material Type=\"LE\"><ElasticParams NumParams=\"2\">3 0.49\
    </ElasticParams><Density>2e-6</Density></Material>\n1\n</ElementSet>\n";

fn model(body: &str) -> String {
    format!("<?xml version=\"1.0\"?>\n<Model>\n<!-- test -->\n{SYSTEM}\n{body}</Model>\n")
}

fn full() -> String {
    model(&format!(
        "{MESH}{SETS}\
         <Constraint DOF=\"2\" Type=\"Fix\" NumNodes=\"2\"><Nodes>0 3</Nodes></Constraint>\n\
         <Constraint Type=\"Fix\" NumNodes=\"1\"><Nodes>1</Nodes></Constraint>\n\
         <Constraint DOF=\"0\" LoadShape=\"RAMP\" NumNodes=\"3\" Type=\"Disp\"><Nodes>0\n2\n3\
         </Nodes><Magnitudes Type=\"UNIFORM\">0.3</Magnitudes></Constraint>\n\
         <Constraint DOF=\"1\" LoadShape=\"STEP\" NumNodes=\"2\" Type=\"Force\"><Nodes>4 2\
         </Nodes><Magnitudes Type=\"DIFFORM\">1 -2</Magnitudes></Constraint>\n\
         <Constraint LoadShape=\"RAMP\" NumNodes=\"all\" Type=\"Gravity\"><Nodes>0</Nodes>\
         <AccelerationMagnitude>4905.0</AccelerationMagnitude>\
         <AccelerationDirection>0 2 0</AccelerationDirection></Constraint>\n\
         <Constraint Type=\"Pressure\" NumFaces=\"1\" FaceType=\"Tri\" LoadShape=\"RAMP\">\
         <Faces>0 1 2</Faces><Magnitude>1</Magnitude></Constraint>\n\
         <ContactPlate><a>-10 2 -10</a><b>10 2 -10</b><c>-10 2 10</c><Disp>0 -0.5 0</Disp>\
         <SlvNodes NumNodes=\"5\">0 1 2 3 4</SlvNodes></ContactPlate>\n\
         <ContactPlate><a>-10 -1 -10</a><b>-10 -1 10</b><c>10 -1 -10</c><Disp>0 0.5 0</Disp>\
         <SlvNodes>4 2</SlvNodes></ContactPlate>\n\
         <Output Freq=\"100\"><Variable>U</Variable></Output>\n"
    ))
}

fn read(text: &str) -> Result<NiftySimModel, NiftySimError> {
    read_niftysim(text.as_bytes())
}

fn err(text: &str) -> NiftySimError {
    match read(text) {
        Ok(m) => panic!("expected an error, read {m:?}"),
        Err(e) => e,
    }
}

#[test]
fn reads_every_part() {
    let m = read(&full()).expect("valid model");
    let s = &m.system;
    assert_eq!((s.time_step, s.total_time), (1e-5, 1.0));
    assert_eq!(s.damping_coeff, Some(0.065));
    assert_eq!(s.density, Some(1e-6));
    assert_eq!(s.do_deformable_collision, Some(false));
    assert_eq!(s.other.get("HGKappa").map(String::as_str), Some("0.075"));
    assert_eq!(m.element_type, "T4");
    assert_eq!(m.nodes.len(), 5);
    assert_eq!(m.nodes[4], [1.0, 1.0, 1.0]);
    assert_eq!(m.tets, vec![[0, 1, 2, 3], [4, 1, 3, 2]]);

    assert_eq!(m.element_sets.len(), 2);
    assert_eq!(
        m.element_sets[0].material,
        NiftyMaterial::NeoHookean { mu: 1.5, k: 750.0 }
    );
    assert_eq!(m.element_sets[0].elements, vec![0]);
    assert_eq!(m.element_sets[0].density, None);
    assert_eq!(
        m.element_sets[1].material,
        NiftyMaterial::Other {
            name: "LE".into(),
            elastic_params: vec![3.0, 0.49],
            visco_params: vec![],
        }
    );
    assert_eq!(m.element_sets[1].elements, vec![1]);
    assert_eq!(m.element_sets[1].density, Some(2e-6));

    let c = &m.constraints;
    assert_eq!(c.len(), 6);
    assert_eq!(c[0].kind, ConstraintKind::Fix { dof: Dof::Z });
    assert_eq!(c[0].nodes, vec![0, 3]);
    assert_eq!(c[0].load_shape, None);
    assert_eq!(c[1].kind, ConstraintKind::Fix { dof: Dof::All });
    assert_eq!(
        c[2].kind,
        ConstraintKind::Disp {
            dof: Dof::X,
            magnitudes: Some(vec![0.3; 3])
        }
    );
    assert_eq!(c[2].nodes, vec![0, 2, 3]);
    assert_eq!(c[2].load_shape.as_deref(), Some("RAMP"));
    assert_eq!(
        c[3].kind,
        ConstraintKind::Force {
            dof: Dof::Y,
            magnitudes: Some(vec![1.0, -2.0])
        }
    );
    assert_eq!(
        c[4].kind,
        ConstraintKind::Gravity {
            magnitude: 4905.0,
            direction: [0.0, 1.0, 0.0]
        }
    );
    assert_eq!(c[4].nodes, vec![0, 1, 2, 3, 4], "NumNodes=\"all\"");
    assert_eq!(
        c[5].kind,
        ConstraintKind::Other {
            name: "Pressure".into()
        }
    );
    assert!(c[5].nodes.is_empty());

    assert_eq!(m.plates.len(), 2);
    assert_eq!(m.plates[0].disp, [0.0, -0.5, 0.0]);
    assert_eq!(m.plates[0].slaves, vec![0, 1, 2, 3, 4]);
    assert_eq!(m.plates[1].slaves, vec![4, 2]);
    assert_eq!(m.ignored, vec!["Output"]);

    // Node 1 fixed in all three DOFs, nodes 0 and 3 in z.
    assert_eq!(m.fixed_dofs(), vec![(0, 2), (1, 0), (1, 1), (1, 2), (3, 2)]);

    // Serializes (e.g. for a job record).
    let json = serde_json::to_value(&m).expect("serializable");
    assert_eq!(json["element_sets"][0]["material"]["type"], "NeoHookean");
    assert_eq!(json["constraints"][0]["kind"]["dof"], "z");
}

#[test]
fn plate_normals_point_into_the_body() {
    let m = read(&full()).expect("valid model");
    // Upper plate at y = 2: (b - a) x (c - a) = (20, 0, 0) x (0, 0, 20) points -y.
    assert_eq!(m.plates[0].normal(), [0.0, -1.0, 0.0]);
    // Lower plate at y = -1, corners wound the other way: +y.
    assert_eq!(m.plates[1].normal(), [0.0, 1.0, 0.0]);
    for p in &m.plates {
        for &x in &m.nodes {
            assert!(p.signed_distance(x) > 0.0);
        }
        // Each plate moves along its normal, toward the body.
        assert!(dot(p.normal(), p.disp) > 0.0);
    }
    assert_eq!(m.plates[0].signed_distance([0.0, 0.0, 0.0]), 2.0);
    // normal_toward flips when the point is behind the plate.
    assert_eq!(m.plates[0].normal_toward([0.0, 5.0, 0.0]), [0.0, 1.0, 0.0]);
    assert_eq!(
        m.plates[0].normal_toward([0.0, -5.0, 0.0]),
        [0.0, -1.0, 0.0]
    );
    let degenerate = ContactPlate {
        a: [0.0; 3],
        b: [1.0, 0.0, 0.0],
        c: [2.0, 0.0, 0.0],
        disp: [0.0; 3],
        slaves: vec![],
    };
    assert_eq!(degenerate.normal(), [0.0; 3]);
}

#[test]
fn converts_to_a_mesh() {
    let m = read(&full()).expect("valid model");
    let mesh = m.to_mesh().expect("valid mesh");
    assert_eq!(mesh.nodes, m.nodes);
    assert_eq!(mesh.tets, m.tets);
    assert_eq!(mesh.regions, vec!["set_0", "set_1"]);
    assert_eq!(mesh.tet_region, vec![0, 1]);
    let names: Vec<&str> = mesh.node_sets.keys().map(String::as_str).collect();
    assert_eq!(
        names,
        vec![
            "constraint_0_fix",
            "constraint_1_fix",
            "constraint_2_disp",
            "constraint_3_force",
            "constraint_4_gravity",
            "fixed_x",
            "fixed_y",
            "fixed_z",
            "plate_0_slaves",
            "plate_1_slaves",
        ]
    );
    assert_eq!(mesh.node_sets["constraint_3_force"], vec![2, 4]);
    assert_eq!(mesh.node_sets["plate_1_slaves"], vec![2, 4]);
    assert_eq!(mesh.node_sets["fixed_x"], vec![1]);
    assert_eq!(mesh.node_sets["fixed_z"], vec![0, 1, 3]);
}

#[test]
fn inverted_tets_are_reoriented() {
    let text = full().replace("4 1 3 2", "4 1 2 3");
    let m = read(&text).expect("valid model");
    assert_eq!(m.tets[1], [4, 1, 2, 3], "the model keeps the file order");
    let mesh = m.to_mesh().expect("valid mesh");
    assert_eq!(mesh.tets[1], [4, 1, 3, 2]);
}

#[test]
fn shorthand_lists() {
    let sets = "<ElementSet Size=\"all\"><Material Type=\"NH\"><ElasticParams>1 2\
        </ElasticParams></Material></ElementSet>";
    let m = read(&model(&format!(
        "{MESH}{sets}<Constraint Type=\"Fix\" DOF=\"all\" NumNodes=\"3\"><Nodes>2</Nodes>\
         </Constraint>"
    )))
    .expect("valid");
    assert_eq!(m.element_sets[0].elements, vec![0, 1]);
    assert_eq!(m.constraints[0].nodes, vec![2, 3, 4]);
    assert_eq!(m.to_mesh().expect("valid").regions, vec!["set_0"]);

    // Size="2" with one index: the 2 elements from it (NiftySim's shorthand).
    let sets = "<ElementSet Size=\"2\"><Material Type=\"NH\"><ElasticParams>1 2\
        </ElasticParams></Material>0</ElementSet>";
    let m = read(&model(&format!("{MESH}{sets}"))).expect("valid");
    assert_eq!(m.element_sets[0].elements, vec![0, 1]);
    // ... which must stay in range.
    let sets = sets.replace(">0<", ">1<");
    assert!(matches!(
        err(&model(&format!("{MESH}{sets}"))),
        NiftySimError::IndexOutOfRange {
            kind: "element",
            value: 2,
            limit: 2,
            ..
        }
    ));
    // NumNodes="0" needs no list; an element set of size 0 gives no region.
    let sets = format!(
        "{SETS}<ElementSet Size=\"0\"><Material Type=\"NH\"><ElasticParams>1 2\
         </ElasticParams></Material></ElementSet><Constraint Type=\"Fix\" NumNodes=\"0\"/>"
    );
    let m = read(&model(&format!("{MESH}{sets}"))).expect("valid");
    assert!(m.element_sets[2].elements.is_empty());
    assert!(m.constraints[0].nodes.is_empty());
    assert_eq!(m.to_mesh().expect("valid").regions, vec!["set_0", "set_1"]);
}

#[test]
fn t4anp_and_other_materials() {
    let text = model(&format!(
        "{}<ElementSet Size=\"2\">0 1<Material Type=\"NHV\"><ElasticParams NumParams=\"2\">\
         1 2</ElasticParams><ViscoParams NumIsoTerms=\"1\" NumVolTerms=\"0\">0.5 0.1\
         </ViscoParams></Material></ElementSet>",
        MESH.replace("\"T4\"", "\"T4ANP\"")
    ));
    let m = read(&text).expect("valid");
    assert_eq!(m.element_type, "T4ANP");
    assert_eq!(
        m.element_sets[0].material,
        NiftyMaterial::Other {
            name: "NHV".into(),
            elastic_params: vec![1.0, 2.0],
            visco_params: vec![0.5, 0.1],
        }
    );
}

#[test]
fn malformed_numbers_name_element_and_line() {
    let text = full().replace(" 0 1 0\n", " 0 x 0\n");
    match err(&text) {
        NiftySimError::BadNumber {
            at,
            element,
            index,
            found,
            ..
        } => {
            assert_eq!(element, "Model/Nodes");
            assert_eq!(index, 7);
            assert_eq!(found, "x");
            assert_eq!(at.line, 8);
        }
        other => panic!("unexpected {other:?}"),
    }
    let text = full().replace("<TimeStep>1e-5", "<TimeStep>nan");
    assert!(matches!(
        err(&text),
        NiftySimError::BadNumber { ref element, .. } if element == "Model/SystemParams/TimeStep"
    ));
    let text = full().replace("<Nodes>0 3</Nodes>", "<Nodes>0 -3</Nodes>");
    assert!(matches!(
        err(&text),
        NiftySimError::BadNumber { ref element, index: 1, .. }
            if element == "Model/Constraint[0]/Nodes"
    ));
    let text = full().replace("4 1 3 2", "4 1 3 2.0");
    assert!(matches!(err(&text), NiftySimError::BadNumber { .. }));
    let text = full().replace("<Disp>0 -0.5 0</Disp>", "<Disp>0 -0.5</Disp>");
    assert!(matches!(
        err(&text),
        NiftySimError::Count { ref element, expected: 3, found: 2, .. }
            if element == "Model/ContactPlate[0]/Disp"
    ));
}

#[test]
fn counts_must_agree() {
    let e = err(&full().replace("NumNodes=\"5\">\n", "NumNodes=\"6\">\n"));
    assert!(
        matches!(e, NiftySimError::Count { ref element, expected: 18, found: 15, .. }
            if element == "Model/Nodes"),
        "{e}"
    );
    let e = err(&full().replace("NumEls=\"2\"", "NumEls=\"3\""));
    assert!(matches!(
        e,
        NiftySimError::Count {
            expected: 12,
            found: 8,
            ..
        }
    ));
    let e = err(&full().replace("<ElementSet Size=\"1\">0", "<ElementSet Size=\"1\">0 1"));
    assert!(
        matches!(e, NiftySimError::Count { ref element, expected: 1, found: 2, .. }
            if element == "Model/ElementSet[0]"),
        "{e}"
    );
    let e = err(&full().replace("Type=\"Fix\" NumNodes=\"2\"", "Type=\"Fix\" NumNodes=\"3\""));
    assert!(
        matches!(e, NiftySimError::Count { ref element, expected: 3, found: 2, .. }
            if element == "Model/Constraint[0]/Nodes"),
        "{e}"
    );
    let e = err(&full().replace("NumParams=\"2\">1.5", "NumParams=\"3\">1.5"));
    assert!(matches!(
        e,
        NiftySimError::Count {
            expected: 3,
            found: 2,
            ..
        }
    ));
    let e = err(&full().replace("NumParams=\"2\">1.5 750", "NumParams=\"3\">1.5 750 1"));
    assert!(
        matches!(e, NiftySimError::BadValue { ref element, .. }
            if element == "Model/ElementSet[0]/Material/ElasticParams"),
        "{e}"
    );
    let e = err(&full().replace("UNIFORM\">0.3", "UNIFORM\">0.3 0.4"));
    assert!(matches!(
        e,
        NiftySimError::Count {
            expected: 1,
            found: 2,
            ..
        }
    ));
    let e = err(&full().replace("DIFFORM\">1 -2", "DIFFORM\">1 -2 3"));
    assert!(matches!(
        e,
        NiftySimError::Count {
            expected: 2,
            found: 3,
            ..
        }
    ));
    let e = err(&full().replace("<SlvNodes NumNodes=\"5\">", "<SlvNodes NumNodes=\"4\">"));
    assert!(matches!(
        e,
        NiftySimError::Count {
            expected: 4,
            found: 5,
            ..
        }
    ));
    let e = err(&full().replace("<ElementSet Size=\"1\">0", "<ElementSet Size=\"3\">0"));
    assert!(matches!(
        e,
        NiftySimError::BadAttribute {
            attribute: "Size",
            ..
        }
    ));
}

#[test]
fn indices_must_be_in_range() {
    match err(&full().replace("4 1 3 2", "4 1 3 5")) {
        NiftySimError::IndexOutOfRange {
            at,
            element,
            index,
            kind,
            value,
            limit,
        } => {
            assert_eq!(element, "Model/Elements");
            assert_eq!((index, kind, value, limit), (7, "node", 5, 5));
            assert_eq!(at.line, 14);
        }
        other => panic!("unexpected {other:?}"),
    }
    let e = err(&full().replace("\n1\n</ElementSet>", "\n2\n</ElementSet>"));
    assert!(
        matches!(e, NiftySimError::IndexOutOfRange { ref element, kind: "element", value: 2, .. }
            if element == "Model/ElementSet[1]"),
        "{e}"
    );
    let e = err(&full().replace("<Nodes>0 3</Nodes>", "<Nodes>0 7</Nodes>"));
    assert!(matches!(
        e,
        NiftySimError::IndexOutOfRange {
            kind: "node",
            value: 7,
            index: 1,
            ..
        }
    ));
    let e = err(&full().replace("<SlvNodes>4 2</SlvNodes>", "<SlvNodes>4 5</SlvNodes>"));
    assert!(
        matches!(e, NiftySimError::IndexOutOfRange { ref element, .. }
            if element == "Model/ContactPlate[1]/SlvNodes"),
        "{e}"
    );
}

#[test]
fn unsupported_and_missing_parts() {
    let e = err(&full().replace("Type=\"T4\"", "Type=\"H8\""));
    assert!(
        matches!(e, NiftySimError::UnsupportedElementType { ref element_type, .. }
            if element_type == "H8"),
        "{e}"
    );
    let e = err(&model("<VTKMesh Type=\"T4\">mesh.vtk</VTKMesh>"));
    assert!(matches!(e, NiftySimError::Unsupported { .. }), "{e}");
    let e = err(&full().replace(
        "<Constraint DOF=\"2\" Type=\"Fix\"",
        "<Constraint SpecType=\"NORMAL\" DOF=\"2\" Type=\"Fix\"",
    ));
    assert!(matches!(e, NiftySimError::Unsupported { .. }), "{e}");
    let e = err(&full().replace("UNIFORM\">0.3", "FILE\">disp.txt"));
    assert!(matches!(e, NiftySimError::Unsupported { .. }), "{e}");
    let e = err(&full().replace("DOF=\"2\"", "DOF=\"3\""));
    assert!(
        matches!(e, NiftySimError::BadAttribute { attribute: "DOF", ref value, .. }
            if value == "3"),
        "{e}"
    );
    let e = err(&full().replace("<TimeStep>1e-5</TimeStep>", ""));
    assert!(
        matches!(e, NiftySimError::MissingElement { child: "TimeStep", ref element, .. }
            if element == "Model/SystemParams"),
        "{e}"
    );
    let e = err(&full().replace(" NumEls=\"2\"", ""));
    assert!(
        matches!(
            e,
            NiftySimError::MissingAttribute {
                attribute: "NumEls",
                ..
            }
        ),
        "{e}"
    );
    let e = err(&full().replace("<Material Type=\"NH\">", "<Material>"));
    assert!(
        matches!(
            e,
            NiftySimError::MissingAttribute {
                attribute: "Type",
                ..
            }
        ),
        "{e}"
    );
    let e = err(&full().replace("<Nodes>0 3</Nodes>", ""));
    assert!(
        matches!(e, NiftySimError::MissingElement { child: "Nodes", ref element, .. }
            if element == "Model/Constraint[0]"),
        "{e}"
    );
    let e = err(&full().replace(
        "<AccelerationDirection>0 2 0",
        "<AccelerationDirection>0 0 0",
    ));
    assert!(matches!(e, NiftySimError::BadValue { .. }), "{e}");
    let e = err(&full().replace("<c>-10 2 10</c>", "<c>20 2 -10</c>"));
    assert!(
        matches!(e, NiftySimError::DegeneratePlate { ref element, .. }
            if element == "Model/ContactPlate[0]"),
        "{e}"
    );
    let e = err("<VTKFile/>");
    assert!(matches!(e, NiftySimError::NotAModel { .. }), "{e}");
    let e = err(&full().replace("</Elements>", ""));
    assert!(matches!(e, NiftySimError::Xml(_)), "{e}");
}

#[test]
fn element_sets_must_partition_the_elements() {
    let m = read(&full().replace("\n1\n</ElementSet>", "\n0\n</ElementSet>")).expect("reads");
    assert!(matches!(
        m.to_mesh(),
        Err(NiftySimError::ElementInTwoSets {
            element: 0,
            first: 0,
            second: 1
        })
    ));
    let mut m = read(&full()).expect("reads");
    m.element_sets.truncate(1);
    assert!(matches!(
        m.to_mesh(),
        Err(NiftySimError::ElementInNoSet { element: 1 })
    ));
    m.element_sets[0].elements.push(9);
    assert!(matches!(
        m.to_mesh(),
        Err(NiftySimError::ElementOutOfRange { element: 9, .. })
    ));
    // A degenerate tet fails validation.
    let m = read(&full().replace(" 1 1 1\n", " 0.5 0.5 0\n")).expect("reads");
    assert!(matches!(m.to_mesh(), Err(NiftySimError::Invalid(_))));
}

#[test]
fn truncated_input_never_panics() {
    let text = full();
    let bytes = text.as_bytes();
    for end in (0..bytes.len()).step_by(7) {
        let _ = read_niftysim(&bytes[..end]);
    }
    assert!(matches!(
        read_niftysim(b" \n"),
        Err(NiftySimError::NotAModel { .. })
    ));
    assert!(read_niftysim(&[0xff, 0xfe, b'<']).is_err());
}

#[test]
fn file_errors_carry_the_path() {
    let path = Path::new("/nonexistent/dir/model.xml");
    assert!(matches!(
        read_niftysim_file(path),
        Err(NiftySimError::Io { .. })
    ));
}

const SHARED: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/niftysim-breast-compression/"
);

#[test]
fn real_breast_compression_model() {
    let path = Path::new(SHARED).join("volmesh3-model.xml");
    if !path.exists() {
        eprintln!(
            "note: {} absent; skipping the real-model test",
            path.display()
        );
        return;
    }
    let m = read_niftysim_file(&path).expect("real model reads");
    assert_eq!(m.system.time_step, 1e-5);
    assert_eq!(m.system.total_time, 1.0);
    assert_eq!(m.system.damping_coeff, Some(0.065));
    assert_eq!(m.system.density, Some(1e-6));
    assert_eq!(m.system.do_deformable_collision, Some(false));
    assert_eq!(m.element_type, "T4");
    assert_eq!(m.nodes.len(), 17_595);
    assert_eq!(m.tets.len(), 95_865);
    assert!(m.ignored.is_empty());

    // Three NH sets (in some order): (size, mu, K, Young's modulus E), kPa; nu = 0.499
    // exactly, so K/mu = 499.67 (about 500).
    let expected = [
        (73_903, 1.4877, 743.33, 4.46),
        (15_119, 5.0367, 2516.67, 15.1),
        (6_843, 6.6711, 3333.33, 20.0),
    ];
    assert_eq!(m.element_sets.len(), 3);
    for &(size, mu_want, k_want, e_want) in &expected {
        let set = m
            .element_sets
            .iter()
            .find(|s| s.elements.len() == size)
            .expect("set of that size");
        match set.material {
            NiftyMaterial::NeoHookean { mu, k } => {
                assert!((mu - mu_want).abs() < 1e-4, "{mu}");
                assert!((k - k_want).abs() < 1e-2, "{k}");
                let nu = (3.0 * k - 2.0 * mu) / (2.0 * (3.0 * k + mu));
                assert!((nu - 0.499).abs() < 1e-9, "{nu}");
                assert!((9.0 * k * mu / (3.0 * k + mu) - e_want).abs() < 1e-9);
            }
            ref other => panic!("unexpected material {other:?}"),
        }
        assert_eq!(set.density, None);
    }

    // 1,171 nodes fixed in z, at the chest wall (z about 0).
    let fixed = m.fixed_dofs();
    assert_eq!(fixed.len(), 1_171);
    assert!(fixed.iter().all(|&(_, d)| d == 2));
    assert!(fixed.iter().all(|&(n, _)| m.nodes[n][2].abs() < 1.5));

    // Ramped gravity, 4905 mm/s^2 along +y, on every node.
    let gravity: Vec<&Constraint> = m
        .constraints
        .iter()
        .filter(|c| matches!(c.kind, ConstraintKind::Gravity { .. }))
        .collect();
    assert_eq!(gravity.len(), 1);
    assert_eq!(
        gravity[0].kind,
        ConstraintKind::Gravity {
            magnitude: 4905.0,
            direction: [0.0, 1.0, 0.0]
        }
    );
    assert_eq!(gravity[0].nodes.len(), 17_595);
    assert_eq!(gravity[0].load_shape.as_deref(), Some("RAMP"));
    assert_eq!(m.constraints.len(), 2);

    // Two plates, every node a slave of each, both normals pointing into the breast.
    assert_eq!(m.plates.len(), 2);
    assert_eq!(m.plates[0].disp, [0.0, -15.0, 0.0]);
    assert_eq!(m.plates[1].disp, [0.0, 46.638, 0.0]);
    assert_eq!(m.plates[0].a, [-468.181, 166.66, -500.063]);
    assert_eq!(m.plates[1].a, [-468.181, 39.952, -500.063]);
    assert_eq!(m.plates[0].normal(), [0.0, -1.0, 0.0]);
    assert_eq!(m.plates[1].normal(), [0.0, 1.0, 0.0]);
    let n = m.nodes.len() as f64;
    let centroid = m.nodes.iter().fold([0.0; 3], |acc, p| {
        [acc[0] + p[0] / n, acc[1] + p[1] / n, acc[2] + p[2] / n]
    });
    for p in &m.plates {
        assert_eq!(p.slaves.len(), 17_595);
        assert_eq!(p.normal_toward(centroid), p.normal());
        let min = m
            .nodes
            .iter()
            .map(|&x| p.signed_distance(x))
            .fold(f64::MAX, f64::min);
        // Every node on the body side, the extreme ones touching the plate.
        assert!(min.abs() < 1e-9, "{min}");
        assert!(
            dot(p.normal(), p.disp) > 0.0,
            "the plate moves toward the breast"
        );
    }
    // 61.6 mm of compression in total.
    let closing: f64 = m.plates.iter().map(|p| dot(p.normal(), p.disp)).sum();
    assert!((closing - 61.638).abs() < 1e-9);

    let mesh = m
        .to_mesh()
        .expect("the real model converts to a valid mesh");
    assert_eq!(mesh.tets, m.tets, "no tet needs reorienting");
    assert_eq!(mesh.regions, vec!["set_0", "set_1", "set_2"]);
    assert_eq!(mesh.node_sets["fixed_z"].len(), 1_171);
    assert_eq!(mesh.node_sets["constraint_0_fix"].len(), 1_171);
    assert_eq!(mesh.node_sets["plate_1_slaves"].len(), 17_595);
    assert!(mesh.volume() > 0.0);

    // Same node order and tets as volmesh3.vtk; sets 0, 1, 2 = materials 1, 2, 3.
    let vtk_path = Path::new(SHARED).join("volmesh3.vtk");
    if !vtk_path.exists() {
        eprintln!(
            "note: {} absent; skipping the comparison",
            vtk_path.display()
        );
        return;
    }
    let v = crate::vtk::read_vtk_file(&vtk_path).expect("volmesh3.vtk reads");
    assert_eq!(v.mesh.tets, mesh.tets);
    assert_eq!(v.mesh.tet_region, mesh.tet_region);
    assert_eq!(v.mesh.regions, vec!["region_1", "region_2", "region_3"]);
    let max_dx = v
        .mesh
        .nodes
        .iter()
        .zip(&mesh.nodes)
        .flat_map(|(a, b)| (0..3).map(move |k| (a[k] - b[k]).abs()))
        .fold(0.0, f64::max);
    assert!(max_dx < 1e-3, "{max_dx}");
    let (_, _, bc) = &v.point_data[0];
    let bc_fixed: Vec<usize> = (0..bc.len()).filter(|&i| bc[i] == 1.0).collect();
    assert_eq!(bc_fixed, mesh.node_sets["fixed_z"]);
}
