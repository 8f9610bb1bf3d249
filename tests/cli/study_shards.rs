//! `ffsr study --shard K/M` and `ffsr study merge`: shards merged give the unsharded run's
//! files byte for byte; a shard's rows and case files are the whole run's; merge refuses shards
//! that do not make one whole study, with exit 2 and no output.

use super::common::tree;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ffsr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ffsr")).args(args).output().expect("runs")
}

fn ok(args: &[&str]) -> Output {
    let o = ffsr(args);
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    o
}

/// Runs `ffsr study` with `extra` arguments into `dir`.
fn study(dir: &Path, cases: &str, seed: &str, methods: &str, extra: &[&str]) {
    let mut args = vec![
        "study",
        "--cases",
        cases,
        "--seed",
        seed,
        "--methods",
        methods,
        "--threads",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend(extra);
    ok(&args);
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn four_shards_merge_to_the_whole_run_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let (cases, seed, methods) = ("10", "3", "none,dls,qsm");
    let whole = tmp.path().join("whole");
    study(&whole, cases, seed, methods, &[]);
    let shards: Vec<PathBuf> = (0..4).map(|k| tmp.path().join(format!("shard{k}"))).collect();
    for (k, dir) in shards.iter().enumerate() {
        study(dir, cases, seed, methods, &["--shard", &format!("{k}/4")]);
    }
    let w = tree(&whole);
    let whole_csv = String::from_utf8(w["cases.csv"].clone()).unwrap();
    let whole_rows: Vec<&str> = whole_csv.lines().collect();
    for (k, dir) in shards.iter().enumerate() {
        // A shard holds the rows and case files of its cases i ≡ k (mod 4), as the whole run
        // wrote them, and its manifest.
        let t = tree(dir);
        let mine: Vec<usize> = (k..10).step_by(4).collect();
        let files: Vec<&String> = t.keys().filter(|f| f.starts_with("cases/")).collect();
        assert_eq!(files.len(), mine.len(), "shard {k}: {files:?}");
        for i in &mine {
            let f = format!("cases/{i:04}.toml");
            assert_eq!(t[&f], w[&f], "shard {k}: {f}");
        }
        let csv = String::from_utf8(t["cases.csv"].clone()).unwrap();
        let rows: Vec<&str> = csv.lines().collect();
        let expected: Vec<&str> = std::iter::once(whole_rows[0])
            .chain(whole_rows[1..].iter().copied().filter(|r| {
                let case: usize = r.split(',').next().unwrap().parse().unwrap();
                case % 4 == k
            }))
            .collect();
        assert_eq!(rows, expected, "shard {k}");
        let summary: serde_json::Value = serde_json::from_slice(&t["summary.json"]).unwrap();
        assert_eq!(summary["cases"], mine.len());
        assert_eq!(summary["shard"]["index"], k);
        assert_eq!(summary["shard"]["count"], 4);
        assert!(t.contains_key("shard.json"));
    }
    // Merged in a shuffled order: the whole run's folder, every file byte-identical (the
    // required cases.csv and summary.json, and the report, figures and case files too).
    let merged = tmp.path().join("merged");
    let o = ok(&[
        "study",
        "merge",
        s(&shards[2]),
        s(&shards[0]),
        s(&shards[3]),
        s(&shards[1]),
        "--out",
        s(&merged),
        "--format",
        "json",
    ]);
    let m = tree(&merged);
    assert_eq!(m.keys().collect::<Vec<_>>(), w.keys().collect::<Vec<_>>());
    for name in ["cases.csv", "summary.json"] {
        assert!(m[name] == w[name], "{name} differs from the unsharded run's");
    }
    for (k, v) in &w {
        assert!(&m[k] == v, "{k} differs from the unsharded run's");
    }
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(printed, serde_json::from_slice::<serde_json::Value>(&w["summary.json"]).unwrap());
    // qsm ran and reconfigured somewhere: the merge carried real results, not empty ones.
    let qsm_reconf = whole_rows[1..]
        .iter()
        .filter(|r| r.split(',').nth(1) == Some("qsm"))
        .any(|r| r.split(',').nth(9) != Some("0"));
    assert!(qsm_reconf, "no qsm case reconfigured:\n{whole_csv}");
}

fn refused(args: &[&str], message: &str, out: &Path) {
    let o = ffsr(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(message), "{args:?}: expected '{message}' in: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "{args:?} left {}", out.display());
}

#[test]
fn merge_refuses_shards_that_are_not_one_study() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = |name: &str| tmp.path().join(name);
    // Cheap shards: 3 cases of `none`, in 3 shards; and the odd ones out.
    for k in 0..3 {
        study(&dir(&format!("a{k}")), "3", "5", "none", &["--shard", &format!("{k}/3")]);
    }
    study(&dir("seed"), "3", "6", "none", &["--shard", "1/3"]);
    study(&dir("methods"), "3", "5", "none,dls", &["--shard", "1/3"]);
    study(&dir("cases"), "4", "5", "none", &["--shard", "1/3"]);
    study(&dir("split"), "3", "5", "none", &["--shard", "1/2"]);
    study(&dir("whole"), "3", "5", "none", &[]);
    std::fs::create_dir(dir("empty")).unwrap();
    let (a0, a1, a2) = (dir("a0"), dir("a1"), dir("a2"));
    let out = dir("out");
    let merge = |others: &[&Path]| {
        let mut v: Vec<String> = vec!["study".into(), "merge".into()];
        v.extend(others.iter().map(|p| s(p).to_string()));
        v.extend(["--out".to_string(), s(&out).to_string()]);
        v
    };
    let cases = [
        (merge(&[&a0, &dir("seed"), &a2]), "shards of different studies (seed 5 vs 6)"),
        (merge(&[&a0, &dir("methods"), &a2]), "methods [\"none\"] vs [\"none\",\"dls\"]"),
        (merge(&[&a0, &dir("cases"), &a2]), "cases 3 vs 4"),
        (merge(&[&a0, &dir("split"), &a2]), "must split the study the same way"),
        (merge(&[&a0, &a2]), "missing shard(s) 1/3"),
        (merge(&[&a0, &a1, &a1, &a2]), "shard 1/3 is given twice"),
        (merge(&[&a0, &a1, &dir("whole")]), "is not a study shard (no shard.json)"),
        (merge(&[&a0, &a1, &dir("empty")]), "is not a study shard (no shard.json)"),
        (merge(&[&a0, &a1, &dir("nowhere")]), "is not a study shard (not a folder)"),
    ];
    for (args, message) in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&args, message, &out);
    }
    // The output may not be one of the shards (it would replace it).
    let args = ["study", "merge", s(&a0), s(&a1), s(&a2), "--out", s(&a1)];
    let o = ffsr(&args);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is one of the shard folders"));
    assert!(a1.join("shard.json").is_file(), "the shard survived");
    // A manifest that is not JSON, of another format, or changed records.
    let manifest = a2.join("shard.json");
    let good = std::fs::read_to_string(&manifest).unwrap();
    let merge_all: Vec<String> = merge(&[&a0, &a1, &a2]);
    let merge_all: Vec<&str> = merge_all.iter().map(String::as_str).collect();
    for (text, message) in [
        ("{".to_string(), "shard.json is not valid JSON"),
        (good.replace("ffsr-study-shard", "other"), "has no \"format\""),
        (
            good.replace(
                &format!("\"ffsr_version\": \"{}\"", env!("CARGO_PKG_VERSION")),
                "\"ffsr_version\": \"0.0.1-other\"",
            ),
            "written by different ffsr versions",
        ),
        (good.replace("\"case\": 2", "\"case\": 1"), "holds cases that are not those of shard 2/3"),
        (good.replacen("\"method\": \"none\"", "\"method\": \"nine\"", 1), "unknown method 'nine'"),
    ] {
        std::fs::write(&manifest, &text).unwrap();
        refused(&merge_all, message, &out);
    }
    std::fs::write(&manifest, &good).unwrap();
    ok(&merge_all);
    assert!(out.join("summary.json").is_file());
}

#[test]
fn bad_shard_arguments_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    for (shard, message) in [
        ("4/4", "K = 4 is not below M = 4: shards are numbered from 0"),
        ("1/0", "M must be at least 1"),
        ("-1/4", "K must be a whole number"),
        ("a/4", "K must be a whole number"),
        ("3", "expected K/M"),
        ("0/5", "more shards than cases (--cases 4)"),
    ] {
        // `--shard=K/M`, so a leading minus stays the value's.
        let flag = format!("--shard={shard}");
        let args = ["study", "--cases", "4", "--methods", "none", &flag, "--out", s(&out)];
        refused(&args, message, &out);
    }
}
