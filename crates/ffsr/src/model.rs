//! The robot model: a planar free-floating chain `B0` (base) – `B1..Bn` (links).
//!
//! Geometry (paper Sec. 2, Fig. 1): joint `J1` sits at distance `L0` from the base centre of
//! mass along the base x-axis; link `j` runs from `Jj` to `J(j+1)` (the last one to the
//! end-effector) with its centre of mass at `c_j1 · L_j` from `Jj`.
//!
//! Because the system centre of mass is fixed at the origin, every body position is a constant
//! linear combination of the unit vectors `u_j = (cos φ_j, sin φ_j)` of the absolute body angles
//! (`φ_0` = base attitude, `φ_j = φ_0 + θ_1 + … + θ_j`). [`Robot`] precomputes those constants
//! once, so kinematics needs only `n + 1` sine/cosine pairs per evaluation.

use crate::error::Error;

/// Largest number of links supported (kinematics works on stack arrays of this size).
pub const MAX_LINKS: usize = 12;
/// Largest number of bodies (base + links).
pub const MAX_BODIES: usize = MAX_LINKS + 1;

/// Accepted masses, kg (every body). Like the other ranges below, wide enough for any robot
/// (a gram to a million tonnes) and narrow enough that every derived quantity stays finite:
/// the largest, the surface coefficients of `M(θ1, θ2)` (~ m² L⁴, kg² m⁴ over kg), stay
/// below ~1e60 and ratios such as `I_θ/I_ω` below ~1e40.
pub const MASS_RANGE: (f64, f64) = (1e-9, 1e9);
/// Accepted inertias, kg m²: the base's in this range, a link's also 0 (a point mass).
pub const INERTIA_RANGE: (f64, f64) = (1e-9, 1e15);
/// Accepted link lengths, m; the base's joint offset is in `{0} ∪ LENGTH_RANGE`.
pub const LENGTH_RANGE: (f64, f64) = (1e-6, 1e4);

/// The base body `B0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Base {
    /// Mass `m0`, kg.
    pub mass: f64,
    /// Moment of inertia about the base centre of mass, kg m².
    pub inertia: f64,
    /// `L0`: distance from the base centre of mass to joint 1 along the base x-axis, m.
    pub joint_offset: f64,
}

/// A revolute link `Bj`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    /// Mass `m_j`, kg.
    pub mass: f64,
    /// Moment of inertia about the link centre of mass, kg m².
    pub inertia: f64,
    /// `L_j`: distance from joint `j` to joint `j+1` (last link: to the end-effector), m.
    pub length: f64,
    /// `c_j1`: centre of mass at `com · length` from the inner joint, in `[0, 1]`.
    pub com: f64,
}

impl Link {
    /// A uniform slender rod: CoM at mid-length, inertia `m L²/12` about it.
    pub fn slender_rod(mass: f64, length: f64) -> Link {
        Link { mass, inertia: mass * length * length / 12.0, length, com: 0.5 }
    }
}

/// Largest magnitude of a joint-range end, rad (±360°).
pub const JOINT_RANGE_LIMIT: f64 = std::f64::consts::TAU;

/// The allowed interval `min ≤ θ_j ≤ max` of one joint angle, rad (closed). Joint angles are
/// the planner's continuous (unwrapped) angles, so a range may span up to 720°.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointRange {
    /// Lower end, rad.
    pub min: f64,
    /// Upper end, rad (`> min`).
    pub max: f64,
}

impl JointRange {
    /// Whether `min ≤ angle ≤ max` (a NaN angle is outside).
    pub fn contains(&self, angle: f64) -> bool {
        self.min <= angle && angle <= self.max
    }
    /// `max − min`, rad.
    pub fn width(&self) -> f64 {
        self.max - self.min
    }
    /// How far `angle` lies outside the range, rad (0 inside; `∞` for NaN).
    pub fn overshoot(&self, angle: f64) -> f64 {
        if angle.is_nan() {
            f64::INFINITY
        } else {
            (self.min - angle).max(angle - self.max).max(0.0)
        }
    }
    /// The range end nearest to `angle` (the one an outside angle has crossed).
    pub fn nearest_end(&self, angle: f64) -> f64 {
        if (angle - self.min).abs() <= (angle - self.max).abs() { self.min } else { self.max }
    }
}

/// A validated robot with its constant derived quantities.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    name: Option<String>,
    base: Base,
    links: Vec<Link>,
    /// Optional range of each joint angle `θ_j` (`None`: unbounded), one entry per link.
    joint_ranges: Vec<Option<JointRange>>,
    /// Body masses `m_0..m_n`.
    pub(crate) masses: [f64; MAX_BODIES],
    /// Body inertias `I_0..I_n`.
    pub(crate) inertias: [f64; MAX_BODIES],
    /// Total mass `M`.
    pub(crate) total_mass: f64,
    /// `g[k][j]`: coefficient of `u_j` in the CoM position `r_k` (system CoM at the origin).
    pub(crate) g: [[f64; MAX_BODIES]; MAX_BODIES],
    /// `w[i][j] = Σ_k m_k g[k][i] g[k][j]`: the inertia coupling of the absolute angles.
    pub(crate) w: [[f64; MAX_BODIES]; MAX_BODIES],
    /// Virtual-manipulator lengths `b̂0, L̂1..L̂n` (Eqs. 46–50): the coefficient of `u_j` in `r_e`.
    pub(crate) vm: [f64; MAX_BODIES],
}

fn check(field: String, value: f64, ok: bool, rule: &str) -> Result<(), Error> {
    if !value.is_finite() {
        return Err(Error::InvalidParameter {
            field,
            message: format!("must be a finite number, got {value}"),
        });
    }
    if !ok {
        return Err(Error::InvalidParameter {
            field,
            message: format!("must be {rule}, got {}", crate::error::show_number(value)),
        });
    }
    Ok(())
}

impl Robot {
    /// Validates the parameters (ranges [`MASS_RANGE`], [`INERTIA_RANGE`], [`LENGTH_RANGE`],
    /// `com ∈ [0, 1]`, 1..=[`MAX_LINKS`] links) and precomputes the constant
    /// mass-distribution coefficients.
    ///
    /// Field names in errors are `base.mass`, `link[j].length`, … with `j` counted from 1 like
    /// the paper's `B1..Bn` (`link[1]` is the first link).
    pub fn new(name: Option<String>, base: Base, links: Vec<Link>) -> Result<Robot, Error> {
        let (m0, m1) = MASS_RANGE;
        let (i0, i1) = INERTIA_RANGE;
        let (l0, l1) = LENGTH_RANGE;
        let within = |v: f64, lo: f64, hi: f64| (lo..=hi).contains(&v);
        let mass_rule = format!("in [{m0:e}, {m1:e}] kg");
        let length_rule = format!("in [{l0:e}, {l1:e}] m");
        check("base.mass".into(), base.mass, within(base.mass, m0, m1), &mass_rule)?;
        check(
            "base.inertia".into(),
            base.inertia,
            within(base.inertia, i0, i1),
            &format!("in [{i0:e}, {i1:e}] kg m²"),
        )?;
        check(
            "base.joint_offset".into(),
            base.joint_offset,
            base.joint_offset == 0.0 || within(base.joint_offset, l0, l1),
            &format!("0 or {length_rule}"),
        )?;
        if links.is_empty() {
            return Err(Error::InvalidParameter {
                field: "link".into(),
                message: "must list at least one link ([[link]] table)".into(),
            });
        }
        if links.len() > MAX_LINKS {
            return Err(Error::InvalidParameter {
                field: "link".into(),
                message: format!("has {} entries; at most {MAX_LINKS} are supported", links.len()),
            });
        }
        for (i, l) in links.iter().enumerate() {
            let j = i + 1;
            check(format!("link[{j}].mass"), l.mass, within(l.mass, m0, m1), &mass_rule)?;
            check(
                format!("link[{j}].inertia"),
                l.inertia,
                l.inertia == 0.0 || within(l.inertia, i0, i1),
                &format!("0 or in [{i0:e}, {i1:e}] kg m²"),
            )?;
            check(format!("link[{j}].length"), l.length, within(l.length, l0, l1), &length_rule)?;
            check(format!("link[{j}].com"), l.com, (0.0..=1.0).contains(&l.com), "in [0, 1]")?;
        }

        let n = links.len();
        let nb = n + 1;
        let mut masses = [0.0; MAX_BODIES];
        let mut inertias = [0.0; MAX_BODIES];
        masses[0] = base.mass;
        inertias[0] = base.inertia;
        for (j, l) in links.iter().enumerate() {
            masses[j + 1] = l.mass;
            inertias[j + 1] = l.inertia;
        }
        let total_mass: f64 = masses[..nb].iter().sum();

        // Positions relative to the base CoM: body k gets L0 u0 for k ≥ 1, L_j u_j from every
        // link j < k and c_j L_j u_j from its own link.
        let mut rel = [[0.0; MAX_BODIES]; MAX_BODIES];
        for (k, row) in rel.iter_mut().enumerate().take(nb) {
            if k >= 1 {
                row[0] = base.joint_offset;
            }
            for j in 1..nb {
                let l = &links[j - 1];
                if j < k {
                    row[j] = l.length;
                } else if j == k {
                    row[j] = l.com * l.length;
                }
            }
        }
        // The system CoM at the origin fixes r0 = −Σ m_k rel_k / M.
        let mut g = [[0.0; MAX_BODIES]; MAX_BODIES];
        for j in 0..nb {
            let mean: f64 = (0..nb).map(|k| masses[k] * rel[k][j]).sum::<f64>() / total_mass;
            for k in 0..nb {
                g[k][j] = rel[k][j] - mean;
            }
        }
        let mut w = [[0.0; MAX_BODIES]; MAX_BODIES];
        for i in 0..nb {
            for j in 0..nb {
                w[i][j] = (0..nb).map(|k| masses[k] * g[k][i] * g[k][j]).sum();
            }
        }
        // Virtual manipulator (Eqs. 46–50, mass sums from the base, i = 0):
        // b̂0 = m0 L0 / M, L̂j = (Σ_{i<j} m_i · c_j + Σ_{i≤j} m_i · (1 − c_j)) L_j / M.
        let mut vm = [0.0; MAX_BODIES];
        vm[0] = base.mass * base.joint_offset / total_mass;
        let mut inner = base.mass;
        for j in 1..nb {
            let l = &links[j - 1];
            let outer = inner + l.mass;
            vm[j] = (inner * l.com + outer * (1.0 - l.com)) * l.length / total_mass;
            inner = outer;
        }

        let joint_ranges = vec![None; n];
        Ok(Robot { name, base, links, joint_ranges, masses, inertias, total_mass, g, w, vm })
    }

    /// The robot of the paper's Section 6 (Table 1 as reconstructed in `docs/paper-notes.md`: only round
    /// values; a disc base of radius 0.5 m with `J1` on its rim and three slender rods).
    pub fn paper() -> Robot {
        let rod = Link::slender_rod;
        Robot::new(
            Some("paper (Table 1, reconstructed)".into()),
            Base { mass: 500.0, inertia: 62.5, joint_offset: 0.5 },
            vec![rod(100.0, 5.0), rod(120.0, 6.0), rod(150.0, 7.0)],
        )
        .expect("the paper preset is valid")
    }

    /// Optional human-readable name.
    pub fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }
    /// The base parameters.
    pub fn base(&self) -> &Base {
        &self.base
    }
    /// The link parameters, from the base outwards.
    pub fn links(&self) -> &[Link] {
        &self.links
    }
    /// Number of links (= joints) `n`.
    pub fn dof(&self) -> usize {
        self.links.len()
    }
    /// Total mass `M`, kg.
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }
    /// Virtual-manipulator lengths `[b̂0, L̂1, …, L̂n]`, m (Eqs. 46–50).
    pub fn virtual_lengths(&self) -> Vec<f64> {
        self.vm[..=self.dof()].to_vec()
    }
    /// The robot with ranges of its joint angles, one entry per link (`None`: unbounded), rad.
    /// Each end must be finite and within ±360° ([`JOINT_RANGE_LIMIT`]) and `min < max`;
    /// messages name the robot-file field `link[j].angle_range_deg` (`j` from 1).
    pub fn with_joint_ranges(mut self, ranges: Vec<Option<JointRange>>) -> Result<Robot, Error> {
        if ranges.len() != self.dof() {
            return Err(Error::DimensionMismatch {
                expected: self.dof(),
                got: ranges.len(),
                what: "joint ranges".into(),
            });
        }
        for (i, r) in ranges.iter().enumerate() {
            let Some(r) = r else { continue };
            let field = format!("link[{}].angle_range_deg", i + 1);
            let (lo, hi) = (r.min.to_degrees(), r.max.to_degrees());
            let limit = JOINT_RANGE_LIMIT.to_degrees();
            let shown = |v: f64| crate::error::show_number(v);
            let message = if !(lo.is_finite() && hi.is_finite()) {
                Some(format!("must be two finite numbers [min, max] in °, got [{lo}, {hi}]"))
            } else if lo.abs() > limit * (1.0 + 1e-12) || hi.abs() > limit * (1.0 + 1e-12) {
                Some(format!("must lie within [-360, 360]°, got [{}, {}]", shown(lo), shown(hi)))
            } else if r.min >= r.max {
                Some(format!("must have min < max, got [{}, {}]", shown(lo), shown(hi)))
            } else {
                None
            };
            if let Some(message) = message {
                return Err(Error::InvalidParameter { field, message });
            }
        }
        self.joint_ranges = ranges;
        Ok(self)
    }
    /// The range of each joint angle (`None`: unbounded), one entry per link, rad.
    pub fn joint_ranges(&self) -> &[Option<JointRange>] {
        &self.joint_ranges
    }
    /// Whether any joint has a declared range.
    pub fn has_joint_ranges(&self) -> bool {
        self.joint_ranges.iter().any(Option::is_some)
    }
    /// The first joint (0-based index, angle, range) of `joints` outside its range, if any.
    pub fn joint_range_exit(&self, joints: &[f64]) -> Option<(usize, f64, JointRange)> {
        self.joint_ranges
            .iter()
            .zip(joints)
            .enumerate()
            .find_map(|(i, (r, &q))| r.filter(|r| !r.contains(q)).map(|r| (i, q, r)))
    }
    /// Errors unless the robot has exactly three links.
    pub fn require_three_links(&self) -> Result<(), Error> {
        if self.dof() == 3 { Ok(()) } else { Err(Error::NeedsThreeLinks { links: self.dof() }) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_virtual_lengths_match_notes() {
        let r = Robot::paper();
        let v = r.virtual_lengths();
        // docs/paper-notes.md: 0.2874, 3.1609, 4.5517, 6.3966 m; exact: 0.5·500/870, 2.5·1100/870, …
        assert!((v[0] - 0.5 * 500.0 / 870.0).abs() < 1e-15);
        assert!((v[1] - 2.5 * (500.0 + 600.0) / 870.0).abs() < 1e-15);
        assert!((v[2] - 3.0 * (600.0 + 720.0) / 870.0).abs() < 1e-15);
        assert!((v[3] - 3.5 * (720.0 + 870.0) / 870.0).abs() < 1e-15);
    }

    #[test]
    fn validation_names_the_field() {
        let base = Base { mass: 1.0, inertia: 1.0, joint_offset: 0.1 };
        let good = Link { mass: 1.0, inertia: 0.1, length: 1.0, com: 0.5 };
        let bad = Link { mass: -1.0, ..good };
        let e = Robot::new(None, base, vec![good, bad]).unwrap_err();
        assert_eq!(e.to_string(), "link[2].mass must be in [1e-9, 1e9] kg, got -1");
        let e = Robot::new(None, base, vec![Link { com: 1.5, ..good }]).unwrap_err();
        assert_eq!(e.to_string(), "link[1].com must be in [0, 1], got 1.5");
        let e = Robot::new(None, Base { inertia: 0.0, ..base }, vec![good]).unwrap_err();
        assert!(e.to_string().starts_with("base.inertia"));
        let e = Robot::new(None, base, vec![Link { length: f64::NAN, ..good }]).unwrap_err();
        assert!(e.to_string().contains("link[1].length must be a finite number"));
        assert!(Robot::new(None, base, vec![]).is_err());
        // Extreme but finite values are out of range, not overflowing numbers later on.
        let e = Robot::new(None, base, vec![Link { length: 1e308, ..good }]).unwrap_err();
        assert_eq!(e.to_string(), "link[1].length must be in [1e-6, 1e4] m, got 1e308");
        let e = Robot::new(None, Base { inertia: 1e-300, ..base }, vec![good]).unwrap_err();
        assert!(e.to_string().starts_with("base.inertia must be in [1e-9, 1e15]"), "{e}");
        assert!(Robot::new(None, Base { joint_offset: 0.0, ..base }, vec![good]).is_ok());
        assert!(Robot::new(None, base, vec![Link { inertia: 0.0, ..good }]).is_ok());
    }
}
