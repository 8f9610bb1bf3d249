//! End-to-end tests of `ffsr demo` (the browser rendering is in `browser.rs`). The full
//! report of the paper scenario is built once for the test binary ([`demo_report`]); the other
//! runs use short scenarios, since what they check (determinism, error handling, a row's
//! status) does not depend on the length of the path.

use super::common::{BIN, demo_report, example, short_scenario};
use std::process::Command;

fn demo(args: &[&str]) -> std::process::Output {
    Command::new(BIN).arg("demo").args(args).output().unwrap()
}

#[test]
fn the_report_has_every_file_and_the_planners_numbers() {
    let a = demo_report();
    for f in [
        "index.html",
        "desired_path.svg",
        "surface/surface.csv",
        "surface/surface.png",
        "no_qsm_region/no_qsm_region.csv",
        "no_qsm_region/no_qsm_region.svg",
        "none/trajectory.csv",
        "dls/summary.json",
        "qsm/summary.json",
        "qsm/kappa.png",
    ] {
        assert!(a.join(f).exists(), "missing {f}");
    }
    let page = std::fs::read_to_string(a.join("index.html")).unwrap();
    for bad in ["src=\"http", "href=\"http", "url(http", "<link", "<script src"] {
        assert!(!page.contains(bad), "external reference {bad}");
    }
    // The table's numbers are the planners' own: the qsm row matches its summary.json.
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("qsm/summary.json")).unwrap()).unwrap();
    let n = s["reconfigurations"].as_array().unwrap().len();
    assert!(n >= 1);
    let row = page.split("data-method=\"qsm\"").nth(1).unwrap();
    let row = &row[..row.find("</tr>").unwrap()];
    assert!(row.contains(&format!("<td>{n}</td>")), "{row}");

    // qsm under the paper-smooth limits beside it: its own row, files and animation, every
    // reconfiguration within 1 m of its trigger (from its summary.json), the bound drawn.
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("qsm-smooth/summary.json")).unwrap()).unwrap();
    assert_eq!(s["completed"], true);
    assert_eq!(s["settings"]["limits"]["excursion_m"], 1.0);
    assert_eq!(s["limit_violations"], serde_json::json!([]), "{}", s["limit_violations"]);
    let loops = s["reconfigurations"].as_array().unwrap();
    assert!(!loops.is_empty());
    for r in loops {
        assert!(r["max_excursion"]["m"].as_f64().unwrap() <= 1.0, "{r}");
        assert!(r["max_excursion"]["deg"].as_f64().unwrap() <= 10.0, "{r}");
    }
    assert!(page.contains("data-method=\"qsm-smooth\""), "no qsm-smooth row");
    let anim = page.split("<div class=\"anim\" data-method=\"qsm-smooth\">").nth(1).unwrap();
    let json = &anim[anim.find("<script type=\"application/json\">").unwrap()..];
    assert_eq!(json.matches("\"bound\":1").count(), loops.len(), "one bounded ring per loop");
    assert!(json.contains("\"rad\":1.0000"));
}

#[test]
fn the_report_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let scenario = short_scenario();
    for out in [&a, &b] {
        let r = demo(&["--scenario", &scenario, "--out", out.to_str().unwrap()]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let text = String::from_utf8(r.stdout).unwrap();
        assert!(text.contains("report:") && !text.contains('\r'), "{text}");
    }
    assert_eq!(
        std::fs::read(a.join("index.html")).unwrap(),
        std::fs::read(b.join("index.html")).unwrap(),
        "index.html differs between runs"
    );
}

#[test]
fn bad_scenario_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "robot = \"paper\"\n[method]\nname = \"magic\"\n").unwrap();
    let out = dir.path().join("out");
    let r = demo(&["--scenario", bad.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("error:") && !err.contains("panicked"), "{err}");
    assert!(!out.join("index.html").exists());
    let r = demo(&["--scenario", "/nonexistent.toml", "--out", out.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
}

#[test]
fn a_failed_method_is_a_failed_row_not_a_lost_report() {
    // κ0 = 0.5 is above every κ of the servicer's start pose: qsm stops at once (no_escape).
    let dir = tempfile::tempdir().unwrap();
    // The stop is at t = 0: the first 5 s of the path at a 10 ms step show it.
    let text = std::fs::read_to_string(example("smallsat-paperpath.toml"))
        .unwrap()
        .replace(
            "robot = \"smallsat.toml\"",
            &format!("robot = {:?}\nstep = 0.01", example("smallsat.toml")),
        )
        .replace("duration = 15.0", "duration = 5.0")
        .replace("name = \"qsm\"", "name = \"qsm\"\nthreshold = 0.5");
    let scenario = dir.path().join("fail.toml");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.path().join("report");
    let r = demo(&["--scenario", scenario.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains("no (no_escape)"), "the qsm row shows its stop class");
    assert!(page.contains("no escape at t = 0.000 s"), "the notes give the reason");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("qsm/summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["stop_class"], "no_escape");
}

#[test]
fn a_plan_over_a_declared_limit_is_never_a_plain_yes() {
    // DLS peaks at ≈ 21 °/s on the paper path, near its singularity at ≈ 3.2 s (within the
    // short scenario's 5 s): over a 15 °/s limit it completes, but the table shows a warning
    // and names the limit.
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("s.toml");
    let text = std::fs::read_to_string(short_scenario())
        .unwrap()
        .replace("max_joint_rate_deg_s = 50.0", "max_joint_rate_deg_s = 15.0");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.path().join("out");
    let r = demo(&["--scenario", scenario.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("dls/summary.json")).unwrap()).unwrap();
    assert_eq!(s["completed"], true);
    assert_eq!(s["limit_violations"][0]["limit"], "joint_rate");
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    let row = page.split("data-method=\"dls\"").nth(1).unwrap();
    let row = &row[..row.find("</tr>").unwrap()];
    assert!(row.contains("<td class=\"warn\">yes (limits)</td>"), "{row}");
    assert!(!row.contains("<td class=\"yes\">"), "{row}");
    assert!(row.contains("joint_rate of joint"), "{row}");
    let text = String::from_utf8(r.stdout).unwrap();
    assert!(text.lines().any(|l| l.starts_with("dls") && l.contains("yes (limits)")), "{text}");
}

#[test]
fn every_singular_stop_shows_its_time_in_the_table() {
    // The paper's timescale stops at a stalled clock (class singular): its row's "singular
    // at" cell and its summary give that time, as for none's blow-up; a row of any other
    // class shows "–".
    let a = demo_report();
    let page = std::fs::read_to_string(a.join("index.html")).unwrap();
    let mut singular = Vec::new();
    for m in ["none", "dls", "qsm", "lookahead", "timescale", "fixedbase"] {
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(a.join(m).join("summary.json")).unwrap())
                .unwrap();
        let row = page.split(&format!("data-method=\"{m}\"")).nth(1).unwrap();
        let cells: Vec<&str> = row[..row.find("</tr>").unwrap()].split("<td").collect();
        // (cells[0] is the rest of the <tr> tag; the third cell is "singular at".)
        let cell = &cells[3][cells[3].find('>').unwrap() + 1..cells[3].find("</td>").unwrap()];
        if s["stop_class"] == "singular" {
            let t = s["singular_at"].as_f64().unwrap_or_else(|| panic!("{m}: {s}"));
            assert_eq!(cell, format!("{t:.3}"), "{m}");
            singular.push(m);
        } else {
            assert!(s["singular_at"].is_null() && cell == "–", "{m}: {cell}");
        }
    }
    assert_eq!(singular, ["none", "timescale"]);
}
