//! A job's spec compiled for the service: the uploads it names fetched from the store, then
//! [`JobSpec::compile`] with the one resolver. Submission and the worker both come here, once
//! each per job (counted in `/metrics`).

use crate::store::{decode_mesh, decode_trace, Store, StoreError};
use mammasim_jobs::builtin::Builtins;
use mammasim_jobs::{JobSpec, Plan, Resolver, SpecError, Upload};
use std::sync::atomic::{AtomicU64, Ordering};

/// Compilations at submission and at run, since start.
pub static COMPILED_AT_SUBMIT: AtomicU64 = AtomicU64::new(0);
pub static COMPILED_AT_RUN: AtomicU64 = AtomicU64::new(0);

/// Where a compile is made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    Submit,
    Run,
}

/// The stored bytes of each upload a job names (`None`: not found for this tenant).
pub struct Fetched {
    uploads: Vec<(Upload, Option<Vec<u8>>)>,
}

/// Fetches the uploads `job` refers to (async; decoding is left to [`compile`]).
pub async fn fetch_uploads(
    store: &Store,
    tenant: &str,
    job: &JobSpec,
) -> Result<Fetched, StoreError> {
    let mut uploads = Vec::new();
    for u in job.uploads() {
        let data = match &u {
            Upload::Mesh { id, .. } => store.load_mesh_data(tenant, id).await?,
            Upload::Trace { id, .. } => store.load_trace_data(tenant, id).await?,
        };
        uploads.push((u, data));
    }
    Ok(Fetched { uploads })
}

/// Decodes the fetched uploads and compiles `job` (CPU work: call it off the async runtime).
pub fn compile(
    job: &JobSpec,
    builtins: &Builtins,
    fetched: Fetched,
    stage: Stage,
) -> Result<Plan, SpecError> {
    let mut resolver = Resolver::uploads(builtins);
    for (upload, data) in fetched.uploads {
        let Some(data) = data else { continue };
        match upload {
            Upload::Mesh { id, pointer } => {
                let mesh = decode_mesh(&data).map_err(|e| {
                    SpecError::new(
                        pointer,
                        format!("the stored mesh '{id}' cannot be read: {e}"),
                    )
                })?;
                resolver.with_mesh(&id, mesh);
            }
            Upload::Trace { id, pointer } => {
                let trace = decode_trace(&data).map_err(|e| {
                    SpecError::new(
                        pointer,
                        format!("the stored trace '{id}' cannot be read: {e}"),
                    )
                })?;
                resolver.with_trace(&id, trace);
            }
        }
    }
    match stage {
        Stage::Submit => &COMPILED_AT_SUBMIT,
        Stage::Run => &COMPILED_AT_RUN,
    }
    .fetch_add(1, Ordering::Relaxed);
    job.compile(&resolver)
}
