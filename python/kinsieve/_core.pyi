"""Types of the compiled extension ``kinsieve._core`` (thin bindings of kinsieve-core)."""

from collections.abc import Callable
from typing import Any, Literal, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "BUILD_PROFILE",
    "MAX_STEPS",
    "MAX_THREADS",
    "ContinuumSolver",
    "ContinuumState",
    "__version__",
    "available_kernels",
    "balanced_margins",
    "bond_heights",
    "check_run_memory",
    "check_shape",
    "closure_names",
    "initial_lattice",
    "mixture_flux",
    "mixture_scheme",
    "remix_diffusivity",
    "scheme_names",
    "seed_run_length",
    "shape_names",
    "shape_values",
    "simulate",
    "solve_mixture",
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

def simulate(
    height: int,
    columns: int,
    probabilities: npt.NDArray[np.float64],
    *,
    start: str,
    fraction: float,
    seed: int,
    steps: int,
    record_every: int,
    parity_offset: int = 0,
    threads: int | None = None,
    lattice: npt.NDArray[np.uint8] | None = None,
    gate_heights: npt.NDArray[np.float64] | None = None,
    gate_passed: float = 0.9,
    stop_when_frozen: bool = True,
    keep_lattice: bool = False,
    progress: Callable[[int, int], Any] | None = None,
    init_progress: Callable[[int, int], Any] | None = None,
) -> dict[str, Any]:
    """Run the automaton.

    ``progress(step, steps)`` is called between chunks of steps, ``init_progress(rounds_done,
    rounds)`` between the balanced initialiser's Curveball rounds; both are where Ctrl-C is
    noticed.

    Returns a dict: ``steps`` (int64, step of each record), ``row_counts`` ((records, height)
    uint64 small particles per row), ``steps_taken`` (int), ``stop`` ("completed", "frozen" or
    "gates_settled"), ``kernel`` (the kernel that ran: "scalar", "avx2" or "avx512"), with
    gates also ``gate_steps`` (int64, -1 where not passed) and ``gate_reachable`` (bool), with
    ``keep_lattice`` also ``lattice`` ((height, columns) uint8).
    """

def available_kernels() -> list[str]:
    """The automaton kernels this CPU can run, fastest first (``"scalar"`` is always last);
    ``KINSIEVE_KERNEL`` may name any of them, or ``"auto"``."""

def initial_lattice(
    height: int,
    columns: int,
    *,
    start: str,
    fraction: float,
    seed: int,
    lattice: npt.NDArray[np.uint8] | None = None,
    progress: Callable[[int, int], Any] | None = None,
) -> npt.NDArray[np.uint8]:
    """The starting lattice, ``(height, columns)`` uint8, row 0 at the bottom, 1 = small.

    ``progress(rounds_done, rounds)`` is called between the balanced initialiser's Curveball
    rounds, where Ctrl-C is noticed.
    """

def check_shape(height: int, columns: int) -> None:
    """Raise ValueError/MemoryError if a ``height × columns`` lattice cannot be built."""

def check_run_memory(
    height: int,
    columns: int,
    *,
    steps: int,
    record_every: int,
    gates: int = 0,
    keep_lattice: bool = False,
    threads: int | None = None,
) -> None:
    """Raise MemoryError, naming the parameter to reduce, when a run's lattice, state,
    records, gates, tallies and final lattice cannot fit in the memory available now;
    ValueError for a bad ``threads`` or ``steps``."""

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
        """Put back a state taken by ``snapshot`` (ValueError for another grid's state)."""
    def to_checkpoint(self, spec: str) -> bytes:
        """The checkpoint (kind ``"continuum"``) of the solver, with the front end's ``spec``."""
    @staticmethod
    def from_checkpoint(data: bytes) -> tuple[str, ContinuumSolver]:
        """``(spec, solver)`` from checkpoint bytes; ValueError for a bad file."""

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
    diffusion: float = 0.0,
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

def mixture_scheme(sieve_entries: npt.NDArray[np.float64], scheme: str | None = None) -> str:
    """The scheme a mixture is solved with: ``scheme`` checked, or the sieve's default."""

def remix_diffusivity(height: int, *, k: float, remix: float) -> float:
    """The remixing diffusion coefficient D = q/(kN) in ζ, τ units."""

def tasep_current(
    rho: npt.NDArray[np.float64], p: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """The exact TASEP current J(ρ, p) elementwise (arrays of one shape)."""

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
    """Height ζ at which each of the ``height - 1`` bonds is evaluated."""

def seed_run_length(name: str) -> float:
    """The seed script's run length of a named profile, in units of t_c = 2N/k."""

def shape_names() -> list[str]:
    """Names of the built-in shapes."""
