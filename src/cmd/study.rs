//! `ffsr study`: the planners on random cases — the project's own benchmark of the methods.
//!
//! The cases come from [`ffsr::study`] (a pure function of the seed); this command runs them in
//! parallel on a local thread pool, and writes `DIR/cases.csv` (one row per case and method),
//! `DIR/cases/NNNN.toml` (each case as a replayable scenario file), `DIR/summary.json` and the
//! self-contained page `DIR/index.html`. Every output is a function of the seed, the case count
//! and the methods only: the same arguments give the same bytes for any `--threads`.

use crate::Format;
use crate::args::TypedInt;
use crate::output::{ensure_dir, json_text, write_atomic};
use crate::report::esc;
use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use ffsr::path::Interpolation;
use ffsr::planner::StopClass;
use ffsr::study::{Case, MethodSummary, Outcome, Quantiles, THRESHOLD};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Args)]
pub struct StudyArgs {
    /// Number of random cases, in [1, 10000]
    #[arg(long, default_value = "100", allow_negative_numbers = true, value_name = "N")]
    pub cases: TypedInt,
    /// Seed of the case generator, in [0, 2^64 − 1] (same seed ⇒ same cases and
    /// byte-identical outputs)
    #[arg(long, default_value = "1", allow_negative_numbers = true, value_name = "S")]
    pub seed: TypedInt,
    /// Methods to run, comma-separated, from none, dls, qsm, lookahead, timescale, fixedbase
    #[arg(long, default_value = "none,dls,qsm", value_name = "LIST")]
    pub methods: String,
    /// Worker threads, in [1, 256] [default: all cores]
    #[arg(long, allow_negative_numbers = true, value_name = "T")]
    pub threads: Option<TypedInt>,
    /// Output folder
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// `none,dls,qsm` → the method names, each once, in the order given.
pub fn parse_methods(text: &str) -> Result<Vec<&'static str>> {
    let mut out: Vec<&'static str> = Vec::new();
    for part in text.split(',').map(str::trim) {
        let name = ffsr::planner::Method::NAMES.iter().find(|n| **n == part).ok_or_else(|| {
            anyhow!(
                "--methods: unknown method '{part}' (expected {})",
                ffsr::planner::Method::NAMES.join(", ")
            )
        })?;
        if out.contains(name) {
            bail!("--methods: '{part}' is listed twice");
        }
        out.push(name);
    }
    Ok(out)
}

/// One case with its outcome per method (in the order of the methods).
pub struct CaseResult {
    pub case: Case,
    pub outcomes: Vec<Outcome>,
}

/// Accepted number of cases of a study (the work budget: about 0.4 s of one core per case for
/// none, dls and qsm; `DIR/cases/NNNN.toml` has four digits).
pub const STUDY_CASES_RANGE: (usize, usize) = (1, 10_000);
/// Accepted number of worker threads of a study (each has its own stack and planner state).
pub const STUDY_THREADS_RANGE: (usize, usize) = (1, 256);

/// Errors unless `cases` and `threads` are within [`STUDY_CASES_RANGE`] and
/// [`STUDY_THREADS_RANGE`] (`flags` name them in messages, `(cases, threads)`).
pub fn check_study_size(cases: usize, threads: Option<usize>, flags: (&str, &str)) -> Result<()> {
    let check = |v: usize, (lo, hi): (usize, usize), flag: &str| {
        if !(lo..=hi).contains(&v) {
            bail!("{flag} must be in [{lo}, {hi}], got {v}");
        }
        Ok(())
    };
    check(cases, STUDY_CASES_RANGE, flags.0)?;
    if let Some(t) = threads {
        check(t, STUDY_THREADS_RANGE, flags.1)?;
    }
    Ok(())
}

/// Runs the study on a local pool of `threads` workers (all cores when `None`); `tick` is
/// called once per finished case, from the workers. The sizes are checked first
/// ([`check_study_size`]).
pub fn run_study(
    seed: u64,
    cases: usize,
    methods: &[&'static str],
    threads: Option<usize>,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<CaseResult>> {
    check_study_size(cases, threads, ("cases", "threads"))?;
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        pool = pool.num_threads(t);
    }
    let pool = pool.build().context("cannot start the worker threads")?;
    pool.install(|| {
        (0..cases)
            .into_par_iter()
            .map(|i| {
                let case = ffsr::study::generate_case(seed, i);
                let outcomes = methods
                    .iter()
                    .map(|m| ffsr::study::run_case(&case, m))
                    .collect::<Result<Vec<_>, _>>()?;
                tick();
                Ok(CaseResult { case, outcomes })
            })
            .collect()
    })
}

/// File name of case `i` in `DIR/cases/`.
pub fn case_file_name(i: usize) -> String {
    format!("{i:04}.toml")
}

/// A float for TOML and CSV: Rust's shortest round-trip form (`{:?}`, always with a `.` or an
/// exponent, so TOML reads it back as the same float).
fn f(v: f64) -> String {
    format!("{v:?}")
}

/// The case as a scenario file: robot inline, initial state, waypoint path, method `qsm`
/// (`ffsr plan --scenario FILE --method none|dls` replays the other methods, which take the
/// paper's parameters just like the study). Parsing it gives back the case's scenario exactly.
pub fn case_toml(seed: u64, case: &Case) -> String {
    let mut s = String::new();
    let r = case.robot();
    let _ = writeln!(
        s,
        "# ffsr study, seed {seed}, case {}: {} path, aimed {}.\n\
         # Replay: ffsr plan --scenario {} [--method none|dls|qsm] --out DIR",
        case.index(),
        case.shape(),
        case.aim().name(),
        case_file_name(case.index())
    );
    let b = r.base();
    let _ = writeln!(
        s,
        "\n[robot]\nname = \"{}\"\n[robot.base]\nmass = {}\ninertia = {}\njoint_offset = {}",
        r.name().unwrap_or(""),
        f(b.mass),
        f(b.inertia),
        f(b.joint_offset)
    );
    for l in r.links() {
        let _ = writeln!(
            s,
            "[[robot.link]]\nmass = {}\ninertia = {}\nlength = {}\ncom = {}",
            f(l.mass),
            f(l.inertia),
            f(l.length),
            f(l.com)
        );
    }
    let j = case.joints_deg();
    let _ = writeln!(
        s,
        "\n[initial]\nbase_attitude_deg = {}\njoints_deg = [{}, {}, {}]",
        f(case.base_attitude_deg()),
        f(j[0]),
        f(j[1]),
        f(j[2])
    );
    let interp = match case.interpolation() {
        Interpolation::Linear => "linear",
        Interpolation::Cubic => "cubic",
    };
    let _ = writeln!(s, "\n[path]\ninterpolation = \"{interp}\"\nwaypoints = [");
    for w in case.waypoints() {
        let _ = writeln!(
            s,
            "  {{ t = {}, attitude_deg = {}, x = {}, y = {} }},",
            f(w.t),
            f(w.attitude_deg),
            f(w.x),
            f(w.y)
        );
    }
    s.push_str("]\n\n[method]\nname = \"qsm\"\n");
    s
}

/// The columns of `cases.csv`.
pub const CSV_COLUMNS: [&str; 18] = [
    "case",
    "method",
    "completed",
    "stop_class",
    "stop_reason",
    "went_below_threshold",
    "min_tracking_kappa",
    "max_tracking_error_m",
    "max_tracking_error_deg",
    "reconfigurations",
    "pauses",
    "added_time",
    "total_time",
    "max_joint_rate_deg_s",
    "aim",
    "shape",
    "path_duration",
    "limit_violations",
];

/// A CSV field: quoted (with doubled quotes) when it holds a comma, quote or line break.
fn csv_text(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// One row per case and method; floats in full precision. The numbers of a stopped plan are
/// those of the part it planned.
pub fn cases_csv(results: &[CaseResult]) -> String {
    let mut out = CSV_COLUMNS.join(",");
    out.push('\n');
    for r in results {
        for o in &r.outcomes {
            let m = &o.metrics;
            let cells = [
                r.case.index().to_string(),
                o.method.to_string(),
                o.completed.to_string(),
                o.stop_class().map(|c| c.name()).unwrap_or("").to_string(),
                csv_text(&o.stop_reason().unwrap_or_default()),
                m.went_below_threshold.to_string(),
                f(m.min_tracking_kappa),
                f(m.max_tracking_error_position),
                f(m.max_tracking_error_attitude.to_degrees()),
                m.reconfigurations.to_string(),
                m.pauses.to_string(),
                f(m.added_time),
                f(m.total_time),
                f(m.max_joint_rate.to_degrees()),
                r.case.aim().name().to_string(),
                r.case.shape().to_string(),
                f(r.case.path().duration()),
                m.limit_violations.to_string(),
            ];
            out.push_str(&cells.join(","));
            out.push('\n');
        }
    }
    out
}

/// The summaries per method, in the order of the methods.
pub fn summaries(results: &[CaseResult], methods: &[&'static str]) -> Vec<MethodSummary> {
    methods
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let outs: Vec<&Outcome> = results.iter().map(|r| &r.outcomes[k]).collect();
            ffsr::study::summarize(m, &outs)
        })
        .collect()
}

fn quantiles_json(q: Option<Quantiles>, scale: f64) -> Value {
    match q {
        Some(q) => json!({ "median": q.median * scale, "p95": q.p95 * scale }),
        None => Value::Null,
    }
}

/// Cases in which plain RMRC (`none`) went below κ0: `(count, fraction)`, when `none` ran.
pub fn none_below(results: &[CaseResult], methods: &[&str]) -> Option<(usize, f64)> {
    let k = methods.iter().position(|m| *m == "none")?;
    let n = results.iter().filter(|r| r.outcomes[k].metrics.went_below_threshold).count();
    Some((n, if results.is_empty() { 0.0 } else { n as f64 / results.len() as f64 }))
}

/// `DIR/summary.json`.
pub fn summary_json(seed: u64, results: &[CaseResult], methods: &[&'static str]) -> Value {
    let sums = summaries(results, methods);
    let mut per = serde_json::Map::new();
    for s in &sums {
        let classes: serde_json::Map<String, Value> =
            s.stop_classes.iter().map(|(c, n)| (c.name().to_string(), json!(n))).collect();
        per.insert(
            s.method.clone(),
            json!({
                "cases": s.cases,
                "completed": s.completed,
                "completion_rate": s.completion_rate,
                "stop_classes": classes,
                "went_below_threshold": s.went_below_threshold,
                "paused_cases": s.paused,
                "pauses": s.pauses,
                "added_time": quantiles_json(s.added_time, 1.0),
                "max_tracking_error_m": quantiles_json(s.tracking_error_position, 1.0),
                "max_tracking_error_deg": quantiles_json(s.tracking_error_attitude, 1f64.to_degrees()),
            }),
        );
    }
    let count = |p: &dyn Fn(&Case) -> bool| results.iter().filter(|r| p(&r.case)).count();
    let versus: serde_json::Map<String, Value> = versus_qsm(results, methods)
        .into_iter()
        .map(|(m, c)| {
            (
                m.to_string(),
                json!({
                    "cases": c.cases,
                    "more_pauses": c.more_pauses,
                    "qsm_paused": c.reference_paused,
                    "fewer_pauses_where_qsm_paused": c.fewer_pauses_where_reference_paused,
                    "both_completed": c.both_completed,
                    "total_time_not_longer": c.total_time_not_longer,
                    "only_this_completed": c.only_method_completed,
                    "only_qsm_completed": c.only_reference_completed,
                }),
            )
        })
        .collect();
    json!({
        "seed": seed,
        "cases": results.len(),
        "methods": methods,
        "threshold": THRESHOLD,
        "none_below_threshold": none_below(results, methods)
            .map(|(n, fr)| json!({ "cases": n, "fraction": fr })),
        "generator": {
            "aim_singular": count(&|c| c.aim() == ffsr::study::Aim::Singular),
            "aim_free": count(&|c| c.aim() == ffsr::study::Aim::Free),
            "line": count(&|c| c.shape() == "line"),
            "waypoints": count(&|c| c.shape() == "waypoints"),
        },
        "quantiles_over": "completed cases",
        "results": per,
        "versus_qsm": versus,
        "files": ["cases.csv", "cases/NNNN.toml", "summary.json", "index.html", "distributions.png", "distributions.svg"],
    })
}

/// Every other method against `qsm` ([`ffsr::study::compare`]), when `qsm` ran.
pub fn versus_qsm(
    results: &[CaseResult],
    methods: &[&'static str],
) -> Vec<(&'static str, ffsr::study::Comparison)> {
    let Some(q) = methods.iter().position(|m| *m == "qsm") else { return Vec::new() };
    let column = |k: usize| results.iter().map(|r| &r.outcomes[k]).collect::<Vec<_>>();
    let reference = column(q);
    methods
        .iter()
        .enumerate()
        .filter(|(k, _)| *k != q)
        .map(|(k, m)| (*m, ffsr::study::compare(&column(k), &reference)))
        .collect()
}

fn cell_num(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(v) if v.is_finite() => {
            if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e5) {
                format!("{v:.2e}")
            } else {
                format!("{v:.digits$}")
            }
        }
        _ => "–".into(),
    }
}

/// The page: summary table, distribution figure, one row per case. Self-contained.
pub fn index_html(
    seed: u64,
    results: &[CaseResult],
    methods: &[&'static str],
    figure_svg: &str,
) -> String {
    let sums = summaries(results, methods);
    let mut h = String::new();
    let font = crate::report::base64(dejavu::sans::regular());
    let title = format!("ffsr study — seed {seed}, {} cases", results.len());
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{t}</title>\n<style>{style}</style>\n</head>\n<body>\n<header><h1>{t}</h1>\
         <p>Random three-link free-floating robots, start states with κ ≥ 2κ0 and desired paths \
         inside the workspace (two thirds aimed through the singular surface), each planned with \
         {m}. κ0 = {THRESHOLD}. Every case is replayable: <code>ffsr plan --scenario \
         cases/NNNN.toml --method M</code>.</p></header>\n<main>\n",
        t = esc(&title),
        style = crate::report::STYLE.replace("FONT_DATA", &font),
        m = esc(&methods.join(", "))
    );
    h.push_str("<section id=\"summary\"><h2>Methods</h2><div class=\"scroll\"><table id=\"methods\"><thead><tr><th>method</th><th>cases</th><th>completed</th><th>completion</th>");
    for c in StopClass::ALL {
        let _ = write!(h, "<th>{}</th>", c.name());
    }
    h.push_str("<th>below κ0</th><th>paused cases</th><th>added time median / p95 (s)</th><th>max position error median / p95 (m)</th><th>max attitude error median / p95 (°)</th></tr></thead><tbody>");
    for s in &sums {
        let q = |q: Option<Quantiles>, scale: f64| {
            format!(
                "{} / {}",
                cell_num(q.map(|q| q.median * scale), 3),
                cell_num(q.map(|q| q.p95 * scale), 3)
            )
        };
        let _ = write!(
            h,
            "<tr class=\"method\" data-method=\"{m}\"><td><b>{m}</b></td><td>{}</td><td>{}</td><td>{:.1} %</td>",
            s.cases,
            s.completed,
            100.0 * s.completion_rate,
            m = esc(&s.method)
        );
        for (_, n) in &s.stop_classes {
            let _ = write!(h, "<td>{n}</td>");
        }
        let _ = write!(
            h,
            "<td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            s.went_below_threshold,
            s.paused,
            q(s.added_time, 1.0),
            q(s.tracking_error_position, 1.0),
            q(s.tracking_error_attitude, 1f64.to_degrees())
        );
    }
    h.push_str("</tbody></table></div><ul class=\"notes\">");
    if let Some((n, fr)) = none_below(results, methods) {
        let _ = write!(
            h,
            "<li>Plain RMRC (none) went below κ0 in {n} of {} cases ({:.1} %): the study tests \
             avoidance.</li>",
            results.len(),
            100.0 * fr
        );
    }
    for (m, c) in versus_qsm(results, methods) {
        if m != "lookahead" {
            continue;
        }
        let _ = write!(
            h,
            "<li>{m} against qsm: pauses more often in {} of {} cases, less often in {} of the {} \
             cases where qsm pauses; total time at most qsm's in {} of the {} cases both \
             completed (only {m} completed: {}, only qsm: {}).</li>",
            c.more_pauses,
            c.cases,
            c.fewer_pauses_where_reference_paused,
            c.reference_paused,
            c.total_time_not_longer,
            c.both_completed,
            c.only_method_completed,
            c.only_reference_completed,
            m = esc(m)
        );
    }
    h.push_str(
        "<li>Medians and 95th percentiles are over the completed cases of each method; tracking \
         errors over tracking phases (not reconfigurations). A pause is a reconfiguration during \
         tracking (τ &gt; 0); lookahead's preparatory one at τ = 0 is not.</li></ul></section>\n",
    );
    let _ = writeln!(
        h,
        "<section id=\"distributions\"><h2>Distributions</h2><figure>{}<figcaption><b>Outcomes and \
         distributions.</b> Stacked outcome counts per method; empirical distribution functions \
         of the added time, the largest tracking error and the smallest tracking κ (vertical \
         line: κ0).</figcaption></figure></section>",
        crate::report::inline_svg(figure_svg)
    );
    h.push_str("<section id=\"cases\"><h2>Cases</h2><div class=\"scroll\"><table id=\"case-table\"><thead><tr><th>case</th><th>path</th><th>duration (s)</th>");
    for m in methods {
        let _ = write!(
            h,
            "<th>{m}</th><th>{m} min κ</th><th>{m} max error (m)</th><th>{m} added (s)</th>"
        );
    }
    h.push_str("</tr></thead><tbody>");
    for r in results {
        let c = &r.case;
        let file = case_file_name(c.index());
        let _ = write!(
            h,
            "<tr><td><a href=\"cases/{file}\">{}</a></td><td>{} {}</td><td>{:.2}</td>",
            c.index(),
            c.shape(),
            c.aim().name(),
            c.path().duration()
        );
        for o in &r.outcomes {
            let (class, text) = match o.stop_class() {
                None => ("yes", "completed"),
                Some(c) => ("no", c.name()),
            };
            let reason = esc(&o.stop_reason().unwrap_or_default());
            let m = Some(o.metrics);
            let _ = write!(
                h,
                "<td class=\"{class}\" title=\"{reason}\">{text}</td><td>{}</td><td>{}</td><td>{}</td>",
                cell_num(m.map(|m| m.min_tracking_kappa), 4),
                cell_num(m.map(|m| m.max_tracking_error_position), 4),
                cell_num(m.map(|m| m.added_time), 2)
            );
        }
        h.push_str("</tr>");
    }
    h.push_str("</tbody></table></div></section>\n</main>\n</body>\n</html>\n");
    h
}

/// The text summary for people.
pub fn text_summary(
    seed: u64,
    results: &[CaseResult],
    methods: &[&'static str],
    dir: &Path,
    seconds: f64,
    threads: usize,
) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "study: seed {seed}, {} cases × {} in {seconds:.2} s on {threads} thread(s)",
        results.len(),
        methods.join(", ")
    );
    match none_below(results, methods) {
        Some((n, fr)) => {
            let _ = writeln!(
                out,
                "none went below κ0 = {THRESHOLD} in {n}/{} cases ({:.1} %)",
                results.len(),
                100.0 * fr
            );
        }
        None => {
            let _ = writeln!(out, "none was not run: its fraction below κ0 is not measured");
        }
    }
    let _ = writeln!(
        out,
        "{:<9} {:>9} {:>11}  {:<44} {:>7} {:>18} {:>22}",
        "method",
        "completed",
        "rate",
        "stop classes",
        "paused",
        "added time med/p95",
        "pos. error med/p95 (m)"
    );
    for s in summaries(results, methods) {
        let classes: Vec<String> = s
            .stop_classes
            .iter()
            .filter(|c| c.1 > 0)
            .map(|(c, n)| format!("{} {n}", c.name()))
            .collect();
        let q = |q: Option<Quantiles>| {
            format!("{} / {}", cell_num(q.map(|q| q.median), 3), cell_num(q.map(|q| q.p95), 3))
        };
        let _ = writeln!(
            out,
            "{:<9} {:>4}/{:<4} {:>10.1}%  {:<44} {:>7} {:>18} {:>22}",
            s.method,
            s.completed,
            s.cases,
            100.0 * s.completion_rate,
            if classes.is_empty() { "-".into() } else { classes.join(", ") },
            s.paused,
            q(s.added_time),
            q(s.tracking_error_position)
        );
    }
    for (m, c) in versus_qsm(results, methods) {
        if m != "lookahead" {
            continue;
        }
        let _ = writeln!(
            out,
            "{m} vs qsm: more pauses in {}/{} cases; fewer in {}/{} where qsm pauses; total time \
             ≤ qsm's in {}/{} both completed",
            c.more_pauses,
            c.cases,
            c.fewer_pauses_where_reference_paused,
            c.reference_paused,
            c.total_time_not_longer,
            c.both_completed
        );
    }
    let _ =
        writeln!(out, "wrote {}/{{cases.csv, cases/, summary.json, index.html}}", dir.display());
    out
}

/// Writes every output of the study into `dir` (an [`crate::output::OutputSet`]'s folder);
/// returns the summary.
pub fn write_outputs(
    dir: &Path,
    seed: u64,
    results: &[CaseResult],
    methods: &[&'static str],
) -> Result<Value> {
    ensure_dir(dir)?;
    let cases_dir = dir.join("cases");
    ensure_dir(&cases_dir)?;
    for r in results {
        write_atomic(
            &cases_dir.join(case_file_name(r.case.index())),
            case_toml(seed, &r.case).as_bytes(),
        )?;
    }
    write_atomic(&dir.join("cases.csv"), cases_csv(results).as_bytes())?;
    let fig = crate::render::study::render(results, methods)?;
    fig.write(dir)?;
    write_atomic(&dir.join("index.html"), index_html(seed, results, methods, &fig.svg).as_bytes())?;
    let summary = summary_json(seed, results, methods);
    write_atomic(&dir.join("summary.json"), json_text(&summary).as_bytes())?;
    Ok(summary)
}

pub fn run(args: &StudyArgs) -> Result<()> {
    let range = |(lo, hi): (usize, usize)| (lo as u64, hi as u64);
    let cases = args.cases.within(range(STUDY_CASES_RANGE), "--cases")? as usize;
    let seed = args.seed.within((0, u64::MAX), "--seed")?;
    let threads = match &args.threads {
        Some(t) => Some(t.within(range(STUDY_THREADS_RANGE), "--threads")? as usize),
        None => None,
    };
    let methods = parse_methods(&args.methods)?;
    // Checked before the study runs; the folder is swapped in whole once every file is
    // written (no stale case files of an earlier, larger study survive).
    let set = crate::output::OutputSet::new(&args.out, "--out")?;
    let started = Instant::now();
    let bar = if std::io::stdout().is_terminal() {
        let b = ProgressBar::new(cases as u64);
        if let Ok(style) = ProgressStyle::with_template(
            "study [{bar:30}] {pos}/{len} cases, {elapsed} (eta {eta})",
        ) {
            b.set_style(style.progress_chars("=> "));
        }
        b
    } else {
        ProgressBar::hidden()
    };
    let results = run_study(seed, cases, &methods, threads, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let summary = write_outputs(set.path(), seed, &results, &methods)?;
    set.commit()?;
    let threads = threads.unwrap_or_else(rayon::current_num_threads);
    let text = match args.format {
        Format::Json => json_text(&summary),
        Format::Text => text_summary(
            seed,
            &results,
            &methods,
            &args.out,
            started.elapsed().as_secs_f64(),
            threads,
        ),
    };
    crate::output::emit(&text)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn methods_parse() {
        assert_eq!(parse_methods("none,dls,qsm").unwrap(), vec!["none", "dls", "qsm"]);
        assert_eq!(parse_methods("qsm, none").unwrap(), vec!["qsm", "none"]);
        assert!(parse_methods("qsm,magic").unwrap_err().to_string().contains("'magic'"));
        assert!(parse_methods("qsm,qsm").unwrap_err().to_string().contains("twice"));
    }

    #[test]
    fn case_files_round_trip_exactly() {
        for i in 0..6 {
            let case = ffsr::study::generate_case(3, i);
            let text = case_toml(3, &case);
            let s = crate::scenario::parse_scenario(&text, Path::new(".")).unwrap();
            assert_eq!(s, case.scenario("qsm").unwrap(), "case {i}:\n{text}");
        }
    }

    #[test]
    fn csv_quotes_text() {
        assert_eq!(csv_text("a, b"), "\"a, b\"");
        assert_eq!(csv_text("say \"x\""), "\"say \"\"x\"\"\"");
        assert_eq!(csv_text("plain"), "plain");
    }
}
