//! Browser test of the `ffsr demo` report: headless Chromium loads `index.html`, runs its
//! script, and we check the rendered DOM and a screenshot.
//!
//! Without a Chromium on the machine (`FFSR_CHROMIUM` or a standard path) the test prints
//! `browser: skipped: no chromium …` on stderr and passes, except when `FFSR_REQUIRE_CHROMIUM`
//! is set (`.ci/run` sets it and installs Debian's `chromium`): then it fails.

use super::common::demo_report;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

fn chromium() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("FFSR_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    ["/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.exists())
}

fn headless(chrome: &Path, profile: &Path, extra: &[String], url: &str) -> std::process::Output {
    Command::new(chrome)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--window-size=1200,900",
            // Let the page's script run before the DOM is dumped / the shot is taken.
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .output()
        .expect("run chromium")
}

#[test]
fn demo_report_renders_in_chromium() {
    let Some(chrome) = chromium() else {
        if std::env::var_os("FFSR_REQUIRE_CHROMIUM").is_some() {
            panic!("chromium is required (FFSR_REQUIRE_CHROMIUM is set) but none was found");
        }
        // Written to the process's stderr, not through `eprintln!`, which the test harness
        // captures and shows only for failing tests: the skip is visible in every run.
        let msg = "browser: skipped: no chromium (apt-get install chromium, or set FFSR_CHROMIUM)";
        let _ = writeln!(std::io::stderr(), "{msg}");
        return;
    };
    let out = demo_report();
    let dir = tempfile::tempdir().unwrap();
    let index = out.join("index.html");
    assert!(index.exists());
    let url = format!("file://{}", index.display());

    // 1. The DOM after the script ran.
    let profile = tempfile::tempdir().unwrap();
    let dom = headless(&chrome, profile.path(), &["--dump-dom".into()], &url);
    assert!(dom.status.success(), "chromium: {}", String::from_utf8_lossy(&dom.stderr));
    let dom = String::from_utf8_lossy(&dom.stdout).into_owned();
    assert!(dom.contains("id=\"methods\""), "no comparison table in the DOM");
    let methods = ["none", "dls", "qsm", "lookahead", "timescale", "fixedbase", "qsm-smooth"];
    for m in methods {
        assert!(dom.contains(&format!("class=\"method\" data-method=\"{m}\"")), "no row for {m}");
    }
    let figures = dom.matches("<svg class=\"fig\"").count();
    assert!(figures >= 6, "only {figures} inline SVG figures");
    // The animation player drew the robot (elements it creates at load time).
    let anims = dom.matches("class=\"anim\"").count();
    assert_eq!(anims, methods.len(), "animations: {anims}");
    assert!(dom.contains("<polygon") && dom.contains("tracking"), "animation not drawn");

    // 2. A screenshot that is not blank.
    let shot = dir.path().join("shot.png");
    let profile = tempfile::tempdir().unwrap();
    let r = headless(&chrome, profile.path(), &[format!("--screenshot={}", shot.display())], &url);
    assert!(
        r.status.success() && shot.exists(),
        "screenshot: {}",
        String::from_utf8_lossy(&r.stderr)
    );
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&shot).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (1200, 900));
    let bytes = &buf[..info.buffer_size()];
    let px = info.color_type.samples();
    let mut colours = std::collections::BTreeSet::new();
    let mut non_white = 0usize;
    for p in bytes.chunks(px) {
        colours.insert((p[0], p[1], p[2]));
        if p[0] < 240 || p[1] < 240 || p[2] < 240 {
            non_white += 1;
        }
    }
    assert!(colours.len() > 50, "screenshot has only {} colours", colours.len());
    assert!(non_white > 1200 * 900 / 20, "screenshot is nearly blank");
    if let Ok(keep) = std::env::var("FFSR_KEEP_SCREENSHOT") {
        std::fs::copy(&shot, keep).unwrap();
    }
}
