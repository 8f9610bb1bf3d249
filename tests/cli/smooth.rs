//! `ffsr plan` with `[limits] joint_accel_deg_s2`: a C¹ plan is planned and written, and the
//! written trajectory keeps the limits (read back from the CSV, independently of the library).

use super::common::{BIN, example};
use std::process::Command;

#[test]
fn a_scenario_with_an_acceleration_limit_plans_a_c1_motion() {
    let example = std::fs::read_to_string(example("paper.toml")).unwrap();
    let line = example.lines().find(|l| l.starts_with("max_joint_rate_deg_s")).unwrap();
    let text = example.replace(line, "[limits]\njoint_rate_deg_s = 50\njoint_accel_deg_s2 = 100\n");
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("smooth.toml");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.path().join("out");
    let o = Command::new(BIN)
        .args(["plan", "--scenario", scenario.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(s["completed"], true);
    assert_eq!(s["reconfigurations"].as_array().unwrap().len(), 3);
    let total = s["total_time"].as_f64().unwrap();
    assert!(total > 15.0 + 7.9 && total < 15.0 + 20.0, "total {total}");
    for name in ["summary.json", "trajectory.csv", "joints.svg", "rates.svg"] {
        assert!(out.join(name).exists(), "{name}");
    }

    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (t, tau) = (col("t"), col("tau"));
    let rates = [col("rate1_deg_s"), col("rate2_deg_s"), col("rate3_deg_s")];
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .enumerate()
                .map(|(i, v)| if i == col("phase") { 0.0 } else { v.parse().unwrap() })
                .collect()
        })
        .collect();
    let h = 0.001;
    for r in [&rows[0], rows.last().unwrap()] {
        assert!(rates.iter().all(|&c| r[c] == 0.0), "not at rest: {r:?}");
    }
    for (k, w) in rows.windows(2).enumerate() {
        for &c in &rates {
            let step = (w[1][c] - w[0][c]).abs();
            assert!(step <= 100.0 * h * (1.0 + 1e-9), "row {k}: |Δrate| = {step} °/s");
            assert!(w[1][c].abs() <= 50.0 * (1.0 + 1e-9));
        }
        assert!(w[1][tau] - w[0][tau] <= (w[1][t] - w[0][t]) * (1.0 + 1e-9), "row {k}: clock");
    }
}

/// `ffsr plan --scenario paper-smooth --method qsm`: issue 9's goals read back from the
/// written trajectory (independently of the library): C¹ under 100 °/s² and 50 °/s on every
/// row, exact tracking and κ ≥ κ0 on the tracking rows, the end-effector within 1 m and 10°
/// of the trigger pose on every reconfiguration row, closed loops, ≤ 25 s added.
#[test]
fn paper_smooth_keeps_its_limits_in_the_written_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = Command::new(BIN)
        .args(["plan", "--scenario", "paper-smooth", "--method", "qsm", "--out"])
        .arg(&out)
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(s["completed"], true);
    assert_eq!(s["settings"]["limits"]["joint_accel_deg_s2"], 100.0);
    assert_eq!(s["settings"]["limits"]["excursion_m"], 1.0);
    assert_eq!(s["settings"]["limits"]["excursion_deg"], 10.0);
    let loops = s["reconfigurations"].as_array().unwrap();
    assert!(!loops.is_empty());
    for r in loops {
        assert!(r["loop_closure_error"].as_f64().unwrap() <= 1e-9, "{r}");
    }
    let added = s["total_time"].as_f64().unwrap() - 15.0;
    assert!(added > 0.0 && added <= 25.0, "added {added} s");
    // The plan keeps every declared limit, by the planner's own check too.
    assert_eq!(s["limit_violations"], serde_json::json!([]), "{}", s["limit_violations"]);
    let peak = s["max_joint_accel_deg_s2"].as_f64().unwrap();
    assert!(peak <= 100.0 * (1.0 + 1e-9), "max_joint_accel_deg_s2 {peak}");

    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let phase = col("phase");
    let rows: Vec<(bool, Vec<f64>)> = lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            let track = cells[phase] == "track";
            let v = cells
                .iter()
                .enumerate()
                .map(|(i, v)| if i == phase { 0.0 } else { v.parse().unwrap_or(f64::NAN) })
                .collect();
            (track, v)
        })
        .collect();
    let rates = [col("rate1_deg_s"), col("rate2_deg_s"), col("rate3_deg_s")];
    let t = col("t");
    let h = 0.001;
    for (k, w) in rows.windows(2).enumerate() {
        assert!(w[1].1[t] - w[0].1[t] <= h + 1e-12, "row {k}");
        for &c in &rates {
            let step = (w[1].1[c] - w[0].1[c]).abs();
            assert!(step <= 100.0 * h * (1.0 + 1e-9), "row {k}: |Δrate| = {step} °/s");
            assert!(w[1].1[c].abs() <= 50.0 * (1.0 + 1e-9), "row {k}");
        }
    }
    let (ea, ex, ey) = (col("error_attitude_deg"), col("error_x"), col("error_y"));
    let kappa = col("kappa");
    let mut reconfiguring = 0;
    for (k, (track, r)) in rows.iter().enumerate() {
        if *track {
            assert!(r[ea].abs().to_radians() <= 1e-9, "row {k}: {}", r[ea]);
            assert!(r[ex].abs() <= 1e-9 && r[ey].abs() <= 1e-9, "row {k}");
            assert!(r[kappa] >= 0.05, "row {k}: κ {}", r[kappa]);
        } else {
            // While reconfiguring the desired pose is the trigger pose, held: the error is the
            // excursion.
            reconfiguring += 1;
            assert!(r[ex].hypot(r[ey]) <= 1.0, "row {k}: {} m", r[ex].hypot(r[ey]));
            assert!(r[ea].abs() <= 10.0, "row {k}: {}°", r[ea]);
        }
    }
    assert!(reconfiguring as f64 >= 1000.0 * (added - 1.0), "{reconfiguring} rows");
}
