//! Shards of a study and their merge.
//!
//! `ffsr study --shard K/M` runs the cases `i < N` with `i mod M = K` (shards are numbered from
//! 0: `0 ≤ K < M ≤ N`) and writes, besides the study files of those cases, the manifest
//! [`MANIFEST`]: the study's spec ([`StudySpec::json`]), the shard, the ffsr version and every
//! case's result as a record ([`record_json`]) whose floats are text in Rust's shortest
//! round-trip form, so they read back bit for bit (including `inf` and `NaN`). The CSV cannot
//! serve: it holds some values converted to degrees.
//!
//! `ffsr study merge DIR… --out DIR` reads the manifests, refuses shards that do not belong
//! together (a different spec or ffsr version, a different shard count, a shard given twice or
//! missing, a folder without a valid manifest, records that are not exactly the shard's cases)
//! and writes the whole study from the records and the shards' case files: the same bytes as
//! the unsharded run, since every output is a function of the results in case order.

use super::{CaseResult, StudySpec, case_file_name, parse_methods};
use anyhow::{Context, Result, anyhow, bail};
use ffsr::planner::StopClass;
use ffsr::study::{Aim, Metrics, Outcome, StopRecord};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// File name of a shard's manifest.
pub const MANIFEST: &str = "shard.json";

/// The `format` tag of a manifest.
const FORMAT: &str = "ffsr-study-shard";

/// Shard `index` of `count`: the cases `i` with `i mod count = index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// `K`, `0 ≤ K < M`.
    pub index: usize,
    /// `M ≥ 1`.
    pub count: usize,
}

impl Shard {
    /// The cases of the shard among `0..cases`, in order.
    pub fn cases(self, cases: usize) -> impl Iterator<Item = usize> {
        (self.index..cases).step_by(self.count)
    }
}

/// `K/M` → the shard (`0 ≤ K < M`), for `--shard`.
pub fn parse_shard(text: &str) -> Result<Shard, String> {
    let (k, m) = text
        .split_once('/')
        .ok_or_else(|| format!("expected K/M (shard K of M, K = 0..M-1), got '{text}'"))?;
    let int = |s: &str, what: &str| {
        s.trim().parse::<usize>().map_err(|_| {
            format!("{what} must be a whole number ≥ 0 (shard K of M, K = 0..M-1), got '{s}'")
        })
    };
    let (index, count) = (int(k, "K")?, int(m, "M")?);
    if count == 0 {
        return Err("M must be at least 1".into());
    }
    if index >= count {
        return Err(format!(
            "K = {index} is not below M = {count}: shards are numbered from 0 (0..{})",
            count - 1
        ));
    }
    Ok(Shard { index, count })
}

/// A float as text that reads back bit for bit.
fn float(v: f64) -> Value {
    Value::String(format!("{v:?}"))
}

fn field<'a>(v: &'a Value, key: &str) -> Result<&'a Value> {
    v.get(key).ok_or_else(|| anyhow!("no field '{key}'"))
}

fn read_float(v: &Value, key: &str) -> Result<f64> {
    let s = field(v, key)?.as_str().ok_or_else(|| anyhow!("'{key}' is not a float as text"))?;
    s.parse().map_err(|_| anyhow!("'{key}': '{s}' is not a float"))
}

fn read_usize(v: &Value, key: &str) -> Result<usize> {
    field(v, key)?
        .as_u64()
        .and_then(|n| usize::try_from(n).ok())
        .ok_or_else(|| anyhow!("'{key}' is not a whole number"))
}

fn read_bool(v: &Value, key: &str) -> Result<bool> {
    field(v, key)?.as_bool().ok_or_else(|| anyhow!("'{key}' is not true or false"))
}

fn read_str<'a>(v: &'a Value, key: &str) -> Result<&'a str> {
    field(v, key)?.as_str().ok_or_else(|| anyhow!("'{key}' is not text"))
}

/// One case's result as JSON; with `scenario`, the case file's text too (what a worker of an
/// executor returns; a shard's manifest leaves it to the case files).
pub fn record_json(r: &CaseResult, scenario: bool) -> Value {
    let outcomes: Vec<Value> = r
        .outcomes
        .iter()
        .map(|o| {
            let m = &o.metrics;
            json!({
                "method": o.method,
                "completed": o.completed,
                "stop_class": o.stop_class().map(StopClass::name),
                "stop_reason": o.stop_reason(),
                "went_below_threshold": m.went_below_threshold,
                "min_tracking_kappa": float(m.min_tracking_kappa),
                "max_tracking_error_position": float(m.max_tracking_error_position),
                "max_tracking_error_attitude": float(m.max_tracking_error_attitude),
                "reconfigurations": m.reconfigurations,
                "pauses": m.pauses,
                "added_time": float(m.added_time),
                "total_time": float(m.total_time),
                "max_joint_rate": float(m.max_joint_rate),
                "limit_violations": m.limit_violations,
            })
        })
        .collect();
    let mut v = json!({
        "case": r.index,
        "aim": r.aim.name(),
        "shape": r.shape,
        "path_duration": float(r.path_duration),
        "outcomes": outcomes,
    });
    if scenario {
        v["scenario"] = Value::String(r.scenario.clone());
    }
    v
}

fn outcome_from_json(v: &Value) -> Result<Outcome> {
    let name = read_str(v, "method")?;
    let method = ffsr::planner::Method::NAMES
        .iter()
        .find(|n| **n == name)
        .ok_or_else(|| anyhow!("unknown method '{name}'"))?;
    let stop = match field(v, "stop_class")? {
        Value::Null => None,
        c => {
            let c = c.as_str().unwrap_or("");
            let class = StopClass::ALL
                .into_iter()
                .find(|k| k.name() == c)
                .ok_or_else(|| anyhow!("unknown stop class '{c}'"))?;
            Some(StopRecord { class, reason: read_str(v, "stop_reason")?.to_string() })
        }
    };
    let completed = read_bool(v, "completed")?;
    if completed == stop.is_some() {
        bail!("'completed' and 'stop_class' disagree");
    }
    Ok(Outcome {
        method,
        completed,
        stop,
        metrics: Metrics {
            went_below_threshold: read_bool(v, "went_below_threshold")?,
            min_tracking_kappa: read_float(v, "min_tracking_kappa")?,
            max_tracking_error_position: read_float(v, "max_tracking_error_position")?,
            max_tracking_error_attitude: read_float(v, "max_tracking_error_attitude")?,
            reconfigurations: read_usize(v, "reconfigurations")?,
            pauses: read_usize(v, "pauses")?,
            added_time: read_float(v, "added_time")?,
            total_time: read_float(v, "total_time")?,
            max_joint_rate: read_float(v, "max_joint_rate")?,
            limit_violations: read_usize(v, "limit_violations")?,
        },
    })
}

/// A record back ([`record_json`]); `scenario` is the case file's text when the record has
/// none. The outcomes must be of `methods`, in order.
pub fn record_from_json(
    v: &Value,
    methods: &[&'static str],
    scenario: Option<String>,
) -> Result<CaseResult> {
    let index = read_usize(v, "case")?;
    let what = |e: anyhow::Error| anyhow!("record of case {index}: {e}");
    let aim = match read_str(v, "aim").map_err(what)? {
        "singular" => Aim::Singular,
        "free" => Aim::Free,
        a => return Err(what(anyhow!("unknown aim '{a}'"))),
    };
    let shape = match read_str(v, "shape").map_err(what)? {
        "line" => "line",
        "waypoints" => "waypoints",
        s => return Err(what(anyhow!("unknown shape '{s}'"))),
    };
    let outcomes = field(v, "outcomes")
        .map_err(what)?
        .as_array()
        .ok_or_else(|| what(anyhow!("'outcomes' is not a list")))?
        .iter()
        .map(outcome_from_json)
        .collect::<Result<Vec<_>>>()
        .map_err(what)?;
    let got: Vec<&str> = outcomes.iter().map(|o| o.method).collect();
    if got != methods {
        return Err(what(anyhow!("methods {got:?}, expected {methods:?}")));
    }
    let scenario = match (v.get("scenario").and_then(Value::as_str), scenario) {
        (Some(s), _) => s.to_string(),
        (None, Some(s)) => s,
        (None, None) => return Err(what(anyhow!("no scenario"))),
    };
    Ok(CaseResult {
        index,
        aim,
        shape,
        path_duration: read_float(v, "path_duration").map_err(what)?,
        scenario,
        outcomes,
    })
}

/// The manifest of a shard: format, ffsr version, spec, shard and the records.
pub fn manifest_json(spec: &StudySpec, shard: Shard, results: &[CaseResult]) -> Value {
    json!({
        "format": FORMAT,
        "ffsr_version": env!("CARGO_PKG_VERSION"),
        "study": spec.json(),
        "shard": { "index": shard.index, "count": shard.count },
        "records": results.iter().map(|r| record_json(r, false)).collect::<Vec<_>>(),
    })
}

/// One shard folder as read by `merge`.
struct ShardDir {
    dir: PathBuf,
    version: String,
    study: Value,
    shard: Shard,
    records: Vec<Value>,
}

fn read_shard(dir: &Path) -> Result<ShardDir> {
    let file = dir.join(MANIFEST);
    let not_shard = |why: String| {
        anyhow!(
            "{} is not a study shard ({why}): give folders written by `ffsr study --shard K/M`",
            dir.display()
        )
    };
    if !dir.is_dir() {
        return Err(not_shard("not a folder".into()));
    }
    let text = match std::fs::read_to_string(&file) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(not_shard(format!("no {MANIFEST}")));
        }
        Err(e) => return Err(anyhow!("cannot read {}: {e}", file.display())),
    };
    let v: Value = serde_json::from_str(&text)
        .map_err(|e| not_shard(format!("{MANIFEST} is not valid JSON: {e}")))?;
    if v.get("format").and_then(Value::as_str) != Some(FORMAT) {
        return Err(not_shard(format!("{MANIFEST} has no \"format\": \"{FORMAT}\"")));
    }
    let bad = |e: anyhow::Error| not_shard(format!("{MANIFEST}: {e}"));
    let version = read_str(&v, "ffsr_version").map_err(bad)?.to_string();
    let study = field(&v, "study").map_err(bad)?.clone();
    let sh = field(&v, "shard").map_err(bad)?;
    let shard = Shard {
        index: read_usize(sh, "index").map_err(bad)?,
        count: read_usize(sh, "count").map_err(bad)?,
    };
    if shard.count == 0 || shard.index >= shard.count {
        return Err(bad(anyhow!("shard {}/{} is not a shard", shard.index, shard.count)));
    }
    let records = field(&v, "records")
        .map_err(bad)?
        .as_array()
        .ok_or_else(|| bad(anyhow!("'records' is not a list")))?
        .clone();
    Ok(ShardDir { dir: dir.to_path_buf(), version, study, shard, records })
}

/// The keys on which two spec objects differ, as `key: a vs b`.
fn differences(a: &Value, b: &Value) -> Vec<String> {
    let (Some(a), Some(b)) = (a.as_object(), b.as_object()) else {
        return vec![format!("{a} vs {b}")];
    };
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| {
            let show = |v: Option<&Value>| v.map_or("(absent)".to_string(), Value::to_string);
            format!("{k} {} vs {}", show(a.get(k)), show(b.get(k)))
        })
        .collect()
}

/// Reads, checks and joins the shards: the spec and the whole study's results in case order.
pub fn merge(dirs: &[PathBuf]) -> Result<(StudySpec, Vec<CaseResult>)> {
    let shards = dirs.iter().map(|d| read_shard(d)).collect::<Result<Vec<_>>>()?;
    let first = &shards[0];
    for s in &shards[1..] {
        if s.version != first.version {
            bail!(
                "the shards were written by different ffsr versions ({} in {}, {} in {}): \
                 their cases may differ; rerun them with one version",
                first.version,
                first.dir.display(),
                s.version,
                s.dir.display()
            );
        }
        let diff = differences(&first.study, &s.study);
        if !diff.is_empty() {
            bail!(
                "{} and {} are shards of different studies ({}): merge only shards of one \
                 --cases/--seed/--methods",
                first.dir.display(),
                s.dir.display(),
                diff.join("; ")
            );
        }
        if s.shard.count != first.shard.count {
            bail!(
                "{} is shard {}/{} but {} is shard {}/{}: all shards must split the study the \
                 same way",
                first.dir.display(),
                first.shard.index,
                first.shard.count,
                s.dir.display(),
                s.shard.index,
                s.shard.count
            );
        }
    }
    let count = first.shard.count;
    let mut by_index: Vec<Option<&ShardDir>> = vec![None; count];
    for s in &shards {
        if let Some(other) = by_index[s.shard.index] {
            bail!(
                "shard {}/{count} is given twice ({} and {})",
                s.shard.index,
                other.dir.display(),
                s.dir.display()
            );
        }
        by_index[s.shard.index] = Some(s);
    }
    let missing: Vec<String> =
        (0..count).filter(|k| by_index[*k].is_none()).map(|k| format!("{k}/{count}")).collect();
    if !missing.is_empty() {
        bail!(
            "missing shard(s) {}: give every shard K = 0..{} once",
            missing.join(", "),
            count - 1
        );
    }
    let study = &first.study;
    let bad_spec = |e: anyhow::Error| anyhow!("{}: {MANIFEST}: 'study': {e}", first.dir.display());
    let methods: Vec<String> = field(study, "methods")
        .map_err(bad_spec)?
        .as_array()
        .ok_or_else(|| bad_spec(anyhow!("'methods' is not a list")))?
        .iter()
        .map(|m| m.as_str().map(str::to_string).ok_or_else(|| bad_spec(anyhow!("bad method"))))
        .collect::<Result<_>>()?;
    let spec = StudySpec {
        seed: field(study, "seed")
            .map_err(bad_spec)?
            .as_u64()
            .ok_or_else(|| bad_spec(anyhow!("'seed' is not a whole number")))?,
        cases: read_usize(study, "cases").map_err(bad_spec)?,
        methods: parse_methods(&methods.join(",")).map_err(bad_spec)?,
    };
    if spec.json() != *study {
        bail!(
            "{}: {MANIFEST} describes a study this ffsr does not write ({})",
            first.dir.display(),
            differences(study, &spec.json()).join("; ")
        );
    }
    if count > spec.cases {
        bail!("{}: {count} shards of {} cases", first.dir.display(), spec.cases);
    }
    let mut results = Vec::new();
    for s in &shards {
        // The count first, so a manifest's case count sizes nothing beyond its own records.
        let holds = s.records.len() == (spec.cases - s.shard.index).div_ceil(count);
        let want: Vec<usize> = if holds { s.shard.cases(spec.cases).collect() } else { Vec::new() };
        let got: Vec<usize> =
            s.records.iter().map(|r| read_usize(r, "case").unwrap_or(usize::MAX)).collect();
        if !holds || got != want {
            bail!(
                "{}: {MANIFEST} holds cases that are not those of shard {}/{count} of {} cases \
                 (the folder was changed after the run?)",
                s.dir.display(),
                s.shard.index,
                spec.cases
            );
        }
        for (r, i) in s.records.iter().zip(want) {
            let file = s.dir.join("cases").join(case_file_name(i));
            let scenario = std::fs::read_to_string(&file)
                .with_context(|| format!("cannot read the case file {}", file.display()))?;
            let rec = record_from_json(r, &spec.methods, Some(scenario))
                .map_err(|e| anyhow!("{}: {MANIFEST}: {e}", s.dir.display()))?;
            results.push(rec);
        }
    }
    results.sort_by_key(|r| r.index);
    Ok((spec, results))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_text_parses_and_checks() {
        assert_eq!(parse_shard("0/4"), Ok(Shard { index: 0, count: 4 }));
        assert_eq!(parse_shard("3/4"), Ok(Shard { index: 3, count: 4 }));
        assert!(parse_shard("4/4").unwrap_err().contains("numbered from 0"));
        assert!(parse_shard("1/0").unwrap_err().contains("at least 1"));
        assert!(parse_shard("-1/4").unwrap_err().contains("whole number"));
        assert!(parse_shard("2").unwrap_err().contains("K/M"));
        let s = Shard { index: 1, count: 3 };
        assert_eq!(s.cases(8).collect::<Vec<_>>(), vec![1, 4, 7]);
    }

    #[test]
    fn records_read_back_exactly() {
        let methods = vec!["none", "qsm"];
        let mut r = super::super::run_case(4, 2, &methods).unwrap();
        // Values JSON numbers could not carry.
        r.outcomes[0].metrics.min_tracking_kappa = f64::INFINITY;
        r.outcomes[1].metrics.added_time = 0.1 + 0.2;
        for with in [false, true] {
            let v = record_json(&r, with);
            let text = serde_json::to_string(&v).unwrap();
            let back: Value = serde_json::from_str(&text).unwrap();
            let scenario = (!with).then(|| r.scenario.clone());
            assert_eq!(record_from_json(&back, &methods, scenario).unwrap(), r);
        }
        assert!(record_from_json(&record_json(&r, true), &["qsm", "none"], None).is_err());
    }
}
