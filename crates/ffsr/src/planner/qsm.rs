//! The quasi-self-motion step (Sec. 5.3.2). Placeholder until the max-κ and reconfiguration
//! modules are merged.

use super::{Method, PlanOptions, ReconfigReport, Record};
use crate::error::Error;
use crate::model::Robot;

pub(super) fn max_count(method: &Method) -> usize {
    match method {
        Method::Qsm { max_reconfigurations, .. } => *max_reconfigurations,
        _ => 0,
    }
}

pub(super) fn reconfigure(
    _robot: &Robot,
    _method: &Method,
    _options: &PlanOptions,
    _records: &mut Vec<Record>,
    t: f64,
    _tau: f64,
) -> Result<ReconfigReport, Error> {
    Err(Error::InvalidArgument {
        what: format!("qsm: reconfiguration needed at t = {t:.3} s, not available in this build"),
    })
}
