//! `ffsr.Robot` and its kinematics (`eval`, `eval_many`).

use crate::convert::{degrees, floats, lib_error, pose_dict, py_to_toml, str_or_path, value_error};
use ffsr::State;
use ffsr_io::robot::{load_robot, parse_robot};
use ffsr_io::robot_file::RobotFile;
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;
use serde::Deserialize;
use std::path::Path;

/// A planar free-floating space robot: a base and a chain of revolute links.
///
/// Units: kg, kg m², m; the robot file format of the CLI (docs/src/file-formats.md, "Robot file").
/// Build one with `Robot.paper()`, `Robot.from_toml(path_or_text)` or
/// `Robot(base={"mass": …, "inertia": …, "joint_offset": …},
/// links=[{"mass": …, "inertia": …, "length": …, "com": …}, …], name=None)`; a link may
/// have `"angle_range_deg": [min, max]` (degrees), the range of its joint angle.
/// Invalid parameters raise `ValueError` naming the field, with the CLI's message (e.g.
/// `link[2].mass must be in [1e-9, 1e9] kg, got -1`,
/// `link[2].angle_range_deg must have min < max, got [10, -10]`).
#[pyclass(frozen, module = "ffsr", name = "Robot")]
pub struct Robot {
    pub inner: ffsr::Robot,
}

#[pymethods]
impl Robot {
    #[new]
    #[pyo3(signature = (base, links, name = None))]
    fn new(
        base: &Bound<'_, PyAny>,
        links: &Bound<'_, PyAny>,
        name: Option<String>,
    ) -> PyResult<Robot> {
        let mut table = toml::Table::new();
        if let Some(n) = name {
            table.insert("name".into(), toml::Value::String(n));
        }
        table.insert("base".into(), py_to_toml(base, "base")?);
        if !(links.is_instance_of::<PyList>() || links.is_instance_of::<pyo3::types::PyTuple>()) {
            return Err(PyTypeError::new_err("links must be a list of dicts"));
        }
        // The robot file names the list `link` (one `[[link]]` table per link).
        table.insert("link".into(), py_to_toml(links, "link")?);
        let file = RobotFile::deserialize(toml::Value::Table(table)).map_err(|e| {
            PyValueError::new_err(format!("invalid robot: {}", e.to_string().trim_end()))
        })?;
        let inner = file.into_robot().map_err(lib_error)?;
        Ok(Robot { inner })
    }

    /// The paper's robot (Table 1, reconstructed: base and three slender links).
    #[staticmethod]
    fn paper() -> Robot {
        Robot { inner: ffsr::Robot::paper() }
    }

    /// A robot from a robot file path (`str` or `os.PathLike`), a built-in preset name
    /// (`"paper"`), or TOML text (the CLI's robot file format).
    #[staticmethod]
    fn from_toml(path_or_text: &Bound<'_, PyAny>) -> PyResult<Robot> {
        let text = str_or_path(path_or_text)
            .ok_or_else(|| PyTypeError::new_err("from_toml takes a str or an os.PathLike"))?;
        let is_path_like = !path_or_text.is_instance_of::<pyo3::types::PyString>();
        let looks_like_toml = text.contains('\n') || text.contains('=') || text.contains('[');
        let inner = if is_path_like || Path::new(&text).exists() || !looks_like_toml {
            load_robot(Some(&text))
        } else {
            parse_robot(&text, "(TOML text)")
        }
        .map_err(value_error)?;
        Ok(Robot { inner })
    }

    /// The robot's name (`None` when unnamed).
    #[getter]
    fn name(&self) -> Option<String> {
        self.inner.name().map(str::to_string)
    }

    /// Number of joints `n`.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// Total mass, kg.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.inner.total_mass()
    }

    /// `{"mass", "inertia", "joint_offset"}` of the base.
    #[getter]
    fn base<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let b = self.inner.base();
        let d = PyDict::new(py);
        d.set_item("mass", b.mass)?;
        d.set_item("inertia", b.inertia)?;
        d.set_item("joint_offset", b.joint_offset)?;
        Ok(d)
    }

    /// `[{"mass", "inertia", "length", "com"}, …]` of the links, base outwards, with
    /// `"angle_range_deg": [min, max]` on a link whose joint has a range (the robot file's
    /// fields, so `Robot(base=r.base, links=r.links)` rebuilds the robot).
    #[getter]
    fn links<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for (l, range) in self.inner.links().iter().zip(self.inner.joint_ranges()) {
            let d = PyDict::new(py);
            d.set_item("mass", l.mass)?;
            d.set_item("inertia", l.inertia)?;
            d.set_item("length", l.length)?;
            d.set_item("com", l.com)?;
            if let Some(r) = range {
                d.set_item("angle_range_deg", range_deg(py, r)?)?;
            }
            list.append(d)?;
        }
        Ok(list)
    }

    /// The range of each joint angle θ_j, `[min, max]` in degrees, or `None` where the joint
    /// is unbounded; one entry per joint (the robot file's `link[j].angle_range_deg`).
    #[getter]
    fn joint_ranges_deg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for r in self.inner.joint_ranges() {
            match r {
                Some(r) => list.append(range_deg(py, r)?)?,
                None => list.append(py.None())?,
            }
        }
        Ok(list)
    }

    /// The robot with ranges of its joint angles: `ranges_deg` has one entry per joint,
    /// `[min, max]` in degrees or `None` (unbounded); the ranges replace any the robot had.
    /// The library's checks (ends finite, within ±360°, `min < max`) raise `ValueError`
    /// with the robot file's field name, e.g. `link[2].angle_range_deg must have min < max,
    /// got [10, -10]`. The planner keeps every plan inside the ranges (docs/src/limits.md, "Joint ranges in the planner").
    fn with_joint_ranges(&self, ranges_deg: &Bound<'_, PyAny>) -> PyResult<Robot> {
        if ranges_deg.is_instance_of::<pyo3::types::PyString>() {
            return Err(PyTypeError::new_err("ranges_deg must be a sequence, not str"));
        }
        let items: Vec<Bound<'_, PyAny>> = ranges_deg
            .try_iter()
            .map_err(|_| {
                PyTypeError::new_err("ranges_deg must be a sequence (one entry per joint)")
            })?
            .collect::<PyResult<_>>()?;
        let mut ranges = Vec::with_capacity(items.len());
        for (j, item) in items.iter().enumerate() {
            if item.is_none() {
                ranges.push(None);
                continue;
            }
            let what = format!("ranges_deg[{}]", j + 1);
            let v = floats(item, &what)?;
            let [lo, hi] = v[..] else {
                return Err(PyValueError::new_err(format!(
                    "{what} must be None or [min, max] in degrees, got {} values",
                    v.len()
                )));
            };
            ranges
                .push(Some(ffsr::model::JointRange { min: lo.to_radians(), max: hi.to_radians() }));
        }
        let inner = self.inner.clone().with_joint_ranges(ranges).map_err(lib_error)?;
        Ok(Robot { inner })
    }

    /// Virtual-manipulator lengths `b̂0, L̂1..L̂n`, m (numpy, shape (n+1,)).
    #[getter]
    fn virtual_lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.virtual_lengths())
    }

    /// Pose, generalized Jacobian, κ and momentum row of one configuration.
    ///
    /// `base_attitude_deg`: φ0 in degrees; `joints_deg`: θ1..θn in degrees (a sequence or
    /// 1-D array). Returns an `Eval`. Raises `ValueError` for a wrong number of joints or
    /// non-finite numbers.
    fn eval(
        slf: &Bound<'_, Self>,
        base_attitude_deg: f64,
        joints_deg: &Bound<'_, PyAny>,
    ) -> PyResult<Eval> {
        // Finite angles beyond the CLI's bound are refused here; non-finite ones get the
        // library's message (naming the base attitude or the joint angles).
        let bounded =
            |v: f64, what: &str| if v.is_finite() { degrees(v, what) } else { Ok(v.to_radians()) };
        let joints = floats(joints_deg, "joints_deg")?
            .into_iter()
            .enumerate()
            .map(|(i, v)| bounded(v, &format!("joints_deg[{}]", i + 1)))
            .collect::<PyResult<Vec<f64>>>()?;
        let state = State::new(bounded(base_attitude_deg, "base_attitude_deg")?, joints);
        Eval::new(slf, state)
    }

    /// `eval` over many configurations at once (numpy in, numpy out, no per-row Python
    /// objects): `joints_deg` of shape (m, n), `base_attitude_deg` a number or shape (m,).
    ///
    /// Returns an `EvalBatch` whose arrays have a leading axis of length m.
    fn eval_many<'py>(
        &self,
        py: Python<'py>,
        base_attitude_deg: &Bound<'py, PyAny>,
        joints_deg: PyArrayLike2<'py, f64, AllowTypeChange>,
    ) -> PyResult<EvalBatch> {
        let q = joints_deg.as_array();
        let (m, n) = q.dim();
        if n != self.inner.dof() {
            return Err(PyValueError::new_err(format!(
                "joints_deg must have {} columns (one per joint), got shape ({m}, {n})",
                self.inner.dof()
            )));
        }
        let base: Vec<f64> = if let Ok(v) = base_attitude_deg.extract::<f64>() {
            vec![v; m]
        } else {
            let a =
                base_attitude_deg.extract::<PyArrayLike1<'py, f64, AllowTypeChange>>().map_err(
                    |_| PyTypeError::new_err("base_attitude_deg must be a number or a 1-D array"),
                )?;
            let v = a.as_array().to_vec();
            if v.len() != m {
                return Err(PyValueError::new_err(format!(
                    "base_attitude_deg has {} values for {m} joint rows",
                    v.len()
                )));
            }
            v
        };
        let joints: Vec<f64> = q.iter().copied().collect();
        // (Non-finite values get the library's per-row message.)
        for (i, v) in joints.iter().enumerate().filter(|(_, v)| v.is_finite()) {
            degrees(*v, &format!("joints_deg[{}, {}]", i / n.max(1), i % n.max(1)))?;
        }
        for (i, v) in base.iter().enumerate().filter(|(_, v)| v.is_finite()) {
            degrees(*v, &format!("base_attitude_deg[{i}]"))?;
        }
        let robot = &self.inner;
        let out = py
            .detach(|| batch(robot, &base, &joints, m, n))
            .map_err(|(row, e)| PyValueError::new_err(format!("row {row}: {}", e)))?;
        let radians = joints.iter().map(|v| v.to_radians()).collect();
        EvalBatch::from_columns(py, out, m, n, robot.clone(), radians)
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, dof={}, total_mass={})",
            self.inner.name().unwrap_or(""),
            self.inner.dof(),
            self.inner.total_mass()
        )
    }
}

/// The result of `Robot.eval`: one configuration's kinematics.
///
/// Attributes: `base_attitude_deg`, `joints_deg`, `pose` (`{"attitude_deg", "x", "y"}`, the
/// end-effector), `jacobian` (numpy (3, n): rows φ_e [rad/s], x, y [m/s] per rad/s of each
/// joint), `det` (det J_g, three-link robots, else `None`), `kappa` (|det J_g| or `None`),
/// `momentum_row` (`{"base": I_ω, "joints": I_θ}`, kg m²), `virtual_lengths` (m),
/// `reduced_inertia` (numpy (n, n), kg m²: `H*`, the joint-space inertia under zero momentum).
/// The values of `ffsr eval --format json`.
#[pyclass(frozen, module = "ffsr", name = "Eval")]
pub struct Eval {
    state: State,
    pose: ffsr::Pose,
    /// Row-major 3×n.
    jacobian: Vec<f64>,
    det: Option<f64>,
    row_base: f64,
    row_joints: Vec<f64>,
    /// The robot (for `virtual_lengths`, built on access).
    robot: Py<Robot>,
}

impl Eval {
    fn new(owner: &Bound<'_, Robot>, state: State) -> PyResult<Eval> {
        let robot = &owner.get().inner;
        robot.check_state(&state).map_err(lib_error)?;
        let n = robot.dof();
        let jac = robot.jacobian(&state);
        let jacobian = (0..3).flat_map(|r| (0..n).map(move |c| (r, c))).map(|i| jac[i]).collect();
        // As `ffsr eval`: the determinant of the 3×3 J_g just computed.
        let det = (n == 3).then(|| jac.fixed_view::<3, 3>(0, 0).determinant());
        let row = robot.momentum_row(&state);
        Ok(Eval {
            pose: robot.pose(&state),
            jacobian,
            det,
            row_base: row.base,
            row_joints: row.joints,
            robot: owner.clone().unbind(),
            state,
        })
    }
}

#[pymethods]
impl Eval {
    /// φ0, degrees.
    #[getter]
    fn base_attitude_deg(&self) -> f64 {
        self.state.base_attitude.to_degrees()
    }
    /// θ1..θn, degrees (numpy).
    #[getter]
    fn joints_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.state.joints.iter().map(|v| v.to_degrees()))
    }
    /// End-effector pose `{"attitude_deg", "x", "y"}` (degrees, m).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        pose_dict(py, &self.pose)
    }
    /// Generalized Jacobian J_g, numpy (3, n).
    #[getter]
    fn jacobian<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        PyArray1::from_slice(py, &self.jacobian).reshape([3, self.state.joints.len()])
    }
    /// det J_g (three-link robots; else `None`).
    #[getter]
    fn det(&self) -> Option<f64> {
        self.det
    }
    /// κ = |det J_g| (three-link robots; else `None`).
    #[getter]
    fn kappa(&self) -> Option<f64> {
        self.det.map(f64::abs)
    }
    /// Momentum row `{"base": I_ω, "joints": numpy I_θ}` (kg m²): `I_ω φ̇0 + I_θ·θ̇ = 0`.
    #[getter]
    fn momentum_row<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("base", self.row_base)?;
        d.set_item("joints", PyArray1::from_slice(py, &self.row_joints))?;
        Ok(d)
    }
    /// Virtual-manipulator lengths `b̂0, L̂1..L̂n`, m (numpy).
    #[getter]
    fn virtual_lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.robot.get().inner.virtual_lengths())
    }
    /// Reduced joint-space inertia `H*(θ)`, numpy (n, n), kg m² (symmetric positive definite;
    /// `T = ½ θ̇ᵀ H* θ̇` under zero momentum, `τ = H* θ̈ + c*`). Computed on access.
    #[getter]
    fn reduced_inertia<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let h = self.robot.get().inner.reduced_inertia(&self.state.joints);
        let n = self.state.joints.len();
        // nalgebra stores column-major; H* is symmetric, but keep the row order explicit.
        let rows: Vec<f64> =
            (0..n).flat_map(|r| (0..n).map(move |c| (r, c))).map(|i| h[i]).collect();
        PyArray1::from_vec(py, rows).reshape([n, n])
    }
    fn __repr__(&self) -> String {
        format!(
            "Eval(pose=({:.6}°, {:.6} m, {:.6} m), kappa={})",
            self.pose.attitude.to_degrees(),
            self.pose.x,
            self.pose.y,
            self.det.map_or("None".to_string(), |d| d.abs().to_string())
        )
    }
}

/// The result of `Robot.eval_many` for m configurations (numpy arrays, leading axis m).
///
/// Attributes: `pose` (`{"attitude_deg", "x", "y"}` of shape (m,) each), `jacobian`
/// (m, 3, n), `det` and `kappa` ((m,), three-link robots, else `None`), `momentum_row`
/// (`{"base": (m,), "joints": (m, n)}`), `reduced_inertia` ((m, n, n), kg m²; computed in
/// parallel on first access, so sweeps that do not need it do not pay for it).
#[pyclass(frozen, module = "ffsr", name = "EvalBatch")]
pub struct EvalBatch {
    /// End-effector poses `{"attitude_deg", "x", "y"}`, numpy (m,) each (degrees, m).
    #[pyo3(get)]
    pose: Py<PyDict>,
    /// Generalized Jacobians J_g, numpy (m, 3, n) (rows φ_e, x, y per rad/s of each joint).
    #[pyo3(get)]
    jacobian: Py<PyAny>,
    /// det J_g, numpy (m,) (three-link robots; else `None`).
    #[pyo3(get)]
    det: Option<Py<PyAny>>,
    /// κ = |det J_g|, numpy (m,) (three-link robots; else `None`).
    #[pyo3(get)]
    kappa: Option<Py<PyAny>>,
    /// Momentum rows `{"base": I_ω (m,), "joints": I_θ (m, n)}`, kg m².
    #[pyo3(get)]
    momentum_row: Py<PyDict>,
    robot: ffsr::Robot,
    /// Row-major m×n joint angles, rad (for `reduced_inertia`).
    joints: Vec<f64>,
    inertia: std::sync::OnceLock<Py<PyAny>>,
}

#[pymethods]
impl EvalBatch {
    fn __len__(&self, py: Python<'_>) -> PyResult<usize> {
        self.jacobian.bind(py).len()
    }

    /// `H*` of every state, numpy (m, n, n), kg m² (as `Eval.reduced_inertia`).
    #[getter]
    fn reduced_inertia(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        if let Some(a) = self.inertia.get() {
            return Ok(a.clone_ref(py));
        }
        let n = self.robot.dof();
        let m = self.joints.len().checked_div(n).unwrap_or(0);
        let (robot, joints) = (&self.robot, &self.joints);
        let data = py.detach(|| {
            let mut out = vec![0.0; m * n * n];
            out.par_chunks_mut((n * n).max(1)).enumerate().for_each(|(i, o)| {
                let h = robot.reduced_inertia(&joints[i * n..(i + 1) * n]);
                for r in 0..n {
                    for c in 0..n {
                        o[r * n + c] = h[(r, c)];
                    }
                }
            });
            out
        });
        let a = PyArray1::from_vec(py, data).reshape([m, n, n])?.into_any().unbind();
        Ok(self.inertia.get_or_init(|| a).clone_ref(py))
    }
}

/// Column buffers of a batch.
struct Columns {
    attitude_deg: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    jacobian: Vec<f64>,
    det: Vec<f64>,
    row_base: Vec<f64>,
    row_joints: Vec<f64>,
}

/// The kinematics of `m` states (row-major `joints_deg`, m×n), in parallel over rows with the
/// same calls as [`Eval::new`]. A bad row is reported as `(row index, error)`.
fn batch(
    robot: &ffsr::Robot,
    base_deg: &[f64],
    joints_deg: &[f64],
    m: usize,
    n: usize,
) -> Result<Columns, (usize, ffsr::Error)> {
    let three = n == 3;
    let mut c = Columns {
        attitude_deg: vec![0.0; m],
        x: vec![0.0; m],
        y: vec![0.0; m],
        jacobian: vec![0.0; m * 3 * n],
        det: vec![0.0; if three { m } else { 0 }],
        row_base: vec![0.0; m],
        row_joints: vec![0.0; m * n],
    };
    const CHUNK: usize = 4096;
    let det_chunks: Vec<&mut [f64]> = if three {
        c.det.chunks_mut(CHUNK).collect()
    } else {
        (0..m.div_ceil(CHUNK)).map(|_| &mut [][..]).collect()
    };
    c.attitude_deg
        .par_chunks_mut(CHUNK)
        .zip(c.x.par_chunks_mut(CHUNK))
        .zip(c.y.par_chunks_mut(CHUNK))
        .zip(c.jacobian.par_chunks_mut(CHUNK * 3 * n))
        .zip(det_chunks)
        .zip(c.row_base.par_chunks_mut(CHUNK))
        .zip(c.row_joints.par_chunks_mut(CHUNK * n))
        .enumerate()
        .try_for_each(|(k, ((((((att, x), y), jac), det), rb), rj))| {
            for i in 0..att.len() {
                let row = k * CHUNK + i;
                let joints = joints_deg[row * n..(row + 1) * n].iter().map(|v| v.to_radians());
                let state = State::new(base_deg[row].to_radians(), joints.collect());
                robot.check_state(&state).map_err(|e| (row, e))?;
                let p = robot.pose(&state);
                (att[i], x[i], y[i]) = (p.attitude.to_degrees(), p.x, p.y);
                let j = robot.jacobian(&state);
                for r in 0..3 {
                    for col in 0..n {
                        jac[(i * 3 + r) * n + col] = j[(r, col)];
                    }
                }
                if three {
                    det[i] = j.fixed_view::<3, 3>(0, 0).determinant();
                }
                let mr = robot.momentum_row(&state);
                rb[i] = mr.base;
                rj[i * n..(i + 1) * n].copy_from_slice(&mr.joints);
            }
            Ok(())
        })?;
    Ok(c)
}

impl EvalBatch {
    fn from_columns(
        py: Python<'_>,
        c: Columns,
        m: usize,
        n: usize,
        robot: ffsr::Robot,
        joints: Vec<f64>,
    ) -> PyResult<EvalBatch> {
        let pose = PyDict::new(py);
        pose.set_item("attitude_deg", PyArray1::from_vec(py, c.attitude_deg))?;
        pose.set_item("x", PyArray1::from_vec(py, c.x))?;
        pose.set_item("y", PyArray1::from_vec(py, c.y))?;
        let jacobian = PyArray1::from_vec(py, c.jacobian).reshape([m, 3, n])?.into_any().unbind();
        let (det, kappa) = if n == 3 {
            let kappa: Vec<f64> = c.det.iter().map(|d| d.abs()).collect();
            (
                Some(PyArray1::from_vec(py, c.det).into_any().unbind()),
                Some(PyArray1::from_vec(py, kappa).into_any().unbind()),
            )
        } else {
            (None, None)
        };
        let row = PyDict::new(py);
        row.set_item("base", PyArray1::from_vec(py, c.row_base))?;
        row.set_item("joints", PyArray1::from_vec(py, c.row_joints).reshape([m, n])?)?;
        Ok(EvalBatch {
            pose: pose.unbind(),
            jacobian,
            det,
            kappa,
            momentum_row: row.unbind(),
            robot,
            joints,
            inertia: std::sync::OnceLock::new(),
        })
    }
}

/// A joint range as `[min, max]` in degrees.
fn range_deg<'py>(py: Python<'py>, r: &ffsr::model::JointRange) -> PyResult<Bound<'py, PyList>> {
    PyList::new(py, [r.min.to_degrees(), r.max.to_degrees()])
}

/// Extracts the robot of a `Robot` argument.
pub fn robot_ref<'a>(robot: &'a Bound<'_, Robot>) -> &'a ffsr::Robot {
    &robot.get().inner
}

/// A degree argument of the analysis functions in radians ([`degrees`]: the CLI's bound).
pub fn deg_arg(v: f64, what: &str) -> PyResult<f64> {
    degrees(v, what)
}
