//! The balanced start's margins, so Python reads the core's single rule.

use kinsieve_core::init::balanced_margins as core_balanced_margins;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;

/// Small particles per line, as numpy hands them to Python.
type Sums<'py> = Bound<'py, PyArray1<u64>>;

/// Row sums and column sums of the balanced start (the larger sums listed first).
#[pyfunction]
pub fn balanced_margins(
    py: Python<'_>,
    height: usize,
    columns: usize,
    phi0: f64,
) -> (Sums<'_>, Sums<'_>) {
    let margins = py.detach(|| core_balanced_margins(height, columns, phi0));
    let widen = |sums: Vec<usize>| sums.into_iter().map(|s| s as u64).collect::<Vec<u64>>();
    (
        widen(margins.row_sums).into_pyarray(py),
        widen(margins.col_sums).into_pyarray(py),
    )
}
