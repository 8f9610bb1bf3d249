//! `ffsr._ffsr`: the Python extension module of ffsr (re-exported by the `ffsr` package).
//!
//! A thin layer over the Rust library (`crates/ffsr`) and the file formats (`ffsr_io`):
//! every number comes from those crates, nothing is computed twice. Degrees at the interface,
//! as in the CLI (`*_deg` names); radians inside.
//!
//! Errors: bad input raises `ValueError` with the library's message (naming the field);
//! a planner failure raises `ffsr.PlanError`.

mod analysis;
mod convert;
mod plan;
mod robot;
mod spatial;
mod study;

use pyo3::prelude::*;

pyo3::create_exception!(
    ffsr,
    PlanError,
    pyo3::exceptions::PyRuntimeError,
    "The planner failed on a valid scenario (e.g. a reconfiguration did not converge)."
);

#[pymodule]
fn _ffsr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("PlanError", m.py().get_type::<PlanError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<robot::Eval>()?;
    m.add_class::<robot::EvalBatch>()?;
    m.add_class::<plan::Plan>()?;
    m.add_class::<study::Study>()?;
    m.add_class::<spatial::SpatialRobot>()?;
    m.add_class::<spatial::SpatialEval>()?;
    m.add_class::<spatial::SpatialEvalBatch>()?;
    m.add_class::<spatial::SpatialPlan>()?;
    // `plan` dispatches URDF scenarios to the spatial planner, the others to `plan::plan`.
    m.add_function(wrap_pyfunction!(spatial::plan_any, m)?)?;
    m.add_function(wrap_pyfunction!(study::study, m)?)?;
    m.add_function(wrap_pyfunction!(study::study_case, m)?)?;
    m.add_function(wrap_pyfunction!(study::study_family, m)?)?;
    m.add_function(wrap_pyfunction!(study::study_methods, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::singular_surface, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::ik, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::best_attitude, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::classify_pose, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::mjcf, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::urdf, m)?)?;
    Ok(())
}
