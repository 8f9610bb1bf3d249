//! End-to-end tests of `ffsr study`: a fixed-seed study of 50 cases whose every stop is checked
//! against an independent computation (e.g. `no_escape` by a brute-force scan of the fiber),
//! replays of case files through `ffsr plan` that reproduce their rows exactly, and
//! byte-identical outputs for different thread counts.

use super::common::{ffsr, parse_csv, tree};
use ffsr::ik::{Branch, position_ik};
use ffsr::{Pose, Robot, State};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const SEED: u64 = 11;
const CASES: usize = 50;
const KAPPA0: f64 = 0.05;

/// The fixed-seed study, run once for all tests: (folder, summary printed with --format json).
fn study() -> &'static (PathBuf, Value) {
    static STUDY: OnceLock<(PathBuf, Value)> = OnceLock::new();
    STUDY.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("study-{SEED}"));
        let _ = std::fs::remove_dir_all(&dir);
        let (seed, cases) = (SEED.to_string(), CASES.to_string());
        let o = ffsr(&[
            "study",
            "--cases",
            &cases,
            "--seed",
            &seed,
            "--threads",
            "2",
            "--out",
            dir.to_str().unwrap(),
            "--format",
            "json",
        ]);
        assert!(o.status.success(), "study failed: {}", String::from_utf8_lossy(&o.stderr));
        let summary: Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
        let file: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary, file, "stdout is summary.json");
        (dir, summary)
    })
}

/// `cases.csv` as maps from column name to field.
fn rows(dir: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let table = parse_csv(&std::fs::read_to_string(dir.join("cases.csv")).unwrap());
    let header = table[0].clone();
    table[1..]
        .iter()
        .map(|r| {
            assert_eq!(r.len(), header.len(), "{r:?}");
            header.iter().cloned().zip(r.iter().cloned()).collect()
        })
        .collect()
}

fn num(row: &std::collections::HashMap<String, String>, col: &str) -> f64 {
    row[col].parse().unwrap_or_else(|_| panic!("{col} = '{}' is not a number", row[col]))
}

/// The largest κ over the fiber of `pose`, by brute force: base attitudes every 0.01°, both
/// elbow branches of the position IK, each solution checked against direct kinematics.
fn brute_max_kappa(robot: &Robot, pose: &Pose) -> f64 {
    let mut best = f64::NEG_INFINITY;
    let n = 36_000;
    for k in 0..n {
        let phi0 = -std::f64::consts::PI + std::f64::consts::TAU * k as f64 / n as f64;
        for b in Branch::BOTH {
            if let Ok(s) = position_ik(robot, pose, phi0, b) {
                let p = robot.pose(&s);
                assert!((p.x - pose.x).abs() < 1e-9 && (p.y - pose.y).abs() < 1e-9);
                best = best.max(robot.kappa(&s).unwrap());
            }
        }
    }
    best
}

#[test]
fn summary_counts_and_avoidance_fraction() {
    let (dir, s) = study();
    assert_eq!(s["cases"], CASES);
    assert_eq!(s["seed"], SEED);
    let all = rows(dir);
    assert_eq!(all.len(), 3 * CASES);
    for m in ["none", "dls", "qsm"] {
        let r = &s["results"][m];
        let mine: Vec<_> = all.iter().filter(|r| r["method"] == m).collect();
        assert_eq!(r["cases"], mine.len());
        let done = mine.iter().filter(|r| r["completed"] == "true").count();
        assert_eq!(r["completed"], done);
        let classes = r["stop_classes"].as_object().unwrap();
        let total: u64 = classes.values().map(|v| v.as_u64().unwrap()).sum();
        assert_eq!(total as usize + done, mine.len(), "{m}: classes {classes:?}");
        for (c, n) in classes {
            assert_eq!(
                mine.iter().filter(|r| r["stop_class"] == *c).count() as u64,
                n.as_u64().unwrap()
            );
        }
    }
    // The study tests avoidance: plain RMRC goes below κ0 in at least a third of the cases.
    let below =
        all.iter().filter(|r| r["method"] == "none" && r["went_below_threshold"] == "true").count();
    assert_eq!(s["none_below_threshold"]["cases"], below);
    assert!(3 * below >= CASES, "none went below κ0 in only {below} of {CASES} cases");
    // Every case file exists.
    for i in 0..CASES {
        assert!(dir.join("cases").join(format!("{i:04}.toml")).is_file());
    }
}

#[test]
fn limit_violations_column_counts_the_rate_limit() {
    // Study cases declare only the 50 °/s joint-rate limit (no other limit, no joint ranges):
    // a row has one violation exactly when its largest joint rate is above it.
    let (dir, _) = study();
    for r in rows(dir) {
        let over = num(&r, "max_joint_rate_deg_s") > 50.0 * (1.0 + 1e-9);
        assert_eq!(r["limit_violations"], if over { "1" } else { "0" }, "{r:?}");
    }
}

#[test]
fn qsm_has_no_solver_failures() {
    let (dir, s) = study();
    let failures: Vec<String> = rows(dir)
        .into_iter()
        .filter(|r| r["method"] == "qsm" && r["stop_class"] == "solver")
        .map(|r| format!("case {}: {}", r["case"], r["stop_reason"]))
        .collect();
    assert!(failures.is_empty(), "qsm solver failures:\n{}", failures.join("\n"));
    assert_eq!(s["results"]["qsm"]["stop_classes"]["solver"], 0);
}

/// The RMRC joint rates `θ̇ = J_g⁻¹ (Ẋ_d + K (X_d − X_e))` at `state` and path time `tau`,
/// from the general `J_g` (not the planner's unrolled kernel) by Cramer's rule, rad/s.
fn rmrc_rates(scenario: &ffsr::planner::Scenario, state: &State, tau: f64) -> [f64; 3] {
    let (xd, vd) = scenario.path.sample(tau);
    let p = scenario.robot.pose(state);
    let k = scenario.options.feedback_gain;
    let v = [
        vd[0] + k * (xd.attitude - p.attitude),
        vd[1] + k * (xd.x - p.x),
        vd[2] + k * (xd.y - p.y),
    ];
    let j = scenario.robot.jacobian3(state).unwrap();
    let det3 = |c: [[f64; 3]; 3]| {
        c[0][0] * (c[1][1] * c[2][2] - c[1][2] * c[2][1])
            - c[0][1] * (c[1][0] * c[2][2] - c[1][2] * c[2][0])
            + c[0][2] * (c[1][0] * c[2][1] - c[1][1] * c[2][0])
    };
    let m: [[f64; 3]; 3] = std::array::from_fn(|r| std::array::from_fn(|c| j[(r, c)]));
    let d = det3(m);
    std::array::from_fn(|col| {
        let mut a = m;
        for (row, vr) in v.iter().enumerate() {
            a[row][col] = *vr;
        }
        det3(a) / d
    })
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, r| if r.is_nan() { f64::INFINITY } else { m.max(r.abs()) })
}

fn rmrc_rate(scenario: &ffsr::planner::Scenario, state: &State, tau: f64) -> f64 {
    max_abs(&rmrc_rates(scenario, state, tau))
}

/// Every stop is what its class says, checked on the replanned case by computations that do
/// not use the planner's classification: κ from `J_g` itself, a brute-force scan of the fiber
/// (IK over 36 000 base attitudes, both branches), RMRC rates from the general Jacobian.
#[test]
fn every_stop_class_is_true() {
    use ffsr::planner::Stop;
    let (dir, _) = study();
    let mut seen = std::collections::BTreeMap::new();
    for r in rows(dir) {
        if r["completed"] == "true" {
            assert_eq!(r["stop_class"], "", "{r:?}");
            continue;
        }
        *seen.entry((r["method"].clone(), r["stop_class"].clone())).or_insert(0) += 1;
        let i: usize = r["case"].parse().unwrap();
        let case = ffsr::study::generate_case(SEED, i);
        let scenario = case.scenario(&r["method"]).unwrap();
        let plan = scenario.run().expect("a stop is a plan");
        let robot = &scenario.robot;
        let stop = plan.stop.clone().expect("a stopped plan says why");
        assert_eq!(stop.class().name(), r["stop_class"], "case {i}");
        assert_eq!(stop.to_string(), r["stop_reason"], "case {i}");
        let what = format!("case {i} {}: {stop}", r["method"]);
        let last = plan.records.last().unwrap();
        let state = last.state();
        match &stop {
            Stop::Singular { .. } | Stop::Diverged { .. } => {
                // The singular blow-up: κ at the last state (from J_g) below none's floor, or
                // RMRC rates there beyond the blow-up limit, or det J_g changed sign.
                let det = robot.jacobian_det(&state).unwrap();
                let det0 = robot.jacobian_det(&scenario.initial).unwrap();
                let rate = rmrc_rate(&scenario, &state, last.tau).to_degrees();
                assert!(
                    det.abs() < 1e-3 || rate > 1e4 || det * det0 < 0.0,
                    "{what}: κ = {}, rate {rate} °/s",
                    det.abs()
                );
            }
            Stop::NoEscape { .. } => {
                // At the trigger (the last record) no configuration of the pose has κ ≥ κ0.
                assert!(robot.kappa(&state).unwrap() < KAPPA0, "{what}");
                let best = brute_max_kappa(robot, &last.pose);
                assert!(best < KAPPA0, "{what}: the fiber reaches κ = {best} ≥ κ0");
            }
            Stop::Workspace { tau, .. } => {
                // No base attitude of the scan reaches the desired pose there.
                let p = scenario.path.pose(*tau);
                assert_eq!(brute_max_kappa(robot, &p), f64::NEG_INFINITY, "{what}");
            }
            Stop::JointRateLimit { t, limit, .. } => {
                // Dated at the plan's end, after the reconfiguration's time.
                assert_eq!(*t, last.t, "{what}");
                // Right after a reconfiguration (no target that resumes could be reached), the
                // RMRC rate within the next step passes the limit (the planner predicts the
                // step end; here: the rate at the state after one explicit Euler step, an
                // O(h²) estimate of it, or at the state itself).
                assert_eq!(
                    plan.records[plan.records.len() - 1].phase,
                    ffsr::planner::Phase::Reconfigure
                );
                let h = scenario.options.step;
                let q = rmrc_rates(&scenario, &state, last.tau);
                let r_now = max_abs(&q);
                let base = robot.base_rate(&state, &q);
                let next = State::new(
                    state.base_attitude + h * base,
                    (0..3).map(|j| state.joints[j] + h * q[j]).collect(),
                );
                let r_next = rmrc_rate(&scenario, &next, last.tau + h);
                assert!(r_now.max(r_next) > limit * (1.0 - 1e-3), "{what}: {r_now} {r_next}");
            }
            Stop::ReconfigurationLimit { count, .. } => {
                assert_eq!(plan.reconfigurations.len(), *count, "{what}");
                let ffsr::planner::Method::Qsm(ffsr::planner::QsmOptions {
                    max_reconfigurations,
                    ..
                }) = scenario.method
                else {
                    panic!("{what}: only qsm reconfigures")
                };
                assert_eq!(*count, max_reconfigurations, "{what}");
            }
            Stop::Solver { .. } => {
                assert_ne!(r["method"], "qsm", "qsm solver failures are checked elsewhere");
                panic!("{what}: a solver stop outside qsm");
            }
            other => panic!("{what}: unknown stop {other:?}"),
        }
    }
    eprintln!("stops checked: {seen:?}");
}

#[test]
fn replaying_a_case_file_reproduces_its_rows() {
    let (dir, _) = study();
    let all = rows(dir);
    // For each method: the first completed case with a reconfiguration (else any completed
    // one) and the first stopped one.
    let mut picked = Vec::new();
    for m in ["none", "dls", "qsm"] {
        let mine: Vec<_> = all.iter().filter(|r| r["method"] == m).collect();
        let done = mine
            .iter()
            .find(|r| r["completed"] == "true" && r["reconfigurations"] != "0")
            .or_else(|| mine.iter().find(|r| r["completed"] == "true"));
        picked.extend(done.copied());
        picked.extend(mine.iter().find(|r| r["completed"] == "false").copied());
    }
    assert!(picked.len() >= 3);
    for r in picked {
        let file = dir.join("cases").join(format!("{:0>4}.toml", r["case"]));
        let out = tempfile::tempdir().unwrap();
        let o = ffsr(&[
            "plan",
            "--scenario",
            file.to_str().unwrap(),
            "--method",
            &r["method"],
            "--out",
            out.path().to_str().unwrap(),
            "--format",
            "json",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s: Value = serde_json::from_slice(&o.stdout).unwrap();
        let g = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{k}: {}", s[k]));
        let what = format!("case {} {}", r["case"], r["method"]);
        assert_eq!(s["completed"].as_bool().unwrap().to_string(), r["completed"], "{what}");
        assert_eq!(s["stop_class"].as_str().unwrap_or(""), r["stop_class"], "{what}");
        assert_eq!(s["stop_reason"].as_str().unwrap_or(""), r["stop_reason"], "{what}");
        assert_eq!(g("min_tracking_kappa"), num(r, "min_tracking_kappa"), "{what}");
        assert_eq!(g("total_time"), num(r, "total_time"), "{what}");
        assert_eq!(g("total_time") - g("path_time"), num(r, "added_time"), "{what}");
        assert_eq!(g("max_joint_rate_deg_s"), num(r, "max_joint_rate_deg_s"), "{what}");
        let e = &s["max_tracking_error"];
        let pos = e["x"].as_f64().unwrap().max(e["y"].as_f64().unwrap());
        assert_eq!(pos, num(r, "max_tracking_error_m"), "{what}");
        assert_eq!(e["attitude_deg"].as_f64().unwrap(), num(r, "max_tracking_error_deg"), "{what}");
        assert_eq!(
            s["reconfigurations"].as_array().unwrap().len().to_string(),
            r["reconfigurations"],
            "{what}"
        );
    }
}

#[test]
fn outputs_are_byte_identical_for_any_thread_count() {
    let runs: Vec<_> = ["1", "3"]
        .iter()
        .map(|t| {
            let dir = tempfile::tempdir().unwrap();
            let o = ffsr(&[
                "study",
                "--cases",
                "9",
                "--seed",
                "5",
                "--threads",
                t,
                "--out",
                dir.path().to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            (tree(dir.path()), dir)
        })
        .collect();
    let (a, b) = (&runs[0].0, &runs[1].0);
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    assert!(a.contains_key("cases.csv") && a.contains_key("index.html"));
    assert_eq!(a.keys().filter(|k| k.starts_with("cases/")).count(), 9);
    for (k, v) in a {
        assert!(v == &b[k], "{k} differs between 1 and 3 threads");
    }
}

#[test]
fn bad_arguments_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    for (args, msg) in [
        (vec!["--cases", "0"], "--cases must be in [1, 10000], got 0"),
        (vec!["--threads", "0"], "--threads must be in [1, 256], got 0"),
        (vec!["--methods", "none,magic"], "unknown method 'magic'"),
    ] {
        let mut all = vec!["study", "--out", out];
        all.extend(args);
        let o = ffsr(&all);
        assert_eq!(o.status.code(), Some(2), "{all:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(msg), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}
