"""Shock wandering with remixing: item 1 of :mod:`kinsieve.continuum.finite_depth` for the
remixing rule's continuum (``closure="automaton", remix=q, height=N``, balanced start).

The remixing rule's exact current is the q = 0 current at the drift f/(1 - q)
(:func:`kinsieve.exact.remix_current`), so its sharp flow and the feet of its characteristics
are those of the q = 0 flow at that drift. A shock swallows the characteristics between the
feet a⁻ and a⁺ of the two that reach it; the count of small particles between them in one
column is hypergeometric, and the shock moves by that count's fluctuation over its jump
(:func:`~kinsieve.continuum.finite_depth.shock_spread`, the same spread the q = 0 model gives
its shocks). The rule's collective diffusion gives each column's shock its own width; the
ensemble mean is that diffused shock averaged over the Gaussian wandering of its position
(the variances add). Nothing is fitted: at q → 0 the spread is the q = 0 model's.
"""

from __future__ import annotations

import itertools

import numpy as np

from .sharp import _Evolution, _Setup, cell_frequencies, characteristic_speed
from .shocks import _average_shocks, _shock_windows, shock_spread


def remix_wandering(
    phi: np.ndarray,
    times: np.ndarray,
    f: np.ndarray,
    k: float,
    remix: float,
    phi0: float,
    height: int,
    scheme: str,
    cfl: float | None,
) -> np.ndarray:
    """Average each shock of the remixing continuum's ``phi`` over its wandering.

    Parameters
    ----------
    phi
        ``(times, cells)`` concentration of the small species, the remixing continuum from a
        balanced start at ``phi0``.
    times
        The τ of each row of ``phi``, increasing from ≥ 0.
    f
        Swap frequencies on the interior interfaces (``cells - 1``).
    k
        Frequency scale.
    remix
        q in (0, 1).
    phi0
        The column's fraction of small particles.
    height
        Rows N ≥ 2.
    scheme, cfl
        The sharp flow's scheme and CFL number (its characteristics' feet).

    Returns
    -------
    numpy.ndarray
        ``phi`` with each shock replaced by its average over the shock's wandering.
    """
    drift = np.asarray(f, dtype=np.float64) / (1.0 - remix)
    cells = phi.shape[1]
    setup = _Setup(drift, k, cells, scheme, cfl)
    sharp = _Evolution(setup, np.full(cells, phi0))
    p = cell_frequencies(drift)
    out = np.empty_like(phi)
    for i, tau in enumerate(times):
        sharp.advance_to(float(tau))
        windows, spreads = _wandering_shocks(phi[i], sharp, p, k, phi0, height)
        out[i] = _average_shocks(phi[i], windows, spreads, keep_shape=True)
    return out


def _wandering_shocks(
    phi: np.ndarray, sharp: _Evolution, p: np.ndarray, k: float, phi0: float, height: int
) -> tuple[list[tuple[int, int]], np.ndarray]:
    """The windows of ``phi``'s diffused shocks and the spread of each one's position.

    Each shock of the sharp flow gives its side states ρ⁻, ρ⁺, the feet of the
    characteristics on its two sides (read at the edges of its window) and so the spread;
    the diffused shock of ``phi`` is the run of cells from the sharp shock's steepest
    interface on which ``phi`` falls monotonically from ρ⁻ to ρ⁺."""
    windows, spreads = [], []
    for lo, hi in _shock_windows(sharp.phi, characteristic_speed(sharp.phi, p, k)):
        below, above = float(sharp.phi[lo]), float(sharp.phi[hi])
        distance = abs(float(sharp.labels[hi] - sharp.labels[lo]))
        centre = lo + int(np.argmax(np.abs(np.diff(sharp.phi[lo : hi + 1]))))
        windows.append(_diffused_window(phi, centre, below, above))
        spreads.append(float(shock_spread(distance, below - above, phi0, height)))
    return _apart(windows), np.array(spreads, dtype=np.float64)


def _diffused_window(phi: np.ndarray, centre: int, below: float, above: float) -> tuple[int, int]:
    """The cells (first, last) around ``centre`` on which ``phi`` moves monotonically from
    ``below`` towards ``above`` (a shock falling or rising), up to where it reaches a side
    state, turns back or meets a wall."""
    sign = 1.0 if below >= above else -1.0
    lo, hi = centre, centre + 1
    while lo > 0 and sign * (phi[lo - 1] - phi[lo]) >= 0.0 and sign * (below - phi[lo]) > 0.0:
        lo -= 1
    last = phi.size - 1
    while hi < last and sign * (phi[hi] - phi[hi + 1]) >= 0.0 and sign * (phi[hi] - above) > 0.0:
        hi += 1
    return lo, hi


def _apart(windows: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """Windows that overlap split halfway through their overlap, so that no cell is averaged
    twice."""
    apart = [list(window) for window in windows]
    for first, second in itertools.pairwise(apart):
        if second[0] <= first[1]:
            middle = (second[0] + first[1]) // 2
            first[1], second[0] = middle, middle + 1
    return [(lo, hi) for lo, hi in apart]
