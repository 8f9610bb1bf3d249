//! Helpers shared by the CLI test modules: running the binary, reading its JSON and CSV
//! output, relative deviations, example and data paths, the short demo scenario and the one
//! shared `ffsr demo` report of the test binary.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The `ffsr` binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_ffsr");

/// Runs `ffsr ARGS` in `cwd` (the test's own when `None`) with stdin empty and stdout to
/// `stdout` (piped when `None`); the test fails if it has not finished within `limit` (a hang
/// is a defect, not a slow run).
pub fn ffsr_within(
    args: &[&str],
    cwd: Option<&Path>,
    stdout: Option<Stdio>,
    limit: Duration,
) -> Output {
    let mut cmd = Command::new(BIN);
    cmd.args(args)
        .stdin(Stdio::null())
        .stdout(stdout.unwrap_or_else(Stdio::piped))
        .stderr(Stdio::piped());
    if let Some(d) = cwd {
        cmd.current_dir(d);
    }
    let mut child = cmd.spawn().expect("the binary runs");
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("ffsr {args:?} did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Runs `ffsr ARGS` and returns its output (any exit status).
pub fn ffsr(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("the ffsr binary runs")
}

/// Runs `ffsr ARGS`, requires success and returns stdout parsed as JSON.
pub fn json(args: &[&str]) -> Value {
    let o = ffsr(args);
    assert!(o.status.success(), "ffsr {args:?} failed: {}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("JSON on stdout")
}

/// Runs `ffsr ARGS` and requires exit code 2 with `needle` in the message on stderr, no panic.
pub fn fails_with(args: &[&str], needle: &str) {
    let o = ffsr(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "ffsr {args:?}: {err}");
    assert!(err.contains(needle), "ffsr {args:?}: expected '{needle}' in: {err}");
    assert!(!err.contains("panicked"), "ffsr {args:?}: {err}");
}

/// A JSON number (fails on anything else, `null` included).
pub fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// A JSON array of numbers.
pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap_or_else(|| panic!("not an array: {v}")).iter().map(num).collect()
}

/// A JSON file.
pub fn read_json(p: &Path) -> Value {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Relative deviation `|got − want| / |want|`.
pub fn rel(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}

/// A CSV with quoted fields (a quote inside one doubled), as rows of fields.
pub fn parse_csv(text: &str) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    for line in text.lines() {
        let mut fields = Vec::new();
        let mut cur = String::new();
        let mut quoted = false;
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match (c, quoted) {
                ('"', true) if chars.peek() == Some(&'"') => {
                    cur.push('"');
                    chars.next();
                }
                ('"', _) => quoted = !quoted,
                (',', false) => fields.push(std::mem::take(&mut cur)),
                _ => cur.push(c),
            }
        }
        fields.push(cur);
        rows.push(fields);
    }
    rows
}

/// A CSV file as its header and rows of fields.
pub struct Csv {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    /// The CSV file at `path`; every row has the header's width.
    pub fn read(path: &Path) -> Csv {
        let text =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut table = parse_csv(&text).into_iter();
        let header = table.next().expect("a header line");
        let rows: Vec<Vec<String>> = table.collect();
        for r in &rows {
            assert_eq!(r.len(), header.len(), "{}: {r:?}", path.display());
        }
        Csv { header, rows }
    }

    /// `trajectory.csv` of a plan's output folder.
    pub fn trajectory(dir: &Path) -> Csv {
        Csv::read(&dir.join("trajectory.csv"))
    }

    /// The index of column `name`.
    pub fn col(&self, name: &str) -> usize {
        self.header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"))
    }

    /// Row `row` of column `name` as a number.
    pub fn num(&self, row: usize, name: &str) -> f64 {
        let f = &self.rows[row][self.col(name)];
        f.parse().unwrap_or_else(|_| panic!("{name} = '{f}' is not a number"))
    }

    /// Column `name` as numbers.
    pub fn nums(&self, name: &str) -> Vec<f64> {
        (0..self.rows.len()).map(|r| self.num(r, name)).collect()
    }

    /// Row `row` of the `phase` column.
    pub fn phase(&self, row: usize) -> &str {
        &self.rows[row][self.col("phase")]
    }
}

/// The path of `examples/<name>`.
pub fn example(name: &str) -> String {
    format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// The path of `tests/data/<name>`.
pub fn data(name: &str) -> String {
    format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// `tests/data/short.toml`: the paper scenario on a short path at a coarse step, for the
/// tests of `ffsr demo` and `ffsr plan` whose assertions hold on any scenario (file sets,
/// error handling, report structure), so they need not run the whole paper study.
pub fn short_scenario() -> String {
    data("short.toml")
}

/// The output folder of one `ffsr demo` (the built-in paper scenario), run once per test
/// binary for every test that reads the full report.
pub fn demo_report() -> &'static Path {
    static REPORT: OnceLock<PathBuf> = OnceLock::new();
    REPORT.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-demo-report");
        let _ = std::fs::remove_dir_all(&dir);
        let r = ffsr(&["demo", "--out", dir.to_str().unwrap()]);
        assert!(r.status.success(), "ffsr demo failed: {}", String::from_utf8_lossy(&r.stderr));
        // Not a terminal: the summary only, no progress bar.
        let text = String::from_utf8(r.stdout).unwrap();
        assert!(text.contains("report:") && text.lines().count() < 12, "{text}");
        assert!(text.lines().any(|l| l.starts_with("qsm-smooth")), "{text}");
        assert!(!text.contains('\r'));
        dir
    })
}

/// Every file of a folder and its subfolders (a study's, a plan's), relative path → bytes.
pub fn tree(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}
