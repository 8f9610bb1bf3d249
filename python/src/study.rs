//! `ffsr.study`: the planners on random cases, exactly as `ffsr study` runs and writes them.
//!
//! Two ways to run: on a local thread pool (`_ffsr.study`), or case by case through any
//! `concurrent.futures.Executor` (the package's `ffsr.study(..., executor=...)`, in Python):
//! each task calls [`study_case`] — the CLI's own per-case function — and returns the case's
//! result as a text record; [`Study::from_records`] joins them in case order.

use crate::convert::{json_to_py, py_to_toml, str_or_path, value_error};
use ffsr::study::Family;
use ffsr_io::study::family::{load_family, parse_family};
use ffsr_io::study::shard::{record_from_json, record_json};
use ffsr_io::study::{
    CaseResult, StudySpec, cases_csv, family_from_json, family_json, parse_methods, run_case_in,
    run_study, summary_json, write_outputs,
};
use pyo3::exceptions::{PyIndexError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::Path;

/// The result of `ffsr.study`.
///
/// Attributes: `summary` (dict equal to `ffsr study`'s summary.json), `cases_csv` (the text of
/// cases.csv: one row per case and method; e.g. `pandas.read_csv(io.StringIO(s.cases_csv))`),
/// `seed`, `methods`, `family` (dict: the robot and the path ranges, as summary.json's
/// `family`). `case_scenario(i)` is case i as scenario TOML text (cases/NNNN.toml, which
/// `ffsr.plan` takes); `write(out_dir)` writes the CLI's folder (CSV, case files, JSON, HTML,
/// figures).
#[pyclass(frozen, module = "ffsr", name = "Study")]
pub struct Study {
    /// A dict equal to `ffsr study`'s summary.json.
    #[pyo3(get)]
    summary: Py<PyDict>,
    /// The study's random seed (the cases are a function of it alone).
    #[pyo3(get)]
    seed: u64,
    methods: Vec<&'static str>,
    family: Family,
    results: Vec<CaseResult>,
}

impl Study {
    fn spec(&self) -> StudySpec {
        StudySpec {
            seed: self.seed,
            cases: self.results.len(),
            methods: self.methods.clone(),
            family: self.family.clone(),
        }
    }

    fn new(py: Python<'_>, spec: StudySpec, results: Vec<CaseResult>) -> PyResult<Study> {
        let summary =
            json_to_py(py, &summary_json(&spec, None, &results))?.cast_into::<PyDict>()?.unbind();
        Ok(Study { summary, seed: spec.seed, methods: spec.methods, family: spec.family, results })
    }
}

#[pymethods]
impl Study {
    /// The methods run, in order.
    #[getter]
    fn methods(&self) -> Vec<&'static str> {
        self.methods.clone()
    }

    /// The family of the cases: the robot (`None`: a random robot per case) and the path
    /// generator's ranges, as summary.json's `family`.
    #[getter]
    fn family<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &family_json(&self.family))
    }

    /// cases.csv's text.
    #[getter]
    fn cases_csv(&self) -> String {
        cases_csv(&self.results)
    }

    /// Case `index` as a scenario file's text (method `qsm`, robot inline): cases/NNNN.toml.
    fn case_scenario(&self, index: usize) -> PyResult<String> {
        let r = self.results.get(index).ok_or_else(|| {
            PyIndexError::new_err(format!(
                "case {index} out of range (the study has {} cases)",
                self.results.len()
            ))
        })?;
        Ok(r.scenario.clone())
    }

    /// The study from the records of its cases (`study_case`'s results, one per case
    /// 0..len-1, in any order) of the family `family_json` (`study_family`'s text; `None`: the
    /// default family): what `ffsr.study(..., executor=...)` returns.
    #[staticmethod]
    #[pyo3(signature = (seed, methods, records, family_json = None))]
    fn from_records(
        py: Python<'_>,
        seed: u64,
        methods: &Bound<'_, PyAny>,
        records: Vec<String>,
        family_json: Option<&str>,
    ) -> PyResult<Study> {
        let methods = methods_of(Some(methods))?;
        let family = family_of_json(family_json)?;
        let mut results = records
            .iter()
            .map(|text| {
                let v: serde_json::Value = serde_json::from_str(text)
                    .map_err(|e| PyValueError::new_err(format!("not a study_case record: {e}")))?;
                record_from_json(&v, &methods, None).map_err(value_error)
            })
            .collect::<PyResult<Vec<_>>>()?;
        results.sort_by_key(|r| r.index);
        if results.is_empty() {
            return Err(PyValueError::new_err("no records: a study has at least one case"));
        }
        if let Some((k, r)) = results.iter().enumerate().find(|(k, r)| r.index != *k) {
            return Err(PyValueError::new_err(format!(
                "records of cases 0..{} expected, case {k} is {} (a case missing or given twice)",
                results.len() - 1,
                if r.index > k { "missing" } else { "given twice" }
            )));
        }
        Study::new(py, StudySpec { seed, cases: results.len(), methods, family }, results)
    }

    /// Writes the study's folder like `ffsr study --out out_dir`, under the CLI's folder
    /// rules (as `Plan.write`); returns the summary (dict).
    fn write<'py>(
        &self,
        py: Python<'py>,
        out_dir: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let dir = str_or_path(out_dir)
            .ok_or_else(|| PyTypeError::new_err("out_dir must be a str or an os.PathLike"))?;
        // The CLI's output-folder rules (see `Plan.write`).
        let summary = py
            .detach(|| {
                let set = ffsr_io::output::OutputSet::new(Path::new(&dir), "out_dir")?;
                let summary = write_outputs(set.path(), &self.spec(), None, &self.results)?;
                set.commit()?;
                Ok(summary)
            })
            .map_err(value_error)?;
        json_to_py(py, &summary)
    }

    fn __len__(&self) -> usize {
        self.results.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Study(seed={}, cases={}, methods={:?})",
            self.seed,
            self.results.len(),
            self.methods
        )
    }
}

/// `methods` as `ffsr study --methods` takes it: `None` (the default set), a comma-separated
/// string or a sequence of names; checked.
fn methods_of(methods: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<&'static str>> {
    let text = match methods {
        None => "none,dls,qsm".to_string(),
        Some(m) if m.is_instance_of::<PyString>() => m.extract::<String>()?,
        Some(m) => m
            .extract::<Vec<String>>()
            .map_err(|_| {
                PyTypeError::new_err("methods must be a str or a sequence of method names")
            })?
            .join(","),
    };
    parse_methods(&text).map_err(value_error)
}

/// The family of `ffsr.study(family=...)`, like `ffsr study --family FILE`: `None` (the default
/// family: a random robot per case), a dict of the family file's fields, the path of a family
/// file or its TOML text; a robot file is read relative to the family file (the working
/// directory for a dict or text).
fn family_arg(family: Option<&Bound<'_, PyAny>>) -> PyResult<Family> {
    let Some(obj) = family.filter(|f| !f.is_none()) else { return Ok(Family::default()) };
    let invalid = |e: anyhow::Error| value_error(e.context("invalid family"));
    if obj.cast::<PyDict>().is_ok() {
        let text = toml::to_string(&py_to_toml(obj, "")?)
            .map_err(|e| PyValueError::new_err(format!("family dict: {e}")))?;
        return parse_family(&text, Path::new(".")).map_err(invalid);
    }
    let is_str = obj.is_instance_of::<PyString>();
    let text = str_or_path(obj).ok_or_else(|| {
        PyTypeError::new_err("family must be a dict, a family file's path or its TOML text")
    })?;
    if is_str && (text.contains('\n') || text.contains('=')) && !Path::new(&text).exists() {
        return parse_family(&text, Path::new(".")).map_err(invalid);
    }
    load_family(Path::new(&text)).map_err(value_error)
}

/// The family of a `study_family` text (`None`: the default family).
fn family_of_json(text: Option<&str>) -> PyResult<Family> {
    let Some(text) = text else { return Ok(Family::default()) };
    let v: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| PyValueError::new_err(format!("not a study_family text: {e}")))?;
    family_from_json(&v).map_err(value_error)
}

/// The family of `ffsr.study(family=...)` as a text (JSON: the robot inline, exact numbers)
/// that executor tasks take (`study_case`, `Study.from_records`).
#[pyfunction]
#[pyo3(signature = (family = None))]
pub fn study_family(family: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
    Ok(family_json(&family_arg(family)?).to_string())
}

/// The CLI's study budget (`--cases` within its documented range).
fn check_cases(cases: usize) -> PyResult<()> {
    ffsr_io::study::check_study_size(cases, None, ("cases", "threads")).map_err(value_error)
}

/// Runs the planners on `cases` random three-link cases of generator seed `seed`, like
/// `ffsr study` (same cases, same numbers for any `threads`), on a local thread pool.
///
/// `methods`: a comma-separated string or a sequence of method names (`"none"`, `"dls"`,
/// `"qsm"`, `"lookahead"`, `"timescale"`, `"fixedbase"`; default: `ffsr study`'s);
/// `threads`: worker threads (default: all cores); `family`: the robot and path ranges of the
/// cases (`ffsr study --family`: a dict with `robot`, `joint_motion_deg`, `duration_s`, a
/// family file's path or its TOML text; default: a random robot per case). Raises
/// `ValueError` for bad arguments.
#[pyfunction]
#[pyo3(signature = (cases = 100, seed = 1, methods = None, threads = None, family = None))]
pub fn study(
    py: Python<'_>,
    cases: usize,
    seed: u64,
    methods: Option<&Bound<'_, PyAny>>,
    threads: Option<usize>,
    family: Option<&Bound<'_, PyAny>>,
) -> PyResult<Study> {
    check_cases(cases)?;
    if threads == Some(0) {
        return Err(PyValueError::new_err("threads must be at least 1, got 0"));
    }
    let spec =
        StudySpec { seed, cases, methods: methods_of(methods)?, family: family_arg(family)? };
    let results = {
        let spec = spec.clone();
        crate::convert::interruptible(py, move || run_study(&spec, None, threads, &|| {}))?
            .map_err(value_error)?
    };
    Study::new(py, spec, results)
}

/// The checked method names of a study of `cases` cases (what an executor's tasks take).
#[pyfunction]
#[pyo3(signature = (cases, methods = None))]
pub fn study_methods(
    cases: usize,
    methods: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<&'static str>> {
    check_cases(cases)?;
    methods_of(methods)
}

/// Case `index` of the study `seed` of the family `family_json` (`study_family`'s text;
/// `None`: the default family) planned with each of `methods`, as a text record (JSON with
/// floats as exact text, and the case file): the task an executor runs, the same per-case
/// function as `ffsr study`'s. Releases the GIL while planning.
#[pyfunction]
#[pyo3(signature = (seed, index, methods, family_json = None))]
pub fn study_case(
    py: Python<'_>,
    seed: u64,
    index: usize,
    methods: &Bound<'_, PyAny>,
    family_json: Option<&str>,
) -> PyResult<String> {
    let methods = methods_of(Some(methods))?;
    let family = family_of_json(family_json)?;
    // The case runs on a pool of its own, one thread: an executor's worker may be a forked
    // process, where the parent's global rayon pool has no threads (a parallel loop there would
    // wait forever), and the executor, not the case, is where the parallelism comes from.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    let r = py
        .detach(|| pool.install(|| run_case_in(seed, index, &methods, &family)))
        .map_err(value_error)?;
    Ok(record_json(&r, true).to_string())
}
