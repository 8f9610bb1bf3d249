//! The `[limits]` table of a spatial (URDF) scenario: parsing, `limit_violations` of the plan,
//! and the UR5 example's qsm plan under a declared joint-acceleration limit (the loop timed rest
//! to rest, tracking on a slowed clock at rest at both hand-overs).

use crate::common::{Csv, data, example, fails_with, ffsr, json, num};
use serde_json::Value;
use std::path::Path;

/// The UR5 example with qsm at a 10 ms step (the loop's time law does not depend on the
/// step; the assertions below hold at any) and `limits` (TOML lines) as its `[limits]` table.
fn scenario(dir: &Path, name: &str, limits: &str) -> String {
    let text = std::fs::read_to_string(example("ur5_satellite.toml"))
        .unwrap()
        .replace("../tests/data/ur5_on_satellite.urdf", &data("ur5_on_satellite.urdf"))
        .replace("step = 0.001", "step = 0.01")
        .replace("name = \"dls\"", "name = \"qsm\"")
        .replace("max_damping = 1e-3\n", "")
        .replace("[initial]", &format!("[limits]\n{limits}\n\n[initial]"));
    let f = dir.join(format!("{name}.toml"));
    std::fs::write(&f, text).unwrap();
    f.to_str().unwrap().to_string()
}

fn plan(scenario: &str, out: &Path) -> Value {
    json(&["plan", "--scenario", scenario, "--out", out.to_str().unwrap(), "--format", "json"])
}

const ACCEL: f64 = 100.0;
const STEP: f64 = 0.01;

#[test]
fn ur5_qsm_loop_runs_rest_to_rest_under_a_declared_acceleration_limit() {
    let dir = tempfile::tempdir().unwrap();
    let free = plan(&scenario(dir.path(), "free", ""), &dir.path().join("free"));
    let out = dir.path().join("limited");
    let s = plan(&scenario(dir.path(), "limited", "joint_accel_deg_s2 = 100"), &out);
    assert_eq!(s["completed"], true, "{}", s["stop_reason"]);
    assert_eq!(s["settings"]["limits"]["joint_accel_deg_s2"], ACCEL);
    let r = s["reconfigurations"].as_array().unwrap();
    assert_eq!(r.len(), 1);
    let c = &r[0];
    assert!(num(&c["loop_closure_error"]["position_m"]) <= 1e-9);
    assert!(num(&c["loop_closure_error"]["orientation_deg"]).to_radians() <= 1e-9);
    assert!(num(&s["max_joint_rate_deg_s"]) <= 50.0 * (1.0 + 1e-9));
    // The rest-to-rest loop cannot be faster than the rate-optimal one, which starts and
    // ends at the rate limit.
    let (t0, d) = (num(&c["t_start"]), num(&c["duration"]));
    let d_free = num(&free["reconfigurations"][0]["duration"]);
    assert!(d > d_free, "{d} vs {d_free}");
    assert_eq!(num(&s["reconfiguration_time"]), d);
    // From the recorded trajectory, by our own finite differences: inside the loop every
    // chord of the rates and every second difference of the joints keeps 100 °/s², and the
    // loop leaves and reaches rest (its first and last records within one step of it).
    let csv = Csv::trajectory(&out);
    let t = csv.nums("t");
    let loop_rows: Vec<usize> = (0..t.len()).filter(|&k| csv.phase(k) == "reconfigure").collect();
    assert!(loop_rows.len() as f64 >= d / STEP - 1.5, "{} rows", loop_rows.len());
    for j in 1..=6 {
        let q = csv.nums(&format!("q{j}_deg"));
        let qd = csv.nums(&format!("qd{j}_deg_s"));
        for w in loop_rows.windows(2) {
            let chord = (qd[w[1]] - qd[w[0]]).abs() / (t[w[1]] - t[w[0]]);
            assert!(chord <= ACCEL * (1.0 + 1e-9), "joint {j} at t = {}: {chord}", t[w[1]]);
        }
        for w in loop_rows.windows(3) {
            let d2 = (q[w[2]] - 2.0 * q[w[1]] + q[w[0]]).abs() / (STEP * STEP);
            assert!(d2 <= ACCEL * (1.0 + 1e-6), "joint {j} at t = {}: {d2}", t[w[1]]);
        }
        for k in [loop_rows[0], *loop_rows.last().unwrap()] {
            assert!(qd[k].abs() <= ACCEL * STEP * (1.0 + 1e-9), "joint {j} at {}: {}", t[k], qd[k]);
        }
    }
    // Tracking comes to rest at the trigger and starts from rest after the loop (a slowed
    // path clock): nothing is over a limit, and the chords of the recorded rates keep the
    // limit across both hand-overs too; the clock never runs ahead of the path (τ ≤ t less
    // the loop) and the path is tracked to its end.
    assert!(s["limit_violations"].as_array().unwrap().is_empty(), "{}", s["limit_violations"]);
    let tau = csv.nums("tau");
    let first = loop_rows[0];
    let last = *loop_rows.last().unwrap();
    for j in 1..=6 {
        let qd = csv.nums(&format!("qd{j}_deg_s"));
        for k in 1..t.len() {
            let chord = (qd[k] - qd[k - 1]).abs() / (t[k] - t[k - 1]);
            assert!(chord <= ACCEL * (1.0 + 1e-9), "joint {j} at t = {}: {chord}", t[k]);
        }
        assert_eq!(qd[first - 1], 0.0, "joint {j} at the trigger");
        assert_eq!(qd[last + 1], 0.0, "joint {j} at the resume");
    }
    for k in 0..t.len() {
        let paused = if t[k] > t0 + d - 1e-9 { d } else { 0.0 };
        assert!(tau[k] <= t[k] - paused + 1e-9, "t = {}: τ {}", t[k], tau[k]);
    }
    assert_eq!(*tau.last().unwrap(), 10.0);
    let total = num(&s["total_time"]);
    assert!(total > 10.0 + d, "the clock adds time: {total}");
    // The trigger record is the last before the loop, at the reported start.
    assert!((t[first - 1] - t0).abs() < 1e-9, "{} vs {t0}", t[first - 1]);
    // Without the table the loop is the rate-optimal one and no acceleration is checked.
    assert!(free["limit_violations"].as_array().unwrap().is_empty());
    assert!(free["settings"]["limits"]["joint_accel_deg_s2"].is_null());
}

#[test]
fn ur5_dls_under_an_acceleration_limit_runs_on_a_slowed_clock() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("dls");
    let scenario = scenario(dir.path(), "dls", "joint_accel_deg_s2 = 20");
    let text = std::fs::read_to_string(&scenario).unwrap();
    let text = text.replace("name = \"qsm\"", "name = \"dls\"\nmax_damping = 1e-3");
    std::fs::write(&scenario, text).unwrap();
    let s = plan(&scenario, &out);
    assert_eq!(s["method"], "dls");
    assert_eq!(s["completed"], true, "{}", s["stop_reason"]);
    assert!(s["limit_violations"].as_array().unwrap().is_empty(), "{}", s["limit_violations"]);
    // The trajectory has the slowed clock: τ reaches the path's 10 s later than t does.
    let csv = Csv::trajectory(&out);
    let (t, tau) = (csv.nums("t"), csv.nums("tau"));
    assert_eq!(*tau.last().unwrap(), 10.0);
    assert!(*t.last().unwrap() > 10.0 && num(&s["total_time"]) == *t.last().unwrap());
    assert!(t.iter().zip(&tau).all(|(t, tau)| tau <= t));
}

/// `∠(R0(t_{k−1}), R0(t_k)) / Δt` from the recorded base quaternions, °/s, per row `k ≥ 1`.
fn base_rate_chords(csv: &Csv) -> Vec<f64> {
    let t = csv.nums("t");
    let cols: Vec<Vec<f64>> =
        ["base_qw", "base_qx", "base_qy", "base_qz"].iter().map(|c| csv.nums(c)).collect();
    (1..t.len())
        .map(|k| {
            let dot: f64 = cols.iter().map(|c| c[k] * c[k - 1]).sum();
            2.0 * dot.abs().min(1.0).acos().to_degrees() / (t[k] - t[k - 1])
        })
        .collect()
}

#[test]
fn a_base_rate_and_an_excursion_bound_are_kept() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tight");
    let s = plan(&scenario(dir.path(), "tight", "base_rate_deg_s = 3"), &out);
    assert_eq!(s["completed"], true, "{}", s["stop_reason"]);
    let v = s["limit_violations"].as_array().unwrap();
    let kinds: Vec<&str> = v.iter().map(|e| e["limit"].as_str().unwrap()).collect();
    assert!(kinds.is_empty(), "{v:?}");
    // The loop is timed under the base-rate limit and the tracking (which peaks at 3.9 °/s on
    // the path's own clock) runs on a clock slowed to it: it holds on every record pair (our
    // own chords of the recorded quaternions).
    let csv = Csv::trajectory(&out);
    let chords = base_rate_chords(&csv);
    let (mut track, mut looping) = (0.0f64, 0.0f64);
    for (k, w) in chords.iter().enumerate() {
        if csv.phase(k + 1) == "reconfigure" && csv.phase(k) == "reconfigure" {
            looping = looping.max(*w);
        } else {
            track = track.max(*w);
        }
    }
    assert!(looping <= 3.0 * (1.0 + 1e-9), "{looping}");
    assert!(track <= 3.0 * (1.0 + 1e-9) && track > 2.5, "{track}");
    // The clock slowed the tracking: more time than the path and the loop take.
    let loop_time = num(&s["reconfigurations"][0]["duration"]);
    assert!(num(&s["total_time"]) > num(&s["path_duration"]) + loop_time + 1e-3, "{s}");
    // No loop of this trigger keeps the tool within 1 µm of its pose: a `limit` stop at the
    // trigger (the loop taken without the bound moves it by decimetres).
    let taken = num(&s["reconfigurations"][0]["max_excursion"]["m"]);
    assert!(taken > 0.05, "{taken}");
    let limits = "base_rate_deg_s = 3\nexcursion_m = 1e-6\nexcursion_deg = 1e-6";
    let bounded = plan(&scenario(dir.path(), "bounded", limits), &dir.path().join("bounded"));
    assert_eq!(bounded["completed"], false);
    assert_eq!(bounded["stop_class"], "limit", "{}", bounded["stop_reason"]);
    let why = bounded["stop_reason"].as_str().unwrap();
    assert!(why.contains("limits.excursion_m") && why.contains("smallest excursion"), "{why}");
    assert!(bounded["reconfigurations"].as_array().unwrap().is_empty());
}

#[test]
fn the_limits_table_is_checked_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let run = |limits: &str, needle: &str| {
        let f = scenario(dir.path(), "bad", limits);
        fails_with(
            &["plan", "--scenario", &f, "--out", dir.path().join("o").to_str().unwrap()],
            needle,
        );
    };
    run("joint_accel_deg_s2 = -1", "limits.joint_accel_deg_s2");
    run("joint_accel_deg_s2 = 1e9", "limits.joint_accel_deg_s2");
    run("base_rate_deg_s = 0", "limits.base_rate_deg_s");
    run("excursion_deg = 400", "limits.excursion_deg");
    run("joint_torque_nm = 5", "limits.joint_torque_nm");
    run("joint_rate_deg_s = 40", "keep one");
    run("joint_acceleration = 1", "unknown field");
    assert!(!dir.path().join("o").exists());
}

/// With an acceleration limit the plan is C¹, and its clock and loops keep the URDF efforts
/// too: at 1e5 °/s² (far above what the efforts allow) the UR5 qsm plan drives its joints past
/// their efforts (150 and 28 N·m) when the URDF declares none, and keeps every joint within
/// its effort when it does, by the summary's torques (the inverse dynamics of the recorded
/// motion, not the planner's time-law rows).
#[test]
fn with_an_acceleration_limit_the_urdf_efforts_hold_too() {
    let dir = tempfile::tempdir().unwrap();
    let limits = "joint_accel_deg_s2 = 100000";
    let urdf = std::fs::read_to_string(data("ur5_on_satellite.urdf")).unwrap();
    let free_urdf = dir.path().join("no_efforts.urdf");
    std::fs::write(
        &free_urdf,
        urdf.replace("effort=\"150.0\"", "effort=\"0\"").replace("effort=\"28.0\"", "effort=\"0\""),
    )
    .unwrap();
    // At 1 ms: the records resolve the law's accelerations (at 10 ms their chords average
    // them out).
    let at_1ms = |name: &str, urdf: &str| {
        let f = scenario(dir.path(), name, limits);
        let text = std::fs::read_to_string(&f)
            .unwrap()
            .replace("step = 0.01", "step = 0.001")
            .replace(&data("ur5_on_satellite.urdf"), urdf);
        std::fs::write(&f, text).unwrap();
        f
    };
    let free = at_1ms("free", free_urdf.to_str().unwrap());
    let kept = at_1ms("kept", &data("ur5_on_satellite.urdf"));
    let efforts = [150.0, 150.0, 150.0, 28.0, 28.0, 28.0];
    let used = |s: &Value| {
        let peaks: Vec<f64> = s["joint_torque_peaks"].as_array().unwrap().iter().map(num).collect();
        peaks.iter().zip(efforts).map(|(p, e)| p / e).fold(0.0f64, f64::max)
    };
    let free = plan(&free, &dir.path().join("free"));
    assert_eq!(free["completed"], true, "{}", free["stop_reason"]);
    assert!(used(&free) > 1.5, "{}", free["joint_torque_peaks"]);
    let s = plan(&kept, &dir.path().join("kept"));
    assert_eq!(s["completed"], true, "{}", s["stop_reason"]);
    assert_eq!(s["limit_violations"], serde_json::json!([]));
    assert!(used(&s) <= 1.0 + 1e-9, "{}", s["joint_torque_peaks"]);
    // The efforts bind: some joint is driven close to its own, and the plan takes longer.
    assert!(used(&s) > 0.9, "{}", s["joint_torque_peaks"]);
    assert!(num(&s["total_time"]) > num(&free["total_time"]));
    assert_eq!(s["reconfigurations"].as_array().unwrap().len(), 1);
}

/// The text summary lists the violations of the JSON summary, the URDF efforts' included,
/// and says how to keep the efforts: a UR5 with efforts of 5 and 1 N·m, whose qsm plan at
/// 10 ms exceeds them without an acceleration limit.
#[test]
fn the_text_summary_lists_the_effort_violations_of_the_json_one() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = std::fs::read_to_string(data("ur5_on_satellite.urdf")).unwrap();
    let weak = dir.path().join("weak.urdf");
    let text =
        urdf.replace("effort=\"150.0\"", "effort=\"5\"").replace("effort=\"28.0\"", "effort=\"1\"");
    std::fs::write(&weak, text).unwrap();
    let f = scenario(dir.path(), "weak", "");
    let text = std::fs::read_to_string(&f)
        .unwrap()
        .replace(&data("ur5_on_satellite.urdf"), weak.to_str().unwrap());
    std::fs::write(&f, text).unwrap();
    let s = plan(&f, &dir.path().join("json"));
    let v = s["limit_violations"].as_array().unwrap();
    assert!(v.iter().any(|v| v["limit"] == "joint_torque"), "{v:?}");
    let out = ffsr(&["plan", "--scenario", &f, "--out", dir.path().join("text").to_str().unwrap()]);
    assert!(out.status.success());
    let printed = String::from_utf8(out.stdout).unwrap();
    assert!(printed.contains(&format!("declared limits not kept: {}", v.len())), "{printed}");
    for v in v {
        assert!(printed.contains(v["text"].as_str().unwrap()), "{printed}");
    }
    assert!(printed.contains("joint_accel_deg_s2"), "{printed}");
}
