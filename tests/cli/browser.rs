//! Browser tests of the `ffsr demo` and `ffsr study` reports: headless Chromium loads
//! `index.html`, runs its script, and we check the rendered DOM and a screenshot.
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

/// The case numbers of the case table's rows, in DOM order.
fn row_cases(dom: &str) -> Vec<usize> {
    let body = dom.split("id=\"case-table\"").nth(1).expect("case table");
    let body = body.split("<tbody>").nth(1).unwrap().split("</tbody>").next().unwrap();
    body.split("<tr>")
        .skip(1)
        .map(|row| {
            let cell = row.split("data-v=\"").nth(1).unwrap();
            cell[..cell.find('"').unwrap()].parse().unwrap()
        })
        .collect()
}

/// The `ffsr study` report: every figure in the DOM and drawn in the methods' colours, and the
/// case table sorted as the address asks, against an order computed from `cases.csv`.
#[test]
fn study_report_renders_and_sorts_in_chromium() {
    let Some(chrome) = chromium() else {
        if std::env::var_os("CI").is_some() {
            panic!("chromium is required for the browser test in CI");
        }
        eprintln!("SKIPPED: no chromium found (apt-get install chromium, or set FFSR_CHROMIUM)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let methods = ["none", "dls", "qsm"];
    let run = Command::new(env!("CARGO_BIN_EXE_ffsr"))
        .args(["study", "--cases", "9", "--seed", "3", "--methods", "none,dls,qsm", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(run.status.success(), "study failed: {}", String::from_utf8_lossy(&run.stderr));
    let index = out.join("index.html");
    let html = std::fs::read_to_string(&index).unwrap();
    let url = format!("file://{}", index.display());

    // qsm's added time and the path duration per case, from cases.csv.
    let csv = std::fs::read_to_string(out.join("cases.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (c_case, c_method, c_added, c_dur) =
        (col("case"), col("method"), col("added_time"), col("path_duration"));
    let mut added = Vec::new();
    let mut duration = Vec::new();
    for line in csv.lines().skip(1) {
        // The stop reason may hold quoted commas: read the columns before it and from the end.
        let f: Vec<&str> = line.split(',').collect();
        let case: usize = f[c_case].parse().unwrap();
        let from_end = |c: usize| f[f.len() - (header.len() - c)];
        if f[c_method] == "qsm" {
            added.push((case, from_end(c_added).parse::<f64>().unwrap()));
            duration.push((case, from_end(c_dur).parse::<f64>().unwrap()));
        }
    }
    assert_eq!(added.len(), 9);

    // 1. Sorted by qsm's added time, descending, as the address asks; ties in case order.
    let tall = "--window-size=1200,3200".to_string();
    let load = |extra: &[String], url: &str| {
        let profile = tempfile::tempdir().unwrap();
        let mut args = vec![tall.clone(), "--hide-scrollbars".into()];
        args.extend_from_slice(extra);
        headless(&chrome, profile.path(), &args, url)
    };
    let dom = load(&["--dump-dom".into()], &format!("{url}#sort=-qsm-added"));
    assert!(dom.status.success(), "chromium: {}", String::from_utf8_lossy(&dom.stderr));
    let dom = String::from_utf8_lossy(&dom.stdout).into_owned();
    let mut want = added.clone();
    want.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let want: Vec<usize> = want.into_iter().map(|(c, _)| c).collect();
    assert_eq!(row_cases(&dom), want, "rows not sorted by qsm added time, descending");
    assert_ne!(want, (0..9).collect::<Vec<_>>(), "the test needs an order to change");
    let th = dom.split("<th ").find(|t| t.contains("data-key=\"qsm-added\"")).unwrap();
    let th = &th[..th.find('>').unwrap()];
    assert!(th.contains("aria-sort=\"descending\""), "header not marked: {th}");
    // The page as written lists the cases in order (the script sorted them).
    assert_eq!(row_cases(&html), (0..9).collect::<Vec<_>>());
    // Every figure is in the DOM as inline SVG with its drawing: the outcome bars, the pause
    // bars (one polygon per non-empty bin and method), the CDF lines of every method.
    let figs: Vec<&str> = dom.split("<svg class=\"fig\"").skip(1).collect();
    assert_eq!(figs.len(), 3, "figures: {}", figs.len());
    for (k, id) in ["fig-outcomes", "fig-pauses", "fig-distributions"].iter().enumerate() {
        assert!(dom.contains(&format!("<figure id=\"{id}\">")), "{id}");
        let fig = &figs[k][..figs[k].find("</svg>").unwrap()];
        let drawn = fig.matches("<polygon").count() + fig.matches("<polyline").count();
        assert!(drawn >= 3, "{id}: only {drawn} shapes");
    }
    for m in methods {
        assert!(dom.contains(&format!("class=\"method\" data-method=\"{m}\"")), "no row for {m}");
    }
    // Every case links its file, which exists.
    for i in 0..9 {
        assert!(dom.contains(&format!("href=\"cases/{i:04}.toml\"")));
        assert!(out.join(format!("cases/{i:04}.toml")).is_file());
    }

    // 2. Sorted by path duration, ascending.
    let dom = load(&["--dump-dom".into()], &format!("{url}#sort=duration"));
    let dom = String::from_utf8_lossy(&dom.stdout).into_owned();
    let mut want = duration.clone();
    want.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    assert_eq!(row_cases(&dom), want.into_iter().map(|(c, _)| c).collect::<Vec<_>>());

    // 3. A screenshot of the whole page: the CDF lines of the three methods are drawn, in
    // their palette colours (Okabe–Ito blue, vermillion, green).
    let shot = dir.path().join("shot.png");
    let r = load(&[format!("--screenshot={}", shot.display())], &url);
    assert!(r.status.success() && shot.exists(), "{}", String::from_utf8_lossy(&r.stderr));
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&shot).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (1200, 3200), "the tall window");
    let px = info.color_type.samples();
    let palette = [(0u8, 114u8, 178u8), (213, 94, 0), (0, 158, 115)];
    for (k, c) in palette.iter().enumerate() {
        let near = buf[..info.buffer_size()]
            .chunks(px)
            .filter(|p| {
                (p[0] as i32 - c.0 as i32).abs() <= 12
                    && (p[1] as i32 - c.1 as i32).abs() <= 12
                    && (p[2] as i32 - c.2 as i32).abs() <= 12
            })
            .count();
        assert!(near > 40, "{}: only {near} pixels of its colour", methods[k]);
    }
    if let Ok(keep) = std::env::var("FFSR_KEEP_SCREENSHOT") {
        std::fs::copy(&shot, keep).unwrap();
    }
}

/// The text of the element with `id="{id}"` up to the end of its `<figure>`.
fn figure_of<'a>(dom: &'a str, id: &str) -> &'a str {
    let start = dom.find(&format!("id=\"{id}\"")).unwrap_or_else(|| panic!("no figure {id}"));
    let end = dom[start..].find("</figure>").expect("a closed figure") + start;
    &dom[start..end]
}

/// `ffsr demo --scenario` of a scenario that is not the paper's (examples/smallsat-arc.toml:
/// a 150 kg base, an arc path, a 20 °/s limit) renders a report that fits it: no paper notes
/// or figure references, figure titles that name their method, captions that say what each
/// plan did (against its summary.json), min κ of the tracking (against trajectory.csv), the
/// rate limit echoed as written.
#[test]
fn a_user_scenario_report_fits_the_scenario_in_chromium() {
    let Some(chrome) = chromium() else {
        if std::env::var_os("FFSR_REQUIRE_CHROMIUM").is_some() {
            panic!("chromium is required (FFSR_REQUIRE_CHROMIUM is set) but none was found");
        }
        let _ = writeln!(std::io::stderr(), "browser: skipped: no chromium");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let scenario = super::common::example("smallsat-arc.toml");
    let run = Command::new(env!("CARGO_BIN_EXE_ffsr"))
        .args(["demo", "--scenario", &scenario, "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(run.status.success(), "demo failed: {}", String::from_utf8_lossy(&run.stderr));
    let url = format!("file://{}", out.join("index.html").display());
    let profile = tempfile::tempdir().unwrap();
    let dom = headless(&chrome, profile.path(), &["--dump-dom".into()], &url);
    assert!(dom.status.success(), "chromium: {}", String::from_utf8_lossy(&dom.stderr));
    let dom = String::from_utf8_lossy(&dom.stdout).into_owned();
    assert!(dom.contains("id=\"methods\""), "no comparison table");

    // No paper-specific text.
    assert!(!dom.contains("7.18, 7.99"), "the paper's reconfiguration durations note");
    assert!(!dom.contains("(cf. Fig."), "a reference to the paper's figures");
    // The rate limit as written, in the scenario table and the rates figure.
    assert!(dom.contains("20 °/s"), "the joint-rate limit as written");
    assert!(!dom.contains("19.99999"), "a limit echoed through radians");

    // Figure titles name their method (the SVG text of each method's κ figure).
    for (method, title) in [
        ("qsm", "— quasi-self-motion\n"),
        ("lookahead", "— quasi-self-motion with look-ahead\n"),
        ("timescale", "— time scaling of the path"),
        ("fixedbase", "— RMRC with the fixed-base Jacobian"),
        ("dls", "— robust pseudo-inverse (DLS)"),
    ] {
        let fig = figure_of(&dom, &format!("{method}-kappa"));
        assert!(fig.contains(title), "{method}: title without {title:?}");
    }
    assert!(!figure_of(&dom, "timescale-kappa").contains("quasi-self-motion"));

    // Captions say what the plan did: a reconfiguration before the motion only where the
    // summary has one.
    for method in ["qsm", "lookahead"] {
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(method).join("summary.json")).unwrap(),
        )
        .unwrap();
        let before = !summary["preparatory_reconfiguration"].is_null();
        let caption = figure_of(&dom, &format!("{method}-kappa"));
        assert_eq!(caption.contains("before the motion"), before, "{method}: {caption}");
        if method == "lookahead" {
            let feasible = figure_of(&dom, "feasible");
            let says = feasible.contains("lookahead reconfigures once before the motion");
            assert_eq!(says, before, "the feasible-start caption against the summary");
        }
        let pauses = summary["pauses"].as_u64().unwrap();
        let said =
            if pauses == 1 { "1 pause during".to_string() } else { format!("{pauses} pauses") };
        assert!(caption.contains(&said), "{method}: {said:?} not in the caption");
        // The table's min κ is the tracking minimum, from the trajectory's track rows; the
        // reconfiguration minimum is apart.
        let csv = super::common::Csv::trajectory(&out.join(method));
        let (mut track, mut reconf) = (f64::INFINITY, f64::INFINITY);
        for row in 0..csv.rows.len() {
            let k = csv.num(row, "kappa");
            if csv.phase(row) == "track" { track = track.min(k) } else { reconf = reconf.min(k) }
        }
        let start = dom.find(&format!("data-method=\"{method}\"")).unwrap();
        let row = &dom[start..start + dom[start..].find("</tr>").unwrap()];
        assert!(row.contains(&format!("{track:.4}<br>")), "{method}: min κ {track:.4} in {row}");
        assert!(row.contains(&format!("reconfiguring {reconf:.4}")), "{method}: {row}");
        assert!(reconf < track, "the reconfiguration passes lower κ here");
    }
}
