//! `ContinuumSolver`: the core's stateful continuum solver as a Python object; the scheme and
//! closure names and the exact TASEP current, so Python restates none of them.

use kinsieve_core::continuum::{self, Closure, Config, Scheme, Solver, State};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyReadonlyArray1, PyReadonlyArrayDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::error::{finish, CoreError};
use crate::progress::Bridge;

/// The core's continuum solver (see `_core.pyi`).
#[pyclass(module = "kinsieve._core")]
pub struct ContinuumSolver {
    inner: Solver,
}

/// A copy of a solver's changing state (see `_core.pyi`).
#[pyclass(module = "kinsieve._core", frozen)]
pub struct ContinuumState {
    inner: State,
}

#[pymethods]
impl ContinuumState {
    /// The time of the state.
    #[getter]
    fn tau(&self) -> f64 {
        self.inner.tau()
    }
}

#[pymethods]
impl ContinuumSolver {
    #[new]
    #[pyo3(signature = (f, phi0, *, scheme, closure, k, length=1.0, cfl=None))]
    fn new(
        f: PyReadonlyArray1<'_, f64>,
        phi0: PyReadonlyArray1<'_, f64>,
        scheme: &str,
        closure: &str,
        k: f64,
        length: f64,
        cfl: Option<f64>,
    ) -> PyResult<ContinuumSolver> {
        let config = Config {
            scheme: Scheme::from_name(scheme).map_err(CoreError)?,
            closure: Closure::from_name(closure).map_err(CoreError)?,
            k,
            length,
            cfl,
        };
        let inner = Solver::new(f.as_slice()?, phi0.as_slice()?, &config).map_err(CoreError)?;
        Ok(ContinuumSolver { inner })
    }

    /// Advance to exactly `tau`, detached; Ctrl-C is noticed every few million cell updates.
    fn advance_to(&mut self, py: Python<'_>, tau: f64) -> PyResult<()> {
        let mut bridge = Bridge::new(None);
        let solver = &mut self.inner;
        let result =
            py.detach(|| solver.advance_to_with(tau, &mut |_| bridge.check(0, 0).is_continue()));
        finish(result, bridge.raised.take())
    }

    /// φ at every output time, `(len(tau), cells)`, detached.
    fn record<'py>(
        &mut self,
        py: Python<'py>,
        tau: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let tau = tau.as_slice()?;
        let mut bridge = Bridge::new(None);
        let solver = &mut self.inner;
        let result =
            py.detach(|| solver.record_with(tau, &mut |_| bridge.check(0, 0).is_continue()));
        Ok(finish(result, bridge.raised.take())?.into_pyarray(py))
    }

    /// The current cell averages (a copy).
    #[getter]
    fn phi<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.phi().to_vec().into_pyarray(py)
    }

    #[getter]
    fn tau(&self) -> f64 {
        self.inner.tau()
    }

    #[getter]
    fn steps(&self) -> u64 {
        self.inner.steps()
    }

    #[getter]
    fn steady(&self) -> bool {
        self.inner.is_steady()
    }

    #[getter]
    fn mass(&self) -> f64 {
        self.inner.mass()
    }

    #[getter]
    fn frequencies<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.frequencies().to_vec().into_pyarray(py)
    }

    #[getter]
    fn scheme(&self) -> &'static str {
        self.inner.config().scheme.name()
    }

    #[getter]
    fn closure(&self) -> &'static str {
        self.inner.config().closure.name()
    }

    #[getter]
    fn k(&self) -> f64 {
        self.inner.config().k
    }

    #[getter]
    fn length(&self) -> f64 {
        self.inner.config().length
    }

    #[getter]
    fn cfl(&self) -> f64 {
        self.inner.cfl()
    }

    /// A copy of the changing state, for `restore`.
    fn snapshot(&self) -> ContinuumState {
        ContinuumState {
            inner: self.inner.snapshot(),
        }
    }

    /// Put back a state taken by `snapshot`.
    fn restore(&mut self, state: &ContinuumState) -> PyResult<()> {
        Ok(self.inner.restore(&state.inner).map_err(CoreError)?)
    }

    /// The checkpoint bytes of the solver with the front end's `spec`.
    fn to_checkpoint<'py>(&self, py: Python<'py>, spec: &str) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.inner.to_checkpoint(spec).to_bytes())
    }

    /// `(spec, solver)` from checkpoint bytes.
    #[staticmethod]
    fn from_checkpoint(data: &[u8]) -> PyResult<(String, ContinuumSolver)> {
        let (spec, inner) = Solver::from_checkpoint(data).map_err(CoreError)?;
        Ok((spec, ContinuumSolver { inner }))
    }
}

/// Names of the continuum schemes.
#[pyfunction]
pub fn scheme_names() -> Vec<&'static str> {
    Scheme::ALL.into_iter().map(Scheme::name).collect()
}

/// Names of the flux closures.
#[pyfunction]
pub fn closure_names() -> Vec<&'static str> {
    Closure::ALL.into_iter().map(Closure::name).collect()
}

/// The exact TASEP current `J(rho, p)` elementwise over two arrays of one shape.
#[pyfunction]
pub fn tasep_current<'py>(
    py: Python<'py>,
    rho: PyReadonlyArrayDyn<'py, f64>,
    p: PyReadonlyArrayDyn<'py, f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    elementwise(py, rho, p, continuum::tasep_current)
}

/// `∂J/∂ρ` of the exact TASEP current, elementwise.
#[pyfunction]
pub fn tasep_current_slope<'py>(
    py: Python<'py>,
    rho: PyReadonlyArrayDyn<'py, f64>,
    p: PyReadonlyArrayDyn<'py, f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    elementwise(py, rho, p, continuum::tasep_current_slope)
}

/// `∂²J/∂ρ²` of the exact TASEP current, elementwise.
#[pyfunction]
pub fn tasep_current_curvature<'py>(
    py: Python<'py>,
    rho: PyReadonlyArrayDyn<'py, f64>,
    p: PyReadonlyArrayDyn<'py, f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    elementwise(py, rho, p, continuum::tasep_current_curvature)
}

/// `law(rho, p)` at every element of two arrays of one shape.
fn elementwise<'py>(
    py: Python<'py>,
    rho: PyReadonlyArrayDyn<'py, f64>,
    p: PyReadonlyArrayDyn<'py, f64>,
    law: fn(f64, f64) -> f64,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (rho, p) = (rho.as_array(), p.as_array());
    if rho.shape() != p.shape() {
        return Err(PyValueError::new_err(format!(
            "rho and p must have one shape, got {:?} and {:?}",
            rho.shape(),
            p.shape()
        )));
    }
    let mut out = rho.to_owned();
    out.zip_mut_with(&p, |r, &q| *r = law(*r, q));
    Ok(out.into_pyarray(py))
}
