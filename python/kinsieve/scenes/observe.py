"""Key numbers read off profiles: fronts, triple points, degree of segregation.

These work on ensemble-averaged profiles φ(τ, ζ) of the automaton (after averaging adjacent
rows) and on continuum cell averages alike.
"""

from __future__ import annotations

import math

import numpy as np

from .. import compare


def pair_average(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Average rows (2j, 2j+1): half the resolution, half the sampling variance per value
    (column-averaged φ has no even/odd staggering to remove; see :mod:`kinsieve.compare`).

    Returns
    -------
    (phi_pairs, zeta_pairs)
        ``(n, height // 2)`` profiles and the pair-centre heights ``(j + 0.5) / (height / 2)``.
    """
    pairs = compare.pair_rows(phi)
    m = pairs.shape[1]
    return pairs, (np.arange(m) + 0.5) / m


def fronts(phi: np.ndarray, phi0: float) -> tuple[np.ndarray, np.ndarray]:
    """Heights of the pure-small bottom layer and of the base of the pure-large top layer.

    Mass-based, so robust to noise and to smeared shocks: the excess of small particles over
    φ0 measured in units of a pure layer, ``ζ_b = ∫ (φ - φ0)₊ / (1 - φ0) dζ`` and
    ``ζ_t = 1 - ∫ (φ0 - φ)₊ / φ0 dζ``. Exact for the three-region constant-f solution.
    """
    phi = np.atleast_2d(np.asarray(phi, dtype=np.float64))
    dz = 1.0 / phi.shape[1]
    bottom = np.clip(phi - phi0, 0.0, None).sum(axis=1) * dz / max(1.0 - phi0, 1e-300)
    top = 1.0 - np.clip(phi0 - phi, 0.0, None).sum(axis=1) * dz / max(phi0, 1e-300)
    return bottom, top


def triple_point(tau: np.ndarray, phi: np.ndarray, phi0: float) -> tuple[float, float]:
    """Where the two constant-speed fronts of a homogeneous start meet: ``(τ, ζ)``.

    Fits ``ζ_b = v_b τ`` and ``1 - ζ_t = v_t τ`` (least squares through the origin) while the
    mixed region is still wider than 30% of its initial extent and τ > 0, then intersects the
    lines: τ* = 1 / (v_b + v_t), ζ* = v_b τ*. NaN when there is too little data.
    """
    tau = np.asarray(tau, dtype=np.float64)
    bottom, top = fronts(phi, phi0)
    gap = top - bottom
    use = (tau > 0) & (gap > 0.3)
    if np.count_nonzero(use) < 3:
        return math.nan, math.nan
    t = tau[use]
    v_b = float(np.dot(t, bottom[use]) / np.dot(t, t))
    v_t = float(np.dot(t, 1.0 - top[use]) / np.dot(t, t))
    if v_b + v_t <= 0:
        return math.nan, math.nan
    meet = 1.0 / (v_b + v_t)
    return meet, v_b * meet


def segregation_degree(phi: np.ndarray) -> np.ndarray:
    """Degree of segregation s(τ) in [0, 1]: 0 at the start, 1 when fully segregated.

    Uses the mean height of the small particles m(τ) = ∫ ζ φ dζ / ∫ φ dζ: s = (m(0) - m) /
    (m(0) - φ̄/2), with φ̄ the mean fraction (a fully segregated column has its small in the
    bottom φ̄, mean height φ̄/2).
    """
    phi = np.atleast_2d(np.asarray(phi, dtype=np.float64))
    zeta = (np.arange(phi.shape[1]) + 0.5) / phi.shape[1]
    mass = phi.sum(axis=1)
    mean_height = (phi @ zeta) / np.where(mass > 0, mass, 1.0)
    mean_fraction = mass[0] / phi.shape[1]
    span = mean_height[0] - mean_fraction / 2.0
    if span <= 0:
        return np.ones_like(mean_height)
    return (mean_height[0] - mean_height) / span


def first_time(tau: np.ndarray, values: np.ndarray, level: float) -> float:
    """First τ at which ``values`` reaches ``level`` (linear between samples); NaN if never."""
    hit = np.flatnonzero(np.asarray(values) >= level)
    if hit.size == 0:
        return math.nan
    i = int(hit[0])
    if i == 0:
        return float(tau[0])
    v0, v1 = values[i - 1], values[i]
    return float(tau[i - 1] + (level - v0) / (v1 - v0) * (tau[i] - tau[i - 1]))
