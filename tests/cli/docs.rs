//! The documentation cannot rot silently: the README and the book (`docs/src`) are checked here.
//!
//! - Every relative link and `#anchor` of the README, the book's chapters and the other READMEs
//!   resolves (anchors as mdBook and GitHub derive them from headings); every chapter is in
//!   `docs/src/SUMMARY.md`.
//! - Every `ffsr …` command of a ```` ```sh ```` or ```` ```console ```` block runs against the
//!   built binary in a fresh folder (exit code 0; files under `examples/`, `tests/data/` are taken
//!   from the repository root), and the output lines a `console` block shows (`…` stands for any
//!   lines) appear in that order in its output. Synopses go in ```` ```text ```` blocks.
//! - The README is a front page: at most 250 lines, the two quick-start commands first, a row of
//!   the command table per subcommand of `ffsr --help`, the library example is
//!   `crates/ffsr/examples/quick_start.rs`, the Python example uses names the stubs define.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Commands of the docs that are not run here, each with the reason. Each must still occur in
/// the docs (an entry that no longer matches is an error).
const NOT_RUN: &[(&str, &str)] = &[
    (
        "ffsr demo --scenario examples/paper.toml --out out/report",
        "the whole study (all planners, feasible attitudes, report): tests/cli_demo.rs runs it",
    ),
    (
        "ffsr study --cases 1000 --seed 1 --out out/study",
        "1000 random cases: minutes even in release; the 4-case study in cli.md runs instead",
    ),
    (
        "ffsr study --cases 100 --methods qsm,lookahead,timescale,fixedbase,dls,none --out out/all",
        "600 plans; the 4-case study in cli.md runs instead",
    ),
    (
        "ffsr study --cases 100 --seed 1 --methods qsm,lookahead,timescale,fixedbase,dls,none --out out/all",
        "600 plans (its shown output is that of the book's measured run)",
    ),
    (
        "ffsr study --cases 1000 --seed 1 --methods qsm,lookahead,timescale,fixedbase,dls,none --out out/all",
        "6000 plans (its shown output is that of the book's measured run)",
    ),
    (
        "ffsr tradeoff --scenario paper-smooth --out out/tradeoff",
        "15 bounded-excursion solves under C¹ motion; the 2-point tradeoff in cli.md runs instead",
    ),
    (
        "ffsr tradeoff --scenario paper --out out/tradeoff-paper",
        "15 bounded-excursion solves; the 2-point tradeoff in cli.md runs instead",
    ),
];

/// The longest a documented command may take here (a hang is a failure, not a stuck test).
const COMMAND_TIMEOUT: Duration = Duration::from_secs(300);

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A Markdown file as mdBook sees it: `{{#include FILE}}` lines replaced by the file (relative
/// to the including file's folder).
fn expanded(path: &Path) -> String {
    let dir = path.parent().expect("a file has a folder");
    let mut out = String::new();
    for line in read(path).lines() {
        let t = line.trim();
        if let Some(inner) = t.strip_prefix("{{#include ").and_then(|r| r.strip_suffix("}}")) {
            out.push_str(&expanded(&dir.join(inner.trim())));
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// The book's chapters.
fn chapters() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("docs/src"))
        .expect("docs/src")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    v.sort();
    v
}

/// Every Markdown file whose links are checked: the README, the chapters (expanded), and the
/// READMEs and notes that are read on their own as well.
fn documents() -> Vec<(PathBuf, String)> {
    let r = root();
    let mut docs: Vec<(PathBuf, String)> = chapters()
        .into_iter()
        .map(|p| {
            let text = expanded(&p);
            (p, text)
        })
        .collect();
    for f in [
        "README.md",
        "python/README.md",
        "fuzz/README.md",
        "crates/ffsr/README.md",
        "crates/ffsr/benches/README.md",
        "docs/paper-notes.md",
    ] {
        let p = r.join(f);
        let text = read(&p);
        docs.push((p, text));
    }
    docs
}

/// A fenced code block: its info string and its lines.
struct Block {
    info: String,
    lines: Vec<String>,
}

/// The prose lines (outside fenced blocks) and the fenced blocks of a Markdown text.
fn split(text: &str) -> (Vec<String>, Vec<Block>) {
    let mut prose = Vec::new();
    let mut blocks = Vec::new();
    let mut open: Option<(String, Block)> = None;
    for line in text.lines() {
        let t = line.trim_start();
        match &mut open {
            Some((fence, block)) => {
                if t.starts_with(fence.as_str())
                    && t.trim_start_matches(['`', '~']).trim().is_empty()
                {
                    blocks.push(open.take().expect("open").1);
                } else {
                    block.lines.push(line.to_string());
                }
            }
            None => {
                if t.starts_with("```") || t.starts_with("~~~") {
                    let c = t.chars().next().expect("fence");
                    let fence: String = t.chars().take_while(|&x| x == c).collect();
                    let info = t[fence.len()..].trim().to_string();
                    open = Some((fence, Block { info, lines: Vec::new() }));
                } else {
                    prose.push(line.to_string());
                }
            }
        }
    }
    assert!(open.is_none(), "an unclosed code block");
    (prose, blocks)
}

/// A line without its code spans (`` `…` ``), so that link-like text in code is not a link.
fn without_code_spans(line: &str) -> String {
    let mut out = String::new();
    let mut in_code = false;
    for c in line.chars() {
        if c == '`' {
            in_code = !in_code;
        } else if !in_code {
            out.push(c);
        }
    }
    out
}

/// The targets of the inline links and images `[text](target)` of the prose.
fn link_targets(prose: &[String]) -> Vec<String> {
    let mut targets = Vec::new();
    for line in prose {
        let line = without_code_spans(line);
        let mut rest = line.as_str();
        while let Some(i) = rest.find("](") {
            let after = &rest[i + 2..];
            let Some(end) = after.find(')') else { break };
            let target = after[..end].split_whitespace().next().unwrap_or("").to_string();
            targets.push(target);
            rest = &after[end..];
        }
    }
    targets
}

/// The anchor mdBook (and GitHub) give a heading: its text lower-cased, spaces to `-`, every
/// character but letters, digits, `-` and `_` dropped; repeats get `-1`, `-2`, ….
fn anchors(text: &str) -> BTreeSet<String> {
    let (prose, _) = split(text);
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    let mut out = BTreeSet::new();
    for line in &prose {
        let t = line.trim_start();
        let hashes = t.chars().take_while(|&c| c == '#').count();
        if hashes == 0 || hashes > 6 || !t[hashes..].starts_with(' ') {
            continue;
        }
        // The heading's visible text: links as their text, no code or emphasis marks.
        let mut visible = String::new();
        let mut s = t[hashes..].trim();
        while let Some(i) = s.find("](") {
            let end = s[i..].find(')').map_or(s.len(), |e| i + e + 1);
            visible.push_str(&s[..i]);
            s = &s[end..];
        }
        visible.push_str(s);
        let mut id = String::new();
        for c in visible.chars() {
            if c.is_alphanumeric() || c == '_' || c == '-' {
                id.extend(c.to_lowercase());
            } else if c.is_whitespace() {
                id.push('-');
            }
        }
        let n = seen.entry(id.clone()).or_insert(0);
        out.insert(if *n == 0 { id.clone() } else { format!("{id}-{n}") });
        *n += 1;
    }
    out
}

#[test]
fn every_relative_link_and_anchor_resolves() {
    let docs = documents();
    let mut errors = Vec::new();
    let mut checked = 0;
    for (path, text) in &docs {
        let (prose, _) = split(text);
        for target in link_targets(&prose) {
            if target.is_empty() {
                errors.push(format!("{}: an empty link", path.display()));
                continue;
            }
            if target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            checked += 1;
            let (file, anchor) = match target.split_once('#') {
                Some((f, a)) => (f, Some(a)),
                None => (target.as_str(), None),
            };
            let dest = if file.is_empty() {
                path.clone()
            } else {
                path.parent().expect("folder").join(file)
            };
            if !dest.exists() {
                errors.push(format!("{}: {target}: no such file", path.display()));
                continue;
            }
            if let Some(anchor) = anchor {
                let dest_text = if dest.starts_with(root().join("docs/src")) {
                    expanded(&dest)
                } else {
                    read(&dest)
                };
                if !anchors(&dest_text).contains(anchor) {
                    errors
                        .push(format!("{}: {target}: no heading with that anchor", path.display()));
                }
            }
        }
    }
    assert!(errors.is_empty(), "broken links:\n{}", errors.join("\n"));
    assert!(checked > 100, "only {checked} links checked: is the link scanner broken?");
}

#[test]
fn every_chapter_is_in_the_summary() {
    let summary = read(&root().join("docs/src/SUMMARY.md"));
    let (prose, _) = split(&summary);
    let listed: BTreeSet<String> = link_targets(&prose).into_iter().collect();
    for chapter in chapters() {
        let name = chapter.file_name().expect("name").to_string_lossy().to_string();
        if name != "SUMMARY.md" {
            assert!(listed.contains(&name), "docs/src/{name} is not in SUMMARY.md");
        }
    }
}

#[test]
fn the_anchor_rule_is_mdbooks() {
    // Ids of mdBook 0.5 read off its output for these headings.
    let ids = anchors(
        "# Declared limits, joint ranges and C¹ motion\n## `ffsr plan`\n## Spatial `J_g` and κ\n## x\n## x\n",
    );
    for id in
        ["declared-limits-joint-ranges-and-c¹-motion", "ffsr-plan", "spatial-j_g-and-κ", "x", "x-1"]
    {
        assert!(ids.contains(id), "{id} not in {ids:?}");
    }
}

/// One documented command: its words, and the output lines it shows (console blocks).
struct DocCommand {
    file: String,
    line: String,
    shown: Vec<String>,
}

fn documented_commands() -> Vec<DocCommand> {
    let mut files = vec![root().join("README.md")];
    files.extend(chapters());
    let mut out = Vec::new();
    for path in files {
        let file = path.strip_prefix(root()).expect("in the repo").display().to_string();
        let (_, blocks) = split(&expanded(&path));
        for block in blocks {
            match block.info.as_str() {
                "sh" => {
                    for l in &block.lines {
                        let cmd = l.split(" #").next().expect("text").trim();
                        if cmd.starts_with("ffsr ") {
                            out.push(DocCommand {
                                file: file.clone(),
                                line: cmd.to_string(),
                                shown: Vec::new(),
                            });
                        }
                    }
                }
                "console" => {
                    // Output lines belong to the `$ ffsr …` line above them.
                    let mut current = false;
                    for l in &block.lines {
                        if let Some(cmd) = l.strip_prefix("$ ") {
                            current = cmd.trim().starts_with("ffsr ");
                            if current {
                                let line = cmd.trim().to_string();
                                out.push(DocCommand {
                                    file: file.clone(),
                                    line,
                                    shown: Vec::new(),
                                });
                            }
                        } else if current {
                            out.last_mut().expect("a command").shown.push(l.trim_end().to_string());
                        }
                    }
                }
                _ => {}
            }
        }
    }
    out
}

/// Runs a command in `dir`, killing it after the timeout: (exit code, stdout, stderr).
fn run(args: &[String], dir: &Path) -> (Option<i32>, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ffsr"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the ffsr binary runs");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            break;
        }
        if start.elapsed() > COMMAND_TIMEOUT {
            child.kill().expect("kill");
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().expect("output");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The lines a console block shows, in order, among the output's lines (`…` for any lines
/// between).
fn check_shown(c: &DocCommand, stdout: &str, failures: &mut Vec<String>) {
    let lines: Vec<&str> = stdout.lines().map(str::trim_end).collect();
    let mut at = 0;
    for shown in c.shown.iter().filter(|s| s.trim() != "…" && !s.trim().is_empty()) {
        match lines[at..].iter().position(|l| l == shown) {
            Some(k) => at += k + 1,
            None => {
                failures.push(format!(
                    "{}: `{}` did not print, in order:\n  {shown}\noutput:\n{stdout}",
                    c.file, c.line
                ));
                return;
            }
        }
    }
}

#[test]
fn the_documented_commands_run() {
    let commands = documented_commands();
    assert!(commands.len() >= 30, "only {} commands found: is the scanner broken?", commands.len());
    for (skipped, why) in NOT_RUN {
        assert!(
            commands.iter().any(|c| c.line == *skipped),
            "NOT_RUN lists `{skipped}` ({why}), which no doc shows any more"
        );
    }
    let mut failures = Vec::new();
    // A command shown in several places runs once; each place's shown lines are checked.
    let mut outputs: BTreeMap<String, String> = BTreeMap::new();
    for c in commands.iter().filter(|c| !NOT_RUN.iter().any(|(s, _)| *s == c.line)) {
        assert!(
            !c.line.contains(['[', '|', '"', '\'', '<', '>'])
                && !c.line.contains("FILE")
                && !c.line.contains("DIR"),
            "{}: `{}` is a synopsis or needs a shell: put it in a ```text block",
            c.file,
            c.line
        );
        if let Some(stdout) = outputs.get(&c.line) {
            check_shown(c, stdout, &mut failures);
            continue;
        }
        let dir = tempfile::tempdir().expect("temp dir");
        // Files the docs name relative to the repository root are taken from there.
        let args: Vec<String> = c
            .line
            .split_whitespace()
            .skip(1)
            .map(|a| {
                let p = root().join(a);
                if !a.starts_with('-') && a.contains('/') && p.exists() {
                    p.display().to_string()
                } else {
                    a.to_string()
                }
            })
            .collect();
        let start = Instant::now();
        let (code, stdout, stderr) = run(&args, dir.path());
        let took = start.elapsed();
        if code != Some(0) {
            failures.push(format!("{}: `{}` exited {code:?}: {}", c.file, c.line, stderr.trim()));
            continue;
        }
        check_shown(c, &stdout, &mut failures);
        eprintln!("{:>6.2} s  {}", took.as_secs_f64(), c.line);
        outputs.insert(c.line.clone(), stdout);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn the_readme_is_a_front_page() {
    let readme = read(&root().join("README.md"));
    let n = readme.lines().count();
    assert!(n <= 250, "README.md has {n} lines (a front page has at most 250)");
    let (_, blocks) = split(&readme);
    let first = blocks.iter().find(|b| b.info == "sh").expect("a sh block");
    let commands: Vec<&str> =
        first.lines.iter().map(|l| l.split(" #").next().expect("text").trim()).collect();
    assert_eq!(blocks[0].info, "sh", "the quick start is the README's first code block");
    assert_eq!(commands, ["cargo run --release -- demo", "cargo test --workspace"]);

    // One row of the command table per subcommand of `ffsr --help`.
    let (code, help, _) = run(&["--help".to_string()], &root());
    assert_eq!(code, Some(0));
    let subcommands: Vec<&str> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|&c| c != "help")
        .collect();
    assert!(subcommands.len() >= 10, "{subcommands:?}");
    let cli = read(&root().join("docs/src/cli.md"));
    for sub in &subcommands {
        assert!(
            readme.contains(&format!("| [`{sub}`](docs/src/cli.md#ffsr-{sub}) |")),
            "README: no row for `{sub}`"
        );
        assert!(
            cli.contains(&format!("\n## `ffsr {sub}`\n")),
            "cli.md: no section for `ffsr {sub}`"
        );
    }

    // The library example is a compiled example of the crate.
    let rust = blocks.iter().find(|b| b.info == "rust").expect("a rust block");
    let example = read(&root().join("crates/ffsr/examples/quick_start.rs"));
    assert!(
        example.contains(&rust.lines.join("\n")),
        "the README's Rust example differs from examples/quick_start.rs"
    );

    // The Python example calls only what the package defines.
    let python = blocks.iter().find(|b| b.info == "python").expect("a python block");
    let stubs = read(&root().join("python/ffsr/_ffsr.pyi"));
    for line in &python.lines {
        let code = line.split('#').next().expect("text");
        let mut rest = code;
        while let Some(i) = rest.find("ffsr.") {
            let name: String =
                rest[i + 5..].chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            assert!(
                stubs.contains(&format!("def {name}(")) || stubs.contains(&format!("class {name}")),
                "README's Python example uses ffsr.{name}, which python/ffsr/_ffsr.pyi does not define"
            );
            rest = &rest[i + 5..];
        }
    }
}
