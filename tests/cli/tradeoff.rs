//! End-to-end tests of `ffsr tradeoff`: the files, the JSON summary, the numbers read back
//! from the CSV against what they must satisfy, and bad input.

use super::common::{BIN, example};
use std::process::Command;

fn tradeoff(args: &[&str]) -> std::process::Output {
    Command::new(BIN).arg("tradeoff").args(args).output().unwrap()
}

/// The paper's first reconfiguration (K1) under the paper-smooth limits: duration falls as
/// the bound grows, every loop within its bound, the unbounded one first; down to a bound no
/// loop meets (a coarse sequence keeps the test short).
#[test]
fn paper_smooth_first_reconfiguration() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t");
    let o = tradeoff(&[
        "--scenario",
        "paper-smooth",
        "--out",
        out.to_str().unwrap(),
        "--points",
        "4",
        "--ratio",
        "0.3",
        "--refine",
        "0",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for f in ["tradeoff.csv", "tradeoff.png", "tradeoff.svg"] {
        assert!(out.join(f).exists(), "{f}");
    }
    // K1 of the C¹ plan (the trigger is anticipated: 2.612 s, not the paper plan's 2.512 s).
    let t0 = s["reconfiguration"]["t_start"].as_f64().unwrap();
    assert!((t0 - 2.612).abs() < 0.01, "{t0}");
    assert_eq!(s["unbounded"]["bound_m"], serde_json::Value::Null);
    assert_eq!(s["all_met"], false, "the sequence reaches a bound no loop meets");

    let csv = std::fs::read_to_string(out.join("tradeoff.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "bound_m,bound_deg,met,duration_s,excursion_m,excursion_deg,pieces"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), s["points"].as_array().unwrap().len());
    let num = |v: &str| v.parse::<f64>().unwrap();
    // Unbounded first: a swing of metres.
    assert_eq!((rows[0][0], rows[0][1], rows[0][2]), ("", "", "true"));
    let free = num(rows[0][3]);
    assert!(num(rows[0][4]) > 3.0, "{:?}", rows[0]);
    let mut last_bound = f64::INFINITY;
    let mut met = 0;
    for r in &rows[1..] {
        let (bm, bd) = (num(r[0]), num(r[1]));
        assert!(bm < last_bound, "bounds decrease: {r:?}");
        last_bound = bm;
        // The attitude bound in the paper-smooth proportion (1 m : 10°).
        assert!((bd / bm - 10.0).abs() < 1e-9, "{r:?}");
        if r[2] == "true" {
            met += 1;
            let (d, em, ed) = (num(r[3]), num(r[4]), num(r[5]));
            assert!(em <= bm && ed <= bd, "within the bound: {r:?}");
            assert!(d >= free, "a bound costs time: {r:?}");
        } else {
            assert!(r[3..].iter().all(|c| c.is_empty()), "{r:?}");
        }
    }
    assert!(met >= 2, "{csv}");
    // The smallest bound met is a row that was met, and no met row is smaller.
    let smallest = s["smallest_met"]["bound_m"].as_f64().unwrap();
    let met_bounds: Vec<f64> =
        rows[1..].iter().filter(|r| r[2] == "true").map(|r| num(r[0])).collect();
    assert_eq!(smallest, met_bounds.iter().cloned().fold(f64::INFINITY, f64::min));
    let svg = std::fs::read_to_string(out.join("tradeoff.svg")).unwrap();
    assert!(svg.contains("duration"), "axis label");
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t");
    let o = out.to_str().unwrap();
    for (args, needle) in [
        (vec!["--points", "1000", "--out", o], "--points must be in [2, 40], got 1000"),
        (vec!["--ratio", "1.5", "--out", o], "--ratio must be in (0, 1)"),
        (vec!["--refine", "9", "--out", o], "--refine must be in [0, 8]"),
        (vec!["--scenario", "/nonexistent.toml", "--out", o], "scenario"),
    ] {
        let r = tradeoff(&args);
        assert_eq!(r.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(needle) && !err.contains("panicked"), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?}");
    }
    // A scenario whose plan never reconfigures (the path ends after 1 s, before κ falls to
    // κ0 at 2.5 s): a clear error, not an empty table.
    let scenario = dir.path().join("calm.toml");
    let text = std::fs::read_to_string(example("paper.toml"))
        .unwrap()
        .replace("duration = 15.0", "duration = 1.0");
    std::fs::write(&scenario, text).unwrap();
    let r = tradeoff(&["--scenario", scenario.to_str().unwrap(), "--out", o]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("no reconfiguration"), "{err}");
    assert!(!out.exists());
}
