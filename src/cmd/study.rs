//! `ffsr study`: the planners on random planar three-link cases — the project's own benchmark
//! of the methods — and `ffsr study merge` of shard folders. The study, its runner and its
//! files are [`ffsr_io::study`]'s; this module holds the command line, the progress bar and
//! the text summary.

use crate::Format;
use anyhow::{Result, anyhow, bail};
use clap::{Args, Subcommand};
use ffsr::study::{Family, Quantiles, THRESHOLD};
use ffsr_io::args::TypedInt;
use ffsr_io::output::json_text;
use ffsr_io::study::{
    CaseResult, STUDY_CASES_RANGE, STUDY_THREADS_RANGE, Shard, StudySpec, cell_num, none_below,
    parse_methods, run_study, shard, summaries, versus_qsm, write_outputs,
};
use indicatif::{ProgressBar, ProgressStyle};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub command: Option<StudyCommand>,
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
    /// Run only shard K of M: the cases i with i mod M = K (0 ≤ K < M ≤ N); merge the shard
    /// folders with `ffsr study merge`
    #[arg(long, value_name = "K/M", value_parser = shard::parse_shard)]
    pub shard: Option<Shard>,
    /// The user's robot (a three-link robot file or preset) for every case, instead of a
    /// random robot per case: how often does this robot need a reconfiguration on such paths
    #[arg(long, value_name = "FILE")]
    pub robot: Option<String>,
    /// The family of cases from a TOML file (robot, joint_motion_deg, duration_s: the three
    /// options above and below as a table); exclusive with those options
    #[arg(long, value_name = "FILE", conflicts_with_all = ["robot", "joint_motion_deg", "duration"])]
    pub family: Option<PathBuf>,
    /// Largest motion of each joint on a free path, ±degrees, in (10, 180]
    #[arg(long, default_value = "60", value_name = "DEG")]
    pub joint_motion_deg: f64,
    /// Path durations LO,HI, s: the shortest path drawn and the longest kept (2 ≤ LO < HI ≤ 60)
    #[arg(long, default_value = "2,15", value_name = "LO,HI")]
    pub duration: String,
    /// Output folder
    #[arg(long, value_name = "DIR", required = true)]
    pub out: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// Merge the folders of `ffsr study --shard K/M` runs into the whole study (the same files
    /// as one unsharded run, byte for byte)
    Merge(MergeArgs),
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard folders, one per shard K = 0..M-1, in any order
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Output folder of the merged study
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// `--family FILE`, or `--robot`, `--joint-motion-deg`, `--duration`, as the study's family,
/// checked.
pub fn family_of(args: &StudyArgs) -> Result<Family> {
    if let Some(file) = &args.family {
        return ffsr_io::study::family::load_family(file);
    }
    let robot = match &args.robot {
        Some(arg) => Some(crate::scope::planar_robot(
            "study",
            Some(arg),
            "`ffsr plan --scenario` with a URDF scenario (the 6-D tracker)",
        )?),
        None => None,
    };
    let duration = match args.duration.split_once(',') {
        Some((lo, hi)) => (
            lo.trim().parse::<f64>().map_err(|_| anyhow!("--duration: '{lo}' is not a number"))?,
            hi.trim().parse::<f64>().map_err(|_| anyhow!("--duration: '{hi}' is not a number"))?,
        ),
        None => bail!("--duration takes LO,HI (seconds), got '{}'", args.duration),
    };
    let family = Family { robot, joint_motion_deg: args.joint_motion_deg, duration };
    family.validate().map_err(|e| match e {
        ffsr::Error::InvalidParameter { field, message } => {
            anyhow!("--{} {message}", field.replace('_', "-"))
        }
        e => e.into(),
    })?;
    Ok(family)
}

/// The text summary for people.
pub fn text_summary(
    spec: &StudySpec,
    shard: Option<Shard>,
    results: &[CaseResult],
    dir: &Path,
    timing: &str,
) -> String {
    let (seed, methods) = (spec.seed, &spec.methods[..]);
    let mut out = String::new();
    let of = match shard {
        Some(s) => format!(" (shard {}/{} of {} cases)", s.index, s.count, spec.cases),
        None => String::new(),
    };
    let robot = match &spec.family.robot {
        Some(r) => format!(" of robot {}", r.name().unwrap_or("(unnamed)")),
        None => String::new(),
    };
    let _ = writeln!(
        out,
        "study: seed {seed}, {} cases{robot}{of} × {}{timing}",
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
    let shard_file = if shard.is_some() { ", shard.json" } else { "" };
    let _ = writeln!(
        out,
        "wrote {}/{{cases.csv, cases/, summary.json, index.html{shard_file}}}",
        dir.display()
    );
    out
}

/// `ffsr study merge DIR… --out DIR`.
pub fn run_merge(args: &MergeArgs) -> Result<()> {
    // The output must not replace a shard being read.
    let out_abs = std::path::absolute(&args.out).unwrap_or_else(|_| args.out.clone());
    for d in &args.dirs {
        let same = match (std::fs::canonicalize(d), std::fs::canonicalize(&args.out)) {
            (Ok(a), Ok(b)) => a == b,
            _ => std::path::absolute(d).is_ok_and(|a| a == out_abs),
        };
        if same {
            bail!("--out {} is one of the shard folders: give a new folder", args.out.display());
        }
    }
    let set = ffsr_io::output::OutputSet::new(&args.out, "--out")?;
    let (spec, results) = shard::merge(&args.dirs)?;
    let summary = write_outputs(set.path(), &spec, None, &results)?;
    set.commit()?;
    let text = match args.format {
        Format::Json => json_text(&summary),
        Format::Text => text_summary(
            &spec,
            None,
            &results,
            &args.out,
            &format!(" merged from {} shards", args.dirs.len()),
        ),
    };
    ffsr_io::output::emit(&text)
}

/// A progress bar on a terminal, hidden otherwise.
fn progress(len: usize) -> ProgressBar {
    if !std::io::stdout().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(len as u64);
    if let Ok(style) =
        ProgressStyle::with_template("study [{bar:30}] {pos}/{len} cases, {elapsed} (eta {eta})")
    {
        b.set_style(style.progress_chars("=> "));
    }
    b
}

pub fn run(args: &StudyArgs) -> Result<()> {
    if let Some(StudyCommand::Merge(m)) = &args.command {
        return run_merge(m);
    }
    let out = args.out.as_deref().ok_or_else(|| anyhow!("--out DIR is required"))?;
    let range = |(lo, hi): (usize, usize)| (lo as u64, hi as u64);
    let cases = args.cases.within(range(STUDY_CASES_RANGE), "--cases")? as usize;
    let seed = args.seed.within((0, u64::MAX), "--seed")?;
    let threads = match &args.threads {
        Some(t) => Some(t.within(range(STUDY_THREADS_RANGE), "--threads")? as usize),
        None => None,
    };
    if let Some(s) = args.shard
        && s.count > cases
    {
        bail!(
            "--shard {}/{}: more shards than cases (--cases {}): every shard must hold a case",
            s.index,
            s.count,
            cases
        );
    }
    let family = family_of(args)?;
    let spec = StudySpec { seed, cases, methods: parse_methods(&args.methods)?, family };
    // Checked before the study runs; the folder is swapped in whole once every file is
    // written (no stale case files of an earlier, larger study survive).
    let set = ffsr_io::output::OutputSet::new(out, "--out")?;
    let started = Instant::now();
    let len = args.shard.map_or(cases, |s| s.cases(cases).count());
    let bar = progress(len);
    let results = run_study(&spec, args.shard, threads, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let summary = write_outputs(set.path(), &spec, args.shard, &results)?;
    set.commit()?;
    let threads = threads.unwrap_or_else(rayon::current_num_threads);
    let text = match args.format {
        Format::Json => json_text(&summary),
        Format::Text => text_summary(
            &spec,
            args.shard,
            &results,
            out,
            &format!(" in {:.2} s on {threads} thread(s)", started.elapsed().as_secs_f64()),
        ),
    };
    ffsr_io::output::emit(&text)
}
