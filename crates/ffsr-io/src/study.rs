//! The files of a study of random planar cases (`ffsr study`, `ffsr.study`): each case as a
//! scenario file (`cases/NNNN.toml`) and a case with its outcomes ([`CaseResult`]), which the
//! CLI's shard manifests, its `cases.csv` and `summary.json` and its figures are written from.

use anyhow::Result;
use ffsr::path::Interpolation;
use ffsr::study::{Aim, Case, MethodSummary, Outcome};
use std::fmt::Write as _;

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
    let case = ffsr::study::generate_case(seed, index);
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
pub fn f(v: f64) -> String {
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
