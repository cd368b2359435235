"""Input checks shared by the closed forms: heights, times and the rates of the rule.

Each returns the checked value (as float64 arrays for heights and times) and raises a
``ValueError`` naming the argument otherwise, so every closed form words a bad input alike.
"""

from __future__ import annotations

import numpy as np

from .. import _validate


def unit_interval(name: str, value: object) -> np.ndarray:
    """``value`` as a float64 array whose every entry is finite and in [0, 1]."""
    array = _validate.finite_array(name, value)
    if np.any((array < 0.0) | (array > 1.0)):
        bad = array[(array < 0.0) | (array > 1.0)].flat[0]
        raise ValueError(f"{name} must lie in [0, 1], got {bad:g}")
    return array


def times(tau: object) -> np.ndarray:
    """Times τ ≥ 0 as a float64 array."""
    tau = _validate.finite_array("tau", tau)
    if np.any(tau < 0.0):
        raise ValueError("tau must be >= 0")
    return tau


def one_time(tau: object) -> float:
    """One time τ ≥ 0, for the solutions whose form changes with τ as a whole."""
    checked = times(tau)
    if checked.ndim:
        raise TypeError(f"tau must be one time here (a number >= 0), got shape {checked.shape}")
    return float(checked)


def heights_and_times(zeta: object, tau: object) -> tuple[np.ndarray, np.ndarray]:
    """Heights in [0, 1] and times >= 0 broadcast to one shape, for solutions evaluated
    pointwise in (ζ, τ)."""
    heights, checked = unit_interval("zeta", zeta), times(tau)
    try:
        heights, checked = np.broadcast_arrays(heights, checked)
    except ValueError:
        raise ValueError(
            f"zeta and tau must broadcast together, got shapes {heights.shape} and {checked.shape}"
        ) from None
    return heights, checked


def frequency_scale(k: float) -> float:
    """The frequency scale k, a swap probability in (0, 1]."""
    k = _validate.real("k", k)
    if not 0.0 < k <= 1.0:
        raise ValueError(f"k must lie in (0, 1] (a swap probability), got {k}")
    return k


def positive(name: str, value: float) -> float:
    """A real number > 0."""
    value = _validate.real(name, value)
    if value <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value}")
    return value
