//! A URDF robot as a model for other simulators (`ffsr export --robot X.urdf`): MuJoCo MJCF,
//! and URDF again as the welded chain ffsr computes with.
//!
//! Both describe the library's [`SpatialRobot`]: the base and one body per moving joint, every
//! link attached by a fixed joint welded into the body it hangs from (mass, centre of mass and
//! full inertia tensor combined). Body frames are the URDF link frames of those bodies; joint
//! `i` sits at its origin in the parent body's frame and turns (slides) the child about
//! (along) its unit axis. Numbers are printed in Rust's shortest round-trip form, i.e. exactly.

use crate::export::{ExportFormat, num};
use anyhow::{Result, bail};
use ffsr::spatial::{JointKind, JointLimits, SpatialRobot};
use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3};
use std::fmt::Write as _;

/// The robot in the given format.
pub fn export(
    robot: &SpatialRobot,
    limits: &[JointLimits],
    format: ExportFormat,
) -> Result<String> {
    match format {
        ExportFormat::Mjcf => mjcf(robot, limits),
        ExportFormat::Urdf => urdf(robot, limits),
    }
}

/// `s` for an XML attribute value.
fn attr(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

fn vec3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

/// `w x y z` of the rotation of `pose`.
fn quat(pose: &Isometry3<f64>) -> String {
    let q = pose.rotation.quaternion();
    format!("{} {} {} {}", num(q.w), num(q.i), num(q.j), num(q.k))
}

/// The symmetrised tensor (the library symmetrises it the same way).
fn tensor(i: &Matrix3<f64>) -> Matrix3<f64> {
    (i + i.transpose()) * 0.5
}

/// A name not in `taken`: `base`, else `base_2`, `base_3`, …
fn unique(base: &str, taken: &[&str]) -> String {
    if !taken.contains(&base) {
        return base.to_string();
    }
    (2..).map(|k| format!("{base}_{k}")).find(|c| !taken.contains(&c.as_str())).unwrap()
}

/// MuJoCo accepts a body's inertia only with positive principal moments that satisfy the
/// triangle inequality (`A + B ≥ C`); refuse rather than write a different robot.
fn check_mujoco_inertias(robot: &SpatialRobot) -> Result<()> {
    for b in robot.bodies() {
        let eig = tensor(&b.mass.inertia).symmetric_eigenvalues();
        let (lo, hi) = (eig.min(), eig.max());
        if lo <= 0.0 {
            bail!(
                "link '{}' (with the links welded to it) has principal moment of inertia {lo:e}: \
                 MuJoCo needs positive principal moments on every body",
                b.name
            );
        }
        let sum = eig.sum();
        if sum - hi < hi * (1.0 - 1e-12) {
            bail!(
                "link '{}' has principal moments {} {} {} that violate the triangle inequality \
                 (A + B ≥ C), which MuJoCo requires",
                b.name,
                eig[0],
                eig[1],
                eig[2]
            );
        }
    }
    Ok(())
}

/// The MuJoCo model: bodies named after their URDF links (`world`, MuJoCo's own, becomes
/// `world_link`), the base body with a free joint (`qpos` = base position, base
/// orientation `w x y z`, joints; `qvel` = base linear velocity in world axes, base angular
/// velocity in base axes, joint rates), one nested body per moving joint with a `hinge`
/// (revolute) or `slide` (prismatic) joint of the URDF name and axis and its URDF range as a
/// MuJoCo joint limit, explicit inertials (mass, centre of mass `pos`, the full tensor as
/// `fullinertia`, MuJoCo finds the principal frame), a site `end_effector` at the end-effector
/// frame, gravity and contacts off. Geoms are visual only (`inertiafromgeom="false"`, no
/// contacts).
pub fn mjcf(robot: &SpatialRobot, limits: &[JointLimits]) -> Result<String> {
    check_mujoco_inertias(robot)?;
    let bodies = robot.bodies();
    let joints = robot.joints();
    let joint_names: Vec<&str> = joints.iter().map(|j| j.name.as_str()).collect();
    // MuJoCo names its world body `world`: a URDF link of that name (a common massless root)
    // gets another name.
    let mut taken: Vec<&str> = bodies.iter().map(|b| b.name.as_str()).collect();
    taken.push("world");
    let body_names: Vec<String> = bodies
        .iter()
        .map(|b| if b.name == "world" { unique("world_link", &taken) } else { b.name.clone() })
        .collect();
    let free = unique(&format!("{}_free", body_names[0]), &joint_names);
    let reach = joints.iter().map(|j| j.origin.translation.vector.norm()).fold(0.0, f64::max);
    let r = num((0.02 * reach).max(1e-3));
    let name = attr(robot.name().unwrap_or("robot"));
    let mut x = String::new();
    let _ =
        writeln!(x, "<!-- Spatial free-floating robot exported by ffsr (fixed links welded). -->");
    let _ = writeln!(x, "<mujoco model=\"{name}\">");
    let _ =
        writeln!(x, "  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\"/>");
    let _ = writeln!(x, "  <option gravity=\"0 0 0\" timestep=\"0.001\">");
    let _ = writeln!(x, "    <flag contact=\"disable\"/>");
    let _ = writeln!(x, "  </option>");
    let _ = writeln!(x, "  <worldbody>");
    let mut indent = String::from("    ");
    for (k, b) in bodies.iter().enumerate() {
        let pose = if k == 0 {
            String::new()
        } else {
            let o = &joints[k - 1].origin;
            format!(" pos=\"{}\" quat=\"{}\"", vec3(&o.translation.vector), quat(o))
        };
        let _ = writeln!(x, "{indent}<body name=\"{}\"{pose}>", attr(&body_names[k]));
        let inner = format!("{indent}  ");
        if k == 0 {
            let _ = writeln!(x, "{inner}<freejoint name=\"{}\"/>", attr(&free));
        } else {
            let j = &joints[k - 1];
            let kind = if j.kind == JointKind::Revolute { "hinge" } else { "slide" };
            let range = limits
                .get(k - 1)
                .and_then(|l| l.range)
                .map_or(String::new(), |(lo, hi)| format!(" range=\"{} {}\"", num(lo), num(hi)));
            let _ = writeln!(
                x,
                "{inner}<joint name=\"{}\" type=\"{kind}\" axis=\"{}\"{range}/>",
                attr(&j.name),
                vec3(&j.axis.into_inner())
            );
        }
        let i = tensor(&b.mass.inertia);
        let _ = writeln!(
            x,
            "{inner}<inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
            vec3(&b.mass.com),
            num(b.mass.mass),
            num(i[(0, 0)]),
            num(i[(1, 1)]),
            num(i[(2, 2)]),
            num(i[(0, 1)]),
            num(i[(0, 2)]),
            num(i[(1, 2)])
        );
        // Visual: a capsule from this body's origin to the next joint (or the end effector).
        let to = if k < joints.len() {
            joints[k].origin.translation.vector
        } else {
            robot.ee_offset().translation.vector
        };
        if to.norm() > 1e-9 {
            let _ = writeln!(
                x,
                "{inner}<geom type=\"capsule\" fromto=\"0 0 0 {}\" size=\"{r}\" contype=\"0\" conaffinity=\"0\"/>",
                vec3(&to)
            );
        }
        if k == joints.len() {
            let e = robot.ee_offset();
            let _ = writeln!(
                x,
                "{inner}<site name=\"end_effector\" pos=\"{}\" quat=\"{}\" size=\"{r}\"/>",
                vec3(&e.translation.vector),
                quat(e)
            );
        }
        indent = inner;
    }
    for _ in bodies {
        indent.truncate(indent.len() - 2);
        let _ = writeln!(x, "{indent}</body>");
    }
    let _ = writeln!(x, "  </worldbody>");
    let _ = writeln!(x, "</mujoco>");
    Ok(x)
}

/// URDF `rpy` of a rotation (`R = Rz(yaw) Ry(pitch) Rx(roll)`), backward stable near
/// `pitch = ±π/2` too: pitch by `atan2` (not `asin`), yaw from the first column, and roll fitted
/// to what is left, `Rx(roll) = (Rz(yaw) Ry(pitch))ᵀ R`, so that the three angles rebuild `R`
/// to rounding even where yaw and roll separately are ill-conditioned.
fn rpy(r: &UnitQuaternion<f64>) -> (f64, f64, f64) {
    let m = r.to_rotation_matrix().into_inner();
    let pitch = (-m[(2, 0)]).atan2(m[(0, 0)].hypot(m[(1, 0)]));
    let yaw = m[(1, 0)].atan2(m[(0, 0)]);
    let rest = UnitQuaternion::from_euler_angles(0.0, pitch, yaw)
        .to_rotation_matrix()
        .into_inner()
        .transpose()
        * m;
    (rest[(2, 1)].atan2(rest[(2, 2)]), pitch, yaw)
}

/// `xyz` and `rpy` of a pose.
fn origin(pose: &Isometry3<f64>) -> String {
    let (roll, pitch, yaw) = rpy(&pose.rotation);
    format!(
        "<origin xyz=\"{}\" rpy=\"{} {} {}\"/>",
        vec3(&pose.translation.vector),
        num(roll),
        num(pitch),
        num(yaw)
    )
}

/// The welded chain as URDF: one link per body with its combined `<inertial>` (origin at the
/// centre of mass, the full tensor in the link frame), the moving joints with their origins,
/// axes and limits (`continuous` for a revolute joint without a range), and the end-effector
/// frame as a massless link on a fixed joint when it is not a body's own frame. Read back
/// with `--ee-frame` set to the end-effector name, it is the same robot.
pub fn urdf(robot: &SpatialRobot, limits: &[JointLimits]) -> Result<String> {
    let bodies = robot.bodies();
    let joints = robot.joints();
    let mut x = String::new();
    let _ = writeln!(x, "<?xml version=\"1.0\"?>");
    let _ =
        writeln!(x, "<!-- Spatial free-floating robot exported by ffsr: fixed links welded. -->");
    let _ = writeln!(x, "<robot name=\"{}\">", attr(robot.name().unwrap_or("robot")));
    for b in bodies {
        let i = tensor(&b.mass.inertia);
        let _ = writeln!(x, "  <link name=\"{}\">", attr(&b.name));
        let _ = writeln!(x, "    <inertial>");
        let _ = writeln!(x, "      <origin xyz=\"{}\" rpy=\"0 0 0\"/>", vec3(&b.mass.com));
        let _ = writeln!(x, "      <mass value=\"{}\"/>", num(b.mass.mass));
        let _ = writeln!(
            x,
            "      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>",
            num(i[(0, 0)]),
            num(i[(0, 1)]),
            num(i[(0, 2)]),
            num(i[(1, 1)]),
            num(i[(1, 2)]),
            num(i[(2, 2)])
        );
        let _ = writeln!(x, "    </inertial>");
        let _ = writeln!(x, "  </link>");
    }
    for (i, j) in joints.iter().enumerate() {
        let l = limits.get(i).copied().unwrap_or_default();
        let kind = match (j.kind, l.range) {
            (JointKind::Prismatic, _) => "prismatic",
            (JointKind::Revolute, Some(_)) => "revolute",
            (JointKind::Revolute, None) => "continuous",
        };
        let _ = writeln!(x, "  <joint name=\"{}\" type=\"{kind}\">", attr(&j.name));
        let _ = writeln!(x, "    <parent link=\"{}\"/>", attr(&bodies[i].name));
        let _ = writeln!(x, "    <child link=\"{}\"/>", attr(&bodies[i + 1].name));
        let _ = writeln!(x, "    {}", origin(&j.origin));
        let _ = writeln!(x, "    <axis xyz=\"{}\"/>", vec3(&j.axis.into_inner()));
        // Undeclared values as 0, which reads back as undeclared.
        let (lo, hi) = l.range.unwrap_or((0.0, 0.0));
        let range = if kind == "continuous" {
            String::new()
        } else {
            format!("lower=\"{}\" upper=\"{}\" ", num(lo), num(hi))
        };
        let _ = writeln!(
            x,
            "    <limit {range}effort=\"{}\" velocity=\"{}\"/>",
            num(l.effort.unwrap_or(0.0)),
            num(l.velocity.unwrap_or(0.0))
        );
        let _ = writeln!(x, "  </joint>");
    }
    let last = &bodies[bodies.len() - 1].name;
    if robot.ee_name() != last {
        let names: Vec<&str> = joints.iter().map(|j| j.name.as_str()).collect();
        let weld = unique(&format!("{}_fixed", robot.ee_name()), &names);
        let _ = writeln!(x, "  <link name=\"{}\"/>", attr(robot.ee_name()));
        let _ = writeln!(x, "  <joint name=\"{}\" type=\"fixed\">", attr(&weld));
        let _ = writeln!(x, "    <parent link=\"{}\"/>", attr(last));
        let _ = writeln!(x, "    <child link=\"{}\"/>", attr(robot.ee_name()));
        let _ = writeln!(x, "    {}", origin(robot.ee_offset()));
        let _ = writeln!(x, "  </joint>");
    }
    let _ = writeln!(x, "</robot>");
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_rebuilds_the_rotation_near_gimbal_lock() {
        let half_pi = std::f64::consts::FRAC_PI_2;
        for (r, p, y) in [
            (0.3, 1.570796325, -0.2),
            (0.0, half_pi, 0.0),
            (1.0, -half_pi + 1e-9, 2.0),
            (-2.5, 0.4, 3.0),
            (0.1, -1.570796325, 0.7),
        ] {
            let q = UnitQuaternion::from_euler_angles(r, p, y);
            let (a, b, c) = rpy(&q);
            let back = UnitQuaternion::from_euler_angles(a, b, c);
            assert!(q.angle_to(&back) < 1e-15, "{r} {p} {y}: {}", q.angle_to(&back));
        }
    }
}
