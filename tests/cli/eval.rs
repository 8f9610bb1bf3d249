//! End-to-end tests of `ffsr eval`.

use super::common::{ffsr, json};

#[test]
fn paper_initial_state_pose() {
    let v = json(&["eval", "--format", "json"]);
    // notes.md: X_e(t0) = 5.0°, 14.151 m, 0.513 m (printed rounded).
    assert!((v["pose"]["attitude_deg"].as_f64().unwrap() - 5.0).abs() < 0.01);
    assert!((v["pose"]["x"].as_f64().unwrap() - 14.151).abs() < 1e-3);
    assert!((v["pose"]["y"].as_f64().unwrap() - 0.513).abs() < 1e-3);
    let j = v["jacobian"].as_array().unwrap();
    assert_eq!(j.len(), 3);
    assert!(j.iter().all(|r| r.as_array().unwrap().len() == 3));
    assert_eq!(v["momentum_row"]["joints"].as_array().unwrap().len(), 3);
    assert_eq!(v["virtual_lengths"].as_array().unwrap().len(), 4);
    let det = v["det"].as_f64().unwrap();
    assert_eq!(v["kappa"].as_f64().unwrap(), det.abs());
}

#[test]
fn json_is_full_precision_and_matches_the_library() {
    let v = json(&["eval", "--format", "json", "--base-attitude", "-10", "--joints", "-35,27,-5"]);
    let robot = ffsr::Robot::paper();
    let d = f64::to_radians;
    let s = ffsr::State::new(d(-10.0), vec![d(-35.0), d(27.0), d(-5.0)]);
    let j = robot.jacobian(&s);
    // Full precision: the printed numbers agree with the library to a few ulp. (Not bit for
    // bit: the binary and this test are separate compilations, and libm's sin/cos vs sincos
    // may differ in the last bit.) Six or ten printed digits would fail this by far.
    let close =
        |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs()).max(1e-3);
    for r in 0..3 {
        for c in 0..3 {
            let printed = v["jacobian"][r][c].as_f64().unwrap();
            assert!(close(printed, j[(r, c)]), "J[{r},{c}]: {printed} vs {}", j[(r, c)]);
        }
    }
    let x = v["pose"]["x"].as_f64().unwrap();
    assert!(close(x, robot.pose(&s).x), "{x}");
    // The printed text is the shortest form that round-trips (serde_json/ryu).
    let text = String::from_utf8(ffsr(&["eval", "--format", "json"]).stdout).unwrap();
    let line = text.lines().find(|l| l.contains("\"x\"")).unwrap();
    let printed = line.split(':').nth(1).unwrap().trim().trim_end_matches(',');
    let value: f64 = printed.parse().unwrap();
    assert_eq!(printed, format!("{value}"), "not the shortest round-trip form");
}

#[test]
fn output_is_deterministic() {
    let a = ffsr(&["eval", "--format", "json"]).stdout;
    let b = ffsr(&["eval", "--format", "json"]).stdout;
    assert_eq!(a, b);
}

#[test]
fn text_output_is_labelled() {
    let out = ffsr(&["eval"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("κ") && text.contains("°") && text.contains(" m"), "{text}");
}

#[test]
fn bad_input_exits_2_with_a_message() {
    for args in [
        vec!["eval", "--joints", "1,2"],
        vec!["eval", "--joints", "1,x,2"],
        vec!["eval", "--base-attitude", "NaN"],
        vec!["eval", "--robot", "/nonexistent/robot.toml"],
        vec!["eval", "--format", "xml"],
    ] {
        let out = ffsr(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.is_empty() && !err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn robot_file_errors_name_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_string_lossy().into_owned()
    };
    let good = "[base]\nmass = 400.0\ninertia = 66.7\njoint_offset = 1.0\n\
                [[link]]\nmass = 40.0\ninertia = 30.0\nlength = 3.0\ncom = 0.5\n\
                [[link]]\nmass = 30.0\ninertia = 20.0\nlength = 2.5\ncom = 0.5\n\
                [[link]]\nmass = 20.0\ninertia = 5.0\nlength = 1.5\ncom = 0.4\n";
    let ok = write("good.toml", good);
    let v = json(&["eval", "--robot", &ok, "--format", "json", "--joints", "10,20,30"]);
    assert!(v["kappa"].as_f64().unwrap() > 0.0);

    let cases = [
        (
            "neg.toml",
            good.replacen("mass = 30.0", "mass = -1", 1),
            "link[2].mass must be in [1e-9, 1e9] kg, got -1",
        ),
        ("com.toml", good.replacen("com = 0.4", "com = 1.2", 1), "link[3].com must be in [0, 1]"),
        ("key.toml", format!("colour = 3\n{good}"), "colour"),
        ("syntax.toml", good.replacen("mass = 400.0", "mass = ", 1), "invalid robot file"),
        (
            "nolinks.toml",
            "[base]\nmass = 1.0\ninertia = 1.0\njoint_offset = 0.0\n".to_string(),
            "at least one link",
        ),
    ];
    for (name, text, expected) in cases {
        let p = write(name, &text);
        let out = ffsr(&["eval", "--robot", &p]);
        assert_eq!(out.status.code(), Some(2), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(expected), "{name}: {err}");
    }
}

#[test]
fn other_link_counts_work_without_det() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("two.toml");
    std::fs::write(
        &p,
        "[base]\nmass = 100.0\ninertia = 10.0\njoint_offset = 0.5\n\
         [[link]]\nmass = 10.0\ninertia = 1.0\nlength = 1.0\ncom = 0.5\n\
         [[link]]\nmass = 10.0\ninertia = 1.0\nlength = 1.0\ncom = 0.5\n",
    )
    .unwrap();
    let v =
        json(&["eval", "--robot", p.to_str().unwrap(), "--joints", "10,-20", "--format", "json"]);
    assert_eq!(v["jacobian"][0].as_array().unwrap().len(), 2);
    assert!(v["det"].is_null());
    let out = ffsr(&["eval", "--robot", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
}
