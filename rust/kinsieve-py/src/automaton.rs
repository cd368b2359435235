//! `simulate` and `initial_lattice`: extract, detach, run the core, hand arrays back.

use kinsieve_core::memory::{check_run, RunSize};
use kinsieve_core::observe::{Gates, Species};
use kinsieve_core::run::{RunPlan, Stop};
use kinsieve_core::simulate::{contaminant_layer, initial_lattice_with_progress};
use kinsieve_core::{simulate as core_simulate, Kernel, Lattice, Simulation, Start};
use ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::{finish, CoreError};
use crate::progress::Bridge;

/// How to build the start, as the Python layer names it.
fn start_from(
    kind: &str,
    fraction: f64,
    lattice: Option<PyReadonlyArray2<'_, u8>>,
) -> PyResult<(Start, Option<Species>)> {
    Ok(match kind {
        "balanced" => (Start::Balanced { phi0: fraction }, None),
        "layered" => (Start::Layered { phi0: fraction }, None),
        "large_bottom" => (Start::Balanced { phi0: fraction }, Some(Species::Large)),
        "small_top" => (Start::Balanced { phi0: fraction }, Some(Species::Small)),
        "array" => {
            let array = lattice.ok_or_else(|| {
                pyo3::exceptions::PyValueError::new_err("init: an array start needs the array")
            })?;
            let (h, c) = array.as_array().dim();
            // The Python layer passes a C-contiguous array: read it in place.
            let lattice = match array.as_slice() {
                Ok(bytes) => Lattice::from_bytes(h, c, bytes),
                Err(_) => Lattice::from_bytes(
                    h,
                    c,
                    &array.as_array().iter().copied().collect::<Vec<u8>>(),
                ),
            };
            (Start::Given(lattice.map_err(CoreError)?), None)
        }
        other => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "init: unknown start {other:?}"
            )))
        }
    })
}

/// Build the start; `bridge` sees the balanced initialiser's rounds (Ctrl-C, progress).
fn build_lattice(
    height: usize,
    columns: usize,
    start: Start,
    contaminant: Option<Species>,
    seed: u64,
    bridge: &mut Bridge,
) -> kinsieve_core::Result<Lattice> {
    match (contaminant, start) {
        (Some(species), Start::Balanced { phi0 }) => {
            contaminant_layer(height, columns, species, phi0)
        }
        (_, start) => initial_lattice_with_progress(height, columns, start, seed, |p| {
            bridge.check(p.rounds_done, p.rounds)
        }),
    }
}

fn bytes_to_array(lattice: &Lattice) -> PyResult<Array2<u8>> {
    let bytes = lattice.try_to_bytes().map_err(CoreError)?;
    Ok(
        Array2::from_shape_vec((lattice.height(), lattice.columns()), bytes)
            .expect("to_bytes has height × columns entries"),
    )
}

/// The automaton kernels this CPU can run, fastest first (`"scalar"` is always last).
#[pyfunction]
pub fn available_kernels() -> Vec<&'static str> {
    Kernel::available().into_iter().map(Kernel::name).collect()
}

/// Refuse a lattice shape the core could not build (bad sizes, or too much memory).
#[pyfunction]
pub fn check_shape(height: usize, columns: usize) -> PyResult<()> {
    Lattice::check_shape(height, columns).map_err(CoreError)?;
    Ok(())
}

/// Refuse a run that cannot fit in the memory available (see `_core.pyi`).
#[pyfunction]
#[pyo3(signature = (height, columns, *, steps, record_every, gates=0, keep_lattice=false, threads=None))]
pub fn check_run_memory(
    height: usize,
    columns: usize,
    steps: u64,
    record_every: u64,
    gates: usize,
    keep_lattice: bool,
    threads: Option<usize>,
) -> PyResult<()> {
    let size = RunSize {
        height,
        columns,
        steps,
        record_every,
        gates,
        keep_lattice,
        threads,
    };
    check_run(&size).map_err(CoreError)?;
    Ok(())
}

/// The starting lattice as a `(height, columns)` uint8 array.
#[pyfunction]
#[pyo3(signature = (height, columns, *, start, fraction, seed, lattice=None, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn initial_lattice<'py>(
    py: Python<'py>,
    height: usize,
    columns: usize,
    start: &str,
    fraction: f64,
    seed: u64,
    lattice: Option<PyReadonlyArray2<'py, u8>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let (start, contaminant) = start_from(start, fraction, lattice)?;
    let mut bridge = Bridge::new(progress);
    let built = py.detach(|| build_lattice(height, columns, start, contaminant, seed, &mut bridge));
    let built = finish(built, bridge.raised.take())?;
    Ok(bytes_to_array(&built)?.into_pyarray(py))
}

/// Run the automaton. Returns a dict of arrays and run facts (see `_core.pyi`).
#[pyfunction]
#[pyo3(signature = (
    height, columns, probabilities, *, start, fraction, seed, steps, record_every,
    parity_offset=0, threads=None, lattice=None, gate_heights=None, gate_passed=0.9,
    stop_when_frozen=true, keep_lattice=false, progress=None, init_progress=None
))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    height: usize,
    columns: usize,
    probabilities: PyReadonlyArray1<'py, f64>,
    start: &str,
    fraction: f64,
    seed: u64,
    steps: u64,
    record_every: u64,
    parity_offset: usize,
    threads: Option<usize>,
    lattice: Option<PyReadonlyArray2<'py, u8>>,
    gate_heights: Option<PyReadonlyArray1<'py, f64>>,
    gate_passed: f64,
    stop_when_frozen: bool,
    keep_lattice: bool,
    progress: Option<Py<PyAny>>,
    init_progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (start, contaminant) = start_from(start, fraction, lattice)?;
    let probabilities = probabilities.as_array().to_vec();
    let gate_heights = gate_heights.map(|g| g.as_array().to_vec());
    let mut bridge = Bridge::new(progress);
    let size = RunSize {
        height,
        columns,
        steps,
        record_every,
        gates: gate_heights.as_ref().map_or(0, Vec::len),
        keep_lattice,
        threads,
    };
    let mut init_bridge = Bridge::new(init_progress);
    let result = py.detach(|| {
        check_run(&size)?;
        let lattice = build_lattice(height, columns, start, contaminant, seed, &mut init_bridge)?;
        let gates = match (&gate_heights, contaminant) {
            (Some(heights), Some(species)) => {
                Some(Gates::new(species, heights, gate_passed, &lattice)?)
            }
            (Some(_), None) => {
                return Err(kinsieve_core::Error::invalid(
                    "gates",
                    "gates need a contaminant start (large_bottom or small_top)",
                ))
            }
            (None, _) => None,
        };
        let simulation = Simulation {
            lattice,
            probabilities,
            parity_offset,
            seed,
            plan: RunPlan {
                steps,
                record_every,
                gates,
                stop_when_frozen,
                threads,
            },
        };
        core_simulate(simulation, |p| bridge.check(p.step, p.steps))
    });
    let raised = init_bridge.raised.take().or(bridge.raised.take());
    let (record, lattice) = finish(result, raised)?;
    let out = PyDict::new(py);
    let records = record.record_steps.len();
    let record_steps: Vec<i64> = record.record_steps.iter().map(|&s| s as i64).collect();
    out.set_item("steps", record_steps.into_pyarray(py))?;
    let counts = Array2::from_shape_vec((records, height), record.row_counts)
        .expect("one row count per row per record");
    out.set_item("row_counts", counts.into_pyarray(py))?;
    out.set_item("steps_taken", record.steps_taken)?;
    out.set_item("stop", stop_name(record.stop))?;
    out.set_item("kernel", record.kernel)?;
    if let Some(gates) = &record.gates {
        let reached: Vec<i64> = gates
            .reached_at()
            .into_iter()
            .map(|s| s.map_or(-1, |s| s as i64))
            .collect();
        out.set_item("gate_steps", reached.into_pyarray(py))?;
        let reachable: Vec<bool> = gates.reachable();
        out.set_item("gate_reachable", PyArray1::from_vec(py, reachable))?;
    }
    if keep_lattice {
        out.set_item("lattice", bytes_to_array(&lattice)?.into_pyarray(py))?;
    }
    Ok(out)
}

fn stop_name(stop: Stop) -> &'static str {
    match stop {
        Stop::Completed => "completed",
        Stop::Frozen => "frozen",
        Stop::GatesSettled => "gates_settled",
    }
}
