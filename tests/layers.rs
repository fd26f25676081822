//! The layering of ARCHITECTURE.md, checked: the numeric core and the workflows depend on no
//! async, web or database crate (directly or through another crate), each layer only on the
//! layers below it, and no file of a crate imports a file that imports it back (no circles).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Crates no numeric or workflow code may pull in: runtimes, web stacks, databases.
const FORBIDDEN: [&str; 16] = [
    "tokio",
    "tokio-stream",
    "async-std",
    "futures",
    "futures-util",
    "mio",
    "axum",
    "hyper",
    "tower",
    "reqwest",
    "warp",
    "actix-web",
    "sqlx",
    "rusqlite",
    "postgres",
    "diesel",
];

/// The platform this test runs on (`rustc -vV`), so that `cargo metadata` resolves only the
/// dependencies that exist here (and needs no download for other platforms').
fn host_triple() -> String {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out = std::process::Command::new(rustc)
        .arg("-vV")
        .output()
        .expect("rustc -vV runs");
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("host: "))
        .expect("a host line")
        .to_string()
}

fn metadata() -> serde_json::Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--offline",
            "--filter-platform",
        ])
        .arg(host_triple())
        .current_dir(ROOT)
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("cargo metadata is JSON")
}

/// Every package `name` depends on through normal (not dev or build) dependencies.
fn normal_closure(meta: &serde_json::Value, name: &str) -> BTreeSet<String> {
    let packages = meta["packages"].as_array().expect("packages");
    let name_of: BTreeMap<&str, &str> = packages
        .iter()
        .map(|p| (p["id"].as_str().unwrap(), p["name"].as_str().unwrap()))
        .collect();
    let nodes = meta["resolve"]["nodes"].as_array().expect("resolve");
    let deps: BTreeMap<&str, Vec<&str>> = nodes
        .iter()
        .map(|n| {
            let normal = n["deps"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|d| {
                    d["dep_kinds"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .any(|k| k["kind"].is_null())
                })
                .map(|d| d["pkg"].as_str().unwrap())
                .collect();
            (n["id"].as_str().unwrap(), normal)
        })
        .collect();
    let start = name_of
        .iter()
        .find(|(_, n)| **n == name)
        .map(|(id, _)| *id)
        .unwrap_or_else(|| panic!("no package {name}"));
    let mut seen = BTreeSet::new();
    let mut stack = vec![start];
    while let Some(id) = stack.pop() {
        for &d in deps.get(id).map(|v| v.as_slice()).unwrap_or(&[]) {
            if seen.insert(name_of[d].to_string()) {
                stack.push(d);
            }
        }
    }
    seen
}

#[test]
fn the_core_and_the_workflows_depend_on_no_async_web_or_database_crate() {
    let meta = metadata();
    for (layer, may_not) in [
        (
            "mammasim-fe",
            &[
                "mammasim-io",
                "mammasim-study",
                "mammasim-jobs",
                "mammasim-service",
            ][..],
        ),
        (
            "mammasim-study",
            &["mammasim-io", "mammasim-jobs", "mammasim-service"][..],
        ),
        (
            "mammasim-io",
            &["mammasim-study", "mammasim-jobs", "mammasim-service"][..],
        ),
        ("mammasim-jobs", &["mammasim-service"][..]),
    ] {
        let deps = normal_closure(&meta, layer);
        for bad in FORBIDDEN.iter().chain(may_not) {
            assert!(
                !deps.contains(*bad),
                "{layer} depends on {bad} (its dependencies: {deps:?})"
            );
        }
    }
    // and the layers are really stacked: each one uses the one below
    assert!(normal_closure(&meta, "mammasim-study").contains("mammasim-fe"));
    let jobs = normal_closure(&meta, "mammasim-jobs");
    assert!(jobs.contains("mammasim-study") && jobs.contains("mammasim-io"));
    assert!(normal_closure(&meta, "mammasim-service").contains("mammasim-jobs"));
}

/// The module path of each source file of a crate (`a::b` for `a/b.rs` or `a/b/mod.rs`).
fn modules(src: &Path) -> BTreeMap<String, PathBuf> {
    fn walk(dir: &Path, prefix: &[String], out: &mut BTreeMap<String, PathBuf>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for p in entries {
            let stem = p.file_stem().unwrap().to_string_lossy().to_string();
            if p.is_dir() {
                let mut pre = prefix.to_vec();
                pre.push(stem);
                walk(&p, &pre, out);
            } else if p.extension().is_some_and(|e| e == "rs") {
                let mut path = prefix.to_vec();
                if stem != "mod" && stem != "lib" {
                    path.push(stem);
                }
                out.insert(path.join("::"), p);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(src, &[], &mut out);
    out
}

/// The code of a file without comments and without its test module (at the end by
/// convention).
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        if line.trim_start().starts_with("#[cfg(test)]") {
            break;
        }
        let line = match line.find("//") {
            Some(i) => &line[..i],
            None => line,
        };
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// Paths that start with `crate::` or `super::` in `code`, as segment lists; `use` groups
/// (`crate::a::{b, c::d}`) are expanded one level.
fn referenced_paths(code: &str) -> Vec<(String, Vec<String>)> {
    let mut out = Vec::new();
    for start in ["crate::", "super::"] {
        let mut rest = code;
        while let Some(i) = rest.find(start) {
            let before = rest[..i].chars().last();
            rest = &rest[i..];
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                rest = &rest[start.len()..];
                continue;
            }
            let end = rest
                .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                .unwrap_or(rest.len());
            let path = rest[..end].trim_end_matches(':').to_string();
            let mut heads = vec![path.clone()];
            if rest[end..].starts_with('{') {
                let close = rest[end..].find('}').map_or(rest.len(), |c| end + c);
                heads = rest[end + 1..close]
                    .split(',')
                    .map(|s| s.trim())
                    .filter(|s| !s.is_empty())
                    .map(|s| format!("{path}::{}", s.split_whitespace().next().unwrap_or("")))
                    .collect();
            }
            for h in heads {
                let segs: Vec<String> = h.split("::").map(str::to_string).collect();
                out.push((segs[0].clone(), segs[1..].to_vec()));
            }
            rest = &rest[end..];
        }
    }
    out
}

/// The module a file's reference lands in: the longest prefix that is a module file,
/// following a `pub use child::Name` re-export one step.
fn resolve(
    modules: &BTreeMap<String, PathBuf>,
    codes: &BTreeMap<String, String>,
    base: &[String],
    segs: &[String],
) -> Option<String> {
    let mut path: Vec<String> = base.to_vec();
    let mut best = None;
    let mut consumed = 0;
    for (i, s) in segs.iter().enumerate() {
        if s == "super" {
            path.pop();
            consumed = i + 1;
            best = Some(path.join("::"));
            continue;
        }
        path.push(s.clone());
        if modules.contains_key(&path.join("::")) {
            best = Some(path.join("::"));
            consumed = i + 1;
        } else {
            break;
        }
    }
    let mut module = best.unwrap_or_else(|| base.join("::"));
    // a name re-exported by the module it was found in: follow to the child that defines it
    if let (Some(name), Some(code)) = (segs.get(consumed), codes.get(&module)) {
        for line in code
            .lines()
            .filter(|l| l.trim_start().starts_with("pub use "))
        {
            let l = line.trim_start().trim_start_matches("pub use ");
            let child = l.split("::").next().unwrap_or("");
            let names_it = l
                .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .any(|w| w == name.as_str());
            if names_it && !child.is_empty() {
                let candidate = if module.is_empty() {
                    child.to_string()
                } else {
                    format!("{module}::{child}")
                };
                if modules.contains_key(&candidate) {
                    module = candidate;
                    break;
                }
            }
        }
    }
    Some(module)
}

/// The import circles among the files of the crate whose sources are in `src`, and the
/// number of files that import another.
fn circles_in(src: &Path) -> (Vec<String>, usize) {
    let modules = modules(src);
    let codes: BTreeMap<String, String> =
        modules.iter().map(|(m, p)| (m.clone(), code(p))).collect();
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (m, c) in &codes {
        let base: Vec<String> = if m.is_empty() {
            vec![]
        } else {
            m.split("::").map(str::to_string).collect()
        };
        for (head, rest) in referenced_paths(c) {
            let from: Vec<String> = if head == "crate" {
                vec![]
            } else {
                // `super::x` from module a::b is a::x
                let mut b = base.clone();
                b.pop();
                b
            };
            if let Some(target) = resolve(&modules, &codes, &from, &rest) {
                // the crate root only declares and re-exports; a file is not its own import
                if target != *m && !target.is_empty() {
                    edges.entry(m.clone()).or_default().insert(target);
                }
            }
        }
    }
    // depth-first search; a grey node reached again closes a circle
    fn visit(
        n: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        colour: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
        found: &mut Vec<String>,
    ) {
        colour.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for t in edges.get(n).into_iter().flatten() {
            match colour.get(t).copied() {
                Some(1) => {
                    let from = stack.iter().position(|s| s == t).unwrap_or(0);
                    found.push(format!("{} -> {t}", stack[from..].join(" -> ")));
                }
                Some(_) => {}
                None => visit(t, edges, colour, stack, found),
            }
        }
        stack.pop();
        colour.insert(n.to_string(), 2);
    }
    let mut colour = BTreeMap::new();
    let mut found = Vec::new();
    for n in edges.keys() {
        if !colour.contains_key(n) {
            visit(n, &edges, &mut colour, &mut Vec::new(), &mut found);
        }
    }
    (found, edges.len())
}

#[test]
fn the_circle_check_finds_a_circle() {
    // a crate of three files: a imports b (by crate path), b imports a (by super), c imports a
    let dir = std::env::temp_dir().join(format!("mammasim-layers-{}", std::process::id()));
    let src = dir.join("src");
    std::fs::create_dir_all(src.join("m")).unwrap();
    std::fs::write(src.join("lib.rs"), "pub mod m;\npub mod c;\n").unwrap();
    std::fs::write(
        src.join("m/mod.rs"),
        "pub mod a;\npub mod b;\npub use b::Thing;\n",
    )
    .unwrap();
    std::fs::write(src.join("m/a.rs"), "use crate::m::Thing;\npub struct A;\n").unwrap();
    std::fs::write(src.join("m/b.rs"), "pub struct Thing(super::a::A);\n").unwrap();
    std::fs::write(src.join("c.rs"), "use crate::m::a::{A};\n").unwrap();
    let (circles, importing) = circles_in(&src);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(importing, 3);
    assert_eq!(circles, ["m::a -> m::b -> m::a"]);
}

#[test]
fn no_file_imports_a_file_that_imports_it_back() {
    let crates = Path::new(ROOT).join("crates");
    let mut dirs: Vec<_> = std::fs::read_dir(&crates)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    dirs.sort();
    let mut circles = Vec::new();
    let mut importing = 0;
    for dir in &dirs {
        let (found, n) = circles_in(&dir.join("src"));
        let krate = dir.file_name().unwrap().to_string_lossy().to_string();
        circles.extend(found.into_iter().map(|c| format!("{krate}: {c}")));
        importing += n;
    }
    assert!(dirs.len() >= 5, "the layer crates: {dirs:?}");
    assert!(
        importing > 50,
        "the scan found only {importing} importing files"
    );
    assert!(
        circles.is_empty(),
        "import circles:\n{}",
        circles.join("\n")
    );
}
