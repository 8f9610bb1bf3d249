//! Tests of the spatial kinematics by independent routes: a link-level model written here
//! from the URDF (every URDF link its own rigid body, no welding, its own forward
//! kinematics), finite differences of the constrained motion, momentum body sums, rotation
//! invariance, and the planar paper robot rebuilt in URDF.

use super::*;
use crate::{Robot, State};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6};
use std::collections::HashMap;

/// Deterministic xorshift generator.
pub(crate) struct Rng(u64);

impl Rng {
    pub(crate) fn new(seed: u64) -> Rng {
        Rng(seed ^ 0x9e37_79b9_7f4a_7c15)
    }
    pub(crate) fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub(crate) fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn vec(&mut self, lo: f64, hi: f64) -> Vector3<f64> {
        Vector3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }
    pub(crate) fn quaternion(&mut self) -> UnitQuaternion<f64> {
        let v = nalgebra::Vector4::new(
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
        );
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::from(v))
    }
}

fn fmt3(v: Vector3<f64>) -> String {
    format!("{:e} {:e} {:e}", v.x, v.y, v.z)
}

/// An `<inertial>` with a rotated origin and a full (non-diagonal) tensor that is physical
/// (principal moments from a random point-mass spread, so they satisfy the triangle rule).
fn inertial(rng: &mut Rng, mass: f64, com_scale: f64) -> String {
    let spread = rng.vec(0.05, 1.0);
    let (a, b, c) = (spread.x * spread.x, spread.y * spread.y, spread.z * spread.z);
    let diag = Matrix3::from_diagonal(&Vector3::new(b + c, a + c, a + b)) * mass;
    let r = rng.quaternion().to_rotation_matrix().into_inner();
    let t = r * diag * r.transpose();
    format!(
        "<inertial><origin xyz=\"{}\" rpy=\"{}\"/><mass value=\"{mass:e}\"/>\
         <inertia ixx=\"{:e}\" ixy=\"{:e}\" ixz=\"{:e}\" iyy=\"{:e}\" iyz=\"{:e}\" izz=\"{:e}\"/></inertial>",
        fmt3(rng.vec(-com_scale, com_scale)),
        fmt3(rng.vec(-3.0, 3.0)),
        t[(0, 0)],
        t[(0, 1)],
        t[(0, 2)],
        t[(1, 1)],
        t[(1, 2)],
        t[(2, 2)]
    )
}

/// A random chain in URDF: a base whose CoM is off its frame origin, `n` moving joints
/// (revolute, continuous, prismatic) with rotated origins and non-unit axes, fixed
/// intermediate links (some massless), fixed side branches, and a tool frame `tool`.
pub(crate) fn random_urdf(rng: &mut Rng, n: usize, prismatic: bool) -> String {
    let mut s = String::from("<robot name=\"random\">");
    let m = rng.range(80.0, 400.0);
    s += &format!("<link name=\"base\">{}</link>", inertial(rng, m, 0.4));
    // A fixed side panel on the base (off the chain).
    let m = rng.range(5.0, 20.0);
    s += &format!("<link name=\"panel\">{}</link>", inertial(rng, m, 0.5));
    s += &format!(
        "<joint name=\"panel_fix\" type=\"fixed\"><parent link=\"base\"/><child link=\"panel\"/>\
         <origin xyz=\"{}\" rpy=\"{}\"/></joint>",
        fmt3(rng.vec(-1.0, 1.0)),
        fmt3(rng.vec(-3.0, 3.0))
    );
    let mut parent = "base".to_string();
    for i in 0..n {
        if rng.next() < 0.5 {
            // A fixed intermediate link, massless half of the time.
            let name = format!("mid{i}");
            let m = rng.range(0.5, 5.0);
            let body = if rng.next() < 0.5 { inertial(rng, m, 0.3) } else { String::new() };
            s += &format!("<link name=\"{name}\">{body}</link>");
            s += &format!(
                "<joint name=\"fix{i}\" type=\"fixed\"><parent link=\"{parent}\"/><child link=\"{name}\"/>\
                 <origin xyz=\"{}\" rpy=\"{}\"/></joint>",
                fmt3(rng.vec(-0.5, 0.5)),
                fmt3(rng.vec(-3.0, 3.0))
            );
            parent = name;
        }
        let name = format!("link{i}");
        let m = rng.range(2.0, 30.0);
        s += &format!("<link name=\"{name}\">{}</link>", inertial(rng, m, 0.6));
        let kind = if prismatic && i % 3 == 1 {
            "prismatic"
        } else if i % 2 == 0 {
            "revolute"
        } else {
            "continuous"
        };
        s += &format!(
            "<joint name=\"j{i}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"{name}\"/>\
             <origin xyz=\"{}\" rpy=\"{}\"/><axis xyz=\"{}\"/>\
             <limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>",
            fmt3(rng.vec(-0.8, 0.8)),
            fmt3(rng.vec(-3.0, 3.0)),
            fmt3(rng.vec(-1.0, 1.0))
        );
        if i == n / 2 {
            // A fixed sensor hanging off the middle of the chain.
            s += &format!("<link name=\"sensor\">{}</link>", inertial(rng, 1.5, 0.2));
            s += &format!(
                "<joint name=\"sensor_fix\" type=\"fixed\"><parent link=\"{name}\"/><child link=\"sensor\"/>\
                 <origin xyz=\"{}\" rpy=\"{}\"/></joint>",
                fmt3(rng.vec(-0.3, 0.3)),
                fmt3(rng.vec(-3.0, 3.0))
            );
        }
        parent = name;
    }
    s += "<link name=\"tool\"/>";
    s += &format!(
        "<joint name=\"tool_fix\" type=\"fixed\"><parent link=\"{parent}\"/><child link=\"tool\"/>\
         <origin xyz=\"{}\" rpy=\"{}\"/></joint>",
        fmt3(rng.vec(-0.5, 0.5)),
        fmt3(rng.vec(-3.0, 3.0))
    );
    s += "</robot>";
    s
}

/// The independent link-level model: every URDF link a rigid body with its own inertial.
struct LinkModel {
    links: Vec<urdf_rs::Link>,
    joints: Vec<urdf_rs::Joint>,
    /// Parent joint of each link.
    parent: Vec<Option<usize>>,
    index: HashMap<String, usize>,
    /// Coordinate index of each moving joint (by name).
    coord: HashMap<String, usize>,
    root: usize,
}

fn iso(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let r = Rotation3::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

impl LinkModel {
    fn new(text: &str, robot: &SpatialRobot) -> LinkModel {
        let u = urdf_rs::read_from_string(text).unwrap();
        let index: HashMap<String, usize> =
            u.links.iter().enumerate().map(|(i, l)| (l.name.clone(), i)).collect();
        let mut parent = vec![None; u.links.len()];
        for (ji, j) in u.joints.iter().enumerate() {
            parent[index[&j.child.link]] = Some(ji);
        }
        let root = parent.iter().position(|p| p.is_none()).unwrap();
        let coord = robot.joints().iter().enumerate().map(|(i, j)| (j.name.clone(), i)).collect();
        LinkModel { links: u.links, joints: u.joints, parent, index, coord, root }
    }

    /// World frame of link `l` with the root link at `base`.
    fn frame(&self, l: usize, base: &Isometry3<f64>, q: &[f64]) -> Isometry3<f64> {
        let Some(ji) = self.parent[l] else {
            assert_eq!(l, self.root);
            return *base;
        };
        let j = &self.joints[ji];
        let up = self.frame(self.index[&j.parent.link], base, q);
        let axis = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]).normalize();
        let motion = match j.joint_type {
            urdf_rs::JointType::Fixed => Isometry3::identity(),
            urdf_rs::JointType::Prismatic => Isometry3::from_parts(
                Translation3::from(axis * q[self.coord[&j.name]]),
                UnitQuaternion::identity(),
            ),
            _ => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_scaled_axis(axis * q[self.coord[&j.name]]),
            ),
        };
        up * iso(&j.origin) * motion
    }

    /// Per link: mass, world CoM, world inertia tensor (about the CoM), world rotation.
    fn bodies(&self, base: &Isometry3<f64>, q: &[f64]) -> LinkStates {
        (0..self.links.len())
            .map(|l| {
                let f = self.frame(l, base, q) * iso(&self.links[l].inertial.origin);
                let t = &self.links[l].inertial.inertia;
                let i = Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
                let r = f.rotation.to_rotation_matrix().into_inner();
                (self.links[l].inertial.mass.value, f.translation.vector, r * i * r.transpose(), r)
            })
            .collect()
    }
}

/// 4th-order central difference of `f` at 0.
fn d4<const N: usize>(f: impl Fn(f64) -> [f64; N], h: f64) -> [f64; N] {
    let (a, b, c, d) = (f(-2.0 * h), f(-h), f(h), f(2.0 * h));
    std::array::from_fn(|i| (a[i] - 8.0 * b[i] + 8.0 * c[i] - d[i]) / (12.0 * h))
}

type LinkStates = Vec<(f64, Vector3<f64>, Matrix3<f64>, Matrix3<f64>)>;

/// The four samples of [`d4`] computed once: a lookup by `t ∈ {−2h, −h, h, 2h}`.
fn stencil(f: &impl Fn(f64) -> LinkStates, h: f64) -> impl Fn(f64) -> LinkStates {
    let s = [f(-2.0 * h), f(-h), f(h), f(2.0 * h)];
    move |t: f64| {
        s[[-2.0, -1.0, 1.0, 2.0].iter().position(|k| k * h == t).expect("a stencil point")].clone()
    }
}

fn flat(m: &Matrix3<f64>) -> [f64; 9] {
    std::array::from_fn(|i| m[i])
}

/// Angular velocity from `Ṙ` and `R`: `[ω]ₓ = Ṙ Rᵀ`.
fn omega(rdot: &[f64; 9], r: &Matrix3<f64>) -> Vector3<f64> {
    let w = Matrix3::from_column_slice(rdot) * r.transpose();
    Vector3::new(w[(2, 1)] - w[(1, 2)], w[(0, 2)] - w[(2, 0)], w[(1, 0)] - w[(0, 1)]) * 0.5
}

struct Case {
    seed: u64,
    text: String,
    robot: SpatialRobot,
    links: LinkModel,
    /// Link of the end-effector frame.
    ee: &'static str,
}

/// The UR5 (published inertials) on a satellite: `tests/data/ur5_on_satellite.urdf`.
pub(crate) const UR5_SATELLITE: &str = include_str!("../../../../tests/data/ur5_on_satellite.urdf");

fn case(seed: u64, n: usize, prismatic: bool) -> Case {
    let mut rng = Rng::new(seed);
    let text = random_urdf(&mut rng, n, prismatic);
    let robot = robot_from_urdf(&text, Some("tool")).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let links = LinkModel::new(&text, &robot);
    Case { seed, text, robot, links, ee: "tool" }
}

/// The random chains of [`CASES`] and the UR5 on its satellite (tool frame `tool0`).
fn all_cases() -> Vec<Case> {
    let mut v: Vec<Case> = CASES.iter().map(|&(seed, n, pr)| case(seed, n, pr)).collect();
    let robot = robot_from_urdf(UR5_SATELLITE, Some("tool0")).unwrap();
    let links = LinkModel::new(UR5_SATELLITE, &robot);
    v.push(Case { seed: 99, text: UR5_SATELLITE.into(), robot, links, ee: "tool0" });
    v
}

fn random_state(rng: &mut Rng, n: usize) -> (UnitQuaternion<f64>, Vec<f64>, Vec<f64>) {
    let q = (0..n).map(|_| rng.range(-2.5, 2.5)).collect();
    let qd = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
    (rng.quaternion(), q, qd)
}

const CASES: [(u64, usize, bool); 7] = [
    (1, 6, false),
    (2, 6, true),
    (3, 1, false),
    (4, 3, true),
    (5, 7, false),
    (6, 9, true),
    (7, 12, true),
];

#[test]
fn system_com_is_at_the_origin_link_by_link() {
    for c in all_cases() {
        let (seed, n) = (c.seed, c.robot.dof());
        let mut rng = Rng::new(seed + 100);
        for _ in 0..5 {
            let (r0, q, _) = random_state(&mut rng, n);
            let base = c.robot.base_pose(&r0, &q).unwrap();
            let bodies = c.links.bodies(&base, &q);
            let m: f64 = bodies.iter().map(|b| b.0).sum();
            let first: Vector3<f64> = bodies.iter().map(|b| b.1 * b.0).sum();
            let scale: f64 = bodies.iter().map(|b| b.0 * b.1.norm()).sum();
            assert!((m - c.robot.total_mass()).abs() < 1e-12 * m);
            assert!(first.norm() < 1e-13 * scale, "seed {seed}: Σ m r = {first}");
        }
    }
}

#[test]
fn poses_match_the_link_level_model() {
    for c in all_cases() {
        let (seed, n) = (c.seed, c.robot.dof());
        let mut rng = Rng::new(seed + 200);
        for _ in 0..5 {
            let (r0, q, _) = random_state(&mut rng, n);
            let k = c.robot.kinematics(&r0, &q).unwrap();
            let base = k.base_pose;
            assert!((base.rotation.angle_to(&r0)).abs() < 1e-15);
            let tool = c.links.frame(c.links.index[c.ee], &base, &q);
            assert!((tool.translation.vector - k.ee_pose.translation.vector).norm() < 1e-12);
            assert!(tool.rotation.angle_to(&k.ee_pose.rotation) < 1e-12);
            for (b, pose) in c.robot.bodies().iter().zip(&k.body_poses) {
                let f = c.links.frame(c.links.index[&b.name], &base, &q);
                assert!((f.translation.vector - pose.translation.vector).norm() < 1e-12);
                assert!(f.rotation.angle_to(&pose.rotation) < 1e-12);
            }
            assert!(k.com.norm() < 1e-12);
        }
    }
}

/// The constrained motion through `(r0, q)` with joint rates `qd`: base orientation
/// `exp(t ω0) R0` with `ω0` from `B`, joints `q + t q̇`, base position from the library.
fn motion(
    c: &Case,
    r0: &UnitQuaternion<f64>,
    q: &[f64],
    qd: &[f64],
    t: f64,
) -> (Isometry3<f64>, Vec<f64>) {
    let b = c.robot.kinematics(r0, q).unwrap().base_velocity_map;
    let w0 = b.fixed_rows::<3>(0) * nalgebra::DVector::from_column_slice(qd);
    let rt = UnitQuaternion::from_scaled_axis(w0 * t) * r0;
    let qt: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a + t * b).collect();
    (c.robot.base_pose(&rt, &qt).unwrap(), qt)
}

#[test]
fn momentum_body_sums_vanish_along_the_constrained_motion() {
    // Σ (m v, I ω + m r × v) over every URDF link, with v and ω by finite differences of the
    // link-level model along the motion that B prescribes: zero linear and angular momentum.
    let h = 1e-3;
    for c in all_cases() {
        let (seed, n) = (c.seed, c.robot.dof());
        let mut rng = Rng::new(seed + 300);
        for _ in 0..4 {
            let (r0, q, qd) = random_state(&mut rng, n);
            let at = |t: f64| {
                let (base, qt) = motion(&c, &r0, &q, &qd, t);
                c.links.bodies(&base, &qt)
            };
            let now = at(0.0);
            let samples = stencil(&at, h);
            let (mut p, mut l, mut scale) = (Vector3::zeros(), Vector3::zeros(), 0.0);
            for k in 0..now.len() {
                let v = Vector3::from(d4(|t| samples(t)[k].1.into(), h));
                let w = omega(&d4(|t| flat(&samples(t)[k].3), h), &now[k].3);
                let (m, r, i, _) = now[k];
                p += v * m;
                l += i * w + r.cross(&v) * m;
                scale += m * r.norm() * v.norm() + i.norm() * w.norm() + m * v.norm();
            }
            assert!(p.norm() < 1e-10 * scale, "seed {seed}: P = {p}, scale {scale}");
            assert!(l.norm() < 1e-10 * scale, "seed {seed}: L = {l}, scale {scale}");
        }
    }
}

#[test]
fn base_velocity_map_and_jacobian_match_finite_differences() {
    let h = 1e-3;
    for c in all_cases() {
        let (seed, n) = (c.seed, c.robot.dof());
        let mut rng = Rng::new(seed + 400);
        let tool = c.links.index[c.ee];
        for _ in 0..4 {
            let (r0, q, qd) = random_state(&mut rng, n);
            let k = c.robot.kinematics(&r0, &q).unwrap();
            let qdv = nalgebra::DVector::from_column_slice(&qd);
            let twist_b: Vector6<f64> =
                Vector6::from_iterator((&k.base_velocity_map * &qdv).iter().copied());
            let twist_e: Vector6<f64> =
                Vector6::from_iterator((&k.jacobian * &qdv).iter().copied());
            // Base: ṗ0 by differences of the constrained base position.
            let pd =
                Vector3::from(d4(|t| motion(&c, &r0, &q, &qd, t).0.translation.vector.into(), h));
            let scale_b = twist_b.norm();
            assert!((pd - twist_b.fixed_rows::<3>(3)).norm() < 1e-10 * scale_b, "seed {seed}");
            // End effector from the link-level model.
            let ee = |t: f64| {
                let (base, qt) = motion(&c, &r0, &q, &qd, t);
                c.links.frame(tool, &base, &qt)
            };
            let v = Vector3::from(d4(|t| ee(t).translation.vector.into(), h));
            let rnow = ee(0.0).rotation.to_rotation_matrix().into_inner();
            let w =
                omega(&d4(|t| flat(&ee(t).rotation.to_rotation_matrix().into_inner()), h), &rnow);
            let fd = Vector6::new(w.x, w.y, w.z, v.x, v.y, v.z);
            let scale = twist_e.norm().max(scale_b);
            assert!((fd - twist_e).norm() < 1e-10 * scale, "seed {seed}: {fd} vs {twist_e}");
            // Base axes: J̃_g = diag(R0ᵀ, R0ᵀ) J_g.
            let rt = r0.to_rotation_matrix().into_inner().transpose();
            for i in 0..n {
                let col = k.jacobian.column(i);
                let base_col = k.jacobian_base.column(i);
                let a = rt * Vector3::new(col[0], col[1], col[2]);
                let b = rt * Vector3::new(col[3], col[4], col[5]);
                let want = Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z);
                assert!((want - base_col).norm() < 1e-13 * (1.0 + want.norm()));
            }
        }
    }
}

#[test]
fn momentum_matrices_match_body_sums_for_any_base_twist() {
    // [P; L] = momentum_base [ω0; ṗ0] + momentum_joints q̇ for arbitrary base twists (not only
    // the zero-momentum one), against the link-level body sums with analytic rigid motion:
    // base moved as exp(t ω0) R0, p0 + t ṗ0.
    let h = 1e-3;
    for c in all_cases() {
        let (seed, n) = (c.seed, c.robot.dof());
        let mut rng = Rng::new(seed + 500);
        for _ in 0..3 {
            let (r0, q, qd) = random_state(&mut rng, n);
            let w0 = rng.vec(-0.3, 0.3);
            let v0 = rng.vec(-0.5, 0.5);
            let k = c.robot.kinematics(&r0, &q).unwrap();
            let p0 = k.base_pose.translation.vector;
            let at = |t: f64| {
                let base = Isometry3::from_parts(
                    Translation3::from(p0 + v0 * t),
                    UnitQuaternion::from_scaled_axis(w0 * t) * r0,
                );
                let qt: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + t * b).collect();
                c.links.bodies(&base, &qt)
            };
            let now = at(0.0);
            let samples = stencil(&at, h);
            let (mut p, mut l, mut scale) = (Vector3::zeros(), Vector3::zeros(), 0.0);
            for kk in 0..now.len() {
                let v = Vector3::from(d4(|t| samples(t)[kk].1.into(), h));
                let w = omega(&d4(|t| flat(&samples(t)[kk].3), h), &now[kk].3);
                let (m, r, i, _) = now[kk];
                p += v * m;
                l += i * w + r.cross(&v) * m;
                scale += m * r.norm() * v.norm() + i.norm() * w.norm() + m * v.norm();
            }
            let base_twist = Vector6::new(w0.x, w0.y, w0.z, v0.x, v0.y, v0.z);
            let h6 = k.momentum_base * base_twist
                + &k.momentum_joints * nalgebra::DVector::from_column_slice(&qd);
            let want = Vector6::new(p.x, p.y, p.z, l.x, l.y, l.z);
            assert!((h6 - want).norm() < 1e-10 * scale, "seed {seed}: {h6} vs {want}");
        }
    }
}

fn kappa_of(j: &nalgebra::Matrix6xX<f64>) -> f64 {
    let n = j.ncols();
    if n == 6 {
        nalgebra::DMatrix::from_fn(6, 6, |r, c| j[(r, c)]).determinant().abs()
    } else if n > 6 {
        (j * j.transpose()).determinant().sqrt()
    } else {
        (j.transpose() * j).determinant().sqrt()
    }
}

#[test]
fn kappa_is_unchanged_by_rotating_the_whole_system() {
    for c in all_cases() {
        let (seed, n) = (c.seed, c.robot.dof());
        let mut rng = Rng::new(seed + 600);
        let (r0, q, _) = random_state(&mut rng, n);
        let k0 = c.robot.kinematics(&r0, &q).unwrap();
        let want = kappa_of(&k0.jacobian);
        assert!((k0.kappa - want).abs() <= 1e-12 * want, "seed {seed}: {} vs {want}", k0.kappa);
        for _ in 0..4 {
            // Rotating the system about its CoM (the origin) by R turns the base to R R0 and
            // every frame by R.
            let rot = rng.quaternion();
            let k = c.robot.kinematics(&(rot * r0), &q).unwrap();
            let kw = kappa_of(&k.jacobian);
            assert!((kw - want).abs() <= 1e-12 * want, "seed {seed}: {kw} vs {want}");
            let moved = rot * k0.ee_pose;
            assert!((moved.translation.vector - k.ee_pose.translation.vector).norm() < 1e-12);
            assert!(moved.rotation.angle_to(&k.ee_pose.rotation) < 1e-12);
        }
        assert!(want > 0.0, "seed {seed}: random configuration is singular");
    }
}

/// The paper's robot (Table 1 reconstructed) in URDF (`tests/data/paper_planar.urdf`), every joint axis along z: the base a
/// disc (CoM at its frame origin), three slender rods, the end effector at the tip.
pub(crate) const PAPER_URDF: &str = include_str!("../../../../tests/data/paper_planar.urdf");

#[test]
fn planar_paper_robot_in_urdf_reproduces_the_planar_jacobian() {
    let spatial = robot_from_urdf(PAPER_URDF, Some("ee")).unwrap();
    let planar = Robot::paper();
    let mut rng = Rng::new(77);
    for _ in 0..20 {
        let phi0 = rng.range(-3.0, 3.0);
        let q: Vec<f64> = (0..3).map(|_| rng.range(-3.0, 3.0)).collect();
        let state = State::new(phi0, q.clone());
        let jp = planar.jacobian(&state);
        let r0 = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), phi0);
        let k = spatial.kinematics(&r0, &q).unwrap();
        let pose = planar.pose(&state);
        let e = k.ee_pose;
        assert!(
            (e.translation.x - pose.x).abs() < 1e-12 && (e.translation.y - pose.y).abs() < 1e-12
        );
        assert!(e.translation.z.abs() < 1e-12);
        let (_, _, yaw) = e.rotation.euler_angles();
        assert!(crate::angle::wrap_pi(yaw - pose.attitude).abs() < 1e-12);
        for i in 0..3 {
            // Rows (ω_z, v_x, v_y) are the planar (φ_e, x, y) rows; the others vanish.
            let col = k.jacobian.column(i);
            for (row, planar_row) in [(2, 0), (3, 1), (4, 2)] {
                let (a, b) = (col[row], jp[(planar_row, i)]);
                assert!((a - b).abs() < 1e-12 * (1.0 + b.abs()), "row {row} col {i}: {a} vs {b}");
            }
            for row in [0, 1, 5] {
                assert!(col[row].abs() < 1e-12, "out-of-plane row {row} col {i}: {}", col[row]);
            }
        }
        // κ of a 3-joint chain: √det(J_gᵀ J_g) = |det| of the planar 3×3 (the other rows vanish).
        let det = planar.jacobian_det(&state).unwrap().abs();
        assert!((k.kappa - det).abs() < 1e-10 * det.max(1.0), "{} vs {det}", k.kappa);
    }
}

#[test]
fn welded_fixed_links_equal_one_merged_link() {
    // Two links welded by a fixed joint with rotated inertial origins behave exactly like the
    // single link whose inertial is their combination (computed here by hand).
    let two = r#"<robot name="a">
      <link name="b"><inertial><mass value="50"/><origin xyz="0.1 0.2 -0.1" rpy="0.3 0.1 0.2"/>
        <inertia ixx="5" ixy="0.1" ixz="0" iyy="4" iyz="0.2" izz="6"/></inertial></link>
      <link name="u"><inertial><mass value="3"/><origin xyz="0.5 0 0" rpy="0 0.4 0"/>
        <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.25"/></inertial></link>
      <link name="w"><inertial><mass value="2"/><origin xyz="0 0.3 0" rpy="1 0 0"/>
        <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.03"/></inertial></link>
      <joint name="q" type="revolute"><parent link="b"/><child link="u"/><origin xyz="1 0 0"/>
        <axis xyz="0 1 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="weld" type="fixed"><parent link="u"/><child link="w"/>
        <origin xyz="1 0 0" rpy="0 0 1.2"/></joint></robot>"#;
    let r = robot_from_urdf(two, None).unwrap();
    assert_eq!(r.dof(), 1);
    assert_eq!(r.ee_name(), "u");
    // By hand: point-mass + tensor sum about the combined CoM in the frame of `u`.
    let ru = Rotation3::from_euler_angles(0.0, 0.4, 0.0).into_inner();
    let iu = ru * Matrix3::from_diagonal(&Vector3::new(0.1, 0.2, 0.25)) * ru.transpose();
    let cu = Vector3::new(0.5, 0.0, 0.0);
    let rw_frame = Rotation3::from_euler_angles(0.0, 0.0, 1.2).into_inner();
    let rw = rw_frame * Rotation3::from_euler_angles(1.0, 0.0, 0.0).into_inner();
    let iw = rw * Matrix3::from_diagonal(&Vector3::new(0.05, 0.04, 0.03)) * rw.transpose();
    let cw = Vector3::new(1.0, 0.0, 0.0) + rw_frame * Vector3::new(0.0, 0.3, 0.0);
    let c = (cu * 3.0 + cw * 2.0) / 5.0;
    let pa =
        |m: f64, d: Vector3<f64>| (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m;
    let i = iu + pa(3.0, cu - c) + iw + pa(2.0, cw - c);
    let body = &r.bodies()[1].mass;
    assert!((body.mass - 5.0).abs() < 1e-15);
    assert!((body.com - c).norm() < 1e-15);
    assert!((body.inertia - i).norm() < 1e-14, "{} vs {i}", body.inertia);
}

#[test]
fn unsupported_urdfs_are_rejected_with_the_cause() {
    let err = |text: &str, ee: Option<&str>| robot_from_urdf(text, ee).unwrap_err().to_string();
    let link = |name: &str| {
        format!(
            "<link name=\"{name}\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>"
        )
    };
    let joint = |name: &str, kind: &str, p: &str, c: &str| {
        format!(
            "<joint name=\"{name}\" type=\"{kind}\"><parent link=\"{p}\"/><child link=\"{c}\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"
        )
    };
    let robot = |parts: &[String]| format!("<robot name=\"t\">{}</robot>", parts.concat());
    // Branching: two moving branches.
    let t = robot(&[
        link("b"),
        link("x"),
        link("y"),
        joint("jx", "revolute", "b", "x"),
        joint("jy", "revolute", "b", "y"),
    ]);
    assert!(err(&t, None).contains("branching"), "{}", err(&t, None));
    let e = err(&t, Some("x"));
    assert!(e.contains("jy") && e.contains("branching"), "{e}");
    // A moving link without inertial.
    let t = robot(&[link("b"), "<link name=\"x\"/>".into(), joint("jx", "revolute", "b", "x")]);
    let e = err(&t, None);
    assert!(e.contains("'x'") && e.contains("mass"), "{e}");
    // Non-finite numbers.
    let t = robot(&[
        link("b"),
        link("x").replace("ixx=\"1\"", "ixx=\"nan\""),
        joint("jx", "revolute", "b", "x"),
    ]);
    assert!(err(&t, None).contains("non-finite"), "{}", err(&t, None));
    // Floating joint.
    let t = robot(&[link("b"), link("x"), joint("jx", "floating", "b", "x")]);
    assert!(
        err(&t, None).contains("floating") || err(&t, None).contains("Floating"),
        "{}",
        err(&t, None)
    );
    // Unknown end-effector frame; zero axis; no moving joint.
    let t = robot(&[link("b"), link("x"), joint("jx", "revolute", "b", "x")]);
    assert!(err(&t, Some("nope")).contains("'nope'"));
    assert!(err(&t.replace("0 0 1", "0 0 0"), None).contains("axis"));
    let t = robot(&[link("b"), link("x"), joint("jx", "fixed", "b", "x")]);
    assert!(err(&t, None).contains("no moving joint"));
    // A base without rotational inertia cannot be the free flyer.
    let t = robot(&[
        link("b").replace("ixx=\"1\"", "ixx=\"0\""),
        link("x"),
        joint("jx", "revolute", "b", "x"),
    ]);
    assert!(err(&t, None).contains("positive definite"), "{}", err(&t, None));
    // Inputs of the evaluation.
    let r =
        robot_from_urdf(&robot(&[link("b"), link("x"), joint("jx", "revolute", "b", "x")]), None)
            .unwrap();
    assert!(r.kappa(&[0.0, 1.0]).is_err());
    assert!(r.kappa(&[f64::NAN]).is_err());
}

#[test]
fn random_chains_round_trip_through_text() {
    // Guards the generator itself: every case parses and has the intended joint count.
    for (seed, n, pr) in CASES {
        let c = case(seed, n, pr);
        assert_eq!(c.robot.dof(), n, "{}", c.text);
        assert_eq!(c.robot.ee_name(), "tool");
    }
}

#[test]
fn ur5_on_satellite_fixture() {
    let r = robot_from_urdf(UR5_SATELLITE, None).unwrap();
    assert_eq!(r.dof(), 6);
    assert_eq!(r.ee_name(), "wrist_3_link");
    let names: Vec<&str> = r.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint"
        ]
    );
    // The published masses, the satellite's 50 kg and the massless frames welded in.
    let arm = 4.0 + 3.7 + 8.393 + 2.275 + 1.219 + 1.219 + 0.1879;
    assert!((r.total_mass() - (50.0 + arm)).abs() < 1e-12);
    assert!((r.bodies()[0].mass.mass - 54.0).abs() < 1e-12);
    // The tool frame: 0.0823 m beyond wrist_3 along its y axis.
    let t = robot_from_urdf(UR5_SATELLITE, Some("tool0")).unwrap();
    assert!((t.ee_offset().translation.vector - Vector3::new(0.0, 0.0823, 0.0)).norm() < 1e-15);
    // The bare UR5 (root `world`, massless, welded to base_link) floats by itself.
    let bare =
        robot_from_urdf(include_str!("../../../../tests/data/ur5_robot.urdf"), None).unwrap();
    assert!((bare.total_mass() - arm).abs() < 1e-12);
}
