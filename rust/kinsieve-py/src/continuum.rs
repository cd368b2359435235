//! `ContinuumSolver`: the core's stateful continuum solver as a Python object; the scheme and
//! closure names and the exact TASEP current, so Python restates none of them.

use kinsieve_core::continuum::{
    self, flux, Closure, Config, GridView, MeasuredCurrent, Scheme, Sieve, Solver, State,
};
use kinsieve_core::ring;
use ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayDyn, PyReadonlyArray1, PyReadonlyArray2,
    PyReadonlyArray3, PyReadonlyArrayDyn,
};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::error::{finish, parameter_error, CoreError};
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
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (f, phi0, *, scheme, closure, k, length=1.0, cfl=None, diffusion=0.0, remix=0.0, height=None))]
    fn new(
        f: PyReadonlyArray1<'_, f64>,
        phi0: PyReadonlyArray1<'_, f64>,
        scheme: &str,
        closure: &str,
        k: f64,
        length: f64,
        cfl: Option<f64>,
        diffusion: f64,
        remix: f64,
        height: Option<u64>,
    ) -> PyResult<ContinuumSolver> {
        let config = config(scheme, closure, k, length, cfl)?;
        let inner = Solver::new(f.as_slice()?, phi0.as_slice()?, &config)
            .and_then(|solver| solver.with_diffusion(diffusion))
            .and_then(|solver| solver.with_remixing(remix, height))
            .map_err(CoreError)?;
        Ok(ContinuumSolver { inner })
    }

    #[getter]
    fn diffusion(&self) -> f64 {
        self.inner.diffusion()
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

    /// The checkpoint bytes of the solver drawn on the grid `zeta`, `edges`, `weights` with
    /// the front end's `spec`, written straight into the bytes object.
    fn to_checkpoint<'py>(
        &self,
        py: Python<'py>,
        spec: &str,
        zeta: PyReadonlyArray1<'py, f64>,
        edges: PyReadonlyArray1<'py, f64>,
        weights: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyBytes>> {
        let grid = GridView {
            zeta: zeta.as_slice()?,
            edges: edges.as_slice()?,
            weights: weights.as_slice()?,
        };
        let solver = &self.inner;
        solver.check_checkpointable().map_err(CoreError)?;
        let len = solver.checkpoint_len(spec, grid);
        crate::automaton::check_checkpoint_size(len, "cells")?;
        PyBytes::new_with(py, len, |buf| {
            py.detach(|| solver.write_checkpoint(buf, spec, grid));
            Ok(())
        })
    }

    /// `(spec, solver, zeta, edges, weights)` from checkpoint bytes.
    #[staticmethod]
    #[allow(clippy::type_complexity)]
    fn from_checkpoint<'py>(
        py: Python<'py>,
        data: &[u8],
    ) -> PyResult<(
        String,
        ContinuumSolver,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let saved = py
            .detach(|| Solver::from_checkpoint(data))
            .map_err(CoreError)?;
        let grid = saved.grid;
        Ok((
            saved.spec,
            ContinuumSolver {
                inner: saved.solver,
            },
            grid.zeta.into_pyarray(py),
            grid.edges.into_pyarray(py),
            grid.weights.into_pyarray(py),
        ))
    }
}

/// The core's configuration from the Python names.
fn config(scheme: &str, closure: &str, k: f64, length: f64, cfl: Option<f64>) -> PyResult<Config> {
    Ok(Config {
        scheme: Scheme::from_name(scheme).map_err(CoreError)?,
        closure: Closure::from_name(closure).map_err(CoreError)?,
        k,
        length,
        cfl,
    })
}

/// The core's sieve from an S × S array.
fn sieve(sieve: &PyReadonlyArray2<'_, f64>) -> PyResult<Sieve> {
    let s = sieve.as_array();
    let (rows, columns) = s.dim();
    if rows != columns {
        return Err(parameter_error(
            "sieve",
            format!("sieve must be a square array, got shape ({rows}, {columns})"),
        ));
    }
    let entries: Vec<f64> = s.iter().copied().collect();
    Ok(Sieve::new(rows, &entries).map_err(CoreError)?)
}

/// The mixture's fractions at every output time, `(len(tau), S, cells)`, detached.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (f, start, sieve_entries, tau, *, scheme, closure, k, cfl=None, remix=0.0, height=None))]
pub fn solve_mixture<'py>(
    py: Python<'py>,
    f: PyReadonlyArray1<'py, f64>,
    start: PyReadonlyArray2<'py, f64>,
    sieve_entries: PyReadonlyArray2<'py, f64>,
    tau: PyReadonlyArray1<'py, f64>,
    scheme: &str,
    closure: &str,
    k: f64,
    cfl: Option<f64>,
    remix: f64,
    height: Option<u64>,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let config = config(scheme, closure, k, 1.0, cfl)?;
    let sieve = sieve(&sieve_entries)?;
    let (f, tau, start) = (f.as_slice()?, tau.as_slice()?, start.as_array());
    let mut bridge = Bridge::new(None);
    let result = py.detach(|| {
        continuum::solve_mixture(f, start, &sieve, tau, &config, remix, height, &mut |_| {
            bridge.check(0, 0).is_continue()
        })
    });
    Ok(finish(result, bridge.raised.take())?.into_pyarray(py))
}

/// The scheme a mixture is solved with: `scheme` checked, or the default for the sieve.
#[pyfunction]
#[pyo3(signature = (sieve_entries, scheme=None))]
pub fn mixture_scheme(
    sieve_entries: PyReadonlyArray2<'_, f64>,
    scheme: Option<&str>,
) -> PyResult<&'static str> {
    let requested = scheme
        .map(Scheme::from_name)
        .transpose()
        .map_err(CoreError)?;
    let chosen = continuum::mixture_scheme(&sieve(&sieve_entries)?, requested);
    Ok(chosen.map_err(CoreError)?.name())
}

/// The mixture flux of the constant profile at the states `fractions`, `(S, points)`.
#[pyfunction]
#[pyo3(signature = (fractions, sieve_entries, *, closure, k))]
pub fn mixture_flux<'py>(
    py: Python<'py>,
    fractions: PyReadonlyArray2<'py, f64>,
    sieve_entries: PyReadonlyArray2<'py, f64>,
    closure: &str,
    k: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let closure = Closure::from_name(closure).map_err(CoreError)?;
    let sieve = sieve(&sieve_entries)?;
    let flux = continuum::mixture_flux(fractions.as_array(), &sieve, closure, k);
    Ok(flux.map_err(CoreError)?.into_pyarray(py))
}

/// The remixing diffusion coefficient `D = q/(kN)`.
#[pyfunction]
#[pyo3(signature = (height, *, k, remix))]
pub fn remix_diffusivity(height: u64, k: f64, remix: f64) -> PyResult<f64> {
    Ok(continuum::remix_diffusivity(height, k, remix).map_err(CoreError)?)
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

/// The exact current of the remixing rule `J(rho; f, q)`, elementwise over `rho` and `f`.
#[pyfunction]
#[pyo3(signature = (rho, f, *, remix))]
pub fn remix_current<'py>(
    py: Python<'py>,
    rho: PyReadonlyArrayDyn<'py, f64>,
    f: PyReadonlyArrayDyn<'py, f64>,
    remix: f64,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    check_remix(&f, remix)?;
    elementwise(py, rho, f, |r, f| flux::remix_current(r, f, remix))
}

/// The remixing rule's collective diffusion `D(rho; f, q)` in rows² per full step,
/// elementwise over `rho` and `f`.
#[pyfunction]
#[pyo3(signature = (rho, f, *, remix))]
pub fn remix_diffusion<'py>(
    py: Python<'py>,
    rho: PyReadonlyArrayDyn<'py, f64>,
    f: PyReadonlyArrayDyn<'py, f64>,
    remix: f64,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    check_remix(&f, remix)?;
    elementwise(py, rho, f, |r, f| flux::remix_diffusion(r, f, remix))
}

/// The core's check of `remix` against every frequency of `f`.
fn check_remix(f: &PyReadonlyArrayDyn<'_, f64>, remix: f64) -> PyResult<()> {
    let f: Vec<f64> = f.as_array().iter().copied().collect();
    flux::check_remix(&f, remix).map_err(CoreError)?;
    Ok(())
}

/// `law(rho, p)` at every element of two arrays of one shape.
fn elementwise<'py>(
    py: Python<'py>,
    rho: PyReadonlyArrayDyn<'py, f64>,
    p: PyReadonlyArrayDyn<'py, f64>,
    law: impl Fn(f64, f64) -> f64,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (rho, p) = (rho.as_array(), p.as_array());
    if rho.shape() != p.shape() {
        let (rho, p) = (rho.shape(), p.shape());
        return Err(parameter_error(
            "p",
            format!("rho and p must have one shape, got {rho:?} and {p:?}"),
        ));
    }
    let mut out = rho.to_owned();
    out.zip_mut_with(&p, |r, &q| *r = law(*r, q));
    Ok(out.into_pyarray(py))
}

/// Refuse a continuum grid of `cells` cells that cannot fit in memory (MemoryError naming
/// `cells`), before the grid is built.
#[pyfunction]
pub fn check_cells(cells: usize) -> PyResult<()> {
    continuum::check_cells(cells).map_err(CoreError)?;
    Ok(())
}

/// A mean and its standard error, one value per partial sum.
type MeanAndError<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// The measured current of every partial sum on rings of `counts`, `(mean, stderr)`.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (counts, sieve_entries, *, remix, f, length, words, burn_in, steps, seed))]
pub fn ring_current<'py>(
    py: Python<'py>,
    counts: Vec<usize>,
    sieve_entries: PyReadonlyArray2<'py, f64>,
    remix: f64,
    f: f64,
    length: usize,
    words: usize,
    burn_in: u64,
    steps: u64,
    seed: u64,
) -> PyResult<MeanAndError<'py>> {
    let sieve = sieve(&sieve_entries)?;
    let plan = ring_plan(length, words, burn_in, steps, seed);
    let current = py.detach(|| ring::ring_current(&counts, &sieve, remix, f, &plan));
    let current = current.map_err(CoreError)?;
    Ok((
        current.mean.into_pyarray(py),
        current.stderr.into_pyarray(py),
    ))
}

/// The measured current at every node of the table, `(fractions, mean, stderr)`, shaped
/// `(nodes, S)`, `(nodes, S - 1)`, `(nodes, S - 1)`.
#[pyfunction]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
#[pyo3(signature = (sieve_entries, *, remix, f, grid, length, words, burn_in, steps, seed, progress=None))]
pub fn current_table<'py>(
    py: Python<'py>,
    sieve_entries: PyReadonlyArray2<'py, f64>,
    remix: f64,
    f: f64,
    grid: usize,
    length: usize,
    words: usize,
    burn_in: u64,
    steps: u64,
    seed: u64,
    progress: Option<Py<PyAny>>,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
)> {
    let sieve = sieve(&sieve_entries)?;
    let plan = ring_plan(length, words, burn_in, steps, seed);
    let species = sieve.species();
    let nodes = ring::table_nodes(species, grid.max(1));
    let total = nodes.len() as u64;
    let mut bridge = Bridge::new(progress);
    let result = py.detach(|| {
        ring::current_table(&sieve, remix, f, grid, &plan, &mut |done| {
            bridge.check(done as u64, total).is_continue()
        })
    });
    let (mean, stderr) = finish(result, bridge.raised.take())?;
    let fractions: Vec<f64> = nodes
        .iter()
        .flat_map(|c| ring::node_fractions(c, grid))
        .collect();
    let shaped = |values: Vec<f64>, width: usize| {
        Array2::from_shape_vec((nodes.len(), width), values).expect("one row per node")
    };
    Ok((
        shaped(fractions, species).into_pyarray(py),
        shaped(mean, species - 1).into_pyarray(py),
        shaped(stderr, species - 1).into_pyarray(py),
    ))
}

/// The mixture solved with the measured current `current` (`(levels, nodes, S - 1)`, at the
/// bond probabilities `levels`), detached.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (f, start, sieve_entries, tau, *, grid, levels, current, k, cfl=None, diffusion=0.0))]
pub fn solve_mixture_measured<'py>(
    py: Python<'py>,
    f: PyReadonlyArray1<'py, f64>,
    start: PyReadonlyArray2<'py, f64>,
    sieve_entries: PyReadonlyArray2<'py, f64>,
    tau: PyReadonlyArray1<'py, f64>,
    grid: usize,
    levels: Vec<f64>,
    current: PyReadonlyArray3<'py, f64>,
    k: f64,
    cfl: Option<f64>,
    diffusion: f64,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let config = config("godunov", "automaton", k, 1.0, cfl)?;
    let sieve = sieve(&sieve_entries)?;
    let table = measured(&sieve, grid, &levels, &current)?;
    let (f, tau, start) = (f.as_slice()?, tau.as_slice()?, start.as_array());
    let mut bridge = Bridge::new(None);
    let result = py.detach(|| {
        continuum::solve_mixture_measured(f, start, &table, tau, &config, diffusion, &mut |_| {
            bridge.check(0, 0).is_continue()
        })
    });
    Ok(finish(result, bridge.raised.take())?.into_pyarray(py))
}

/// The core's ring plan from its five numbers.
fn ring_plan(length: usize, words: usize, burn_in: u64, steps: u64, seed: u64) -> ring::RingPlan {
    ring::RingPlan {
        length,
        words,
        burn_in,
        steps,
        seed,
    }
}

/// Whether every used entry of the sieve is 1 (the core's rule).
#[pyfunction]
pub fn sieve_all_ones(sieve_entries: PyReadonlyArray2<'_, f64>) -> PyResult<bool> {
    Ok(sieve(&sieve_entries)?.all_ones())
}

/// The exact current per bond per full step of the binary rule on one ring at fixed count.
#[pyfunction]
#[pyo3(signature = (length, particles, p))]
pub fn canonical_ring_current(length: usize, particles: usize, p: f64) -> PyResult<f64> {
    Ok(ring::canonical_ring_current(length, particles, p).map_err(CoreError)?)
}

/// The interpolated species fluxes over f of the measured current at the states `fractions`
/// (`(S, points)`), bond probability `f`.
#[pyfunction]
#[pyo3(signature = (fractions, sieve_entries, *, grid, levels, current, f))]
pub fn measured_flux<'py>(
    py: Python<'py>,
    fractions: PyReadonlyArray2<'py, f64>,
    sieve_entries: PyReadonlyArray2<'py, f64>,
    grid: usize,
    levels: Vec<f64>,
    current: PyReadonlyArray3<'py, f64>,
    f: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let sieve = sieve(&sieve_entries)?;
    let table = measured(&sieve, grid, &levels, &current)?;
    let flux = table.flux_at(fractions.as_array(), f).map_err(CoreError)?;
    Ok(flux.into_pyarray(py))
}

/// The core's interpolant of a `(levels, nodes, S - 1)` table.
fn measured(
    sieve: &Sieve,
    grid: usize,
    levels: &[f64],
    current: &PyReadonlyArray3<'_, f64>,
) -> PyResult<MeasuredCurrent> {
    let per_level: Vec<Vec<f64>> = current
        .as_array()
        .outer_iter()
        .map(|level| level.iter().copied().collect())
        .collect();
    Ok(MeasuredCurrent::new(sieve, grid, levels, &per_level).map_err(CoreError)?)
}
