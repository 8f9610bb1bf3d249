//! End-to-end tests of `ffsr surface`.

use super::common::ffsr;
use ffsr::singularity::numerator;
use ffsr::{Robot, State};
use std::path::Path;

fn m(robot: &Robot, t1_deg: f64, t2_deg: f64) -> f64 {
    numerator(robot, &State::new(0.0, vec![t1_deg.to_radians(), t2_deg.to_radians(), 0.0])).unwrap()
}

/// `max |M|` on a 2° grid (a lower bound of the maximum: tolerances scaled by it are strict).
fn max_abs_m(robot: &Robot) -> f64 {
    let mut best = 0.0f64;
    for i in 0..180 {
        for k in 0..180 {
            best = best.max(m(robot, 2.0 * i as f64 - 180.0, 2.0 * k as f64 - 180.0).abs());
        }
    }
    best
}

fn rows(csv: &str) -> Vec<(f64, f64)> {
    csv.lines()
        .skip(1)
        .map(|l| {
            let (a, b) = l.split_once(',').expect("two columns");
            (a.parse().unwrap(), b.parse().unwrap())
        })
        .collect()
}

fn assert_figure(dir: &Path, stem: &str) {
    let png = std::fs::read(dir.join(format!("{stem}.png"))).unwrap();
    assert_eq!(&png[1..4], b"PNG", "{stem}.png");
    let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
    assert!(svg.contains("<svg") && svg.contains("θ1 (deg)") && svg.contains("θ2 (deg)"), "{stem}");
}

#[test]
fn paper_surface_writes_roots_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = ffsr(&["surface", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("roots") && text.contains("surface.csv"), "{text}");
    assert!(o.stderr.is_empty(), "no progress bar when stderr is not a terminal");

    let csv = std::fs::read_to_string(out.join("surface.csv")).unwrap();
    assert_eq!(csv.lines().next(), Some("theta1_deg,theta2_deg"));
    let roots = rows(&csv);
    let robot = Robot::paper();
    let max_m = max_abs_m(&robot);
    // Two roots on each of the 180 columns of the 2° sweep (none is tangent for this robot).
    assert_eq!(roots.len(), 360);
    for &(a, b) in &roots {
        assert!((-180.0..180.0).contains(&a) && (-180.0..180.0).contains(&b), "({a}, {b})");
        let v = m(&robot, a, b);
        assert!(v.abs() <= 1e-10 * max_m, "row ({a}, {b}): M = {v}");
        // Property 2 in the file: the mirror root is listed too.
        let mirror = |x: f64| if x == -180.0 { -180.0 } else { -x };
        assert!(
            roots.iter().any(|&(x, y)| x == mirror(a)
                && ((y - mirror(b)).abs() < 1e-9 || (y - mirror(b)).abs() > 360.0 - 1e-9)),
            "no mirror of ({a}, {b})"
        );
    }
    for w in roots.windows(2) {
        assert!(w[0].0 < w[1].0 || (w[0].0 == w[1].0 && w[0].1 < w[1].1), "order {w:?}");
    }
    assert!(roots.contains(&(0.0, 0.0)), "M(0, 0) = 0");
    assert_figure(&out, "surface");
    assert_figure(&out, "surface_3d");

    // Same input, same bytes.
    let again = dir.path().join("again");
    assert!(ffsr(&["surface", "--out", again.to_str().unwrap()]).status.success());
    for f in ["surface.csv", "surface.svg", "surface_3d.svg"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn json_summary_and_step() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let o = ffsr(&["surface", "--step", "7", "--out", out, "--format", "json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // 360/7 is not whole: 52 columns of 360/52°.
    assert_eq!(v["columns"], 52);
    assert!((v["theta1_step_deg"].as_f64().unwrap() - 360.0 / 52.0).abs() < 1e-12);
    let csv = std::fs::read_to_string(dir.path().join("surface.csv")).unwrap();
    assert_eq!(v["roots"].as_u64().unwrap() as usize, rows(&csv).len());
    assert_eq!(v["files"].as_array().unwrap().len(), 5);
}

#[test]
fn bad_step_is_exit_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    for step in ["0", "-2", "nan", "inf", "180.5", "abc"] {
        let o = ffsr(&["surface", "--step", step, "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "--step {step}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--step"), "--step {step}: {err}");
    }
    assert!(!out.exists());
}

#[test]
fn robot_without_three_links_is_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("two.toml");
    std::fs::write(
        &file,
        "[base]\nmass = 10.0\ninertia = 1.0\njoint_offset = 0.5\n\
         [[link]]\nmass = 1.0\ninertia = 0.1\nlength = 1.0\ncom = 0.5\n\
         [[link]]\nmass = 1.0\ninertia = 0.1\nlength = 1.0\ncom = 0.5\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = ffsr(&["surface", "--robot", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.starts_with("error: ") && err.contains("exactly 3 links"), "{err}");
    assert!(!out.exists());
}
