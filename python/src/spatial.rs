//! The spatial (URDF) robots in Python: `ffsr.SpatialRobot` (kinematics, base motion) and
//! `ffsr.plan` on URDF scenarios (`SpatialPlan`), with the CLI's units and messages.
//!
//! Interface units, as `ffsr eval --robot X.urdf`: revolute joints in degrees (rates
//! degrees/s), prismatic joints in metres (m/s), in arguments named `joints_deg` like the
//! scenario file's `initial.joints_deg`; quaternions `[w, x, y, z]`, base to world.

use crate::PlanError;
use crate::convert::{floats, json_to_py, py_to_toml, str_or_path, value_error};
use crate::plan::{Overrides, enum_arg, run_error};
use anyhow::Context;
use ffsr::spatial::{JointKind, SpatialKinematics, SpatialRobot as RustRobot, Tracking};
use ffsr_io::base_motion::{MOTION_COLUMNS, joint_path, motion_json, motion_rows};
use ffsr_io::options::{IntegratorName, MethodName};
use ffsr_io::robot::read_input_file;
use ffsr_io::spatial::{is_urdf, joint_names, joint_scales, unit_quaternion_wxyz, wxyz};
use ffsr_io::spatial_scenario::{
    SpatialScenario, full_summary_json, has_phases, is_spatial_scenario, parse_spatial_scenario,
    trajectory_csv, write_outputs,
};
use nalgebra::{Isometry3, Matrix6xX, UnitQuaternion, Vector3};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use rayon::prelude::*;
use std::path::Path;

/// A free-floating spatial robot read from URDF (`ffsr.SpatialRobot.from_urdf`).
///
/// Attributes: `name`, `ee_frame`, `dof`, `joint_names`, `joint_kinds` (`"revolute"` or
/// `"prismatic"`), `joint_units` (`"deg"` or `"m"`: the unit of each joint in `joints_deg`),
/// `body_names` and `masses` (kg, the welded bodies B0 (base)..Bn), `total_mass` (kg).
#[pyclass(frozen, module = "ffsr", name = "SpatialRobot")]
pub struct SpatialRobot {
    inner: RustRobot,
    /// Interface unit → SI per joint (π/180 or 1).
    scales: Vec<f64>,
}

impl SpatialRobot {
    fn new(inner: RustRobot) -> SpatialRobot {
        SpatialRobot { scales: joint_scales(&inner), inner }
    }

    /// `joints_deg` (interface units) → SI, with the count and finiteness checked.
    fn joints_si(&self, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
        let v = floats(obj, what)?;
        self.check_row(&v, what)?;
        Ok(v.iter().zip(&self.scales).map(|(a, s)| a * s).collect())
    }

    fn check_row(&self, v: &[f64], what: &str) -> PyResult<()> {
        let n = self.inner.dof();
        if v.len() != n {
            return Err(PyValueError::new_err(format!(
                "{what} needs {n} values for this robot ({}), got {}",
                joint_names(&self.inner),
                v.len()
            )));
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!("{what}: '{x}' is not a finite number")));
        }
        Ok(())
    }
}

/// `base_orientation_wxyz` (None: identity) as a unit quaternion, by the CLI's rules.
fn orientation_arg(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<UnitQuaternion<f64>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(UnitQuaternion::identity()) };
    let v = floats(obj, what)?;
    let v: [f64; 4] = v.try_into().map_err(|v: Vec<f64>| {
        PyValueError::new_err(format!("{what} needs 4 numbers [w, x, y, z], got {}", v.len()))
    })?;
    unit_quaternion_wxyz(v, what).map_err(value_error)
}

/// A 6×n matrix as a numpy (6, n) array.
fn matrix6<'py>(py: Python<'py>, m: &Matrix6xX<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = m.ncols();
    PyArray1::from_iter(py, (0..6).flat_map(|r| (0..n).map(move |c| m[(r, c)]))).reshape([6, n])
}

/// `{"position": (3,), "orientation_wxyz": (4,)}` of a frame (w ≥ 0, as the CLI prints it).
fn frame_dict<'py>(py: Python<'py>, f: &Isometry3<f64>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("position", read_only(PyArray1::from_slice(py, f.translation.vector.as_slice()))?)?;
    d.set_item("orientation_wxyz", read_only(PyArray1::from_slice(py, &wxyz(&f.rotation)))?)?;
    Ok(d)
}

/// A numpy array that its owner hands out again on every access: made read-only so that one
/// caller cannot change what the next one reads.
fn read_only<'py, T>(a: Bound<'py, T>) -> PyResult<Py<PyAny>> {
    let a = a.into_any();
    a.getattr("flags")?.setattr("writeable", false)?;
    Ok(a.unbind())
}

#[pymethods]
impl SpatialRobot {
    /// Reads a URDF robot. `path_or_text`: a path (`str` or `os.PathLike`; a `str` is a path
    /// when it names an existing file or has no `<`), read by the CLI's URDF loader (its
    /// input-file rules and URDF budget), or the URDF text itself (the same budget).
    /// `ee_frame`: the end-effector link [default: the chain's last link]. Raises
    /// `ValueError` with the CLI's message for a bad file.
    #[staticmethod]
    #[pyo3(signature = (path_or_text, ee_frame = None))]
    fn from_urdf(path_or_text: &Bound<'_, PyAny>, ee_frame: Option<&str>) -> PyResult<Self> {
        let is_str = path_or_text.is_instance_of::<PyString>();
        let arg = str_or_path(path_or_text)
            .ok_or_else(|| PyTypeError::new_err("path_or_text must be a str or an os.PathLike"))?;
        let is_path = !is_str || Path::new(&arg).exists() || !arg.contains('<');
        let robot = if is_path {
            ffsr_io::spatial::load_urdf(&arg, ee_frame)
        } else {
            ffsr::spatial::robot_from_urdf(&arg, ee_frame).context("invalid URDF text")
        };
        Ok(SpatialRobot::new(robot.map_err(value_error)?))
    }

    /// The robot's name (URDF `<robot name>`), or `None`.
    #[getter]
    fn name(&self) -> Option<&str> {
        self.inner.name()
    }
    /// The end-effector frame (a link name).
    #[getter]
    fn ee_frame(&self) -> &str {
        self.inner.ee_name()
    }
    /// Number of moving joints n.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    /// Names of the moving joints, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joints().iter().map(|j| j.name.clone()).collect()
    }
    /// `"revolute"` or `"prismatic"` per joint.
    #[getter]
    fn joint_kinds(&self) -> Vec<&'static str> {
        let kind = |k| if k == JointKind::Revolute { "revolute" } else { "prismatic" };
        self.inner.joints().iter().map(|j| kind(j.kind)).collect()
    }
    /// Unit of each joint's value in `joints_deg`: `"deg"` (revolute) or `"m"` (prismatic).
    #[getter]
    fn joint_units(&self) -> Vec<&'static str> {
        let unit = |k| if k == JointKind::Revolute { "deg" } else { "m" };
        self.inner.joints().iter().map(|j| unit(j.kind)).collect()
    }
    /// Names of the bodies B0 (base)..Bn (the URDF links whose frames they use).
    #[getter]
    fn body_names(&self) -> Vec<String> {
        self.inner.bodies().iter().map(|b| b.name.clone()).collect()
    }
    /// Masses of the bodies B0 (base)..Bn, kg (numpy (n+1,); fixed links welded in).
    #[getter]
    fn masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.inner.bodies().iter().map(|b| b.mass.mass))
    }
    /// Total mass, kg.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.inner.total_mass()
    }

    /// The kinematics of one configuration, the values of `ffsr eval --robot X.urdf`.
    ///
    /// `joints_deg`: n joint values (revolute in degrees, prismatic in metres; a sequence or
    /// 1-D array); `base_orientation_wxyz`: the base's unit quaternion [w, x, y, z] (norm 1 to
    /// 1e-6) [default: identity]. Returns a `SpatialEval`. Raises `ValueError` naming the
    /// argument for a wrong count, a non-finite number or a non-unit quaternion.
    #[pyo3(signature = (joints_deg, base_orientation_wxyz = None))]
    fn eval(
        &self,
        joints_deg: &Bound<'_, PyAny>,
        base_orientation_wxyz: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<SpatialEval> {
        let q = self.joints_si(joints_deg, "joints_deg")?;
        let orientation = orientation_arg(base_orientation_wxyz, "base_orientation_wxyz")?;
        let k = self.inner.kinematics(&orientation, &q).map_err(crate::convert::lib_error)?;
        let given = q.iter().zip(&self.scales).map(|(v, s)| v / s).collect();
        Ok(SpatialEval { k, joints: given, cache: Default::default() })
    }

    /// `eval` over many configurations (numpy in, numpy out, in parallel): `joints_deg` of
    /// shape (m, n); `base_orientation_wxyz` `None`, one quaternion (4,) or one per row (m, 4).
    /// Returns a `SpatialEvalBatch` whose arrays have a leading axis of length m; a bad row
    /// raises `ValueError` naming it (`row i`, from 0).
    #[pyo3(signature = (joints_deg, base_orientation_wxyz = None))]
    fn eval_many<'py>(
        &self,
        py: Python<'py>,
        joints_deg: PyArrayLike2<'py, f64, AllowTypeChange>,
        base_orientation_wxyz: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<SpatialEvalBatch> {
        let a = joints_deg.as_array();
        let (m, n) = a.dim();
        if n != self.inner.dof() {
            return Err(PyValueError::new_err(format!(
                "joints_deg must have {} columns (one per joint: {}), got shape ({m}, {n})",
                self.inner.dof(),
                joint_names(&self.inner)
            )));
        }
        let rows: Vec<Vec<f64>> = a.outer_iter().map(|r| r.to_vec()).collect();
        for (i, r) in rows.iter().enumerate() {
            self.check_row(r, &format!("joints_deg row {i}"))?;
        }
        let what = "base_orientation_wxyz";
        let orientations: Vec<UnitQuaternion<f64>> = match base_orientation_wxyz {
            Some(o)
                if !o.is_none()
                    && o.extract::<PyArrayLike2<'py, f64, AllowTypeChange>>().is_ok() =>
            {
                let o = o.extract::<PyArrayLike2<'py, f64, AllowTypeChange>>()?;
                let o = o.as_array();
                if o.dim() != (m, 4) {
                    return Err(PyValueError::new_err(format!(
                        "{what} must have shape (4,) or ({m}, 4), got {:?}",
                        o.shape()
                    )));
                }
                o.outer_iter()
                    .enumerate()
                    .map(|(i, r)| {
                        unit_quaternion_wxyz([r[0], r[1], r[2], r[3]], &format!("{what} row {i}"))
                            .map_err(value_error)
                    })
                    .collect::<PyResult<_>>()?
            }
            other => vec![orientation_arg(other, what)?; m],
        };
        let (robot, scales) = (&self.inner, &self.scales);
        let width = Record::width(n);
        let records = py.detach(|| {
            let mut out = vec![0.0; m * width];
            out.par_chunks_mut(width.max(1))
                .zip(rows.par_iter().zip(&orientations))
                .enumerate()
                .try_for_each(|(i, (o, (r, w)))| {
                    let q: Vec<f64> = r.iter().zip(scales).map(|(v, s)| v * s).collect();
                    let k = robot.kinematics(w, &q).map_err(|e| (i, e))?;
                    Record::write(&k, o);
                    Ok(())
                })
                .map(|()| out)
        });
        let records = records.map_err(|(i, e): (usize, ffsr::Error)| {
            PyValueError::new_err(format!("row {i}: {e}"))
        })?;
        SpatialEvalBatch::new(py, &records, m, n)
    }

    /// The base pose along a joint path, like `ffsr base-motion` (zero momentum, integrated on
    /// SO(3) × R³ through every sample with steps of at most `step` seconds).
    ///
    /// `t`: sample times (s, strictly increasing, ≥ 2); `q`, `qd`: (m, n) joint values and
    /// rates at the samples (degrees or metres; degrees/s or m/s), interpolated by cubic
    /// Hermite; `base_orientation_wxyz` at the first sample [identity]. Returns a dict equal to
    /// `ffsr base-motion --format json` (without `files`) plus `trajectory`: numpy columns
    /// named like base_motion.csv's (`t`, `base_x`…`base_qz`, `ee_x`…`ee_qz`).
    #[pyo3(signature = (t, q, qd, base_orientation_wxyz = None, step = 0.005))]
    fn base_motion<'py>(
        &self,
        py: Python<'py>,
        t: PyArrayLike1<'py, f64, AllowTypeChange>,
        q: PyArrayLike2<'py, f64, AllowTypeChange>,
        qd: PyArrayLike2<'py, f64, AllowTypeChange>,
        base_orientation_wxyz: Option<&Bound<'py, PyAny>>,
        step: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let times = t.as_array().to_vec();
        let n = self.inner.dof();
        let rows = |a: &PyArrayLike2<'py, f64, AllowTypeChange>, what: &str| {
            let a = a.as_array();
            if a.dim() != (times.len(), n) {
                return Err(PyValueError::new_err(format!(
                    "{what} must have shape ({}, {n}) (one row per time, one column per joint: \
                     {}), got {:?}",
                    times.len(),
                    joint_names(&self.inner),
                    a.shape()
                )));
            }
            Ok(a.outer_iter().map(|r| r.to_vec()).collect::<Vec<Vec<f64>>>())
        };
        let (q, qd) = (rows(&q, "q")?, rows(&qd, "qd")?);
        let start = orientation_arg(base_orientation_wxyz, "base_orientation_wxyz")?;
        if !(step.is_finite() && step > 0.0) {
            return Err(PyValueError::new_err(format!(
                "step must be a number of seconds > 0, got {step}"
            )));
        }
        let path = joint_path(&self.inner, times, q, qd, "(t, q, qd)").map_err(value_error)?;
        // The work budget of the planners: at most that many steps over the path.
        let span = path.times().last().copied().unwrap_or(0.0) - path.times()[0];
        if let Err(ffsr::Error::InvalidParameter { message, .. }) =
            ffsr::planner::step_budget(span, step)
        {
            return Err(PyValueError::new_err(format!("step {message}")));
        }
        let robot = &self.inner;
        let (json, rows) = py
            .detach(|| -> anyhow::Result<_> {
                let motion = robot.integrate_base_motion(&start, &path, step)?;
                let rows = motion_rows(robot, &path, &motion)?;
                Ok((motion_json(robot, &path, &motion, &[]), rows))
            })
            .map_err(value_error)?;
        let d = json_to_py(py, &json)?.cast_into::<PyDict>()?;
        d.del_item("files")?;
        let cols = PyDict::new(py);
        for (c, name) in MOTION_COLUMNS.iter().enumerate() {
            cols.set_item(name, PyArray1::from_iter(py, rows.iter().map(|r| r[c])))?;
        }
        d.set_item("trajectory", cols)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "SpatialRobot(name={:?}, dof={}, ee_frame={:?}, total_mass={})",
            self.inner.name().unwrap_or(""),
            self.inner.dof(),
            self.inner.ee_name(),
            self.inner.total_mass()
        )
    }
}

/// Arrays of a `SpatialEval`, built on first access.
#[derive(Default)]
struct EvalCache {
    pose: std::sync::OnceLock<Py<PyDict>>,
    base_pose: std::sync::OnceLock<Py<PyDict>>,
    jacobian: std::sync::OnceLock<Py<PyAny>>,
    jacobian_base: std::sync::OnceLock<Py<PyAny>>,
    base_velocity_map: std::sync::OnceLock<Py<PyAny>>,
}

/// The result of `SpatialRobot.eval`: the values of `ffsr eval --robot X.urdf --format json`.
///
/// Attributes: `joints_deg` (as given: degrees or metres), `pose` and `base_pose`
/// (`{"position": (3,) m, "orientation_wxyz": (4,)}`, inertial frame with its origin at the
/// system CoM), `jacobian` (J_g, numpy (6, n): rows ω_x, ω_y, ω_z [rad/s], v_x, v_y, v_z
/// [m/s], world axes, per unit rate (rad/s or m/s) of each joint: `[ω_e; v_e] = J_g q̇`),
/// `jacobian_base` (`diag(R0ᵀ, R0ᵀ) J_g`, base axes), `kappa` (κ), `base_velocity_map`
/// (B, (6, n): `[ω0; ṗ0] = B q̇`), `com` (system CoM (3,), m; zero up to rounding). The poses
/// and matrices are built once, on first access, and shared by later accesses (so their
/// arrays are read-only); `com` and `joints_deg` are new arrays on every access.
#[pyclass(frozen, module = "ffsr", name = "SpatialEval")]
pub struct SpatialEval {
    k: SpatialKinematics,
    joints: Vec<f64>,
    cache: EvalCache,
}

fn cached<'py, T>(
    py: Python<'py>,
    cell: &std::sync::OnceLock<Py<T>>,
    make: impl FnOnce() -> PyResult<Py<T>>,
) -> PyResult<Py<T>> {
    if let Some(v) = cell.get() {
        return Ok(v.clone_ref(py));
    }
    let v = make()?;
    Ok(cell.get_or_init(|| v).clone_ref(py))
}

#[pymethods]
impl SpatialEval {
    /// The joint values, as given (degrees or metres; numpy).
    #[getter]
    fn joints_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.joints)
    }
    /// End-effector pose `{"position", "orientation_wxyz"}` (m; unit quaternion, w ≥ 0).
    #[getter]
    fn pose(&self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        cached(py, &self.cache.pose, || Ok(frame_dict(py, &self.k.ee_pose)?.unbind()))
    }
    /// Base pose `{"position", "orientation_wxyz"}`.
    #[getter]
    fn base_pose(&self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        cached(py, &self.cache.base_pose, || Ok(frame_dict(py, &self.k.base_pose)?.unbind()))
    }
    /// J_g, numpy (6, n), rows ω then v, world axes.
    #[getter]
    fn jacobian(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        cached(py, &self.cache.jacobian, || read_only(matrix6(py, &self.k.jacobian)?))
    }
    /// J_g in base axes, numpy (6, n).
    #[getter]
    fn jacobian_base(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        cached(py, &self.cache.jacobian_base, || read_only(matrix6(py, &self.k.jacobian_base)?))
    }
    /// The base-velocity map B, numpy (6, n): `[ω0; ṗ0] = B q̇` (world axes).
    #[getter]
    fn base_velocity_map(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        cached(py, &self.cache.base_velocity_map, || {
            read_only(matrix6(py, &self.k.base_velocity_map)?)
        })
    }
    /// Singularity measure κ of J_g.
    #[getter]
    fn kappa(&self) -> f64 {
        self.k.kappa
    }
    /// System centre of mass, m (numpy (3,)).
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.k.com.as_slice())
    }
    fn __repr__(&self) -> String {
        let p: Vector3<f64> = self.k.ee_pose.translation.vector;
        format!(
            "SpatialEval(position=[{:.6}, {:.6}, {:.6}] m, kappa={})",
            p.x, p.y, p.z, self.k.kappa
        )
    }
}

/// The result of `SpatialRobot.eval_many` for m configurations (numpy, leading axis m).
///
/// Attributes: `pose`, `base_pose` (`{"position": (m, 3), "orientation_wxyz": (m, 4)}`),
/// `jacobian`, `jacobian_base`, `base_velocity_map` ((m, 6, n)), `kappa` ((m,)), `com`
/// ((m, 3)); row i equals `eval(joints_deg[i], …)`.
#[pyclass(frozen, module = "ffsr", name = "SpatialEvalBatch")]
pub struct SpatialEvalBatch {
    /// End-effector poses `{"position": (m, 3), "orientation_wxyz": (m, 4)}`.
    #[pyo3(get)]
    pose: Py<PyDict>,
    /// Base poses `{"position": (m, 3), "orientation_wxyz": (m, 4)}`.
    #[pyo3(get)]
    base_pose: Py<PyDict>,
    /// J_g, numpy (m, 6, n).
    #[pyo3(get)]
    jacobian: Py<PyAny>,
    /// J_g in base axes, numpy (m, 6, n).
    #[pyo3(get)]
    jacobian_base: Py<PyAny>,
    /// B, numpy (m, 6, n).
    #[pyo3(get)]
    base_velocity_map: Py<PyAny>,
    /// κ, numpy (m,).
    #[pyo3(get)]
    kappa: Py<PyAny>,
    /// System CoM, numpy (m, 3).
    #[pyo3(get)]
    com: Py<PyAny>,
    rows: usize,
}

/// The numbers of one configuration in `eval_many`'s row-major buffer: J_g, J̃_g and B
/// (6×n each, row-major), the end-effector and base frames (position, [w, x, y, z]), κ, CoM.
struct Record;

impl Record {
    const JACOBIAN: usize = 0;
    fn width(n: usize) -> usize {
        3 * 6 * n + 7 + 7 + 1 + 3
    }
    fn write(k: &SpatialKinematics, out: &mut [f64]) {
        let n = k.jacobian.ncols();
        let mut i = 0;
        let mut put = |v: f64| {
            out[i] = v;
            i += 1;
        };
        for m in [&k.jacobian, &k.jacobian_base, &k.base_velocity_map] {
            (0..6).for_each(|r| (0..n).for_each(|c| put(m[(r, c)])));
        }
        for f in [&k.ee_pose, &k.base_pose] {
            f.translation.vector.iter().for_each(|v| put(*v));
            wxyz(&f.rotation).into_iter().for_each(&mut put);
        }
        put(k.kappa);
        k.com.iter().for_each(|v| put(*v));
    }
}

impl SpatialEvalBatch {
    fn new(py: Python<'_>, records: &[f64], m: usize, n: usize) -> PyResult<SpatialEvalBatch> {
        let width = Record::width(n);
        // Column `offset..offset + len` of every record, stacked.
        let field = |offset: usize, len: usize| -> Vec<f64> {
            let mut v = Vec::with_capacity(m * len);
            for r in records.chunks_exact(width.max(1)) {
                v.extend_from_slice(&r[offset..offset + len]);
            }
            v
        };
        let matrix = |k: usize| -> PyResult<Py<PyAny>> {
            let v = field(Record::JACOBIAN + k * 6 * n, 6 * n);
            Ok(PyArray1::from_vec(py, v).reshape([m, 6, n])?.into_any().unbind())
        };
        let frame = |offset: usize| -> PyResult<Py<PyDict>> {
            let d = PyDict::new(py);
            d.set_item("position", PyArray1::from_vec(py, field(offset, 3)).reshape([m, 3])?)?;
            let o = PyArray1::from_vec(py, field(offset + 3, 4)).reshape([m, 4])?;
            d.set_item("orientation_wxyz", o)?;
            Ok(d.unbind())
        };
        let frames = 18 * n;
        Ok(SpatialEvalBatch {
            jacobian: matrix(0)?,
            jacobian_base: matrix(1)?,
            base_velocity_map: matrix(2)?,
            pose: frame(frames)?,
            base_pose: frame(frames + 7)?,
            kappa: PyArray1::from_vec(py, field(frames + 14, 1)).into_any().unbind(),
            com: PyArray1::from_vec(py, field(frames + 15, 3)).reshape([m, 3])?.into_any().unbind(),
            rows: m,
        })
    }
}

#[pymethods]
impl SpatialEvalBatch {
    fn __len__(&self) -> usize {
        self.rows
    }
}

/// The result of `ffsr.plan` on a URDF scenario (the CLI's spatial plan).
///
/// Attributes: `trajectory` (dict of numpy columns named exactly like trajectory.csv's: `t`,
/// `q{i}_deg` (prismatic `q{i}_m`), `qd{i}_deg_s` (`qd{i}_m_s`), `base_*`, `ee_*`,
/// `desired_*` (x, y, z, qw, qx, qy, qz), `kappa`, `error_position_m`,
/// `error_orientation_deg`, `damping`, the torque columns; NaN where the CSV's cells are
/// empty), `summary` (dict equal to `ffsr plan`'s summary.json), `limit_violations`,
/// `completed`, `stop_reason`; `write(out_dir)` writes the CLI's files.
#[pyclass(frozen, module = "ffsr", name = "SpatialPlan")]
pub struct SpatialPlan {
    /// The trajectory as numpy columns named like trajectory.csv's.
    #[pyo3(get)]
    trajectory: Py<PyDict>,
    /// A dict equal to `ffsr plan`'s summary.json.
    #[pyo3(get)]
    summary: Py<PyDict>,
    label: String,
    scenario: SpatialScenario,
    plan: Tracking,
}

#[pymethods]
impl SpatialPlan {
    /// The robot of the scenario.
    #[getter]
    fn robot(&self) -> SpatialRobot {
        SpatialRobot::new(self.scenario.robot.clone())
    }
    /// Whether the plan tracked the whole path.
    #[getter]
    fn completed(&self) -> bool {
        self.plan.completed()
    }
    /// Why the plan stopped early (summary.json's `stop_reason`), else `None`.
    #[getter]
    fn stop_reason(&self) -> Option<String> {
        self.plan.stop_reason()
    }
    /// summary.json's `limit_violations` (declared limits the plan does not keep), or `None`
    /// when the summary has none.
    #[getter]
    fn limit_violations<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.summary.bind(py).get_item("limit_violations")
    }
    /// Writes trajectory.csv, summary.json and the figures to `out_dir`, byte-identical to
    /// `ffsr plan --out out_dir`; returns the summary (dict).
    fn write<'py>(
        &self,
        py: Python<'py>,
        out_dir: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let dir = str_or_path(out_dir)
            .ok_or_else(|| PyTypeError::new_err("out_dir must be a str or an os.PathLike"))?;
        let summary = py
            .detach(|| write_outputs(Path::new(&dir), &self.label, &self.scenario, &self.plan))
            .map_err(value_error)?;
        json_to_py(py, &summary)
    }
    fn __repr__(&self) -> String {
        format!(
            "SpatialPlan(scenario={:?}, method={:?}, completed={}, records={})",
            self.label,
            self.scenario.tracking.method.name(),
            self.plan.completed(),
            self.plan.records.len()
        )
    }
}

/// The URDF scenario of `ffsr.plan`'s `scenario` argument (a path to a scenario file whose
/// robot is a URDF file, such TOML text or such a dict) as `(text, base folder, label)`, or
/// `None` for a planar scenario.
fn spatial_scenario_text(
    obj: &Bound<'_, PyAny>,
) -> PyResult<Option<(String, std::path::PathBuf, String)>> {
    if obj.is_none() {
        return Ok(None);
    }
    let urdf_robot =
        |v: &toml::Value| v.get("robot").and_then(|r| r.as_str()).is_some_and(|r| is_urdf(Some(r)));
    if obj.cast::<PyDict>().is_ok() {
        let value = py_to_toml(obj, "")?;
        if !urdf_robot(&value) {
            return Ok(None);
        }
        let text = toml::to_string(&value)
            .map_err(|e| PyValueError::new_err(format!("scenario dict: {e}")))?;
        return Ok(Some((text, ".".into(), "dict".into())));
    }
    let is_str = obj.is_instance_of::<PyString>();
    let Some(arg) = str_or_path(obj) else { return Ok(None) };
    if is_spatial_scenario(Some(&arg)) {
        let text = read_input_file(Path::new(&arg), "scenario file").map_err(value_error)?;
        let dir = Path::new(&arg).parent().unwrap_or(Path::new(".")).to_path_buf();
        return Ok(Some((text, dir, arg)));
    }
    if is_str
        && !Path::new(&arg).exists()
        && toml::from_str::<toml::Value>(&arg).is_ok_and(|v| urdf_robot(&v))
    {
        return Ok(Some((arg, ".".into(), "text".into())));
    }
    Ok(None)
}

/// Plans a scenario, like `ffsr plan`: a planar scenario gives a `Plan`, a URDF scenario (its
/// `robot` a `.urdf` file) a `SpatialPlan`.
///
/// `scenario`: a built-in name (`"paper"`, also for `None`, or `"paper-smooth"`), a scenario
/// file path (`str` or `os.PathLike`; a relative robot file in it is relative to the file),
/// scenario TOML text, or a dict with the file's structure. `method` (planar: `"none"`,
/// `"dls"`, `"qsm"`, `"lookahead"`, `"timescale"`, `"fixedbase"`; URDF: `"none"`, `"dls"`),
/// `feedback_gain` (1/s), `integrator` (`"rk4"`, `"euler"`; URDF robots: `"rk4"` only) and
/// `step` (s) override the scenario like the CLI's flags, and so does `target` (planar qsm's
/// reconfiguration target: `"max_kappa"`, `"nearest"`, `"lookahead"`). A plan that stops early
/// is returned like the CLI writes it (`completed` False, `stop_reason`); with `strict=True` it raises
/// `PlanError` with the stop reason instead. Raises `ValueError` for a bad scenario,
/// `PlanError` when planning cannot start (a singular initial state).
#[pyfunction]
#[pyo3(name = "plan", signature = (scenario = None, method = None, *, feedback_gain = None, integrator = None, step = None, target = None, strict = false))]
pub fn plan_any(
    scenario: Option<&Bound<'_, PyAny>>,
    method: Option<&str>,
    feedback_gain: Option<f64>,
    integrator: Option<&str>,
    step: Option<f64>,
    target: Option<&str>,
    strict: bool,
) -> PyResult<Py<PyAny>> {
    let o = Overrides { method, feedback_gain, integrator, step, target, strict };
    Python::attach(|py| plan_with(py, scenario, &o))
}

/// [`plan_any`] with its overrides.
fn plan_with(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyAny>>,
    o: &Overrides<'_>,
) -> PyResult<Py<PyAny>> {
    let Overrides { method, feedback_gain, integrator, step, target, strict } = *o;
    let spatial = match scenario {
        Some(s) => spatial_scenario_text(s)?,
        None => None,
    };
    let Some((text, dir, label)) = spatial else {
        let p = crate::plan::plan(py, scenario, o)?;
        return Ok(Py::new(py, p)?.into_any());
    };
    if target.is_some() {
        return Err(PyValueError::new_err("target is an option of planar qsm plans"));
    }
    let over = enum_arg::<MethodName>(method)?;
    if enum_arg::<IntegratorName>(integrator)?.is_some_and(|i| i != IntegratorName::Rk4) {
        return Err(PyValueError::new_err(
            "URDF robots are integrated with rk4 (joints) and RKMK4 (base orientation) only",
        ));
    }
    let mut s = parse_spatial_scenario(&text, &dir, over).map_err(|e| {
        let what = match label.as_str() {
            "dict" | "text" => "invalid scenario".to_string(),
            file => format!("invalid scenario file {file}"),
        };
        value_error(e.context(what))
    })?;
    if let Some(k) = feedback_gain {
        if !(k.is_finite() && k >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "feedback_gain must be a finite number >= 0, got {k}"
            )));
        }
        s.tracking.feedback_gain = k;
    }
    if let Some(h) = step {
        if !(h.is_finite() && h > 0.0) {
            return Err(PyValueError::new_err(format!(
                "step must be a finite number > 0, got {h}"
            )));
        }
        s.tracking.step = h;
    }
    let plan = py.detach(|| s.robot.track(&s.tracking)).map_err(run_error)?;
    if strict && let Some(reason) = plan.stop_reason() {
        return Err(PlanError::new_err(reason));
    }
    let (summary, csv) = py
        .detach(|| -> anyhow::Result<_> {
            let dynamics =
                ffsr_io::spatial_torques::plan_dynamics(&s.robot, &plan, s.tracking.step)?;
            let summary = full_summary_json(&label, &s, &plan, dynamics.as_ref());
            let phases = has_phases(&s.tracking);
            Ok((summary, trajectory_csv(&s.robot, &plan, dynamics.as_ref(), phases)))
        })
        .map_err(value_error)?;
    let summary = json_to_py(py, &summary)?.cast_into::<PyDict>()?.unbind();
    let trajectory = csv_columns(py, &csv)?.unbind();
    let p = SpatialPlan { trajectory, summary, label, scenario: s, plan };
    Ok(Py::new(py, p)?.into_any())
}

/// The columns of the CLI's trajectory.csv text (numbers written with full precision, so
/// they read back exactly; an empty cell is NaN).
fn csv_columns<'py>(py: Python<'py>, csv: &str) -> PyResult<Bound<'py, PyDict>> {
    let mut lines = csv.lines();
    let names: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for line in lines {
        for (c, cell) in cols.iter_mut().zip(line.split(',')) {
            c.push(if cell.is_empty() { f64::NAN } else { cell.parse().unwrap_or(f64::NAN) });
        }
    }
    let d = PyDict::new(py);
    for (name, c) in names.iter().zip(cols) {
        d.set_item(name, PyArray1::from_vec(py, c))?;
    }
    Ok(d)
}
