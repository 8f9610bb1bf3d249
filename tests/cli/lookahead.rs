//! End-to-end tests of `ffsr feasible-attitudes` and of the methods `lookahead`, `timescale`
//! and `fixedbase` through `ffsr plan`, `ffsr study` and scenario files.

use super::common::{example, fails_with, ffsr, json, num, parse_csv, read_json};

#[test]
fn feasible_attitudes_of_the_paper_path() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f");
    let o = out.to_str().unwrap();
    let s = json(&["feasible-attitudes", "--step", "0.5", "--out", o, "--format", "json"]);
    // stdout is summary.json.
    assert_eq!(s, read_json(&out.join("summary.json")));
    for file in ["feasible.csv", "summary.json", "feasible.png", "feasible.svg"] {
        assert!(out.join(file).is_file(), "{file}");
    }
    let png = std::fs::read(out.join("feasible.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(num(&s["step_deg"]), 0.5);
    assert_eq!(num(&s["threshold"]), 0.05);
    // The CSV: the columns, one row per sample.
    let csv = std::fs::read_to_string(out.join("feasible.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "branch,base_attitude_deg,min_kappa,first_below_tau,completes"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len() as u64, s["samples"].as_u64().unwrap());
    let intervals = s["intervals"].as_array().unwrap();
    assert_eq!(intervals.len(), 1, "{intervals:?}");
    let iv = &intervals[0];
    assert_eq!(iv["branch"], -1);
    let (a, b) = (num(&iv["start_deg"]), num(&iv["end_deg"]));
    assert!(a < 60.0 && 60.0 < b && b - a > 10.0, "[{a}, {b}]");
    assert_eq!(iv["start_refined"], true);
    assert_eq!(iv["end_refined"], true);
    assert!((num(&iv["width_deg"]) - (b - a)).abs() < 1e-9);
    let mut feasible = 0;
    for r in &rows {
        assert_eq!(r.len(), 5);
        let branch: i32 = r[0].parse().unwrap();
        assert!(branch == 1 || branch == -1);
        let phi: f64 = r[1].parse().unwrap();
        let k: f64 = r[2].parse().unwrap();
        assert!(k >= 0.0);
        let completes: bool = r[4].parse().unwrap();
        let never_below = r[3].is_empty();
        if !never_below {
            let tau: f64 = r[3].parse().unwrap();
            assert!((0.0..=15.0).contains(&tau));
            assert!(k < 0.05 + 1e-12, "{r:?}");
        }
        let ok = completes && never_below;
        feasible += usize::from(ok);
        // Exactly the samples inside the interval are feasible.
        assert_eq!(ok, branch == -1 && phi >= a && phi <= b, "{r:?}");
    }
    assert_eq!(feasible as u64, s["feasible_samples"].as_u64().unwrap());
    // The current state goes below κ0 at 2.52 s; lookahead's start is inside the interval.
    assert_eq!(s["current"]["feasible"], false);
    assert!((num(&s["current"]["first_below_tau"]) - 2.52).abs() < 0.02);
    let c = &s["chosen"];
    assert_eq!(c["reconfigure"], true);
    assert_eq!(c["branch"], -1);
    let phi = num(&c["base_attitude_deg"]);
    assert!(phi > a && phi < b, "{phi}");
    assert!(num(&c["min_kappa"]) >= 0.07);
}

#[test]
fn feasible_attitudes_rejects_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f");
    let o = out.to_str().unwrap();
    fails_with(&["feasible-attitudes", "--step", "0", "--out", o], "--step");
    fails_with(&["feasible-attitudes", "--step", "-1", "--out", o], "--step");
    fails_with(&["feasible-attitudes", "--step", "nan", "--out", o], "--step");
    fails_with(&["feasible-attitudes", "--step", "45", "--out", o], "--step");
    fails_with(&["feasible-attitudes", "--dt", "1", "--out", o], "--dt");
    fails_with(&["feasible-attitudes", "--dt", "0", "--out", o], "--dt");
    fails_with(
        &["feasible-attitudes", "--step", "0.01", "--dt", "0.0001", "--out", o],
        "work budget",
    );
    fails_with(&["feasible-attitudes", "--scenario", "no-such.toml", "--out", o], "no-such.toml");
    // Nothing was written.
    assert!(!out.exists());
    let o = ffsr(&["feasible-attitudes", "--step", "1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--out"));
}

#[test]
fn plan_with_lookahead() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().to_str().unwrap();
    let s = json(&["plan", "--method", "lookahead", "--out", o, "--format", "json"]);
    assert_eq!(s["method"], "lookahead");
    assert_eq!(s["completed"], true);
    assert_eq!(s["pauses"], 0);
    let r = s["reconfigurations"].as_array().unwrap();
    assert_eq!(r.len(), 1);
    assert_eq!(r[0]["trigger"], "preparatory");
    assert_eq!(num(&r[0]["tau"]), 0.0);
    let prep = &s["preparatory_reconfiguration"];
    assert!((num(&prep["duration"]) - num(&r[0]["duration"])).abs() < 1e-12);
    assert!(num(&s["min_tracking_kappa"]) >= 0.07);
    for k in ["attitude_deg", "x", "y"] {
        assert!(num(&s["max_tracking_error"][k]).abs() <= 1e-9, "{k}");
    }
    assert_eq!(s["settings"]["method"]["name"], "lookahead");
    assert_eq!(num(&s["settings"]["method"]["margin"]), 0.02);
    // The trajectory starts with the reconfiguration, then tracks.
    let csv = std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap();
    let phases: Vec<&str> = csv.lines().skip(1).map(|l| l.split(',').nth(2).unwrap()).collect();
    assert_eq!(phases[0], "reconfigure");
    let first_track = phases.iter().position(|p| *p == "track").unwrap();
    assert!(phases[first_track..].iter().all(|p| *p == "track"));
    // qsm pauses three times on the same path.
    let q = json(&["plan", "--method", "qsm", "--out", o, "--format", "json"]);
    assert_eq!(q["pauses"], 3);
    assert!(num(&s["total_time"]) < num(&q["total_time"]));
}

#[test]
fn plan_with_timescale_and_fixedbase() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().to_str().unwrap();
    let s = json(&["plan", "--method", "timescale", "--out", o, "--format", "json"]);
    assert_eq!(s["completed"], false);
    assert_eq!(s["stop_class"], "singular");
    assert!(s["stop_reason"].as_str().unwrap().contains("path clock stalled"));
    assert!(num(&s["max_joint_rate_deg_s"]) <= 50.0 * (1.0 + 1e-9));
    assert!(num(&s["total_time"]) > num(&s["path_time"]));
    let s = json(&["plan", "--method", "fixedbase", "--out", o, "--format", "json"]);
    assert_eq!(s["completed"], true);
    assert!(num(&s["max_tracking_error"]["y"]).abs() > 0.1, "{}", s["max_tracking_error"]);
    assert_eq!(s["settings"]["method"]["name"], "fixedbase");
}

#[test]
fn scenario_files_name_the_new_methods() {
    let dir = tempfile::tempdir().unwrap();
    let example = std::fs::read_to_string(example("paper.toml")).unwrap();
    let method = example.find("[method]").unwrap();
    let with = |m: &str| {
        let p = dir.path().join("s.toml");
        std::fs::write(&p, format!("{}[method]\n{m}\n", &example[..method])).unwrap();
        p.to_str().unwrap().to_string()
    };
    let out = dir.path().join("o");
    let o = out.to_str().unwrap();
    let s = with("name = \"lookahead\"\nmargin = 0.01\nscreen_step_deg = 2.0\nscreen_dt = 0.02");
    let v = json(&["plan", "--scenario", &s, "--out", o, "--format", "json"]);
    assert_eq!(v["settings"]["method"]["screen_step_deg"], 2.0);
    assert_eq!(v["settings"]["method"]["screen_dt"], 0.02);
    assert_eq!(v["pauses"], 0);
    let s = with("name = \"lookahead\"\ngrid_step_deg = 1.0");
    fails_with(&["plan", "--scenario", &s, "--out", o], "method.grid_step_deg is not a parameter");
    let s = with("name = \"lookahead\"\nmargin = -0.1");
    fails_with(&["plan", "--scenario", &s, "--out", o], "method.margin");
    let s = with("name = \"lookahead\"\nscreen_step_deg = 0.01");
    fails_with(&["plan", "--scenario", &s, "--out", o], "method.screen_step");
    let s = with("name = \"timescale\"\nthreshold = 0.05");
    fails_with(&["plan", "--scenario", &s, "--out", o], "method.threshold is not a parameter");
    let s = with("name = \"fixedbase\"\nkappa_floor = 0.1");
    fails_with(&["plan", "--scenario", &s, "--out", o], "its parameters: none");
    let s = with("name = \"timescale\"\nkappa_floor = 0.002");
    let v = json(&["plan", "--scenario", &s, "--out", o, "--format", "json"]);
    assert_eq!(v["settings"]["method"]["kappa_floor"], 0.002);
    let s = with("name = \"magic\"");
    fails_with(&["plan", "--scenario", &s, "--out", o], "lookahead, timescale, fixedbase");
}

#[test]
fn study_compares_lookahead_with_qsm() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().to_str().unwrap();
    let s = json(&[
        "study",
        "--cases",
        "3",
        "--methods",
        "qsm,lookahead,timescale,fixedbase",
        "--out",
        o,
        "--format",
        "json",
    ]);
    let v = &s["versus_qsm"]["lookahead"];
    assert_eq!(v["cases"], 3);
    for k in ["more_pauses", "qsm_paused", "fewer_pauses_where_qsm_paused", "total_time_not_longer"]
    {
        assert!(v[k].is_u64(), "{k}");
    }
    for m in ["qsm", "lookahead", "timescale", "fixedbase"] {
        assert_eq!(s["results"][m]["cases"], 3, "{m}");
        assert!(s["results"][m]["paused_cases"].is_u64());
    }
    let csv = parse_csv(&std::fs::read_to_string(dir.path().join("cases.csv")).unwrap());
    let header = &csv[0];
    let col = header.iter().position(|h| h == "pauses").unwrap();
    let rec = header.iter().position(|h| h == "reconfigurations").unwrap();
    // 3 cases × 4 methods; pauses never exceed the reconfigurations, and only the
    // reconfiguring methods have any.
    let rows = &csv[1..];
    assert_eq!(rows.len(), 12);
    for r in rows {
        assert_eq!(r.len(), header.len(), "{r:?}");
        let (p, n): (usize, usize) = (r[col].parse().unwrap(), r[rec].parse().unwrap());
        assert!(p <= n);
        if r[1] == "timescale" || r[1] == "fixedbase" {
            assert_eq!(n, 0);
        }
    }
    fails_with(&["study", "--cases", "1", "--methods", "qsm,magic", "--out", o], "lookahead");
}
