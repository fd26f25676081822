//! The README's tables are the code's own: the solver section is the solver's table of knobs
//! (`mammasim_fe::solver::KNOBS`), so a default changed in one place shows in the other.

mod common;

const README: &str = include_str!("../README.md");
const BEGIN: &str = "<!-- solver knobs: generated from mammasim_fe::solver::KNOBS -->";
const END: &str = "<!-- end of solver knobs -->";

#[test]
fn the_readme_solver_table_is_the_solvers_own() {
    let table = mammasim::fe::solver::knob_table_markdown();
    let (Some(a), Some(b)) = (README.find(BEGIN), README.find(END)) else {
        panic!("README.md has no solver table between {BEGIN} and {END}; it should be:\n{table}");
    };
    let written = README[a + BEGIN.len()..b].trim();
    assert_eq!(
        written,
        table.trim(),
        "README.md's solver table differs from the solver's; replace it with:\n{table}"
    );
    // every knob is settable by a spec: `steps` at the top, the rest under `solver`
    let spec = mammasim::jobs::static_spec::SolverSpec::default();
    let fields = serde_json::to_value(&spec).expect("serializable");
    for k in mammasim::fe::solver::KNOBS {
        assert!(
            k.name == "steps" || fields.get(k.name).is_some(),
            "the spec's solver section has no '{}'",
            k.name
        );
    }
}

/// The README's shell lines run as written: a `$VAR` inside single quotes is not expanded
/// (the residual-curve line once asked for `/v1/jobs/$ID/...` literally, a 404).
#[test]
fn no_readme_shell_line_quotes_a_variable_in_single_quotes() {
    for line in README
        .lines()
        .filter(|l| l.trim_start().starts_with("curl"))
    {
        let quoted = line.split('\'').skip(1).step_by(2);
        for q in quoted {
            assert!(
                !q.contains('$'),
                "README: '{q}' is not expanded by the shell: {line}"
            );
        }
    }
}

/// A job body sent as the README shows is accepted: curl's `--data-binary` alone sends
/// `application/x-www-form-urlencoded`, which `POST /v1/jobs` refuses with 415.
#[test]
fn every_readme_job_submission_says_it_is_json() {
    let joined = README.replace("\\\n", " ");
    let posts: Vec<&str> = joined
        .lines()
        .filter(|l| l.trim_start().starts_with("curl") && l.contains("/v1/jobs "))
        .filter(|l| l.contains("-X POST"))
        .collect();
    assert!(!posts.is_empty(), "the README shows how to submit a job");
    for line in posts {
        assert!(
            line.contains("Content-Type: application/json"),
            "README: this submission is refused with 415 as written: {line}"
        );
    }
}

/// The line of openapi.yaml after which its job-spec and job-result schemas are generated.
const GENERATED: &str = "    # --- generated from the Rust types: MAMMASIM_BLESS=1 cargo test --test docs; do not edit below ---\n";

/// The schemas openapi.yaml writes by hand, which no generated one may replace.
const HAND_WRITTEN: [&str; 4] = ["Problem", "Job", "MeshSummary", "TraceSummary"];

/// openapi.yaml's job-spec and job-result schemas are the ones generated from the types serde
/// reads a spec into and writes a result from, so the contract a client (or a fuzzer) builds
/// requests from is the one the server parses, and the results it is promised are the ones
/// written; `MAMMASIM_BLESS=1` rewrites them.
#[test]
fn openapi_schemas_are_the_rust_types() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml");
    let text = std::fs::read_to_string(path).unwrap();
    let Some((head, _)) = text.split_once(GENERATED) else {
        panic!("openapi.yaml has no line {GENERATED:?}");
    };
    let mut generated = serde_json::Map::new();
    for (name, schema) in mammasim::jobs::schema::openapi_schemas().unwrap() {
        assert!(
            !HAND_WRITTEN.contains(&name.as_str()),
            "a Rust type is named like the hand-written schema {name}"
        );
        generated.insert(name, schema);
    }
    let yaml = serde_norway::to_string(&generated).unwrap();
    let indented: String = yaml.lines().map(|l| format!("    {l}\n")).collect();
    let want = format!("{head}{GENERATED}{indented}");
    if std::env::var_os("MAMMASIM_BLESS").is_some() {
        std::fs::write(path, &want).unwrap();
        return;
    }
    assert!(
        text == want,
        "openapi.yaml's generated schemas are not the Rust types': run MAMMASIM_BLESS=1 cargo test --test docs"
    );
}

/// Every example job is valid by openapi.yaml's JobSpec schema (and the service tests check
/// every job they submit that is accepted), so the schema is not stricter than the server.
#[test]
fn every_example_is_a_valid_job_spec_by_the_schema() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/examples");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json") {
            let spec: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            if let Err(why) = common::contract::job_spec_errors(&spec) {
                panic!("{}: {why}", path.display());
            }
            // and the schema is not looser than serde where it matters: an unknown key, or
            // a mistyped kind, is refused by both
            let mut extra = spec.clone();
            extra["stepz"] = serde_json::json!(2);
            assert!(common::contract::job_spec_errors(&extra).is_err());
            let mut kind = spec;
            kind["kind"] = serde_json::json!("statik");
            assert!(common::contract::job_spec_errors(&kind).is_err());
            n += 1;
        }
    }
    assert!(n >= 5, "{n} examples");
}

/// openapi.yaml's request examples (the fuzzer's first requests) are valid by their own
/// schemas.
#[test]
fn openapi_request_examples_are_valid() {
    let examples = common::contract::request_examples();
    for (path, media) in [
        ("/v1/jobs", "application/json"),
        ("/v1/meshes", "application/json"),
        ("/v1/traces", "text/plain"),
    ] {
        assert!(
            examples
                .iter()
                .any(|e| e.path == path && e.media_type == media),
            "POST {path} shows no {media} example"
        );
    }
    for e in examples {
        if let Err(why) = common::contract::validate(&e.schema, &e.value) {
            panic!("{}: its example is not valid: {why}", e.schema);
        }
    }
}
