"""Key numbers read off profiles: triple points, degree of segregation, first times.

These work on ensemble-averaged profiles φ(τ, ζ) of the automaton (after averaging adjacent
rows) and on continuum cell averages alike. The shock fronts of a profile are
:func:`kinsieve.compare.fronts`, its degree of segregation
:func:`kinsieve.compare.segregation_degree` (kept importable here).
"""

from __future__ import annotations

import math

import numpy as np

from .. import compare
from ..compare import segregation_degree  # noqa: F401 (kept importable here)


def pair_average(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Average rows (2j, 2j+1): half the resolution, half the sampling variance per value
    (column-averaged φ has no even/odd staggering to remove; see :mod:`kinsieve.compare`).

    Returns
    -------
    (phi_pairs, zeta_pairs)
        ``(n, height // 2)`` profiles and the pair-centre heights
        (:func:`kinsieve.compare.pair_centres`).
    """
    pairs = compare.pair_rows(phi)
    return pairs, compare.pair_centres(np.shape(phi)[-1])


def mass_below(phi: np.ndarray, height: float) -> np.ndarray:
    """∫₀^height φ dζ of profiles on equal cells of [0, 1], the cell containing ``height``
    split exactly (piecewise-constant cells).

    Parameters
    ----------
    phi : (n, cells) array
        Profiles, row 0 of each at the bottom.
    height
        Upper limit in [0, 1].

    Returns
    -------
    (n,) numpy.ndarray
    """
    phi = np.atleast_2d(np.asarray(phi, dtype=np.float64))
    cells = phi.shape[1]
    position = min(max(float(height), 0.0), 1.0) * cells
    whole = min(math.floor(position), cells)
    below = phi[:, :whole].sum(axis=1)
    if whole < cells:
        below = below + phi[:, whole] * (position - whole)
    return below / cells


#: The flux through ζ = φ0 is fitted over the records up to this fraction of a first estimate
#: of τ*, far from the shocks' arrival (which bends the excess mass off its line).
_TRIPLE_POINT_WINDOW = 0.75


def measured_triple_point(tau: np.ndarray, phi: np.ndarray, phi0: float) -> float:
    """Time τ* at which the two shocks of a homogeneous start meet, linear in φ.

    Until the shocks arrive at ζ = φ0 the mixture there is uniform, so the flux F(φ0) through
    it is constant and the small mass below it grows as ``M(τ) = M(0) + F τ``; the shocks meet
    (at ζ = φ0, by conservation) when that flux has carried ``φ0(1 - φ0)`` across, i.e. all the
    small particles are below φ0. ``M`` is taken from each record (:func:`mass_below`, the cell
    containing φ0 split exactly), a straight line ``a + F τ`` is fitted by least squares to the
    records with ``τ ≤ 0.75 τ̂`` (τ̂ a first estimate from the records whose excess is below
    half of ``φ0(1 - φ0)``), and τ* is where that line reaches ``M(0) + φ0(1 - φ0)``.

    ``M`` is linear in φ, so zero-mean noise in the profiles does not bias F (unlike a clipped
    excess such as ``(φ - φ0)₊``), and the intercept absorbs a start-up transient. For the exact
    solution, and for a finite-volume solution (whether ζ = φ0 is a cell interface or falls
    inside a cell), the result is exact to round-off. Standard error from replicas:
    :func:`measured_triple_point_se`.

    Parameters
    ----------
    tau : (n,) array
        Record times, ``tau[0]`` the start (its profile is the initial state).
    phi : (n, cells) array
        Profiles (ensemble or pair averages for the automaton, cell averages for the continuum).
    phi0
        Initial fraction, in (0, 1).

    Returns
    -------
    float
        τ*; NaN when fewer than three records lie in the fitting window.
    """
    tau = np.asarray(tau, dtype=np.float64)
    mass = mass_below(phi, phi0)
    level = phi0 * (1.0 - phi0)
    excess = mass - mass[0]
    rough = _line_crossing(tau, mass, excess < 0.5 * level, mass[0] + level)
    if not np.isfinite(rough):
        return math.nan
    window = tau <= tau[0] + _TRIPLE_POINT_WINDOW * (rough - tau[0])
    return _line_crossing(tau, mass, window, mass[0] + level)


def _line_crossing(tau: np.ndarray, mass: np.ndarray, use: np.ndarray, level: float) -> float:
    """τ at which the least-squares line through ``(tau, mass)[use]`` reaches ``level``."""
    if np.count_nonzero(use) < 3:
        return math.nan
    slope, intercept = np.polyfit(tau[use], mass[use], 1)
    if not slope > 0.0:
        return math.nan
    return float((level - intercept) / slope)


def measured_triple_point_se(tau: np.ndarray, replicas: np.ndarray, phi0: float) -> float:
    """Standard error of :func:`measured_triple_point` on the mean profile of independent replicas.

    The estimator is applied to each replica's profiles and the SE is their sample standard
    deviation over √R (R replicas). Because the estimator is linear in φ up to the ratio that
    turns the fitted flux into a time, the estimate from the replicas' mean profile equals the
    mean of the per-replica estimates to first order, so this is its SE. The automaton's
    columns are independent, so R replicas of L/R columns each (or L columns split into R
    groups) give the SE of a run with L columns.

    Parameters
    ----------
    tau : (n,) array
        Record times shared by the replicas.
    replicas : (R, n, cells) array
        Each replica's profiles, R ≥ 2.
    phi0
        Initial fraction.

    Returns
    -------
    float
    """
    replicas = np.asarray(replicas, dtype=np.float64)
    if replicas.ndim != 3 or replicas.shape[0] < 2:
        raise ValueError(
            f"replicas must have shape (R, n_records, cells) with R >= 2, got {replicas.shape}"
        )
    estimates = np.array([measured_triple_point(tau, r, phi0) for r in replicas])
    return float(estimates.std(ddof=1) / math.sqrt(len(estimates)))
