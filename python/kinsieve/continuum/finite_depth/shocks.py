"""Shocks wandering from the random start (item 1 of :mod:`kinsieve.continuum.finite_depth`).

The spread of a shock's position from the start's noise, the shocks of a profile (runs of
steep compressive interfaces), each shock onto a pure layer replaced by its Gaussian average,
and the mask of the pure layers and those shocks, where the carried noise does not apply.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

#: A shock is a run of compressive interfaces, each steeper than this (|∂φ/∂ζ|)...
_STEEP = 4.0
#: ...whose total jump is at least this.
_SHOCK = 0.05
#: Distance from φ = 0 or 1 within which a cell is pure (no noise, a shock's pure side).
_PURE = 1e-3
#: Standard deviations beyond which a shock's Gaussian average is its step (to 1e-30).
_REACH = 12.0
#: A shock whose spread (σ) is below this many cells is left as it is.
_SHARP = 1e-9
#: Distance in ζ (at least three cells) kept on either side of a detected shock, where its
#: side states and the feet of its characteristics are read.
_MARGIN = 0.0075


def shock_spread(
    distance: np.ndarray | float, jump: np.ndarray | float, phi0: float, height: int
) -> np.ndarray:
    """Standard deviation (in ζ) of a shock's position from the randomness of the start.

    ``Var X = d(1-d) φ0(1-φ0) / ((N-1)(ρ⁻-ρ⁺)²)``: the hypergeometric variance of the number of
    small particles between the feet of the two characteristics that reach the shock,
    ``d = |a⁺ - a⁻|`` apart, divided by the jump ``ρ⁻ - ρ⁺``.
    """
    d = np.clip(np.asarray(distance, dtype=np.float64), 0.0, 1.0)
    variance = d * (1.0 - d) * phi0 * (1.0 - phi0) / (height - 1)
    return np.sqrt(variance) / np.abs(np.asarray(jump, dtype=np.float64))


def _average_shocks(
    phi: np.ndarray,
    windows: list[tuple[int, int]],
    spreads: np.ndarray,
    keep_shape: bool = False,
) -> np.ndarray:
    """Replace the shock of each window of ``phi`` by its average over a Gaussian displacement.

    A shock between ρ⁻ and ρ⁺ at X becomes ``ρ⁺ + (ρ⁻ - ρ⁺) P(X' > ζ)`` with X' ~ N(X, σ²);
    X keeps the mass of the numerical shock, σ² adds the numerical shock's own width to the
    window's entry of ``spreads`` (a standard deviation in ζ). What falls beyond a wall is
    reflected back into the column. A shock with σ = 0 stays as it is.

    With ``keep_shape`` the shock's own profile is a column's (a diffused shock of a rule with
    remixing), not a numerical artefact: it is kept and averaged over the displacement of
    standard deviation ``spreads`` alone (each of its steps becomes a Gaussian step).
    """
    cells = phi.size
    dz = 1.0 / cells
    drop = phi[:-1] - phi[1:]
    # Correction on the column and one column's worth of cells beyond each wall.
    correction = np.zeros(3 * cells)
    edges = np.arange(-cells, 2 * cells + 1) * dz
    for (lo, hi), spread in zip(windows, spreads, strict=True):
        below, above = phi[lo], phi[hi]
        jump = below - above
        # The step position that keeps the window's mass, and the numerical shock's width.
        z_lo, z_hi = lo * dz, (hi + 1) * dz
        mass = float(phi[lo : hi + 1].sum()) * dz
        x = (mass - above * z_hi + below * z_lo) / jump
        weights = drop[lo:hi] / jump
        own = float(np.sum(weights * ((np.arange(lo, hi) + 1) * dz - x) ** 2))
        # A numerical shock with an undershoot can have a negative second moment: no width.
        sigma = float(spread) if keep_shape else math.sqrt(float(spread) ** 2 + max(own, 0.0))
        if sigma <= _SHARP * dz:
            continue
        # The numerical shock's normalised shape (1 below, 0 above), and its average, on the
        # cells within _REACH standard deviations of x or in the window (the same outside).
        # A kept shape's steps span the window, a replaced shock's is the one at x.
        low, high = (z_lo, z_hi) if keep_shape else (x, x)
        first = max(0, min(cells + lo, math.floor((low - _REACH * sigma) / dz) + cells))
        last = min(3 * cells, max(cells + hi + 1, math.ceil((high + _REACH * sigma) / dz) + cells))
        shape = np.zeros(3 * cells)
        shape[: cells + lo] = 1.0
        shape[cells + lo : cells + hi + 1] = (phi[lo : hi + 1] - above) / jump
        near = slice(first, last)
        if keep_shape:
            steps = np.arange(lo, hi) + 1 + cells
            average = _shape_average(first, last, steps, weights, sigma, dz)
        else:
            average = _gaussian_step_average(edges[first : last + 1], x, sigma)
        correction[near] += jump * (average - shape[near])
    inside = (
        correction[cells : 2 * cells] + correction[:cells][::-1] + correction[2 * cells :][::-1]
    )
    return np.clip(phi + inside, 0.0, 1.0)


def _shock_windows(
    phi: np.ndarray, speeds: np.ndarray, pure: bool = False
) -> list[tuple[int, int]]:
    """The cells (first, last) of every shock of ``phi`` with ``_MARGIN`` on either side: a
    run of compressive interfaces (characteristics of upward ``speeds`` converging), each
    steeper than ``_STEEP``, whose total jump is at least ``_SHOCK``."""
    cells = phi.size
    drop = phi[:-1] - phi[1:]
    compressive = (speeds[:-1] > speeds[1:]) & (np.abs(drop) > _STEEP / cells)
    margin = max(3, math.ceil(_MARGIN * cells))
    windows = []
    for lo, hi in _merged_windows(np.flatnonzero(compressive), margin, cells):
        sides = np.array([phi[lo], phi[hi]])
        if pure and np.min(np.minimum(sides, 1.0 - sides)) > _PURE:
            continue
        if abs(phi[lo] - phi[hi]) >= _SHOCK:
            windows.append((lo, hi))
    return windows


def _merged_windows(compressive: np.ndarray, margin: int, cells: int) -> list[tuple[int, int]]:
    """The cells (first, last) of each run of ``compressive`` interfaces widened by ``margin``,
    with overlapping windows merged: one shock's structure (a front steepened by the carried
    noise's current just ahead of the main jump, say) is one shock, averaged once."""
    merged: list[tuple[int, int]] = []
    for first, last in _runs(compressive):
        lo, hi = max(first - margin, 0), min(last + 1 + margin, cells - 1)
        if merged and lo <= merged[-1][1]:
            merged[-1] = (merged[-1][0], hi)
        else:
            merged.append((lo, hi))
    return merged


def _runs(indices: np.ndarray) -> list[tuple[int, int]]:
    """Group sorted interface indices into runs, allowing gaps of up to two interfaces."""
    runs: list[tuple[int, int]] = []
    for i in indices:
        if runs and i - runs[-1][1] <= 3:
            runs[-1] = (runs[-1][0], int(i))
        else:
            runs.append((int(i), int(i)))
    return runs


def _shape_average(
    first: int, last: int, steps: np.ndarray, weights: np.ndarray, sigma: float, dz: float
) -> np.ndarray:
    """Averages on cells ``first`` to ``last - 1`` (cell j spans edges j and j + 1) of a shape
    that falls by ``weights`` at the consecutive edges ``steps`` (from 1 to 0), each step
    averaged over a displacement X ~ N(0, σ²): one Gaussian step's cell averages at every
    offset, convolved with the weights."""
    lowest = first - int(steps[-1])
    offsets = np.arange(lowest, last - int(steps[0]) + 1) * dz
    kernel = _gaussian_step_average(offsets, 0.0, sigma)
    averaged = np.convolve(weights, kernel)
    return averaged[steps.size - 1 : steps.size - 1 + last - first]


def _gaussian_step_average(edges: np.ndarray, x: float, sigma: float) -> np.ndarray:
    """Cell averages of P(X > ζ) for X ~ N(x, σ²): 1 far below x, 0 far above."""
    u = (x - edges) / sigma
    antiderivative = u * _normal_cdf(u) + np.exp(-0.5 * u * u) / np.sqrt(2.0 * np.pi)
    return -np.diff(antiderivative) * sigma / np.diff(edges)


_ERF = np.vectorize(math.erf, otypes=[np.float64])


def _normal_cdf(u: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + _ERF(u / math.sqrt(2.0)))


def _pure_layers(phi: np.ndarray, speeds: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """Cells (a boolean mask) that are pure (within ``_PURE`` of 0 or 1) or in the window of
    a shock with a pure side: where the linearised noise of item 3 does not apply."""
    mask = (phi < _PURE) | (phi > 1.0 - _PURE)
    for lo, hi in _shock_windows(phi, speeds(phi), pure=True):
        mask[lo : hi + 1] = True
    return mask
