"""The mean excess current of a fan (item 2 of :mod:`kinsieve.continuum.finite_depth`).

The exact finite-time excess of a step's fan over its hydrodynamic value (from the step law),
tabulated over rays, times up to t = 200 full steps and hop probabilities, continued by the
Tracy–Widom mean past them, and the sharp solution of a deterministic start shifted by it.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ... import _core
from ..._arrays import readonly
from ...exact import current_law, tasep_current
from .sharp import _push_into_range, _Setup, cell_frequencies, characteristic_speed
from .shocks import _average_shocks, _shock_windows
from .stationary import kpz_gamma
from .step_law import _fan_density, step_mean_crossed

#: -E[ξ] of the GUE Tracy–Widom distribution.
_TW_MEAN_EXCESS = 1.7710868074
#: √Var[ξ] of the GUE Tracy–Widom distribution (variance 0.8131947928).
_TW_STD = 0.9017731382
#: Densities (rays) of a step's fan at which its exact excess is computed.
_FAN_RAYS = 17
#: Half-steps at which the exact excess is computed (interpolated between), up to t = 200.
_FAN_NODES = np.unique(np.round(2.0 * 1.4 ** np.arange(17)).astype(np.int64))
#: Hop probabilities at which the excess is computed when f varies (interpolated between).
_FAN_PROBABILITIES = 5
#: The largest of those nodes is the largest p rounded up to a multiple of 1/this.
_FAN_P_ROUNDING = 64


def step_excess(rho: np.ndarray | float, p: float, steps: float) -> np.ndarray:
    """Exact mean excess (particles) of h over its hydrodynamic value along a step's fan.

    At the ray where the hydrodynamic density is ρ after t = ``steps`` full steps (bond
    m = t J'(ρ) below the step), the column holds on average :func:`step_mean_crossed`
    particles below the ray, against t (J - ρ J') from the exact current. Evaluated at the
    nearest bond m with m ≡ 2t (mod 2), where the two parities of the first update agree, and
    interpolated in ρ; -E[ξ_GUE] (Γ t)^{1/3} (:func:`kpz_gamma`) is its t → ∞ limit, which it
    approaches from below (by about 0.7 (Γ t)^{1/3}·t^{-1/3}… at k = ½: 0.81 of it at t = 40).
    """
    rho = np.asarray(rho, dtype=np.float64)
    half_steps = round(2.0 * steps)
    if half_steps < 2:
        return np.zeros_like(rho)
    nodes, excess = _excess_nodes(float(p), half_steps)
    return np.interp(rho, nodes, excess)


@functools.lru_cache(maxsize=512)
def _excess_nodes(p: float, half_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Exact step excess at ``_FAN_RAYS`` rays after ``half_steps``, by increasing density."""
    steps = 0.5 * half_steps
    j = np.arange(_FAN_RAYS) + 0.5
    rays = 0.5 * (1.0 - np.cos(np.pi * j / _FAN_RAYS))
    speeds = current_law(_core.tasep_current_slope, rays, p)
    bonds = 2 * np.round((steps * speeds - half_steps % 2) / 2.0).astype(int) + half_steps % 2
    bonds = np.unique(bonds)
    density = _fan_density(bonds / steps, p)
    hydro = steps * tasep_current(density, p) - bonds * density
    mean = np.array([step_mean_crossed(int(m), half_steps, p) for m in bonds])
    order = np.argsort(density)
    nodes = np.concatenate([[0.0], density[order], [1.0]])
    excess = np.concatenate([[0.0], (mean - hydro)[order], [0.0]])
    return readonly(nodes), readonly(excess)


def _excess_at(phi: np.ndarray, p: np.ndarray, steps: float) -> np.ndarray:
    """:func:`step_excess` at each cell's density and hop probability (linear in p between
    ``_FAN_PROBABILITIES`` nodes from 0 to the largest p when p varies), on a fixed grid of
    times."""
    if steps <= 0.0:
        return np.zeros_like(phi)
    lo, hi = float(p.min()), float(p.max())
    if hi - lo < 1e-12:
        return _excess_in_time(phi, lo, steps)
    # Nodes from p = 0 (no excess) to the largest p rounded up to 1/_FAN_P_ROUNDING: the same on
    # every grid of a profile, so that a refined grid reuses the cached exact excess. Not up to
    # p = 1, the deterministic rule, whose Tracy–Widom limit does not exist (χ = 0).
    rounded = math.ceil(hi * _FAN_P_ROUNDING - 1e-9) / _FAN_P_ROUNDING
    lo, hi = 0.0, rounded if rounded < 1.0 else hi
    nodes = np.linspace(lo, hi, _FAN_PROBABILITIES)
    table = np.stack([_excess_in_time(phi, float(q), steps) for q in nodes])
    position = (p - lo) / (hi - lo) * (_FAN_PROBABILITIES - 1)
    left = np.minimum(position.astype(int), _FAN_PROBABILITIES - 2)
    weight = position - left
    cells = np.arange(phi.size)
    return (1.0 - weight) * table[left, cells] + weight * table[left + 1, cells]


def _excess_in_time(phi: np.ndarray, p: float, steps: float) -> np.ndarray:
    """:func:`step_excess` at ``steps`` from the two nodes of ``_FAN_NODES`` around it
    (excess / t^{1/3} linear in log t between them; ∝ t^{1/3} below the first node).

    Past the last node the excess is the Tracy–Widom mean less its deficit at that node: the
    first finite-time correction to the mean is of order one (Ferrari & Frings 2011), and
    for the rule it changes by a few per cent per decade of t once t ≥ 200."""
    half_steps = 2.0 * steps
    if half_steps <= _FAN_NODES[0]:
        return step_excess(phi, p, 0.5 * _FAN_NODES[0]) * np.cbrt(half_steps / _FAN_NODES[0])
    if half_steps >= _FAN_NODES[-1]:
        last = 0.5 * float(_FAN_NODES[-1])
        deficit = _tracy_widom_excess(phi, p, last) - step_excess(phi, p, last)
        return _tracy_widom_excess(phi, p, steps) - deficit
    upper = int(np.searchsorted(_FAN_NODES, half_steps))
    h0, h1 = float(_FAN_NODES[upper - 1]), float(_FAN_NODES[upper])
    w = math.log(half_steps / h0) / math.log(h1 / h0)
    scaled = (1.0 - w) * step_excess(phi, p, 0.5 * h0) / np.cbrt(h0) + w * step_excess(
        phi, p, 0.5 * h1
    ) / np.cbrt(h1)
    return scaled * np.cbrt(half_steps)


def _tracy_widom_excess(phi: np.ndarray, p: float, steps: float) -> np.ndarray:
    """The t → ∞ law of :func:`step_excess`: -E[ξ_GUE] (Γ t)^{1/3} (Johansson 2000)."""
    return _TW_MEAN_EXCESS * np.cbrt(kpz_gamma(phi, p) * steps)


def _fan_shift(phi: np.ndarray, p: np.ndarray, k: float, height: int, tau: float) -> np.ndarray:
    """Add the exact mean excess of the current through the fans of a sharp start.

    Along every ray of a fan from a step, h exceeds its hydrodynamic value on average by
    :func:`step_excess` particles (the exact finite-time mean of the rule from a step,
    Johansson's Meixner ensemble; ``-E[ξ_GUE] (Γ t)^{1/3}`` as t → ∞), t in full steps; it
    vanishes in pure regions. Where a fan ends on a shock the excess is handed to the shock
    (h stays continuous), so it moves the shock: mass pushed above φ = 1 moves up, a deficit
    below φ = 0 moves down.
    """
    steps = tau * height / k
    excess = _excess_at(phi, p, steps) / height
    at_interfaces = np.concatenate([[0.0], 0.5 * (excess[:-1] + excess[1:]), [0.0]])
    shifted = phi + np.diff(at_interfaces) * phi.size
    return _push_into_range(shifted)


def _fan_wandering(phi: np.ndarray, p: np.ndarray, k: float, height: int, tau: float) -> np.ndarray:
    """Average each shock between a fan and a pure layer over its wandering.

    h is continuous across such a shock and fixed on the pure side, so the shock moves by
    ``δh / (ρ⁻ - ρ⁺)`` with δh the fluctuation of the fan's h at the shock, of standard
    deviation ``√Var[ξ_GUE] (Γ t)^{1/3}`` particles (Johansson 2000: the fluctuation whose
    mean is the excess of :func:`step_excess`), Γ (:func:`kpz_gamma`) at the fan's side state
    and the local p, t in full steps."""
    steps = tau * height / k
    windows = _shock_windows(phi, characteristic_speed(phi, p, k), pure=True)
    spreads = np.zeros(len(windows))
    for i, (lo, hi) in enumerate(windows):
        below, above = phi[lo], phi[hi]
        side, at = (above, hi) if min(below, 1.0 - below) < min(above, 1.0 - above) else (below, lo)
        wandering = _TW_STD * np.cbrt(kpz_gamma(side, p[at]) * steps)
        spreads[i] = float(wandering) / (height * abs(below - above))
    return _average_shocks(phi, windows, spreads)


def _sharp_start(setup: _Setup, start: np.ndarray, times: np.ndarray, height: int) -> np.ndarray:
    """A deterministic start: the sharp solution plus the mean KPZ excess of its fans, each
    shock onto a pure layer averaged over the fan's fluctuation at it."""
    sharp = setup.sharp(start, times)
    p = cell_frequencies(setup.f)
    return np.stack(
        [
            _fan_wandering(_fan_shift(row, p, setup.k, height, t), p, setup.k, height, t)
            for row, t in zip(sharp, times, strict=True)
        ]
    )
