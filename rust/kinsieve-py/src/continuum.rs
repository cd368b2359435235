//! `continuum_solve`: extract, detach, run the core's continuum solver, hand the array back.

use kinsieve_core::continuum::{self, Closure, Config, Scheme};
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::error::{finish, CoreError};
use crate::progress::Bridge;

/// Cell averages `(len(tau), cells)` of the continuum solution (see `_core.pyi`).
#[pyfunction]
#[pyo3(signature = (f, phi0, tau, *, scheme, closure, k, length=1.0, cfl=None))]
#[allow(clippy::too_many_arguments)]
pub fn continuum_solve<'py>(
    py: Python<'py>,
    f: PyReadonlyArray1<'py, f64>,
    phi0: PyReadonlyArray1<'py, f64>,
    tau: PyReadonlyArray1<'py, f64>,
    scheme: &str,
    closure: &str,
    k: f64,
    length: f64,
    cfl: Option<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let scheme = Scheme::from_name(scheme).map_err(CoreError)?;
    let closure = Closure::from_name(closure).map_err(CoreError)?;
    let config = Config {
        scheme,
        closure,
        k,
        length,
        cfl,
    };
    let (f, phi0, tau) = (f.as_slice()?, phi0.as_slice()?, tau.as_slice()?);
    let mut bridge = Bridge::new(None);
    let result = py.detach(|| {
        continuum::solve_with(f, phi0, tau, &config, &mut |_| {
            bridge.check(0, 0).is_continue()
        })
    });
    Ok(finish(result, bridge.raised.take())?.into_pyarray(py))
}
