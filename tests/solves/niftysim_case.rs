//! The public NiftySim breast-compression case (`../shared/data/niftysim-breast-compression/`,
//! an MRI-derived breast of 95 865 tets squeezed by 61.6 mm between two plates) imported and
//! run as a `compression` job, against the peer solver's compressed mesh. About four minutes
//! on 2 cores; skipped when the data folder is absent.

use mammasim::fe::mass_centre::lumped_masses;
use mammasim::fe::solver::Silent;
use mammasim::io::mesh_file::read_mesh_file;
use mammasim::io::niftysim::read_niftysim_file;
use mammasim::jobs::builtin::Builtins;
use mammasim::jobs::niftysim_import::compression_spec_from_niftysim;
use mammasim::jobs::Resolver;
use std::path::Path;

const DIR: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/data/niftysim-breast-compression/"
);

#[test]
fn the_public_case_lands_within_one_and_a_half_millimetres_of_niftysim() {
    crate::one_solver_thread();
    let dir = Path::new(DIR);
    let (model_file, reference_file) = (
        dir.join("volmesh3-model.xml"),
        dir.join("volmesh3_compressed.vtk"),
    );
    if !model_file.exists() || !reference_file.exists() {
        eprintln!("skipped: {} not found", dir.display());
        return;
    }
    let nifty = read_niftysim_file(&model_file).unwrap();
    let spec = compression_spec_from_niftysim(
        &nifty,
        &model_file.display().to_string(),
        Some(&reference_file.display().to_string()),
        40,
    )
    .unwrap();
    let reference = read_mesh_file(&reference_file).unwrap();
    let upper_plate = reference
        .nodes
        .iter()
        .map(|p| p[1])
        .fold(f64::MIN, f64::max);
    let lower_plate = reference
        .nodes
        .iter()
        .map(|p| p[1])
        .fold(f64::MAX, f64::min);
    // the spec names the model file and the peer's compressed mesh by path: the command
    // line's resolver reads them; no wall-clock stop (the claim is the answer, not the time,
    // which benches/ measures)
    let builtins = Builtins::new();
    let out = spec
        .problem(&Resolver::files(&builtins, dir))
        .unwrap()
        .run(&Silent, Some(f64::INFINITY))
        .unwrap();

    // the peer's answer, node for node (measured 1.30 mm RMS, 3.07 mm at most)
    let r = out.report.reference.as_ref().unwrap();
    assert_eq!(r.nodes, 17_595);
    assert!(r.rms_mm < 1.5, "RMS {} mm", r.rms_mm);
    assert!(r.max_mm < 4.0, "largest {} mm", r.max_mm);

    // nothing inverted, and the plates hold the weight: gravity (4.905 m/s^2 along +y) is
    // balanced by the plates (the chest wall holds z only, the mass-centre pin x) and by the
    // stabilization springs left at the end (1e-3 mu h per node, reported in a warning),
    // which carry 2% of it (measured: 2879 of 2939 mN on the plates)
    let model = &out.outcome.model;
    assert!(out.outcome.report.min_jacobian > 0.5);
    let mass_kg: f64 = lumped_masses(model).iter().sum();
    let weight_mn = mass_kg * model.gravity_m_s2[1] * 1e3;
    let plates = &out.outcome.report.plates;
    assert!(out
        .outcome
        .report
        .warnings
        .iter()
        .any(|w| w.contains("stabilization")));
    let push_y: f64 = plates.iter().map(|p| p.force_mn[1]).sum();
    assert!(
        (push_y + weight_mn).abs() < 0.03 * weight_mn.abs(),
        "plates {push_y} mN vs weight {weight_mn} mN"
    );
    // and the breast spans the gap between them as NiftySim's does (the penalty leaves
    // about 0.13 mm of penetration)
    let deformed: Vec<f64> = model
        .mesh
        .nodes
        .iter()
        .zip(&out.outcome.solution.displacement)
        .map(|(p, u)| p[1] + u[1])
        .collect();
    let top = deformed.iter().copied().fold(f64::MIN, f64::max);
    let bottom = deformed.iter().copied().fold(f64::MAX, f64::min);
    assert!((top - upper_plate).abs() < 0.3, "{top} vs {upper_plate}");
    assert!(
        (bottom - lower_plate).abs() < 0.3,
        "{bottom} vs {lower_plate}"
    );
}
