//! What each fuzz target does with its input: the reader the service or the command line calls
//! on untrusted bytes, then what they do next with what it accepts. A target must never panic,
//! and whatever a reader accepts must survive the way it is stored:
//!
//! - a volume mesh: its quality summary (`MeshSummary::of`, shown on upload) and the native
//!   JSON the store keeps, read back to the same mesh (an accepted upload that cannot be read
//!   again would fail every job that names it);
//! - a surface: every triangle's vertices exist;
//! - a marker trace: the CSV the store keeps, read back to the same trace;
//! - a job spec: `JobSpec::compile` on the built-in subjects, as submission does.
//!
//! The fuzz binaries (`fuzz_targets/`) and the regression test of the main crate
//! (`tests/fuzz_regressions.rs`, which includes this file) share this code, so a crasher
//! committed under `fuzz/regressions/<target>/` is replayed by `cargo test`.

use mammasim_fe::mesh::{Mesh, MeshSummary};
use mammasim_io::trace::Trace;
use std::sync::OnceLock;

/// The fuzz targets, one per reader, and the job-spec JSON.
pub const TARGETS: [&str; 11] = [
    "msh",
    "vtu",
    "vtk",
    "inp",
    "json_mesh",
    "stl",
    "obj",
    "trc",
    "csv",
    "niftysim",
    "job_spec",
];

/// Runs target `target` on `data` and says whether its reader accepted it; panics where a
/// reader or what follows it is wrong.
pub fn run(target: &str, data: &[u8]) -> bool {
    let text = || std::str::from_utf8(data).ok();
    match target {
        "msh" => mesh(mammasim_io::gmsh::read_msh(data).ok()),
        "vtu" => mesh(mammasim_io::vtk::read_vtu(data).ok().map(|m| m.mesh)),
        "vtk" => mesh(mammasim_io::vtk::read_legacy_vtk(data).ok().map(|m| m.mesh)),
        "inp" => mesh(text().and_then(|t| mammasim_io::abaqus::read_inp(t).ok())),
        "json_mesh" => mesh(text().and_then(|t| mammasim_io::json_mesh::read_json_mesh(t).ok())),
        "niftysim" => match mammasim_io::niftysim::read_niftysim(data) {
            Ok(model) => {
                let _ = model.fixed_dofs();
                mesh(model.to_mesh().ok())
            }
            Err(_) => false,
        },
        "stl" => match mammasim_io::surface::read_stl(data) {
            Ok(s) => surface(&s),
            Err(_) => false,
        },
        "obj" => {
            let plain = mammasim_io::surface::read_obj(data).map(|s| surface(&s));
            let grouped = mammasim_io::surface::read_obj_groups(data).map(|g| {
                assert_eq!(g.group.len(), g.surface.triangles.len());
                assert!(g.group.iter().all(|&i| i < g.groups.len()));
                surface(&g.surface)
            });
            assert_eq!(
                plain.is_ok(),
                grouped.is_ok(),
                "OBJ read with and without groups"
            );
            grouped.is_ok()
        }
        "trc" => trace(mammasim_io::trace::read_trc(data).ok()),
        "csv" => trace(mammasim_io::trace::read_trace_csv(data).ok()),
        "job_spec" => job_spec(data),
        other => panic!("no fuzz target '{other}'"),
    }
}

fn mesh(mesh: Option<Mesh>) -> bool {
    let Some(mesh) = mesh else { return false };
    let _ = MeshSummary::of(&mesh);
    let stored = mammasim_io::json_mesh::write_json_mesh(&mesh);
    match mammasim_io::json_mesh::read_json_mesh(&stored) {
        Ok(back) => assert!(
            back == mesh,
            "the stored JSON of an accepted mesh reads back to another mesh"
        ),
        Err(e) => panic!("the stored JSON of an accepted mesh cannot be read: {e}"),
    }
    true
}

fn surface(s: &mammasim_fe::surface::Surface) -> bool {
    let n = s.vertices.len();
    assert!(
        s.triangles.iter().flatten().all(|&v| v < n),
        "a triangle names a vertex that does not exist"
    );
    true
}

fn trace(t: Option<Trace>) -> bool {
    let Some(t) = t else { return false };
    let stored = mammasim_io::trace::write_trace_csv(&t);
    let back = match mammasim_io::trace::read_trace_csv(stored.as_bytes()) {
        Ok(b) => b,
        Err(e) => panic!("the stored CSV of an accepted trace cannot be read: {e}"),
    };
    assert_eq!(back.markers, t.markers, "marker names change when stored");
    assert_eq!(back.time_s, t.time_s, "frame times change when stored");
    assert_eq!(back.gaps, t.gaps, "gaps change when stored");
    let same = |a: &[f64; 3], b: &[f64; 3]| {
        a.iter()
            .zip(b)
            .all(|(x, y)| x == y || (!x.is_finite() && !y.is_finite()))
    };
    for (m, (a, b)) in t.positions_mm.iter().zip(&back.positions_mm).enumerate() {
        assert!(
            a.len() == b.len() && a.iter().zip(b).all(|(p, q)| same(p, q)),
            "positions of marker {m} change when stored"
        );
    }
    let _ = mammasim_jobs::marker_trace::MarkerTrace::from_io(&back);
    true
}

/// Accepted: the spec parses and compiles.
fn job_spec(data: &[u8]) -> bool {
    static BUILTINS: OnceLock<mammasim_jobs::builtin::Builtins> = OnceLock::new();
    let Ok(spec) = mammasim_jobs::JobSpec::from_json(data) else {
        return false;
    };
    let builtins = BUILTINS.get_or_init(mammasim_jobs::builtin::Builtins::new);
    spec.compile(&mammasim_jobs::Resolver::uploads(builtins))
        .is_ok()
}
