//! `ffsr.study`: the planners on random cases, exactly as `ffsr study` runs and writes them.

use crate::convert::{json_to_py, str_or_path, value_error};
use ffsr_cli::cmd::study::{
    CaseResult, case_toml, cases_csv, parse_methods, run_study, summary_json, write_outputs,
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
        Ok(case_toml(self.seed, &r.case))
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
                let set = ffsr_cli::output::OutputSet::new(Path::new(&dir), "out_dir")?;
                let summary = write_outputs(set.path(), self.seed, &self.results, &self.methods)?;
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

/// Runs the planners on `cases` random three-link cases of generator seed `seed`, like
/// `ffsr study` (same cases, same numbers for any `threads`).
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
    if cases == 0 {
        return Err(PyValueError::new_err("cases must be at least 1, got 0"));
    }
    if threads == Some(0) {
        return Err(PyValueError::new_err("threads must be at least 1, got 0"));
    }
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
    let methods = parse_methods(&text).map_err(value_error)?;
    let results = {
        let methods = methods.clone();
        crate::convert::interruptible(py, move || {
            run_study(seed, cases, &methods, threads, &|| {})
        })?
        .map_err(value_error)?
    };
    let summary =
        json_to_py(py, &summary_json(seed, &results, &methods))?.cast_into::<PyDict>()?.unbind();
    Ok(Study { summary, seed, methods, results })
}
