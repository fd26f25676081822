//! The browser app (`web/app/`, embedded in the binary by `rust-embed`): `/` is its page,
//! `/app/...` its scripts, styles and vendored libraries. It talks only to the public `/v1`
//! API, so what the page does a script can do too. A release build carries the files inside
//! the binary; a debug build reads them from `web/app/` (edit and reload).

use super::problem::Problem;
use axum::extract::Path;
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};

#[derive(rust_embed::Embed)]
#[folder = "../../web/app"]
struct Assets;

/// The media type of an asset, by its extension.
fn media_type(path: &str) -> &'static str {
    match path.rsplit('.').next().unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "json" => "application/json",
        "txt" | "md" => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

fn asset(path: &str, headers: &HeaderMap) -> Response {
    let Some(file) = Assets::get(path) else {
        return Problem::new(
            StatusCode::NOT_FOUND,
            "not found",
            format!(
                "the app has no file '{}'",
                mammasim_jobs::shorten(path, 100)
            ),
        )
        .into_response();
    };
    let tag = format!(
        "\"{}\"",
        file.metadata
            .sha256_hash()
            .iter()
            .take(12)
            .map(|b| format!("{b:02x}"))
            .collect::<String>()
    );
    let cached = headers
        .get(header::IF_NONE_MATCH)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v == tag);
    let mut resp = if cached {
        StatusCode::NOT_MODIFIED.into_response()
    } else {
        (
            [(header::CONTENT_TYPE, media_type(path))],
            file.data.into_owned(),
        )
            .into_response()
    };
    let h = resp.headers_mut();
    if let Ok(v) = HeaderValue::from_str(&tag) {
        h.insert(header::ETAG, v);
    }
    // revalidate every time: an upgraded binary serves its own app at once
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    resp
}

/// `GET /`: the app's page.
pub async fn index(headers: HeaderMap) -> Response {
    asset("index.html", &headers)
}

/// `GET /app/{*path}`: a file of the app.
pub async fn file(Path(path): Path<String>, headers: HeaderMap) -> Response {
    asset(&path, &headers)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_app_and_its_libraries_are_embedded() {
        for path in [
            "index.html",
            "app.js",
            "style.css",
            "vendor/three.module.js",
            "vendor/three.core.js",
            "vendor/OrbitControls.js",
            "vendor/uPlot.esm.js",
            "vendor/uPlot.min.css",
            "vendor/LICENSES.txt",
        ] {
            assert!(Assets::get(path).is_some(), "{path} is not in web/app");
        }
        assert_eq!(media_type("app.js"), "text/javascript; charset=utf-8");
    }
}
