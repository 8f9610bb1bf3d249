//! The robot file (TOML) and the built-in presets.

use anyhow::{Context, Result, bail};
use ffsr::Robot;
use std::path::Path;

/// The robot file, exactly as documented in docs/src/file-formats.md.
pub use crate::robot_file::RobotFile;

/// The built-in robots.
pub use crate::robot_file::{PRESETS, preset};

/// Parses a robot from TOML text; `origin` names the source in messages.
pub fn parse_robot(text: &str, origin: &str) -> Result<Robot> {
    crate::robot_file::from_toml_str(text).with_context(|| format!("invalid robot file {origin}"))
}

/// Largest robot or scenario file read, bytes (1 MiB: the paper's files are under 2 KiB; the
/// cap keeps `--robot /dev/zero`-like inputs from filling memory).
pub const MAX_INPUT_BYTES: u64 = 1 << 20;

/// Reads an input file (`what` names it in messages: `robot file`, `scenario file`) with the
/// budget of TOML inputs, [`MAX_INPUT_BYTES`] (see [`read_input_file_within`]).
pub fn read_input_file(path: &Path, what: &str) -> Result<String> {
    read_input_file_within(path, what, MAX_INPUT_BYTES)
}

/// Reads an input file of at most `max_bytes`: the one reader of every file ffsr reads (robot,
/// scenario, URDF, joint-path CSV). Regular files only: a FIFO, device, socket or folder — or
/// a symbolic link to one — is refused before it is read, so nothing blocks and nothing
/// streams for ever; at most `max_bytes` bytes are read whatever the size reported; UTF-8.
pub fn read_input_file_within(path: &Path, what: &str, max_bytes: u64) -> Result<String> {
    use std::io::Read as _;
    let shown = path.display();
    let meta = std::fs::metadata(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => anyhow::anyhow!("{what} {shown} does not exist"),
        _ => anyhow::anyhow!("cannot read {what} {shown}: {e}"),
    })?;
    if !meta.is_file() {
        bail!("{what} {shown} is not a regular file");
    }
    let mut opts = std::fs::OpenOptions::new();
    opts.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // Never block in open() if the path was swapped for a FIFO after the check above.
        opts.custom_flags(libc::O_NONBLOCK);
    }
    let file = opts.open(path).with_context(|| format!("cannot read {what} {shown}"))?;
    let meta = file.metadata().with_context(|| format!("cannot read {what} {shown}"))?;
    if !meta.is_file() {
        bail!("{what} {shown} is not a regular file");
    }
    if meta.len() > max_bytes {
        bail!("{what} {shown} has {} bytes; at most {max_bytes} are read", meta.len());
    }
    let mut bytes = Vec::new();
    file.take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .with_context(|| format!("cannot read {what} {shown}"))?;
    if bytes.len() as u64 > max_bytes {
        bail!("{what} {shown} has more than {max_bytes} bytes");
    }
    String::from_utf8(bytes).map_err(|_| anyhow::anyhow!("{what} {shown} is not UTF-8 text"))
}

/// Whether a `--robot` argument names a URDF file (by its extension).
pub fn is_urdf(arg: Option<&str>) -> bool {
    arg.is_some_and(|a| Path::new(a).extension().is_some_and(|e| e.eq_ignore_ascii_case("urdf")))
}

/// `--robot` argument: a built-in name (exactly one of [`PRESETS`]) or else a file path;
/// `None` is the paper preset. Built-in names win, so a stray file or folder called `paper` in
/// the working directory changes nothing; such a file is read as `./paper`. A URDF file (by
/// its extension) is refused by name: planar robot files are TOML.
pub fn load_robot(arg: Option<&str>) -> Result<Robot> {
    let Some(arg) = arg else { return Ok(Robot::paper()) };
    if let Some(r) = preset(arg) {
        return Ok(r);
    }
    if is_urdf(Some(arg)) {
        bail!(
            "robot file {arg} is a URDF robot; planar robot files are TOML (URDF robots are \
             read by ffsr eval, plan, base-motion and export, and by ffsr.SpatialRobot in Python)"
        );
    }
    let text = read_input_file(Path::new(arg), "robot file").with_context(|| {
        format!("--robot takes a robot file or a built-in name ({})", PRESETS.join(", "))
    })?;
    parse_robot(&text, arg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_urdf_file_is_refused_by_name_before_it_is_read() {
        // The path need not exist: the extension decides before anything is read.
        let e = load_robot(Some("/nonexistent/arm.URDF")).unwrap_err().to_string();
        assert!(e.starts_with("robot file /nonexistent/arm.URDF is a URDF robot;"), "{e}");
        assert!(!e.contains("TOML parse error") && !e.contains("does not exist"), "{e}");
    }

    use crate::robot_file::tests::PAPER;

    #[test]
    fn paper_file_equals_preset() {
        let r = parse_robot(PAPER, "test").unwrap();
        assert_eq!(r.virtual_lengths(), Robot::paper().virtual_lengths());
    }

    #[test]
    fn unknown_key_is_rejected() {
        let e = parse_robot(
            &PAPER.replace(
                "com = 0.5\n[[link]]\nmass = 120",
                "com = 0.5\ncolour = 1\n[[link]]\nmass = 120",
            ),
            "t",
        )
        .unwrap_err();
        assert!(format!("{e:#}").contains("colour"), "{e:#}");
    }

    #[test]
    fn joint_ranges_are_read_and_checked() {
        let ranged = PAPER.replace(
            "length = 6.0\ncom = 0.5",
            "length = 6.0\ncom = 0.5\nangle_range_deg = [-150.0, 150.0]",
        );
        let r = parse_robot(&ranged, "t").unwrap();
        let expected =
            ffsr::model::JointRange { min: (-150f64).to_radians(), max: 150f64.to_radians() };
        assert_eq!(r.joint_ranges(), &[None, Some(expected), None]);
        for (bad, why) in [
            ("[10.0, -10.0]", "min < max"),
            ("[0.0, 400.0]", "within [-360, 360]"),
            ("[0.0, nan]", "finite"),
        ] {
            let text = ranged.replace("[-150.0, 150.0]", bad);
            let e = format!("{:#}", parse_robot(&text, "t").unwrap_err());
            assert!(e.contains("link[2].angle_range_deg must") && e.contains(why), "{e}");
        }
        let e = parse_robot(&ranged.replace("[-150.0, 150.0]", "[1.0]"), "t").unwrap_err();
        assert!(format!("{e:#}").contains("angle_range_deg"), "{e:#}");
    }

    #[test]
    fn bad_value_names_field() {
        let e = parse_robot(&PAPER.replace("mass = 120.0", "mass = -1.0"), "t").unwrap_err();
        assert!(
            format!("{e:#}").contains("link[2].mass must be in [1e-9, 1e9] kg, got -1"),
            "{e:#}"
        );
    }
}
