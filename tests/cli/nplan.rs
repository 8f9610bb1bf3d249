//! `ffsr plan` on planar robots of other lengths than three: the four-link example with
//! `nullspace` and `dls` (n joint columns in trajectory.csv, torques skipped with the reason
//! in summary.json), the two-link position task, and the exit-2 refusals of the methods that
//! need three links.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ffsr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ffsr")).args(args).output().unwrap()
}

fn example(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name).display().to_string()
}

fn out_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ffsr_cli_nplan_{}_{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Plans `scenario` with extra `args` into a fresh folder: the summary and the CSV rows as
/// (header, numeric cells by column name).
fn plan(tag: &str, scenario: &str, args: &[&str]) -> (Value, Vec<String>, Vec<Vec<String>>) {
    let dir = out_dir(tag);
    let d = dir.display().to_string();
    let mut all = vec!["plan", "--scenario", scenario, "--out", &d, "--format", "json"];
    all.extend(args);
    let out = ffsr(&all);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    let rows = lines.map(|l| l.split(',').map(str::to_string).collect()).collect();
    let _ = std::fs::remove_dir_all(&dir);
    (summary, header, rows)
}

fn column(header: &[String], rows: &[Vec<String>], name: &str) -> Vec<f64> {
    let i = header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"));
    rows.iter().map(|r| r[i].parse().unwrap()).collect()
}

#[test]
fn four_links_plan_with_nullspace_and_dls() {
    let scenario = example("planar4_line.toml");
    for method in ["nullspace", "dls"] {
        let (summary, header, rows) = plan(method, &scenario, &["--method", method]);
        assert_eq!(summary["completed"], Value::Bool(true), "{summary}");
        assert!(
            header.contains(&"theta4_deg".to_string()) && header.contains(&"rate4_deg_s".into())
        );
        assert!(!header.contains(&"theta5_deg".to_string()));
        assert!(rows.iter().all(|r| r.len() == header.len()), "ragged CSV");
        let kappa = column(&header, &rows, "kappa");
        let kmin = kappa.iter().copied().fold(f64::INFINITY, f64::min);
        let err = ["error_x", "error_y"]
            .iter()
            .flat_map(|c| column(&header, &rows, c))
            .chain(column(&header, &rows, "error_attitude_deg").iter().map(|v| v.to_radians()))
            .fold(0.0f64, |m, v| m.max(v.abs()));
        eprintln!("{method}: κ_min {kmin}, error {err:e}");
        assert!(err <= 1e-9, "{method}: tracking error {err:e}");
        if method == "nullspace" {
            let k0 = summary["threshold"].as_f64().unwrap();
            assert_eq!(summary["min_kappa"].as_f64(), Some(kmin));
            assert!(kmin >= k0, "κ_min {kmin} below κ0 {k0}");
        }
        let skipped = summary["torques_skipped"].as_str().unwrap();
        assert!(skipped.contains("this robot has 4 links"), "{skipped}");
    }
}

#[test]
fn two_links_track_a_position_path() {
    let (summary, header, rows) =
        plan("two", &example("planar2_position.toml"), &["--method", "none"]);
    assert_eq!(summary["completed"], Value::Bool(true), "{summary}");
    assert!(header.contains(&"theta2_deg".to_string()));
    assert!(!header.contains(&"theta3_deg".to_string()));
    let err = ["error_x", "error_y"]
        .iter()
        .flat_map(|c| column(&header, &rows, c))
        .fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(err <= 1e-9, "tracking error {err:e}");
}

#[test]
fn three_link_methods_exit_2_on_other_lengths() {
    for (scenario, method, links) in [
        ("planar4_line.toml", "qsm", 4),
        ("planar4_line.toml", "lookahead", 4),
        ("planar2_position.toml", "qsm", 2),
        ("planar2_position.toml", "lookahead", 2),
        ("planar2_position.toml", "nullspace", 2),
    ] {
        let dir = out_dir(&format!("refuse_{method}_{links}"));
        let d = dir.display().to_string();
        let out =
            ffsr(&["plan", "--scenario", &example(scenario), "--method", method, "--out", &d]);
        assert_eq!(out.status.code(), Some(2), "{scenario} {method}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!("'{method}' does not apply to this robot ({links} links")),
            "{err}"
        );
        assert!(!dir.exists(), "{method}: an output folder was written");
    }
}
