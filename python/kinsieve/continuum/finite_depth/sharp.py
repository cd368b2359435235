"""The sharp (N → ∞, exact-current) flow that every finite-depth correction rides on.

The exact-current :class:`~kinsieve.continuum.Solver` from a start (and restarted after each
correction), advanced together with the feet of its characteristics (item 1 of
:mod:`kinsieve.continuum.finite_depth`), its characteristic speeds, and the move that keeps a
corrected φ within [0, 1].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ... import _core
from ...exact import current_law
from ...profiles import Profile
from ..solver import Solver

if TYPE_CHECKING:
    from ..results import Solution


#: Largest τ step between updates of the feet of the characteristics.
_LABEL_STEP = 0.01
#: CFL number of the transport of the feet.
_LABEL_CFL = 0.45


def _grid_at_start(
    phi0: float,
    profile: Profile | None,
    k: float,
    cells: int,
    scheme: str,
    init: str | np.ndarray,
    cfl: float | None,
) -> Solution:
    """The N → ∞ (exact-current) solver's start at τ = 0: its grid, frequencies and φ, as
    ``continuum.solve(..., tau=0.0, closure="automaton")`` gives them. Built from the
    :class:`~kinsieve.continuum.Solver`, below ``continuum.solve``, which calls this package."""
    solver = Solver(phi0, profile, k, cells, scheme, "automaton", None, init, cfl=cfl)
    return solver.record(np.zeros(1))


@dataclass(frozen=True)
class _Setup:
    """What every sharp solve shares: interface frequencies, k, cells, scheme, CFL number."""

    f: np.ndarray
    k: float
    cells: int
    scheme: str
    cfl: float | None

    def solver(self, start: np.ndarray) -> Solver:
        """The N → ∞ (exact-current) solver from ``start`` at τ = 0."""
        return Solver(
            0.5, self.f, self.k, self.cells, self.scheme, "automaton", init=start, cfl=self.cfl
        )

    def sharp(self, start: np.ndarray, times: object) -> np.ndarray:
        """The N → ∞ (exact-current) solution from ``start`` at ``times`` (τ after it)."""
        return np.asarray(self.solver(start).record(np.asarray(times, dtype=np.float64)).phi)


class _Evolution:
    """The sharp solution and the feet of its characteristics, advanced together."""

    def __init__(self, setup: _Setup, start: np.ndarray) -> None:
        self.setup, self.k = setup, setup.k
        self.dz = 1.0 / setup.cells
        self.solver = setup.solver(start.astype(np.float64))
        self.phi = self.solver.phi
        self.labels = (np.arange(setup.cells) + 0.5) * self.dz
        self.now = 0.0
        #: The τ at which the current solver started (it counts its own τ from 0).
        self.solver_origin = 0.0
        self.f_cells = cell_frequencies(setup.f)

    def advance_to(self, target: float) -> None:
        # One solver for the whole evolution, stopped at every update of the feet.
        while self.now < target - 1e-15:
            step = min(_LABEL_STEP, target - self.now)
            self._transport_labels(step)
            self.solver.advance_to(self.now + step - self.solver_origin)
            self.now = self.solver_origin + self.solver.tau
            self.phi = self.solver.phi

    def correct(self, change: np.ndarray) -> None:
        """Add ``change`` to φ (a flux divergence, so mass is kept) and go on from there."""
        self.phi = _push_into_range(self.phi + change)
        self.solver = self.setup.solver(self.phi)
        self.solver_origin = self.now

    def speeds(self, phi: np.ndarray) -> np.ndarray:
        """Upward characteristic speed -∂F/∂φ at each cell (F = J/k, downward)."""
        return characteristic_speed(phi, self.f_cells, self.k)

    def _transport_labels(self, step: float) -> None:
        """Upwind transport of the feet a along the characteristics (a = 0, 1 at the walls)."""
        c = self.speeds(self.phi)
        top = float(np.abs(c).max())
        substeps = max(1, int(np.ceil(step * top / (_LABEL_CFL * self.dz)))) if top > 0 else 1
        ratio = step / substeps / self.dz
        up, down = np.maximum(c, 0.0), np.minimum(c, 0.0)
        a = self.labels
        for _ in range(substeps):
            below = np.concatenate([[0.0], a[:-1]])
            above = np.concatenate([a[1:], [1.0]])
            a = a - ratio * (up * (a - below) + down * (above - a))
        self.labels = a


def cell_frequencies(f: np.ndarray) -> np.ndarray:
    """f at cell centres from the interior interfaces (the nearest interface at the walls)."""
    padded = np.concatenate([f[:1], f, f[-1:]]) if f.size else np.zeros(2)
    return 0.5 * (padded[:-1] + padded[1:])


def characteristic_speed(phi: np.ndarray, p: np.ndarray, k: float) -> np.ndarray:
    """Upward characteristic speed -∂(J/k)/∂φ of the exact current at swap probability p."""
    return -current_law(_core.tasep_current_slope, phi, p) / k


def _push_into_range(phi: np.ndarray) -> np.ndarray:
    """Move mass above 1 upwards and mass below 0 downwards until 0 ≤ φ ≤ 1 (mass kept)."""
    phi = phi.copy()
    for j in range(phi.size - 1):
        if phi[j] > 1.0:
            phi[j + 1] += phi[j] - 1.0
            phi[j] = 1.0
    for j in range(phi.size - 1, 0, -1):
        if phi[j] < 0.0:
            phi[j - 1] += phi[j]
            phi[j] = 0.0
    return np.clip(phi, 0.0, 1.0)
