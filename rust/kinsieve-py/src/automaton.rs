//! The automaton: the run spec, `initial_lattice` and the stateful `Automaton`, the one
//! driver of every run (a one-shot run is an automaton built and advanced once). Each
//! converts its Python values into the core's, detaches, runs the core, and hands back a typed
//! result; every check is the core's, made once, where the spec is made.

use kinsieve_core::budget::{check_run, RunSize};
use kinsieve_core::draw_count::count_draws;
use kinsieve_core::lattice::{self, species_row_counts};
use kinsieve_core::observe::{Gates, Species};
use kinsieve_core::pool::with_threads;
use kinsieve_core::resume;
use kinsieve_core::rule::Mixture;
use kinsieve_core::run::{run, RunPlan, RunRecord, Stop};
use kinsieve_core::simulate::initial_lattice_with_progress;
use kinsieve_core::spec::{named_start, RuleSpec, RunSpec};
use kinsieve_core::{Automaton as CoreAutomaton, Kernel, Lattice, Sieve, Start};

use ndarray::{Array2, Array3, Axis};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::error::{finish, CoreError};
use crate::progress::Bridge;

/// A start as Python gives it: a start's name, a binary lattice packed eight sites to a byte
/// (as a RunSpec stores it), or a lattice of sites (species indices for a mixture run).
#[derive(FromPyObject)]
enum InitArgument<'py> {
    Name(String),
    Packed(Bound<'py, PyBytes>),
    Sites(PyReadonlyArray2<'py, u8>),
}

/// The core's start of a `height × columns` run of `phi0` or `fractions` from `init`: the
/// sites of a given lattice are read without the GIL.
fn start_of(
    py: Python<'_>,
    init: &InitArgument<'_>,
    shape: (usize, usize),
    phi0: Option<f64>,
    fractions: Option<Vec<f64>>,
) -> kinsieve_core::Result<Start> {
    let (height, columns) = shape;
    let species = fractions.as_ref().map(Vec::len);
    let lattice = match init {
        InitArgument::Name(name) => return named_start(name, phi0, fractions),
        InitArgument::Packed(bits) => {
            let bits = bits.as_bytes();
            py.detach(|| Lattice::from_packed(height, columns, bits))
        }
        InitArgument::Sites(array) => {
            let (h, c) = array.as_array().dim();
            let copied: Vec<u8>;
            let sites = match array.as_slice() {
                Ok(sites) => sites,
                Err(_) => {
                    copied = array.as_array().iter().copied().collect();
                    &copied
                }
            };
            py.detach(|| match species {
                None => Lattice::from_bytes(h, c, sites),
                Some(species) => Lattice::from_species(h, c, species, sites),
            })
        }
    };
    Ok(Start::Given(lattice?))
}

/// The core's sieve of a `(S, S)` array.
fn sieve_of(sieve: &PyReadonlyArray2<'_, f64>) -> kinsieve_core::Result<Sieve> {
    let entries: Vec<f64> = sieve.as_array().iter().copied().collect();
    Sieve::new(sieve.as_array().dim().0, &entries)
}

/// Every input of an automaton run, checked by the core once, when it is made (see
/// `_core.pyi`).
#[pyclass(module = "kinsieve._core", name = "RunSpec", frozen)]
pub struct PyRunSpec {
    inner: RunSpec,
}

#[pymethods]
impl PyRunSpec {
    #[new]
    #[pyo3(signature = (
        height, columns, probabilities, *, init, phi0, fractions, sieve, remix, seed, seed_compat
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        height: usize,
        columns: usize,
        probabilities: PyReadonlyArray1<'_, f64>,
        init: InitArgument<'_>,
        phi0: Option<f64>,
        fractions: Option<Vec<f64>>,
        sieve: Option<PyReadonlyArray2<'_, f64>>,
        remix: f64,
        seed: Option<u64>,
        seed_compat: bool,
    ) -> PyResult<PyRunSpec> {
        let probabilities = probabilities.as_array().to_vec();
        let species = fractions.as_ref().map(Vec::len);
        let made = (|| {
            let sieve = sieve.as_ref().map(sieve_of).transpose()?;
            let rule = RuleSpec::new(species, sieve, remix)?;
            let start = start_of(py, &init, (height, columns), phi0, fractions)?;
            RunSpec::new(
                height,
                columns,
                start,
                rule,
                probabilities,
                seed,
                seed_compat,
            )
        })();
        Ok(PyRunSpec {
            inner: made.map_err(CoreError)?,
        })
    }

    /// The same spec with the master seed `seed`.
    fn with_seed(&self, seed: u64) -> PyRunSpec {
        PyRunSpec {
            inner: self.inner.with_seed(seed),
        }
    }

    /// Swap probability of every bond.
    fn probabilities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.probabilities())
    }

    /// The master seed, or None while it is still to be drawn.
    #[getter]
    fn seed(&self) -> Option<u64> {
        self.inner.seed()
    }

    /// Number of species of the run (2 for small and large).
    #[getter]
    fn species(&self) -> usize {
        self.inner.species()
    }

    /// `(height, columns)` of the lattice.
    #[getter]
    fn shape(&self) -> (usize, usize) {
        (self.inner.height(), self.inner.columns())
    }
}

/// Build the start of `spec` on `threads` workers; `bridge` sees the balanced initialiser's
/// rounds (Ctrl-C, progress).
fn build_lattice(
    spec: &RunSpec,
    threads: Option<usize>,
    bridge: &mut Bridge,
) -> kinsieve_core::Result<Lattice> {
    let (height, columns, seed) = (spec.height(), spec.columns(), spec.run_seed()?);
    with_threads(threads, || {
        initial_lattice_with_progress(height, columns, spec.start().clone(), seed, |p| {
            bridge.check(p.rounds_done, p.rounds)
        })
    })
}

/// The lattice as a `(height, columns)` uint8 array: species indices (0 = smallest) with
/// `indices`, else 1 = small (the smallest species), 0 = any other.
fn lattice_array<'py>(
    py: Python<'py>,
    lattice: &Lattice,
    indices: bool,
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let sites = if indices {
        lattice.try_to_species()
    } else {
        lattice.try_to_bytes()
    };
    let array = Array2::from_shape_vec(
        (lattice.height(), lattice.columns()),
        sites.map_err(CoreError)?,
    )
    .expect("height × columns sites");
    Ok(array.into_pyarray(py))
}

/// What one run of the automaton recorded (see `_core.pyi`).
#[pyclass(module = "kinsieve._core", frozen, get_all)]
pub struct RunResult {
    /// Step of each record (int64).
    steps: Py<PyArray1<i64>>,
    /// Small particles (the smallest species) per row at each record, `(records, height)`
    /// uint64.
    row_counts: Py<PyArray2<u64>>,
    /// Sites of each species per row at each record, `(records, species, height)` uint64,
    /// for a lattice of more than two species (None for two: `row_counts` says it all).
    species_counts: Option<Py<PyArray3<u64>>>,
    /// The step by which the answer was known.
    steps_taken: u64,
    /// Why the run ended.
    stop: &'static str,
    /// The kernel that ran.
    kernel: &'static str,
}

impl RunResult {
    fn new(py: Python<'_>, record: RunRecord, lattice: &Lattice) -> RunResult {
        let (height, planes) = (lattice.height(), lattice.planes());
        let records = record.record_steps.len();
        let steps: Vec<i64> = record.record_steps.iter().map(|&s| s as i64).collect();
        let (row_counts, species_counts) = if planes == 1 {
            let counts = Array2::from_shape_vec((records, height), record.row_counts)
                .expect("one row count per row per record");
            (counts, None)
        } else {
            let species =
                species_row_counts(&record.row_counts, planes, height, lattice.columns() as u64);
            let species = Array3::from_shape_vec((records, planes + 1, height), species)
                .expect("one count per species per row per record");
            // species 0 is the smallest
            let smallest = species.index_axis(Axis(1), 0).to_owned();
            (smallest, Some(species.into_pyarray(py).unbind()))
        };
        RunResult {
            steps: steps.into_pyarray(py).unbind(),
            row_counts: row_counts.into_pyarray(py).unbind(),
            species_counts,
            steps_taken: record.steps_taken,
            stop: stop_name(record.stop),
            kernel: record.kernel,
        }
    }
}

/// The run's result, or the error that interrupted it with the result so far attached as
/// `partial` (a `KeyboardInterrupt` from Ctrl-C, or what the progress callback raised).
fn finish_run(
    py: Python<'_>,
    record: RunRecord,
    lattice: &Lattice,
    raised: Option<PyErr>,
) -> PyResult<RunResult> {
    let interrupted = record.stop == Stop::Interrupted;
    let result = RunResult::new(py, record, lattice);
    if !interrupted {
        return Ok(result);
    }
    let err = raised.unwrap_or_else(|| PyKeyboardInterrupt::new_err("the run was interrupted"));
    err.value(py).setattr("partial", result)?;
    Err(err)
}

/// Step each gate was passed at, -1 where it was not.
fn gate_steps(gates: &Gates) -> Vec<i64> {
    gates
        .reached_at()
        .into_iter()
        .map(|s| s.map_or(-1, |s| s as i64))
        .collect()
}

fn stop_name(stop: Stop) -> &'static str {
    match stop {
        Stop::Completed => "completed",
        Stop::Frozen => "frozen",
        Stop::GatesSettled => "gates_settled",
        Stop::Interrupted => "interrupted",
    }
}

/// The automaton kernels this CPU can run, fastest first (`"scalar"` is always last).
#[pyfunction]
pub fn available_kernels() -> Vec<&'static str> {
    Kernel::available().into_iter().map(Kernel::name).collect()
}

/// Refuse a lattice shape no lattice can have; the memory a run needs is asked where it is
/// allocated (`check_run_memory`), not here.
#[pyfunction]
pub fn check_shape(height: usize, columns: usize) -> PyResult<()> {
    Lattice::check_dimensions(height, columns).map_err(CoreError)?;
    Ok(())
}

/// Refuse a run that cannot fit in the memory available (see `_core.pyi`).
#[pyfunction]
#[pyo3(signature = (
    height, columns, *, steps, record_every, gates=0, keep_lattice=false, threads=None, species=2
))]
#[allow(clippy::too_many_arguments)]
pub fn check_run_memory(
    height: usize,
    columns: usize,
    steps: u64,
    record_every: u64,
    gates: usize,
    keep_lattice: bool,
    threads: Option<usize>,
    species: usize,
) -> PyResult<()> {
    let size = RunSize {
        height,
        columns,
        steps,
        record_every,
        gates,
        keep_lattice,
        threads,
        species,
    };
    check_run(&size).map_err(CoreError)?;
    Ok(())
}

/// Refuse sites that a lattice of `species` species cannot hold, naming the first bad one
/// (see `_core.pyi`).
#[pyfunction]
#[pyo3(signature = (sites, *, species=2))]
pub fn check_sites(
    py: Python<'_>,
    sites: PyReadonlyArray2<'_, u8>,
    species: usize,
) -> PyResult<()> {
    let (height, columns) = sites.as_array().dim();
    let checked = match sites.as_slice() {
        Ok(sites) => py.detach(|| lattice::check_sites(height, columns, species, sites)),
        Err(_) => {
            let copied: Vec<u8> = sites.as_array().iter().copied().collect();
            lattice::check_sites(height, columns, species, &copied)
        }
    };
    checked.map_err(CoreError)?;
    Ok(())
}

/// Refuse the shares of a mixture unless there are 2 to `MAX_SPECIES`, each in [0, 1],
/// summing to 1 (the core's rule, `init_mixture::check_fractions`; see `_core.pyi`).
#[pyfunction]
pub fn check_fractions(fractions: Vec<f64>) -> PyResult<()> {
    kinsieve_core::init_mixture::check_fractions(&fractions).map_err(CoreError)?;
    Ok(())
}

/// Refuse a mixture's `(S, S)` sieve unless it is `species × species`, finite, with the
/// entries [u, l], u < l, in [0, 1] (the core's rule, as a run spec checks it; see
/// `_core.pyi`).
#[pyfunction]
#[pyo3(signature = (sieve, *, species))]
pub fn check_sieve(sieve: PyReadonlyArray2<'_, f64>, species: usize) -> PyResult<()> {
    let built = sieve_of(&sieve).map_err(CoreError)?;
    RuleSpec::new(Some(species), Some(built), 0.0).map_err(CoreError)?;
    Ok(())
}

/// The start of `spec` as a `(height, columns)` uint8 array: 1 = small, or species indices
/// for a mixture run.
#[pyfunction]
#[pyo3(signature = (spec, *, threads=None, progress=None))]
pub fn initial_lattice<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyRunSpec>,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyArray2<u8>>> {
    let spec = &spec.get().inner;
    let mut bridge = Bridge::new(progress);
    let built = py.detach(|| build_lattice(spec, threads, &mut bridge));
    let built = finish(built, bridge.raised.take())?;
    lattice_array(py, &built, spec.is_mixture())
}

/// An automaton that keeps its state between calls (see `_core.pyi`).
#[pyclass(module = "kinsieve._core", name = "Automaton")]
pub struct PyAutomaton {
    inner: CoreAutomaton,
    /// The gates being timed, carried from one advance to the next.
    gates: Option<Gates>,
}

#[pymethods]
impl PyAutomaton {
    #[new]
    #[pyo3(signature = (spec, *, threads=None, progress=None))]
    fn new(
        py: Python<'_>,
        spec: &Bound<'_, PyRunSpec>,
        threads: Option<usize>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<PyAutomaton> {
        let spec = &spec.get().inner;
        let mut bridge = Bridge::new(progress);
        let built = py.detach(|| {
            CoreAutomaton::from_spec_with_progress(spec, threads, |p| {
                bridge.check(p.rounds_done, p.rounds)
            })
        });
        let inner = finish(built, bridge.raised.take())?;
        Ok(PyAutomaton { inner, gates: None })
    }

    /// Take `steps` steps from where the automaton is (see `_core.pyi`).
    #[pyo3(signature = (steps, *, record_every, threads=None, progress=None))]
    fn advance(
        &mut self,
        py: Python<'_>,
        steps: u64,
        record_every: u64,
        threads: Option<usize>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<RunResult> {
        // Settled gates no longer stop a run; they keep their times.
        let timing = self.gates.as_ref().is_some_and(|g| !g.all_settled());
        let gates = match &self.gates {
            Some(gates) if timing => Some(gates.try_clone().map_err(CoreError)?),
            _ => None,
        };
        let plan = RunPlan {
            steps,
            record_every,
            gates,
            stop_when_frozen: true,
            threads,
        };
        let mut bridge = Bridge::new(progress);
        let inner = &mut self.inner;
        let record = py.detach(|| run(inner, plan, |p| bridge.check(p.step, p.steps)));
        let mut record = record.map_err(CoreError)?;
        if timing {
            self.gates = record.gates.take();
        }
        finish_run(py, record, self.inner.lattice(), bridge.raised.take())
    }

    /// Start timing gates at `heights` for `species` from the current step (None: stop).
    #[pyo3(signature = (heights, *, species, passed=0.9))]
    fn watch_gates(
        &mut self,
        py: Python<'_>,
        heights: Option<PyReadonlyArray1<'_, f64>>,
        species: &str,
        passed: f64,
    ) -> PyResult<()> {
        let species = Species::from_name(species).map_err(CoreError)?;
        if heights.is_some() {
            self.inner.check_gates_allowed().map_err(CoreError)?;
        }
        self.gates = match heights {
            None => None,
            Some(heights) => {
                let heights = heights.as_slice()?;
                let (lattice, step) = (self.inner.lattice(), self.inner.step());
                // Scanning a large lattice for the species' counts lets other threads run.
                let gates = py.detach(|| Gates::new_at(species, heights, passed, lattice, step));
                Some(gates.map_err(CoreError)?)
            }
        };
        Ok(())
    }

    /// Step each watched gate was passed at (-1: not yet), or None without gates.
    fn gate_steps<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<i64>>> {
        self.gates.as_ref().map(|g| gate_steps(g).into_pyarray(py))
    }

    /// Whether each watched gate can be passed at all, or None without gates.
    fn gate_reachable<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<bool>>> {
        self.gates
            .as_ref()
            .map(|g| PyArray1::from_vec(py, g.reachable()))
    }

    /// Steps taken since the start.
    #[getter]
    fn step(&self) -> u64 {
        self.inner.step()
    }

    /// `(height, columns)` of the lattice.
    #[getter]
    fn shape(&self) -> (usize, usize) {
        let lattice = self.inner.lattice();
        (lattice.height(), lattice.columns())
    }

    /// Swap probability of each bond, as the state holds them.
    fn probabilities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.probabilities())
    }

    /// 1 when the seed script's column/step parity is used, else 0.
    #[getter]
    fn parity_offset(&self) -> usize {
        self.inner.parts().parity_offset
    }

    /// The remixing probability q of the rule (0: the thesis's rule).
    #[getter]
    fn remix(&self) -> f64 {
        self.inner.mixture_rule().map_or(0.0, Mixture::remix)
    }

    /// The kernel that advances the lattice.
    #[getter]
    fn kernel(&self) -> &'static str {
        self.inner.kernel().name()
    }

    /// Random words the next `steps` steps would draw per candidate word (counted on a copy;
    /// the state does not change).
    fn random_words_per_candidate_word(&self, py: Python<'_>, steps: u64) -> PyResult<f64> {
        let inner = &self.inner;
        let count = py.detach(|| count_draws(inner, steps)).map_err(CoreError)?;
        Ok(count.words_per_candidate())
    }

    /// Small particles (the smallest species) in each row now, bottom first.
    fn row_counts<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        let lattice = self.inner.lattice();
        let mut counts = lattice.row_counts();
        // plane 0 comes first: it counts the smallest species
        counts.truncate(lattice.height());
        counts.into_pyarray(py)
    }

    /// Sites of each species in each row now, `(species, height)`, smallest species first.
    fn species_counts<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u64>> {
        let lattice = self.inner.lattice();
        let (height, planes) = (lattice.height(), lattice.planes());
        let counts = species_row_counts(
            &lattice.row_counts(),
            planes,
            height,
            lattice.columns() as u64,
        );
        Array2::from_shape_vec((planes + 1, height), counts)
            .expect("one count per species per row")
            .into_pyarray(py)
    }

    /// The sieve of the rule, `(species, species)`, or None for the thesis's rule (and for
    /// remixing of small and large), whose sieve is all ones.
    fn sieve<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.inner.mixture_rule().map(|rule| {
            let s = rule.species();
            Array2::from_shape_vec((s, s), rule.sieve().entries().to_vec())
                .expect("species × species entries")
                .into_pyarray(py)
        })
    }

    /// Number of species the lattice holds (2 for small and large).
    #[getter]
    fn species(&self) -> usize {
        self.inner.lattice().species()
    }

    /// A copy of the lattice now, `(height, columns)` uint8: species indices with `indices`,
    /// else 1 = small.
    #[pyo3(signature = (*, indices=false))]
    fn lattice<'py>(&self, py: Python<'py>, indices: bool) -> PyResult<Bound<'py, PyArray2<u8>>> {
        lattice_array(py, self.inner.lattice(), indices)
    }

    /// The checkpoint of the whole state, holding `spec`: written straight into the bytes
    /// object, so that saving holds the state and one copy of it.
    fn to_bytes<'py>(&self, py: Python<'py>, spec: &str) -> PyResult<Bound<'py, PyBytes>> {
        let (automaton, gates) = (&self.inner, self.gates.as_ref());
        let len = resume::saved_len(automaton, gates, spec);
        check_checkpoint_size(len, resume::SAVE_REDUCE)?;
        PyBytes::new_with(py, len, |buf| {
            py.detach(|| resume::save_into(buf, automaton, gates, spec));
            Ok(())
        })
    }

    /// Refuse (CheckpointError) the start and seed of a `spec` that this
    /// automaton cannot have come from (see `_core.pyi`).
    fn check_start(&self, py: Python<'_>, spec: &Bound<'_, PyRunSpec>) -> PyResult<()> {
        let (spec, inner) = (&spec.get().inner, &self.inner);
        let checked = py.detach(|| resume::check_start(inner, spec.start(), spec.run_seed()?));
        Ok(checked.map_err(CoreError)?)
    }

    /// What the watched gates were made of, `(heights, species, passed)`, or None.
    fn gate_request(&self) -> Option<(Vec<f64>, &'static str, f64)> {
        self.gates.as_ref().map(|gates| {
            let request = gates.request();
            let species = match request.species {
                Species::Large => "large",
                Species::Small => "small",
            };
            (request.heights.clone(), species, request.passed)
        })
    }

    /// The automaton and spec a checkpoint of `to_bytes` holds.
    #[staticmethod]
    fn from_bytes(py: Python<'_>, data: &[u8]) -> PyResult<(PyAutomaton, String)> {
        let saved = py.detach(|| resume::load(data)).map_err(CoreError)?;
        let automaton = PyAutomaton {
            inner: saved.automaton,
            gates: saved.gates,
        };
        Ok((automaton, saved.spec))
    }
}

/// Refuse a checkpoint of `len` bytes that the memory available cannot hold, naming the
/// parameter `reduce` behind its size, before Python is asked for it (a failed request there
/// would name no parameter).
pub fn check_checkpoint_size(len: usize, reduce: &'static str) -> PyResult<()> {
    let checked = kinsieve_core::memory::check_size("the checkpoint", reduce, len as u128);
    Ok(checked.map_err(CoreError)?)
}
