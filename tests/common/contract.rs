//! Every response a test receives is held to `openapi.yaml`: its status must be documented
//! for the operation, its content type must be one the operation lists, and a JSON body
//! must validate against the listed schema (JSON Schema 2020-12, as OpenAPI 3.1 has it).
//! A test that sees an undocumented answer fails where it made the request.

use serde_json::Value;
use std::sync::OnceLock;

/// openapi.yaml as JSON.
fn document() -> &'static Value {
    static DOC: OnceLock<Value> = OnceLock::new();
    DOC.get_or_init(|| {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml"))
            .expect("openapi.yaml");
        serde_norway::from_str(&text).expect("openapi.yaml is YAML")
    })
}

/// `~` and `/` escaped for a JSON pointer token (RFC 6901).
fn token(s: &str) -> String {
    s.replace('~', "~0").replace('/', "~1")
}

/// The documented path template that `path` (no query) matches, if any.
fn template_of(path: &str) -> Option<String> {
    let paths = document()["paths"].as_object()?;
    let parts: Vec<&str> = path.split('/').collect();
    // an exact match beats a template
    if paths.contains_key(path) {
        return Some(path.to_string());
    }
    paths
        .keys()
        .find(|t| {
            let tp: Vec<&str> = t.split('/').collect();
            tp.len() == parts.len()
                && tp
                    .iter()
                    .zip(&parts)
                    .all(|(a, b)| a == b || (a.starts_with('{') && a.ends_with('}')))
        })
        .cloned()
}

/// A `$ref` inside the document followed (once per level) to what it names.
fn resolve(v: &Value) -> (&Value, Option<String>) {
    match v.get("$ref").and_then(Value::as_str) {
        Some(r) => {
            let pointer = r.trim_start_matches('#');
            (
                document().pointer(pointer).expect("a $ref that resolves"),
                Some(pointer.to_string()),
            )
        }
        None => (v, None),
    }
}

/// Checks one response against the operation `method path` of openapi.yaml; panics with
/// what does not match.
#[track_caller]
pub fn check(method: &str, path: &str, status: u16, content_type: &str, body: &[u8]) {
    let method = method.to_ascii_lowercase();
    let Some(template) = template_of(path) else {
        // the router's fallback: any unknown path answers the documented problem
        assert_eq!(
            status, 404,
            "{method} {path}: not in openapi.yaml but answered {status}"
        );
        assert_eq!(content_type, "application/problem+json");
        return;
    };
    let op_pointer = format!("/paths/{}/{method}", token(&template));
    let Some(op) = document().pointer(&op_pointer) else {
        // a method the route does not take: the framework's 405, as a problem
        assert_eq!(
            status, 405,
            "{method} {template}: undocumented method answered {status}"
        );
        assert_eq!(content_type, "application/problem+json");
        return;
    };
    let responses = &op["responses"];
    let key = status.to_string();
    let (response, response_ref) = match responses.get(&key).or_else(|| responses.get("default")) {
        Some(r) => resolve(r),
        None => panic!(
            "{method} {template} answered {status}, which openapi.yaml does not document: {}",
            String::from_utf8_lossy(&body[..body.len().min(300)])
        ),
    };
    let Some(content) = response.get("content").and_then(Value::as_object) else {
        return;
    };
    let media = content_type.split(';').next().unwrap_or("").trim();
    let Some(listed) = content.get(media) else {
        panic!(
            "{method} {template} {status}: content type '{media}' is not one of {:?}",
            content.keys().collect::<Vec<_>>()
        );
    };
    if listed.get("schema").is_none() || !(media.ends_with("json")) {
        return;
    }
    let schema_pointer = match response_ref {
        Some(r) => format!("#{r}/content/{}/schema", token(media)),
        None => format!(
            "#{op_pointer}/responses/{key}/content/{}/schema",
            token(media)
        ),
    };
    let instance: Value = match serde_json::from_slice(body) {
        Ok(v) => v,
        Err(e) => panic!("{method} {template} {status}: {media} that is not JSON ({e})"),
    };
    if let Err(errors) = validate(&schema_pointer, &instance) {
        panic!(
            "{method} {template} {status}: the body does not match {schema_pointer}: {errors}\n{}",
            mammasim::jobs::shorten(&instance.to_string(), 600)
        );
    }
}

/// Why `instance` is not valid by the schema at `schema_pointer` (a `#/...` pointer into
/// openapi.yaml), if it is not.
pub fn validate(schema_pointer: &str, instance: &Value) -> Result<(), String> {
    // the whole document is the schema's root, so every `#/components/...` resolves
    let mut schema = document().clone();
    // a pointer in a URI fragment: braces percent-encoded (RFC 3986)
    let fragment = schema_pointer.replace('{', "%7B").replace('}', "%7D");
    schema["$ref"] = Value::String(fragment);
    schema["$schema"] = Value::String("https://json-schema.org/draft/2020-12/schema".into());
    let validator = jsonschema::draft202012::new(&schema)
        .unwrap_or_else(|e| panic!("{schema_pointer}: not a valid schema: {e}"));
    let errors: Vec<String> = validator
        .iter_errors(instance)
        .take(5)
        .map(|e| format!("{} at {}", e, e.instance_path()))
        .collect();
    if errors.is_empty() {
        Ok(())
    } else {
        Err(format!("{errors:#?}"))
    }
}

/// A request-body example of openapi.yaml.
pub struct RequestExample {
    pub method: String,
    pub path: String,
    pub media_type: String,
    /// The `#/...` pointer of the body's schema.
    pub schema: String,
    pub value: Value,
}

/// Every request-body example of openapi.yaml.
pub fn request_examples() -> Vec<RequestExample> {
    let mut out = vec![];
    let Some(paths) = document()["paths"].as_object() else {
        return out;
    };
    for (path, ops) in paths {
        for (method, op) in ops.as_object().into_iter().flatten() {
            let content = &op["requestBody"]["content"];
            for (media, body) in content.as_object().into_iter().flatten() {
                for example in body["examples"]
                    .as_object()
                    .into_iter()
                    .flatten()
                    .map(|e| e.1)
                {
                    out.push(RequestExample {
                        method: method.clone(),
                        path: path.clone(),
                        media_type: media.clone(),
                        schema: format!(
                            "#/paths/{}/{method}/requestBody/content/{}/schema",
                            token(path),
                            token(media)
                        ),
                        value: example["value"].clone(),
                    });
                }
            }
        }
    }
    out
}

/// Why a job specification is not valid by openapi.yaml's `JobSpec`, if it is not.
pub fn job_spec_errors(spec: &Value) -> Result<(), String> {
    validate("#/components/schemas/JobSpec", spec)
}

/// A request body the server accepted (2xx) must be valid by the operation's request
/// schema: the schema may be looser than the server, never stricter.
#[track_caller]
pub fn check_accepted_request(method: &str, path: &str, status: u16, body: &[u8]) {
    if !(200..300).contains(&status) {
        return;
    }
    let Some(template) = template_of(path) else {
        return;
    };
    let op = format!(
        "/paths/{}/{}/requestBody/content/application~1json/schema",
        token(&template),
        method.to_ascii_lowercase()
    );
    if document().pointer(&op).is_none() {
        return;
    }
    let Ok(instance) = serde_json::from_slice::<Value>(body) else {
        return;
    };
    if let Err(errors) = validate(&format!("#{op}"), &instance) {
        panic!("{method} {template}: the server accepted a body its schema refuses: {errors}");
    }
}
