//! Conversions between Python objects and the library's types, and error mapping.

use ffsr::{Error, Pose};
use numpy::PyReadonlyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// A front-end error (`anyhow`, with its context chain, as the CLI prints it after `error: `)
/// as `ValueError`.
pub fn value_error(e: anyhow::Error) -> PyErr {
    // TOML parse errors end with a line break; the CLI's line ends there too.
    PyValueError::new_err(format!("{e:#}").trim_end().to_string())
}

/// A library error as `ValueError` (all of them are caused by the input outside the planner).
pub fn lib_error(e: Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A JSON value (the CLI's output) as the equal Python object: dicts keep the key order.
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any(),
            _ => PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let list = PyList::empty(py);
            for x in a {
                list.append(json_to_py(py, x)?)?;
            }
            list.into_any()
        }
        Value::Object(o) => {
            let dict = PyDict::new(py);
            for (k, x) in o {
                dict.set_item(k, json_to_py(py, x)?)?;
            }
            dict.into_any()
        }
    })
}

/// Deepest nesting of dicts and lists [`py_to_toml`] converts (a scenario or robot nests four
/// levels at most; a deeper value, or one that contains itself, is refused with `ValueError`
/// instead of exhausting the stack).
pub const MAX_NESTING: usize = 32;

/// A Python value (dict, list, str, bool, int, float, numpy array/scalar) as a TOML value, so
/// dicts go through exactly the parsers of the TOML files. `at` names the place in messages.
/// Nesting deeper than [`MAX_NESTING`] (including a dict or list that contains itself) is a
/// `ValueError`.
pub fn py_to_toml(obj: &Bound<'_, PyAny>, at: &str) -> PyResult<toml::Value> {
    to_toml(obj, at, 0)
}

fn to_toml(obj: &Bound<'_, PyAny>, at: &str, depth: usize) -> PyResult<toml::Value> {
    if depth > MAX_NESTING {
        return Err(PyValueError::new_err(format!(
            "{}: nested more than {MAX_NESTING} levels deep (or contains itself)",
            if at.is_empty() { "value" } else { at }
        )));
    }
    let here = |key: &str| if at.is_empty() { key.to_string() } else { format!("{at}.{key}") };
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return match obj.extract::<i64>() {
            Ok(i) => Ok(toml::Value::Integer(i)),
            Err(_) => Err(PyValueError::new_err(format!("{at}: integer out of range"))),
        };
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let Ok(key) = k.extract::<String>() else {
                return Err(PyTypeError::new_err(format!(
                    "{}: keys must be strings, got {}",
                    if at.is_empty() { "dict" } else { at },
                    k.repr()?
                )));
            };
            let value = to_toml(&v, &here(&key), depth + 1)?;
            table.insert(key, value);
        }
        return Ok(toml::Value::Table(table));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            items.push(to_toml(&v?, &format!("{at}[{}]", i + 1), depth + 1)?);
        }
        return Ok(toml::Value::Array(items));
    }
    // numpy arrays and scalars: through their Python equivalents.
    if obj.hasattr("tolist")? {
        return to_toml(&obj.call_method0("tolist")?, at, depth + 1);
    }
    Err(PyTypeError::new_err(format!(
        "{at}: unsupported value {} (expected a dict, list, str, bool, int or float)",
        obj.repr()?
    )))
}

/// A sequence of numbers (list, tuple, 1-D numpy array) as `Vec<f64>`; `what` names it.
pub fn floats(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    let item = |i: usize, v: Bound<'_, PyAny>| {
        v.extract::<f64>()
            .map_err(|_| PyTypeError::new_err(format!("{what}[{}] must be a number", i + 1)))
    };
    // Lists and tuples first: the common case, without a failed (and costly) array cast.
    if let Ok(l) = obj.cast::<PyList>() {
        return l.iter().enumerate().map(|(i, v)| item(i, v)).collect();
    }
    if let Ok(t) = obj.cast::<PyTuple>() {
        return t.iter().enumerate().map(|(i, v)| item(i, v)).collect();
    }
    if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f64>>() {
        return Ok(a.as_array().to_vec());
    }
    if obj.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!("{what} must be a sequence of numbers, not str")));
    }
    let iter = obj.try_iter().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what} must be a sequence of numbers, got {}",
            obj.get_type().name().map(|n| n.to_string()).unwrap_or_default()
        ))
    })?;
    iter.enumerate().map(|(i, v)| item(i, v?)).collect()
}

/// One number, finite.
pub fn finite(v: f64, what: &str) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!("{what} must be a finite number, got {v}")))
    }
}

/// An angle in degrees within ±[`ffsr_io::scenario_file::MAX_ANGLE_DEG`], as the CLI accepts
/// them, converted to radians (`ValueError` naming `what` otherwise).
pub fn degrees(v: f64, what: &str) -> PyResult<f64> {
    ffsr_io::scenario_file::angle_deg(v, what).map(f64::to_radians).map_err(lib_error)
}

/// Runs `work` on a worker thread while this thread waits with the GIL released, checking
/// for signals every 50 ms: Ctrl-C raises `KeyboardInterrupt` at once (the worker, whose
/// work is bounded by the library's budgets, finishes on its own and its result is dropped).
pub fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("ffsr-work".into())
        .spawn(move || {
            let _ = tx.send(work());
        })
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("cannot start: {e}")))?;
    let mut rx = Some(rx);
    loop {
        // (The receiver moves into the GIL-free section and back: it is not `Sync`.)
        let r = rx.take().expect("receiver");
        let (got, r) = py.detach(move || (r.recv_timeout(std::time::Duration::from_millis(50)), r));
        rx = Some(r);
        match got {
            Ok(v) => return Ok(v),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => py.check_signals()?,
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(pyo3::exceptions::PyRuntimeError::new_err(
                    "the computation panicked (a defect: please report it)",
                ));
            }
        }
    }
}

/// A pose given as `(attitude_deg, x, y)` or `{"attitude_deg", "x", "y"}` (the form of
/// `Eval.pose`); attitude converted to radians.
pub fn pose_arg(obj: &Bound<'_, PyAny>) -> PyResult<Pose> {
    let v = if let Ok(d) = obj.cast::<PyDict>() {
        let get = |k: &str| -> PyResult<f64> {
            let item = d.get_item(k)?.ok_or_else(|| {
                PyValueError::new_err(format!("pose needs the key '{k}' (attitude_deg, x, y)"))
            })?;
            item.extract::<f64>()
                .map_err(|_| PyTypeError::new_err(format!("pose['{k}'] must be a number")))
        };
        vec![get("attitude_deg")?, get("x")?, get("y")?]
    } else {
        floats(obj, "pose")?
    };
    if v.len() != 3 {
        return Err(PyValueError::new_err(format!(
            "pose needs 3 numbers (attitude_deg, x, y), got {}",
            v.len()
        )));
    }
    Ok(Pose::new(
        degrees(v[0], "pose attitude_deg")?,
        finite(v[1], "pose x")?,
        finite(v[2], "pose y")?,
    ))
}

/// `{"attitude_deg", "x", "y"}` of a pose.
pub fn pose_dict<'py>(py: Python<'py>, p: &Pose) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("attitude_deg", p.attitude.to_degrees())?;
    d.set_item("x", p.x)?;
    d.set_item("y", p.y)?;
    Ok(d)
}

/// A string argument or an `os.PathLike` (its `__fspath__`).
pub fn str_or_path(obj: &Bound<'_, PyAny>) -> Option<String> {
    if let Ok(s) = obj.extract::<String>() {
        return Some(s);
    }
    obj.call_method0("__fspath__").ok()?.extract::<String>().ok()
}
