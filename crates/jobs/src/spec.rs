//! The tagged job specification: parsed from `mammasim run spec.json` and `POST /v1/jobs`,
//! compiled once into a [`Plan`].

use crate::bra_fit_spec::BraFitSpec;
use crate::compression_spec::{CompressionSpec, LesionSpec};
use crate::implant_spec::ImplantSpec;
use crate::inputs::{Inputs, Upload};
use crate::lean_spec::{CalibrateSpec, DynamicSpec};
use crate::plan::{Plan, Work};
use crate::source::{MeshSource, TraceSource};
use crate::spec_error::{pointer_key, SpecError};
use crate::static_spec::StaticSpec;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// A job, tagged by `"kind"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[allow(clippy::large_enum_variant)]
pub enum JobSpec {
    Static(StaticSpec),
    Dynamic(DynamicSpec),
    Calibrate(CalibrateSpec),
    Compression(CompressionSpec),
    BraFit(BraFitSpec),
    Implant(ImplantSpec),
}

/// The kinds, in the order the errors list them.
const KINDS: [&str; 6] = [
    "static",
    "dynamic",
    "calibrate",
    "compression",
    "bra_fit",
    "implant",
];

/// The longest piece of the request an error message quotes, characters: a 1 MB unknown key
/// is named by its start, not echoed whole.
const QUOTED_MAX: usize = 200;

/// `message` cut to [`QUOTED_MAX`] characters (with an ellipsis when cut).
fn short(message: &str) -> String {
    crate::spec_error::shorten(message, QUOTED_MAX)
}

/// A variant's spec (or any other request document) from its JSON value, errors at the
/// pointer serde reached: `/steps` for `"steps": "two"`, `/subject/mesh` for a missing mesh.
pub fn variant<T: DeserializeOwned>(v: serde_json::Value) -> Result<T, SpecError> {
    serde_path_to_error::deserialize(v).map_err(|e| {
        let message = e.inner().to_string();
        let mut segments: Vec<_> = e.path().iter().collect();
        // an unknown field is pointed at the object it is in (the message names it, cut
        // short: a key may be a megabyte long)
        if message.starts_with("unknown field") {
            segments.pop();
        }
        let mut pointer = String::new();
        for segment in segments {
            use serde_path_to_error::Segment;
            match segment {
                Segment::Seq { index } => pointer.push_str(&format!("/{index}")),
                Segment::Map { key } => pointer.push_str(&format!("/{}", pointer_key(key))),
                Segment::Enum { variant } => {
                    pointer.push_str(&format!("/{}", pointer_key(variant)))
                }
                Segment::Unknown => {}
            }
        }
        // a missing field is named where it belongs, not at its parent
        if let Some(field) = message
            .strip_prefix("missing field `")
            .and_then(|m| m.split('`').next())
        {
            pointer.push_str(&format!("/{}", pointer_key(field)));
        }
        SpecError::new(pointer, short(&message))
    })
}

impl JobSpec {
    /// Parses a job from its JSON text, each error at the pointer of the field it is about
    /// (the text's line and column when it is not JSON at all). The command line and the
    /// service both read specs here.
    pub fn from_json(text: &[u8]) -> Result<JobSpec, SpecError> {
        let mut v: serde_json::Value = serde_json::from_slice(text).map_err(|e| {
            SpecError::new(
                "",
                format!(
                    "not JSON (line {}, column {}): {}",
                    e.line(),
                    e.column(),
                    short(&e.to_string())
                ),
            )
        })?;
        let kind = match v.as_object_mut() {
            Some(o) => o.remove("kind"),
            None => {
                return Err(SpecError::new(
                    "",
                    "an experiment definition is a JSON object",
                ))
            }
        };
        let kind = match kind {
            Some(serde_json::Value::String(k)) => k,
            Some(_) => return Err(SpecError::new("/kind", "the kind is a string")),
            None => {
                return Err(SpecError::new(
                    "/kind",
                    format!("missing: one of {}", KINDS.join(", ")),
                ))
            }
        };
        match kind.as_str() {
            "static" => variant(v).map(JobSpec::Static),
            "dynamic" => variant(v).map(JobSpec::Dynamic),
            "calibrate" => variant(v).map(JobSpec::Calibrate),
            "compression" => variant(v).map(JobSpec::Compression),
            "bra_fit" => variant(v).map(JobSpec::BraFit),
            "implant" => variant(v).map(JobSpec::Implant),
            other => Err(SpecError::new(
                "/kind",
                format!("unknown kind '{}' ({})", short(other), KINDS.join(", ")),
            )),
        }
    }

    pub fn kind(&self) -> &'static str {
        match self {
            JobSpec::Static(_) => "static",
            JobSpec::Dynamic(_) => "dynamic",
            JobSpec::Calibrate(_) => "calibrate",
            JobSpec::Compression(_) => "compression",
            JobSpec::BraFit(_) => "bra_fit",
            JobSpec::Implant(_) => "implant",
        }
    }

    /// Validates the whole job and prepares everything its run needs, resolving each mesh,
    /// surface and trace it names through `inputs` once. Errors name the field by its JSON
    /// pointer.
    pub fn compile(&self, inputs: &dyn Inputs) -> Result<Plan, SpecError> {
        let (work, facts) = match self {
            JobSpec::Static(s) => {
                let (p, f) = s.compile(inputs)?;
                (Work::Static(Box::new(p)), f)
            }
            JobSpec::Compression(c) => {
                let (p, f) = c.compile(inputs)?;
                (Work::Compression(Box::new(p)), f)
            }
            JobSpec::Dynamic(d) => {
                let (p, f) = d.compile(inputs)?;
                (Work::Dynamic(Box::new(p)), f)
            }
            JobSpec::Calibrate(c) => {
                let (p, f) = c.compile(inputs)?;
                (Work::Calibrate(Box::new(p)), f)
            }
            JobSpec::BraFit(b) => {
                let (p, f) = b.compile(inputs)?;
                (Work::BraFit(Box::new(p)), f)
            }
            JobSpec::Implant(i) => {
                let (p, f) = i.compile(inputs)?;
                (Work::Implant(Box::new(p)), f)
            }
        };
        Ok(Plan { facts, work })
    }

    /// Every mesh the job names, with its pointer.
    pub fn meshes(&self) -> Vec<(&MeshSource, &'static str)> {
        match self {
            JobSpec::Static(s) => vec![(&s.mesh, "/mesh")],
            JobSpec::Dynamic(d) => vec![(&d.subject.mesh, "/subject/mesh")],
            JobSpec::Calibrate(c) => vec![(&c.subject.mesh, "/subject/mesh")],
            JobSpec::BraFit(b) => vec![(&b.subject.mesh, "/subject/mesh")],
            JobSpec::Implant(i) => vec![(&i.subject.mesh, "/subject/mesh")],
            JobSpec::Compression(c) => {
                let mut v = vec![(&c.breast.mesh, "/breast/mesh")];
                if let LesionSpec::Embedded { mesh, .. } = &c.lesion {
                    v.push((mesh, "/lesion/mesh"));
                }
                if let Some(m) = c.observed.as_ref().and_then(|o| o.mesh.as_ref()) {
                    v.push((m, "/observed/mesh"));
                }
                if let Some(r) = &c.reference {
                    v.push((&r.mesh, "/reference/mesh"));
                }
                v
            }
        }
    }

    /// Every trace the job reads, with its pointer.
    pub fn traces(&self) -> Vec<(&TraceSource, &'static str)> {
        match self {
            JobSpec::Static(_)
            | JobSpec::Compression(_)
            | JobSpec::BraFit(_)
            | JobSpec::Implant(_) => Vec::new(),
            JobSpec::Dynamic(d) => d
                .motion
                .trace()
                .map(|(t, _, at, _)| vec![(t, at)])
                .unwrap_or_default(),
            JobSpec::Calibrate(c) => {
                let mut v = vec![(&c.trace, "/trace")];
                if let Some(w) = &c.walking {
                    v.push((&w.trace, "/walking/trace"));
                }
                v
            }
        }
    }

    /// The uploads the job refers to, for the service to fetch before compiling.
    pub fn uploads(&self) -> Vec<Upload> {
        let meshes = self.meshes().into_iter().filter_map(|(m, at)| match m {
            MeshSource::Uploaded { id } => Some(Upload::Mesh {
                id: id.clone(),
                pointer: format!("{at}/id"),
            }),
            _ => None,
        });
        let traces = self.traces().into_iter().filter_map(|(t, at)| match t {
            TraceSource::Uploaded { id } => Some(Upload::Trace {
                id: id.clone(),
                pointer: format!("{at}/id"),
            }),
            _ => None,
        });
        meshes.chain(traces).collect()
    }
}

#[cfg(test)]
mod parse_tests {
    use super::*;

    fn pointer(text: &str) -> String {
        JobSpec::from_json(text.as_bytes()).unwrap_err().pointer
    }

    #[test]
    fn a_parse_error_names_its_field() {
        let good = r#"{"kind": "static", "mesh": "breast_on_slab", "steps": 2,
            "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.5, "nu": 0.49}}}"#;
        assert!(matches!(
            JobSpec::from_json(good.as_bytes()),
            Ok(JobSpec::Static(_))
        ));
        assert_eq!(
            pointer(&good.replace("\"steps\": 2", "\"steps\": \"two\"")),
            "/steps"
        );
        assert_eq!(
            pointer(&good.replace("\"mesh\": \"breast_on_slab\",", "")),
            "/mesh"
        );
        // inside a material (tagged by its `model`) serde reaches the material, not the field
        assert_eq!(
            pointer(&good.replace("\"nu\": 0.49", "\"nu\": \"x\"")),
            "/materials/breast"
        );
        assert_eq!(
            pointer(&good.replace("\"steps\": 2", "\"solver\": {\"tolerance\": 1}")),
            "/solver"
        );
        assert_eq!(pointer(&good.replace("static", "statik")), "/kind");
        assert_eq!(pointer(r#"{"mesh": "x"}"#), "/kind");
        assert_eq!(pointer("[1, 2]"), "");
        let e = JobSpec::from_json(b"{\"kind\": \"static\",").unwrap_err();
        assert!(e.message.contains("line 1"), "{e}");
    }

    #[test]
    fn a_huge_unknown_key_is_not_echoed_whole() {
        let key = "k".repeat(1_000_000);
        let text = format!(r#"{{"kind": "static", "{key}": 1}}"#);
        let e = JobSpec::from_json(text.as_bytes()).unwrap_err();
        assert!(e.message.len() < 1000, "{} bytes", e.message.len());
        assert_eq!(e.pointer, "");
        assert!(
            e.message.starts_with("unknown field `kkk"),
            "{}",
            &e.message[..50]
        );
    }
}
