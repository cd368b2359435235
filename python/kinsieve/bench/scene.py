"""What the benchmark measures: its two scenes, the methods and how far each is pushed (the row
type of ``speed_vs_error.csv`` is :class:`~kinsieve.bench.measurement.Measurement`)."""

from __future__ import annotations

from dataclasses import dataclass

from ..continuum import SCHEMES
from ..spec import steps_for_length

# Measurement was defined here: the name stays, so older pickles of rows still load.
from .measurement import Measurement as Measurement
from .peers import pyclaw as pyclaw_peer


@dataclass(frozen=True)
class BenchScene:
    """What every method of one scene solves: a named profile, its parameters and the end time.

    Attributes
    ----------
    profile : str
        A named profile shape (:data:`kinsieve.profiles` names).
    k : float
        Swap probability scale.
    phi0 : float
        Uniform starting concentration of small particles.
    height : int
        Rows of the automaton's column.
    tau : float
        Final dimensionless time.
    """

    profile: str
    k: float
    phi0: float
    height: int
    tau: float

    @property
    def steps(self) -> int:
        """The automaton's steps to :attr:`tau`."""
        return steps_for_length(self.tau, self.k, self.height)


#: The two scenes: the headline (constant f) and Bagnold shear.
SCENES = {
    "constant": BenchScene(profile="simple", k=0.5, phi0=0.3, height=200, tau=0.5),
    "bagnold": BenchScene(profile="bagnold", k=0.5, phi0=0.3, height=200, tau=0.5),
}
BENCH_METHODS = (
    "automaton",
    "numpy_automaton",
    *SCHEMES,
    "finite_difference",
    "continuum_mean_field",
    "continuum_automaton",
    "continuum_finite_depth",
    *pyclaw_peer.PYCLAW_METHODS,
)
#: The price of the closure: (method, closure, at the automaton's finite depth?). Each
#: closure's N → ∞ limit, and the exact current at the scene's own number of rows.
CLOSURE_VARIANTS = (
    ("continuum_mean_field", "mean_field", False),
    ("continuum_automaton", "automaton", False),
    ("continuum_finite_depth", "automaton", True),
)


@dataclass(frozen=True)
class Sizes:
    """How far each method is pushed."""

    columns: tuple[int, ...]
    numpy_columns: tuple[int, ...]
    cells: tuple[int, ...]
    closure_cells: tuple[int, ...]
    fd_cells: tuple[int, ...]
    repeats: int

    def measurements_per_scene(self) -> int:
        """How many rows :meth:`SceneBench.measurements` yields with these sizes."""
        return (
            len(self.columns)
            + len(self.numpy_columns)
            + len(SCHEMES) * len(self.cells)
            + len(self.fd_cells)
            + len(CLOSURE_VARIANTS) * len(self.closure_cells)
            + (
                len(pyclaw_peer.PYCLAW_METHODS) * len(self.cells)
                if pyclaw_peer.missing() is None
                else 0
            )
        )

    @classmethod
    def for_mode(cls, quick: bool) -> Sizes:
        """The full report, or the quick one (CI: a few minutes on two cores)."""
        if quick:
            return cls(
                columns=(2**8, 2**10, 2**12, 2**14),
                numpy_columns=(2**8, 2**10),
                cells=(100, 200, 400, 800),
                closure_cells=(100, 200, 400),
                fd_cells=(50, 100, 200),
                repeats=3,
            )
        return cls(
            columns=tuple(2**e for e in range(8, 19, 2)),
            numpy_columns=(2**8, 2**10, 2**12),
            cells=(100, 200, 400, 800, 1600, 3200),
            closure_cells=(100, 200, 400, 800, 1600),
            fd_cells=(50, 100, 200, 400, 800),
            repeats=3,
        )
