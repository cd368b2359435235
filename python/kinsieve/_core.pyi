"""Types of the compiled extension ``kinsieve._core`` (thin bindings of kinsieve-core)."""

from collections.abc import Callable
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

__all__ = [
    "BUILD_PROFILE",
    "MAX_STEPS",
    "MAX_THREADS",
    "__version__",
    "available_kernels",
    "bond_heights",
    "check_run_memory",
    "check_shape",
    "continuum_solve",
    "initial_lattice",
    "record_steps",
    "seed_run_length",
    "shape_names",
    "shape_values",
    "simulate",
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

def continuum_solve(
    f: npt.NDArray[np.float64],
    phi0: npt.NDArray[np.float64],
    tau: npt.NDArray[np.float64],
    *,
    scheme: str,
    closure: str,
    k: float,
    length: float = 1.0,
    cfl: float | None = None,
) -> npt.NDArray[np.float64]:
    """Solve the continuum equation on ``len(phi0)`` cells with interface frequencies ``f``;
    returns φ at each ``tau``, ``(len(tau), cells)``."""

def shape_values(name: str, zeta: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """g(ζ) of a named shape."""

def bond_heights(height: int, seed_compat: bool) -> npt.NDArray[np.float64]:
    """Height ζ at which each of the ``height - 1`` bonds is evaluated."""

def seed_run_length(name: str) -> float:
    """The seed script's run length of a named profile, in units of t_c = 2N/k."""

def shape_names() -> list[str]:
    """Names of the built-in shapes."""

def record_steps(steps: int, record_every: int, height: int) -> npt.NDArray[np.int64]:
    """Steps at which a run records the state of its ``height`` rows: 0, every
    ``record_every`` steps, and the last step (ValueError/MemoryError when it cannot)."""
