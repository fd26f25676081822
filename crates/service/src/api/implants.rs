//! `/v1/implants`: the built-in implant catalogue (generic round implants, not a
//! manufacturer's; `mammasim_jobs::implant_catalogue`), for a form's choice or a script's
//! size sweep. An implant job names an entry by its id.

use axum::Json;

/// Every catalogue entry: id, profile, volume, width, projection.
pub async fn list() -> Json<serde_json::Value> {
    Json(serde_json::json!({ "implants": mammasim_jobs::implant_catalogue::catalogue() }))
}
