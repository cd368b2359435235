//! What a run records, so Python plans record axes with the core's own schedule.

use kinsieve_core::observe::record_steps as core_record_steps;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;

use crate::error::CoreError;

/// The steps at which a run of `steps` steps recording every `record_every` steps records
/// the state of its `height` rows: 0, every `record_every` steps, and the last step.
#[pyfunction]
pub fn record_steps(
    py: Python<'_>,
    steps: u64,
    record_every: u64,
    height: usize,
) -> PyResult<Bound<'_, PyArray1<i64>>> {
    let schedule = core_record_steps(steps, record_every, height).map_err(CoreError)?;
    // Every step is at most MAX_STEPS = i64::MAX, so the conversion is exact.
    let signed: Vec<i64> = schedule.into_iter().map(|s| s as i64).collect();
    Ok(signed.into_pyarray(py))
}
