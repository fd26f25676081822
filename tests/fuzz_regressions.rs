//! Replays the fuzzers' inputs (`fuzz/`, see benches/README.md "Fuzzing the readers") through
//! the same code the fuzz targets run: every crash or hang a fuzzer found, minimized, under
//! `fuzz/regressions/<target>/`, and every starting input under `fuzz/seeds/<target>/`, which
//! must also be accepted by its reader (so the fuzzers start from valid files).

#[path = "../fuzz/src/lib.rs"]
mod fuzz;

use std::path::{Path, PathBuf};

fn inputs(dir: &str, target: &str) -> Vec<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz")
        .join(dir)
        .join(target);
    let Ok(entries) = std::fs::read_dir(&d) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

#[test]
fn every_seed_is_accepted_by_its_reader() {
    for target in fuzz::TARGETS {
        let seeds = inputs("seeds", target);
        assert!(!seeds.is_empty(), "no seeds for fuzz target {target}");
        for seed in seeds {
            let data = std::fs::read(&seed).expect("seed readable");
            let accepted = if target == "job_spec" {
                fuzz::run(target, &data);
                mammasim_jobs::JobSpec::from_json(&data).is_ok()
            } else {
                fuzz::run(target, &data)
            };
            assert!(accepted, "{}: rejected by its reader", seed.display());
        }
    }
}

#[test]
fn every_fuzzer_finding_stays_fixed() {
    let mut replayed = 0;
    for target in fuzz::TARGETS {
        for input in inputs("regressions", target) {
            let data = std::fs::read(&input).expect("input readable");
            let outcome = std::panic::catch_unwind(|| fuzz::run(target, &data));
            assert!(outcome.is_ok(), "{}: panics again", input.display());
            replayed += 1;
        }
    }
    eprintln!("{replayed} fuzzer findings replayed");
}
