//! `/v1/traces`: upload motion capture (`.trc` or CSV), read its summary (markers, rate,
//! frames, duration, gaps).

use super::auth::Tenant;
use super::jobs::tenant;
use super::problem::Problem;
use super::AppState;
use axum::body::Bytes;
use axum::extract::{Path, Query, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::{Extension, Json};
use mammasim_io::trace::{read_trace_csv, read_trc, write_trace_csv, Trace};
use serde::Deserialize;

#[derive(Deserialize)]
pub struct UploadQuery {
    /// trc | csv (default trc)
    format: Option<String>,
    name: Option<String>,
}

fn summary(t: &Trace) -> serde_json::Value {
    let frames = t.time_s.len();
    serde_json::json!({
        "markers": t.markers,
        "rate_hz": t.rate_hz,
        "frames": frames,
        "duration_s": if frames > 1 { t.time_s[frames - 1] - t.time_s[0] } else { 0.0 },
        "gaps": t.gaps.iter().map(|g| serde_json::json!({
            "marker": t.markers.get(g.marker),
            "first_frame": g.first_frame,
            "last_frame": g.last_frame,
        })).collect::<Vec<_>>(),
    })
}

pub async fn upload(
    State(state): State<AppState>,
    who: Extension<Tenant>,
    Query(q): Query<UploadQuery>,
    body: Bytes,
) -> Result<Response, Problem> {
    let format = q.format.unwrap_or_else(|| "trc".into());
    if !["trc", "csv"].contains(&format.as_str()) {
        return Err(Problem::unprocessable(
            "/query/format",
            format!("unknown trace format '{format}' (trc, csv)"),
        ));
    }
    // parsing and compression are CPU work: off the runtime threads
    let f = format.clone();
    let (mut info, data) = tokio::task::spawn_blocking(move || {
        let trace = if f == "csv" {
            read_trace_csv(&body)
        } else {
            read_trc(&body)
        }
        .map_err(|e| Problem::unprocessable("/body", e.to_string()))?;
        let data = crate::store::deflate(write_trace_csv(&trace).as_bytes())
            .map_err(|e| Problem::internal(e.to_string()))?;
        Ok::<_, Problem>((summary(&trace), data))
    })
    .await
    .map_err(|e| Problem::internal(e.to_string()))??;
    let id = uuid::Uuid::new_v4().to_string();
    info["id"] = serde_json::json!(id);
    info["name"] = serde_json::json!(q.name);
    info["source_format"] = serde_json::json!(format);
    state
        .store
        .insert_trace(&tenant(&who), &id, &info, &data)
        .await?;
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, format!("/v1/traces/{id}"))],
        Json(info),
    )
        .into_response())
}

pub async fn get(
    State(state): State<AppState>,
    who: Extension<Tenant>,
    Path(id): Path<String>,
) -> Result<Json<serde_json::Value>, Problem> {
    state
        .store
        .trace_infos(&tenant(&who), Some(&id))
        .await?
        .into_iter()
        .next()
        .map(Json)
        .ok_or_else(|| Problem::not_found("trace"))
}

pub async fn list(
    State(state): State<AppState>,
    who: Extension<Tenant>,
) -> Result<Json<serde_json::Value>, Problem> {
    let traces = state.store.trace_infos(&tenant(&who), None).await?;
    Ok(Json(serde_json::json!({ "traces": traces })))
}
