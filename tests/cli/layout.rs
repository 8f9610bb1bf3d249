//! The import graph of the workspace's sources (docs/src/crates.md): the library imports no
//! crate above it, the file-format crate not the CLI, and within the library and the CLI no
//! two modules import each other, directly or around a loop. Modules are the top-level files
//! and folders of a crate (`planner`, `cmd`), and the second level inside `cmd` and `render`,
//! whose files are the commands and their figures.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The `.rs` files under `dir`, without test files (`tests.rs`, `tests/`).
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if p.is_dir() {
            if name != "tests" {
                sources(&p, out);
            }
        } else if name.ends_with(".rs") && name != "tests.rs" {
            out.push(p);
        }
    }
}

/// The text of a source file without its `#[cfg(test)]` tail and its comments.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let text = text.split("#[cfg(test)]").next().unwrap();
    text.lines().map(|l| l.split("//").next().unwrap()).collect::<Vec<_>>().join("\n")
}

/// The module a file belongs to: its path under `src/` cut to `depth(first)` components.
fn module(rel: &Path, depth: impl Fn(&str) -> usize) -> String {
    let mut parts: Vec<String> =
        rel.with_extension("").iter().map(|c| c.to_string_lossy().into_owned()).collect();
    if parts.last().is_some_and(|l| l == "mod") {
        parts.pop();
    }
    let d = depth(&parts[0]);
    parts.truncate(d);
    parts.join("/")
}

/// Module → the modules it names by `crate::a` / `crate::a::b` (at the same depth).
fn graph(src: &Path, depth: impl Fn(&str) -> usize + Copy) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    sources(src, &mut files);
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files {
        let rel = f.strip_prefix(src).unwrap();
        let from = module(rel, depth);
        // `super::` of this file: its module path without the last component.
        let mut own: Vec<String> =
            rel.with_extension("").iter().map(|c| c.to_string_lossy().into_owned()).collect();
        if own.last().is_some_and(|l| l == "mod") {
            own.pop();
        }
        own.pop();
        let text = code(&f);
        let refs = text.match_indices("crate::").map(|(i, _)| (i + 7, Vec::new()));
        let supers = text.match_indices("super::").map(|(i, _)| (i + 7, own.clone()));
        for (at, prefix) in refs.chain(supers) {
            let rest = &text[at..];
            let named: Vec<&str> = rest
                .split(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                .next()
                .unwrap()
                .split("::")
                .filter(|s| s.chars().next().is_some_and(|c| c.is_ascii_lowercase()))
                .collect();
            let path: Vec<&str> = prefix.iter().map(String::as_str).chain(named).collect();
            if path.is_empty() {
                continue;
            }
            let to = path[..path.len().min(depth(path[0]))].join("/");
            if to != from
                && !from.starts_with(&format!("{to}/"))
                && !to.starts_with(&format!("{from}/"))
            {
                g.entry(from.clone()).or_default().insert(to);
            }
        }
    }
    g
}

/// The modules on a loop of `g` (each listed with the loop's other members), if any.
fn loops(g: &BTreeMap<String, BTreeSet<String>>) -> Vec<String> {
    let reach = |from: &str| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.to_string()];
        while let Some(m) = stack.pop() {
            for n in g.get(&m).into_iter().flatten() {
                if seen.insert(n.clone()) {
                    stack.push(n.clone());
                }
            }
        }
        seen
    };
    g.keys()
        .filter_map(|m| {
            let back: Vec<&String> = g[m].iter().filter(|n| reach(n).contains(m)).collect();
            (!back.is_empty()).then(|| format!("{m} -> {back:?} -> … -> {m}"))
        })
        .collect()
}

#[test]
fn the_library_and_the_cli_have_no_import_loop() {
    let lib = graph(&root().join("crates/ffsr/src"), |_| 1);
    assert!(lib.contains_key("planner") && lib["planner"].contains("kinematics"), "{lib:?}");
    assert_eq!(loops(&lib), Vec::<String>::new());
    let cli = graph(&root().join("src"), |top| if top == "cmd" || top == "render" { 2 } else { 1 });
    assert!(cli["cmd/plan"].contains("cmd/plan_spatial"), "{cli:?}");
    assert_eq!(loops(&cli), Vec::<String>::new());
    let io = graph(&root().join("crates/ffsr-io/src"), |_| 1);
    assert_eq!(loops(&io), Vec::<String>::new());
}

#[test]
fn no_crate_imports_one_above_it() {
    let above = [
        ("crates/ffsr/src", &["ffsr_io::", "ffsr_cli::"][..]),
        ("crates/ffsr-io/src", &["ffsr_cli::"][..]),
    ];
    for (dir, names) in above {
        let mut files = Vec::new();
        sources(&root().join(dir), &mut files);
        for f in files {
            let text = code(&f);
            for n in names {
                assert!(!text.contains(n), "{} imports {n}", f.display());
            }
        }
    }
    let manifest = std::fs::read_to_string(root().join("crates/ffsr/Cargo.toml")).unwrap();
    let deps = manifest.split("[dependencies]").nth(1).unwrap().split("\n[").next().unwrap();
    for line in deps.lines() {
        assert!(!line.starts_with("ffsr-io") && !line.starts_with("ffsr-cli"), "{line}");
    }
}
