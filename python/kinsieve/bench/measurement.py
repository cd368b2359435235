"""A row of ``speed_vs_error.csv`` and what makes rows of continuum solvers: the types that the
measurements and the peers share. They sit below both, so that a peer's module needs nothing
that imports it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol


@dataclass(frozen=True)
class Measurement:
    """One row of ``speed_vs_error.csv``.

    Attributes
    ----------
    scene : str
        ``"constant"`` or ``"bagnold"``.
    method : str
        One of :data:`BENCH_METHODS`.
    setting : str
        What was varied, e.g. ``"columns=4096"`` or ``"cells=400"``.
    size : int
        The varied number (columns or cells).
    seconds : float
        Median wall time of one solve over ``repeats``.
    l1_error : float
        ∫|φ - φ_ref| dζ at the final time (NaN where the method blew up).
    reference : str
        What the error is measured against.
    repeats : int
        Timed repeats.
    note : str
        How a failing method failed, or anything else worth reading.
    """

    scene: str
    method: str
    setting: str
    size: int
    seconds: float
    l1_error: float
    reference: str
    repeats: int
    note: str = ""


class SolverBench(Protocol):
    """What times and measures continuum solvers by method name, ours and the peers' alike
    (:class:`kinsieve.bench.SceneBench`)."""

    def solver_rows(self, methods: tuple[str, ...]) -> list[Measurement]:
        """One row per method and cells of the bench's sizes."""
        ...
