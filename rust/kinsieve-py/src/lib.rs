//! `kinsieve._core`: the thin PyO3 layer over kinsieve-core. Every function extracts its
//! inputs, releases the interpreter for the compute, and returns numpy arrays without copying.

use pyo3::prelude::*;

mod automaton;
mod continuum;
mod error;
mod init;
mod observe;
mod profile;
mod progress;

/// The extension module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    let build = if cfg!(debug_assertions) {
        "debug"
    } else {
        "release"
    };
    m.add("BUILD_PROFILE", build)?;
    m.add("MAX_THREADS", kinsieve_core::pool::MAX_THREADS)?;
    m.add("MAX_STEPS", kinsieve_core::observe::MAX_STEPS)?;
    m.add("MAX_SPECIES", kinsieve_core::rule::MAX_SPECIES)?;
    m.add("TRADES_PER_LINE", kinsieve_core::init::TRADES_PER_LINE)?;
    m.add(
        "MIXTURE_TRADES_PER_LINE",
        kinsieve_core::init_mixture::MIXTURE_TRADES_PER_LINE,
    )?;
    m.add(
        "CheckpointError",
        m.py().get_type::<error::CheckpointError>(),
    )?;
    m.add("ParameterError", m.py().get_type::<error::ParameterError>())?;
    m.add_class::<automaton::PyAutomaton>()?;
    m.add_class::<automaton::PyRunSpec>()?;
    m.add_class::<automaton::RunResult>()?;
    m.add_function(wrap_pyfunction!(automaton::initial_lattice, m)?)?;
    m.add_function(wrap_pyfunction!(automaton::check_shape, m)?)?;
    m.add_function(wrap_pyfunction!(automaton::check_run_memory, m)?)?;
    m.add_function(wrap_pyfunction!(automaton::check_sites, m)?)?;
    m.add_function(wrap_pyfunction!(automaton::check_fractions, m)?)?;
    m.add_function(wrap_pyfunction!(automaton::check_sieve, m)?)?;
    m.add_function(wrap_pyfunction!(automaton::available_kernels, m)?)?;
    m.add_class::<continuum::ContinuumSolver>()?;
    m.add_class::<continuum::ContinuumState>()?;
    m.add_function(wrap_pyfunction!(continuum::scheme_names, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::closure_names, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::tasep_current, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::remix_current, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::remix_diffusion, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::solve_mixture, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::mixture_flux, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::ring_current, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::current_table, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::solve_mixture_measured, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::sieve_all_ones, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::canonical_ring_current, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::measured_flux, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::mixture_scheme, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::remix_diffusivity, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::check_cells, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::tasep_current_slope, m)?)?;
    m.add_function(wrap_pyfunction!(continuum::tasep_current_curvature, m)?)?;
    m.add_function(wrap_pyfunction!(init::balanced_margins, m)?)?;
    m.add_function(wrap_pyfunction!(profile::shape_values, m)?)?;
    m.add_function(wrap_pyfunction!(profile::bond_heights, m)?)?;
    m.add_function(wrap_pyfunction!(profile::bond_probabilities, m)?)?;
    m.add_function(wrap_pyfunction!(profile::seed_run_length, m)?)?;
    m.add_function(wrap_pyfunction!(profile::shape_names, m)?)?;
    m.add_function(wrap_pyfunction!(observe::record_steps, m)?)?;
    Ok(())
}
