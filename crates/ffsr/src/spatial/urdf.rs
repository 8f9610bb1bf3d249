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
//! - Errors name the link or joint: a moving joint off the chain (a branching tree), a
//!   `floating`/`planar`/`spherical` or mimic joint, a moving body without mass (URDF links
//!   without `<inertial>` have mass 0), non-finite numbers, a zero joint axis.

use super::model::{Body, Joint, JointKind, MassProperties, SpatialRobot};
use crate::error::Error;
use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::HashMap;

fn err(what: String) -> Error {
    Error::InvalidArgument { what }
}

fn pose(p: &urdf_rs::Pose, what: &str) -> Result<Isometry3<f64>, Error> {
    let (xyz, rpy) = (p.xyz.0, p.rpy.0);
    if !xyz.iter().chain(rpy.iter()).all(|v| v.is_finite()) {
        return Err(err(format!("{what}: origin has non-finite numbers")));
    }
    // URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll), which is nalgebra's from_euler_angles.
    Ok(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    ))
}

fn link_mass(link: &urdf_rs::Link) -> Result<MassProperties, Error> {
    let what = format!("link '{}' <inertial>", link.name);
    let i = &link.inertial;
    let t = &i.inertia;
    let values = [i.mass.value, t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz];
    if !values.iter().all(|v| v.is_finite()) {
        return Err(err(format!("{what} has non-finite numbers")));
    }
    if i.mass.value < 0.0 {
        return Err(err(format!("{what}: mass must be >= 0, got {}", i.mass.value)));
    }
    let tensor = Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
    let local = MassProperties { mass: i.mass.value, com: Vector3::zeros(), inertia: tensor };
    Ok(local.transformed(&pose(&i.origin, &what)?))
}

/// Parses URDF text into a spatial robot; `ee_frame` names the end-effector link (default:
/// the child link of the last moving joint).
pub fn robot_from_urdf(text: &str, ee_frame: Option<&str>) -> Result<SpatialRobot, Error> {
    let urdf = urdf_rs::read_from_string(text).map_err(|e| err(format!("invalid URDF: {e}")))?;
    let index: HashMap<&str, usize> =
        urdf.links.iter().enumerate().map(|(i, l)| (l.name.as_str(), i)).collect();
    if index.len() != urdf.links.len() {
        return Err(err("invalid URDF: two links have the same name".into()));
    }
    let nl = urdf.links.len();
    let mut parent_joint: Vec<Option<usize>> = vec![None; nl];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); nl];
    for (ji, j) in urdf.joints.iter().enumerate() {
        let p = *index.get(j.parent.link.as_str()).ok_or_else(|| {
            err(format!("joint '{}': parent link '{}' does not exist", j.name, j.parent.link))
        })?;
        let c = *index.get(j.child.link.as_str()).ok_or_else(|| {
            err(format!("joint '{}': child link '{}' does not exist", j.name, j.child.link))
        })?;
        if parent_joint[c].is_some() {
            return Err(err(format!("link '{}' is the child of two joints", j.child.link)));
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
        [] => return Err(err("invalid URDF: no root link (the joints form a loop)".into())),
        many => {
            let names: Vec<&str> = many.iter().map(|&l| urdf.links[l].name.as_str()).collect();
            return Err(err(format!(
                "invalid URDF: several root links ({}); a robot is one tree",
                names.join(", ")
            )));
        }
    };
    let moving = |ji: usize| urdf.joints[ji].joint_type != urdf_rs::JointType::Fixed;
    let child_of = |ji: usize| index[urdf.joints[ji].child.link.as_str()];

    // The end-effector link.
    let ee = match ee_frame {
        Some(name) => *index
            .get(name)
            .ok_or_else(|| err(format!("--ee-frame: the URDF has no link named '{name}'")))?,
        None => {
            // Links behind a moving joint with no moving joint further out.
            fn has_moving_below(
                l: usize,
                children: &[Vec<usize>],
                moving: &dyn Fn(usize) -> bool,
                child_of: &dyn Fn(usize) -> usize,
            ) -> bool {
                children[l].iter().any(|&ji| {
                    moving(ji) || has_moving_below(child_of(ji), children, moving, child_of)
                })
            }
            let tips: Vec<usize> = (0..nl)
                .filter(|&l| parent_joint[l].is_some_and(moving))
                .filter(|&l| !has_moving_below(l, &children, &moving, &child_of))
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
                        names.join(", ")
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
