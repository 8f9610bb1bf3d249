//! Checks against `reference.json` (copied from `shared/spec`): values of the reconstructed
//! paper robot computed by a separate implementation, not by this crate.

use ffsr::{Robot, State};
use serde_json::Value;

fn reference() -> Value {
    serde_json::from_str(include_str!("../data/reference.json")).unwrap()
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn state_of(s: &Value) -> State {
    State::new(
        num(&s["base_attitude_deg"]).to_radians(),
        s["joints_deg"].as_array().unwrap().iter().map(|v| num(v).to_radians()).collect(),
    )
}

#[test]
fn states_match_reference_to_machine_precision() {
    let robot = Robot::paper();
    let r = reference();
    for s in r["states"].as_array().unwrap() {
        let name = s["name"].as_str().unwrap();
        let state = state_of(s);
        let pose = robot.pose(&state);
        assert!(
            (pose.attitude.to_degrees() - num(&s["pose"]["attitude_deg"])).abs() < 1e-11,
            "{name}"
        );
        assert!((pose.x - num(&s["pose"]["x"])).abs() < 1e-12, "{name}: x {}", pose.x);
        assert!((pose.y - num(&s["pose"]["y"])).abs() < 1e-12, "{name}: y {}", pose.y);

        let row = robot.momentum_row(&state);
        let base = num(&s["momentum_row"]["base"]);
        assert!((row.base - base).abs() < 1e-12 * base, "{name}: I_w {} vs {base}", row.base);
        for (a, b) in row.joints.iter().zip(s["momentum_row"]["joints"].as_array().unwrap()) {
            assert!((a - num(b)).abs() < 1e-12 * base, "{name}: I_theta {a} vs {b}");
        }

        let j = robot.jacobian(&state);
        for (r_i, row) in s["jacobian"].as_array().unwrap().iter().enumerate() {
            for (c, v) in row.as_array().unwrap().iter().enumerate() {
                assert!(
                    (j[(r_i, c)] - num(v)).abs() < 1e-12,
                    "{name}: J[{r_i},{c}] {} vs {v}",
                    j[(r_i, c)]
                );
            }
        }
        let det = robot.jacobian_det(&state).unwrap();
        assert!((det - num(&s["det"])).abs() < 1e-13, "{name}: det {det} vs {}", s["det"]);
        assert!((robot.kappa(&state).unwrap() - num(&s["kappa"])).abs() < 1e-13);
    }
    let vl = robot.virtual_lengths();
    for (a, b) in vl.iter().zip(r["virtual_lengths"].as_array().unwrap()) {
        assert!((a - num(b)).abs() < 1e-14);
    }
}
