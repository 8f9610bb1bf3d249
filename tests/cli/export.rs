//! End-to-end tests of `ffsr export`.

/// The numbers of attribute `attr` on every element `<tag …>` of an XML text, in order.
use super::common::ffsr;

fn attrs(xml: &str, tag: &str, attr: &str) -> Vec<String> {
    xml.split(&format!("<{tag} "))
        .skip(1)
        .filter_map(|e| {
            let e = &e[..e.find('>').unwrap()];
            let start = e.find(&format!("{attr}=\""))? + attr.len() + 2;
            Some(e[start..start + e[start..].find('"').unwrap()].to_string())
        })
        .collect()
}

#[test]
fn mjcf_has_the_robot_inertials_and_a_free_planar_base() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("paper.xml");
    let out = ffsr(&["export", "--format", "mjcf", "--out", file.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let xml = std::fs::read_to_string(&file).unwrap();
    let robot = ffsr::Robot::paper();
    let mut masses = vec![robot.base().mass];
    masses.extend(robot.links().iter().map(|l| l.mass));
    let got: Vec<f64> =
        attrs(&xml, "inertial", "mass").iter().map(|m| m.parse().unwrap()).collect();
    assert_eq!(got, masses);
    // xx = yy = zz = I_j, exactly (shortest round-trip numbers).
    let inertia: Vec<Vec<f64>> = attrs(&xml, "inertial", "diaginertia")
        .iter()
        .map(|s| s.split(' ').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(inertia[1], vec![robot.links()[0].inertia; 3]);
    // CoM offsets c_j1 L_j along each link.
    let pos: Vec<f64> = attrs(&xml, "inertial", "pos")
        .iter()
        .map(|s| s.split(' ').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(pos[3], robot.links()[2].com * robot.links()[2].length);
    let joints = attrs(&xml, "joint", "type");
    assert_eq!(joints, ["slide", "slide", "hinge", "hinge", "hinge", "hinge"]);
    assert!(xml.contains("gravity=\"0 0 0\"") && xml.contains("contact=\"disable\""));
    assert!(xml.contains("<site name=\"end_effector\" pos=\"7 0 0\""));
}

#[test]
fn urdf_to_stdout_and_bad_robot_exits_2() {
    let out = ffsr(&["export", "--format", "urdf", "--out", "-"]);
    assert!(out.status.success());
    let xml = String::from_utf8(out.stdout).unwrap();
    assert!(xml.contains("type=\"planar\"") && xml.matches("type=\"continuous\"").count() == 3);
    let out = ffsr(&["export", "--robot", "no-such.toml", "--format", "urdf", "--out", "-"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("does not exist"));
}
