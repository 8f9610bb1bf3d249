//! End-to-end tests of `ffsr plan`: the paper's Section 6 outcomes (notes.md tolerances), the
//! closed-loop guarantees of the quasi-self-motion method, an independent re-integration of the
//! written trajectory, and the error handling.

use super::common::{Csv, example, ffsr, num, rel};
use ffsr::nonholonomic::JointPath;
use ffsr::{Robot, State};
use serde_json::Value;
use std::path::Path;

/// Runs `ffsr plan ARGS --out DIR --format json` and returns (summary from stdout, DIR).
fn plan(args: &[&str]) -> (Value, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap().to_string();
    let mut all: Vec<&str> = vec!["plan"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", &out, "--format", "json"]);
    let o = ffsr(&all);
    assert!(o.status.success(), "ffsr {all:?} failed: {}", String::from_utf8_lossy(&o.stderr));
    let summary: Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    // stdout is exactly summary.json.
    let file: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary, file);
    (summary, dir)
}

const ISSUE_HEADER: &str = "t,tau,phase,base_attitude_deg,theta1_deg,theta2_deg,theta3_deg,\
    rate1_deg_s,rate2_deg_s,rate3_deg_s,pose_attitude_deg,pose_x,pose_y,desired_attitude_deg,\
    desired_x,desired_y,kappa";

#[test]
fn none_open_loop_stops_at_the_singular_blow_up() {
    let (s, dir) = plan(&["--scenario", "paper", "--method", "none", "--feedback-gain", "0"]);
    assert_eq!(s["method"], "none");
    assert_eq!(s["completed"], false);
    // notes.md: paper ≈ 3.19 s, tolerance 3.0–3.35 s.
    let t = num(&s["singular_at"]);
    assert!((3.0..=3.35).contains(&t), "singular at {t}");
    assert!(s["stop_reason"].as_str().unwrap().starts_with("singular at t = "));
    assert_eq!(num(&s["total_time"]), t);
    let csv = Csv::trajectory(dir.path());
    assert!(csv.header.join(",").starts_with(ISSUE_HEADER));
    // The rates blow up: at the stop they are orders of magnitude above those at t = 1 s.
    let rate = |row: usize| {
        (1..=3).map(|j| csv.num(row, &format!("rate{j}_deg_s")).abs()).fold(0.0, f64::max)
    };
    let at_1s = csv.nums("t").iter().position(|&x| (x - 1.0).abs() < 1e-9).unwrap();
    let last = csv.rows.len() - 1;
    assert!(rate(last) > 100.0 * rate(at_1s), "{} vs {}", rate(last), rate(at_1s));
    assert!(num(&s["max_joint_rate_deg_s"]) > 1000.0);
    // The text report says so too, and exits 0.
    let dir2 = tempfile::tempdir().unwrap();
    let o = ffsr(&[
        "plan",
        "--method",
        "none",
        "--feedback-gain",
        "0",
        "--out",
        dir2.path().to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("singular at t = 3."));
}

#[test]
fn dls_open_loop_reproduces_figure_8() {
    let (s, dir) = plan(&["--method", "dls", "--feedback-gain", "0"]);
    assert_eq!(s["completed"], true);
    assert_eq!(num(&s["path_time"]), 15.0);
    // κ floor > 0.025 (paper), below κ0 from K1 ≈ 2.53 s to the end.
    assert!(num(&s["min_kappa"]) > 0.025, "{}", s["min_kappa"]);
    let k1 = num(&s["first_below_threshold"]["t"]);
    assert!((k1 - 2.53).abs() <= 0.05, "K1 at {k1}");
    let csv = Csv::trajectory(dir.path());
    let t = csv.nums("t");
    let kappa = csv.nums("kappa");
    for (ti, k) in t.iter().zip(&kappa) {
        if *ti >= k1 {
            assert!(*k < 0.05, "κ = {k} ≥ κ0 at t = {ti} after K1");
        }
    }
    // The damping is on exactly where κ < κ0 (Eq. 40), with λ1² ≤ 1e-4, λ2² ≤ 0.05, λ3² ≤ 0.08.
    let d2 = csv.nums("damping2");
    for i in 0..t.len() {
        assert_eq!(d2[i] > 0.0, kappa[i] < 0.05, "row {i}");
        assert!(csv.num(i, "damping1") <= 1e-4 && d2[i] <= 0.05 && csv.num(i, "damping3") <= 0.08);
    }
    // Final errors 0.088°, −0.059 m, −0.298 m: magnitudes within 15 %, signs as printed.
    let e = &s["final_error"];
    for (got, paper) in
        [(num(&e["attitude_deg"]), 0.088f64), (num(&e["x"]), -0.059), (num(&e["y"]), -0.298)]
    {
        assert!(rel(got.abs(), paper.abs()) <= 0.15, "{got} vs {paper}");
        assert_eq!(got.signum(), paper.signum(), "{got} vs {paper}");
    }
    // The written trajectory re-integrates (see the QSM test for the tolerance).
    let (phi, att, pos) = reintegration_error(&csv, &Robot::paper());
    assert!(phi <= 1e-10 && att <= 1e-10 && pos <= 1.6e-9, "{phi:e} {att:e} {pos:e}");
    // The largest error is at the end (paper: "the maximum errors occur at the terminal moment").
    assert!(num(&s["max_tracking_error"]["y"]) <= num(&e["y"]).abs() * (1.0 + 1e-12));
}

/// The paper's printed states, degrees: (φ0, θ1, θ2, θ3).
const PAPER_K1: [f64; 4] = [-10.1, -9.6, 34.6, -10.2];
const PAPER_M1: [f64; 4] = [64.2, -80.8, 25.3, -3.7];

fn state_deg(v: &Value) -> [f64; 4] {
    let j = v["joints_deg"].as_array().unwrap();
    [num(&v["base_attitude_deg"]), num(&j[0]), num(&j[1]), num(&j[2])]
}

#[test]
fn qsm_open_loop_reproduces_figure_9() {
    let (s, _dir) = plan(&["--method", "qsm", "--feedback-gain", "0"]);
    assert_eq!(s["completed"], true);
    let r = s["reconfigurations"].as_array().unwrap();
    assert_eq!(r.len(), 3, "{r:?}");
    // First trigger K1: 2.53 s ± 0.05 s, κ < κ0; the state matches the printed one (rounded to
    // 0.1°; the remaining differences come from Table 1 being a reconstruction).
    let k1 = num(&r[0]["t_start"]);
    assert!((k1 - 2.53).abs() <= 0.05, "K1 at {k1}");
    assert!(num(&r[0]["kappa_before"]) < 0.05);
    for (got, paper) in state_deg(&r[0]["start"]).iter().zip(PAPER_K1) {
        assert!((got - paper).abs() < 0.5, "K1 state {got} vs {paper}");
    }
    // κ after the first reconfiguration 0.1257 ± 0.003, at the max-κ state M1.
    let k_after = num(&r[0]["kappa_after"]);
    assert!((k_after - 0.1257).abs() <= 0.003, "κ after {k_after}");
    for (got, paper) in state_deg(&r[0]["end"]).iter().zip(PAPER_M1) {
        assert!((got - paper).abs() < 0.5, "M1 state {got} vs {paper}");
    }
    // Amplitudes 71.2°, 79.7°, 82.5° ± 2°.
    for (x, paper) in r.iter().zip([71.2, 79.7, 82.5]) {
        let a = num(&x["max_amplitude_deg"]);
        assert!((a - paper).abs() <= 2.0, "amplitude {a} vs {paper}");
        assert!(num(&x["loop_closure_error"]) <= 1e-9);
        assert!(num(&x["max_joint_rate_deg_s"]) <= 50.0 * (1.0 + 1e-12));
        assert!(num(&x["kappa_after"]) > 0.05);
        // Durations are the time-scaled Basis-Algorithm paths, shorter than the paper's bar.
        assert!(num(&x["duration"]) > 0.0);
        assert!((num(&x["t_end"]) - num(&x["t_start"]) - num(&x["duration"])).abs() < 1e-12);
    }
    // Global time = path time + reconfiguration time.
    let total = num(&s["total_time"]);
    assert!((total - 15.0 - num(&s["reconfiguration_time"])).abs() < 1e-9);
    // The path is paused: the second trigger is at path time t − (first duration).
    let tau2 = num(&r[1]["tau"]);
    assert!((num(&r[1]["t_start"]) - num(&r[0]["duration"]) - tau2).abs() < 1e-9);
}

#[test]
fn euler_at_10_ms_reproduces_the_printed_digits() {
    // notes.md: explicit Euler at 10 ms matches the paper's printed K1 (2.53 s, κ = 0.0497),
    // DLS final errors (0.088°, −0.059 m, −0.298 m) and amplitudes (71.1°, 79.5°, 82.7°).
    let (s, _d) = plan(&[
        "--method",
        "qsm",
        "--feedback-gain",
        "0",
        "--integrator",
        "euler",
        "--step",
        "0.01",
    ]);
    let r = s["reconfigurations"].as_array().unwrap();
    assert_eq!(r.len(), 3);
    assert!((num(&r[0]["t_start"]) - 2.53).abs() < 1e-9);
    assert!((num(&r[0]["kappa_before"]) - 0.0497).abs() < 5e-5);
    assert!((num(&r[0]["kappa_after"]) - 0.1257).abs() < 0.003);
    let (s, _d) = plan(&[
        "--method",
        "dls",
        "--feedback-gain",
        "0",
        "--integrator",
        "euler",
        "--step",
        "0.01",
    ]);
    let e = &s["final_error"];
    assert!((num(&e["attitude_deg"]) - 0.088).abs() < 0.0005);
    assert!((num(&e["x"]) + 0.059).abs() < 0.0005);
    assert!((num(&e["y"]) + 0.298).abs() < 0.001);
}

/// A 4-point Lagrange cubic through consecutive CSV samples of the joints, for one interval.
struct Cubic {
    t: Vec<f64>,
    q: Vec<[f64; 3]>,
}

impl Cubic {
    /// Lagrange basis values and derivatives at `s`.
    fn basis(&self, s: f64) -> (Vec<f64>, Vec<f64>) {
        let n = self.t.len();
        let mut l = vec![0.0; n];
        let mut dl = vec![0.0; n];
        for i in 0..n {
            let mut p = 1.0;
            let mut dp = 0.0;
            for j in 0..n {
                if j == i {
                    continue;
                }
                let d = self.t[i] - self.t[j];
                // Product rule: (p·(s − t_j)/d)' = dp·(s − t_j)/d + p/d.
                dp = dp * (s - self.t[j]) / d + p / d;
                p *= (s - self.t[j]) / d;
            }
            l[i] = p;
            dl[i] = dp;
        }
        (l, dl)
    }
}

impl JointPath for Cubic {
    fn joints(&self, s: f64, out: &mut [f64]) {
        let (l, _) = self.basis(s);
        for (c, o) in out.iter_mut().enumerate() {
            *o = self.q.iter().zip(&l).map(|(q, w)| q[c] * w).sum();
        }
    }
    fn rates(&self, s: f64, out: &mut [f64]) {
        let (_, dl) = self.basis(s);
        for (c, o) in out.iter_mut().enumerate() {
            *o = self.q.iter().zip(&dl).map(|(q, w)| q[c] * w).sum();
        }
    }
}

/// Re-integrates the base attitude over the CSV joint angles alone, from the first row's φ0:
/// on each interval a cubic through four neighbouring samples of the same motion segment
/// (tracking intervals advance τ, reconfiguration intervals do not; a segment's cubics never
/// reach across a phase change, where the joint rates jump), then the library's nonholonomic
/// quadrature `φ0 += ∫ −(I_θ/I_ω)·θ' dt`. Returns φ0 per row (rad).
fn reintegrate_base_attitude(csv: &Csv, robot: &Robot) -> Vec<f64> {
    let t = csv.nums("t");
    let tau = csv.nums("tau");
    let q: Vec<[f64; 3]> = (0..csv.rows.len())
        .map(|i| std::array::from_fn(|j| csv.num(i, &format!("theta{}_deg", j + 1)).to_radians()))
        .collect();
    let tracking = |i: usize| tau[i + 1] > tau[i];
    let n = t.len();
    // Segments [a, b] of rows whose intervals are all of one kind.
    let mut segments = Vec::new();
    let mut a = 0;
    for i in 1..n - 1 {
        if tracking(i) != tracking(i - 1) {
            segments.push((a, i));
            a = i;
        }
    }
    segments.push((a, n - 1));
    let mut phi = vec![csv.num(0, "base_attitude_deg").to_radians()];
    for (a, b) in segments {
        for i in a..b {
            // Up to 4 rows around [i, i+1] inside the segment.
            let lo = i.saturating_sub(1).clamp(a, b.saturating_sub(3).max(a));
            let hi = (lo + 3).min(b);
            let cubic = Cubic { t: t[lo..=hi].to_vec(), q: q[lo..=hi].to_vec() };
            let r = robot.integrate_base_attitude(phi[i], &cubic, t[i], t[i + 1], 2).unwrap();
            phi.push(r.base_attitude);
        }
    }
    phi
}

/// Largest differences (φ0 rad, pose attitude rad, pose position m) between the CSV columns and
/// the re-integration of its joint columns (direct kinematics of the re-integrated state).
fn reintegration_error(csv: &Csv, robot: &Robot) -> (f64, f64, f64) {
    let phi = reintegrate_base_attitude(csv, robot);
    let mut worst_phi: f64 = 0.0;
    let mut worst_pos: f64 = 0.0;
    let mut worst_att: f64 = 0.0;
    for (i, &phi) in phi.iter().enumerate() {
        let csv_phi = csv.num(i, "base_attitude_deg").to_radians();
        worst_phi = worst_phi.max((phi - csv_phi).abs());
        // Direct kinematics (chain walk) of the re-integrated state against the pose columns.
        let joints = (1..=3).map(|j| csv.num(i, &format!("theta{j}_deg")).to_radians()).collect();
        let p = robot.pose(&State::new(phi, joints));
        worst_att =
            worst_att.max((p.attitude - csv.num(i, "pose_attitude_deg").to_radians()).abs());
        worst_pos = worst_pos
            .max((p.x - csv.num(i, "pose_x")).abs())
            .max((p.y - csv.num(i, "pose_y")).abs());
    }
    (worst_phi, worst_att, worst_pos)
}

#[test]
fn qsm_closed_loop_tracks_exactly_and_the_csv_reintegrates() {
    // The built-in scenario and the example file are the same problem: same bytes out.
    let (s, dir) = plan(&["--scenario", "paper"]);
    let example = example("paper.toml");
    let (s2, dir2) = plan(&["--scenario", &example]);
    let csv_text = std::fs::read(dir.path().join("trajectory.csv")).unwrap();
    assert_eq!(csv_text, std::fs::read(dir2.path().join("trajectory.csv")).unwrap());
    assert_eq!(s["reconfigurations"], s2["reconfigurations"]);

    assert_eq!(s["method"], "qsm");
    assert_eq!(s["settings"]["feedback_gain"], 10.0);
    assert_eq!(s["completed"], true);
    assert_eq!(s["reconfigurations"].as_array().unwrap().len(), 3);
    // Tracking error outside reconfigurations ≤ 1e-9 m and ≤ 1e-9 rad.
    let m = &s["max_tracking_error"];
    assert!(num(&m["attitude_deg"]).to_radians() <= 1e-9, "{m}");
    assert!(num(&m["x"]) <= 1e-9 && num(&m["y"]) <= 1e-9, "{m}");
    // No joint rate above the 50 °/s limit (to rounding of the time scaling).
    assert!(num(&s["max_joint_rate_deg_s"]) <= 50.0 * (1.0 + 1e-12));

    let csv = Csv::trajectory(dir.path());
    let robot = Robot::paper();
    let n = csv.rows.len();
    assert_eq!(n, s["records"].as_u64().unwrap() as usize);
    for i in 0..n {
        let ph = csv.phase(i);
        assert!(ph == "track" || ph == "reconfigure", "{ph}");
        for j in 1..=3 {
            assert!(csv.num(i, &format!("rate{j}_deg_s")).abs() <= 50.0 * (1.0 + 1e-12));
        }
        if ph == "track" {
            // κ ≥ κ0 on every tracking sample; pose = desired to 1e-9.
            assert!(csv.num(i, "kappa") >= 0.05, "row {i}: κ = {}", csv.num(i, "kappa"));
            let ea =
                (csv.num(i, "pose_attitude_deg") - csv.num(i, "desired_attitude_deg")).to_radians();
            assert!(ea.abs() <= 1e-9);
            assert!((csv.num(i, "pose_x") - csv.num(i, "desired_x")).abs() <= 1e-9);
            assert!((csv.num(i, "pose_y") - csv.num(i, "desired_y")).abs() <= 1e-9);
        }
    }

    // The motion between samples respects the limit too: the chord rate |Δθ|/Δt of every
    // interval (the sampled states, not the commanded rate columns) is ≤ 50 °/s. Relative slack
    // 1e-6 covers the chord-vs-arc and time-stamp rounding (Δt ≥ 0.1 ms, θ to 1e-15 rad).
    let t = csv.nums("t");
    for j in 1..=3 {
        let q = csv.nums(&format!("theta{j}_deg"));
        for i in 0..n - 1 {
            let chord = (q[i + 1] - q[i]).abs() / (t[i + 1] - t[i]);
            assert!(
                chord <= 50.0 * (1.0 + 1e-6),
                "joint {j} moves at {chord} °/s between t = {} and {} ({})",
                t[i],
                t[i + 1],
                csv.phase(i + 1)
            );
        }
    }

    // Independent re-integration of the base attitude from the joint columns alone.
    let (worst_phi, worst_att, worst_pos) = reintegration_error(&csv, &robot);
    // Tolerances: a 4-point cubic on 1 ms samples errs by O(h⁴·θ''''/24) ≈ 1e-13 rad per
    // interval (θ'''' ≲ 1 rad/s⁴ here: slow tracking, and reconfigurations of three sine
    // harmonics over ≥ 3 s); the θ̈ jumps at the path's ramp joins add O(h³·Δθ̈) ≈ 1e-11 rad
    // each, and no cubic reaches across a phase change; CSV degrees round to 1e-16 relative.
    // Over ~25 000 intervals that is ≲ 1e-11 rad (measured: 2e-13), so 1e-10 rad keeps a ≥ 10×
    // margin, while a wrong momentum row, a skipped or duplicated sample, states that do not
    // match their time stamps or an unintegrated φ0 show up at ≥ 1e-8. Positions: the lever
    // arm |r_e| < 16 m turns that into 1.6e-9 m.
    assert!(worst_phi <= 1e-10, "base attitude re-integration differs by {worst_phi:e} rad");
    assert!(worst_att <= 1e-10, "pose attitude differs by {worst_att:e} rad");
    assert!(worst_pos <= 1.6e-9, "pose position differs by {worst_pos:e} m");
    eprintln!(
        "re-integration: φ0 {worst_phi:e} rad, attitude {worst_att:e} rad, pos {worst_pos:e} m"
    );
}

#[test]
fn bad_input_gets_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let out = out.to_str().unwrap();
    let fails = |args: &[&str], needle: &str| {
        let mut all = vec!["plan"];
        all.extend_from_slice(args);
        let o = ffsr(&all);
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    };
    fails(&["--method", "magic", "--out", out], "magic");
    fails(&["--step", "0", "--out", out], "step must be a finite number > 0");
    fails(&["--step", "20", "--out", out], "must not exceed the path length 15 s");
    fails(&["--feedback-gain", "-1", "--out", out], "--feedback-gain must be a number in [0, 1e6]");
    fails(&["--scenario", "/no/such.toml", "--out", out], "does not exist");

    let example = std::fs::read_to_string(example("paper.toml")).unwrap();
    let write = |name: &str, text: String| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let f1 = write("m.toml", example.replace("name = \"qsm\"", "name = \"magic\""));
    fails(&["--scenario", &f1, "--out", out], "unknown method 'magic'");
    let f2 = write("t.toml", example.replace("threshold = 0.05", "threshold = -0.05"));
    fails(&["--scenario", &f2, "--out", out], "method.threshold must be a finite number > 0");
    // θ1 = θ2 = 0 is singular (M(0, 0) = 0).
    let f3 = write(
        "s.toml",
        example.replace("joints_deg = [-35.0, 27.0, -5.0]", "joints_deg = [0.0, 0.0, 10.0]"),
    );
    fails(&["--scenario", &f3, "--out", out], "initial state is singular");
    let f5 = write("k.toml", example.replace("step = 0.001", "step = 0.001\nspeed = 2"));
    fails(&["--scenario", &f5, "--out", out], "speed");
    // Nothing was written for failed runs.
    assert!(!Path::new(out).exists());

    // A path that leaves the workspace is a failed plan, not bad input: the partial plan is
    // written, the reason printed, exit 0.
    let f4 = write("u.toml", example.replace("rate = -0.05,", "rate = 3.0,"));
    let o = ffsr(&["plan", "--scenario", &f4, "--method", "dls", "--out", out, "--format", "json"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(s["completed"], false);
    assert_eq!(s["stop_class"], "workspace");
    assert!(s["stop_reason"].as_str().unwrap().contains("outside the workspace"));
    assert!(Path::new(out).join("trajectory.csv").exists());
}

#[test]
fn the_servicer_case_completes_from_the_command_line() {
    // examples/smallsat-paperpath.toml: the case of issue 8 that used to fail with "no
    // convergence"; its robot file is found relative to the scenario.
    let scenario = example("smallsat-paperpath.toml");
    let (s, _dir) = plan(&["--scenario", &scenario]);
    assert_eq!(s["completed"], true, "{s}");
    assert_eq!(s["stop_class"], Value::Null);
    let recs = s["reconfigurations"].as_array().unwrap();
    assert!(!recs.is_empty());
    for r in recs {
        assert!(r["loop_closure_error"].as_f64().unwrap() <= 1e-9, "{r}");
    }
    for k in ["attitude_deg", "x", "y"] {
        assert!(s["max_tracking_error"][k].as_f64().unwrap().abs() <= 1e-9, "{s}");
    }
}

/// `--target`: the built-in scenario keeps the paper's max-κ target (its three pauses);
/// `nearest` reaches the cheapest configuration that keeps κ ≥ κ0 + margin (one pause on the
/// paper path, κ ≥ κ0 on every tracking record); the summary echoes the target; a bad name, or
/// the option for another method, is a clear error with exit code 2.
#[test]
fn target_option_selects_the_reconfiguration_target() {
    let (paper, _d1) = plan(&["--step", "0.01"]);
    assert_eq!(paper["settings"]["method"]["target"], "max_kappa");
    assert_eq!(paper["pauses"], 3);
    let (near, _d2) = plan(&["--step", "0.01", "--target", "nearest"]);
    assert_eq!(near["settings"]["method"]["target"], "nearest");
    assert_eq!(num(&near["settings"]["method"]["margin"]), 0.02);
    assert_eq!(near["completed"], true);
    assert!(near["pauses"].as_u64().unwrap() < 3, "{}", near["pauses"]);
    assert!(num(&near["min_tracking_kappa"]) >= 0.05 * (1.0 - 1e-9));
    for r in near["reconfigurations"].as_array().unwrap() {
        assert!(num(&r["kappa_after"]) >= 0.07, "{r}");
        assert!(num(&r["loop_closure_error"]) <= 1e-9, "{r}");
    }
    super::common::fails_with(&["plan", "--target", "closest", "--out", "x"], "max_kappa");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    super::common::fails_with(
        &["plan", "--method", "dls", "--target", "nearest", "--out", out.to_str().unwrap()],
        "--target is an option of method qsm, not of 'dls'",
    );
}
