//! Position inverse kinematics through the virtual manipulator (paper Sec. 5.3.2, Eqs. 46–69).
//!
//! With the system centre of mass `C` at the origin (`r_g = 0`) the end-effector position of a
//! three-link robot is (Eq. 52)
//!
//! `r_e = b̂0 u0 + L̂1 u1 + L̂2 u2 + L̂3 u3`, `u_j = (cos φ_j, sin φ_j)`, `φ3 = φ_e`,
//!
//! with the virtual lengths of [`Robot::virtual_lengths`]. For a given pose the point
//! `Ĵ3 = r_e − L̂3 u_e` (Eq. 59) is fixed, and a base attitude `φ0` fixes `Ĵ1 = b̂0 u0` (Eq. 58).
//! The remaining two-link arm `L̂1, L̂2` must span `d = Ĵ3 − Ĵ1`, so by the law of cosines
//! (Eqs. 53–57, 68–69)
//!
//! `|d|² = L̂1² + L̂2² + 2 L̂1 L̂2 cos θ2`,
//!
//! reachable iff `|d| ∈ [|L̂1 − L̂2|, L̂1 + L̂2]`, with the elbow branches `θ2 ≥ 0`
//! ([`Branch::Positive`], `J2` to the right of `Ĵ1Ĵ3` in Fig. 4) and `θ2 ≤ 0`. Then (Eqs. 62–66,
//! signs restored in `docs/paper-notes.md`) with `p1 = L̂1 + L̂2 cos θ2`, `p2 = L̂2 sin θ2`,
//!
//! `[[p1, −p2], [p2, p1]]·(cos x, sin x) = d`, `x = φ0 + θ1 = atan2(p1 d_y − p2 d_x, p1 d_x + p2 d_y)`,
//!
//! and `θ3 = φ_e − φ0 − θ1 − θ2` (Eq. 67).

use crate::angle::wrap_pi;
use crate::error::Error;
use crate::kinematics::{Pose, State};
use crate::model::Robot;
use std::f64::consts::PI;

/// Reach tolerance, relative to `L̂1 + L̂2`: a distance `|Ĵ1Ĵ3|` up to this fraction outside
/// `[|L̂1 − L̂2|, L̂1 + L̂2]` still counts as reachable (the arm exactly stretched or folded).
/// It absorbs rounding (~1e-15) of poses computed on a boundary; the position error of the
/// returned solution is at most this much (≈ 8e-12 m for the paper robot).
pub const REACH_TOLERANCE: f64 = 1e-12;

/// Elbow branch of the virtual two-link arm `L̂1, L̂2`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Branch {
    /// `θ2 ∈ [0, π]` (Eq. 57).
    Positive,
    /// `θ2 ∈ [−π, 0]` (Eq. 69).
    Negative,
}

impl Branch {
    /// Both branches, positive first.
    pub const BOTH: [Branch; 2] = [Branch::Positive, Branch::Negative];

    /// `+1` for [`Branch::Positive`], `−1` for [`Branch::Negative`].
    pub fn sign(self) -> i32 {
        match self {
            Branch::Positive => 1,
            Branch::Negative => -1,
        }
    }

    /// The branch of a signed number (`±1`), if it is one.
    pub fn from_sign(sign: i32) -> Option<Branch> {
        match sign {
            1 => Some(Branch::Positive),
            -1 => Some(Branch::Negative),
            _ => None,
        }
    }
}

/// A pose prepared for the IK: the fixed point `Ĵ3` and the virtual lengths.
#[derive(Debug, Clone, Copy)]
pub(crate) struct VmPose {
    /// `Ĵ3 = r_e − L̂3 u_e`, m.
    pub(crate) j3: [f64; 2],
    /// `φ_e`, rad.
    pub(crate) attitude: f64,
    /// `b̂0`, m.
    pub(crate) b0: f64,
    pub(crate) l1: f64,
    pub(crate) l2: f64,
    /// `|L̂1 − L̂2|`, `L̂1 + L̂2`, m.
    pub(crate) lo: f64,
    pub(crate) hi: f64,
    /// Absolute reach tolerance, m (`REACH_TOLERANCE · (L̂1 + L̂2)`).
    pub(crate) tol: f64,
}

/// Why a base attitude does not reach the pose: the distance `|Ĵ1Ĵ3|` found, m.
#[derive(Debug, Clone, Copy)]
pub(crate) struct OutOfReach {
    pub(crate) distance: f64,
}

impl VmPose {
    pub(crate) fn new(robot: &Robot, pose: &Pose) -> Result<VmPose, Error> {
        robot.require_three_links()?;
        if !(pose.attitude.is_finite() && pose.x.is_finite() && pose.y.is_finite()) {
            return Err(Error::NotFinite { what: "end-effector pose".into() });
        }
        let v = &robot.vm;
        let (s, c) = pose.attitude.sin_cos();
        let (l1, l2) = (v[1], v[2]);
        Ok(VmPose {
            j3: [pose.x - v[3] * c, pose.y - v[3] * s],
            attitude: pose.attitude,
            b0: v[0],
            l1,
            l2,
            lo: (l1 - l2).abs(),
            hi: l1 + l2,
            tol: REACH_TOLERANCE * (l1 + l2),
        })
    }

    /// `ρ = |Ĵ3|` = `|Ĵ3 C|`, m.
    pub(crate) fn rho(&self) -> f64 {
        self.j3[0].hypot(self.j3[1])
    }

    /// Joint angles `θ1, θ2, θ3` at base attitude `phi0` (see the module doc).
    pub(crate) fn joints(&self, phi0: f64, branch: Branch) -> Result<[f64; 3], OutOfReach> {
        let (s0, c0) = phi0.sin_cos();
        let dx = self.j3[0] - self.b0 * c0;
        let dy = self.j3[1] - self.b0 * s0;
        let d = dx.hypot(dy);
        if !(d >= self.lo - self.tol && d <= self.hi + self.tol) {
            return Err(OutOfReach { distance: d });
        }
        // Law of cosines in atan2 form: 2 L̂1 L̂2 sin|θ2| = √((hi² − d²)(d² − lo²)) and
        // 2 L̂1 L̂2 cos θ2 = d² − L̂1² − L̂2². Well conditioned at both ends, where acos is not;
        // inside the tolerance band the square root's argument is clamped at 0.
        let sin_part =
            ((self.hi - d) * (self.hi + d)).max(0.0) * ((d - self.lo) * (d + self.lo)).max(0.0);
        let cos_part = (d - self.l1) * (d + self.l1) - self.l2 * self.l2;
        let magnitude = sin_part.sqrt().atan2(cos_part); // ∈ [0, π]
        let theta2 = match branch {
            Branch::Positive => magnitude,
            // −π and π are the same folded configuration; keep θ2 in (−π, π].
            Branch::Negative if magnitude == PI => PI,
            Branch::Negative => -magnitude,
        };
        let (s2, c2) = theta2.sin_cos();
        let p1 = self.l1 + self.l2 * c2;
        let p2 = self.l2 * s2;
        let x = (p1 * dy - p2 * dx).atan2(p1 * dx + p2 * dy);
        let theta1 = wrap_pi(x - phi0);
        let theta3 = self.attitude - phi0 - theta1 - theta2;
        Ok([theta1, theta2, theta3])
    }

    pub(crate) fn unreachable(&self, phi0: f64, miss: OutOfReach) -> Error {
        Error::Unreachable {
            reason: format!(
                "at base attitude {:.6}° the virtual-manipulator distance |Ĵ1Ĵ3| = {:.9} m is \
                 outside [|L̂1−L̂2|, L̂1+L̂2] = [{:.9}, {:.9}] m",
                phi0.to_degrees(),
                miss.distance,
                self.lo,
                self.hi
            ),
        }
    }
}

/// Joint angles for the end-effector pose `X_e` at base attitude `φ0` on one elbow branch
/// (Eqs. 53–69, see the module doc).
///
/// Returned state: `base_attitude = φ0` as given, `θ1, θ2 ∈ (−π, π]`,
/// `θ3 = φ_e − φ0 − θ1 − θ2` (so `φ0 + Σθ == pose.attitude`, not only mod 2π).
///
/// Errors: [`Error::NeedsThreeLinks`] unless the robot has three links, [`Error::NotFinite`]
/// for non-finite input, [`Error::Unreachable`] (naming the distance and the interval) when
/// `|Ĵ1Ĵ3|` is outside `[|L̂1−L̂2|, L̂1+L̂2]` by more than [`REACH_TOLERANCE`]`·(L̂1+L̂2)`.
pub fn position_ik(
    robot: &Robot,
    pose: &Pose,
    base_attitude: f64,
    branch: Branch,
) -> Result<State, Error> {
    let vm = VmPose::new(robot, pose)?;
    if !base_attitude.is_finite() {
        return Err(Error::NotFinite { what: "base attitude".into() });
    }
    match vm.joints(base_attitude, branch) {
        Ok(q) => Ok(State::new(base_attitude, q.to_vec())),
        Err(miss) => Err(vm.unreachable(base_attitude, miss)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Base, Link};
    use proptest::prelude::*;

    fn random_robot() -> impl Strategy<Value = Robot> {
        let link = (1.0..300.0f64, 0.3..8.0f64, 0.0..1.0f64, 0.0..2.0f64).prop_map(
            |(mass, length, com, inertia_factor)| Link {
                mass,
                inertia: inertia_factor * mass * length * length / 12.0,
                length,
                com,
            },
        );
        (1.0..1000.0f64, 0.1..100.0f64, 0.0..3.0f64, link.clone(), link.clone(), link).prop_map(
            |(mass, inertia, joint_offset, a, b, c)| {
                Robot::new(None, Base { mass, inertia, joint_offset }, vec![a, b, c]).unwrap()
            },
        )
    }

    fn assert_pose_eq(a: &Pose, b: &Pose, tol: f64) {
        assert!((a.x - b.x).abs() <= tol, "x {} vs {}", a.x, b.x);
        assert!((a.y - b.y).abs() <= tol, "y {} vs {}", a.y, b.y);
        assert!((a.attitude - b.attitude).abs() <= 1e-12, "φe {} vs {}", a.attitude, b.attitude);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        /// A pose made by direct kinematics from a random state is recovered: the branch of the
        /// state's θ2 gives back the state itself (mod 2π), the other branch is another
        /// solution of the same pose; both reproduce it through `Robot::pose` (direct chain
        /// walk, not the VM sum used by the IK).
        #[test]
        fn round_trip_random_robots(
            robot in random_robot(),
            phi0 in -7.0..7.0f64,
            t1 in -PI..PI, t2 in -PI..PI, t3 in -PI..PI,
        ) {
            let start = State::new(phi0, vec![t1, t2, t3]);
            let pose = robot.pose(&start);
            let own = if t2 >= 0.0 { Branch::Positive } else { Branch::Negative };
            for branch in Branch::BOTH {
                let s = position_ik(&robot, &pose, phi0, branch).unwrap();
                prop_assert_eq!(s.base_attitude, phi0);
                prop_assert!(s.joints[0] > -PI && s.joints[0] <= PI);
                prop_assert!(s.joints[1] > -PI && s.joints[1] <= PI);
                match branch {
                    Branch::Positive => prop_assert!(s.joints[1] >= 0.0),
                    Branch::Negative => prop_assert!(s.joints[1] <= 0.0 || s.joints[1] == PI),
                }
                let sum = s.base_attitude + s.joints.iter().sum::<f64>();
                prop_assert!((sum - pose.attitude).abs() < 1e-12);
                let back = robot.pose(&s);
                let scale = 1.0 + pose.x.hypot(pose.y);
                assert_pose_eq(&back, &pose, 1e-12 * scale);
                if branch == own {
                    for (a, b) in s.joints[..2].iter().zip(&start.joints[..2]) {
                        prop_assert!(wrap_pi(a - b).abs() < 1e-7, "{:?} vs {:?}", s, start);
                    }
                }
            }
        }

        /// At a random other base attitude both branches agree on reachability, and that
        /// agrees with the workspace annulus measured by direct kinematics alone.
        #[test]
        fn other_base_attitudes(
            robot in random_robot(),
            phi0 in -PI..PI, other in -PI..PI,
            t1 in -PI..PI, t2 in -PI..PI, t3 in -PI..PI,
        ) {
            let pose = robot.pose(&State::new(phi0, vec![t1, t2, t3]));
            let pos = position_ik(&robot, &pose, other, Branch::Positive);
            let neg = position_ik(&robot, &pose, other, Branch::Negative);
            prop_assert_eq!(pos.is_ok(), neg.is_ok());
            let (centre, r_hi, r_lo) = annulus(&robot, other, pose.attitude);
            let d = (pose.x - centre[0]).hypot(pose.y - centre[1]);
            let margin = 1e-9 * (1.0 + r_hi);
            match (pos, neg) {
                (Ok(a), Ok(b)) => {
                    let scale = 1.0 + pose.x.hypot(pose.y);
                    assert_pose_eq(&robot.pose(&a), &pose, 1e-12 * scale);
                    assert_pose_eq(&robot.pose(&b), &pose, 1e-12 * scale);
                    prop_assert!(d >= r_lo - margin && d <= r_hi + margin);
                }
                (Err(e), _) => {
                    let Error::Unreachable { reason } = &e else { panic!("{e:?}") };
                    prop_assert!(reason.contains("outside"), "{}", reason);
                    prop_assert!(d < r_lo + margin || d > r_hi - margin,
                        "d = {} in [{}, {}]", d, r_lo, r_hi);
                }
                _ => unreachable!(),
            }
        }
    }

    /// The set of end-effector positions at fixed `φ0` and `φ_e` is an annulus; find its
    /// centre and radii with direct kinematics only: the stretched (`θ2 = 0`) and folded
    /// (`θ2 = π`) elbow trace circles about the centre as `θ1` turns.
    fn annulus(robot: &Robot, phi0: f64, phie: f64) -> ([f64; 2], f64, f64) {
        let at =
            |t1: f64, t2: f64| robot.pose(&State::new(phi0, vec![t1, t2, phie - phi0 - t1 - t2]));
        let quarter =
            |t2: f64| -> Vec<Pose> { (0..4).map(|k| at(k as f64 * PI / 2.0, t2)).collect() };
        let q = quarter(0.0);
        let centre =
            [q.iter().map(|p| p.x).sum::<f64>() / 4.0, q.iter().map(|p| p.y).sum::<f64>() / 4.0];
        let r_hi = (q[0].x - centre[0]).hypot(q[0].y - centre[1]);
        let f = quarter(PI);
        let r_lo = (f[0].x - centre[0]).hypot(f[0].y - centre[1]);
        (centre, r_hi, r_lo)
    }

    #[test]
    fn paper_states_round_trip() {
        let r = Robot::paper();
        let deg = f64::to_radians;
        for (phi0, q) in [
            (18.0, [-35.0, 27.0, -5.0]),
            (-10.1, [-9.6, 34.6, -10.2]),
            (64.2, [-80.8, 25.3, -3.7]),
            (0.0, [0.0, 0.0, 0.0]),
            (170.0, [179.0, -179.9, 30.0]),
        ] {
            let s = State::new(deg(phi0), q.iter().map(|v| deg(*v)).collect());
            let pose = r.pose(&s);
            let branch = if q[1] >= 0.0 { Branch::Positive } else { Branch::Negative };
            let back = position_ik(&r, &pose, s.base_attitude, branch).unwrap();
            for (a, b) in back.joints.iter().zip(&s.joints) {
                assert!(wrap_pi(a - b).abs() < 1e-9, "{back:?} vs {s:?}");
            }
            assert_pose_eq(&r.pose(&back), &pose, 1e-12 * 15.0);
        }
    }

    #[test]
    fn boundary_poses_stretched_and_folded() {
        // θ2 = 0 (|d| = L̂1 + L̂2) and θ2 = π (|d| = |L̂1 − L̂2|): both branches coincide.
        let r = Robot::paper();
        for (t2, expected) in [(0.0, 0.0), (PI, PI)] {
            let s = State::new(0.4, vec![-0.7, t2, 0.2]);
            let pose = r.pose(&s);
            for branch in Branch::BOTH {
                let back = position_ik(&r, &pose, 0.4, branch).unwrap();
                assert!(wrap_pi(back.joints[1] - expected).abs() < 1e-6, "{back:?}");
                assert!(wrap_pi(back.joints[0] + 0.7).abs() < 1e-6, "{back:?}");
                assert_pose_eq(&r.pose(&back), &pose, 1e-11);
            }
        }
    }

    #[test]
    fn unreachable_cases_name_the_numbers() {
        let r = Robot::paper();
        let v = r.virtual_lengths();
        let reach = v.iter().sum::<f64>();
        // Beyond the total reach: unreachable at every base attitude.
        let far = Pose::new(0.3, reach + 0.01, 0.0);
        for k in 0..36 {
            let phi0 = -PI + k as f64 * PI / 18.0;
            for branch in Branch::BOTH {
                let e = position_ik(&r, &far, phi0, branch).unwrap_err();
                let msg = e.to_string();
                assert!(msg.starts_with("unreachable: at base attitude"), "{msg}");
                assert!(msg.contains(&format!("{:.9}", v[1] + v[2])), "{msg}");
            }
        }
        // Ĵ3 at the system CoM: |Ĵ1Ĵ3| = b̂0 < |L̂1 − L̂2| for the paper robot (inner hole).
        assert!(v[0] < (v[1] - v[2]).abs());
        let hole = Pose::new(1.0, v[3] * 1f64.cos(), v[3] * 1f64.sin());
        assert!(matches!(
            position_ik(&r, &hole, 0.0, Branch::Positive),
            Err(Error::Unreachable { .. })
        ));
        // Just beyond the tolerance at the stretched boundary: unreachable; just inside: fine.
        let at = |extra: f64| {
            // Ĵ3 on the x axis at distance b̂0 + L̂1 + L̂2 + extra, φ0 = 0 puts Ĵ1 towards it.
            let rho = v[0] + v[1] + v[2] + extra;
            Pose::new(0.0, rho + v[3], 0.0)
        };
        assert!(position_ik(&r, &at(1e-9), 0.0, Branch::Positive).is_err());
        assert!(position_ik(&r, &at(1e-13), 0.0, Branch::Positive).is_ok());
        assert!(position_ik(&r, &at(-1e-9), 0.0, Branch::Negative).is_ok());
    }

    #[test]
    fn bad_input() {
        let r = Robot::paper();
        let p = Pose::new(0.0, 10.0, 0.0);
        assert!(matches!(
            position_ik(&r, &p, f64::NAN, Branch::Positive),
            Err(Error::NotFinite { .. })
        ));
        assert!(matches!(
            position_ik(&r, &Pose::new(0.0, f64::INFINITY, 0.0), 0.0, Branch::Positive),
            Err(Error::NotFinite { .. })
        ));
        let two = Robot::new(
            None,
            Base { mass: 10.0, inertia: 1.0, joint_offset: 0.5 },
            vec![Link { mass: 1.0, inertia: 0.1, length: 1.0, com: 0.5 }; 2],
        )
        .unwrap();
        assert_eq!(
            position_ik(&two, &p, 0.0, Branch::Positive),
            Err(Error::NeedsThreeLinks { links: 2 })
        );
        assert_eq!(Branch::Positive.sign(), 1);
        assert_eq!(Branch::Negative.sign(), -1);
        assert_eq!(Branch::from_sign(-1), Some(Branch::Negative));
        assert_eq!(Branch::from_sign(0), None);
    }
}
