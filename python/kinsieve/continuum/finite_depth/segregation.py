"""The shocks onto the walls' pure layers, column by column (item 1 of
:mod:`kinsieve.continuum.finite_depth`): each column's mass below ζ is its mixed flow's, bounded
by its pure layers, so the ensemble mean ends in the exact segregated step.

A column's mass below ζ, h(ζ), rises with slope in [0, 1] from h(0) = 0 to h(1) = m, so
``L(ζ) = max(0, ζ - (1 - m)) ≤ h ≤ U(ζ) = min(ζ, m)``: h = ζ on a pure small layer at the base,
h = m on a pure large layer at the top. The sharp flow is ``h = clamp(H, L, U)`` with H the flow
from the same start without the walls' pure layers (the free flow: characteristics that a
shock onto a pure layer swallows go on past it), computed on the column extended by
``_PAD`` column heights on either side, empty (φ = 0) below and full (φ = 1) above, so that
nothing flows back in. Where H crosses ζ or m a shock onto a pure layer sits; once H ≥ U
everywhere the column is the exact step. A column's start moves H by the start's noise
carried along the characteristics, ``δh₀(a)`` at the foot a of the characteristic through ζ
(of the free flow), whose hypergeometric variance is ``a(1-a) φ0(1-φ0)/(N-1)``; it is 0 for
feet at or beyond the walls. The ensemble mean is ``E[clamp(H̄ + δh₀(a), L, U)]`` for Gaussian
δh₀ (closed form), so each shock is averaged over its wandering, the two shocks of a column
merge at a random time, and a merged column is an exact step. The carried noise's own excess
current (item 3) moves H̄ as it moves the flow: H̄ is the free flow's h plus the difference of
the corrected flow and the sharp one (zero where both are pure).
"""

from __future__ import annotations

import math

import numpy as np

from .sharp import _Evolution, _push_into_range, _Setup, cell_frequencies
from .shocks import _PURE, _normal_cdf

#: Column heights by which the free flow's domain extends the column at either wall.
_PAD = 1


class _FreeFlow:
    """The sharp flow from a start without the walls' pure layers, and its characteristics'
    feet: the column [0, 1] inside a domain of ``1 + 2 _PAD`` column heights, empty below and
    full above (so no characteristic from outside reaches the column's shocks)."""

    def __init__(self, setup: _Setup, start: np.ndarray) -> None:
        self.cells = setup.cells
        self.length = 1 + 2 * _PAD
        walls = cell_frequencies(setup.f)
        outside = _PAD * setup.cells
        f = np.concatenate([np.full(outside, walls[0]), setup.f, np.full(outside, walls[-1])])
        padded = np.concatenate([np.zeros(outside), start, np.ones(outside)])
        domain = _Setup(f, setup.k, self.length * setup.cells, setup.scheme, setup.cfl)
        self.evolution = _Evolution(domain, padded)
        self.first = outside

    def advance_to(self, tau: float) -> None:
        """Advance to ``tau`` (the extended domain is ``length`` times longer, so its own τ
        is τ / length)."""
        self.evolution.advance_to(tau / self.length)

    def mass_below(self) -> np.ndarray:
        """H at the column's cell edges: the mass below each, counted from the domain's base."""
        mass = np.concatenate([[0.0], np.cumsum(self.evolution.phi)]) / self.cells
        return mass[self.first : self.first + self.cells + 1]

    def feet(self) -> np.ndarray:
        """The foot a ∈ [0, 1] (in column heights) of the characteristic through each of the
        column's cell edges; feet beyond a wall are at the wall."""
        labels = np.clip(self.length * self.evolution.labels - _PAD, 0.0, 1.0)
        inside = labels[self.first - 1 : self.first + self.cells + 1]
        return 0.5 * (inside[:-1] + inside[1:])


def _segregated_mean(
    corrected: np.ndarray, sharp: np.ndarray, free: _FreeFlow, phi0: float, height: int
) -> np.ndarray:
    """The ensemble mean φ of columns bounded by their pure layers (see the module notes).

    ``corrected`` is the flow with the carried noise's excess current, ``sharp`` the sharp
    flow (both φ on the column's cells); ``phi0`` is the column's realised fraction."""
    cells = corrected.size
    h_corrected, h_sharp = _mass_below(corrected), _mass_below(sharp)
    centre = free.mass_below() + h_corrected - h_sharp
    feet = free.feet()
    sigma = np.sqrt(feet * (1.0 - feet) * phi0 * (1.0 - phi0) / (height - 1))
    lower, upper = _pure_bounds(sharp, float(h_corrected[-1]))
    # E[clamp(X, L, U)] = E[X] - E[(X - U)+] + E[(L - X)+] for L ≤ U.
    h = centre - _mean_excess(centre - upper, sigma) + _mean_excess(lower - centre, sigma)
    h[0], h[-1] = 0.0, float(h_corrected[-1])
    return _push_into_range(np.diff(h) * cells)


def _pure_bounds(sharp: np.ndarray, total: float) -> tuple[np.ndarray, np.ndarray]:
    """The bounds L ≤ h ≤ U at the cell edges that a pure layer at a wall of the sharp flow
    sets: h ≤ ζ under pure small at the base, h ≥ 0 over pure large there, h ≤ m under pure
    large at the top, h ≥ ζ - (1 - m) under pure small there (m = ``total``); ±∞ where the
    wall's cell is mixed. Only a pure layer bounds a column: where the mixed flow merely
    approaches a wall (f → 0 there, say) its counts are bounded too, but their law is not the
    Gaussian of the carried start, and the mean is the flow's own."""
    z = np.arange(sharp.size + 1) / sharp.size
    never = np.full(z.size, np.inf)
    upper = np.minimum(
        z if sharp[0] > 1.0 - _PURE else never,
        np.full(z.size, total) if sharp[-1] < _PURE else never,
    )
    lower = np.maximum(
        np.zeros(z.size) if sharp[0] < _PURE else -never,
        z - (1.0 - total) if sharp[-1] > 1.0 - _PURE else -never,
    )
    return lower, upper


def _mass_below(phi: np.ndarray) -> np.ndarray:
    """h at the cell edges of ``phi`` on equal cells of [0, 1]."""
    return np.concatenate([[0.0], np.cumsum(phi)]) / phi.size


def _mean_excess(mu: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """E[max(X, 0)] for X ~ N(μ, σ²), elementwise (max(μ, 0) where σ = 0)."""
    with np.errstate(invalid="ignore"):
        sharp = np.maximum(mu, 0.0)
    spread = (sigma > 0.0) & np.isfinite(mu)
    u = np.where(spread, mu / np.where(spread, sigma, 1.0), 0.0)
    density = np.exp(-0.5 * u * u) / math.sqrt(2.0 * math.pi)
    smooth = sigma * (u * _normal_cdf(u) + density)
    return np.where(spread, smooth, sharp)
