//! RFC 9457 problem details (`application/problem+json`), naming the offending field by its
//! JSON pointer where there is one.

use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

#[derive(Debug, Clone, Serialize)]
pub struct Problem {
    #[serde(rename = "type")]
    pub kind: String,
    pub title: String,
    pub status: u16,
    pub detail: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pointer: Option<String>,
    /// Seconds after which the request may succeed (`Retry-After`), for 503 and 507.
    #[serde(skip)]
    pub retry_after_s: Option<u32>,
}

/// `Retry-After` of a store that failed or ran out of space, seconds.
pub const STORE_RETRY_AFTER_S: u32 = 30;

impl Problem {
    pub fn new(status: StatusCode, title: &str, detail: impl Into<String>) -> Self {
        Self {
            kind: "about:blank".into(),
            title: title.into(),
            status: status.as_u16(),
            detail: detail.into(),
            pointer: None,
            retry_after_s: None,
        }
    }

    pub fn at(mut self, pointer: impl Into<String>) -> Self {
        self.pointer = Some(pointer.into());
        self
    }

    pub fn not_found(what: &str) -> Self {
        Self::new(
            StatusCode::NOT_FOUND,
            "not found",
            format!("no {what} with this id"),
        )
    }

    pub fn unprocessable(pointer: &str, detail: impl Into<String>) -> Self {
        Self::new(StatusCode::UNPROCESSABLE_ENTITY, "invalid request", detail).at(pointer)
    }

    pub fn internal(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::INTERNAL_SERVER_ERROR, "internal error", detail)
    }
}

impl IntoResponse for Problem {
    fn into_response(self) -> Response {
        let status = StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let body = serde_json::to_string(&self).unwrap_or_else(|_| "{}".into());
        let mut resp = (
            status,
            [(header::CONTENT_TYPE, "application/problem+json")],
            body,
        )
            .into_response();
        if let Some(s) = self.retry_after_s {
            resp.headers_mut()
                .insert(header::RETRY_AFTER, header::HeaderValue::from(s));
        }
        resp
    }
}

impl From<crate::store::StoreError> for Problem {
    fn from(e: crate::store::StoreError) -> Self {
        match e {
            crate::store::StoreError::IdempotencyConflict => Problem::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "idempotency key reused",
                "this Idempotency-Key was used with a different request body",
            )
            .at("/headers/idempotency-key"),
            other if other.is_no_space() => {
                tracing::error!(error = %other, "the store is out of space");
                let detail = match other {
                    crate::store::StoreError::NoSpace { available, reserve } => format!(
                        "{available} bytes are free on the store's disk, below the {reserve} \
                         kept for the results of running jobs; nothing was stored"
                    ),
                    _ => "the store's disk is full; nothing was stored".to_string(),
                };
                Problem {
                    retry_after_s: Some(STORE_RETRY_AFTER_S),
                    ..Problem::new(
                        StatusCode::INSUFFICIENT_STORAGE,
                        "insufficient storage",
                        detail,
                    )
                }
            }
            other => {
                tracing::error!(error = %other, "store error");

                Problem {
                    retry_after_s: Some(STORE_RETRY_AFTER_S),
                    ..Problem::new(
                        StatusCode::SERVICE_UNAVAILABLE,
                        "store unavailable",
                        "the service's store could not be read or written; nothing was stored",
                    )
                }
            }
        }
    }
}

impl From<mammasim_jobs::SpecError> for Problem {
    fn from(e: mammasim_jobs::SpecError) -> Self {
        Problem::unprocessable(&e.pointer, e.message)
    }
}

/// Longest framework message kept in a problem's `detail`, characters.
const MAX_FRAMEWORK_DETAIL: usize = 300;

/// Turns the framework's own rejections (a query string that does not parse, a body over
/// the limit, a method the route does not have: `text/plain` or empty bodies) into problem
/// documents like every other error, with a pointer where the message names the field.
/// Responses that already are problems, and successes, pass through untouched.
pub async fn framework_rejections(
    req: axum::extract::Request,
    next: axum::middleware::Next,
) -> Response {
    let resp = next.run(req).await;
    let status = resp.status();
    let is_problem = resp
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(b"application/problem+json"));
    if status.as_u16() < 400 || is_problem {
        return resp;
    }
    let allow = resp.headers().get(header::ALLOW).cloned();
    let body = axum::body::to_bytes(resp.into_body(), 64 << 10)
        .await
        .unwrap_or_default();
    let text = String::from_utf8_lossy(&body);
    let mut problem = rejection_problem(status, text.trim(), allow.as_ref());
    problem.detail = mammasim_jobs::shorten(&problem.detail, MAX_FRAMEWORK_DETAIL);
    let mut out = problem.into_response();
    if let Some(allow) = allow {
        out.headers_mut().insert(header::ALLOW, allow);
    }
    out
}

/// The problem for a framework rejection of `status` with message `text`.
fn rejection_problem(
    status: StatusCode,
    text: &str,
    allow: Option<&header::HeaderValue>,
) -> Problem {
    let title = status.canonical_reason().unwrap_or("error");
    match status {
        StatusCode::PAYLOAD_TOO_LARGE => Problem::new(
            status,
            title,
            "the request body is larger than this route accepts (see job_body_limit_mib and \
             upload_body_limit_mib)",
        )
        .at("/body"),
        StatusCode::METHOD_NOT_ALLOWED => {
            let allowed = allow.and_then(|v| v.to_str().ok()).unwrap_or("");
            Problem::new(
                status,
                title,
                format!("this route does not take that method; it takes: {allowed}"),
            )
        }
        _ => {
            let pointer = text
                .strip_prefix("Failed to deserialize query string")
                .map(|rest| format!("/query{}", field_named(rest.trim_start_matches(':'))))
                .or_else(|| text.starts_with("Invalid URL").then(|| "/path".to_string()));
            let detail = if text.is_empty() { title } else { text };
            let p = Problem::new(status, title, detail);
            match pointer {
                Some(pointer) => p.at(pointer),
                None => p,
            }
        }
    }
}

/// `/name` when a deserializer message names its field (`name: ...`, or "`name`"),
/// else nothing.
fn field_named(message: &str) -> String {
    let m = message.trim();
    let ident = |s: &str| {
        !s.is_empty()
            && s.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.')
    };
    if let Some((head, _)) = m.split_once(": ") {
        if ident(head) {
            return format!("/{}", head.replace('.', "/"));
        }
    }
    let mut ticks = m.split('`');
    match (ticks.next(), ticks.next()) {
        (Some(_), Some(name)) if ident(name) => format!("/{name}"),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_query_message_names_its_field() {
        assert_eq!(
            field_named(" frame: invalid digit found in string"),
            "/frame"
        );
        assert_eq!(field_named(" duplicate field `format`"), "/format");
        assert_eq!(field_named(" something else"), "");
        let p = rejection_problem(
            StatusCode::BAD_REQUEST,
            "Failed to deserialize query string: duplicate field `format`",
            None,
        );
        assert_eq!(p.pointer.as_deref(), Some("/query/format"));
    }

    #[test]
    fn shortening_counts_characters() {
        assert_eq!(mammasim_jobs::shorten("αβγ", 2), "αβ…");
        assert_eq!(mammasim_jobs::shorten("abc", 3), "abc");
    }
}
