//! The JSON Schemas (2020-12, as OpenAPI 3.1 has it) of what the service reads and writes,
//! generated from the Rust types (their doc comments are the descriptions): the job
//! specification and the native JSON mesh as serde reads them, and the result document of
//! each kind as serde writes it.
//! `openapi.yaml` holds them under `components/schemas` (tests/docs.rs keeps it so).

use crate::lean_report::{CalibrateReport, DynamicReport};
use crate::spec::JobSpec;
use mammasim_study::bra_fit::BraFitReport;
use mammasim_study::implant::ImplantReport;
use mammasim_study::lesion_compression::CompressionReport;
use mammasim_study::StaticReport;
use schemars::generate::SchemaSettings;
use schemars::JsonSchema;
use serde_json::{Map, Value};

/// Where the definitions go: beside the other schemas of `openapi.yaml`.
pub const SCHEMA_DEFINITIONS: &str = "/components/schemas";

/// The result document of a succeeded job (`GET /v1/jobs/{id}/result`, and `result.json` of
/// `mammasim run`): the report of the job's kind, with the names of its curves and files.
// Only a description: `JobOutput::result_json` writes the document.
#[derive(JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[allow(dead_code, clippy::large_enum_variant)] // never built: its variants' sizes do not matter
enum JobResult {
    Static(StaticResult),
    Compression(CompressionResult),
    Dynamic(DynamicResult),
    Calibrate(CalibrateResult),
    BraFit(BraFitResult),
    Implant(ImplantResult),
}

macro_rules! result_of {
    ($name:ident, $report:ty, $doc:literal) => {
        #[doc = $doc]
        #[derive(JsonSchema)]
        #[schemars(deny_unknown_fields)]
        #[allow(dead_code)]
        struct $name {
            #[serde(flatten)]
            report: $report,
            /// The result's curves by name (`GET /v1/jobs/{id}/curves/{name}`).
            curves: Vec<String>,
            /// The files of the result (`mammasim run` writes them to its output folder).
            artifacts: Vec<String>,
        }
    };
}
result_of!(StaticResult, StaticReport, "The result of a `static` job.");
result_of!(
    CompressionResult,
    CompressionReport,
    "The result of a `compression` job."
);
result_of!(
    DynamicResult,
    DynamicReport,
    "The result of a `dynamic` job."
);
result_of!(
    CalibrateResult,
    CalibrateReport,
    "The result of a `calibrate` job."
);
result_of!(BraFitResult, BraFitReport, "The result of a `bra_fit` job.");
result_of!(
    ImplantResult,
    ImplantReport,
    "The result of an `implant` job."
);

/// `JobSpec`, `NativeMesh` and `JobResult` with every type they refer to by `#/components/schemas/<Type>`.
/// A type that both reads and writes and whose two schemas differ is an error.
pub fn openapi_schemas() -> Result<Map<String, Value>, String> {
    let settings = SchemaSettings::draft2020_12().with(|s| {
        s.definitions_path = SCHEMA_DEFINITIONS.into();
    });
    let mut read = settings.clone().for_deserialize().into_generator();
    let _ = read.subschema_for::<JobSpec>();
    let _ = read.subschema_for::<mammasim_io::json_mesh::NativeMesh>();
    let mut schemas = read.take_definitions(true);
    let mut write = settings.for_serialize().into_generator();
    let _ = write.subschema_for::<JobResult>();
    for (name, schema) in write.take_definitions(true) {
        match schemas.get(&name) {
            Some(s) if *s != schema => {
                return Err(format!("{name} is read and written with different schemas"))
            }
            _ => {
                schemas.insert(name, schema);
            }
        }
    }
    Ok(schemas)
}
