"""Gray & Thornton's steady chute solutions of ``u φ_x = S_r ∂_z F(φ)``.

Every named velocity of :mod:`kinsieve.velocity` (plug flow, Gray & Thornton's linear profile
with basal slip, simple shear, Bagnold flow, and the flows of the linear and shear-band shear
profiles), normalised to depth-mean velocity 1, mapped onto the binary homogeneous solution
(:func:`kinsieve.exact.homogeneous`) by the stream function ψ(z) = ∫₀^z u dz'
(:func:`stream_function`). Each comes in Gray & Thornton's mean-field form, F = φ(1-φ), and
with the automaton's exact current, F = J(φ; k)/k (the closed form an automaton on rows of
equal volume flux reaches; see :mod:`kinsieve.chute`).
"""

from __future__ import annotations

import numpy as np

from .. import _validate
from ..profiles import DEFAULT_K
from ..velocity import VELOCITY_NAMES, VelocityProfile
from ._checks import positive, unit_interval
from .binary import homogeneous_shocks

#: The velocity names the chute solutions take: every name of :mod:`kinsieve.velocity`.
GT_VELOCITIES = VELOCITY_NAMES


def _chute_velocity(velocity: str, slip: float | None) -> VelocityProfile:
    """The named velocity with depth-mean u = 1, the normalisation of the chute solutions."""
    return VelocityProfile(velocity, normalisation="depth_mean", slip=slip)


def stream_function(
    z: np.ndarray | float, velocity: str = "plug", *, slip: float | None = None
) -> np.ndarray:
    """ψ(z) = ∫₀^z u dz' of a named velocity with depth-mean u = 1.

    Parameters
    ----------
    z
        Heights in [0, 1].
    velocity
        One of :data:`GT_VELOCITIES` (:mod:`kinsieve.velocity`): ``"plug"`` (u = 1),
        ``"basal_slip"`` (Gray & Thornton's linear profile u = α + 2(1-α) z, α = ``slip``),
        ``"simple"`` (u = 2z), ``"bagnold"`` (u = (5/3)(1 - (1-z)^{3/2})), ``"linear"``
        (the linear shear profile's flow, u = 3z - 3z²/2) or ``"shear_band"`` (u = 6z² - 4z³).
    slip
        Basal slip α in [0, 1] of ``"basal_slip"`` (α = 1 is plug flow, 0 simple shear);
        required there and refused for every other velocity.

    Returns
    -------
    numpy.ndarray
        ψ in [0, 1], increasing, ψ(1) = 1.
    """
    profile = _chute_velocity(velocity, slip)
    return profile.stream_function(unit_interval("z", z))


def gray_thornton(
    x: np.ndarray | float,
    z: np.ndarray | float,
    phi0: float,
    *,
    velocity: str = "plug",
    slip: float | None = None,
    sr: float = 1.0,
    closure: str = "mean_field",
    k: float = DEFAULT_K,
) -> np.ndarray:
    """Gray & Thornton's steady chute solution φ(x, z) of ``u φ_x = S_r ∂_z F(φ)``.

    With ψ = ∫₀^z u dz' (depth-averaged u = 1) the equation becomes ``φ_x = S_r ∂_ψ F(φ)``
    on ψ ∈ [0, 1]: the homogeneous solution (:func:`kinsieve.exact.homogeneous`) with
    τ = S_r x, read at ψ(z). In mean field (F = φ(1-φ), Gray & Thornton's form) every
    profile segregates fully at x = 1/S_r; with the automaton's exact current
    (F = J(φ; k)/k, the steady state of an automaton whose bond probability is k on rows of
    equal volume flux) at x = τ*/S_r, τ* the triple point of :func:`triple_point`.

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
    closure
        ``"mean_field"`` (F = φ(1-φ)) or ``"automaton"`` (F = J(φ; k)/k).
    k
        The automaton's bond probability, in (0, 1]; only the automaton closure depends on it.

    Returns
    -------
    numpy.ndarray
        φ, broadcast over ``x`` and ``z``.
    """
    phi0 = _validate.fraction("phi0", phi0)
    sr = positive("sr", sr)
    x, z = np.broadcast_arrays(_distance(x, sr), np.asarray(z, dtype=np.float64))
    psi = stream_function(z, velocity, slip=slip)
    bottom, top = homogeneous_shocks(sr * x, phi0, closure=closure, k=k)
    return np.where(psi < bottom, 1.0, np.where(psi < top, phi0, 0.0))


def gray_thornton_shocks(
    x: np.ndarray | float,
    phi0: float,
    *,
    velocity: str = "plug",
    slip: float | None = None,
    sr: float = 1.0,
    closure: str = "mean_field",
    k: float = DEFAULT_K,
) -> tuple[np.ndarray, np.ndarray]:
    """Heights z of the lower and upper shocks of :func:`gray_thornton` at distance(s) ``x``.

    Parameters
    ----------
    x, phi0, velocity, slip, sr, closure, k
        As in :func:`gray_thornton`.

    Returns
    -------
    (bottom, top) : tuple of numpy.ndarray
        The shocks ψ = F(φ0) S_r x/(1-φ0) and ψ = 1 - F(φ0) S_r x/φ0 mapped back to z (in
        mean field ψ = φ0 S_r x and 1 - (1-φ0) S_r x); they meet at the triple point,
        z = z(φ0).
    """
    phi0 = _validate.fraction("phi0", phi0)
    sr = positive("sr", sr)
    profile = _chute_velocity(velocity, slip)
    bottom, top = homogeneous_shocks(sr * _distance(x, sr), phi0, closure=closure, k=k)
    return profile.height_of(bottom), profile.height_of(top)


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
