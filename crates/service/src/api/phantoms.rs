//! `/v1/phantoms`: the torso phantom generated to a subject's measurements (band, cup,
//! ptosis, element size) and stored as a mesh, exactly as if it had been uploaded: the answer
//! is the mesh's summary, and jobs name it by its id.

use super::auth::Tenant;
use super::jobs::tenant;
use super::problem::Problem;
use super::AppState;
use axum::body::Bytes;
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::Response;
use axum::Extension;
use mammasim_jobs::source::PhantomSpec;

/// The request: the phantom's measurements (each defaults to the built-in `phantom`'s, as
/// `PhantomSpec` reads them, unknown fields refused) and an optional `name`.
fn parse(body: &[u8]) -> Result<(PhantomSpec, Option<String>), Problem> {
    let mut value: serde_json::Value = serde_json::from_slice(body)
        .map_err(|e| Problem::unprocessable("/body", format!("not JSON: {e}")))?;
    let Some(object) = value.as_object_mut() else {
        return Err(Problem::unprocessable(
            "",
            "a phantom request is a JSON object: {\"band_cm\": 75, \"cup\": \"C\", \"ptosis\": 0.2, \"edge_mm\": 20}",
        ));
    };
    let name = match object.remove("name") {
        None | Some(serde_json::Value::Null) => None,
        Some(serde_json::Value::String(s)) if s.len() <= 200 => Some(s),
        Some(_) => {
            return Err(Problem::unprocessable(
                "/name",
                "a name is a string of at most 200 characters",
            ))
        }
    };
    let spec: PhantomSpec = mammasim_jobs::spec::variant(value).map_err(Problem::from)?;
    Ok((spec, name))
}

pub async fn create(
    State(state): State<AppState>,
    who: Extension<Tenant>,
    headers: HeaderMap,
    body: Bytes,
) -> Result<Response, Problem> {
    super::jobs::require_json(&headers)?;
    let (spec, name) = parse(&body)?;
    let name = name.unwrap_or_else(|| {
        format!(
            "phantom {}{} ptosis {} at {} mm",
            spec.band_cm, spec.cup, spec.ptosis, spec.edge_mm
        )
    });
    let mut extra = serde_json::Map::new();
    extra.insert(
        "phantom".into(),
        serde_json::to_value(spec).map_err(|e| Problem::internal(e.to_string()))?,
    );
    // the spec's pointers are a job's (`.../phantom/band_cm`); here the body is the phantom
    let make = move || {
        spec.mesh("").map_err(|e| {
            let pointer = e.pointer.strip_prefix("/phantom").unwrap_or(&e.pointer);
            Problem::unprocessable(pointer, e.message.clone())
        })
    };
    super::meshes::store(&state, &tenant(&who), Some(&name), "phantom", make, extra).await
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_names_its_bad_field() {
        let e = parse(br#"{"band_cm": "wide"}"#).unwrap_err();
        assert_eq!(e.pointer.as_deref(), Some("/band_cm"));
        let e = parse(br#"{"colour": 1}"#).unwrap_err();
        assert_eq!(e.status, 422);
        let e = parse(br#"{"name": 3}"#).unwrap_err();
        assert_eq!(e.pointer.as_deref(), Some("/name"));
        let (spec, name) = parse(br#"{"cup": "D", "name": "s7"}"#).unwrap();
        assert_eq!((spec.cup, name.as_deref()), ('D', Some("s7")));
        assert_eq!(spec.band_cm, PhantomSpec::default().band_cm);
    }
}
