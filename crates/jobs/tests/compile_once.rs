//! A job is validated and prepared once per compile: every mesh, surface and trace it names
//! is resolved exactly once, and a compiled plan runs without its inputs (`Plan::run` takes
//! none), so a run cannot resolve or validate them again.

use mammasim_fe::mesh::Mesh;
use mammasim_fe::surface::{GroupedSurface, Surface};
use mammasim_jobs::builtin::Builtins;
use mammasim_jobs::marker_trace::MarkerTrace;
use mammasim_jobs::{
    GroupedSurfaceSource, Inputs, JobSpec, MeshSource, Resolver, SpecError, SurfaceSource,
    TraceSource,
};
use serde_json::json;
use std::cell::RefCell;

/// The resolver, counting what it is asked for.
struct Counting<'a> {
    inner: Resolver<'a>,
    asked: RefCell<Vec<String>>,
}

impl Inputs for Counting<'_> {
    fn mesh(&self, source: &MeshSource, pointer: &str) -> Result<Mesh, SpecError> {
        self.asked.borrow_mut().push(format!("mesh {pointer}"));
        self.inner.mesh(source, pointer)
    }
    fn surface(&self, source: &SurfaceSource, pointer: &str) -> Result<Surface, SpecError> {
        self.asked.borrow_mut().push(format!("surface {pointer}"));
        self.inner.surface(source, pointer)
    }
    fn grouped_surface(
        &self,
        source: &GroupedSurfaceSource,
        pointer: &str,
    ) -> Result<GroupedSurface, SpecError> {
        self.asked.borrow_mut().push(format!("surface {pointer}"));
        self.inner.grouped_surface(source, pointer)
    }
    fn trace(&self, source: &TraceSource, pointer: &str) -> Result<MarkerTrace, SpecError> {
        self.asked.borrow_mut().push(format!("trace {pointer}"));
        self.inner.trace(source, pointer)
    }
}

fn compile(job: serde_json::Value, builtins: &Builtins) -> Vec<String> {
    let spec: JobSpec = serde_json::from_value(job).expect("a job spec");
    let inputs = Counting {
        inner: Resolver::uploads(builtins),
        asked: RefCell::new(Vec::new()),
    };
    let plan = spec.compile(&inputs).expect("compiles");
    assert!(plan.facts().equations > 0);
    let mut asked = inputs.asked.into_inner();
    asked.sort();
    asked
}

fn nh(c10: f64) -> serde_json::Value {
    json!({"model": "neo_hookean", "c10_kpa": c10, "nu": 0.495})
}

#[test]
fn a_static_job_resolves_its_mesh_once() {
    let b = Builtins::new();
    let asked = compile(
        json!({"kind": "static", "mesh": "breast_on_slab",
               "materials": {"breast": nh(0.54), "chestwall": nh(5.0)},
               "gravity_m_s2": [0, -9.81, 0], "fixed": ["posterior"], "landmarks": ["nipple"]}),
        &b,
    );
    assert_eq!(asked, ["mesh /mesh"]);
}

#[test]
fn a_compression_job_resolves_each_input_once() {
    let b = Builtins::new();
    let square = json!({"vertices": [[-100, -100, 40], [100, -100, 40], [100, 100, 40], [-100, 100, 40]],
                        "triangles": [[0, 1, 2], [0, 2, 3]]});
    let asked = compile(
        json!({"kind": "compression",
               "breast": {"mesh": "lesion_phantom_host",
                          "materials": {"breast": nh(1.1), "chestwall": nh(5.0)},
                          "fixed": ["posterior"]},
               "lesion": {"model": "embedded", "mesh": "lesion_phantom_lesion", "material": nh(4.2)},
               "target_surface": {"surface": square},
               "observed": {"mesh": "lesion_phantom_lesion"}}),
        &b,
    );
    assert_eq!(
        asked,
        [
            "mesh /breast/mesh",
            "mesh /lesion/mesh",
            "mesh /observed/mesh",
            "surface /target_surface/surface"
        ]
    );
}

#[test]
fn a_calibrate_job_resolves_its_mesh_and_trace_once() {
    let b = Builtins::new();
    // a recorded trace of 40 frames: the torso leaning, the nipples riding along
    let n = 40;
    let times: Vec<f64> = (0..n).map(|i| i as f64 * 0.05).collect();
    let track = |p: [f64; 3]| -> Vec<[f64; 3]> {
        (0..n)
            .map(|i| {
                let a = (i as f64 / n as f64) * 0.6;
                [
                    p[0],
                    p[1] * a.cos() - p[2] * a.sin(),
                    p[1] * a.sin() + p[2] * a.cos(),
                ]
            })
            .collect()
    };
    let markers = json!({
        "LPSIS": track([80.0, -300.0, -60.0]), "RPSIS": track([-80.0, -300.0, -60.0]),
        "T7": track([0.0, 150.0, -90.0]),
        "nipple_left": track([90.0, 0.0, 100.0]), "nipple_right": track([-90.0, 0.0, 100.0])});
    let asked = compile(
        json!({"kind": "calibrate",
               "subject": {"mesh": "phantom_coarse",
                           "materials": {"breast": nh(0.3), "chestwall": nh(5.0)}},
               "trace": {"inline": {"times_s": times, "markers": markers}}}),
        &b,
    );
    assert_eq!(asked, ["mesh /subject/mesh", "trace /trace"]);
}

/// Errors name the field where it is: the trace of a lean motion sits at
/// `/motion/lean/trace`, its markers at `/motion/lean/markers`.
#[test]
fn a_dynamic_jobs_trace_errors_name_the_motion_they_sit_in() {
    let b = Builtins::new();
    let inputs = Resolver::uploads(&b);
    let job = |trace: serde_json::Value, markers: serde_json::Value| -> JobSpec {
        serde_json::from_value(json!({"kind": "dynamic",
            "subject": {"mesh": "phantom_coarse",
                        "materials": {"breast": nh(0.3), "chestwall": nh(5.0)}},
            "motion": {"lean": {"trace": trace, "markers": markers}}}))
        .expect("a dynamic spec")
    };
    let short = json!({"inline": {"times_s": [0.0, 0.1], "markers": {}}});
    let e = job(short, json!({}))
        .compile(&inputs)
        .err()
        .expect("refused");
    assert_eq!(e.pointer, "/motion/lean/trace/inline/times_s", "{e}");
    let n = 5;
    let track: Vec<[f64; 3]> = (0..n).map(|i| [0.0, 0.0, i as f64]).collect();
    let trace = json!({"inline": {"times_s": (0..n).map(|i| i as f64 * 0.1).collect::<Vec<_>>(),
        "markers": {"LPSIS": track, "RPSIS": track, "T7": track, "nipple_left": track}}});
    let e = job(trace, json!({}))
        .compile(&inputs)
        .err()
        .expect("refused");
    assert_eq!(e.pointer, "/motion/lean/markers/nipple_right", "{e}");
    let e = job(json!({"id": "nope"}), json!({}))
        .compile(&inputs)
        .err()
        .expect("refused");
    assert_eq!(e.pointer, "/motion/lean/trace/id", "{e}");
}

/// The study's settings are checked where they are defined and named where they sit in the
/// job: the unloading of a dynamic job at `/unload`, a calibration's at `/settings/unload`.
#[test]
fn settings_errors_are_placed_under_the_field_they_sit_in() {
    let b = Builtins::new();
    let inputs = Resolver::uploads(&b);
    let subject = json!({"mesh": "phantom_coarse",
                         "materials": {"breast": nh(0.3), "chestwall": nh(5.0)}});
    let dynamic: JobSpec = serde_json::from_value(json!({"kind": "dynamic", "subject": subject,
        "motion": {"lean_profile": {}}, "unload": {"max_iterations": 0}}))
    .expect("a dynamic spec");
    let e = dynamic.compile(&inputs).err().expect("refused");
    assert_eq!(e.pointer, "/unload/max_iterations", "{e}");
    let calibrate: JobSpec =
        serde_json::from_value(json!({"kind": "calibrate", "subject": subject,
        "trace": {"synthetic": {"alpha": 7.25}},
        "settings": {"unload": {"tolerance_mm": 0}, "dynamics": {"dt_s": 0.04}}}))
        .expect("a calibrate spec");
    let e = calibrate.compile(&inputs).err().expect("refused");
    assert_eq!(e.pointer, "/settings/unload/tolerance_mm", "{e}");
    let calibrate: JobSpec =
        serde_json::from_value(json!({"kind": "calibrate", "subject": subject,
        "trace": {"synthetic": {"alpha": 7.25}}, "settings": {"dynamics": {"dt_s": 2.0}}}))
        .expect("a calibrate spec");
    let e = calibrate.compile(&inputs).err().expect("refused");
    assert_eq!(e.pointer, "/settings/dynamics/dt_s", "{e}");
}
