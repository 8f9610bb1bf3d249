//! `ffsr tradeoff`: how long the scenario's first reconfiguration takes against how far the
//! end-effector may leave its trigger pose, from unbounded down to the smallest bound a loop
//! meets ([`ffsr::planner::tradeoff::excursion_tradeoff`]).

use crate::Format;
use anyhow::Result;
use clap::Args;
use ffsr::planner::tradeoff::{
    TRADEOFF_POINTS_RANGE, TRADEOFF_REFINE_RANGE, Tradeoff, TradeoffOptions, TradeoffPoint,
    excursion_tradeoff,
};
use ffsr_io::args::TypedInt;
use serde_json::{Value, json};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct TradeoffArgs {
    /// Scenario file (TOML) or a built-in name (paper, paper-smooth) [default: paper]
    #[arg(long, value_name = "FILE|paper|paper-smooth")]
    pub scenario: Option<String>,
    /// Output folder for tradeoff.csv and tradeoff.png/.svg
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Most bounds below the unbounded excursion, each `--ratio` of the last, in [2, 40]
    #[arg(long, default_value = "12", allow_negative_numbers = true, value_name = "N")]
    pub points: TypedInt,
    /// Ratio of consecutive bounds, in (0, 1)
    #[arg(long, default_value_t = 0.75, allow_negative_numbers = true, value_name = "R")]
    pub ratio: f64,
    /// Bisection steps between the last bound met and the first missed, in [0, 8]
    #[arg(long, default_value = "2", allow_negative_numbers = true, value_name = "N")]
    pub refine: TypedInt,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

pub fn run(args: &TradeoffArgs) -> Result<()> {
    // The work-sizing options first, with the flags' names (the library names its fields).
    let range = |(lo, hi): (usize, usize)| (lo as u64, hi as u64);
    let points = args.points.within(range(TRADEOFF_POINTS_RANGE), "--points")? as usize;
    let refine = args.refine.within(range(TRADEOFF_REFINE_RANGE), "--refine")? as usize;
    if !(args.ratio > 0.0 && args.ratio < 1.0) {
        anyhow::bail!("--ratio must be in (0, 1), got {}", args.ratio);
    }
    let label = args.scenario.clone().unwrap_or_else(|| "paper".into());
    let scenario = crate::scope::planar_scenario(
        "tradeoff",
        args.scenario.as_deref(),
        "`ffsr plan --scenario FILE` to plan its path",
    )?;
    scenario.robot.require_three_links()?;
    let set = ffsr_io::output::OutputSet::new(&args.out, "--out")?;
    let opts = TradeoffOptions { points, ratio: args.ratio, refine };
    let t = excursion_tradeoff(&scenario, &opts)?;
    let rows = sorted(&t);
    let dir = set.path();
    let csv = dir.join("tradeoff.csv");
    ffsr_io::output::write_atomic(&csv, tradeoff_csv(&rows).as_bytes())?;
    ffsr_io::render::tradeoff::render(&label, &t, &rows)?.write(dir)?;
    let files: Vec<PathBuf> = ["tradeoff.csv", "tradeoff.png", "tradeoff.svg"]
        .iter()
        .map(|f| set.final_path(&dir.join(f)))
        .collect();
    set.commit()?;
    let names: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
    let o = match args.format {
        Format::Json => ffsr_io::output::json_text(&summary_json(&label, &t, &rows, &names)),
        Format::Text => summary_text(&label, &t, &rows, &names),
    };
    ffsr_io::output::emit(&o)
}

/// The points ordered by decreasing bound, the unbounded one first.
fn sorted(t: &Tradeoff) -> Vec<&TradeoffPoint> {
    let size = |p: &TradeoffPoint| p.bound.position.or(p.bound.attitude).unwrap_or(f64::INFINITY);
    let mut rows: Vec<&TradeoffPoint> = t.points.iter().collect();
    rows.sort_by(|a, b| size(b).total_cmp(&size(a)));
    rows
}

fn cell(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| v.to_string())
}

/// `bound_m,bound_deg,met,duration_s,excursion_m,excursion_deg,pieces`: one bound a row,
/// decreasing, the unbounded one first (empty bound cells); a bound no loop meets has empty
/// result cells. Shortest round-trip digits.
pub fn tradeoff_csv(rows: &[&TradeoffPoint]) -> String {
    let mut out =
        String::from("bound_m,bound_deg,met,duration_s,excursion_m,excursion_deg,pieces\n");
    for p in rows {
        let f = p.found.as_ref();
        out.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            cell(p.bound.position),
            cell(p.bound.attitude.map(f64::to_degrees)),
            f.is_some(),
            cell(f.map(|f| f.duration)),
            cell(f.map(|f| f.excursion.position)),
            cell(f.map(|f| f.excursion.attitude.to_degrees())),
            f.map_or(String::new(), |f| f.pieces.to_string()),
        ));
    }
    out
}

fn point_json(p: &TradeoffPoint) -> Value {
    let f = p.found.as_ref();
    json!({
        "bound_m": p.bound.position,
        "bound_deg": p.bound.attitude.map(f64::to_degrees),
        "met": f.is_some(),
        "duration_s": f.map(|f| f.duration),
        "excursion_m": f.map(|f| f.excursion.position),
        "excursion_deg": f.map(|f| f.excursion.attitude.to_degrees()),
        "pieces": f.map(|f| f.pieces),
    })
}

fn summary_json(label: &str, t: &Tradeoff, rows: &[&TradeoffPoint], files: &[String]) -> Value {
    json!({
        "scenario": label,
        "reconfiguration": {
            "t_start": t.first.t_start,
            "tau": t.first.tau,
            "trigger": t.first.trigger.name(),
            "target_rank": t.first.target_rank,
            "start": ffsr_io::output::state_json(&t.first.start),
            "end": ffsr_io::output::state_json(&t.first.end),
        },
        "unbounded": point_json(&t.points[0]),
        "smallest_met": point_json(t.smallest_met()),
        "all_met": rows.iter().all(|p| p.found.is_some()),
        "points": rows.iter().map(|p| point_json(p)).collect::<Vec<_>>(),
        "files": files,
    })
}

fn summary_text(label: &str, t: &Tradeoff, rows: &[&TradeoffPoint], files: &[String]) -> String {
    let mut o = String::new();
    outln!(
        o,
        "{label}: first reconfiguration at t = {:.3} s (τ = {:.3} s, trigger {})",
        t.first.t_start,
        t.first.tau,
        t.first.trigger.name()
    );
    outln!(
        o,
        "{:>10} {:>10} {:>12} {:>13} {:>13} {:>7}",
        "bound m",
        "bound °",
        "duration s",
        "excursion m",
        "excursion °",
        "loops"
    );
    let show = |v: Option<f64>, d: usize| v.map_or("–".to_string(), |v| format!("{v:.d$}"));
    for p in rows {
        let f = p.found.as_ref();
        outln!(
            o,
            "{:>10} {:>10} {:>12} {:>13} {:>13} {:>7}",
            p.bound.position.map_or("none".into(), |v| format!("{v:.3}")),
            p.bound.attitude.map_or("none".into(), |v| format!("{:.2}", v.to_degrees())),
            f.map_or("not met".into(), |f| format!("{:.3}", f.duration)),
            show(f.map(|f| f.excursion.position), 3),
            show(f.map(|f| f.excursion.attitude.to_degrees()), 2),
            f.map_or("–".into(), |f| f.pieces.to_string())
        );
    }
    let s = t.smallest_met();
    outln!(
        o,
        "smallest bound met: {} m, {}° in {} s{}",
        show(s.bound.position, 3),
        show(s.bound.attitude.map(f64::to_degrees), 2),
        show(s.found.as_ref().map(|f| f.duration), 3),
        if rows.iter().all(|p| p.found.is_some()) {
            " (every bound tried was met: more --points go lower)"
        } else {
            ""
        }
    );
    outln!(o, "wrote {}", files.join(", "));
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use ffsr::planner::tradeoff::TradeoffFound;
    use ffsr::reconfigure::{Excursion, ExcursionBound};

    #[test]
    fn csv_rows_and_empty_cells() {
        let free = TradeoffPoint {
            bound: ExcursionBound::default(),
            found: Some(TradeoffFound {
                duration: 3.0,
                excursion: Excursion { position: 5.0, attitude: 0.5 },
                pieces: 1,
            }),
        };
        let missed = TradeoffPoint {
            bound: ExcursionBound { position: Some(0.25), attitude: Some(0.05) },
            found: None,
        };
        let text = tradeoff_csv(&[&free, &missed]);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "bound_m,bound_deg,met,duration_s,excursion_m,excursion_deg,pieces");
        assert_eq!(lines[1], format!(",,true,3,5,{},1", 0.5f64.to_degrees()));
        assert_eq!(lines[2], format!("0.25,{},false,,,,", 0.05f64.to_degrees()));
    }
}
