//! `/v1/jobs`: submit (with `Idempotency-Key`), read, list with pagination, cancel, result and
//! progress as server-sent events.

use super::auth::Tenant;
use super::problem::Problem;
use super::AppState;
use crate::compile::{compile, fetch_uploads, Stage};
use crate::events::{stored_events, JobEvent, TERMINAL};
use crate::store::{JobRow, NewJob};
use axum::body::Bytes;
use axum::extract::{Path, Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::Extension;
use axum::Json;
use mammasim_jobs::{JobSpec, SpecError};
use serde::Deserialize;
use std::collections::hash_map::DefaultHasher;
use std::convert::Infallible;
use std::hash::{Hash, Hasher};
use tokio_stream::wrappers::BroadcastStream;
use tokio_stream::{Stream, StreamExt};

/// The tenant the authentication layer attached to the request.
pub(crate) fn tenant(headers: &Extension<Tenant>) -> String {
    headers.0 .0.clone()
}

fn body_hash(body: &[u8]) -> String {
    let mut h = DefaultHasher::new();
    body.hash(&mut h);
    format!("{:016x}-{}", h.finish(), body.len())
}

fn parse(body: &[u8]) -> Result<JobSpec, Problem> {
    JobSpec::from_json(body).map_err(|e| {
        Problem::unprocessable(
            &e.pointer,
            format!("not a valid experiment definition: {}", e.message),
        )
    })
}

/// A job body is JSON: a `Content-Type` other than `application/json` (or a `+json` type)
/// is refused with 415; a body without one is read as JSON.
pub(crate) fn require_json(headers: &HeaderMap) -> Result<(), Problem> {
    let Some(value) = headers.get(header::CONTENT_TYPE) else {
        return Ok(());
    };
    let media = value
        .to_str()
        .unwrap_or("")
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    if media == "application/json"
        || (media.starts_with("application/") && media.ends_with("+json"))
    {
        return Ok(());
    }
    Err(Problem::new(
        StatusCode::UNSUPPORTED_MEDIA_TYPE,
        "unsupported media type",
        format!(
            "a job is a JSON document: send Content-Type: application/json, not '{}' (curl: -H 'Content-Type: application/json')",
            mammasim_jobs::shorten(&media, 100)
        ),
    )
    .at("/headers/content-type"))
}

pub async fn submit(
    State(state): State<AppState>,
    who: Extension<Tenant>,
    headers: HeaderMap,
    body: Bytes,
) -> Result<Response, Problem> {
    require_json(&headers)?;
    let tenant = tenant(&who);
    // a spec may carry a mesh inline (tens of MB): parsed off the runtime threads
    let job = {
        let body = body.clone();
        tokio::task::spawn_blocking(move || parse(&body))
            .await
            .map_err(|e| Problem::internal(e.to_string()))??
    };
    let fetched = fetch_uploads(&state.store, &tenant, &job).await?;
    let (job, facts) = {
        let builtins = state.builtins.clone();
        // compiling builds the model (and a lesion's host index, a target's closest points):
        // off the runtime threads
        tokio::task::spawn_blocking(move || {
            let plan = compile(&job, &builtins, fetched, Stage::Submit)?;
            Ok::<_, SpecError>((job, plan.facts().clone()))
        })
        .await
        .map_err(|e| Problem::internal(e.to_string()))??
    };
    let plan = serde_json::to_string(&facts).map_err(|e| Problem::internal(e.to_string()))?;
    let key = headers
        .get("idempotency-key")
        .and_then(|v| v.to_str().ok())
        .map(str::to_string);
    let spec = serde_json::to_string(&job).map_err(|e| Problem::internal(e.to_string()))?;
    let kind = job.kind();
    let (row, created) = state
        .store
        .insert_job(NewJob {
            tenant: &tenant,
            kind,
            spec: &spec,
            plan: Some(&plan),
            priority: 0,
            idempotency_key: key.as_deref(),
            request_hash: &body_hash(&body),
        })
        .await?;
    let location = format!("/v1/jobs/{}", row.id);
    let status = if created {
        StatusCode::ACCEPTED
    } else {
        StatusCode::OK
    };
    Ok((status, [(header::LOCATION, location)], Json(row)).into_response())
}

async fn find(state: &AppState, who: &Extension<Tenant>, id: &str) -> Result<JobRow, Problem> {
    state
        .store
        .get_job(&tenant(who), id)
        .await?
        .ok_or_else(|| Problem::not_found("job"))
}

pub async fn get(
    State(state): State<AppState>,
    who: Extension<Tenant>,
    Path(id): Path<String>,
) -> Result<Json<JobRow>, Problem> {
    Ok(Json(find(&state, &who, &id).await?))
}

#[derive(Deserialize)]
pub struct ListQuery {
    status: Option<String>,
    page_size: Option<i64>,
    page_token: Option<String>,
}

pub async fn list(
    State(state): State<AppState>,
    who: Extension<Tenant>,
    Query(q): Query<ListQuery>,
) -> Result<Json<serde_json::Value>, Problem> {
    if let Some(s) = &q.status {
        if !["queued", "running", "succeeded", "failed", "cancelled"].contains(&s.as_str()) {
            return Err(Problem::unprocessable(
                "/query/status",
                format!("unknown status '{s}'"),
            ));
        }
    }
    let size = q.page_size.unwrap_or(50);
    if !(1..=500).contains(&size) {
        return Err(Problem::unprocessable(
            "/query/page_size",
            "page_size must be in 1..=500",
        ));
    }
    let after = match &q.page_token {
        None => None,
        Some(t) => Some(
            t.parse::<i64>()
                .map_err(|_| Problem::unprocessable("/query/page_token", "malformed page_token"))?,
        ),
    };
    let rows = state
        .store
        .list_jobs(&tenant(&who), q.status.as_deref(), size + 1, after)
        .await?;
    let more = rows.len() as i64 > size;
    let page: Vec<&JobRow> = rows.iter().take(size as usize).collect();
    let next = if more {
        page.last().map(|r| r.rowid.to_string())
    } else {
        None
    };
    Ok(Json(
        serde_json::json!({"jobs": page, "next_page_token": next}),
    ))
}

pub async fn cancel(
    State(state): State<AppState>,
    who: Extension<Tenant>,
    Path(id): Path<String>,
) -> Result<Response, Problem> {
    let row = state
        .store
        .request_cancel(&tenant(&who), &id)
        .await?
        .ok_or_else(|| Problem::not_found("job"))?;
    if row.status == "cancelled" {
        state.events.publish(
            &row.id,
            JobEvent::Finished {
                status: "cancelled".into(),
            },
        );
    }
    Ok((StatusCode::ACCEPTED, Json(row)).into_response())
}

pub async fn result(
    State(state): State<AppState>,
    who: Extension<Tenant>,
    Path(id): Path<String>,
) -> Result<Response, Problem> {
    let row = find(&state, &who, &id).await?;
    match (row.status.as_str(), row.result) {
        ("succeeded", Some(r)) => {
            Ok(([(header::CONTENT_TYPE, "application/json")], r).into_response())
        }
        (status, _) => Err(Problem::new(
            StatusCode::CONFLICT,
            "no result",
            format!("the job is {status}; a result exists once it has succeeded"),
        )),
    }
}

/// Progress events, then one `finished` event; a finished job sends only the latter. The
/// events come from this process's workers and, for a job another process runs, from its row
/// in the store (read every second).
pub async fn events(
    State(state): State<AppState>,
    who: Extension<Tenant>,
    Path(id): Path<String>,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, Problem> {
    // subscribe before reading the status so that no final event is missed
    let rx = state.events.subscribe(&id);
    let row = find(&state, &who, &id).await?;
    let first = TERMINAL
        .contains(&row.status.as_str())
        .then(|| JobEvent::Finished {
            status: row.status.clone(),
        });
    let done = first.is_some();
    if done {
        // nothing more will be published: do not keep a channel for this late subscriber
        state.events.forget(&id);
    }
    let head = tokio_stream::iter(first.map(Ok::<_, Infallible>));
    let heard = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let polled = if done {
        // a stream that has already ended
        tokio_stream::wrappers::ReceiverStream::new(tokio::sync::mpsc::channel(1).1)
    } else {
        stored_events(
            state.store.clone(),
            row.tenant.clone(),
            row.id.clone(),
            heard.clone(),
        )
    };
    let live = BroadcastStream::new(rx)
        .filter_map(|e| e.ok())
        .map(move |e| {
            heard.store(true, std::sync::atomic::Ordering::SeqCst);
            e
        })
        .merge(polled)
        .take_while(move |_| !done)
        .map(Ok::<_, Infallible>);
    // end the live stream after its finished event
    let mut ended = false;
    let (hub, job_id) = (state.events.clone(), id.clone());
    let stream = head.chain(live).take_while(move |e| {
        let keep = !ended;
        if let Ok(JobEvent::Finished { .. }) = e {
            ended = true;
            // a job another process finished leaves its channel here: drop it
            hub.forget(&job_id);
        }
        keep
    });
    let stream = stream.map(|e| {
        let e = e.unwrap_or(JobEvent::Finished {
            status: "unknown".into(),
        });
        let name = match &e {
            JobEvent::Progress { .. } => "progress",
            JobEvent::Finished { .. } => "finished",
        };
        Ok(Event::default()
            .event(name)
            .data(serde_json::to_string(&e).unwrap_or_default()))
    });
    Ok(Sse::new(stream).keep_alive(KeepAlive::default()))
}

#[derive(Deserialize)]
pub struct MeshQuery {
    format: Option<String>,
    frame: Option<usize>,
    /// `breast` (default), `lesion` (a compression job's lesion), `partial` (the state a job
    /// stopped by its budget reached), `bra`, `skin`, `wires` (a bra fit's) or `implant` (an
    /// implant job's solid implants).
    part: Option<String>,
}

/// The deformed mesh of a job as VTU (default, for ParaView), JSON, the deformed skin as
/// STL, or its boundary for the browser's 3D view (`view`, `mammasim_io::view_surface`); with `part=lesion` the lesion of a compression job (VTU, JSON surface, or STL), with
/// `part=partial` the state a budget stop reached (VTU, JSON), with `part=implant` an implant
/// job's solid implants (VTU, STL, view). The artifacts are the files
/// `mammasim run` writes.
pub async fn mesh(
    State(state): State<AppState>,
    who: Extension<Tenant>,
    Path(id): Path<String>,
    Query(q): Query<MeshQuery>,
) -> Result<Response, Problem> {
    if q.frame.is_some_and(|f| f != 0) {
        return Err(Problem::unprocessable(
            "/query/frame",
            "a static job has one frame (0)",
        ));
    }
    let part = q.part.as_deref().unwrap_or("breast");
    let format = q.format.as_deref().unwrap_or("vtu");
    let name = match (part, format) {
        ("breast", "vtu") => "deformed.vtu",
        ("breast", "json") => "deformed.json",
        ("breast", "stl") => "deformed_surface.stl",
        ("breast", "view") => "view.bin",
        ("lesion", "view") => "lesion_view.bin",
        ("bra", "view") => "bra_view.bin",
        ("implant", "view") => "implant_view.bin",
        ("implant", "vtu") => "implant.vtu",
        ("implant", "stl") => "implant.stl",
        ("lesion", "vtu") => "lesion.vtu",
        ("lesion", "json") => "lesion.json",
        ("lesion", "stl") => "lesion.stl",
        ("partial", "vtu") => "partial.vtu",
        ("partial", "json") => "partial.json",
        ("bra", "vtu") => "bra.vtu",
        ("bra", "stl") => "bra.stl",
        ("wires", "vtu") => "wires.vtu",
        ("skin", "vtu") => "skin.vtu",
        ("breast" | "lesion" | "partial" | "bra" | "skin" | "wires" | "implant", other) => {
            return Err(Problem::unprocessable(
                "/query/format",
                format!(
                    "unknown format '{other}' for part '{part}' ({})",
                    match part {
                        "partial" => "vtu, json",
                        "bra" | "implant" => "vtu, stl, view",
                        "skin" | "wires" => "vtu",
                        _ => "vtu, json, stl, view",
                    }
                ),
            ))
        }
        (other, _) => {
            return Err(Problem::unprocessable(
                "/query/part",
                format!(
                    "unknown part '{other}' (breast, lesion, partial, bra, skin, wires, implant)"
                ),
            ))
        }
    };
    let row = find(&state, &who, &id).await?;
    match state.store.job_blob(&tenant(&who), &id, name).await? {
        Some((content_type, bytes)) => {
            Ok(([(header::CONTENT_TYPE, content_type)], bytes).into_response())
        }
        None if TERMINAL.contains(&row.status.as_str()) => Err(Problem::new(
            StatusCode::NOT_FOUND,
            "not found",
            format!("this {} job ({}) has no {part} mesh", row.kind, row.status),
        )),
        None => Err(Problem::new(
            StatusCode::CONFLICT,
            "no mesh",
            format!(
                "the job is {}; its meshes exist once it has finished",
                row.status
            ),
        )),
    }
}

#[derive(Deserialize)]
pub struct CurveQuery {
    format: Option<String>,
}

/// A named curve of a job's result: the `.csv` artifacts the result document lists in
/// `curves` (static and compression jobs: `residual`, the Newton log: step, iteration, t,
/// residual, energy, seconds).
pub async fn curve(
    State(state): State<AppState>,
    who: Extension<Tenant>,
    Path((id, name)): Path<(String, String)>,
    Query(q): Query<CurveQuery>,
) -> Result<Response, Problem> {
    let row = find(&state, &who, &id).await?;
    let Some(result) = row.result.as_deref() else {
        return Err(Problem::new(
            StatusCode::CONFLICT,
            "no result",
            format!(
                "the job is {}; curves exist once it has succeeded",
                row.status
            ),
        ));
    };
    let doc: serde_json::Value =
        serde_json::from_str(result).map_err(|e| Problem::internal(e.to_string()))?;
    let known: Vec<String> = doc["curves"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    let blob = if known.contains(&name) {
        state
            .store
            .job_blob(&tenant(&who), &id, &format!("{name}.csv"))
            .await?
    } else {
        None
    };
    let Some((_, bytes)) = blob else {
        return Err(Problem::new(
            StatusCode::NOT_FOUND,
            "not found",
            format!("no curve '{name}' (this job has: {})", known.join(", ")),
        ));
    };
    match q.format.as_deref().unwrap_or("json") {
        "csv" => Ok(([(header::CONTENT_TYPE, "text/csv")], bytes).into_response()),
        "json" => Ok(Json(csv_columns(&String::from_utf8_lossy(&bytes))).into_response()),
        other => Err(Problem::unprocessable(
            "/query/format",
            format!("unknown format '{other}' (json, csv)"),
        )),
    }
}

/// A CSV of numeric columns as a JSON object of arrays.
fn csv_columns(text: &str) -> serde_json::Value {
    let mut lines = text.lines();
    let names: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let mut cols: Vec<Vec<serde_json::Value>> = vec![Vec::new(); names.len()];
    for line in lines {
        for (c, v) in cols.iter_mut().zip(line.split(',')) {
            c.push(
                v.trim()
                    .parse::<f64>()
                    .map_or(serde_json::Value::Null, |x| serde_json::json!(x)),
            );
        }
    }
    serde_json::Value::Object(
        names
            .iter()
            .zip(cols)
            .map(|(n, c)| (n.to_string(), serde_json::Value::Array(c)))
            .collect(),
    )
}
