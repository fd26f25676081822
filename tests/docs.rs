//! The README's tables are the code's own: the solver section is the solver's table of knobs
//! (`mammasim_fe::solver::KNOBS`), so a default changed in one place shows in the other.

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
