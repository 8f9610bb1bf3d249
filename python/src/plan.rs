//! `ffsr.plan`: plan a scenario; the trajectory and summary exactly as `ffsr plan` writes them.

use crate::PlanError;
use crate::convert::{interruptible, json_to_py, py_to_toml, str_or_path, value_error};
use ffsr::Error;
use ffsr::planner::{Plan as RustPlan, Scenario};
use ffsr_io::options::PlanOverrides;
use ffsr_io::output::OutputSet;
use ffsr_io::plan_files::{
    csv_header, full_summary_json, plan_torques, record_numbers, write_outputs,
};
use ffsr_io::scenario::{BUILT_IN, load_scenario, parse_scenario};
use numpy::{PyArray1, PyFixedUnicode};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::Path;

/// Longest phase name (`reconfigure`): the width of the phase column's unicode dtype.
const PHASE_WIDTH: usize = 11;

/// The result of `ffsr.plan`.
///
/// Attributes: `trajectory` (dict of numpy columns named exactly like trajectory.csv's:
/// `t`, `tau`, `phase` (str), `base_attitude_deg`, `theta1_deg`…, `torque1_nm`…; degrees, m,
/// s, N·m; the torque columns are NaN where the CSV's cells are empty), `summary` (dict equal
/// to `ffsr plan`'s summary.json, built by the same functions: dynamics figures, declared
/// limits under `settings.limits`, `max_excursion`, `base_attitude_range_deg`,
/// `max_base_rate_deg_s`, `limit_violations`), `reconfigurations`
/// (`summary["reconfigurations"]`), `limit_violations` (`summary["limit_violations"]`),
/// `completed`, `stop_class` and `stop_reason` (why a plan stopped early, else `None`).
/// `write(out_dir)` writes the CLI's files (CSV, JSON, figures).
#[pyclass(frozen, module = "ffsr", name = "Plan")]
pub struct Plan {
    /// The trajectory as numpy columns named like trajectory.csv's (`phase` a str array;
    /// torque columns NaN where the CSV's cells are empty).
    #[pyo3(get)]
    trajectory: Py<PyDict>,
    /// A dict equal to `ffsr plan`'s summary.json.
    #[pyo3(get)]
    summary: Py<PyDict>,
    label: String,
    scenario: Scenario,
    plan: RustPlan,
}

#[pymethods]
impl Plan {
    /// The robot of the scenario.
    #[getter]
    fn robot(&self) -> crate::robot::Robot {
        crate::robot::Robot { inner: self.scenario.robot.clone() }
    }

    /// Whether the plan reached the end of its path.
    #[getter]
    fn completed(&self) -> bool {
        self.plan.completed()
    }

    /// Why the plan stopped early (`"singular"`, `"no_escape"`, `"workspace"`, `"limit"`,
    /// `"reconfiguration_limit"`, `"solver"`, as summary.json's `stop_class`), else `None`.
    #[getter]
    fn stop_class(&self) -> Option<&'static str> {
        self.plan.stop_class().map(|c| c.name())
    }

    /// The library's message for an early stop (summary.json's `stop_reason`), else `None`.
    #[getter]
    fn stop_reason(&self) -> Option<String> {
        self.plan.stop_reason()
    }

    /// Every declared limit the plan does not keep (summary.json's `limit_violations`: a list
    /// of dicts `limit`, `unit`, `bound`, `worst`, `t`, `tau`, `joint`, `phase`,
    /// `reconfiguration`, `samples`, `text`; empty when every declared limit held). The
    /// limits are the scenario's `[limits]` table, the joint-rate limit and the robot's joint
    /// ranges; a violation does not stop a completed plan (it is a warning, as in the CLI).
    #[getter]
    fn limit_violations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.summary.bind(py).as_any().get_item("limit_violations")
    }

    /// The reconfigurations of a `qsm` plan (list of dicts, as in summary.json).
    #[getter]
    fn reconfigurations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.summary.bind(py).as_any().get_item("reconfigurations")
    }

    /// Writes trajectory.csv, summary.json and the figures to `out_dir`, byte-identical to
    /// `ffsr plan --out out_dir`, under the CLI's folder rules (a folder that is not empty and
    /// not an earlier ffsr output, or a symbolic link, raises `ValueError`; the folder is
    /// replaced whole once every file is written); returns the summary (dict).
    fn write<'py>(
        &self,
        py: Python<'py>,
        out_dir: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let dir = str_or_path(out_dir)
            .ok_or_else(|| PyTypeError::new_err("out_dir must be a str or an os.PathLike"))?;
        // The CLI's output-folder rules: an empty, new or earlier ffsr folder only, swapped in
        // whole once every file is written.
        let summary = py
            .detach(|| {
                let set = OutputSet::new(Path::new(&dir), "out_dir")?;
                let summary = write_outputs(set.path(), &self.label, &self.scenario, &self.plan)?;
                set.commit()?;
                Ok(summary)
            })
            .map_err(value_error)?;
        json_to_py(py, &summary)
    }

    fn __repr__(&self) -> String {
        format!(
            "Plan(scenario={:?}, method={:?}, completed={}, records={}, reconfigurations={})",
            self.label,
            self.plan.method.name(),
            self.plan.completed(),
            self.plan.records.len(),
            self.plan.reconfigurations.len()
        )
    }
}

/// The scenario of the `scenario` argument and its label (summary.json's `scenario`).
fn scenario_arg(obj: &Bound<'_, PyAny>) -> PyResult<(Scenario, String)> {
    if obj.is_none() {
        return Ok((load_scenario(None).map_err(value_error)?, "paper".into()));
    }
    if obj.cast::<PyDict>().is_ok() {
        let value = py_to_toml(obj, "")?;
        let text = toml::to_string(&value)
            .map_err(|e| PyValueError::new_err(format!("scenario dict: {e}")))?;
        let s = parse_scenario(&text, Path::new("."))
            .map_err(|e| value_error(e.context("invalid scenario")))?;
        return Ok((s, "dict".into()));
    }
    let is_str = obj.is_instance_of::<PyString>();
    let text = str_or_path(obj).ok_or_else(|| {
        PyTypeError::new_err("scenario must be a built-in name, a path, TOML text or a dict")
    })?;
    let looks_like_toml = text.contains('\n') || text.contains('=');
    if is_str && looks_like_toml && !BUILT_IN.contains(&text.as_str()) && !Path::new(&text).exists()
    {
        let s = parse_scenario(&text, Path::new("."))
            .map_err(|e| value_error(e.context("invalid scenario")))?;
        return Ok((s, "text".into()));
    }
    Ok((load_scenario(Some(&text)).map_err(value_error)?, text))
}

/// A planner error. Settings the planner validates (step, gain, …) are bad input,
/// `ValueError`; a start the planner cannot leave (a singular initial state) is `PlanError`.
/// (A plan that stops on the way — singular blow-up, workspace, limits, too many
/// reconfigurations — is a result with `completed = False`, as in the CLI.)
pub(crate) fn run_error(e: Error) -> PyErr {
    match e {
        Error::InvalidParameter { .. }
        | Error::DimensionMismatch { .. }
        | Error::NotFinite { .. }
        | Error::NeedsThreeLinks { .. }
        | Error::Parse { .. } => PyValueError::new_err(e.to_string()),
        Error::InvalidArgument { .. }
        | Error::Unreachable { .. }
        | Error::Singular { .. }
        | Error::NoConvergence { .. }
        | Error::LeavesJointRange { .. } => PlanError::new_err(e.to_string()),
        // `Error` is non-exhaustive: a kind added later is a planner failure until it is
        // classified here.
        _ => PlanError::new_err(e.to_string()),
    }
}

/// A name argument (`method`, `integrator`) read by its type's `FromStr`, whose message lists
/// the choices; `None` stays `None`.
pub(crate) fn enum_arg<T>(name: Option<&str>) -> PyResult<Option<T>>
where
    T: std::str::FromStr<Err = anyhow::Error>,
{
    name.map(str::parse).transpose().map_err(value_error)
}

/// The keyword arguments of `ffsr.plan` that override a scenario, as the CLI's flags do.
#[derive(Debug, Clone, Copy)]
pub struct Overrides<'a> {
    pub method: Option<&'a str>,
    pub feedback_gain: Option<f64>,
    pub integrator: Option<&'a str>,
    pub step: Option<f64>,
    pub target: Option<&'a str>,
    pub strict: bool,
}

/// Plans the end-effector path of a planar scenario, like `ffsr plan` (`ffsr.plan`,
/// [`crate::spatial::plan_any`], for a scenario that is not a URDF one).
///
/// `scenario`: a built-in name (`"paper"`, also for `None`, or `"paper-smooth"`), a scenario
/// file path (`str` or `os.PathLike`; a relative robot file in it is relative to the file),
/// scenario TOML text, or a dict with the file's structure. `method` (`"none"`, `"dls"`,
/// `"qsm"`, `"lookahead"`, `"timescale"`, `"fixedbase"`), `feedback_gain` (1/s),
/// `integrator` (`"rk4"`, `"euler"`), `step` (s) and qsm's `target` (`"max_kappa"`, the
/// built-in scenarios' and the paper's; `"nearest"`, scenario files'; `"lookahead"`) override
/// the scenario like the CLI's flags. A plan that stops early is returned like the CLI writes it (`completed` False,
/// `stop_class`, `stop_reason`); with `strict=True` it raises `PlanError` with the stop
/// reason instead. Raises `ValueError` for a bad scenario, `PlanError` when planning
/// cannot start (a singular initial state).
pub fn plan(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyAny>>,
    o: &Overrides<'_>,
) -> PyResult<Plan> {
    let Overrides { method, feedback_gain, integrator, step, target, strict } = *o;
    let none = py.None().into_bound(py);
    let (mut scenario, label) = scenario_arg(scenario.unwrap_or(&none))?;
    let overrides = PlanOverrides {
        method: enum_arg(method)?,
        target: enum_arg(target)?,
        feedback_gain,
        integrator: enum_arg(integrator)?,
        step,
    };
    overrides.apply(&mut scenario).map_err(value_error)?;
    let plan = {
        let scenario = scenario.clone();
        interruptible(py, move || scenario.run())?.map_err(run_error)?
    };
    if strict && let Some(reason) = plan.stop_reason() {
        return Err(PlanError::new_err(reason));
    }
    let dynamics = py.detach(|| plan_torques(&scenario, &plan)).map_err(value_error)?;
    let torques = dynamics.as_ref().map(|d| d.torques.as_slice());
    let summary = full_summary_json(&label, &scenario, &plan, dynamics.as_ref());
    let summary = json_to_py(py, &summary)?.cast_into::<PyDict>()?.unbind();
    let trajectory = trajectory_columns(py, &plan, torques)?.unbind();
    Ok(Plan { trajectory, summary, label, scenario, plan })
}

/// The trajectory as numpy columns under the CSV header's names, filled from the same row
/// function as the CSV ([`record_numbers`]) and the same torques (NaN where the CSV's torque
/// cells are empty: a plan that stopped at its first record).
fn trajectory_columns<'py>(
    py: Python<'py>,
    plan: &RustPlan,
    torques: Option<&[[f64; 3]]>,
) -> PyResult<Bound<'py, PyDict>> {
    let names: Vec<String> = csv_header(3).split(',').map(str::to_string).collect();
    let rows = plan.records.len();
    let numeric = names.len() - 1;
    let mut cols: Vec<Vec<f64>> = (0..numeric).map(|_| Vec::with_capacity(rows)).collect();
    let mut phase = Vec::with_capacity(rows);
    let mut numbers = Vec::new();
    for (i, r) in plan.records.iter().enumerate() {
        record_numbers(r, &mut numbers);
        numbers.extend(torques.map_or([f64::NAN; 3], |t| t[i]));
        assert_eq!(numbers.len(), numeric, "record_numbers and the torques fill every column");
        for (c, v) in cols.iter_mut().zip(&numbers) {
            c.push(*v);
        }
        let mut cell = [0u32; PHASE_WIDTH];
        for (d, ch) in cell.iter_mut().zip(r.phase.name().chars()) {
            *d = ch as u32;
        }
        phase.push(PyFixedUnicode::<PHASE_WIDTH>(cell));
    }
    let d = PyDict::new(py);
    let mut numeric_cols = cols.into_iter();
    for name in &names {
        if name == "phase" {
            d.set_item(name, PyArray1::from_vec(py, std::mem::take(&mut phase)))?;
        } else {
            let c = numeric_cols.next().expect("one numeric column per other name");
            d.set_item(name, PyArray1::from_vec(py, c))?;
        }
    }
    Ok(d)
}
