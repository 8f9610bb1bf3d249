//! The robot as a model for other simulators: MuJoCo MJCF and URDF (`ffsr export`, and
//! `ffsr.mjcf` / `ffsr.urdf` in Python).
//!
//! Both describe the same planar chain as the library (`ffsr::model`): the base `B0` with its
//! centre of mass at the body origin, joint `J1` at `L0` along the base x-axis, link `j` from
//! `Jj` along its x-axis to `J(j+1)` (`L_j`), centre of mass at `c_j1·L_j`, and an end-effector
//! site/link at the tip of the last link. All joints turn about z; the plane of motion is x–y.
//!
//! Inertia: the model is planar, so only `I_zz = I_j` enters the motion. MuJoCo requires every
//! body's principal inertias to satisfy the triangle inequality (`xx + yy ≥ zz`), so the export
//! uses `xx = yy = zz = I_j`; off-plane inertia never couples into planar motion (every joint
//! axis is z). Numbers are printed in Rust's shortest round-trip form, i.e. exactly.

use anyhow::{Result, bail};
use ffsr::Robot;
use std::fmt::Write as _;

/// The file formats of [`export`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum ExportFormat {
    /// MuJoCo MJCF (XML)
    Mjcf,
    /// URDF (XML)
    Urdf,
}

/// The robot in the given format.
pub fn export(robot: &Robot, format: ExportFormat) -> Result<String> {
    match format {
        ExportFormat::Mjcf => mjcf(robot),
        ExportFormat::Urdf => urdf(robot),
    }
}

/// A number exactly (shortest round trip), without a trailing `.0`.
pub(crate) fn num(v: f64) -> String {
    let s = format!("{v:?}");
    s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
}

/// Text as an XML attribute value: `& < > " '` as entities, tab, newline and carriage return
/// as character references (an attribute value keeps them only so). Characters XML 1.0 cannot
/// hold at all (the other C0 controls, U+FFFE, U+FFFF) are refused: `what` names the field.
fn xml_attr(text: &str, what: &str) -> Result<String> {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => {
                let _ = write!(out, "&#{};", c as u32);
            }
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => {
                bail!("{what} contains the character U+{:04X}, which XML cannot hold", c as u32)
            }
            c => out.push(c),
        }
    }
    Ok(out)
}

/// XML-escaped model name (`robot` when unnamed).
fn model_name(robot: &Robot) -> Result<String> {
    xml_attr(robot.name().unwrap_or("robot"), "the robot name")
}

/// MuJoCo needs strictly positive inertias on moving bodies; the library allows a link
/// inertia of 0 (a point mass). Refuse rather than write a different robot.
fn check_inertias(robot: &Robot, what: &str) -> Result<()> {
    for (i, l) in robot.links().iter().enumerate() {
        if l.inertia <= 0.0 {
            bail!(
                "link[{}].inertia is {}: {what} needs a positive inertia on every body",
                i + 1,
                l.inertia
            );
        }
    }
    Ok(())
}

/// The MuJoCo model: a `base` body with joints `base_x`, `base_y` (slide) and `base_yaw`
/// (hinge z) — the free planar base, `qpos = (x0, y0, φ0, θ1..θn)` with `(x0, y0)` the base
/// centre of mass — bodies `link1..linkN` with hinge joints `joint1..jointN`, a site
/// `end_effector`, gravity and contacts off, explicit inertials (geoms are visual only). A
/// joint with a range (`link[j].angle_range_deg`) gets it as its `range` (rad), a MuJoCo
/// joint limit.
pub fn mjcf(robot: &Robot) -> Result<String> {
    check_inertias(robot, "MuJoCo")?;
    let base = robot.base();
    let links = robot.links();
    let scale = links.iter().map(|l| l.length).fold(base.joint_offset, f64::max).max(1e-3);
    let r = num(0.02 * scale);
    let mut x = String::new();
    let _ = writeln!(x, "<!-- Planar free-floating robot exported by ffsr (x-y plane, z up). -->");
    let _ = writeln!(x, "<mujoco model=\"{}\">", model_name(robot)?);
    let _ =
        writeln!(x, "  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\"/>");
    let _ = writeln!(x, "  <option gravity=\"0 0 0\" timestep=\"0.001\">");
    let _ = writeln!(x, "    <flag contact=\"disable\"/>");
    let _ = writeln!(x, "  </option>");
    let _ = writeln!(x, "  <worldbody>");
    let _ = writeln!(x, "    <body name=\"base\">");
    let _ = writeln!(x, "      <joint name=\"base_x\" type=\"slide\" axis=\"1 0 0\"/>");
    let _ = writeln!(x, "      <joint name=\"base_y\" type=\"slide\" axis=\"0 1 0\"/>");
    let _ = writeln!(x, "      <joint name=\"base_yaw\" type=\"hinge\" axis=\"0 0 1\"/>");
    let i0 = num(base.inertia);
    let _ = writeln!(
        x,
        "      <inertial pos=\"0 0 0\" mass=\"{}\" diaginertia=\"{i0} {i0} {i0}\"/>",
        num(base.mass)
    );
    // A box whose edge holds J1 (visual only).
    let half = num(base.joint_offset.max(0.05 * scale));
    let _ = writeln!(
        x,
        "      <geom name=\"base\" type=\"box\" size=\"{half} {half} {r}\" contype=\"0\" conaffinity=\"0\"/>"
    );
    let mut indent = String::from("      ");
    let mut offset = base.joint_offset;
    for (i, l) in links.iter().enumerate() {
        let j = i + 1;
        let _ = writeln!(x, "{indent}<body name=\"link{j}\" pos=\"{} 0 0\">", num(offset));
        let inner = format!("{indent}  ");
        let ij = num(l.inertia);
        // A joint range is a MuJoCo joint limit (`autolimits`: a range makes it limited).
        let range = robot.joint_ranges()[i]
            .map_or(String::new(), |r| format!(" range=\"{} {}\"", num(r.min), num(r.max)));
        let _ =
            writeln!(x, "{inner}<joint name=\"joint{j}\" type=\"hinge\" axis=\"0 0 1\"{range}/>");
        let _ = writeln!(
            x,
            "{inner}<inertial pos=\"{} 0 0\" mass=\"{}\" diaginertia=\"{ij} {ij} {ij}\"/>",
            num(l.com * l.length),
            num(l.mass)
        );
        let _ = writeln!(
            x,
            "{inner}<geom name=\"link{j}\" type=\"capsule\" fromto=\"0 0 0 {} 0 0\" size=\"{r}\" contype=\"0\" conaffinity=\"0\"/>",
            num(l.length)
        );
        if j == links.len() {
            let _ = writeln!(
                x,
                "{inner}<site name=\"end_effector\" pos=\"{} 0 0\" size=\"{r}\"/>",
                num(l.length)
            );
        }
        indent = inner;
        offset = l.length;
    }
    for _ in 0..links.len() {
        indent.truncate(indent.len() - 2);
        let _ = writeln!(x, "{indent}</body>");
    }
    let _ = writeln!(x, "    </body>");
    let _ = writeln!(x, "  </worldbody>");
    let _ = writeln!(x, "</mujoco>");
    Ok(x)
}

/// The URDF model: a `planar` joint `base_planar` (x, y and rotation about z) from `world` to
/// `base`, `continuous` joints `joint1..jointN` about z, a link `end_effector` at the tip on
/// the fixed joint `end_effector_joint` (link and joint names are distinct); the same inertials as [`mjcf`]. Joint ranges are written as comments before their
/// joints (a bounded URDF joint needs effort and velocity limits, which a robot file does not
/// have).
pub fn urdf(robot: &Robot) -> Result<String> {
    check_inertias(robot, "URDF export")?;
    let base = robot.base();
    let links = robot.links();
    let inertial = |x: &mut String, com: f64, mass: f64, inertia: f64| {
        let i = num(inertia);
        let _ = writeln!(x, "    <inertial>");
        let _ = writeln!(x, "      <origin xyz=\"{} 0 0\" rpy=\"0 0 0\"/>", num(com));
        let _ = writeln!(x, "      <mass value=\"{}\"/>", num(mass));
        let _ = writeln!(
            x,
            "      <inertia ixx=\"{i}\" ixy=\"0\" ixz=\"0\" iyy=\"{i}\" iyz=\"0\" izz=\"{i}\"/>"
        );
        let _ = writeln!(x, "    </inertial>");
    };
    let mut x = String::new();
    let _ = writeln!(x, "<?xml version=\"1.0\"?>");
    let _ = writeln!(x, "<!-- Planar free-floating robot exported by ffsr (x-y plane, z up). -->");
    let _ = writeln!(x, "<robot name=\"{}\">", model_name(robot)?);
    let _ = writeln!(x, "  <link name=\"world\"/>");
    let _ = writeln!(x, "  <link name=\"base\">");
    inertial(&mut x, 0.0, base.mass, base.inertia);
    let _ = writeln!(x, "  </link>");
    let _ = writeln!(x, "  <joint name=\"base_planar\" type=\"planar\">");
    let _ = writeln!(x, "    <parent link=\"world\"/>");
    let _ = writeln!(x, "    <child link=\"base\"/>");
    let _ = writeln!(x, "    <axis xyz=\"0 0 1\"/>");
    let _ = writeln!(x, "  </joint>");
    let mut parent = "base".to_string();
    let mut offset = base.joint_offset;
    for (i, l) in links.iter().enumerate() {
        let j = i + 1;
        let _ = writeln!(x, "  <link name=\"link{j}\">");
        inertial(&mut x, l.com * l.length, l.mass, l.inertia);
        let _ = writeln!(x, "  </link>");
        // URDF bounds a joint only as `revolute` with effort and velocity limits too, which
        // are not robot properties here (they are a scenario's `[limits]`): the joint stays
        // `continuous` and its range is written as a comment.
        if let Some(r) = robot.joint_ranges()[i] {
            let _ = writeln!(
                x,
                "  <!-- joint{j} range [{}, {}] rad (ffsr link[{j}].angle_range_deg) -->",
                num(r.min),
                num(r.max)
            );
        }
        let _ = writeln!(x, "  <joint name=\"joint{j}\" type=\"continuous\">");
        let _ = writeln!(x, "    <parent link=\"{parent}\"/>");
        let _ = writeln!(x, "    <child link=\"link{j}\"/>");
        let _ = writeln!(x, "    <origin xyz=\"{} 0 0\" rpy=\"0 0 0\"/>", num(offset));
        let _ = writeln!(x, "    <axis xyz=\"0 0 1\"/>");
        let _ = writeln!(x, "  </joint>");
        parent = format!("link{j}");
        offset = l.length;
    }
    let _ = writeln!(x, "  <link name=\"end_effector\"/>");
    let _ = writeln!(x, "  <joint name=\"end_effector_joint\" type=\"fixed\">");
    let _ = writeln!(x, "    <parent link=\"{parent}\"/>");
    let _ = writeln!(x, "    <child link=\"end_effector\"/>");
    let _ = writeln!(x, "    <origin xyz=\"{} 0 0\" rpy=\"0 0 0\"/>", num(offset));
    let _ = writeln!(x, "  </joint>");
    let _ = writeln!(x, "</robot>");
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_exact() {
        assert_eq!(num(500.0), "500");
        assert_eq!(num(208.33333333333334), "208.33333333333334");
        assert_eq!(num(0.1 + 0.2).parse::<f64>().unwrap(), 0.1 + 0.2);
    }

    #[test]
    fn joint_ranges_are_mujoco_limits() {
        use ffsr::model::JointRange;
        let range = JointRange { min: (-120f64).to_radians(), max: (-20f64).to_radians() };
        let r = Robot::paper().with_joint_ranges(vec![Some(range), None, None]).unwrap();
        let x = mjcf(&r).unwrap();
        let joint1 = x.lines().find(|l| l.contains("name=\"joint1\"")).unwrap();
        let want = format!("range=\"{} {}\"", num(range.min), num(range.max));
        assert!(joint1.contains(&want), "{joint1}");
        assert_eq!(x.matches("range=").count(), 1);
        assert!(!mjcf(&Robot::paper()).unwrap().contains("range="));
        let u = urdf(&r).unwrap();
        assert!(u.contains(&format!("joint1 range [{}, {}] rad", num(range.min), num(range.max))));
        assert_eq!(u.matches("type=\"continuous\"").count(), 3);
    }

    #[test]
    fn names_are_escaped_or_refused() {
        assert_eq!(xml_attr("a&b<c>\"d'e", "n").unwrap(), "a&amp;b&lt;c&gt;&quot;d&apos;e");
        assert_eq!(xml_attr("tab\there\nnl\r", "n").unwrap(), "tab&#9;here&#10;nl&#13;");
        for bad in ["a\u{1}b", "\u{0}", "x\u{1b}[31m", "\u{FFFF}"] {
            let e = xml_attr(bad, "the robot name").unwrap_err().to_string();
            assert!(e.contains("the robot name contains the character U+"), "{e}");
        }
        assert_eq!(xml_attr("ünïcødé ✓", "n").unwrap(), "ünïcødé ✓");
    }

    #[test]
    fn zero_inertia_is_refused() {
        let mut links = Robot::paper().links().to_vec();
        links[1].inertia = 0.0;
        let r = Robot::new(None, *Robot::paper().base(), links).unwrap();
        let e = mjcf(&r).unwrap_err().to_string();
        assert!(e.contains("link[2].inertia is 0"), "{e}");
        assert!(urdf(&r).is_err());
    }
}
