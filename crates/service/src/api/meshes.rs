//! `/v1/meshes`: upload a volume mesh (native JSON, Gmsh .msh, VTK .vtu/.vtk, Abaqus .inp),
//! read its summary (counts, regions, sets, quality), list them.

use super::auth::Tenant;
use super::jobs::tenant;
use super::problem::Problem;
use super::AppState;
use axum::body::Bytes;
use axum::extract::{Path, Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Extension;
use axum::Json;
use mammasim_fe::mesh::{Mesh, MeshSummary};
use serde::Deserialize;

#[derive(Deserialize)]
pub struct UploadQuery {
    /// json | msh | vtu | vtk | inp (default: from Content-Type, else json)
    format: Option<String>,
    name: Option<String>,
}

fn parse(format: &str, body: &[u8]) -> Result<Mesh, Problem> {
    let bad = |e: String| Problem::unprocessable("/body", e);
    match format {
        "json" => {
            let text = std::str::from_utf8(body).map_err(|e| bad(format!("not UTF-8: {e}")))?;
            mammasim_io::json_mesh::read_json_mesh(text).map_err(|e| bad(e.to_string()))
        }
        "msh" => mammasim_io::gmsh::read_msh(body).map_err(|e| bad(e.to_string())),
        "vtu" => mammasim_io::vtk::read_vtu(body)
            .map(|m| m.mesh)
            .map_err(|e| bad(e.to_string())),
        "vtk" => mammasim_io::vtk::read_legacy_vtk(body)
            .map(|m| m.mesh)
            .map_err(|e| bad(e.to_string())),
        "inp" => {
            let text = std::str::from_utf8(body).map_err(|e| bad(format!("not UTF-8: {e}")))?;
            mammasim_io::abaqus::read_inp(text).map_err(|e| bad(e.to_string()))
        }
        other => Err(Problem::unprocessable(
            "/query/format",
            format!("unknown mesh format '{other}' (json, msh, vtu, vtk, inp)"),
        )),
    }
}

pub async fn upload(
    State(state): State<AppState>,
    who: Extension<Tenant>,
    headers: HeaderMap,
    Query(q): Query<UploadQuery>,
    body: Bytes,
) -> Result<Response, Problem> {
    let format = q.format.clone().unwrap_or_else(|| {
        match headers
            .get(header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
        {
            Some(t) if t.contains("gmsh") => "msh".into(),
            Some(t) if t.contains("vtu") => "vtu".into(),
            _ => "json".into(),
        }
    });
    let f = format.clone();
    let tenant = tenant(&who);
    store(
        &state,
        &tenant,
        q.name.as_deref(),
        &format,
        move || parse(&f, &body),
        serde_json::Map::new(),
    )
    .await
}

/// Makes a mesh off the runtime threads (`make`: parsing or generating, then the quality
/// statistics and compression are CPU work), stores it with its summary, `name`,
/// `source_format` and the `extra` fields, and answers 201 with the summary and its Location.
pub(crate) async fn store(
    state: &AppState,
    tenant: &str,
    name: Option<&str>,
    source_format: &str,
    make: impl FnOnce() -> Result<Mesh, Problem> + Send + 'static,
    extra: serde_json::Map<String, serde_json::Value>,
) -> Result<Response, Problem> {
    let (counts, summary, data) = tokio::task::spawn_blocking(move || {
        let mesh = make()?;
        let summary = MeshSummary::of(&mesh);
        let data =
            crate::store::encode_mesh(&mesh).map_err(|e| Problem::internal(e.to_string()))?;
        Ok::<_, Problem>(((mesh.n_nodes(), mesh.n_tets()), summary, data))
    })
    .await
    .map_err(|e| Problem::internal(e.to_string()))??;
    let mut info = serde_json::to_value(&summary).map_err(|e| Problem::internal(e.to_string()))?;
    info["name"] = serde_json::json!(name);
    info["source_format"] = serde_json::json!(source_format);
    for (k, v) in extra {
        info[k] = v;
    }
    let stored = state
        .store
        .insert_mesh(tenant, name, source_format, counts, &info, &data)
        .await?;
    // the id goes into the stored info so that GET returns it
    info["id"] = serde_json::json!(stored);
    state.store.set_mesh_info(tenant, &stored, &info).await?;
    let location = format!("/v1/meshes/{stored}");
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, location)],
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
        .mesh_info(&tenant(&who), &id)
        .await?
        .map(Json)
        .ok_or_else(|| Problem::not_found("mesh"))
}

pub async fn list(
    State(state): State<AppState>,
    who: Extension<Tenant>,
) -> Result<Json<serde_json::Value>, Problem> {
    let meshes = state.store.list_meshes(&tenant(&who), 500).await?;
    Ok(Json(serde_json::json!({ "meshes": meshes })))
}
