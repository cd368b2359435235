"""Closed forms of the binary (two-size) continuum equation, usable as oracles and on their own.

All times are the model's τ = k t / (2N), in which the constant-profile equation reads
``∂φ/∂τ = ∂/∂ζ F(φ)`` with the mean-field flux ``F = φ(1-φ)`` (g = 1) or the automaton's
``F = J(φ; k) / k`` (the sublattice-parallel TASEP current, see :func:`tasep_current`).

* :func:`homogeneous`: a uniform start φ0. Pure small collects below a bottom shock, pure large
  above a top shock, and the mixture between them vanishes at the triple point
  (:func:`triple_point`; τ = 1, ζ = φ0 in mean field).
* :func:`layered`: a layer of pure small of thickness φ0 on pure large (the "small sinking"
  gate scene). A centred fan ``φ = ½ + (ζ - z0)/(2τ)`` opens at z0 = 1 - φ0, a top shock forms
  at τ = φ0, a bottom shock at τ = 1 - φ0, and segregation completes at
  ``τ = (√φ0 + √(1-φ0))²`` (:func:`layered_completion`). Mean field only.
* :func:`gate_time`: when a fraction ``passed`` (90%) of the small particles of that layer is
  below a gate height d.

The ``*_mass`` functions give ∫₀^ζ φ dζ' exactly; differencing them at cell edges gives exact
cell averages (the profiles are piecewise linear), which is how the solvers are tested.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .. import _core, _validate
from .._search import bracket_increasing
from ..profiles import DEFAULT_K
from ._checks import frequency_scale, heights_and_times, times, unit_interval

#: The flux closures, as the core names them.
CLOSURES: tuple[str, ...] = tuple(_core.closure_names())


def tasep_current(rho: np.ndarray | float, p: np.ndarray | float) -> np.ndarray:
    """Exact stationary current of the sublattice-parallel TASEP per bond per full step.

    ``J = [(2-p) - √((2-p)² - 4p²ρ(1-ρ))] / p``, evaluated in its rationalised form (no
    cancellation as p → 0, where J → p ρ(1-ρ); ``J = 2 min(ρ, 1-ρ)`` at p = 1).

    Parameters
    ----------
    rho
        Density of particles (small), in [0, 1].
    p
        Hopping (swap) probability, in [0, 1].

    Returns
    -------
    numpy.ndarray
        J, broadcast over ``rho`` and ``p``.
    """
    # The core's current, the one the continuum solver's automaton closure uses.
    return current_law(_core.tasep_current, unit_interval("rho", rho), unit_interval("p", p))


def current_law(
    law: Callable[[np.ndarray, np.ndarray], np.ndarray],
    rho: np.ndarray | float,
    p: np.ndarray | float,
) -> np.ndarray:
    """A law of the core's (``_core.tasep_current`` or its derivatives) broadcast over ``rho``
    and ``p``, unchecked."""
    rho, p = np.broadcast_arrays(np.asarray(rho, dtype=np.float64), np.asarray(p, dtype=np.float64))
    return law(np.array(rho, order="C"), np.array(p, order="C"))


def flux(
    phi: np.ndarray | float, *, closure: str = "mean_field", k: float = DEFAULT_K
) -> np.ndarray:
    """Downward flux F(φ) of the constant profile (g = 1, f = k) in τ units.

    Parameters
    ----------
    phi
        Concentration(s) in [0, 1].
    closure
        ``"mean_field"`` (φ(1-φ)) or ``"automaton"`` (J(φ; k)/k).
    k
        Frequency scale in (0, 1], checked for both closures; only the automaton closure
        depends on it.

    Returns
    -------
    numpy.ndarray
    """
    _validate.choice("closure", closure, CLOSURES)
    phi = unit_interval("phi", phi)
    k = frequency_scale(k)
    if closure == "mean_field":
        return phi * (1.0 - phi)
    return tasep_current(phi, k) / k


def triple_point(
    phi0: float, *, closure: str = "mean_field", k: float = DEFAULT_K
) -> tuple[float, float]:
    """Where and when the two shocks of the homogeneous solution meet.

    Parameters
    ----------
    phi0
        Initial concentration in (0, 1).
    closure, k
        As in :func:`flux`.

    Returns
    -------
    (tau, zeta) : tuple of float
        ``τ* = φ0(1-φ0)/F(φ0)`` (1 in mean field) and ``ζ* = φ0``.
    """
    phi0 = _validate.fraction("phi0", phi0)
    q = float(flux(phi0, closure=closure, k=k))  # checks closure and k for every phi0
    if phi0 in (0.0, 1.0):
        return 0.0, phi0
    return phi0 * (1.0 - phi0) / q, phi0


def homogeneous_shocks(
    tau: np.ndarray | float, phi0: float, *, closure: str = "mean_field", k: float = DEFAULT_K
) -> tuple[np.ndarray, np.ndarray]:
    """Heights of the bottom and top shocks of the homogeneous solution.

    The bottom shock (pure small below, φ0 above) rises at ``F(φ0)/(1-φ0)``, the top shock
    (φ0 below, pure large above) falls at ``F(φ0)/φ0``; after the triple point both sit at φ0.

    Parameters
    ----------
    tau
        Time(s) ≥ 0.
    phi0
        Initial concentration in [0, 1].
    closure, k
        As in :func:`flux`.

    Returns
    -------
    (bottom, top) : tuple of numpy.ndarray
        Shock heights, shaped like ``tau``.
    """
    tau = times(tau)
    t_star, z_star = triple_point(phi0, closure=closure, k=k)
    if phi0 in (0.0, 1.0):
        edge = np.full(tau.shape, phi0)
        return edge, edge.copy()
    q = float(flux(phi0, closure=closure, k=k))
    bottom = np.where(tau < t_star, q / (1.0 - phi0) * tau, z_star)
    top = np.where(tau < t_star, 1.0 - q / phi0 * tau, z_star)
    return bottom, top


def homogeneous_segregation(
    tau: np.ndarray | float, phi0: float, *, closure: str = "mean_field", k: float = DEFAULT_K
) -> np.ndarray:
    """Degree of segregation s(τ) of the homogeneous solution (that of
    :func:`kinsieve.compare.segregation_degree`, from the small particles' mean height).

    With the shocks at ζ_b = φ0 T and ζ_t = 1 - (1-φ0) T, T = τ/τ* (τ* of
    :func:`triple_point`), the small particles' mean height is (1 - 2(1-φ0)T + (1-φ0)T²)/2, so
    ``s = 1 - (1 - T)²`` until the triple point and 1 after, whatever φ0 in (0, 1) and the
    closure (which sets τ* only): s reaches 0.9 at τ = (1 - √0.1) τ*.

    Parameters
    ----------
    tau
        Time(s) ≥ 0.
    phi0
        Initial concentration in (0, 1).
    closure, k
        As in :func:`flux`.

    Returns
    -------
    numpy.ndarray
        s, shaped like ``tau``.
    """
    tau = times(tau)
    t_star, _ = triple_point(phi0, closure=closure, k=k)
    if phi0 in (0.0, 1.0):
        raise ValueError(f"phi0 = {phi0:g} leaves nothing to segregate; give phi0 in (0, 1)")
    reach = np.minimum(tau / t_star, 1.0)
    return 1.0 - (1.0 - reach) ** 2


def homogeneous(
    zeta: np.ndarray | float,
    tau: np.ndarray | float,
    phi0: float,
    *,
    closure: str = "mean_field",
    k: float = DEFAULT_K,
) -> np.ndarray:
    """φ(ζ, τ) from a uniform start φ0 under a constant profile.

    Parameters
    ----------
    zeta
        Heights in [0, 1].
    tau
        Time(s) ≥ 0, broadcast against ``zeta``.
    phi0
        Initial concentration in [0, 1].
    closure, k
        As in :func:`flux`.

    Returns
    -------
    numpy.ndarray
        1 below the bottom shock, φ0 between the shocks, 0 above the top shock; shaped like
        ``zeta`` and ``tau`` broadcast together.
    """
    zeta, tau = heights_and_times(zeta, tau)
    bottom, top = homogeneous_shocks(tau, phi0, closure=closure, k=k)
    return np.where(zeta < bottom, 1.0, np.where(zeta < top, phi0, 0.0))


def homogeneous_mass(
    zeta: np.ndarray | float,
    tau: np.ndarray | float,
    phi0: float,
    *,
    closure: str = "mean_field",
    k: float = DEFAULT_K,
) -> np.ndarray:
    """∫₀^ζ φ dζ' of :func:`homogeneous` (exact; difference it for cell averages).

    Returns
    -------
    numpy.ndarray
        Shaped like ``zeta`` and ``tau`` broadcast together.
    """
    zeta, tau = heights_and_times(zeta, tau)
    bottom, top = homogeneous_shocks(tau, phi0, closure=closure, k=k)
    layer = np.maximum(top - bottom, 0.0)
    return np.minimum(zeta, bottom) + phi0 * np.clip(zeta - bottom, 0.0, layer)


def layered_completion(thickness: float) -> float:
    """Time at which a pure-small top layer of ``thickness`` has fully sunk (mean field).

    Returns
    -------
    float
        ``(√φ0 + √(1-φ0))²`` with φ0 = ``thickness``; 0 for an empty or full column.
    """
    phi0 = _validate.fraction("thickness", thickness)
    if phi0 in (0.0, 1.0):
        return 0.0
    return (np.sqrt(phi0) + np.sqrt(1.0 - phi0)) ** 2


def layered_shocks(tau: np.ndarray | float, thickness: float) -> tuple[np.ndarray, np.ndarray]:
    """Heights of the bottom and top shocks of :func:`layered` (NaN before each forms).

    The top shock (fan below, pure large above) forms at τ = φ0 and sits at
    ``1 - (√τ - √φ0)²``; the bottom shock (pure small below, fan above) forms at τ = 1 - φ0 and
    sits at ``(√τ - √(1-φ0))²``; both end at height φ0 at :func:`layered_completion`.

    Returns
    -------
    (bottom, top) : tuple of numpy.ndarray
        Shaped like ``tau``.
    """
    tau = times(tau)
    phi0 = _validate.fraction("thickness", thickness)
    done = tau >= layered_completion(phi0)
    z0 = 1.0 - phi0
    root = np.sqrt(tau)
    top = np.where(tau > phi0, 1.0 - (root - np.sqrt(phi0)) ** 2, np.nan)
    bottom = np.where(tau > z0, (root - np.sqrt(z0)) ** 2, np.nan)
    return np.where(done, phi0, bottom), np.where(done, phi0, top)


def _layered_pieces(tau: float, phi0: float) -> list[tuple[float, float, float, float]]:
    """The layered profile as linear pieces ``(a, b, φ(a), φ(b))`` covering [0, 1]."""
    z0 = 1.0 - phi0
    if phi0 in (0.0, 1.0):
        return [(0.0, 1.0, phi0, phi0)]
    if tau <= 0.0:
        return [(0.0, z0, 0.0, 0.0), (z0, 1.0, 1.0, 1.0)]
    if tau >= layered_completion(phi0):
        return [(0.0, phi0, 1.0, 1.0), (phi0, 1.0, 0.0, 0.0)]
    bottom, top = (float(v) for v in layered_shocks(tau, phi0))
    pieces = []
    if tau <= z0:
        lo = z0 - tau
        pieces.append((0.0, lo, 0.0, 0.0))
    else:
        lo = bottom
        pieces.append((0.0, lo, 1.0, 1.0))
    hi = z0 + tau if tau <= phi0 else top
    fan = lambda z: 0.5 + (z - z0) / (2.0 * tau)  # noqa: E731
    pieces.append((lo, hi, fan(lo), fan(hi)))
    pieces.append((hi, 1.0, 1.0, 1.0) if tau <= phi0 else (hi, 1.0, 0.0, 0.0))
    return pieces


def layered(zeta: np.ndarray | float, tau: np.ndarray | float, thickness: float) -> np.ndarray:
    """φ(ζ, τ) from a pure-small layer of ``thickness`` on pure large, constant profile.

    Parameters
    ----------
    zeta
        Heights in [0, 1].
    tau
        Time(s) ≥ 0 (mean field, g = 1), broadcast against ``zeta``.
    thickness
        Layer thickness φ0 in [0, 1].

    Returns
    -------
    numpy.ndarray
        The fan, the pure regions and the shocks (see the module notes); shaped like
        ``zeta`` and ``tau`` broadcast together.
    """
    zeta, tau = heights_and_times(zeta, tau)
    phi0 = _validate.fraction("thickness", thickness)
    return _at_each_time(zeta, tau, lambda z, t: _layered_at(z, t, phi0))


def _layered_at(zeta: np.ndarray, tau: float, phi0: float) -> np.ndarray:
    out = np.zeros(zeta.shape)
    for a, b, va, vb in _layered_pieces(tau, phi0):
        inside = (zeta >= a) & (zeta <= b) if b == 1.0 else (zeta >= a) & (zeta < b)
        if b > a:
            out = np.where(inside, va + (vb - va) * (zeta - a) / (b - a), out)
    return out


def layered_mass(zeta: np.ndarray | float, tau: np.ndarray | float, thickness: float) -> np.ndarray:
    """∫₀^ζ φ dζ' of :func:`layered` (exact; difference it for cell averages).

    Returns
    -------
    numpy.ndarray
        Shaped like ``zeta`` and ``tau`` broadcast together.
    """
    zeta, tau = heights_and_times(zeta, tau)
    phi0 = _validate.fraction("thickness", thickness)
    return _at_each_time(zeta, tau, lambda z, t: _layered_mass_at(z, t, phi0))


def _layered_mass_at(zeta: np.ndarray, tau: float, phi0: float) -> np.ndarray:
    total = np.zeros(zeta.shape)
    for a, b, va, vb in _layered_pieces(tau, phi0):
        if b <= a:
            continue
        x = np.clip(zeta, a, b)
        vx = va + (vb - va) * (x - a) / (b - a)
        total += 0.5 * (va + vx) * (x - a)
    return total


def gate_time(gate: np.ndarray | float, thickness: float, *, passed: float = 0.9) -> np.ndarray:
    """When a fraction ``passed`` of the small particles of a sinking top layer is below a gate.

    The layer (pure small, ``thickness`` φ0, on pure large, constant profile, mean field) sinks
    as :func:`layered`; the small mass below d never decreases, so the first time it reaches
    ``passed · φ0`` is found by bisection on the exact :func:`layered_mass`.

    Parameters
    ----------
    gate
        Gate height(s) d in [0, 1].
    thickness
        Layer thickness φ0 in (0, 1).
    passed
        Fraction in (0, 1].

    Returns
    -------
    numpy.ndarray
        τ of each gate; 0 where the layer starts past it, NaN where it never gets there
        (d < passed · φ0: the segregated layer itself reaches only φ0).
    """
    phi0 = _validate.fraction("thickness", thickness)
    if phi0 in (0.0, 1.0):
        raise ValueError(f"thickness must lie strictly between 0 and 1, got {phi0}")
    passed = _validate.fraction("passed", passed)
    if passed == 0.0:
        raise ValueError("passed must be greater than 0")
    gates = _validate.finite_array("gate", gate)
    if np.any((gates < 0.0) | (gates > 1.0)):
        raise ValueError("gate heights must lie in [0, 1]")
    target = passed * phi0
    end = layered_completion(phi0)
    out = np.full(gates.shape, np.nan)
    for index, d in np.ndenumerate(gates):
        if float(layered_mass(d, 0.0, phi0)) >= target:
            out[index] = 0.0
            continue
        if float(layered_mass(d, end, phi0)) < target * (1.0 - 1e-12):
            continue

        def mass_below_gate(t: np.ndarray, d: float = float(d)) -> np.ndarray:
            return layered_mass(d, float(t), phi0)

        _, first = bracket_increasing(mass_below_gate, target, hi=end, iterations=80)
        out[index] = first
    return out


def _at_each_time(
    zeta: np.ndarray, tau: np.ndarray, at_time: Callable[[np.ndarray, float], np.ndarray]
) -> np.ndarray:
    """``at_time(heights, t)`` for each distinct time ``t`` of ``tau``, at the heights paired
    with it (``zeta`` and ``tau`` of one shape)."""
    out = np.zeros(zeta.shape)
    for t in np.unique(tau):
        here = tau == t
        out[here] = at_time(zeta[here], float(t))
    return out
