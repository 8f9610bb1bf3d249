//! `ffsr eval` on planar robots of any length: κ with the definition used, for 2, 3, 4 and 6
//! links, checked against the singular values of the printed `J_g` (an independent computation
//! of the same number).

use nalgebra::DMatrix;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ffsr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ffsr")).args(args).output().unwrap()
}

fn example(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name).display().to_string()
}

fn json(args: &[&str]) -> Value {
    let out = ffsr(args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// A robot file of `n` slender-rod links in a fresh temporary folder.
fn rods(n: usize) -> (PathBuf, String) {
    let dir = std::env::temp_dir().join(format!("ffsr_cli_nlink_{}_{n}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut text =
        format!("name = \"rods{n}\"\n[base]\nmass = 300.0\ninertia = 40.0\njoint_offset = 0.5\n");
    for j in 0..n {
        let (m, l) = (30.0 - 3.0 * j as f64, 2.0 - 0.2 * j as f64);
        text += &format!(
            "[[link]]\nmass = {m}\ninertia = {}\nlength = {l}\ncom = 0.5\n",
            m * l * l / 12.0
        );
    }
    let path = dir.join(format!("rods{n}.toml"));
    std::fs::write(&path, text).unwrap();
    (dir, path.display().to_string())
}

/// `J_g` as printed (3 rows of n).
fn jacobian(v: &Value) -> DMatrix<f64> {
    let rows = v["jacobian"].as_array().unwrap();
    let n = rows[0].as_array().unwrap().len();
    DMatrix::from_fn(3, n, |r, c| rows[r][c].as_f64().unwrap())
}

/// κ of the printed `J_g` from nalgebra's SVD: the product of its min(3, n) singular values.
fn kappa_by_svd(v: &Value) -> f64 {
    jacobian(v).svd(false, false).singular_values.iter().product()
}

fn check_kappa(robot: &str, joints: &str, definition: &str) -> Value {
    let v = json(&["eval", "--robot", robot, "--joints", joints, "--format", "json"]);
    assert_eq!(v["kappa_definition"], definition, "{v}");
    let (kappa, want) = (v["kappa"].as_f64().unwrap(), kappa_by_svd(&v));
    assert!(kappa > 0.0 && (kappa - want).abs() <= 1e-12 * want, "κ {kappa} vs Π σ {want}");
    v
}

#[test]
fn two_links_are_deficient() {
    let v = check_kappa(&example("planar2.toml"), "30,-60", "deficient");
    assert!(v["det"].is_null());
    assert_eq!(jacobian(&v).ncols(), 2);
    // √det(Jᵀ J) by hand: the 2×2 Gram determinant of the two columns.
    let j = jacobian(&v);
    let (a, b) = (j.column(0), j.column(1));
    let gram = a.dot(&a) * b.dot(&b) - a.dot(&b).powi(2);
    let kappa = v["kappa"].as_f64().unwrap();
    assert!((kappa - gram.sqrt()).abs() <= 1e-12 * kappa);
}

#[test]
fn four_and_six_links_are_redundant() {
    let v = check_kappa(&example("planar4.toml"), "20,-40,50,-30", "redundant");
    assert!(v["det"].is_null());
    let (_dir, six) = rods(6);
    let v = check_kappa(&six, "10,20,-30,40,-50,60", "redundant");
    assert_eq!(jacobian(&v).ncols(), 6);
    assert_eq!(v["momentum_row"]["joints"].as_array().unwrap().len(), 6);
    // One link: deficient, κ = |J_g column|.
    let (_dir, one) = rods(1);
    let v = check_kappa(&one, "40", "deficient");
    let kappa = v["kappa"].as_f64().unwrap();
    assert!((kappa - jacobian(&v).norm()).abs() <= 1e-12 * kappa);
}

#[test]
fn three_links_keep_the_determinant() {
    let v = check_kappa("paper", "-35,27,-5", "determinant");
    assert_eq!(v["kappa"].as_f64().unwrap(), v["det"].as_f64().unwrap().abs());
    let text = String::from_utf8(ffsr(&["eval"]).stdout).unwrap();
    assert!(text.contains("det J_g = ") && text.contains(", κ = |det J_g| = "), "{text}");
}

#[test]
fn text_names_the_definition() {
    let out = ffsr(&["eval", "--robot", &example("planar4.toml"), "--joints", "20,-40,50,-30"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let line = text.lines().find(|l| l.starts_with("κ = ")).expect("a κ line");
    assert!(line.starts_with("κ = √det(J_g J_gᵀ) = "), "{line}");
    assert!(line.ends_with("(redundant: 4 joints, 3 task rows)"), "{line}");
    let v = json(&[
        "eval",
        "--robot",
        &example("planar4.toml"),
        "--joints",
        "20,-40,50,-30",
        "--format",
        "json",
    ]);
    let printed: f64 =
        line["κ = √det(J_g J_gᵀ) = ".len()..].split(' ').next().unwrap().parse().unwrap();
    assert!((printed - v["kappa"].as_f64().unwrap()).abs() < 1e-9);
    let out = ffsr(&["eval", "--robot", &example("planar2.toml"), "--joints", "30,-60"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("κ = √det(J_gᵀ J_g) = ") && text.contains("(deficient: 2 joints"),
        "{text}"
    );
}

#[test]
fn other_lengths_need_their_joints() {
    let out = ffsr(&["eval", "--robot", &example("planar4.toml")]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("this robot has 4 joints: give --joints with 4 angles"), "{err}");
    let out = ffsr(&["eval", "--robot", &example("planar4.toml"), "--joints", "1,2,3"]);
    assert_eq!(out.status.code(), Some(2));
}

/// Tracks a scenario file's path with the library's rate law
/// ([`ffsr::redundancy::nullspace_rates`], RK4 of `(φ0, θ)` at the scenario's step and feedback
/// gain): the largest task error, the smallest κ over the steps and κ at the end.
fn track(file: &str, options: &ffsr::redundancy::NullspaceOptions) -> (f64, f64, f64) {
    use ffsr::redundancy::nullspace_rates;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let text = std::fs::read_to_string(dir.join(file)).unwrap();
    let s = ffsr_io::scenario_file::from_toml_str_with(&text, |robot: &str| {
        ffsr_io::robot_file::from_toml_str(&std::fs::read_to_string(dir.join(robot)).unwrap())
    })
    .unwrap();
    let task = s.task;
    let (robot, k) = (&s.robot, s.options.feedback_gain);
    let n = robot.dof();
    // ẏ = (φ̇0, θ̇) at path time τ.
    let f = |tau: f64, y: &[f64]| -> (Vec<f64>, f64, f64) {
        let state = ffsr::State::new(y[0], y[1..].to_vec());
        let (desired, rate) = s.path.sample(tau);
        let actual = robot.pose(&state);
        let e = task.error(&desired, &actual);
        let v = task.select(rate) + k * &e;
        let r = nullspace_rates(robot, &state, task, &v, options).unwrap();
        let mut d = vec![robot.base_rate(&state, r.joint_rates.as_slice())];
        d.extend(r.joint_rates.iter());
        (d, e.amax(), r.kappa.value)
    };
    let mut y: Vec<f64> =
        std::iter::once(s.initial.base_attitude).chain(s.initial.joints.clone()).collect();
    let h = s.options.step;
    let steps = (s.path.duration() / h).round() as usize;
    let (mut max_err, mut min_kappa, mut last_kappa) = (0.0f64, f64::INFINITY, 0.0);
    let axpy = |y: &[f64], d: &[f64], a: f64| -> Vec<f64> {
        y.iter().zip(d).map(|(y, d)| y + a * d).collect()
    };
    for i in 0..=steps {
        let t = i as f64 * h;
        let (k1, err, kappa) = f(t, &y);
        max_err = max_err.max(err);
        min_kappa = min_kappa.min(kappa);
        last_kappa = kappa;
        if i == steps {
            break;
        }
        let (k2, _, _) = f(t + 0.5 * h, &axpy(&y, &k1, 0.5 * h));
        let (k3, _, _) = f(t + 0.5 * h, &axpy(&y, &k2, 0.5 * h));
        let (k4, _, _) = f(t + h, &axpy(&y, &k3, h));
        for j in 0..=n {
            y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
    (max_err, min_kappa, last_kappa)
}

#[test]
fn example_paths_track_with_the_library_rate_law() {
    use ffsr::redundancy::NullspaceOptions;
    let climb = NullspaceOptions::default();
    let plain = NullspaceOptions { gain: 0.0, ..climb };
    let (err, kappa, end) = track("planar4_line.toml", &climb);
    let (plain_err, plain_kappa, plain_end) = track("planar4_line.toml", &plain);
    eprintln!(
        "planar4_line: climbing error {err:e}, κ min {kappa} end {end}; \
         plain error {plain_err:e}, κ min {plain_kappa} end {plain_end}"
    );
    assert!(err <= 1e-9 && plain_err <= 1e-9, "tracking error {err}, {plain_err}");
    assert!(kappa >= climb.threshold, "κ_min {kappa}");
    // κ starts the same; the self-motion leaves it higher at the end.
    assert!(end > plain_end, "the null-space term did not raise κ: {end} vs {plain_end}");
    let (err, kappa, _) = track("planar2_position.toml", &climb);
    eprintln!("planar2_position: error {err:e}, κ min {kappa}");
    assert!(err <= 1e-9 && kappa > 0.0, "tracking error {err}, κ_min {kappa}");
}
