"""Types of the compiled extension ``kinsieve._core`` (thin bindings of kinsieve-core)."""

from collections.abc import Callable
from typing import Any, Literal, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "BUILD_PROFILE",
    "MAX_SPECIES",
    "MAX_STEPS",
    "MAX_THREADS",
    "MIXTURE_TRADES_PER_LINE",
    "TRADES_PER_LINE",
    "Automaton",
    "CheckpointError",
    "ContinuumSolver",
    "ContinuumState",
    "ParameterError",
    "RunResult",
    "RunSpec",
    "__version__",
    "available_kernels",
    "balanced_margins",
    "bond_heights",
    "bond_probabilities",
    "canonical_ring_current",
    "check_cells",
    "check_fractions",
    "check_run_memory",
    "check_shape",
    "check_sieve",
    "check_sites",
    "closure_names",
    "current_table",
    "initial_lattice",
    "measured_flux",
    "mixture_flux",
    "mixture_scheme",
    "record_steps",
    "remix_current",
    "remix_diffusion",
    "remix_diffusivity",
    "ring_current",
    "scheme_names",
    "seed_run_length",
    "shape_names",
    "shape_values",
    "sieve_all_ones",
    "solve_mixture",
    "solve_mixture_measured",
    "tasep_current",
    "tasep_current_curvature",
    "tasep_current_slope",
]

__version__: str
BUILD_PROFILE: Literal["debug", "release"]
#: Most worker threads a run may ask for.
MAX_THREADS: int
#: Most steps a run may take (2**63 - 1: record steps are int64).
MAX_STEPS: int
#: Most species a mixture run may hold.
MAX_SPECIES: int
#: Curveball trades per line of a balanced start of two species.
TRADES_PER_LINE: int
#: Curveball trades per line of a balanced start of three species or more.
MIXTURE_TRADES_PER_LINE: int

class CheckpointError(ValueError):
    """A checkpoint that cannot be read (see :mod:`kinsieve.errors`)."""

class ParameterError(ValueError):
    """A parameter out of its domain; ``parameter`` is its name (see :mod:`kinsieve.errors`)."""

    #: The parameter's name as the caller spells it (set on each instance).
    parameter: str

@final
class RunResult:
    """What one run of the automaton recorded.

    If the run is interrupted (Ctrl-C, or an exception from the progress callback), that
    exception is raised with the result so far attached as its ``partial`` attribute.
    """

    @property
    def steps(self) -> npt.NDArray[np.int64]:
        """Step of each record, counted from the automaton's start."""
    @property
    def row_counts(self) -> npt.NDArray[np.uint64]:
        """``(records, height)`` small particles (the smallest species) per row at each
        record."""
    @property
    def species_counts(self) -> npt.NDArray[np.uint64] | None:
        """``(records, species, height)`` sites of each species per row at each record,
        smallest first, for a lattice of more than two species (None for two)."""
    @property
    def steps_taken(self) -> int:
        """The step by which the answer was known (the end, a frozen or settled step)."""
    @property
    def stop(self) -> Literal["completed", "frozen", "gates_settled", "interrupted"]:
        """Why the run ended."""
    @property
    def kernel(self) -> str:
        """The kernel that ran: ``"scalar"``, ``"avx2"`` or ``"avx512"``."""

@final
class RunSpec:
    """Every input of an automaton run, checked once, when it is made: the core's spec that
    :class:`kinsieve.RunSpec` makes and the engines take as it is."""

    def __new__(
        cls,
        height: int,
        columns: int,
        probabilities: npt.NDArray[np.float64],
        *,
        init: str | bytes | npt.NDArray[np.uint8],
        phi0: float | None,
        fractions: list[float] | None,
        sieve: npt.NDArray[np.float64] | None,
        remix: float,
        seed: int | None,
        seed_compat: bool,
    ) -> RunSpec:
        """The spec of a ``height × columns`` run with one swap probability per bond.
        ``init`` is a start's name, ``"balanced"``, ``"layered"`` (of ``phi0`` small, or of
        the species shares ``fractions``, smallest first, which replace ``phi0``) or a
        contaminant layer filling a share ``phi0`` of the rows, ``"large_bottom"`` or
        ``"small_top"`` (the only starts gates accept); or a given lattice: for small and large
        the sites as ``numpy.packbits(lattice, axis=None)`` packs them (bytes) or as a 0/1
        array, for a mixture run an array of species indices. ``fractions`` makes it a mixture
        run: a smaller species u above a larger l swaps with probability f · sieve[u, l] +
        remix, a larger above a smaller with ``remix`` (``sieve`` ``(S, S)``, None: all ones);
        without, a small particle above a large one swaps with f + ``remix``, a large one above
        a small one with ``remix``. ``seed`` None is still to be drawn (:meth:`with_seed`);
        ``seed_compat`` uses the seed script's column/step parity.

        ValueError naming the parameter when the shape is no lattice's (fewer than 2 rows or
        1 column, or more words than memory can address), a bond's probability is outside
        [0, 1] or there are not ``height - 1`` of them, the sieve's entries [u, l], u < l,
        are outside [0, 1] or others not finite, ``remix`` is outside [0, 1], some pair would
        swap with probability above 1 at some bond, the fractions are not 2 to
        ``MAX_SPECIES`` shares in [0, 1] summing to 1, ``phi0`` is outside [0, 1], or the
        start does not fit the shape or the species."""
    def with_seed(self, seed: int) -> RunSpec:
        """The same spec with the master seed ``seed`` (nothing else is checked again)."""
    def probabilities(self) -> npt.NDArray[np.float64]:
        """Swap probability of each bond."""
    @property
    def seed(self) -> int | None:
        """The master seed, or None while it is still to be drawn."""
    @property
    def species(self) -> int:
        """Number of species of the run (2 for small and large)."""
    @property
    def shape(self) -> tuple[int, int]:
        """``(height, columns)`` of the lattice."""

@final
class Automaton:
    """An automaton that keeps its lattice, step and random streams between calls."""

    def __new__(
        cls,
        spec: RunSpec,
        *,
        threads: int | None = None,
        progress: Callable[[int, int], Any] | None = None,
    ) -> Automaton:
        """The automaton of ``spec`` at step 0 (its seed must be drawn), nothing checked
        again. ``progress(rounds_done, rounds)`` is called between the balanced
        initialiser's Curveball rounds, where Ctrl-C is noticed; ``threads`` workers build
        the start (None: one per core), which does not depend on it."""
    def advance(
        self,
        steps: int,
        *,
        record_every: int,
        threads: int | None = None,
        progress: Callable[[int, int], Any] | None = None,
    ) -> RunResult:
        """Take ``steps`` steps from where the automaton is, recording on the absolute
        schedule: the start only at step 0, every multiple of ``record_every`` after it, and
        the last step. ``progress(done, steps)`` is called between chunks."""
    def watch_gates(
        self, heights: npt.NDArray[np.float64] | None, *, species: str, passed: float = 0.9
    ) -> None:
        """Time gates at ``heights`` for ``species`` from the current step (None: stop).
        The gates are part of the state (checkpoints keep them); an advance stops once every
        gate that can be passed has been, and settled gates no longer stop one."""
    def gate_steps(self) -> npt.NDArray[np.int64] | None:
        """Step each watched gate was passed at, -1 where not yet (None without gates)."""
    def gate_reachable(self) -> npt.NDArray[np.bool_] | None:
        """Whether each watched gate can be passed at all (None without gates)."""
    def check_start(self, spec: RunSpec) -> None:
        """Refuse (CheckpointError) a ``spec`` whose start and seed this
        automaton cannot have come from: the amount of every species is conserved, and at
        step 0 the streams are the seed's."""
    def gate_request(self) -> tuple[list[float], str, float] | None:
        """What the watched gates were made of, ``(heights, species, passed)``, or None."""
    @property
    def step(self) -> int:
        """Steps taken since the start."""
    @property
    def shape(self) -> tuple[int, int]:
        """``(height, columns)`` of the lattice."""
    def probabilities(self) -> npt.NDArray[np.float64]:
        """Swap probability of each bond, as the state holds them."""
    @property
    def parity_offset(self) -> int:
        """1 when the seed script's column/step parity is used, else 0."""
    @property
    def remix(self) -> float:
        """The remixing probability q of the rule (0: the thesis's rule)."""
    @property
    def kernel(self) -> str:
        """The kernel that advances the lattice."""
    def random_words_per_candidate_word(self, steps: int) -> float:
        """Random words the next ``steps`` steps would draw per candidate word (counted on a
        copy; the state does not change)."""
    def sieve(self) -> npt.NDArray[np.float64] | None:
        """The rule's ``(species, species)`` sieve, or None for the thesis's rule (and for
        remixing of small and large), whose sieve is all ones."""
    @property
    def species(self) -> int:
        """Number of species the lattice holds (2 for small and large)."""
    def row_counts(self) -> npt.NDArray[np.uint64]:
        """Small particles (the smallest species) in each row now, bottom first."""
    def species_counts(self) -> npt.NDArray[np.uint64]:
        """``(species, height)`` sites of each species in each row now, smallest first."""
    def lattice(self, *, indices: bool = False) -> npt.NDArray[np.uint8]:
        """A copy of the lattice now, ``(height, columns)`` uint8: species indices (0 =
        smallest) with ``indices``, else 1 = small (the smallest species)."""
    def to_bytes(self, spec: str) -> bytes:
        """The checkpoint of the whole state, holding ``spec``, written straight into the
        bytes (MemoryError when they do not fit)."""
    @staticmethod
    def from_bytes(data: bytes) -> tuple[Automaton, str]:
        """The automaton and the spec a checkpoint holds; CheckpointError naming the problem for a
        foreign, truncated, corrupted, incompatible or impossible one, MemoryError for a valid
        one that does not fit in memory."""

def available_kernels() -> list[str]:
    """The automaton kernels this CPU can run, fastest first (``"scalar"`` is always last);
    ``KINSIEVE_KERNEL`` may name any of them, or ``"auto"``."""

def initial_lattice(
    spec: RunSpec,
    *,
    threads: int | None = None,
    progress: Callable[[int, int], Any] | None = None,
) -> npt.NDArray[np.uint8]:
    """The start of ``spec`` (its seed must be drawn), ``(height, columns)`` uint8, row 0 at
    the bottom, 1 = small; for a mixture run species indices (0 = smallest).

    ``progress(rounds_done, rounds)`` is called between the balanced initialiser's Curveball
    rounds, where Ctrl-C is noticed. ``threads`` workers trade (None: one per core); the
    lattice does not depend on it.
    """

def check_fractions(fractions: list[float]) -> None:
    """Raise ParameterError naming ``fractions`` unless there are 2 to ``MAX_SPECIES`` shares,
    each in [0, 1], summing to 1 within 1e-12 (the one rule of a mixture's shares)."""

def check_sieve(sieve: npt.NDArray[np.float64], *, species: int) -> None:
    """Raise ParameterError naming ``sieve`` (or ``fractions`` for fewer than 2 species) unless
    ``sieve`` is ``species × species``, finite, with the entries [u, l], u < l, in [0, 1] (the
    one rule of a sieve, as a run spec checks it)."""

def check_sites(sites: npt.NDArray[np.uint8], *, species: int = 2) -> None:
    """Raise ParameterError naming ``init`` and the first bad site if ``sites`` holds anything but
    0 (large) and 1 (small), or for ``species`` > 2 anything but species indices 0 to
    ``species - 1``."""

def check_shape(height: int, columns: int) -> None:
    """Raise ValueError if no lattice can be ``height × columns`` (fewer than 2 rows or 1
    column). Memory is not asked here: ``check_run_memory`` asks it where a run is made."""

def check_run_memory(
    height: int,
    columns: int,
    *,
    steps: int,
    record_every: int,
    gates: int = 0,
    keep_lattice: bool = False,
    threads: int | None = None,
    species: int = 2,
) -> None:
    """Raise MemoryError, naming the parameter to reduce, when a run's lattice, state,
    records, gates, tallies and final lattice cannot fit in the memory available now;
    ValueError for a bad ``threads`` or ``steps``. A mixture of ``species`` > 2 sizes is
    counted as a run ``species`` times as high (its planes and species records)."""

@final
class ContinuumState:
    """A copy of what advancing a ``ContinuumSolver`` changes (φ, τ, steps, steadiness)."""

    @property
    def tau(self) -> float: ...

@final
class ContinuumSolver:
    """The continuum equation on ``len(phi0)`` cells with interface frequencies ``f``, started
    at τ = 0 and advanced on request; its φ at any time equals a one-shot solve's."""

    def __new__(
        cls,
        f: npt.NDArray[np.float64],
        phi0: npt.NDArray[np.float64],
        *,
        scheme: str,
        closure: str,
        k: float,
        length: float = 1.0,
        cfl: float | None = None,
        diffusion: float = 0.0,
        remix: float = 0.0,
        height: int | None = None,
    ) -> ContinuumSolver: ...
    def advance_to(self, tau: float) -> None:
        """Advance to exactly ``tau``; Ctrl-C is noticed every few million cell updates."""
    def record(self, tau: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """Advance through the output times ``tau``; φ at each, ``(len(tau), cells)``."""
    @property
    def phi(self) -> npt.NDArray[np.float64]: ...
    @property
    def tau(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def steady(self) -> bool: ...
    @property
    def mass(self) -> float: ...
    @property
    def frequencies(self) -> npt.NDArray[np.float64]: ...
    @property
    def scheme(self) -> str: ...
    @property
    def closure(self) -> str: ...
    @property
    def k(self) -> float: ...
    @property
    def length(self) -> float: ...
    @property
    def cfl(self) -> float: ...
    @property
    def diffusion(self) -> float:
        """The remixing diffusion coefficient D (0 without)."""
    def snapshot(self) -> ContinuumState:
        """A copy of the changing state, for ``restore``."""
    def restore(self, state: ContinuumState) -> None:
        """Put back a state this solver (or a copy) took by ``snapshot``; ValueError for a state
        of another grid, other inputs or another start."""
    def to_checkpoint(
        self,
        spec: str,
        zeta: npt.NDArray[np.float64],
        edges: npt.NDArray[np.float64],
        weights: npt.NDArray[np.float64],
    ) -> bytes:
        """The checkpoint (kind ``"continuum"``) of the solver drawn on the grid ``zeta``,
        ``edges``, ``weights``, with the front end's ``spec``."""
    @staticmethod
    def from_checkpoint(
        data: bytes,
    ) -> tuple[
        str,
        ContinuumSolver,
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
    ]:
        """``(spec, solver, zeta, edges, weights)`` from checkpoint bytes; CheckpointError for a
        bad or impossible file, MemoryError for a valid one that does not fit in memory."""

def scheme_names() -> list[str]:
    """Names of the continuum schemes."""

def closure_names() -> list[str]:
    """Names of the flux closures."""

def solve_mixture(
    f: npt.NDArray[np.float64],
    start: npt.NDArray[np.float64],
    sieve_entries: npt.NDArray[np.float64],
    tau: npt.NDArray[np.float64],
    *,
    scheme: str,
    closure: str,
    k: float,
    cfl: float | None = None,
    remix: float = 0.0,
    height: int | None = None,
) -> npt.NDArray[np.float64]:
    """The fractions ``(len(tau), S, cells)`` of a mixture started at ``start`` (S × cells)."""

def mixture_flux(
    fractions: npt.NDArray[np.float64],
    sieve_entries: npt.NDArray[np.float64],
    *,
    closure: str,
    k: float,
) -> npt.NDArray[np.float64]:
    """The constant-profile mixture flux of every species at the states ``(S, points)``."""

def ring_current(
    counts: list[int],
    sieve_entries: npt.NDArray[np.float64],
    *,
    remix: float,
    f: float,
    length: int,
    words: int,
    burn_in: int,
    steps: int,
    seed: int,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """The current of every partial sum per bond per full step on periodic rings of
    ``counts`` sites of each species, and its standard error over the words."""

def current_table(
    sieve_entries: npt.NDArray[np.float64],
    *,
    remix: float,
    f: float,
    grid: int,
    length: int,
    words: int,
    burn_in: int,
    steps: int,
    seed: int,
    progress: Callable[[int, int], object] | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Fractions ``(nodes, S)``, current and standard error ``(nodes, S - 1)`` of the rings
    at every composition of the grid of the simplex in steps of ``1/grid``."""

def solve_mixture_measured(
    f: npt.NDArray[np.float64],
    start: npt.NDArray[np.float64],
    sieve_entries: npt.NDArray[np.float64],
    tau: npt.NDArray[np.float64],
    *,
    grid: int,
    levels: list[float],
    current: npt.NDArray[np.float64],
    k: float,
    cfl: float | None = None,
    diffusion: float = 0.0,
) -> npt.NDArray[np.float64]:
    """The fractions ``(len(tau), S, cells)`` of a mixture with the measured current
    ``(levels, nodes, S - 1)`` interpolated (local Lax–Friedrichs)."""

def sieve_all_ones(sieve_entries: npt.NDArray[np.float64]) -> bool:
    """Whether every used entry of the sieve is 1."""

def canonical_ring_current(length: int, particles: int, p: float) -> float:
    """The exact binary current per bond per full step on one ring at fixed count."""

def measured_flux(
    fractions: npt.NDArray[np.float64],
    sieve_entries: npt.NDArray[np.float64],
    *,
    grid: int,
    levels: list[float],
    current: npt.NDArray[np.float64],
    f: float,
) -> npt.NDArray[np.float64]:
    """The interpolated species fluxes over f of a measured table at ``(S, points)``."""

def mixture_scheme(sieve_entries: npt.NDArray[np.float64], scheme: str | None = None) -> str:
    """The scheme a mixture is solved with: ``scheme`` checked, or the sieve's default."""

def check_cells(cells: int) -> None:
    """Raise MemoryError naming ``cells`` when a continuum grid of ``cells`` cells cannot fit
    in the memory available."""

def remix_diffusivity(height: int, *, k: float, remix: float) -> float:
    """The remixing diffusion coefficient D = q/(kN) in ζ, τ units."""

def tasep_current(
    rho: npt.NDArray[np.float64], p: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """The exact TASEP current J(ρ, p) elementwise (arrays of one shape)."""

def remix_current(
    rho: npt.NDArray[np.float64], f: npt.NDArray[np.float64], *, remix: float
) -> npt.NDArray[np.float64]:
    """The exact current J(ρ; f, q) of the remixing rule elementwise (arrays of one shape)."""

def remix_diffusion(
    rho: npt.NDArray[np.float64], f: npt.NDArray[np.float64], *, remix: float
) -> npt.NDArray[np.float64]:
    """The remixing rule's collective diffusion D(ρ; f, q) in rows² per full step."""

def tasep_current_slope(
    rho: npt.NDArray[np.float64], p: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """∂J/∂ρ of the exact TASEP current, elementwise."""

def tasep_current_curvature(
    rho: npt.NDArray[np.float64], p: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """∂²J/∂ρ² of the exact TASEP current, elementwise."""

def shape_values(name: str, zeta: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """g(ζ) of a named shape."""

def balanced_margins(
    height: int, columns: int, phi0: float
) -> tuple[npt.NDArray[np.uint64], npt.NDArray[np.uint64]]:
    """Row sums and column sums of the balanced start of a ``height × columns`` lattice at
    small fraction ``phi0``, the larger sums listed first (the initialiser places them on
    uniformly random lines)."""

def bond_heights(height: int, seed_compat: bool) -> npt.NDArray[np.float64]:
    """Height ζ at which each of the ``height - 1`` bonds is evaluated (MemoryError naming
    ``height`` when they cannot fit in memory)."""

def bond_probabilities(
    name: str, k: float, height: int, seed_compat: bool
) -> npt.NDArray[np.float64]:
    """Swap probability ``k g(ζ)`` of each bond of a named shape (top bond 0 with
    ``seed_compat``; MemoryError naming ``height`` when they cannot fit in memory)."""

def seed_run_length(name: str) -> float:
    """The seed script's run length of a named profile, in units of t_c = 2N/k."""

def shape_names() -> list[str]:
    """Names of the built-in shapes."""

def record_steps(steps: int, record_every: int, height: int) -> npt.NDArray[np.int64]:
    """Steps at which a run records the state of its ``height`` rows: 0, every
    ``record_every`` steps, and the last step (ValueError/MemoryError when it cannot)."""
