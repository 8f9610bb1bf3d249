//! Hardening (issue 11, part A): one regression test per class of the bad-input campaign —
//! bounded work, divergence, output replacement, whole output sets, stdout errors, extreme
//! values, input files — and a property test over the command-line argument space.

use super::common::{BIN, ffsr_within, short_scenario};
use proptest::prelude::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn run_in(cwd: Option<&Path>, args: &[&str], limit: Duration) -> Output {
    ffsr_within(args, cwd, None, limit)
}

fn run(args: &[&str]) -> Output {
    run_in(None, args, Duration::from_secs(120))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit 2 with `error: …` containing every one of `parts`, no panic.
fn rejects(args: &[&str], parts: &[&str]) {
    let o = run_in(None, args, Duration::from_secs(30));
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "ffsr {args:?}: {e}");
    assert!(e.starts_with("error: ") && !e.contains("panicked"), "ffsr {args:?}: {e}");
    for p in parts {
        assert!(e.contains(p), "ffsr {args:?}: '{p}' not in: {e}");
    }
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

const PAPER_SCENARIO: &str = include_str!("../../examples/paper.toml");

fn scenario_with(from: &str, to: &str) -> String {
    assert!(PAPER_SCENARIO.contains(from), "{from}");
    PAPER_SCENARIO.replacen(from, to, 1)
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn no_temporaries(dir: &Path) {
    let left: Vec<String> = names(dir).into_iter().filter(|n| n.starts_with(".ffsr-")).collect();
    assert!(left.is_empty(), "temporary files left in {}: {left:?}", dir.display());
}

// 1. Unbounded work: every size is checked up front against its budget.
#[test]
fn sizes_are_checked_against_the_work_budget() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    rejects(&["surface", "--step", "1e-6", "--out", out], &["--step", "[0.01, 180]", "budget"]);
    rejects(&["surface", "--step", "1e-300", "--out", out], &["--step", "got 1e-300"]);
    rejects(&["plan", "--step", "1e-8", "--out", out], &["--step", "at most 200000"]);
    rejects(
        &["best-attitude", "--pose", "0,10,2", "--grid-step", "1e-7"],
        &["--grid-step", "[0.001, 45]"],
    );
    rejects(
        &["best-attitude", "--pose", "0,10,2", "--curve", out, "--curve-step", "1e-9"],
        &["--curve-step", "[0.001, 360]"],
    );
    rejects(
        &["no-qsm-region", "--out", out, "--attitude-step", "0.01", "--circle-step", "0.01"],
        &["--attitude-step", "--circle-step", "at most 1000000"],
    );
    let cases = [
        ("# harmonics = 3", "harmonics = 100000", "method.harmonics must be in [1, 32]"),
        ("duration = 15.0 }\nx", "duration = 1e9 }\nx", "at most 200000"),
        ("max_joint_rate_deg_s = 50.0", "max_joint_rate_deg_s = 1e-9", "max_joint_rate"),
        ("max_reconfigurations = 20", "max_reconfigurations = 1000000000", "[1, 1000]"),
        ("grid_step_deg = 1.0", "grid_step_deg = 1e-9", "method.grid_step"),
    ];
    for (i, (from, to, msg)) in cases.into_iter().enumerate() {
        let mut text = scenario_with(from, to);
        if from.starts_with("duration") {
            text = text.replace("duration = 15.0", "duration = 1e9");
        }
        let f = write(dir.path(), &format!("s{i}.toml"), &text);
        rejects(&["plan", "--scenario", &f, "--out", out], &[msg]);
        rejects(&["demo", "--scenario", &f, "--out", out], &[msg]);
    }
    assert!(!Path::new(out).exists(), "nothing written for rejected input");
    no_temporaries(dir.path());
}

// 2. Divergence is a stop with a reason, and the figures stay small.
#[test]
fn divergence_stops_with_a_reason_and_bounded_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("d");
    let o = run(&[
        "plan",
        "--method",
        "dls",
        "--integrator",
        "euler",
        "--step",
        "0.5",
        "--out",
        out.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(s["completed"], false);
    let reason = s["stop_reason"].as_str().unwrap();
    assert!(reason.contains("diverged") && reason.contains("smaller step"), "{reason}");
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    for line in csv.lines().skip(1) {
        for v in line.split(',').skip(3).take(4) {
            let a: f64 = v.parse().unwrap();
            assert!(a.abs() < 1e4, "angle {a}° in {line}");
        }
    }
    for f in ["joints.svg", "joints.png", "kappa.svg"] {
        let len = std::fs::metadata(out.join(f)).unwrap().len();
        assert!(len < 3_000_000, "{f}: {len} bytes");
    }
}

// 3. Outputs never replace what is not a regular file; temporary names are short.
#[test]
fn outputs_refuse_non_regular_targets() {
    rejects(
        &["best-attitude", "--pose", "0,10,2", "--curve", "/dev/null"],
        &["--curve", "/dev/null", "not a regular file"],
    );
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::metadata("/dev/null").unwrap().file_type().is_char_device());

    let dir = tempfile::tempdir().unwrap();
    // A planted symbolic link is not followed or replaced.
    let link = dir.path().join("k.csv");
    let victim = dir.path().join("victim");
    std::fs::write(&victim, "keep").unwrap();
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    rejects(
        &["best-attitude", "--pose", "0,10,2", "--curve", link.to_str().unwrap()],
        &["symbolic link"],
    );
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
    // A folder as --out of a file, a file as --out of a folder.
    rejects(
        &["best-attitude", "--pose", "0,10,2", "--curve", dir.path().to_str().unwrap()],
        &["--curve"],
    );
    rejects(&["surface", "--out", victim.to_str().unwrap()], &["--out", "not a folder"]);
    // A legal 255-byte name works (the temporary name does not grow with it).
    let long = dir.path().join(format!("{}.csv", "c".repeat(251)));
    let o = run(&["best-attitude", "--pose", "0,10,2", "--curve", long.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(long.is_file());
    no_temporaries(dir.path());
}

/// Every file under `dir` (recursively, by path relative to `dir`) with its bytes.
fn contents(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, into: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, into);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                into.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut files = BTreeMap::new();
    walk(dir, dir, &mut files);
    files
}

/// Runs `ffsr ARGS --out OUT`, sends SIGINT after `delay` (measured from the start, or from the
/// moment the run's temporary folder appears beside OUT if `after_start`), and checks what an
/// interrupt at any moment must leave: no temporary beside OUT, and OUT either as `before` byte
/// for byte (absent for `None`) or a whole new output (the marker, and the summary's files).
/// The exit is 130, a success (the run ended first) or death by SIGINT (the signal came
/// before the handler was installed, so before any file). Returns the new contents of OUT.
fn interrupt_at(
    args: &[&str],
    out: &Path,
    delay: Duration,
    after_start: bool,
    before: Option<&BTreeMap<String, Vec<u8>>>,
) -> Option<BTreeMap<String, Vec<u8>>> {
    use std::os::unix::process::ExitStatusExt;
    let dir = out.parent().unwrap();
    let mut child = Command::new(BIN)
        .args(args)
        .args(["--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while after_start
        && !names(dir).iter().any(|n| n.starts_with(".ffsr-"))
        && start.elapsed() < Duration::from_secs(30)
    {
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(delay);
    // SAFETY: sending a signal to our own child process.
    unsafe {
        libc::kill(child.id() as i32, libc::SIGINT);
    }
    let status = child.wait().unwrap();
    let what = format!("ffsr {args:?} interrupted after {delay:?}: {status:?}");
    assert!(
        status.code() == Some(130) || status.success() || status.signal() == Some(libc::SIGINT),
        "{what}"
    );
    no_temporaries(dir);
    if !out.exists() {
        assert!(before.is_none(), "{what}: the previous output is gone");
        return None;
    }
    let now = contents(out);
    if before != Some(&now) {
        // Not the previous output: then the whole new one.
        assert!(now.contains_key(".ffsr-output"), "{what}: {:?}", now.keys());
        let summary: Value = serde_json::from_slice(&now["summary.json"]).unwrap();
        for f in summary["files"].as_array().unwrap() {
            let f = f.as_str().unwrap();
            assert!(f.contains("NNNN") || now.contains_key(f), "{what}: {f} missing");
        }
    }
    Some(now)
}

#[test]
fn an_interrupted_run_leaves_no_temporaries() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    // Well into the report (its temporary folder exists): no report, or the whole report.
    let left = interrupt_at(&["demo"], &out, Duration::from_millis(300), true, None);
    assert!(left.is_none_or(|f| f.contains_key("index.html")));
}

#[test]
fn interrupts_at_any_moment_leave_the_previous_or_the_whole_output() {
    // A quick plan and a quick study, interrupted from before the start to about their end:
    // while the temporary folder is created, filled (subfolders, many files) and swapped in.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plan");
    let plan = ["plan", "--method", "qsm", "--step", "0.01"];
    let o = run(&[&plan[..], &["--out", out.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let mut before = Some(contents(&out));
    for ms in [0, 5, 15, 30, 50, 75, 100, 140] {
        before = interrupt_at(&plan, &out, Duration::from_millis(ms), false, before.as_ref());
    }
    let out = dir.path().join("study");
    let study = ["study", "--cases", "10", "--methods", "none,dls"];
    let mut before = None;
    for ms in [0, 10, 25, 45, 70, 100] {
        before = interrupt_at(&study, &out, Duration::from_millis(ms), false, before.as_ref());
    }
}

// 4. Output sets: all or nothing, exactly this run's files.
#[test]
fn output_folders_are_replaced_whole() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plan");
    let o = out.to_str().unwrap();
    let dls = run(&["plan", "--method", "dls", "--step", "0.01", "--out", o]);
    assert!(dls.status.success(), "{}", stderr(&dls));
    assert!(out.join("damping.svg").exists());
    let qsm = run(&["plan", "--method", "qsm", "--step", "0.01", "--out", o]);
    assert!(qsm.status.success(), "{}", stderr(&qsm));
    let files = names(&out);
    assert!(!files.iter().any(|f| f.starts_with("damping")), "dls's files left: {files:?}");
    let summary: Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let mut listed: Vec<String> = summary["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .chain([".ffsr-output".to_string()])
        .collect();
    listed.sort();
    assert_eq!(files, listed, "exactly this run's files");

    // A run that fails midway leaves the previous output byte for byte.
    let before: Vec<(String, Vec<u8>)> =
        files.iter().map(|f| (f.clone(), std::fs::read(out.join(f)).unwrap())).collect();
    let singular = write(
        dir.path(),
        "singular.toml",
        &scenario_with("joints_deg = [-35.0, 27.0, -5.0]", "joints_deg = [0.0, 0.0, 10.0]"),
    );
    rejects(&["plan", "--scenario", &singular, "--out", o], &["singular"]);
    for (f, bytes) in &before {
        assert_eq!(&std::fs::read(out.join(f)).unwrap(), bytes, "{f} changed");
    }
    assert_eq!(names(&out), files);

    // A folder of other files is never replaced.
    let mine = dir.path().join("mine");
    std::fs::create_dir(&mine).unwrap();
    std::fs::write(mine.join("thesis.tex"), "keep").unwrap();
    rejects(&["surface", "--out", mine.to_str().unwrap()], &["not written by ffsr"]);
    assert_eq!(names(&mine), ["thesis.tex"]);
    no_temporaries(dir.path());
}

#[test]
fn concurrent_runs_into_one_folder_do_not_mix() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p");
    let o = out.to_str().unwrap().to_string();
    let spawn = |m: &str| {
        Command::new(BIN)
            .args(["plan", "--method", m, "--step", "0.01", "--out", &o])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn("dls"), spawn("none"));
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    assert!(a.status.success() || b.status.success(), "{} {}", stderr(&a), stderr(&b));
    let summary: Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let has_damping = out.join("damping.svg").exists();
    assert_eq!(summary["method"] == "dls", has_damping, "files of two runs mixed");
    no_temporaries(dir.path());
}

// 5. A failed write of stdout is an error, exit 2, in every command.
#[test]
fn a_failed_stdout_write_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let (s, r, p, d) = (out("s"), out("r"), out("p"), out("d"));
    // demo writes its summary to stdout after the whole report: the short scenario.
    let short = short_scenario();
    let commands: Vec<Vec<&str>> = vec![
        vec!["eval"],
        vec!["eval", "--format", "json"],
        vec!["ik", "--pose", "0,10,2", "--base-attitude", "10"],
        vec!["best-attitude", "--pose", "0,10,2"],
        vec!["no-qsm-region", "--pose", "0,10,2"],
        vec!["no-qsm-region", "--out", &r],
        vec!["surface", "--step", "30", "--out", &s],
        vec!["plan", "--step", "0.05", "--method", "none", "--out", &p],
        vec!["demo", "--scenario", &short, "--out", &d],
        vec!["--help"],
        vec!["plan", "--help"],
        vec!["--version"],
    ];
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    for args in commands {
        let o = Command::new(BIN)
            .args(&args)
            .stdout(full.try_clone().unwrap())
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "ffsr {args:?}: {e}");
        assert!(e.contains("error: cannot write to standard output"), "ffsr {args:?}: {e}");
        assert!(!e.contains("panicked"), "{e}");
    }
}

// 6. Extreme but finite values: range errors, never `null` numbers.
#[test]
fn extreme_values_are_range_errors_not_nulls() {
    let dir = tempfile::tempdir().unwrap();
    let robot = |length: &str, mass: &str| {
        format!(
            "[base]\nmass = {mass}\ninertia = 62.5\njoint_offset = 0.5\n\
             [[link]]\nmass = 100.0\ninertia = 200.0\nlength = {length}\ncom = 0.5\n\
             [[link]]\nmass = 120.0\ninertia = 360.0\nlength = 6.0\ncom = 0.5\n\
             [[link]]\nmass = 150.0\ninertia = 612.5\nlength = 7.0\ncom = 0.5\n"
        )
    };
    let huge = write(dir.path(), "huge.toml", &robot("1e308", "500.0"));
    rejects(&["eval", "--robot", &huge], &["link[1].length must be in [1e-6, 1e4] m, got 1e308"]);
    rejects(&["surface", "--robot", &huge, "--out", "/tmp/never"], &["link[1].length"]);
    let tiny = write(dir.path(), "tiny.toml", &robot("5.0", "1e-300"));
    rejects(&["eval", "--robot", &tiny], &["base.mass must be in [1e-9, 1e9] kg, got 1e-300"]);
    rejects(&["no-qsm-region", "--pose", "0,1e308,0"], &["--pose", "x", "[-1e6, 1e6] m"]);
    rejects(&["ik", "--pose", "0,10,2", "--base-attitude", "1e300"], &["--base-attitude"]);
    rejects(&["eval", "--joints", "1e300,0,0"], &["--joints", "angle 1"]);
    rejects(&["plan", "--feedback-gain", "1e300", "--out", "/tmp/never"], &["--feedback-gain"]);
    // At the corners of the accepted ranges every number is finite: no `null` on stdout.
    let corner = write(dir.path(), "corner.toml", &robot("1e4", "1e9"));
    for args in [
        vec!["eval", "--robot", &corner, "--format", "json"],
        vec!["eval", "--robot", &corner, "--joints", "1e6,-1e6,1e6", "--format", "json"],
        vec!["no-qsm-region", "--robot", &corner, "--pose", "0,1e4,0", "--format", "json"],
        vec!["no-qsm-region", "--pose", "1e6,-1e6,1e6", "--format", "json"],
        vec!["ik", "--pose", "1e6,1e6,-1e6", "--base-attitude", "-1e6", "--format", "json"],
    ] {
        let o = run(&args);
        assert!(o.status.success(), "ffsr {args:?}: {}", stderr(&o));
        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_numbers_not_null(&v, &args);
    }
}

/// Keys whose `null` means "absent" (documented), not a number that overflowed: among them
/// the limits a scenario does not declare (`settings.limits`).
const OPTIONAL: [&str; 18] = [
    "robot",
    "stop_class",
    "preparatory_reconfiguration",
    "surface",
    "unique_base_attitude_deg",
    "nearest_surface",
    "reason",
    "det",
    "kappa",
    "singular_at",
    "stop_reason",
    "first_below_threshold",
    "threshold",
    "joint_accel_deg_s2",
    "joint_torque_nm",
    "base_rate_deg_s",
    "excursion_m",
    "excursion_deg",
];

/// Arrays whose `null` elements mean "absent": a joint without a declared range.
const OPTIONAL_ELEMENTS: [&str; 1] = ["angle_range_deg"];

fn assert_numbers_not_null(v: &Value, args: &[&str]) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                if x.is_null() {
                    assert!(OPTIONAL.contains(&k.as_str()), "ffsr {args:?}: {k} is null");
                }
                match x {
                    Value::Array(a) if OPTIONAL_ELEMENTS.contains(&k.as_str()) => {
                        a.iter().for_each(|e| assert_numbers_not_null(e, args));
                    }
                    _ => assert_numbers_not_null(x, args),
                }
            }
        }
        Value::Array(a) => {
            for x in a {
                assert!(!x.is_null(), "ffsr {args:?}: null in an array");
                assert_numbers_not_null(x, args);
            }
        }
        _ => {}
    }
}

// 7. Inputs: regular files only, a size cap, built-in names a stray file cannot break, and
// negative numbers reach the range checks.
#[test]
fn input_files_are_regular_and_small() {
    rejects(&["eval", "--robot", "/dev/zero"], &["/dev/zero", "not a regular file"]);
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    rejects(&["eval", "--robot", fifo.to_str().unwrap()], &["not a regular file"]);
    rejects(
        &["plan", "--scenario", fifo.to_str().unwrap(), "--out", "/tmp/never"],
        &["not a regular file"],
    );
    rejects(&["eval", "--robot", dir.path().to_str().unwrap()], &["not a regular file"]);
    let big = write(dir.path(), "big.toml", &format!("# {}\n", "x".repeat(2 << 20)));
    rejects(&["eval", "--robot", &big], &["at most 1048576"]);
    rejects(&["demo", "--scenario", &big, "--out", "/tmp/never"], &["at most 1048576"]);
}

#[test]
fn built_in_names_ignore_stray_files_named_paper() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    std::fs::create_dir(cwd.join("paper")).unwrap();
    let t = Duration::from_secs(120);
    let o = run_in(Some(cwd), &["eval", "--robot", "paper", "--format", "json"], t);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run_in(Some(cwd), &["plan", "--step", "0.05", "--method", "none", "--out", "p"], t);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::remove_dir(cwd.join("paper")).unwrap();
    std::fs::write(cwd.join("paper"), "not a robot").unwrap();
    let o = run_in(Some(cwd), &["eval", "--robot", "paper"], t);
    assert!(o.status.success(), "{}", stderr(&o));
    // The file itself is `./paper`.
    let o = run_in(Some(cwd), &["eval", "--robot", "./paper"], t);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("invalid robot file ./paper"), "{}", stderr(&o));
}

#[test]
fn negative_numbers_get_the_range_message() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let o = out.to_str().unwrap();
    for (args, flag) in [
        (vec!["best-attitude", "--pose", "0,10,2", "--grid-step", "-1"], "--grid-step"),
        (
            vec!["best-attitude", "--pose", "0,10,2", "--curve", o, "--curve-step", "-1"],
            "--curve-step",
        ),
        (vec!["no-qsm-region", "--out", o, "--attitude-step", "-5"], "--attitude-step"),
        (vec!["no-qsm-region", "--out", o, "--circle-step", "-5"], "--circle-step"),
        (vec!["surface", "--step", "-2", "--out", o], "--step"),
        (vec!["plan", "--step", "-0.01", "--out", o], "--step"),
        (vec!["plan", "--feedback-gain", "-1", "--out", o], "--feedback-gain"),
    ] {
        rejects(&args, &[flag, "must be"]);
    }
    // Negative angles are ordinary values.
    let ok = run(&["eval", "--base-attitude", "-18", "--joints", "-35,-27,-5"]);
    assert!(ok.status.success(), "{}", stderr(&ok));
}

// 8. The command-line argument space: whatever the arguments, exit 0 or 2 (clap's usage
// errors are 2 as well), never a panic, within a bounded time, and no `null` number.

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e308".to_string()),
        Just("-1e-300".to_string()),
        Just("1e-7".to_string()),
        Just("abc".to_string()),
        Just(String::new()),
        (-400.0f64..400.0).prop_map(|v| format!("{v}")),
        (1.0f64..90.0).prop_map(|v| format!("{v}")),
    ]
}

fn triple() -> impl Strategy<Value = String> {
    prop_oneof![
        (number(), number(), number()).prop_map(|(a, b, c)| format!("{a},{b},{c}")),
        (-30.0f64..30.0, -15.0f64..15.0, -15.0f64..15.0)
            .prop_map(|(a, b, c)| format!("{a},{b},{c}")),
        number(),
        Just("1,2".to_string()),
    ]
}

fn flag_value() -> impl Strategy<Value = Vec<String>> {
    let flag = prop_oneof![
        Just("--step"),
        Just("--grid-step"),
        Just("--curve-step"),
        Just("--attitude-step"),
        Just("--circle-step"),
        Just("--base-attitude"),
        Just("--current-base-attitude"),
        Just("--feedback-gain"),
    ];
    let triple_flag = prop_oneof![Just("--pose"), Just("--joints"), Just("--current-joints")];
    prop_oneof![
        (flag, number()).prop_map(|(f, v)| vec![f.to_string(), v]),
        (triple_flag, triple()).prop_map(|(f, v)| vec![f.to_string(), v]),
        prop_oneof![Just("--robot"), Just("--scenario")].prop_flat_map(|f| {
            prop_oneof![
                Just("paper"),
                Just("/dev/zero"),
                Just("/dev/null"),
                Just("/nonexistent"),
                Just("."),
                Just("")
            ]
            .prop_map(move |v| vec![f.to_string(), v.to_string()])
        }),
        prop_oneof![Just("none"), Just("dls"), Just("qsm"), Just("magic")]
            .prop_map(|m| vec!["--method".to_string(), m.to_string()]),
        prop_oneof![Just("text"), Just("json")]
            .prop_map(|f| vec!["--format".to_string(), f.to_string()]),
        Just(vec!["--integrator".to_string(), "euler".to_string()]),
        Just(vec!["--bogus".to_string()]),
    ]
}

fn command_line() -> impl Strategy<Value = Vec<String>> {
    let sub = prop_oneof![
        Just("eval"),
        Just("ik"),
        Just("best-attitude"),
        Just("no-qsm-region"),
        Just("surface"),
        Just("plan"),
    ];
    (sub, prop::collection::vec(flag_value(), 0..5), any::<bool>()).prop_map(|(s, flags, out)| {
        let mut v = vec![s.to_string()];
        for f in flags {
            v.extend(f);
        }
        if out {
            v.push("--out".to_string());
            v.push("OUT".to_string());
        }
        v
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn any_command_line_exits_0_or_2_without_panic(args in command_line()) {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let args: Vec<String> = args
            .into_iter()
            .map(|a| if a == "OUT" { out.to_str().unwrap().to_string() } else { a })
            .collect();
        // Plans at a fine step are legal but slow in a debug build: keep cases fast by
        // giving `plan` a coarse default step unless the case sets one.
        let mut args = args;
        if args[0] == "plan" && !args.iter().any(|a| a == "--step") {
            args.extend(["--step".to_string(), "0.05".to_string()]);
        }
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = run_in(None, &refs, Duration::from_secs(120));
        let e = stderr(&o);
        prop_assert!(matches!(o.status.code(), Some(0) | Some(2)), "ffsr {:?}: {:?} {}", refs, o.status, e);
        prop_assert!(!e.contains("panicked"), "ffsr {:?}: {}", refs, e);
        if o.status.success()
            && refs.contains(&"json")
            && let Ok(v) = serde_json::from_slice::<Value>(&o.stdout)
        {
            assert_numbers_not_null(&v, &refs);
        }
        no_temporaries(dir.path());
    }
}

// Found by the `plan` fuzz target: a path far too fast for `none` with a huge blow-up rate
// overflowed the state in one step and recorded ±inf/NaN. Now the blow-up rate is bounded
// and a step that overflows is never recorded.
#[test]
fn plans_never_record_non_finite_numbers() {
    use ffsr::path::{DesiredPath, Trapezoid};
    use ffsr::planner::{MAX_BLOWUP_RATE_DEG_S, Method, NoneOptions, Scenario};
    let mut s = Scenario::paper("none").unwrap();
    let start = s.robot.pose(&s.initial);
    let t = |rate: f64| Trapezoid { rate, ramp: 0.0, duration: 1.0 };
    // 1e6 turns per 10 ms step: every sampled desired pose is the reachable start pose.
    let turns = std::f64::consts::TAU * 1e6 / 0.01;
    s.path = DesiredPath::trapezoid(start, [t(turns), t(0.0), t(0.0)]).unwrap();
    s.options.step = 0.01;
    s.options.integrator = ffsr::planner::Integrator::Euler;
    s.method = Method::None(NoneOptions { kappa_floor: 1e-3, blowup_rate: 1e12 });
    let e = s.run().unwrap_err();
    assert!(e.to_string().contains("blowup_rate must be at most 1e8"), "{e}");
    for method in [
        Method::None(NoneOptions {
            kappa_floor: 1e-3,
            blowup_rate: MAX_BLOWUP_RATE_DEG_S.to_radians(),
        }),
        Method::paper("dls").unwrap(),
        Method::paper("qsm").unwrap(),
    ] {
        let is_none = method.name() == "none";
        s.method = method;
        let result = s.run();
        // `none` stops at its blow-up at once; the others stop (or fail) with a reason.
        assert!(result.is_ok() || !is_none, "{result:?}");
        if let Ok(plan) = result {
            assert!(!plan.completed() && plan.stop_reason().is_some());
            for r in &plan.records {
                let all = [r.t, r.base_attitude, r.kappa, r.pose.x, r.pose.y, r.pose.attitude];
                assert!(all.iter().all(|v| v.is_finite()), "{r:?}");
                assert!(r.joints.iter().chain(&r.rates).all(|v| v.is_finite()), "{r:?}");
            }
        }
    }
}
