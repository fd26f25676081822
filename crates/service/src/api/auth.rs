//! API keys: with keys configured every `/v1` request needs `Authorization: Bearer <key>`;
//! the key's tenant is attached to the request and every query is scoped to it, so another
//! tenant's ids answer 404. Without keys all requests share the anonymous tenant "".

use super::problem::Problem;
use super::AppState;
use axum::extract::{Request, State};
use axum::http::{header, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

/// The tenant of a request.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Tenant(pub String);

pub async fn authenticate(State(state): State<AppState>, mut req: Request, next: Next) -> Response {
    let needs_key = req.uri().path().starts_with("/v1/") || req.uri().path() == "/v1";
    let tenant = if state.keys.is_empty() || !needs_key {
        String::new()
    } else {
        let given = req
            .headers()
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "))
            .map(str::trim);
        match given.and_then(|k| state.keys.iter().find(|a| constant_time_eq(&a.key, k))) {
            Some(k) => k.tenant.clone(),
            None => {
                return Problem::new(
                    StatusCode::UNAUTHORIZED,
                    "unauthorized",
                    "an API key is required: Authorization: Bearer <key>",
                )
                .at("/headers/authorization")
                .into_response()
            }
        }
    };
    req.extensions_mut().insert(Tenant(tenant));
    next.run(req).await
}

fn constant_time_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}
