//! End-to-end tests of the declared limits in `ffsr plan`: joint ranges in the robot file, the
//! summary's measures (recomputed here from trajectory.csv) and `limit_violations` on every
//! method, and the bad-input messages.

use super::common::{Csv, example, ffsr, num};
use serde_json::Value;

const ROBOT: &str = "[base]\nmass = 500.0\ninertia = 62.5\njoint_offset = 0.5\n\
[[link]]\nmass = 100.0\ninertia = 208.33333333333334\nlength = 5.0\ncom = 0.5\nRANGE1\n\
[[link]]\nmass = 120.0\ninertia = 360.0\nlength = 6.0\ncom = 0.5\n\
[[link]]\nmass = 150.0\ninertia = 612.5\nlength = 7.0\ncom = 0.5\n";

/// The paper scenario with `robot = "arm.toml"` (θ1's range line `range`) and extra top-level
/// lines `extra`, written to a temporary folder.
fn scenario(range: &str, extra: &str, method: &str) -> (tempfile::TempDir, String) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("arm.toml"), ROBOT.replace("RANGE1", range)).unwrap();
    let text = std::fs::read_to_string(example("paper.toml"))
        .unwrap()
        .replace("robot = \"paper\"", &format!("robot = \"arm.toml\"\n{extra}"));
    // The method with its paper parameters.
    let text =
        format!("{}[method]\nname = \"{method}\"\n", &text[..text.find("[method]").unwrap()]);
    let path = dir.path().join("s.toml");
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap().to_string();
    (dir, p)
}

fn plan(scenario: &str, out: &std::path::Path) -> Value {
    let o =
        ffsr(&["plan", "--scenario", scenario, "--out", out.to_str().unwrap(), "--format", "json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn dls_over_a_low_rate_limit_is_reported() {
    let (dir, s) = scenario("", "", "dls");
    let text = std::fs::read_to_string(&s)
        .unwrap()
        .replace("max_joint_rate_deg_s = 50.0", "max_joint_rate_deg_s = 10.0");
    std::fs::write(&s, text).unwrap();
    let out = dir.path().join("out");
    let sum = plan(&s, &out);
    assert_eq!(sum["completed"], true);
    let v = sum["limit_violations"].as_array().unwrap();
    assert_eq!(v.len(), 1, "{v:?}");
    assert_eq!(v[0]["limit"], "joint_rate");
    assert_eq!(v[0]["unit"], "deg_s");
    assert_eq!(num(&v[0]["bound"]), 10.0);
    // The worst rate from the CSV.
    let worst = (1..=3)
        .flat_map(|j| Csv::trajectory(&out).nums(&format!("rate{j}_deg_s")))
        .fold(0.0f64, |m, r| m.max(r.abs()));
    assert!((num(&v[0]["worst"]) - worst).abs() < 1e-9 * worst, "{} vs {worst}", v[0]["worst"]);
    assert!(num(&v[0]["worst"]) > 20.0);
    assert_eq!(v[0]["phase"], "track");
    // The measures, from the CSV.
    let base = Csv::trajectory(&out).nums("base_attitude_deg");
    let lo = base.iter().cloned().fold(f64::MAX, f64::min);
    let hi = base.iter().cloned().fold(f64::MIN, f64::max);
    assert_eq!(sum["base_attitude_range_deg"], serde_json::json!([lo, hi]));
    let br =
        Csv::trajectory(&out).nums("base_rate_deg_s").iter().fold(0.0f64, |m, r| m.max(r.abs()));
    assert!((num(&sum["max_base_rate_deg_s"]) - br).abs() < 1e-9 * br);
    assert_eq!(sum["max_excursion"], serde_json::json!({ "m": 0.0, "deg": 0.0 }));
    assert!(num(&sum["max_joint_accel_deg_s2"]) > 0.0 && num(&sum["max_joint_torque_nm"]) > 0.0);
    // The text summary names it.
    let o = ffsr(&["plan", "--scenario", &s, "--out", out.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("declared limits not kept: 1") && text.contains("joint_rate"), "{text}");
}

#[test]
fn qsm_reports_swings_against_declared_limits() {
    let (dir, s) = scenario("", "", "qsm");
    // The paper's max-κ rule (a file's qsm targets by cost, whose nearer loops can keep the
    // base rate within 30 °/s).
    let text = std::fs::read_to_string(&s)
        .unwrap()
        .replace("[initial]", "[limits]\nexcursion_m = 1.0\nbase_rate_deg_s = 30.0\n\n[initial]")
        .replace("name = \"qsm\"\n", "name = \"qsm\"\ntarget = \"max_kappa\"\n");
    std::fs::write(&s, text).unwrap();
    let out = dir.path().join("out");
    let sum = plan(&s, &out);
    assert_eq!(sum["settings"]["limits"]["excursion_m"], 1.0);
    let v = sum["limit_violations"].as_array().unwrap();
    let names: Vec<&str> = v.iter().map(|v| v["limit"].as_str().unwrap()).collect();
    // The paper plan's base peaks at ≈ 94 °/s; the loops are timed under the base-rate limit
    // and the tracking runs on a clock slowed to it, so it holds on every record pair (our own
    // chords of the recorded base attitudes).
    assert!(!names.contains(&"base_rate"), "{names:?}");
    let csv = Csv::trajectory(&out);
    let (t, phi0) = (csv.nums("t"), csv.nums("base_attitude_deg"));
    let chord = (1..t.len())
        .map(|k| (phi0[k] - phi0[k - 1]).abs() / (t[k] - t[k - 1]))
        .fold(0.0f64, f64::max);
    assert!(chord <= 30.0 * (1.0 + 1e-9), "{chord} °/s");
    assert!(chord > 25.0, "{chord} °/s");
    // Per-reconfiguration excursions, from the CSV: distance of each reconfiguration row from
    // its desired (held trigger) pose.
    let phase: Vec<String> = {
        let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
        text.lines().skip(1).map(|l| l.split(',').nth(2).unwrap().to_string()).collect()
    };
    let (ex, ey) = (Csv::trajectory(&out).nums("error_x"), Csv::trajectory(&out).nums("error_y"));
    let worst = (0..phase.len())
        .filter(|&i| phase[i] == "reconfigure")
        .map(|i| ex[i].hypot(ey[i]))
        .fold(0.0f64, f64::max);
    assert!((num(&sum["max_excursion"]["m"]) - worst).abs() < 1e-12, "{worst}");
    let per: f64 = sum["reconfigurations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| num(&r["max_excursion"]["m"]))
        .fold(0.0, f64::max);
    assert_eq!(per, num(&sum["max_excursion"]["m"]));
    if worst > 1.0 + 1e-9 {
        assert!(names.contains(&"excursion_m"), "{names:?}");
    }
}

#[test]
fn joint_ranges_drive_qsm_and_stop_dls() {
    let range = "angle_range_deg = [-120.0, -20.0]";
    let (dir, s) = scenario(range, "", "qsm");
    let out = dir.path().join("q");
    let sum = plan(&s, &out);
    assert_eq!(sum["completed"], true);
    assert_eq!(sum["reconfigurations"][0]["trigger"], "joint_range");
    assert_eq!(sum["limit_violations"], serde_json::json!([]));
    let r = &sum["settings"]["limits"]["angle_range_deg"];
    assert!((num(&r[0][0]) + 120.0).abs() < 1e-12 && (num(&r[0][1]) + 20.0).abs() < 1e-12, "{r}");
    assert!(r[1].is_null() && r[2].is_null());
    let t1 = Csv::trajectory(&out).nums("theta1_deg");
    assert!(t1.iter().all(|t| (-120.0..=-20.0).contains(t)));

    let (dir, s) = scenario(range, "", "dls");
    let out = dir.path().join("d");
    let sum = plan(&s, &out);
    assert_eq!(sum["completed"], false);
    assert_eq!(sum["stop_class"], "limit");
    assert!(sum["stop_reason"].as_str().unwrap().contains("link[1].angle_range_deg"), "{sum}");
    assert!(Csv::trajectory(&out).nums("theta1_deg").iter().all(|t| *t <= -20.0));
}

#[test]
fn bad_ranges_and_initial_states_exit_2_naming_the_field() {
    for (range, want) in [
        ("angle_range_deg = [10.0, -10.0]", "link[1].angle_range_deg must have min < max"),
        ("angle_range_deg = [-400.0, 0.0]", "link[1].angle_range_deg must lie within [-360, 360]"),
        ("angle_range_deg = [-20.0, 20.0]", "initial.joints_deg[1] is -35"),
    ] {
        let (dir, s) = scenario(range, "", "qsm");
        let o = ffsr(&["plan", "--scenario", &s, "--out", dir.path().join("o").to_str().unwrap()]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(want), "{e}");
    }
}

#[test]
fn the_joint_range_example_completes_by_joint_range_reconfigurations() {
    let dir = tempfile::tempdir().unwrap();
    let example = example("paper-joint-range.toml");
    let sum = plan(&example, &dir.path().join("o"));
    assert_eq!(sum["completed"], true);
    let rc = sum["reconfigurations"].as_array().unwrap();
    assert!(!rc.is_empty() && rc.iter().all(|r| r["trigger"] == "joint_range"), "{rc:?}");
    assert_eq!(sum["limit_violations"], serde_json::json!([]));
    assert!(
        Csv::trajectory(&dir.path().join("o"))
            .nums("theta1_deg")
            .iter()
            .all(|t| (-120.0..=-20.0).contains(t))
    );
}
