//! The shape issue #32 asks the code to keep: no source file over 900 lines
//! outside tests, no two files of a crate importing each other, and the CLI a
//! leaf (`forage::cli` used by `src/cli` and `main.rs` only). Read from the
//! source tree, so a change that breaks the shape fails here.
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const MAX_LINES: usize = 900;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.rs` file below `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n != "target") {
                rust_files(&p, out);
            }
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The `src` folders of the root crate and of every workspace crate.
fn crate_sources() -> Vec<PathBuf> {
    let mut v = vec![root().join("src")];
    let mut crates: Vec<_> = std::fs::read_dir(root().join("crates"))
        .unwrap()
        .flatten()
        .map(|e| e.path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    crates.sort();
    v.extend(crates);
    v
}

fn is_test_file(p: &Path) -> bool {
    let s = p.to_string_lossy();
    s.contains("/tests/") || s.ends_with("tests.rs")
}

/// The text without comment lines (doc links name modules without using them).
fn code_of(p: &Path) -> String {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// A file's module path inside its crate (`a/b.rs` and `a/b/mod.rs` → [a, b]).
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut m: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if matches!(m.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        m.pop();
    }
    m
}

/// The module paths a file's code names through `crate::…` or `super::…`.
fn named_paths(code: &str, module: &[String]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for (kw, base) in [
        ("crate::", Vec::new()),
        ("super::", {
            let mut b = module.to_vec();
            b.pop();
            b
        }),
    ] {
        let mut rest = code;
        while let Some(i) = rest.find(kw) {
            let before = rest[..i].chars().last();
            rest = &rest[i + kw.len()..];
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue;
            }
            let mut path = base.clone();
            let mut tail = rest;
            loop {
                let n = tail
                    .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                    .unwrap_or(tail.len());
                if n == 0 {
                    break;
                }
                path.push(tail[..n].to_string());
                tail = &tail[n..];
                match tail.strip_prefix("::") {
                    Some(t) => tail = t,
                    None => break,
                }
            }
            out.push(path);
        }
    }
    out
}

#[test]
fn no_source_file_over_900_lines_outside_tests() {
    let mut long = Vec::new();
    for src in crate_sources() {
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        for f in files.iter().filter(|f| !is_test_file(f)) {
            let n = std::fs::read_to_string(f).unwrap().lines().count();
            if n > MAX_LINES {
                long.push(format!("{} ({n} lines)", f.display()));
            }
        }
    }
    assert!(long.is_empty(), "split by idea: {long:?}");
}

#[test]
fn no_two_files_of_a_crate_import_each_other() {
    let mut circles = Vec::new();
    for src in crate_sources() {
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        let modules: BTreeMap<Vec<String>, PathBuf> = files
            .iter()
            .map(|f| (module_of(&src, f), f.clone()))
            .collect();
        let mut edges: BTreeMap<&Vec<String>, BTreeSet<&Vec<String>>> = BTreeMap::new();
        for (m, f) in &modules {
            for path in named_paths(&code_of(f), m) {
                // The longest prefix that is a file: the file this path reaches.
                let Some((t, _)) = (1..=path.len())
                    .rev()
                    .find_map(|k| modules.get_key_value(&path[..k]))
                else {
                    continue;
                };
                // A module and its own parent or child are one idea's files.
                if t.starts_with(m) || m.starts_with(t) {
                    continue;
                }
                edges.entry(m).or_default().insert(t);
            }
        }
        for (a, outs) in &edges {
            for b in outs {
                if a < b && edges.get(b).is_some_and(|o| o.contains(a)) {
                    circles.push(format!(
                        "{} <-> {}",
                        modules[*a].display(),
                        modules[*b].display()
                    ));
                }
            }
        }
    }
    assert!(circles.is_empty(), "import circles: {circles:?}");
}

#[test]
fn the_cli_is_a_leaf() {
    let mut users = Vec::new();
    let mut files = Vec::new();
    for dir in ["src", "crates", "examples", "tests"] {
        rust_files(&root().join(dir), &mut files);
    }
    for f in files {
        let rel = f
            .strip_prefix(root())
            .unwrap()
            .to_string_lossy()
            .into_owned();
        if rel.starts_with("src/cli/") || rel == "src/main.rs" || rel == "tests/structure.rs" {
            continue;
        }
        let code = code_of(&f);
        if code.contains("forage::cli") || (rel.starts_with("src/") && code.contains("crate::cli"))
        {
            users.push(rel);
        }
    }
    assert!(
        users.is_empty(),
        "forage::cli used outside src/cli: {users:?}"
    );
}

/// The checks themselves find what they look for.
#[test]
fn the_checks_can_fail() {
    let m = vec!["a".to_string()];
    let code = "use crate::b::C;\nlet x = super::c::d();\nmy_crate::e();";
    let paths = named_paths(code, &["x".into(), "y".into()]);
    assert_eq!(
        paths,
        vec![
            vec!["b".to_string(), "C".into()],
            vec!["x".into(), "c".into(), "d".into()]
        ]
    );
    assert_eq!(
        module_of(Path::new("/s"), Path::new("/s/a/mod.rs")),
        m,
        "mod.rs is its folder's module"
    );
}
