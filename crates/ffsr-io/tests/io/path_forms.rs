//! Path forms of planar scenario files read from Rust: the arc given by centre, radius and its
//! start and end angles, checked against the circle equation and against the same arc given
//! by centre and sweep.

use ffsr::planner::Scenario;
use ffsr_io::scenario_file::from_toml_str;

const HEAD: &str = "[initial]\nbase_attitude_deg = 18.0\njoints_deg = [-35.0, 27.0, -5.0]\n";

fn err(text: &str) -> String {
    from_toml_str(text).unwrap_err().to_string()
}

/// The paper start's end-effector position, the centre of an arc through it, its radius and
/// the start angle (degrees) at which the circle passes the start.
fn circle() -> ([f64; 2], [f64; 2], f64, f64) {
    let s = Scenario::paper("qsm").unwrap().path.start();
    let c = [s.x - 0.5, s.y + 0.2];
    let r = (s.x - c[0]).hypot(s.y - c[1]);
    let a0 = (s.y - c[1]).atan2(s.x - c[0]).to_degrees();
    ([s.x, s.y], c, r, a0)
}

fn angles_arc(c: [f64; 2], r: f64, a0: f64, a1: f64, rest: &str) -> String {
    format!(
        "{HEAD}[path]\narc = {{ centre = [{:?}, {:?}], radius = {r:?}, start_angle_deg = {a0:?}, \
         end_angle_deg = {a1:?}, {rest} }}\n",
        c[0], c[1]
    )
}

#[test]
fn an_arc_from_start_to_end_angle_lies_on_its_circle_and_is_the_centre_sweep_arc() {
    let (_, c, r, a0) = circle();
    for (a1, rest) in
        [(a0 - 75.0, "speed = 0.02, ramp = 1.0"), (a0 + 400.0, "duration = 9, ramp = 2")]
    {
        let s = from_toml_str(&angles_arc(c, r, a0, a1, rest)).unwrap();
        let sweep = format!(
            "{HEAD}[path]\narc = {{ centre = [{:?}, {:?}], sweep_deg = {:?}, {rest} }}\n",
            c[0],
            c[1],
            a1 - a0
        );
        let same = from_toml_str(&sweep).unwrap();
        let d = s.path.duration();
        assert_eq!(d, same.path.duration());
        for k in 0..=400 {
            let t = d * k as f64 / 400.0;
            let (p, v) = s.path.sample(t);
            // The circle equation (x − cx)² + (y − cy)² = r², to 1e-12·r.
            assert!(((p.x - c[0]).hypot(p.y - c[1]) - r).abs() <= 1e-12 * r, "t = {t}");
            // The velocity is tangent to the circle: (p − c)·v = 0.
            assert!(((p.x - c[0]) * v[1] + (p.y - c[1]) * v[2]).abs() <= 1e-12 * r, "t = {t}");
            let (q, w) = same.path.sample(t);
            assert!((p.x - q.x).abs() <= 1e-12 && (p.y - q.y).abs() <= 1e-12, "t = {t}");
            assert!((0..3).all(|i| (v[i] - w[i]).abs() <= 1e-12), "t = {t}");
        }
        // It ends at the end angle, the turn end − start (counter-clockwise positive).
        let end = s.path.pose(d);
        let (sn, cs) = a1.to_radians().sin_cos();
        assert!((end.x - c[0] - r * cs).abs() <= 1e-12 * r, "{a1}");
        assert!((end.y - c[1] - r * sn).abs() <= 1e-12 * r, "{a1}");
    }
    // The speed profile the user gives: cruise 0.02 m/s between 1 s ramps.
    let s = from_toml_str(&angles_arc(c, r, a0, a0 - 75.0, "speed = 0.02, ramp = 1.0")).unwrap();
    let d = 1.0 + r * 75f64.to_radians() / 0.02;
    assert!((s.path.duration() - d).abs() < 1e-12);
    let v = s.path.velocity(d / 2.0);
    assert!((v[1].hypot(v[2]) - 0.02).abs() < 1e-14);
    // Clockwise: the angular momentum of the motion about the centre is negative.
    let p = s.path.pose(d / 2.0);
    assert!((p.x - c[0]) * v[2] - (p.y - c[1]) * v[1] < 0.0);
}

#[test]
fn bad_start_and_end_angles_name_their_field() {
    let (_, c, r, a0) = circle();
    let rest = "speed = 0.02, ramp = 1.0";
    let e = err(&angles_arc(c, r, a0, a0, rest));
    assert!(e.starts_with("path.arc.end_angle_deg must differ from start_angle_deg"), "{e}");
    let e = err(&angles_arc(c, 0.0, a0, a0 + 10.0, rest));
    assert!(e.starts_with("path.arc.radius must be a finite number > 0"), "{e}");
    let e = err(&angles_arc(c, -r, a0, a0 + 10.0, rest));
    assert!(e.starts_with("path.arc.radius must be a finite number > 0"), "{e}");
    // The start point on the circle must be the initial end-effector position.
    let e = err(&angles_arc(c, r, a0 + 1.0, a0 + 10.0, rest));
    assert!(e.starts_with("path.arc.start_angle_deg puts the arc's start at"), "{e}");
    assert!(e.contains("from the initial end-effector position"), "{e}");
    let e = err(&angles_arc(c, r * 1.01, a0, a0 + 10.0, rest));
    assert!(e.starts_with("path.arc.start_angle_deg puts the arc's start at"), "{e}");
    let e = err(&angles_arc(c, r, 1e9, a0 + 10.0, rest));
    assert!(e.starts_with("path.arc.start_angle_deg must be a number in"), "{e}");
    let text = angles_arc(c, r, a0, a0 + 10.0, rest);
    let e = err(&text.replace(&format!("radius = {r:?}, "), ""));
    assert!(e.starts_with("path.arc.radius is missing"), "{e}");
    let e = err(&text.replace(&format!("end_angle_deg = {:?}, ", a0 + 10.0), ""));
    assert!(e.starts_with("path.arc.end_angle_deg is missing"), "{e}");
    let e = err(&text.replace("speed = 0.02", "sweep_deg = 10.0, speed = 0.02"));
    assert!(e.starts_with("path.arc: give centre and sweep_deg, centre, radius"), "{e}");
}

/// A plain path CSV and the same knots written with what CSV writers and people add: quoted
/// fields (the header's names and every other row, as writers that quote everything do), spaces
/// around the other rows' fields, CRLF line ends, blank lines and comment lines (indented,
/// holding commas and quotes).
fn plain_and_decorated(header: &str, rows: &[Vec<f64>]) -> (String, String) {
    let join = |r: &[f64], f: &dyn Fn(f64) -> String| {
        r.iter().map(|v| f(*v)).collect::<Vec<_>>().join(",")
    };
    let plain: Vec<String> = rows.iter().map(|r| join(r, &|v| format!("{v:?}"))).collect();
    let decorated_rows: Vec<String> = rows
        .iter()
        .enumerate()
        .map(|(k, r)| {
            if k % 2 == 0 {
                join(r, &|v| format!("\"{v:?}\""))
            } else {
                join(r, &|v| format!("  {v:?}\t"))
            }
        })
        .collect();
    let head: Vec<String> = header.split(',').map(|h| format!("\"{h}\"")).collect();
    let decorated = format!(
        "# knots, from \"a tool\"\r\n{}\r\n\r\n  # an indented comment, with, commas\r\n{}\r\n",
        head.join(","),
        decorated_rows.join("\r\n\r\n")
    );
    (format!("{header}\n{}\n", plain.join("\n")), decorated)
}

#[test]
fn a_planar_path_csv_reads_quoted_fields_spaces_and_comment_lines_as_the_plain_file() {
    let s = Scenario::paper("qsm").unwrap().path.start();
    let rows: Vec<Vec<f64>> = (0..=8)
        .map(|k| {
            let t = 0.5 * k as f64;
            vec![t, s.attitude.to_degrees() - 0.1 * t, s.x - 0.05 * t, s.y + 0.01 * t * t]
        })
        .collect();
    let (plain, decorated) = plain_and_decorated("t,attitude_deg,x,y", &rows);
    let text = format!("{HEAD}[path]\ncsv = \"path.csv\"\ninterpolation = \"hermite\"\n");
    let read = |csv: &str| {
        ffsr_io::scenario_file::from_toml_str_with_files(
            &text,
            |_: &str| -> Result<ffsr::Robot, ffsr::Error> { unreachable!("no robot file") },
            |_| Ok(csv.to_string()),
        )
    };
    let a = read(&plain).unwrap();
    assert_eq!(a, read(&decorated).unwrap());
    assert!((a.path.pose(4.0).x - (s.x - 0.2)).abs() < 1e-12);
    // Errors still name the file's own line: the fourth knot is on line 11 of the decorated
    // file (comment, header, blank, comment, then knots on every other line from line 5).
    let bad = decorated.replacen(&format!("  {:?}\t", rows[3][2]), "  x0\t", 1);
    let e = read(&bad).unwrap_err().to_string();
    assert!(e.starts_with("path.csv line 11, column x must be a number, got 'x0'"), "{e}");
}

#[test]
fn a_spatial_path_csv_reads_quoted_fields_spaces_and_comment_lines_as_the_plain_file() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let example = std::fs::read_to_string(root.join("examples/ur5_satellite.toml")).unwrap();
    let urdf = root.join("tests/data/ur5_on_satellite.urdf");
    let wp = example.lines().find(|l| l.starts_with("waypoints = ")).unwrap();
    let text = example
        .replace(
            "\"../tests/data/ur5_on_satellite.urdf\"",
            &format!("{:?}", urdf.to_str().unwrap()),
        )
        .replace(wp, "csv = \"path.csv\"");
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let rows = vec![
        vec![1.0, 0.40, 0.10, 0.30, 1.0, 0.0, 0.0, 0.0],
        vec![2.5, 0.42, 0.12, 0.28, h, 0.0, 0.0, h],
        vec![4.0, 0.45, 0.10, 0.25, 0.6, 0.0, 0.0, 0.8],
    ];
    let (plain, decorated) = plain_and_decorated("t,x,y,z,qw,qx,qy,qz", &rows);
    let dir = tempfile::tempdir().unwrap();
    let read = |csv: &str| {
        std::fs::write(dir.path().join("path.csv"), csv).unwrap();
        ffsr_io::spatial_scenario::parse_spatial_scenario(&text, dir.path(), None)
    };
    let a = read(&plain).unwrap().tracking.path;
    assert_eq!(a, read(&decorated).unwrap().tracking.path);
    let bad = decorated.replacen(&format!("\"{:?}\"", rows[2][7]), "\"one\"", 1);
    let e = format!("{:#}", read(&bad).err().unwrap());
    assert!(e.contains("path.csv line 9, column qz must be a number, got 'one'"), "{e}");
}

#[test]
fn the_example_family_file_is_the_small_servicer_on_longer_paths() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let f = ffsr_io::study::family::load_family(&root.join("smallsat-family.toml")).unwrap();
    let robot = ffsr_io::robot::load_robot(Some(root.join("smallsat.toml").to_str().unwrap()));
    assert_eq!(f.robot, Some(robot.unwrap()));
    assert_eq!((f.joint_motion_deg, f.duration), (50.0, (2.0, 20.0)));
}
