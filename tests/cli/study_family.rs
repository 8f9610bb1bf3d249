//! `ffsr study --family FILE.toml`: the family of cases (robot, path ranges) from a TOML table,
//! the same study as the options give, checked field by field.

use super::common::{example, fails_with, ffsr, tree};

#[test]
fn a_family_file_gives_the_study_of_the_same_options_and_its_cases_record_the_robot() {
    let dir = tempfile::tempdir().unwrap();
    let robot = example("smallsat.toml");
    // The robot file relative to the family file's folder.
    std::fs::copy(&robot, dir.path().join("arm.toml")).unwrap();
    let family = dir.path().join("family.toml");
    std::fs::write(
        &family,
        "robot = \"arm.toml\"\njoint_motion_deg = 50\nduration_s = [2.0, 20.0]\n",
    )
    .unwrap();
    let (a, b) = (dir.path().join("file"), dir.path().join("options"));
    let common = ["study", "--cases", "2", "--methods", "dls", "--threads", "1"];
    let r = ffsr(
        &[&common[..], &["--family", family.to_str().unwrap(), "--out", a.to_str().unwrap()]]
            .concat(),
    );
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stdout).contains("2 cases of robot smallsat-150"));
    let flags = ["--robot", &robot, "--joint-motion-deg", "50", "--duration", "2,20"];
    let r = ffsr(&[&common[..], &flags[..], &["--out", b.to_str().unwrap()]].concat());
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let (fa, fb) = (tree(&a), tree(&b));
    assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>());
    for (name, x) in &fa {
        assert!(*x == fb[name], "{name} differs between --family and the options");
    }
    // Each case holds the robot: its name and its base's mass and inertia.
    for i in 0..2 {
        let case = std::fs::read_to_string(a.join(format!("cases/{i:04}.toml"))).unwrap();
        assert!(case.contains("name = \"smallsat-150\""), "case {i}");
        assert!(case.contains("mass = 150.0") && case.contains("inertia = 25.0"), "case {i}");
    }
    let summary = std::fs::read_to_string(a.join("summary.json")).unwrap();
    assert!(summary.contains("\"joint_motion_deg\": 50.0"), "{summary}");
}

#[test]
fn a_bad_family_file_names_its_field_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    let run = |text: &str, needle: &str| {
        let f = dir.path().join("f.toml");
        std::fs::write(&f, text).unwrap();
        fails_with(&["study", "--cases", "2", "--family", f.to_str().unwrap(), "--out", o], needle);
        assert!(!out.exists(), "{text}");
    };
    run("joint_motion_deg = 5\n", "joint_motion_deg must be in (10, 180]°, got 5");
    run(
        "duration_s = [1.0, 15.0]\n",
        "duration_s must be [LO, HI] s with 2 ≤ LO < HI ≤ 60, got [1, 15]",
    );
    run("duration_s = [2.0]\n", "duration_s");
    run("joint_motion = 50\n", "unknown field `joint_motion`");
    run("robot = \"missing.toml\"\n", "robot: a robot file (relative to the family file)");
    run("robot = \"arm.urdf\"\n", "robot: arm.urdf is a URDF robot");
    let four = "robot = { base = { mass = 200.0, inertia = 30.0, joint_offset = 0.4 }, link = [\
                { mass = 20.0, inertia = 6.7, length = 2.0, com = 0.5 }, \
                { mass = 20.0, inertia = 6.7, length = 2.0, com = 0.5 }, \
                { mass = 20.0, inertia = 6.7, length = 2.0, com = 0.5 }, \
                { mass = 15.0, inertia = 3.2, length = 1.6, com = 0.5 }] }\n";
    run(four, "robot needs three links (the study's methods), got 4");
    run(
        "robot = { base = { mass = -1.0, inertia = 30.0, joint_offset = 0.4 }, link = [] }\n",
        "robot.",
    );
    let f = dir.path().join("ok.toml");
    std::fs::write(&f, "joint_motion_deg = 40\n").unwrap();
    let f = f.to_str().unwrap();
    fails_with(&["study", "--family", f, "--robot", "paper", "--out", o], "cannot be used with");
    fails_with(&["study", "--family", f, "--duration", "2,10", "--out", o], "cannot be used with");
    fails_with(&["study", "--family", "/nonexistent/f.toml", "--out", o], "family file");
}
