//! Writing results: atomic files (no half-written output) and JSON.

use anyhow::{Context, Result};
use ffsr::{Pose, State};
use serde_json::{Value, json};
use std::path::Path;

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, then a rename,
/// so a failure never leaves a half-written file behind.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create folder {}", dir.display()))?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = std::fs::write(&tmp, bytes)
        .with_context(|| format!("cannot write {}", tmp.display()))
        .and_then(|_| {
            std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))
        });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Pretty JSON text of a value, with a trailing newline. serde_json prints f64 in the
/// shortest form that round-trips.
pub fn json_text(value: &serde_json::Value) -> String {
    let mut s = serde_json::to_string_pretty(value).expect("JSON values serialise");
    s.push('\n');
    s
}

/// Creates the output folder (and parents).
pub fn ensure_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output folder {}", dir.display()))
}

/// Angles in radians as a list of degrees (JSON fields `…_deg`).
pub fn degrees(v: &[f64]) -> Vec<f64> {
    v.iter().map(|a| a.to_degrees()).collect()
}

/// `{attitude_deg, x, y}` of a pose.
pub fn pose_json(p: &Pose) -> Value {
    json!({ "attitude_deg": p.attitude.to_degrees(), "x": p.x, "y": p.y })
}

/// `{base_attitude_deg, joints_deg}` of a state.
pub fn state_json(s: &State) -> Value {
    json!({ "base_attitude_deg": s.base_attitude.to_degrees(), "joints_deg": degrees(&s.joints) })
}
