//! Hardening of the URDF, base-motion, export, study and tradeoff surfaces: one regression test
//! per class of hostile input (parser budgets, the link/joint tree, the file rules of every
//! input file, work budgets, a full stdout, well-formed exported XML, typed integer flags,
//! messages that name the element and the file). Every run is bounded in time: a refusal must
//! come up front, not after unbounded work.

use super::common::ffsr_within;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::Duration;
const UR5: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/ur5_on_satellite.urdf");
const PLANAR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/paper_planar.urdf");
const LOOP_CSV: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/ur5_joint_loop.csv");

fn run_with(args: &[&str], stdout: Option<Stdio>, limit: Duration) -> Output {
    ffsr_within(args, None, stdout, limit)
}

fn run(args: &[&str]) -> Output {
    run_with(args, None, Duration::from_secs(60))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `ffsr ARGS` exits with 2, no panic, and stderr holds every `want`.
fn rejects(args: &[&str], want: &[&str]) -> String {
    let o = run(args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
    assert!(e.starts_with("error: ") && !e.contains("panicked"), "{args:?}: {e}");
    for w in want {
        assert!(e.contains(w), "{args:?}: want {w:?} in {e}");
    }
    e
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn link(name: &str, mass: f64) -> String {
    format!(
        "<link name=\"{name}\"><inertial><mass value=\"{mass}\"/><inertia ixx=\"1\" ixy=\"0\" \
         ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n"
    )
}

fn joint(name: &str, kind: &str, parent: &str, child: &str) -> String {
    format!(
        "<joint name=\"{name}\" type=\"{kind}\"><parent link=\"{parent}\"/><child \
         link=\"{child}\"/><axis xyz=\"0 0 1\"/></joint>\n"
    )
}

/// A base `b` (100 kg) and the chain `b → u → w` (20 kg each, joints `j1`, `j2`), plus `extra`.
fn chain(extra: &str) -> String {
    format!(
        "<robot name=\"t\">\n{}{}{}{}{}{extra}</robot>\n",
        link("b", 100.0),
        link("u", 20.0),
        link("w", 20.0),
        joint("j1", "revolute", "b", "u"),
        joint("j2", "revolute", "u", "w"),
    )
}

fn mkfifo(path: &Path) {
    let c = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
}

#[test]
fn urdf_nesting_size_and_element_budgets_refuse_before_parsing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 20 000 nested elements (142 kB): deep enough to overflow a recursive parser's stack.
    let n = 20_000;
    let deep = write(
        d,
        "deep.urdf",
        &format!("<robot name=\"r\">{}{}</robot>", "<a>".repeat(n), "</a>".repeat(n)),
    );
    let deep = deep.to_str().unwrap();
    rejects(&["eval", "--robot", deep], &["deep.urdf", "nested more than 32 deep"]);
    rejects(
        &["base-motion", "--robot", deep, "--joint-path", LOOP_CSV],
        &["nested more than 32 deep"],
    );
    // The depth budget itself: 32 levels parse past the scan, 33 do not.
    let nest = |k: usize| chain(&format!("{}{}", "<x>".repeat(k - 1), "</x>".repeat(k - 1)));
    let ok = write(d, "ok.urdf", &nest(32));
    let o = run(&["eval", "--robot", ok.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let past = write(d, "past.urdf", &nest(33));
    rejects(&["eval", "--robot", past.to_str().unwrap()], &["nested more than 32 deep"]);
    // Size: one byte past 4 MiB is refused by the file reader, unread.
    let mut padded = chain("");
    padded.push_str(&" ".repeat((4 << 20) + 1 - padded.len()));
    let big = write(d, "big.urdf", &padded);
    rejects(&["eval", "--robot", big.to_str().unwrap()], &["4194305 bytes", "at most 4194304"]);
    // Elements: 100 001 empty elements in 500 kB.
    // One element with 380 000 attributes in 4 MB (a quadratic duplicate check: minutes):
    // 64 at most.
    let attrs: String = (0..380_000).map(|i| format!(" a{i}=\"\"")).collect();
    let wide = write(d, "wide.urdf", &format!("<robot{attrs}/>"));
    rejects(&["eval", "--robot", wide.to_str().unwrap()], &["more than 64 attributes"]);
    // `chain` has 21 elements: 100 000 − 20 more are one past the budget.
    let many = write(d, "many.urdf", &chain(&"<m/>".repeat(100_000 - 20)));
    rejects(&["eval", "--robot", many.to_str().unwrap()], &["more than 100000 elements"]);
}

#[test]
fn urdf_trees_are_checked_loops_and_duplicates_refused_long_chains_welded() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A joint loop beside the tree: refused, not parsed with its mass dropped; with
    // --ee-frame on the loop, refused at once (a walk up its parents would never end).
    let looped = write(
        d,
        "loop.urdf",
        &chain(&format!(
            "{}{}{}{}",
            link("p", 5.0),
            link("q", 5.0),
            joint("a", "fixed", "p", "q"),
            joint("c", "fixed", "q", "p")
        )),
    );
    let looped = looped.to_str().unwrap();
    rejects(&["eval", "--robot", looped], &["loop.urdf", "'p', 'q' form a loop"]);
    rejects(&["eval", "--robot", looped, "--ee-frame", "p"], &["form a loop"]);
    // A joint whose parent is its child.
    let own = write(d, "own.urdf", &chain(&joint("j3", "fixed", "w", "w")));
    rejects(
        &["eval", "--robot", own.to_str().unwrap(), "--ee-frame", "w"],
        &["joint 'j3': link 'w' is both its parent and its child"],
    );
    // Duplicate joint names; duplicate link names.
    let dup = write(
        d,
        "dup.urdf",
        &chain(&format!("{}{}", link("x", 1.0), joint("j2", "fixed", "w", "x"))),
    );
    rejects(&["eval", "--robot", dup.to_str().unwrap()], &["two joints are named 'j2'"]);
    let dup = write(d, "dupl.urdf", &chain(&link("u", 1.0)));
    rejects(&["eval", "--robot", dup.to_str().unwrap()], &["two links are named 'u'"]);
    // A long tail of fixed links (a recursive walk would overflow the stack): welded, every
    // kilogram counted.
    let n = 9_000;
    let mut tail = String::new();
    for k in 0..n {
        let parent = if k == 0 { "w".to_string() } else { format!("f{}", k - 1) };
        tail.push_str(&link(&format!("f{k}"), 0.25));
        tail.push_str(&joint(&format!("fj{k}"), "fixed", &parent, &format!("f{k}")));
    }
    let long = write(d, "long.urdf", &chain(&tail));
    let o =
        run(&["eval", "--robot", long.to_str().unwrap(), "--ee-frame", "w", "--format", "json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let want = 140.0 + 0.25 * n as f64;
    assert!((v["total_mass"].as_f64().unwrap() - want).abs() < 1e-9, "{}", v["total_mass"]);
}

#[test]
fn urdf_errors_name_the_element_the_attribute_and_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = std::fs::read_to_string(UR5).unwrap();
    for (from, to, want) in [
        ("<mass value=\"3.7\"/>", "<mass/>", "link 'shoulder_link' (line"),
        ("<mass value=\"3.7\"/>", "<mass valu=\"3.7\"/>", "<inertial> <mass> has no 'value'"),
        ("<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 a 0\"/>", "joint 'shoulder_lift_joint'"),
        ("<parent link=\"base_link\"/>", "<parent lnk=\"base_link\"/>", "<parent> has no 'link'"),
        ("ixx=\"0.010267495893\"", "ixx=\"x\"", "ixx=\"x\" must be one number"),
        ("type=\"revolute\"", "type=\"bogus\"", "joint 'shoulder_pan_joint' (line"),
    ] {
        assert!(text.contains(from), "{from}");
        let p = write(d, "bad.urdf", &text.replacen(from, to, 1));
        rejects(&["eval", "--robot", p.to_str().unwrap()], &["bad.urdf", want]);
    }
}

#[test]
fn every_input_file_follows_the_file_rules() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A FIFO (reading it would block) and a symbolic link to /dev/zero (reading it would not
    // end) as the URDF.
    let fifo = d.join("fifo.urdf");
    mkfifo(&fifo);
    let zero = d.join("zero.urdf");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    for p in [&fifo, &zero] {
        let p = p.to_str().unwrap();
        rejects(&["eval", "--robot", p], &["is not a regular file"]);
        rejects(&["base-motion", "--robot", p, "--joint-path", LOOP_CSV], &["not a regular file"]);
    }
    // The joint-path CSV: FIFO, device, folder, oversized.
    let fifo_csv = d.join("fifo.csv");
    mkfifo(&fifo_csv);
    let zero_csv = d.join("zero.csv");
    std::os::unix::fs::symlink("/dev/zero", &zero_csv).unwrap();
    for p in [fifo_csv.to_str().unwrap(), zero_csv.to_str().unwrap(), d.to_str().unwrap()] {
        rejects(
            &["base-motion", "--robot", UR5, "--joint-path", p],
            &["joint path", "not a regular file"],
        );
    }
    let big = write(d, "big.csv", &" ".repeat((16 << 20) + 1));
    rejects(
        &["base-motion", "--robot", UR5, "--joint-path", big.to_str().unwrap()],
        &["at most 16777216"],
    );
    // A URDF referenced by a scenario file follows the same rules.
    let example = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/ur5_satellite.toml"
    ))
    .unwrap();
    let text = example.replace("../tests/data/ur5_on_satellite.urdf", "zero.urdf");
    assert_ne!(text, example);
    let scenario = write(d, "s.toml", &text);
    let out = d.join("o");
    rejects(
        &["plan", "--scenario", scenario.to_str().unwrap(), "--out", out.to_str().unwrap()],
        &["zero.urdf is not a regular file"],
    );
}

/// A joint path for the planar paper URDF (3 joints): `rows` of `t,q1..q3,qd1..qd3`.
fn planar_path(rows: usize, dt: f64) -> String {
    let mut s = String::from("t,q1,q2,q3,qd1,qd2,qd3\n");
    for k in 0..rows {
        let t = k as f64 * dt;
        s.push_str(&format!("{t},{},-30,20,1,0,0\n", t));
    }
    s
}

#[test]
fn base_motion_work_budgets_and_rows_are_checked_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let four = write(d, "four.csv", &planar_path(5, 1.0)); // 4 s
    let four = four.to_str().unwrap();
    let base = ["base-motion", "--robot", PLANAR, "--ee-frame", "ee", "--joint-path"];
    let with = |p: &str, extra: &[&str]| {
        let mut a: Vec<String> = base.iter().map(|s| s.to_string()).collect();
        a.push(p.to_string());
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let call = |a: Vec<String>, want: &[&str]| {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        rejects(&a, want)
    };
    // --step 1e-9 on 4 s (hours of work): refused; 4e-6 s is exactly the budget.
    call(with(four, &["--step", "1e-9"]), &["--step", "more than 1000000 steps", "work budget"]);
    call(with(four, &["--step", "3.99e-6"]), &["more than 1000000 steps"]);
    let o = run(&with(four, &["--step", "4e-6", "--format", "json"])
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>());
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // A sample at t = 1e12 (2e14 steps at the default step): the time range.
    let far = write(d, "far.csv", "0,0,0,0,0,0,0\n1e12,1,0,0,0,0,0\n");
    call(with(far.to_str().unwrap(), &[]), &["far.csv line 2", "±1e9 s"]);
    let far = write(d, "far2.csv", "0,0,0,0,0,0,0\n1e9,1,0,0,0,0,0\n");
    call(with(far.to_str().unwrap(), &[]), &["work budget"]);
    // Rows: 100 000 samples are the budget, one more is refused while reading.
    let rows = write(d, "rows.csv", &planar_path(100_001, 1e-3));
    call(with(rows.to_str().unwrap(), &["--step", "1"]), &["more than 100000 samples"]);
    // A first data row with a typo is an error naming the line, not a header.
    let typo = write(d, "typo.csv", "# comment\n0,1x,0,0,0,0,0\n1,1,0,0,0,0,0\n2,2,0,0,0,0,0\n");
    call(
        with(typo.to_str().unwrap(), &[]),
        &["typo.csv line 2", "column 2 '1x' is not a finite number"],
    );
    // A header has no number in it; a later line of names is data, and an error.
    let head = write(d, "head.csv", "t,q1\n0,0,0,0,0,0,0\nt,q1,q2,q3,a,b,c\n1,1,0,0,0,0,0\n");
    call(
        with(head.to_str().unwrap(), &[]),
        &["head.csv line 3", "column 1 't' is not a finite number"],
    );
    // Joint values past the command line's range.
    let huge = write(d, "huge.csv", "0,0,0,0,0,0,0\n1,1e300,0,0,0,0,0\n");
    call(with(huge.to_str().unwrap(), &[]), &["huge.csv line 2", "column 2"]);
}

#[test]
fn a_full_stdout_is_an_error_not_a_panic() {
    let full = || Stdio::from(std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap());
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "p.csv", &planar_path(3, 1.0));
    for args in [
        vec!["eval", "--robot", UR5],
        vec!["eval", "--robot", UR5, "--format", "json"],
        vec!["export", "--format", "urdf", "--out", "-"],
        vec!["export", "--format", "mjcf", "--out", "-"],
        vec![
            "base-motion",
            "--robot",
            PLANAR,
            "--ee-frame",
            "ee",
            "--joint-path",
            path.to_str().unwrap(),
        ],
        vec![
            "base-motion",
            "--robot",
            PLANAR,
            "--ee-frame",
            "ee",
            "--format",
            "json",
            "--joint-path",
            path.to_str().unwrap(),
        ],
    ] {
        let o = run_with(&args, Some(full()), Duration::from_secs(60));
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains("error: cannot write to standard output"), "{args:?}: {e}");
        assert!(!e.contains("panicked"), "{args:?}: {e}");
    }
}

/// `<NAME name="…"` values of an XML text.
fn names(text: &str, element: &str) -> Vec<String> {
    let pat = format!("<{element} name=\"");
    text.match_indices(&pat)
        .map(|(i, _)| {
            let rest = &text[i + pat.len()..];
            rest[..rest.find('"').unwrap()].to_string()
        })
        .collect()
}

#[test]
fn export_writes_well_formed_xml_with_distinct_names() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let robot_with = |name: &str| {
        let mut s =
            format!("name = {name}\n[base]\nmass = 500.0\ninertia = 62.5\njoint_offset = 0.5\n");
        for (m, i, l) in [(100.0, 208.3, 5.0), (120.0, 360.0, 6.0), (150.0, 612.5, 7.0)] {
            s.push_str(&format!(
                "[[link]]\nmass = {m:?}\ninertia = {i:?}\nlength = {l:?}\ncom = 0.5\n"
            ));
        }
        s
    };
    // A control character XML cannot hold: refused, nothing written.
    let bad = write(d, "bad.toml", &robot_with("\"sat\\u0001ellite\""));
    let out = d.join("bad.urdf");
    for format in ["urdf", "mjcf"] {
        rejects(
            &[
                "export",
                "--robot",
                bad.to_str().unwrap(),
                "--format",
                format,
                "--out",
                out.to_str().unwrap(),
            ],
            &["the robot name contains the character U+0001"],
        );
        assert!(!out.exists());
    }
    // Markup characters and a tab are escaped: the text is well-formed XML, which the URDF
    // reader parses up to the planar joint it does not support.
    let odd = write(d, "odd.toml", &robot_with("\"a&b <c> \\\"d\\\" 'e'\\tf\""));
    let o = run(&["export", "--robot", odd.to_str().unwrap(), "--format", "urdf", "--out", "-"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("<robot name=\"a&amp;b &lt;c&gt; &quot;d&quot; &apos;e&apos;&#9;f\">"),
        "{text}"
    );
    let e = ffsr::spatial::robot_from_urdf(&text, None).unwrap_err().to_string();
    assert!(e.contains("joint 'base_planar' has type Planar"), "{e}");
    // Link and joint names are distinct (the end effector's link and its joint were both
    // `end_effector`).
    let links = names(&text, "link");
    let joints = names(&text, "joint");
    assert!(links.contains(&"end_effector".to_string()), "{links:?}");
    for j in &joints {
        assert!(!links.contains(j), "{j} names a link and a joint");
    }
    let o = run(&["export", "--robot", odd.to_str().unwrap(), "--format", "mjcf", "--out", "-"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(String::from_utf8(o.stdout).unwrap().contains("model=\"a&amp;b &lt;c&gt;"));
}

#[test]
fn study_and_tradeoff_integer_flags_take_any_typed_integer_and_check_the_range() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let out = out.to_str().unwrap();
    let huge = "1".repeat(45);
    for (args, want) in [
        (vec!["study", "--cases", "-3"], "--cases must be in [1, 10000], got -3".to_string()),
        (vec!["study", "--cases", "10001"], "--cases must be in [1, 10000], got 10001".into()),
        (vec!["study", "--cases", &huge], format!("--cases must be in [1, 10000], got {huge}")),
        (vec!["study", "--threads", "-1"], "--threads must be in [1, 256], got -1".into()),
        (vec!["study", "--threads", "257"], "--threads must be in [1, 256], got 257".into()),
        (vec!["study", "--threads", "100000000"], "--threads must be in [1, 256]".into()),
        (
            vec!["study", "--seed", "-1"],
            "--seed must be in [0, 18446744073709551615], got -1".into(),
        ),
        (vec!["study", "--seed", "18446744073709551616"], "--seed must be in [0,".into()),
        (vec!["tradeoff", "--points", "-5"], "--points must be in [2, 40], got -5".into()),
        (vec!["tradeoff", "--refine", "-1"], "--refine must be in [0, 8], got -1".into()),
        (vec!["tradeoff", "--points", &huge], format!("--points must be in [2, 40], got {huge}")),
    ] {
        let mut all = args.clone();
        all.extend(["--out", out]);
        rejects(&all, &[&want]);
        assert!(!Path::new(out).exists(), "{all:?} wrote its folder");
    }
    // Not integers: refused by the parser with the flag's name.
    for (flag, v) in [("--cases", "1.5"), ("--points", "1e3"), ("--threads", "two")] {
        let cmd = if flag == "--points" { "tradeoff" } else { "study" };
        rejects(&[cmd, flag, v, "--out", out], &[flag, "is not an integer"]);
    }
}
