//! Shear profile shapes and bond heights, so Python uses the core's single definition.

use kinsieve_core::profile::{
    bond_heights as core_bond_heights, bond_probabilities as core_bond_probabilities,
    check_bond_count, BondRule, Shape,
};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::error::CoreError;

/// g(ζ) of the named shape at each ζ.
#[pyfunction]
pub fn shape_values<'py>(
    py: Python<'py>,
    name: &str,
    zeta: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let shape = Shape::from_name(name).map_err(CoreError)?;
    let values = shape.values(zeta.as_slice()?).map_err(CoreError)?;
    Ok(values.into_pyarray(py))
}

fn bond_rule(seed_compat: bool) -> BondRule {
    if seed_compat {
        BondRule::SeedCompat
    } else {
        BondRule::Centred
    }
}

/// Heights at which the bonds of a `height`-row column are evaluated.
#[pyfunction]
pub fn bond_heights(
    py: Python<'_>,
    height: usize,
    seed_compat: bool,
) -> PyResult<Bound<'_, PyArray1<f64>>> {
    check_bond_count(height).map_err(CoreError)?;
    Ok(core_bond_heights(height, bond_rule(seed_compat)).into_pyarray(py))
}

/// Swap probability k g(ζ) of every bond of the named shape (the top bond off under
/// `seed_compat`).
#[pyfunction]
pub fn bond_probabilities<'py>(
    py: Python<'py>,
    name: &str,
    k: f64,
    height: usize,
    seed_compat: bool,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let shape = Shape::from_name(name).map_err(CoreError)?;
    check_bond_count(height).map_err(CoreError)?;
    let p = core_bond_probabilities(shape, k, height, bond_rule(seed_compat));
    Ok(p.into_pyarray(py))
}

/// The seed script's run length of a profile, in units of t_c = 2N/k.
#[pyfunction]
pub fn seed_run_length(name: &str) -> PyResult<f64> {
    Ok(Shape::from_name(name).map_err(CoreError)?.seed_run_length())
}

/// Names of the built-in shapes.
#[pyfunction]
pub fn shape_names() -> Vec<&'static str> {
    Shape::ALL.iter().map(|s| s.name()).collect()
}
