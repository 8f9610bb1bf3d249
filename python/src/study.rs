//! `ffsr.study`: the planners on random cases, exactly as `ffsr study` runs and writes them.
//!
//! Two ways to run: on a local thread pool (`_ffsr.study`), or case by case through any
//! `concurrent.futures.Executor` (the package's `ffsr.study(..., executor=...)`, in Python):
//! each task calls [`study_case`] — the CLI's own per-case function — and returns the case's
//! result as a text record; [`Study::from_records`] joins them in case order.

use crate::convert::{json_to_py, str_or_path, value_error};
use ffsr_io::study::shard::{record_from_json, record_json};
use ffsr_io::study::{
    CaseResult, StudySpec, cases_csv, parse_methods, run_case, run_study, summary_json,
    write_outputs,
};
use pyo3::exceptions::{PyIndexError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::Path;

/// The result of `ffsr.study`.
///
/// Attributes: `summary` (dict equal to `ffsr study`'s summary.json), `cases_csv` (the text of
/// cases.csv: one row per case and method; e.g. `pandas.read_csv(io.StringIO(s.cases_csv))`),
/// `seed`, `methods`. `case_scenario(i)` is case i as scenario TOML text (cases/NNNN.toml, which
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
    results: Vec<CaseResult>,
}

impl Study {
    fn spec(&self) -> StudySpec {
        StudySpec {
            seed: self.seed,
            cases: self.results.len(),
            methods: self.methods.clone(),
            family: ffsr::study::Family::default(),
        }
    }

    fn new(py: Python<'_>, spec: StudySpec, results: Vec<CaseResult>) -> PyResult<Study> {
        let summary =
            json_to_py(py, &summary_json(&spec, None, &results))?.cast_into::<PyDict>()?.unbind();
        Ok(Study { summary, seed: spec.seed, methods: spec.methods, results })
    }
}

#[pymethods]
impl Study {
    /// The methods run, in order.
    #[getter]
    fn methods(&self) -> Vec<&'static str> {
        self.methods.clone()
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
    /// 0..len-1, in any order): what `ffsr.study(..., executor=...)` returns.
    #[staticmethod]
    #[pyo3(signature = (seed, methods, records))]
    fn from_records(
        py: Python<'_>,
        seed: u64,
        methods: &Bound<'_, PyAny>,
        records: Vec<String>,
    ) -> PyResult<Study> {
        let methods = methods_of(Some(methods))?;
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
        let family = ffsr::study::Family::default();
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

/// The CLI's study budget (`--cases` within its documented range).
fn check_cases(cases: usize) -> PyResult<()> {
    ffsr_io::study::check_study_size(cases, None, ("cases", "threads")).map_err(value_error)
}

/// Runs the planners on `cases` random three-link cases of generator seed `seed`, like
/// `ffsr study` (same cases, same numbers for any `threads`), on a local thread pool.
///
/// `methods`: a comma-separated string or a sequence of method names (`"none"`, `"dls"`,
/// `"qsm"`, `"lookahead"`, `"timescale"`, `"fixedbase"`; default: `ffsr study`'s);
/// `threads`: worker threads (default: all cores). Raises `ValueError` for bad arguments.
#[pyfunction]
#[pyo3(signature = (cases = 100, seed = 1, methods = None, threads = None))]
pub fn study(
    py: Python<'_>,
    cases: usize,
    seed: u64,
    methods: Option<&Bound<'_, PyAny>>,
    threads: Option<usize>,
) -> PyResult<Study> {
    check_cases(cases)?;
    if threads == Some(0) {
        return Err(PyValueError::new_err("threads must be at least 1, got 0"));
    }
    let spec = StudySpec {
        seed,
        cases,
        methods: methods_of(methods)?,
        family: ffsr::study::Family::default(),
    };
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

/// Case `index` of the study `seed` planned with each of `methods`, as a text record (JSON
/// with floats as exact text, and the case file): the task an executor runs, the same
/// per-case function as `ffsr study`'s. Releases the GIL while planning.
#[pyfunction]
#[pyo3(signature = (seed, index, methods))]
pub fn study_case(
    py: Python<'_>,
    seed: u64,
    index: usize,
    methods: &Bound<'_, PyAny>,
) -> PyResult<String> {
    let methods = methods_of(Some(methods))?;
    // The case runs on a pool of its own, one thread: an executor's worker may be a forked
    // process, where the parent's global rayon pool has no threads (a parallel loop there would
    // wait forever), and the executor, not the case, is where the parallelism comes from.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    let r = py.detach(|| pool.install(|| run_case(seed, index, &methods))).map_err(value_error)?;
    Ok(record_json(&r, true).to_string())
}
