"""The balanced start (``init="balanced"``, a fixed count per column, uniformly arranged).

The sharp flow corrected every ``_LABEL_STEP`` of τ by the excess current of the carried noise
(item 3 of :mod:`kinsieve.continuum.finite_depth`) where the column is mixed, and each shock
onto a pure layer then averaged over its spread (item 1), on a grid no finer than
``_CELLS_PER_ROW`` cells per row of the column.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from typing import TYPE_CHECKING

import numpy as np

from ...profiles import Profile
from .noise import _CarriedNoise
from .segregation import _FreeFlow, _segregated_mean
from .sharp import _LABEL_STEP, _Evolution, _grid_at_start, _Setup
from .shocks import _pure_layers

if TYPE_CHECKING:
    from ..results import Solution


#: Most cells per row of the column on which a balanced start's corrected flow is solved.
_CELLS_PER_ROW = 4


def _random_start_on_rows(
    setup: _Setup,
    start: np.ndarray,
    base: Solution,
    profile: Profile | None,
    times: np.ndarray,
    height: int,
) -> np.ndarray:
    """:func:`_random_start` from ``start`` on ``setup``'s grid, or, where that is finer than
    ``_CELLS_PER_ROW`` cells per row of the column, on that many, spread back onto the grid
    keeping every cell's mass.

    The ensemble mean of an N-row automaton has no structure finer than a row, and item 3's
    correction, made on a grid of at least two rows, must not act on a shock sharper than a
    fraction of a row: on finer grids it pushes mass ahead of the shock into the pure layer
    (constant f, φ0 = 0.3, N = 200: 3200 cells land 0.007 (L1) from 800 without this cap).
    """
    row_cells = _CELLS_PER_ROW * height
    if setup.cells <= row_cells:
        return _random_start(setup, start, times, base.phi0, height)
    row_base = _grid_at_start(
        base.phi0,
        _on_cells(profile, row_cells),
        setup.k,
        row_cells,
        setup.scheme,
        "balanced",
        setup.cfl,
    )
    row_setup = dataclasses.replace(setup, f=np.asarray(row_base.frequencies), cells=row_cells)
    out = _random_start(row_setup, np.array(row_base.phi[0]), times, base.phi0, height)
    return np.stack([_remap(row, setup.cells) for row in out])


def _on_cells(profile: Profile | None, cells: int) -> Profile | None:
    """``profile`` for a grid of ``cells`` cells: a name as it is, values given on another
    grid's interior interfaces (a sampled callable, or an array) interpolated linearly onto
    this grid's (exact where the interfaces coincide)."""
    if profile is None or isinstance(profile, str) or callable(profile):
        return profile
    values = np.asarray(profile, dtype=np.float64)
    if values.size == cells - 1:
        return values
    given = np.arange(1, values.size + 1) / (values.size + 1)
    wanted = np.arange(1, cells) / cells
    return np.interp(wanted, given, values)


def _remap(phi: np.ndarray, cells: int) -> np.ndarray:
    """Cell averages of the piecewise-constant ``phi`` on ``cells`` equal cells of [0, 1]."""
    mass = np.concatenate([[0.0], np.cumsum(phi)]) / phi.size
    edges = np.linspace(0.0, 1.0, phi.size + 1)
    return np.diff(np.interp(np.linspace(0.0, 1.0, cells + 1), edges, mass)) * cells


def _random_start(
    setup: _Setup, start: np.ndarray, times: np.ndarray, phi0: float, height: int
) -> np.ndarray:
    """The balanced start: the exact-current flow plus the excess current of the start's
    carried noise (item 3) where the column is mixed, each shock onto a pure layer then
    averaged over its spread (item 1)."""
    column_phi0 = round(phi0 * height) / height
    out = np.empty((times.size, setup.cells))
    free = _FreeFlow(setup, start)
    for i, (evolution, _, sharp) in enumerate(_carry(setup, start, times, column_phi0, height)):
        free.advance_to(evolution.now)
        out[i] = _segregated_mean(evolution.phi, sharp, free, column_phi0, height)
    return out


def _carry(
    setup: _Setup, start: np.ndarray, times: np.ndarray, phi0: float, height: int
) -> Iterator[tuple[_Evolution, _CarriedNoise, np.ndarray]]:
    """The flow from a balanced start with the excess current of its carried noise, that
    noise, and the sharp flow's φ, at each of ``times`` (``phi0`` the column's realised
    fraction)."""
    evolution = _Evolution(setup, start)
    # The sharp solution alongside marks the pure layers and the shocks onto them.
    sharp = setup.solver(start.astype(np.float64))
    noise = _CarriedNoise(setup, phi0, height)
    for target in times:
        while evolution.now < target - 1e-15:
            step = min(_LABEL_STEP, target - evolution.now)
            noise.advance(evolution.phi, step, _pure_layers(sharp.phi, evolution.speeds))
            evolution.advance_to(evolution.now + step)
            sharp.advance_to(evolution.now)
            layers = _pure_layers(sharp.phi, evolution.speeds)
            evolution.correct(step * noise.divergence(evolution.phi, layers))
        yield evolution, noise, np.array(sharp.phi)
