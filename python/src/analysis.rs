//! Analyses of a robot: singular surface, IK, max-κ base attitude, no-QSM classification.
//! Results are dicts with the keys of the CLI's `--format json` output of the matching
//! command (`surface`, `ik`, `best-attitude`, `no-qsm-region --pose`); angles in degrees.

use crate::convert::{floats, lib_error, pose_arg, pose_dict};
use crate::robot::{Robot, deg_arg, robot_ref};
use ffsr::ik::{Branch, position_ik};
use ffsr::max_kappa::{MaxKappaOptions, best_attitude as best, local_maxima};
use ffsr::no_qsm::{QsmClass, classify_pose as classify};
use ffsr::singularity::{SurfaceOptions, singular_surface as surface};
use ffsr::{Error, State};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

fn degrees<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_iter(py, v.iter().map(|a| a.to_degrees()))
}

/// (k, 2) numpy array of `(θ1, θ2)` points in degrees.
fn points_deg<'py>(py: Python<'py>, pts: &[(f64, f64)]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = pts.iter().flat_map(|p| [p.0.to_degrees(), p.1.to_degrees()]).collect();
    Ok(PyArray1::from_vec(py, flat).reshape([pts.len(), 2])?.into_any())
}

/// The singular surface `M(θ1, θ2) = 0` (every θ3) of a three-link robot (paper Sec. 4).
///
/// `step_deg`: θ1 column step in (0, 180], rounded down to divide 360 (the CLI's `--step`).
/// Returns `{"theta1_step_deg", "coefficients" (c1..c5 of Eq. 31), "roots" (numpy (k, 2):
/// θ1, θ2 in degrees), "branches" (list of numpy (p, 2) polylines in degrees)}`.
#[pyfunction]
#[pyo3(signature = (robot, step_deg = 2.0))]
pub fn singular_surface<'py>(
    py: Python<'py>,
    robot: &Bound<'py, Robot>,
    step_deg: f64,
) -> PyResult<Bound<'py, PyDict>> {
    if !(step_deg.is_finite() && step_deg > 0.0 && step_deg <= 180.0) {
        return Err(PyValueError::new_err(format!(
            "step_deg must be a number of degrees in (0, 180], got {step_deg}"
        )));
    }
    let r = robot_ref(robot);
    let opts = SurfaceOptions { step: step_deg.to_radians(), ..SurfaceOptions::default() };
    let s = py.detach(|| surface(r, &opts, None)).map_err(lib_error)?;
    let d = PyDict::new(py);
    d.set_item("theta1_step_deg", s.step.to_degrees())?;
    d.set_item("coefficients", s.function.coefficients().to_vec())?;
    d.set_item("roots", points_deg(py, &s.roots)?)?;
    let branches = PyList::empty(py);
    for b in &s.branches {
        branches.append(points_deg(py, b)?)?;
    }
    d.set_item("branches", branches)?;
    Ok(d)
}

/// Joint angles of an end-effector pose at a given base attitude, both elbow branches
/// (virtual-manipulator position IK, Eqs. 46–69).
///
/// `pose`: `(attitude_deg, x, y)` or `{"attitude_deg", "x", "y"}`. An unreachable pose is an
/// answer, not an error: `reachable` is `False`, `solutions` empty and `reason` says why.
/// Returns `{"pose", "base_attitude_deg", "reachable", "solutions": [{"branch" (+1/−1),
/// "joints_deg" (numpy), "kappa"}], "reason"}`.
#[pyfunction]
pub fn ik<'py>(
    py: Python<'py>,
    robot: &Bound<'py, Robot>,
    pose: &Bound<'py, PyAny>,
    base_attitude_deg: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let r = robot_ref(robot);
    r.require_three_links().map_err(lib_error)?;
    let p = pose_arg(pose)?;
    let phi0 = deg_arg(base_attitude_deg, "base_attitude_deg")?;
    let solutions = PyList::empty(py);
    let mut reason = None;
    for branch in Branch::BOTH {
        match position_ik(r, &p, phi0, branch) {
            Ok(state) => {
                let s = PyDict::new(py);
                s.set_item("branch", branch.sign())?;
                s.set_item("joints_deg", degrees(py, &state.joints))?;
                s.set_item("kappa", r.kappa(&state).map_err(lib_error)?)?;
                solutions.append(s)?;
            }
            // Both branches share the reach condition, so one reason serves both.
            Err(Error::Unreachable { reason: why }) => reason = Some(why),
            Err(e) => return Err(lib_error(e)),
        }
    }
    let d = PyDict::new(py);
    d.set_item("pose", pose_dict(py, &p)?)?;
    d.set_item("base_attitude_deg", base_attitude_deg)?;
    d.set_item("reachable", !solutions.is_empty())?;
    d.set_item("solutions", solutions)?;
    d.set_item("reason", reason)?;
    Ok(d)
}

/// The base attitude and joints that maximise κ at an end-effector pose (max-κ module,
/// Sec. 5.3.2).
///
/// `pose`: `(attitude_deg, x, y)` or a dict; may be `None` when `current` is given (its pose).
/// `current`: `(base_attitude_deg, joints_deg)` of the current configuration, which must be at
/// the pose: it breaks the tie between the branches by the smallest reconfiguration and the
/// answer is unwrapped towards it. `grid_step_deg`: coarse grid of the search.
/// Returns `{"pose", "base_attitude_deg", "joints_deg", "branch", "kappa", "amplitude_deg"
/// (with `current`), "local_maxima": [{"branch", "base_attitude_deg", "joints_deg",
/// "kappa"}]}`.
#[pyfunction]
#[pyo3(signature = (robot, pose = None, current = None, grid_step_deg = 1.0))]
pub fn best_attitude<'py>(
    py: Python<'py>,
    robot: &Bound<'py, Robot>,
    pose: Option<&Bound<'py, PyAny>>,
    current: Option<(f64, Bound<'py, PyAny>)>,
    grid_step_deg: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let r = robot_ref(robot);
    r.require_three_links().map_err(lib_error)?;
    let current = match current {
        None => None,
        Some((phi0, q)) => {
            let q = floats(&q, "current joints_deg")?.into_iter().map(f64::to_radians).collect();
            let s = State::new(deg_arg(phi0, "current base_attitude_deg")?, q);
            r.check_state(&s).map_err(lib_error)?;
            Some(s)
        }
    };
    let p = match (pose, &current) {
        (Some(p), _) if !p.is_none() => pose_arg(p)?,
        (_, Some(c)) => r.pose(c),
        _ => return Err(PyValueError::new_err("give a pose (or the current configuration)")),
    };
    let opts = MaxKappaOptions {
        grid_step: deg_arg(grid_step_deg, "grid_step_deg")?,
        ..MaxKappaOptions::default()
    };
    let (b, maxima) = py
        .detach(|| {
            Ok::<_, Error>((best(r, &p, current.as_ref(), &opts)?, local_maxima(r, &p, &opts)?))
        })
        .map_err(lib_error)?;
    let d = PyDict::new(py);
    d.set_item("pose", pose_dict(py, &p)?)?;
    d.set_item("base_attitude_deg", b.state.base_attitude.to_degrees())?;
    d.set_item("joints_deg", degrees(py, &b.state.joints))?;
    d.set_item("branch", b.branch.sign())?;
    d.set_item("kappa", b.kappa)?;
    if let Some(a) = b.amplitude {
        d.set_item("amplitude_deg", a.to_degrees())?;
    }
    let list = PyList::empty(py);
    for m in &maxima {
        let e = PyDict::new(py);
        e.set_item("branch", m.branch.sign())?;
        e.set_item("base_attitude_deg", m.state.base_attitude.to_degrees())?;
        e.set_item("joints_deg", degrees(py, &m.state.joints))?;
        e.set_item("kappa", m.kappa)?;
        list.append(e)?;
    }
    d.set_item("local_maxima", list)?;
    Ok(d)
}

/// Whether an end-effector pose has quasi-self-motion (Sec. 5.3.3): unreachable, a unique
/// base attitude (on a no-QSM surface), or a continuum of base attitudes.
///
/// Returns `{"pose", "reachable", "quasi_self_motion", "class" ("unreachable" |
/// "unique_base_attitude" | "quasi_self_motion"), "surface" (name or `None`),
/// "unique_base_attitude_deg", "base_attitude_ranges_deg": [{"start_deg", "end_deg",
/// "length_deg"}], "rho", "distance_range", "arm_range"}` (lengths in m).
#[pyfunction]
pub fn classify_pose<'py>(
    py: Python<'py>,
    robot: &Bound<'py, Robot>,
    pose: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let r = robot_ref(robot);
    let p = pose_arg(pose)?;
    let region = classify(r, &p).map_err(lib_error)?;
    let ranges = PyList::empty(py);
    for a in &region.arcs {
        let e = PyDict::new(py);
        e.set_item("start_deg", a.start.to_degrees())?;
        e.set_item("end_deg", a.end().to_degrees())?;
        e.set_item("length_deg", a.length.to_degrees())?;
        ranges.append(e)?;
    }
    let unique =
        (region.class == QsmClass::UniqueBaseAttitude).then(|| region.arcs[0].start.to_degrees());
    let d = PyDict::new(py);
    d.set_item("pose", pose_dict(py, &p)?)?;
    d.set_item("reachable", region.class != QsmClass::Unreachable)?;
    d.set_item("quasi_self_motion", region.class == QsmClass::QuasiSelfMotion)?;
    d.set_item("class", region.class.name())?;
    d.set_item("surface", region.surface.map(|s| s.name()))?;
    d.set_item("unique_base_attitude_deg", unique)?;
    d.set_item("base_attitude_ranges_deg", ranges)?;
    d.set_item("rho", region.rho)?;
    d.set_item("distance_range", [region.distance_range.0, region.distance_range.1])?;
    d.set_item("arm_range", [region.arm_range.0, region.arm_range.1])?;
    Ok(d)
}

/// The robot as a MuJoCo MJCF model (the CLI's `ffsr export --format mjcf`): a `base` body with
/// joints `base_x`, `base_y` (slide) and `base_yaw` (hinge z), hinge joints `joint1..jointN`,
/// a site `end_effector`; gravity and contacts off; exact masses, inertias (xx = yy = zz) and
/// centre-of-mass offsets. `qpos = (x0, y0, φ0, θ1..θn)` in m and rad.
#[pyfunction]
pub fn mjcf(robot: &Bound<'_, Robot>) -> PyResult<String> {
    ffsr_io::export::mjcf(robot_ref(robot)).map_err(crate::convert::value_error)
}

/// The robot as URDF (`ffsr export --format urdf`): a `planar` base joint, `continuous`
/// joints about z, the same inertials as `mjcf`.
#[pyfunction]
pub fn urdf(robot: &Bound<'_, Robot>) -> PyResult<String> {
    ffsr_io::export::urdf(robot_ref(robot)).map_err(crate::convert::value_error)
}
