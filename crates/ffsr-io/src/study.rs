//! The study of the planners on random planar three-link cases (`ffsr study`, `ffsr.study`) —
//! the project's own benchmark of the methods — and its files.
//!
//! The cases come from [`ffsr::study`] (a pure function of the seed); [`run_study`] runs them
//! in parallel on a local thread pool, and [`write_outputs`] writes `DIR/cases.csv` (one row per case and method),
//! `DIR/cases/NNNN.toml` (each case as a replayable scenario file), `DIR/summary.json` and the
//! self-contained report `DIR/index.html` with its figures. Every output is a function of the
//! [`StudySpec`] only (seed, case count, methods): the same arguments give the same bytes for
//! any `--threads`.
//!
//! # Shards
//! `--shard K/M` runs only the cases `i` with `i mod M = K` (`0 ≤ K < M`, so a Slurm array
//! `--array=0-(M-1)` passes its task id as `K`). A shard folder is a study of its own cases
//! plus `shard.json` ([`shard`]): the spec, the shard, the ffsr version and every result in
//! exact form. `ffsr study merge DIR… --out DIR` checks that the shards belong together and
//! are complete, and writes the whole study: every file byte-identical to the unsharded run's.

use crate::output::{ensure_dir, json_text, write_atomic};
use anyhow::{Context, Result, anyhow, bail};
use ffsr::path::Interpolation;
use ffsr::study::{Aim, Case, Family, MethodSummary, Outcome, Quantiles, THRESHOLD};
use rayon::prelude::*;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::Path;

pub mod family;
pub mod figures;
mod page;
pub mod shard;

pub use shard::Shard;

/// What defines a study: every output is a function of it alone (plus, for a shard, the
/// shard). Shards merge only when their specs are equal ([`StudySpec::json`]).
#[derive(Debug, Clone, PartialEq)]
pub struct StudySpec {
    /// Seed of the case generator.
    pub seed: u64,
    /// Number of cases of the whole study.
    pub cases: usize,
    /// The methods, in order.
    pub methods: Vec<&'static str>,
    /// The family of cases (robot and path ranges; the default is the random study).
    pub family: Family,
}

impl StudySpec {
    /// The spec as the JSON object that shard manifests hold and `merge` compares key by key
    /// (every input that changes a result belongs here).
    pub fn json(&self) -> Value {
        json!({
            "seed": self.seed,
            "cases": self.cases,
            "methods": self.methods,
            "threshold": THRESHOLD,
            "family": family_json(&self.family),
        })
    }
}

/// The family as JSON: the robot (its name and parameters, `null` for random robots) and the
/// generator's ranges.
pub fn family_json(f: &Family) -> Value {
    let robot = f.robot.as_ref().map(|r| {
        let b = r.base();
        json!({
            "name": r.name(),
            "base": [b.mass, b.inertia, b.joint_offset],
            "links": r.links().iter().map(|l| [l.mass, l.inertia, l.length, l.com]).collect::<Vec<_>>(),
            "joint_ranges_deg": r
                .joint_ranges()
                .iter()
                .map(|j| j.map(|j| [j.min.to_degrees(), j.max.to_degrees()]))
                .collect::<Vec<_>>(),
        })
    });
    json!({
        "robot": robot,
        "joint_motion_deg": f.joint_motion_deg,
        "duration_s": [f.duration.0, f.duration.1],
    })
}

/// The family of [`family_json`] read back (a shard manifest's), checked.
pub fn family_from_json(v: &Value) -> Result<Family> {
    let num = |v: &Value, what: &str| v.as_f64().ok_or_else(|| anyhow!("'{what}' is not a number"));
    let robot = match &v["robot"] {
        Value::Null => None,
        r => {
            let list = |v: &Value, what: &str| -> Result<Vec<f64>> {
                v.as_array()
                    .ok_or_else(|| anyhow!("'{what}' is not a list"))?
                    .iter()
                    .map(|x| num(x, what))
                    .collect()
            };
            let b = list(&r["base"], "robot.base")?;
            if b.len() != 3 {
                bail!("'robot.base' needs 3 numbers");
            }
            let links = r["links"]
                .as_array()
                .ok_or_else(|| anyhow!("'robot.links' is not a list"))?
                .iter()
                .map(|l| {
                    let l = list(l, "robot.links")?;
                    if l.len() != 4 {
                        bail!("a link of 'robot.links' needs 4 numbers");
                    }
                    Ok(ffsr::Link { mass: l[0], inertia: l[1], length: l[2], com: l[3] })
                })
                .collect::<Result<Vec<_>>>()?;
            let base = ffsr::Base { mass: b[0], inertia: b[1], joint_offset: b[2] };
            let name = r["name"].as_str().map(str::to_string);
            let ranges = r["joint_ranges_deg"]
                .as_array()
                .ok_or_else(|| anyhow!("'robot.joint_ranges_deg' is not a list"))?
                .iter()
                .map(|j| match j {
                    Value::Null => Ok(None),
                    j => {
                        let j = list(j, "robot.joint_ranges_deg")?;
                        if j.len() != 2 {
                            bail!("a joint range needs 2 numbers");
                        }
                        Ok(Some(ffsr::model::JointRange {
                            min: j[0].to_radians(),
                            max: j[1].to_radians(),
                        }))
                    }
                })
                .collect::<Result<Vec<_>>>()?;
            Some(ffsr::Robot::new(name, base, links)?.with_joint_ranges(ranges)?)
        }
    };
    let d = v["duration_s"].as_array().ok_or_else(|| anyhow!("'duration_s' is not a list"))?;
    if d.len() != 2 {
        bail!("'duration_s' needs 2 numbers");
    }
    let family = Family {
        robot,
        joint_motion_deg: num(&v["joint_motion_deg"], "joint_motion_deg")?,
        duration: (num(&d[0], "duration_s")?, num(&d[1], "duration_s")?),
    };
    family.validate()?;
    Ok(family)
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

/// One case with its outcome per method (in the order of the methods): plain data, so it can
/// be written to a shard manifest or sent from a worker process and read back unchanged
/// (the CLI's shard manifests, the Python package's workers).
#[derive(Debug, Clone, PartialEq)]
pub struct CaseResult {
    /// Index of the case in its study.
    pub index: usize,
    /// [`Case::aim`].
    pub aim: Aim,
    /// [`Case::shape`].
    pub shape: &'static str,
    /// Duration of the desired path, s.
    pub path_duration: f64,
    /// The case as a scenario file (`cases/NNNN.toml`, [`case_toml`]).
    pub scenario: String,
    /// One outcome per method.
    pub outcomes: Vec<Outcome>,
}

/// Case `index` of the study `seed`, planned with each of `methods`: the unit of work of a
/// study, the same wherever it runs (a thread here, a shard, a worker of a Python executor).
pub fn run_case(seed: u64, index: usize, methods: &[&'static str]) -> Result<CaseResult> {
    run_case_in(seed, index, methods, &Family::default())
}

/// [`run_case`] for a case of `family` ([`ffsr::study::generate_case_in`]).
pub fn run_case_in(
    seed: u64,
    index: usize,
    methods: &[&'static str],
    family: &Family,
) -> Result<CaseResult> {
    let case = ffsr::study::generate_case_in(seed, index, family)?;
    let outcomes =
        methods.iter().map(|m| ffsr::study::run_case(&case, m)).collect::<Result<Vec<_>, _>>()?;
    Ok(CaseResult {
        index,
        aim: case.aim(),
        shape: case.shape(),
        path_duration: case.path().duration(),
        scenario: case_toml(seed, &case),
        outcomes,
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
    for (l, range) in r.links().iter().zip(r.joint_ranges()) {
        let _ = writeln!(
            s,
            "[[robot.link]]\nmass = {}\ninertia = {}\nlength = {}\ncom = {}",
            f(l.mass),
            f(l.inertia),
            f(l.length),
            f(l.com)
        );
        // A user's robot (`--robot`) keeps its joint ranges in the replay.
        if let Some(j) = range {
            let (lo, hi) =
                (ffsr::angle::degrees_as_written(j.min), ffsr::angle::degrees_as_written(j.max));
            let _ = writeln!(s, "angle_range_deg = [{}, {}]", f(lo), f(hi));
        }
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
        Interpolation::Hermite => "hermite",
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

/// Runs the cases of `spec` (those of `shard` only, when given) on a local pool of `threads`
/// workers (all cores when `None`), in case order; `tick` is called once per finished case,
/// from the workers. The sizes are checked first ([`check_study_size`]).
pub fn run_study(
    spec: &StudySpec,
    shard: Option<Shard>,
    threads: Option<usize>,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<CaseResult>> {
    check_study_size(spec.cases, threads, ("cases", "threads"))?;
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        pool = pool.num_threads(t);
    }
    let pool = pool.build().context("cannot start the worker threads")?;
    let indices: Vec<usize> = match shard {
        Some(s) => s.cases(spec.cases).collect(),
        None => (0..spec.cases).collect(),
    };
    pool.install(|| {
        indices
            .into_par_iter()
            .map(|i| {
                let r = run_case_in(spec.seed, i, &spec.methods, &spec.family)?;
                tick();
                Ok(r)
            })
            .collect()
    })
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
                r.index.to_string(),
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
                r.aim.name().to_string(),
                r.shape.to_string(),
                f(r.path_duration),
                m.limit_violations.to_string(),
            ];
            out.push_str(&cells.join(","));
            out.push('\n');
        }
    }
    out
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

/// `DIR/summary.json` of `results` (the whole study, or the cases of `shard`).
pub fn summary_json(spec: &StudySpec, shard: Option<Shard>, results: &[CaseResult]) -> Value {
    let (seed, methods) = (spec.seed, &spec.methods[..]);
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
    let count = |p: &dyn Fn(&CaseResult) -> bool| results.iter().filter(|r| p(r)).count();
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
    let mut out = json!({
        "seed": seed,
        "cases": results.len(),
        "methods": methods,
        "threshold": THRESHOLD,
        "family": family_json(&spec.family),
        "none_below_threshold": none_below(results, methods)
            .map(|(n, fr)| json!({ "cases": n, "fraction": fr })),
        "generator": {
            "aim_singular": count(&|c| c.aim == Aim::Singular),
            "aim_free": count(&|c| c.aim == Aim::Free),
            "line": count(&|c| c.shape == "line"),
            "waypoints": count(&|c| c.shape == "waypoints"),
        },
        "quantiles_over": "completed cases",
        "results": per,
        "versus_qsm": versus,
        "files": files(shard.is_some()),
    });
    if let Some(sh) = shard {
        out["shard"] = json!({ "index": sh.index, "count": sh.count, "of_cases": spec.cases });
    }
    out
}

/// The files of a study folder (a shard's adds [`shard::MANIFEST`]).
fn files(sharded: bool) -> Vec<String> {
    let mut v: Vec<String> =
        ["cases.csv", "cases/NNNN.toml", "summary.json", "index.html"].map(String::from).into();
    for stem in figures::STEMS {
        v.push(format!("{stem}.png"));
        v.push(format!("{stem}.svg"));
    }
    if sharded {
        v.push(shard::MANIFEST.to_string());
    }
    v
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

/// A table cell of a number at `digits` decimals, `–` for none.
pub fn cell_num(v: Option<f64>, digits: usize) -> String {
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

/// Writes every output of the study into `dir` (an [`crate::output::OutputSet`]'s folder):
/// those of the whole study, or of the cases of `shard` with its manifest. Returns the
/// summary.
pub fn write_outputs(
    dir: &Path,
    spec: &StudySpec,
    shard: Option<Shard>,
    results: &[CaseResult],
) -> Result<Value> {
    ensure_dir(dir)?;
    let cases_dir = dir.join("cases");
    ensure_dir(&cases_dir)?;
    for r in results {
        write_atomic(&cases_dir.join(case_file_name(r.index)), r.scenario.as_bytes())?;
    }
    write_atomic(&dir.join("cases.csv"), cases_csv(results).as_bytes())?;
    let figures = figures::render(results, &spec.methods)?;
    crate::render::write_all(&figures, dir)?;
    let html = page::index_html(spec, shard, results, &figures);
    write_atomic(&dir.join("index.html"), html.as_bytes())?;
    if let Some(sh) = shard {
        let manifest = shard::manifest_json(spec, sh, results);
        write_atomic(&dir.join(shard::MANIFEST), json_text(&manifest).as_bytes())?;
    }
    let summary = summary_json(spec, shard, results);
    write_atomic(&dir.join("summary.json"), json_text(&summary).as_bytes())?;
    Ok(summary)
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
