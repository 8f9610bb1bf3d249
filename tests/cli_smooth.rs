//! `ffsr plan` with `[limits] joint_accel_deg_s2`: a C¹ plan is planned and written, and the
//! written trajectory keeps the limits (read back from the CSV, independently of the library).

use std::process::Command;

#[test]
fn a_scenario_with_an_acceleration_limit_plans_a_c1_motion() {
    let example =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/paper.toml"))
            .unwrap();
    let line = example.lines().find(|l| l.starts_with("max_joint_rate_deg_s")).unwrap();
    let text = example.replace(line, "[limits]\njoint_rate_deg_s = 50\njoint_accel_deg_s2 = 100\n");
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("smooth.toml");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_ffsr"))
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
