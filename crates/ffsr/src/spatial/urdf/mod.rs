//! A [`SpatialRobot`] from URDF text (the `urdf-rs` parser; the library reads no files —
//! the caller passes the text).
//!
//! - The root link (the one link that is no joint's child) is the free-flying base.
//! - The chain runs from the root to the end-effector frame: a named link, or by default the
//!   child link of the last moving joint. Its `revolute`, `continuous` and `prismatic` joints
//!   are the degrees of freedom; joint limits are ignored.
//! - Every link attached by `fixed` joints (on the chain or off it) is welded into the body
//!   it hangs from: mass, centre of mass and the full inertia tensor combined, with the
//!   `<inertial>` origin's rotation applied (`I_link = R_rpy I R_rpyᵀ`).
//! - Budgets before parsing (a forward scan of the text, no recursion): at most
//!   [`MAX_URDF_BYTES`] bytes, elements nested at most [`MAX_URDF_DEPTH`] deep, at most
//!   [`MAX_URDF_ELEMENTS`] elements, [`MAX_URDF_ATTRIBUTES`] attributes per element and
//!   [`MAX_URDF_LINKS`] links and joints each.
//! - The links and joints form one tree: unique names, one root, each link reached once (a
//!   joint loop, a joint whose parent is its child, a link with two parents are errors).
//! - Errors name the link or joint (and the attribute and line where the text is at fault): a
//!   missing or malformed attribute, a moving joint off the chain (a branching tree), a
//!   `floating`/`planar`/`spherical` or mimic joint, a moving body without mass (URDF links
//!   without `<inertial>` have mass 0), non-finite numbers, a zero joint axis.

use super::model::{Body, Joint, JointKind, MassProperties, SpatialRobot};
use crate::error::Error;
use crate::model::{INERTIA_RANGE, LENGTH_RANGE, MASS_RANGE};
use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::{HashMap, HashSet};

mod scan;
pub use scan::{
    MAX_URDF_ATTRIBUTES, MAX_URDF_BYTES, MAX_URDF_DEPTH, MAX_URDF_ELEMENTS, MAX_URDF_LINKS,
};

fn err(what: String) -> Error {
    Error::InvalidArgument { what }
}

/// `'a', 'b', 'c'` (the first ten names, then how many more).
fn list(names: &[&str]) -> String {
    let mut s: Vec<String> = names.iter().take(10).map(|n| format!("'{n}'")).collect();
    if names.len() > 10 {
        s.push(format!("and {} more", names.len() - 10));
    }
    s.join(", ")
}

fn pose(p: &urdf_rs::Pose, what: &str) -> Result<Isometry3<f64>, Error> {
    let (xyz, rpy) = (p.xyz.0, p.rpy.0);
    if !xyz.iter().chain(rpy.iter()).all(|v| v.is_finite()) {
        return Err(err(format!("{what}: origin has non-finite numbers")));
    }
    let max = LENGTH_RANGE.1;
    if xyz.iter().any(|v| v.abs() > max) {
        return Err(err(format!(
            "{what}: origin xyz {xyz:?} must be within ±{max:e} m (the model's length range)"
        )));
    }
    if rpy.iter().any(|v| v.abs() > ANGLE_LIMIT_RAD) {
        return Err(err(format!("{what}: origin rpy {rpy:?} must be within ±1e6° (rad)")));
    }
    // URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll), which is nalgebra's from_euler_angles.
    Ok(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    ))
}

/// Largest rpy angle of an origin, rad (1e6°, the command line's angle range).
const ANGLE_LIMIT_RAD: f64 = 1e6 * std::f64::consts::PI / 180.0;

fn link_mass(link: &urdf_rs::Link) -> Result<MassProperties, Error> {
    let what = format!("link '{}' <inertial>", link.name);
    let i = &link.inertial;
    let t = &i.inertia;
    let values = [i.mass.value, t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz];
    if !values.iter().all(|v| v.is_finite()) {
        return Err(err(format!("{what} has non-finite numbers")));
    }
    let (_, m_max) = MASS_RANGE;
    if !(0.0..=m_max).contains(&i.mass.value) {
        return Err(err(format!(
            "{what}: mass must be in [0, {m_max:e}] kg, got {}",
            i.mass.value
        )));
    }
    let (_, i_max) = INERTIA_RANGE;
    if values[1..].iter().any(|v| v.abs() > i_max) {
        return Err(err(format!("{what}: inertia entries must be within ±{i_max:e} kg m²")));
    }
    let tensor = Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
    let local = MassProperties { mass: i.mass.value, com: Vector3::zeros(), inertia: tensor };
    Ok(local.transformed(&pose(&i.origin, &what)?))
}

/// Parses URDF text into a spatial robot; `ee_frame` names the end-effector link (default:
/// the child link of the last moving joint).
///
/// The text is checked first within the budgets [`MAX_URDF_BYTES`], [`MAX_URDF_DEPTH`],
/// [`MAX_URDF_ELEMENTS`] and [`MAX_URDF_LINKS`] (a forward scan, no recursion, see
/// [`scan`](self)); then the links and joints must form one tree: unique link and joint names,
/// every joint's parent and child existing and distinct, each link the child of at most one
/// joint, one root, and every link reached from the root (a link in a joint loop is an error,
/// never a body silently left out). The tree is walked with explicit stacks.
pub fn robot_from_urdf(text: &str, ee_frame: Option<&str>) -> Result<SpatialRobot, Error> {
    scan::check(text)?;
    let urdf = urdf_rs::read_from_string(text).map_err(|e| err(format!("invalid URDF: {e}")))?;
    let nl = urdf.links.len();
    let mut index: HashMap<&str, usize> = HashMap::with_capacity(nl);
    for (i, l) in urdf.links.iter().enumerate() {
        if index.insert(l.name.as_str(), i).is_some() {
            return Err(err(format!("invalid URDF: two links are named '{}'", l.name)));
        }
    }
    let mut joint_names: HashSet<&str> = HashSet::with_capacity(urdf.joints.len());
    for j in &urdf.joints {
        if !joint_names.insert(j.name.as_str()) {
            return Err(err(format!("invalid URDF: two joints are named '{}'", j.name)));
        }
    }
    let mut parent_joint: Vec<Option<usize>> = vec![None; nl];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); nl];
    for (ji, j) in urdf.joints.iter().enumerate() {
        let p = *index.get(j.parent.link.as_str()).ok_or_else(|| {
            err(format!("joint '{}': parent link '{}' does not exist", j.name, j.parent.link))
        })?;
        let c = *index.get(j.child.link.as_str()).ok_or_else(|| {
            err(format!("joint '{}': child link '{}' does not exist", j.name, j.child.link))
        })?;
        if p == c {
            return Err(err(format!(
                "joint '{}': link '{}' is both its parent and its child",
                j.name, j.child.link
            )));
        }
        if let Some(other) = parent_joint[c] {
            return Err(err(format!(
                "link '{}' is the child of two joints ('{}' and '{}')",
                j.child.link, urdf.joints[other].name, j.name
            )));
        }
        parent_joint[c] = Some(ji);
        children[p].push(ji);
        match j.joint_type {
            urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic
            | urdf_rs::JointType::Fixed => {}
            ref other => {
                return Err(err(format!(
                    "joint '{}' has type {other:?}; supported: revolute, continuous, prismatic, fixed",
                    j.name
                )));
            }
        }
        if j.mimic.is_some() && j.joint_type != urdf_rs::JointType::Fixed {
            return Err(err(format!("joint '{}': mimic joints are not supported", j.name)));
        }
    }
    let roots: Vec<usize> = (0..nl).filter(|&l| parent_joint[l].is_none()).collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] if nl == 0 => return Err(err("invalid URDF: no <link>".into())),
        [] => return Err(err("invalid URDF: no root link (the joints form a loop)".into())),
        many => {
            let names: Vec<&str> = many.iter().map(|&l| urdf.links[l].name.as_str()).collect();
            return Err(err(format!(
                "invalid URDF: several root links ({}); a robot is one tree",
                list(&names)
            )));
        }
    };
    let moving = |ji: usize| urdf.joints[ji].joint_type != urdf_rs::JointType::Fixed;
    let child_of = |ji: usize| index[urdf.joints[ji].child.link.as_str()];

    // Every link once from the root, parents before children (a preorder with an explicit
    // stack); with one root and one parent joint per link, the links not reached are exactly
    // those on joint loops.
    let mut order: Vec<usize> = Vec::with_capacity(nl);
    let mut reached = vec![false; nl];
    let mut stack = vec![root];
    reached[root] = true;
    while let Some(l) = stack.pop() {
        order.push(l);
        for &ji in &children[l] {
            let c = child_of(ji);
            if !std::mem::replace(&mut reached[c], true) {
                stack.push(c);
            }
        }
    }
    if order.len() != nl {
        let lost: Vec<&str> =
            (0..nl).filter(|&l| !reached[l]).map(|l| urdf.links[l].name.as_str()).collect();
        return Err(err(format!(
            "invalid URDF: the joints of link(s) {} form a loop, not reached from the root link \
             '{}' (a robot is one tree)",
            list(&lost),
            urdf.links[root].name
        )));
    }

    // The end-effector link.
    let ee = match ee_frame {
        Some(name) => *index
            .get(name)
            .ok_or_else(|| err(format!("--ee-frame: the URDF has no link named '{name}'")))?,
        None => {
            // Links behind a moving joint with no moving joint further out: children before
            // parents (the preorder reversed) gives each link whether a moving joint is below.
            let mut moving_below = vec![false; nl];
            for &l in order.iter().rev() {
                moving_below[l] =
                    children[l].iter().any(|&ji| moving(ji) || moving_below[child_of(ji)]);
            }
            let tips: Vec<usize> = (0..nl)
                .filter(|&l| parent_joint[l].is_some_and(moving))
                .filter(|&l| !moving_below[l])
                .collect();
            match tips.as_slice() {
                [t] => *t,
                [] => return Err(err("the URDF has no moving joint".into())),
                _ => {
                    let names: Vec<&str> =
                        tips.iter().map(|&l| urdf.links[l].name.as_str()).collect();
                    return Err(err(format!(
                        "the URDF is a branching tree (chain ends {}): only serial chains are \
                         supported",
                        list(&names)
                    )));
                }
            }
        }
    };
    // Links on the path root → ee.
    let mut on_path = vec![false; nl];
    let mut l = ee;
    on_path[l] = true;
    while let Some(ji) = parent_joint[l] {
        l = index[urdf.joints[ji].parent.link.as_str()];
        on_path[l] = true;
    }

    // Walk the tree from the root: each link gets its body and its frame in the body frame.
    let mut bodies: Vec<Body> =
        vec![Body { name: urdf.links[root].name.clone(), mass: MassProperties::zero() }];
    let mut joints: Vec<Joint> = Vec::new();
    let mut link_body = vec![usize::MAX; nl];
    let mut link_frame = vec![Isometry3::identity(); nl];
    let mut stack = vec![root];
    link_body[root] = 0;
    while let Some(l) = stack.pop() {
        let b = link_body[l];
        let mp = link_mass(&urdf.links[l])?.transformed(&link_frame[l]);
        bodies[b].mass = bodies[b].mass.combine(&mp);
        // Visit children in file order (deterministic), the chain's continuation last so the
        // body indices follow the chain.
        for &ji in children[l].iter().rev() {
            let j = &urdf.joints[ji];
            let c = child_of(ji);
            let origin = link_frame[l] * pose(&j.origin, &format!("joint '{}'", j.name))?;
            if moving(ji) {
                if !on_path[c] {
                    return Err(err(format!(
                        "joint '{}' ({:?}) is off the chain from '{}' to the end-effector frame \
                         '{}': branching trees are not supported (choose --ee-frame on the \
                         chain, or make the branch fixed)",
                        j.name, j.joint_type, urdf.links[root].name, urdf.links[ee].name
                    )));
                }
                let a = Vector3::from(j.axis.xyz.0);
                if !a.iter().all(|v| v.is_finite()) || a.norm() == 0.0 {
                    return Err(err(format!(
                        "joint '{}': axis must be a finite non-zero vector",
                        j.name
                    )));
                }
                let kind = if j.joint_type == urdf_rs::JointType::Prismatic {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                };
                // One moving joint per body: the body this joint starts is the next one.
                if b + 1 != bodies.len() {
                    return Err(err(format!("joint '{}': the chain is not serial", j.name)));
                }
                joints.push(Joint {
                    name: j.name.clone(),
                    kind,
                    origin,
                    axis: Unit::new_normalize(a),
                });
                bodies
                    .push(Body { name: urdf.links[c].name.clone(), mass: MassProperties::zero() });
                link_body[c] = bodies.len() - 1;
                link_frame[c] = Isometry3::identity();
            } else {
                link_body[c] = b;
                link_frame[c] = origin;
            }
            stack.push(c);
        }
    }
    // The stack visits the chain's moving joints in order only if each on-path link is
    // expanded after its off-path siblings; check the result rather than rely on it.
    let n = joints.len();
    if link_body[ee] != n {
        return Err(err(format!(
            "the end-effector frame '{}' is not behind the last moving joint of the chain",
            urdf.links[ee].name
        )));
    }
    SpatialRobot::new(
        Some(urdf.name.clone()),
        bodies,
        joints,
        urdf.links[ee].name.clone(),
        link_frame[ee],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn link(name: &str, mass: f64) -> String {
        format!(
            "<link name=\"{name}\"><inertial><mass value=\"{mass}\"/><inertia ixx=\"1\" ixy=\"0\" \
             ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>"
        )
    }
    fn joint(name: &str, kind: &str, parent: &str, child: &str) -> String {
        format!(
            "<joint name=\"{name}\" type=\"{kind}\"><parent link=\"{parent}\"/><child \
             link=\"{child}\"/><axis xyz=\"0 0 1\"/></joint>"
        )
    }
    /// A base `b` (100 kg) and a two-joint chain `b → u → w` (20 kg each), plus `extra`.
    fn chain(extra: &str) -> String {
        format!(
            "<robot name=\"t\">{}{}{}{}{}{extra}</robot>",
            link("b", 100.0),
            link("u", 20.0),
            link("w", 20.0),
            joint("j1", "revolute", "b", "u"),
            joint("j2", "revolute", "u", "w"),
        )
    }
    fn err(text: &str, ee: Option<&str>) -> String {
        robot_from_urdf(text, ee).unwrap_err().to_string()
    }

    #[test]
    fn every_link_is_reached_once_or_the_tree_is_refused() {
        assert!((robot_from_urdf(&chain(""), None).unwrap().total_mass() - 140.0).abs() < 1e-12);
        // A joint loop beside the tree: its 20 kg are not dropped, the file is refused.
        let looped = chain(&format!(
            "{}{}{}{}",
            link("p", 10.0),
            link("q", 10.0),
            joint("a", "fixed", "p", "q"),
            joint("c", "fixed", "q", "p")
        ));
        for ee in [None, Some("p"), Some("w")] {
            let e = err(&looped, ee);
            assert!(e.contains("'p', 'q' form a loop") && e.contains("root link 'b'"), "{e}");
        }
        // A loop through the whole robot: no root.
        let t = chain(&joint("back", "fixed", "w", "b"));
        assert!(err(&t, Some("w")).contains("no root link"), "{}", err(&t, Some("w")));
        // A joint whose parent is its child.
        let e =
            err(&chain(&format!("{}{}", link("s", 1.0), joint("self", "fixed", "s", "s"))), None);
        assert!(e.contains("joint 'self': link 's' is both its parent and its child"), "{e}");
        // Duplicate names.
        let e = err(&chain(&format!("{}{}", link("x", 1.0), joint("j2", "fixed", "w", "x"))), None);
        assert!(e.contains("two joints are named 'j2'"), "{e}");
        let e = err(&chain(&link("u", 1.0)), None);
        assert!(e.contains("two links are named 'u'"), "{e}");
        // Two parents, two roots.
        let e = err(&chain(&joint("j3", "fixed", "b", "w")), None);
        assert!(e.contains("link 'w' is the child of two joints ('j2' and 'j3')"), "{e}");
        let e = err(&chain(&link("lonely", 1.0)), None);
        assert!(e.contains("several root links ('b', 'lonely')"), "{e}");
    }

    #[test]
    fn a_long_tail_of_fixed_links_is_welded_without_recursion() {
        // MAX_URDF_LINKS − 3 fixed links hang from the tip: every gram is welded into the last
        // body, walked with explicit stacks (recursion this deep would overflow a test thread).
        let n = MAX_URDF_LINKS - 3;
        let mut tail = String::new();
        for k in 0..n {
            let parent = if k == 0 { "w".to_string() } else { format!("f{}", k - 1) };
            tail.push_str(&link(&format!("f{k}"), 0.5));
            tail.push_str(&format!(
                "<joint name=\"fj{k}\" type=\"fixed\"><parent link=\"{parent}\"/><child \
                 link=\"f{k}\"/><origin xyz=\"0.001 0 0\"/></joint>"
            ));
        }
        let text = chain(&tail);
        let r = std::thread::Builder::new()
            .stack_size(512 << 10)
            .spawn(move || robot_from_urdf(&text, None))
            .unwrap()
            .join()
            .unwrap()
            .unwrap();
        assert_eq!(r.dof(), 2);
        let want = 140.0 + 0.5 * n as f64;
        assert!((r.total_mass() - want).abs() < 1e-9, "{} vs {want}", r.total_mass());
        assert!((r.bodies()[2].mass.mass - (20.0 + 0.5 * n as f64)).abs() < 1e-9);
        // The welded centre of mass: 20 kg at 0 and 0.5 kg at 0.001 k m for k = 1..n.
        let moment = 0.5 * 0.001 * (n * (n + 1) / 2) as f64;
        let com_x = moment / (20.0 + 0.5 * n as f64);
        assert!((r.bodies()[2].mass.com.x - com_x).abs() < 1e-9 * com_x);
    }

    #[test]
    fn namespace_misuse_is_an_error_not_a_parser_panic() {
        // Found by the URDF fuzzer (a redeclared `xmlns` prefix, an attribute `:e` with an empty
        // prefix): the XML parser panics printing such an element back.
        let found =
            include_str!("../../../../../fuzz/seeds/urdf/crash-xmlns-prefix-redeclared.urdf");
        let empty_prefix =
            include_str!("../../../../../fuzz/seeds/urdf/crash-empty-namespace-prefix.urdf");
        for text in [found, empty_prefix, "<robot xmlns:xmlns=\"g1\"/>"] {
            let e = robot_from_urdf(text, None).unwrap_err().to_string();
            assert!(e.contains("invalid URDF"), "{e}");
        }
        let e = robot_from_urdf(&chain("").replace("<robot ", "<robot xmlns:xmlns=\"g1\" "), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("the prefix xmlns must not be declared"), "{e}");
        // A xacro namespace declaration is fine.
        let xacro =
            chain("").replace("<robot ", "<robot xmlns:xacro=\"http://www.ros.org/wiki/xacro\" ");
        assert_eq!(robot_from_urdf(&xacro, None).unwrap().dof(), 2);
    }

    #[test]
    fn out_of_range_numbers_name_the_link_or_joint() {
        let e = err(&chain("").replace("value=\"20\"", "value=\"1e10\""), None);
        assert!(e.contains("link 'u' <inertial>: mass must be in [0, 1e9] kg"), "{e}");
        let e = err(&chain("").replace("ixx=\"1\"", "ixx=\"1e16\""), None);
        assert!(e.contains("link 'b' <inertial>: inertia entries"), "{e}");
        let far = chain("")
            .replace("<child link=\"w\"/>", "<child link=\"w\"/><origin xyz=\"0 20000 0\"/>");
        let e = err(&far, None);
        assert!(e.contains("joint 'j2': origin xyz") && e.contains("±1e4 m"), "{e}");
    }
}
