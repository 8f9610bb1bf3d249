//! The paper scenario's plans (Sec. 6: paper robot, state S, the Eqs. 85–90 path, default
//! options) for all six methods, and qsm under the `paper-smooth` limits, against summaries
//! recorded from the planner as it was before its tracking loops became one engine
//! (`tests/data/engine_regression/paper.json`). Every number that matters is compared to
//! 1e-12 (relative above magnitude 1): completion, the stop (class, text, time), min κ, the
//! largest and final tracking errors, total and added time, every reconfiguration (times,
//! trigger, κ before and after, end state, rank, pieces), the final state and a few records
//! spread over the plan.
//!
//! The data is reproduced by the ignored test `record_engine_regression` (`cargo test -p ffsr
//! --test engine_regression -- --ignored record_engine_regression`); recording anew is only
//! right when a change of the numbers is intended and understood.

use ffsr::planner::{Plan, Record, Scenario, Stop};
use serde_json::{Value, json};

/// The cases: a name and its scenario.
fn cases() -> Vec<(String, Scenario)> {
    let mut out: Vec<(String, Scenario)> =
        ["none", "dls", "qsm", "lookahead", "timescale", "fixedbase"]
            .into_iter()
            .map(|m| (m.to_string(), Scenario::paper(m).unwrap()))
            .collect();
    out.push(("qsm paper-smooth".into(), Scenario::paper_smooth("qsm").unwrap()));
    out
}

/// Records sampled per plan (first and last included, evenly by index between).
const SAMPLES: usize = 9;

/// The global time of a stop, if it has one.
fn stop_time(stop: &Stop) -> Option<f64> {
    match stop {
        Stop::Singular { t, .. }
        | Stop::Diverged { t, .. }
        | Stop::ClockStalled { t, .. }
        | Stop::Unresolved { t, .. }
        | Stop::NoEscape { t, .. }
        | Stop::NoEscapeAhead { t, .. }
        | Stop::JointRateLimit { t, .. }
        | Stop::JointRange { t, .. }
        | Stop::NoTargetInRanges { t, .. }
        | Stop::JointRangePath { t, .. }
        | Stop::ReconfigurationLimit { t, .. }
        | Stop::RecordBudget { t, .. }
        | Stop::TimeLaw { t, .. } => Some(*t),
        _ => None,
    }
}

/// The variant's name (the first word of its `Debug`).
fn stop_kind(stop: &Stop) -> String {
    format!("{stop:?}").split([' ', '{', '(']).next().unwrap().to_string()
}

fn record(r: &Record) -> Value {
    json!({
        "t": r.t,
        "tau": r.tau,
        "phase": r.phase.name(),
        "state": [r.base_attitude, r.joints[0], r.joints[1], r.joints[2]],
        "rates": r.rates,
        "base_rate": r.base_rate,
        "kappa": r.kappa,
        "error": r.error,
        "damping": r.damping,
    })
}

fn summary(plan: &Plan) -> Value {
    let n = plan.records.len();
    let picks: Vec<usize> = (0..SAMPLES).map(|i| i * (n - 1) / (SAMPLES - 1)).collect();
    let last = plan.records.last().unwrap();
    json!({
        "completed": plan.completed(),
        "stop_kind": plan.stop.as_ref().map(stop_kind),
        "stop_class": plan.stop_class().map(|c| c.name()),
        "stop_text": plan.stop_reason(),
        "stop_t": plan.stop.as_ref().and_then(stop_time),
        "singular_at": plan.singular_at(),
        "threshold": plan.threshold(),
        "records": n,
        "min_kappa": plan.min_kappa(),
        "min_tracking_kappa": plan.min_tracking_kappa(),
        "max_joint_rate": plan.max_joint_rate(),
        "max_tracking_error": plan.max_tracking_error(),
        "final_error": plan.final_error(),
        "total_time": plan.total_time(),
        "path_time": plan.path_time(),
        "added_time": plan.total_time() - plan.path_time(),
        "reconfiguration_time": plan.reconfiguration_time(),
        "reconfigurations": plan.reconfigurations.iter().map(|r| json!({
            "t_start": r.t_start,
            "t_end": r.t_end,
            "duration": r.duration,
            "tau": r.tau,
            "trigger": r.trigger.name(),
            "kappa_before": r.kappa_before,
            "kappa_after": r.kappa_after,
            "max_joint_rate": r.max_joint_rate,
            "end": [r.end.base_attitude, r.end.joints[0], r.end.joints[1], r.end.joints[2]],
            "harmonics": r.harmonics,
            "target_rank": r.target_rank,
            "pieces": r.pieces,
        })).collect::<Vec<_>>(),
        "final_state": [last.base_attitude, last.joints[0], last.joints[1], last.joints[2]],
        "sampled_records": picks.iter().map(|&i| json!({"index": i, "record": record(&plan.records[i])})).collect::<Vec<_>>(),
    })
}

fn data_path() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/engine_regression/paper.json")
}

/// Equal to 1e-12, relative above magnitude 1; strings, booleans and counts exactly.
fn compare(path: &str, want: &Value, got: &Value, diffs: &mut Vec<String>) {
    match (want, got) {
        (Value::Number(a), Value::Number(b)) if a.is_f64() || b.is_f64() => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            let tol = 1e-12 * a.abs().max(1.0);
            if !((a - b).abs() <= tol || a == b) {
                diffs.push(format!("{path}: recorded {a:e}, replanned {b:e}"));
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                diffs.push(format!("{path}: recorded {} items, replanned {}", a.len(), b.len()));
                return;
            }
            for (i, (a, b)) in a.iter().zip(b).enumerate() {
                compare(&format!("{path}[{i}]"), a, b, diffs);
            }
        }
        (Value::Object(a), Value::Object(b)) => {
            for (k, v) in a {
                match b.get(k) {
                    Some(w) => compare(&format!("{path}.{k}"), v, w, diffs),
                    None => diffs.push(format!("{path}.{k}: missing")),
                }
            }
        }
        _ => {
            if want != got {
                diffs.push(format!("{path}: recorded {want}, replanned {got}"));
            }
        }
    }
}

#[test]
fn paper_plans_match_the_recorded_planner() {
    let text = std::fs::read_to_string(data_path()).expect("the recorded data");
    let recorded: Value = serde_json::from_str(&text).unwrap();
    let mut diffs = Vec::new();
    let cases = cases();
    assert_eq!(recorded.as_object().unwrap().len(), cases.len());
    for (name, sc) in cases {
        let want = recorded.get(&name).unwrap_or_else(|| panic!("no recorded case '{name}'"));
        let got = summary(&sc.run().unwrap());
        compare(&name, want, &got, &mut diffs);
    }
    assert!(diffs.is_empty(), "{} differences:\n{}", diffs.len(), diffs.join("\n"));
}

/// Writes the recorded data (see the module docs).
#[test]
#[ignore]
fn record_engine_regression() {
    let mut all = serde_json::Map::new();
    for (name, sc) in cases() {
        all.insert(name, summary(&sc.run().unwrap()));
    }
    let path = data_path();
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, serde_json::to_string_pretty(&Value::Object(all)).unwrap() + "\n")
        .unwrap();
}
