"""Gray & Thornton's steady chute solutions of ``u φ_x = S_r ∂_z(φ(1-φ))``.

Plug flow, linear shear with basal slip, simple shear and Bagnold flow, each mapped onto the
binary homogeneous solution (:func:`kinsieve.exact.homogeneous`) by the stream function
ψ(z) = ∫₀^z u dz' (:func:`stream_function`).
"""

from __future__ import annotations

import numpy as np

from .. import _validate
from .._search import bisect_increasing
from ._checks import positive, unit_interval
from .binary import homogeneous_shocks

GT_VELOCITIES = ("plug", "linear", "simple", "bagnold")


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
    z = unit_interval("z", z)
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
    sr = positive("sr", sr)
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
    sr = positive("sr", sr)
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
