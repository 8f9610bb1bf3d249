//! The spatial plan's contract on a robot other than the examples': a PUMA-560-like arm with a
//! spherical wrist (`tests/data/puma560_on_satellite.urdf`) whose path turns `q5` through 0.
//! For `none`, `qsm` and `lookahead` a completed plan tracks every record to 1e-9 m and rad
//! (at a coarse step too, and between the samples of a slowed clock), keeps κ ≥ κ0 and the rate
//! limit; a plan that cannot go on stops with one of the typed classes — a joint range that every
//! loop leaves and an excursion bound every loop exceeds are `limit` stops, not solver failures.

use crate::common::{Csv, data, ffsr_within, num};
use serde_json::Value;
use std::path::Path;
use std::time::Duration;

/// κ0 of the scenarios: 0.3 κ at the start pose.
const THRESHOLD: f64 = 0.002521;

/// κ0 of the heavy-base variant (0.3 κ at its start pose).
const HEAVY_THRESHOLD: f64 = 0.005516;

/// The PUMA scenario: the tool turned about the `q5` axis so that `q5` goes from 12° to −12°
/// in 10 s (the displacement and rotation of the fixed-base arm between the two), at `step`,
/// with `limits` as the `[limits]` table's lines and `urdf` the robot file.
fn scenario(dir: &Path, urdf: &str, step: f64, limits: &str) -> String {
    scenario_at(dir, urdf, step, limits, THRESHOLD)
}

/// [`scenario`] at κ0 = `threshold`.
fn scenario_at(dir: &Path, urdf: &str, step: f64, limits: &str, threshold: f64) -> String {
    let text = format!(
        "robot = \"{urdf}\"\nee_frame = \"tool\"\nstep = {step}\nfeedback_gain = 10.0\n\
         max_joint_rate_deg_s = 50.0\n[limits]\n{limits}\n[initial]\n\
         joints_deg = [10, -40, 20, 30, 12, 10]\n[path]\n\
         waypoints = [{{ t = 10, displacement = [0.0369359, -0.0145991, 0.0123166], \
         rotation_deg = [-7.49579, -22.427, -4.10424] }}]\n\
         [method]\nname = \"qsm\"\nthreshold = {threshold}\n"
    );
    let file = dir.join(format!("s{}.toml", std::fs::read_dir(dir).unwrap().count()));
    std::fs::write(&file, text).unwrap();
    file.to_str().unwrap().to_string()
}

/// Runs `ffsr plan` on `f` with `extra`, within a minute (a hang is a defect), exit code 0.
fn plan(f: &str, out: &Path, extra: &[&str]) -> Value {
    let mut args =
        vec!["plan", "--scenario", f, "--out", out.to_str().unwrap(), "--format", "json"];
    args.extend_from_slice(extra);
    let o = ffsr_within(&args, None, None, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && !err.contains("panicked"), "{args:?}: {err}");
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The contract of one run of `method` (`out` its folder, `s` its summary).
fn check(method: &str, s: &Value, out: &Path) {
    check_at(method, s, out, THRESHOLD)
}

/// [`check`] at κ0 = `threshold`.
fn check_at(method: &str, s: &Value, out: &Path, threshold: f64) {
    let what = format!("{method}: {}", s["stop_reason"]);
    if s["completed"] != true {
        let class = s["stop_class"].as_str().unwrap_or("none");
        assert!(
            ["singular", "no_escape", "workspace", "limit", "reconfiguration_limit"]
                .contains(&class),
            "{what}: stop_class {class}"
        );
        return;
    }
    // Every tracking record on the path, recomputed from the CSV's columns as written.
    let csv = Csv::trajectory(out);
    let has_phase = csv.header.iter().any(|h| h == "phase");
    for r in 0..csv.rows.len() {
        if has_phase && csv.phase(r) != "track" {
            continue;
        }
        let (p, o) =
            (csv.num(r, "error_position_m"), csv.num(r, "error_orientation_deg").to_radians());
        assert!(p <= 1e-9 && o <= 1e-9, "{what}: t {}: {p} m, {o} rad", csv.num(r, "t"));
        if method != "none" {
            assert!(csv.num(r, "kappa") >= threshold, "{what}: t {}", csv.num(r, "t"));
        }
    }
    if method != "none" {
        assert!(num(&s["max_joint_rate_deg_s"]) <= 50.0 * (1.0 + 1e-9), "{what}");
        // Joint torques are reported against the URDF efforts; every other limit holds.
        let held =
            s["limit_violations"].as_array().unwrap().iter().all(|v| v["limit"] == "joint_torque");
        assert!(held, "{what}: {}", s["limit_violations"]);
    }
}

#[test]
fn a_spherical_wrist_through_q5_zero_keeps_the_contract_for_every_method() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = data("puma560_on_satellite.urdf");
    // A coarse step (5 ms): RK4 alone leaves up to 1e-6 rad beside the singularity (κ ≈ 2e-5),
    // which the projection of each step removes.
    let f = scenario(dir.path(), &urdf, 0.005, "");
    for (method, extra) in [
        ("none", &[][..]),
        ("qsm", &[][..]),
        ("qsm", &["--target", "max_kappa"][..]),
        ("lookahead", &[][..]),
    ] {
        let out = dir.path().join(format!("{method}{}", extra.len()));
        let mut args = vec!["--method", method];
        args.extend_from_slice(extra);
        let s = plan(&f, &out, &args);
        check(method, &s, &out);
        // The path passes the singularity at κ ≈ 2e-5 (above none's floor): none tracks it, qsm
        // and lookahead reconfigure once.
        assert_eq!(s["completed"], true, "{method}: {}", s["stop_reason"]);
        let loops = s["reconfigurations"].as_array().map_or(0, Vec::len);
        assert_eq!(loops, usize::from(method != "none"), "{method}");
    }
    // On a slowed clock (an acceleration limit): the records between the clock's samples stay
    // on the path (the Hermite interpolant alone is 2e-7 m off).
    let f = scenario(dir.path(), &urdf, 0.005, "joint_accel_deg_s2 = 100");
    for method in ["none", "qsm"] {
        let out = dir.path().join(format!("{method}-clocked"));
        let s = plan(&f, &out, &["--method", method]);
        check(method, &s, &out);
        assert_eq!(s["completed"], true, "{method}: {}", s["stop_reason"]);
    }
}

#[test]
fn joint_ranges_every_loop_leaves_and_an_excursion_bound_every_loop_exceeds_are_limit_stops() {
    let dir = tempfile::tempdir().unwrap();
    // Each joint's URDF range 8° beyond the path's own span of it.
    let mut text = std::fs::read_to_string(data("puma560_on_satellite.urdf")).unwrap();
    let (q0, q1) = ([10.0, -40.0, 20.0, 30.0, 12.0, 10.0], [10.0, -40.0, 20.0, 30.0, -12.0, 10.0]);
    for (a, b) in q0.iter().zip(&q1) {
        let (lo, hi) = (f64::min(*a, *b) - 8.0, f64::max(*a, *b) + 8.0);
        let range =
            format!("<limit lower=\"{}\" upper=\"{}\"", f64::to_radians(lo), f64::to_radians(hi));
        text = text.replacen("<limit lower=\"-6.2832\" upper=\"6.2832\"", &range, 1);
    }
    let tight = dir.path().join("tight.urdf");
    std::fs::write(&tight, text).unwrap();
    let f = scenario(dir.path(), tight.to_str().unwrap(), 0.02, "");
    for method in ["qsm", "lookahead"] {
        let out = dir.path().join(format!("ranges-{method}"));
        let s = plan(&f, &out, &["--method", method]);
        check(method, &s, &out);
        assert_eq!(s["stop_class"], "limit", "{method}: {}", s["stop_reason"]);
        let why = s["stop_reason"].as_str().unwrap();
        assert!(why.contains("joint ranges") && why.contains("URDF range"), "{why}");
    }
    // Every loop of this pose moves the tool by decimetres: a 5 cm / 5° bound is never kept.
    let f = scenario(
        dir.path(),
        &data("puma560_on_satellite.urdf"),
        0.02,
        "excursion_m = 0.05\nexcursion_deg = 5",
    );
    let out = dir.path().join("excursion");
    let s = plan(&f, &out, &["--method", "qsm", "--target", "max_kappa"]);
    check("qsm", &s, &out);
    assert_eq!(s["stop_class"], "limit", "{}", s["stop_reason"]);
    assert!(s["stop_reason"].as_str().unwrap().contains("limits.excursion_m"));
}

#[test]
fn a_max_kappa_target_whose_loops_do_not_converge_gives_way_to_a_reachable_one() {
    // The same arm on a 50 t base: the best-κ configurations of the trigger pose lie 20° and
    // more of base rotation away, where no loop converges; the plan takes the reachable best
    // (fewer degrees first) instead of stopping as a solver failure.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(data("puma560_on_satellite.urdf")).unwrap().replace(
        "<mass value=\"80\"/>\n    <inertia ixx=\"8\" ixy=\"0\" ixz=\"0\" iyy=\"8.8\" iyz=\"0\" izz=\"7.2\"/>",
        "<mass value=\"50000\"/>\n    <inertia ixx=\"5000\" ixy=\"0\" ixz=\"0\" iyy=\"5500\" iyz=\"0\" izz=\"4500\"/>",
    );
    assert!(text.contains("50000"));
    let heavy = dir.path().join("heavy.urdf");
    std::fs::write(&heavy, text).unwrap();
    let f = scenario_at(dir.path(), heavy.to_str().unwrap(), 0.005, "", HEAVY_THRESHOLD);
    let out = dir.path().join("max_kappa");
    let s = plan(&f, &out, &["--method", "qsm", "--target", "max_kappa"]);
    check_at("qsm", &s, &out, HEAVY_THRESHOLD);
    assert_eq!(s["completed"], true, "{}", s["stop_reason"]);
    assert_eq!(s["reconfigurations"].as_array().unwrap().len(), 1);
}
