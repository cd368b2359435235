"""Closed-form solutions of the continuum equation, usable as oracles and on their own.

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
* :func:`gray_thornton`: Gray & Thornton's steady chute solutions ``u φ_x = S_r ∂_z(φ(1-φ))``
  for plug flow, linear shear with basal slip, simple shear and Bagnold flow, mapped onto the
  homogeneous solution by the stream function ψ(z) = ∫₀^z u dz'.

The ``*_mass`` functions give ∫₀^ζ φ dζ' exactly; differencing them at cell edges gives exact
cell averages (the profiles are piecewise linear), which is how the solvers are tested.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from . import _core, _validate
from ._search import bisect_increasing, bracket_increasing

#: The flux closures, as the core names them.
CLOSURES: tuple[str, ...] = tuple(_core.closure_names())
GT_VELOCITIES = ("plug", "linear", "simple", "bagnold")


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
    return current_law(_core.tasep_current, _unit_interval("rho", rho), _unit_interval("p", p))


def current_law(
    law: Callable[[np.ndarray, np.ndarray], np.ndarray],
    rho: np.ndarray | float,
    p: np.ndarray | float,
) -> np.ndarray:
    """A law of the core's (``_core.tasep_current`` or its derivatives) broadcast over ``rho``
    and ``p``, unchecked."""
    rho, p = np.broadcast_arrays(np.asarray(rho, dtype=np.float64), np.asarray(p, dtype=np.float64))
    return law(np.array(rho, order="C"), np.array(p, order="C"))


def flux(phi: np.ndarray | float, *, closure: str = "mean_field", k: float = 0.5) -> np.ndarray:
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
    phi = _unit_interval("phi", phi)
    k = _k(k)
    if closure == "mean_field":
        return phi * (1.0 - phi)
    return tasep_current(phi, k) / k


def triple_point(
    phi0: float, *, closure: str = "mean_field", k: float = 0.5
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
    tau: np.ndarray | float, phi0: float, *, closure: str = "mean_field", k: float = 0.5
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
    tau = _times(tau)
    t_star, z_star = triple_point(phi0, closure=closure, k=k)
    if phi0 in (0.0, 1.0):
        edge = np.full(tau.shape, phi0)
        return edge, edge.copy()
    q = float(flux(phi0, closure=closure, k=k))
    bottom = np.where(tau < t_star, q / (1.0 - phi0) * tau, z_star)
    top = np.where(tau < t_star, 1.0 - q / phi0 * tau, z_star)
    return bottom, top


def homogeneous(
    zeta: np.ndarray | float,
    tau: np.ndarray | float,
    phi0: float,
    *,
    closure: str = "mean_field",
    k: float = 0.5,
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
    zeta, tau = _heights_and_times(zeta, tau)
    bottom, top = homogeneous_shocks(tau, phi0, closure=closure, k=k)
    return np.where(zeta < bottom, 1.0, np.where(zeta < top, phi0, 0.0))


def homogeneous_mass(
    zeta: np.ndarray | float,
    tau: np.ndarray | float,
    phi0: float,
    *,
    closure: str = "mean_field",
    k: float = 0.5,
) -> np.ndarray:
    """∫₀^ζ φ dζ' of :func:`homogeneous` (exact; difference it for cell averages).

    Returns
    -------
    numpy.ndarray
        Shaped like ``zeta`` and ``tau`` broadcast together.
    """
    zeta, tau = _heights_and_times(zeta, tau)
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
    tau = _times(tau)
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
    zeta, tau = _heights_and_times(zeta, tau)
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
    zeta, tau = _heights_and_times(zeta, tau)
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


def stream_function(
    z: np.ndarray | float, velocity: str = "plug", *, slip: float = 0.5
) -> np.ndarray:
    """ψ(z) = ∫₀^z u dz' for Gray & Thornton's velocity profiles (depth-averaged u = 1).

    Parameters
    ----------
    z
        Heights in [0, 1].
    velocity
        ``"plug"`` (u = 1), ``"linear"`` (u = α + 2(1-α) z, basal slip α = ``slip``),
        ``"simple"`` (u = 2z) or ``"bagnold"`` (u = (5/3)(1 - (1-z)^{3/2})).
    slip
        Basal slip α in [0, 1] of the linear profile (α = 1 is plug flow, 0 simple shear).

    Returns
    -------
    numpy.ndarray
        ψ in [0, 1], increasing, ψ(1) = 1.
    """
    _validate.choice("velocity", velocity, GT_VELOCITIES)
    z = _unit_interval("z", z)
    if velocity == "plug":
        return z.copy()
    if velocity == "linear":
        alpha = _validate.fraction("slip", slip)
        return alpha * z + (1.0 - alpha) * z * z
    if velocity == "simple":
        return z * z
    return 5.0 / 3.0 * (z + 0.4 * ((1.0 - z) ** 2.5 - 1.0))


def _inverse_stream_function(psi: np.ndarray, velocity: str, slip: float) -> np.ndarray:
    """z(ψ) by bisection (ψ is increasing on [0, 1])."""
    return bisect_increasing(lambda z: stream_function(z, velocity, slip=slip), psi)


def gray_thornton(
    x: np.ndarray | float,
    z: np.ndarray | float,
    phi0: float,
    *,
    velocity: str = "plug",
    slip: float = 0.5,
    sr: float = 1.0,
) -> np.ndarray:
    """Gray & Thornton's steady chute solution φ(x, z) of ``u φ_x = S_r ∂_z(φ(1-φ))``.

    With ψ = ∫₀^z u dz' (depth-averaged u = 1) the equation becomes ``φ_x = S_r ∂_ψ(φ(1-φ))``
    on ψ ∈ [0, 1]: the homogeneous solution with τ = S_r x, read at ψ(z). Every profile
    segregates fully at x = 1/S_r.

    Parameters
    ----------
    x
        Downstream distance(s) ≥ 0 (the mixture φ0 enters at x = 0).
    z
        Height(s) in [0, 1]; broadcast against ``x``.
    phi0
        Inflow concentration in [0, 1].
    velocity, slip
        As in :func:`stream_function`.
    sr
        Segregation number S_r > 0.

    Returns
    -------
    numpy.ndarray
        φ, broadcast over ``x`` and ``z``.
    """
    phi0 = _validate.fraction("phi0", phi0)
    sr = _positive("sr", sr)
    x, z = np.broadcast_arrays(_distance(x, sr), np.asarray(z, dtype=np.float64))
    psi = stream_function(z, velocity, slip=slip)
    bottom, top = homogeneous_shocks(sr * x, phi0)
    return np.where(psi < bottom, 1.0, np.where(psi < top, phi0, 0.0))


def gray_thornton_shocks(
    x: np.ndarray | float,
    phi0: float,
    *,
    velocity: str = "plug",
    slip: float = 0.5,
    sr: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Heights z of the lower and upper shocks of :func:`gray_thornton` at distance(s) ``x``.

    Returns
    -------
    (bottom, top) : tuple of numpy.ndarray
        The shocks ψ = φ0 S_r x and ψ = 1 - (1-φ0) S_r x mapped back to z; they meet at the
        triple point x = 1/S_r, z = z(φ0).
    """
    phi0 = _validate.fraction("phi0", phi0)
    sr = _positive("sr", sr)
    _validate.choice("velocity", velocity, GT_VELOCITIES)
    bottom, top = homogeneous_shocks(sr * _distance(x, sr), phi0)
    return (
        _inverse_stream_function(bottom, velocity, slip),
        _inverse_stream_function(top, velocity, slip),
    )


def _distance(x: object, sr: float) -> np.ndarray:
    """Downstream distances: finite, >= 0, and with S_r x finite."""
    x = _validate.finite_array("x", x)
    if np.any(x < 0.0):
        raise ValueError("x must be >= 0")
    with np.errstate(over="ignore"):
        reach = sr * x
    if not np.all(np.isfinite(reach)):
        raise ValueError(f"x: S_r x overflows (S_r = {sr:g}); give smaller distances")
    return x


def _unit_interval(name: str, value: object) -> np.ndarray:
    """``value`` as a float64 array whose every entry is finite and in [0, 1]."""
    array = _validate.finite_array(name, value)
    if np.any((array < 0.0) | (array > 1.0)):
        bad = array[(array < 0.0) | (array > 1.0)].flat[0]
        raise ValueError(f"{name} must lie in [0, 1], got {bad:g}")
    return array


def _times(tau: object) -> np.ndarray:
    tau = _validate.finite_array("tau", tau)
    if np.any(tau < 0.0):
        raise ValueError("tau must be >= 0")
    return tau


def _time(tau: object) -> float:
    """One time τ ≥ 0, for the solutions whose form changes with τ as a whole."""
    times = _times(tau)
    if times.ndim:
        raise TypeError(f"tau must be one time here (a number >= 0), got shape {times.shape}")
    return float(times)


def _heights_and_times(zeta: object, tau: object) -> tuple[np.ndarray, np.ndarray]:
    """Heights in [0, 1] and times >= 0 broadcast to one shape, for solutions evaluated
    pointwise in (ζ, τ)."""
    heights, times = _unit_interval("zeta", zeta), _times(tau)
    try:
        heights, times = np.broadcast_arrays(heights, times)
    except ValueError:
        raise ValueError(
            f"zeta and tau must broadcast together, got shapes {heights.shape} and {times.shape}"
        ) from None
    return heights, times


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


def _k(k: float) -> float:
    k = _validate.real("k", k)
    if not 0.0 < k <= 1.0:
        raise ValueError(f"k must lie in (0, 1] (a swap probability), got {k}")
    return k


def _positive(name: str, value: float) -> float:
    value = _validate.real(name, value)
    if value <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value}")
    return value


from .exact_mixture import *  # noqa: E402, F403  (mixtures and remixing, re-exported)
