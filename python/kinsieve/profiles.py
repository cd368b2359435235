"""Shear profiles: a name, a shape function g(ζ), or explicit values, turned into swap rates.

The percolation frequency is ``f(ζ) = k g(ζ)``. Built-in shapes (Table 4.1 of the thesis):

========== ===================
name       g(ζ)
========== ===================
plug       0
simple     1 (constant f = k)
linear     1 - ζ
bagnold    √(1 - ζ)
shear_band ζ(1 - ζ)
========== ===================
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeAlias

import numpy as np

from . import _core, _validate

#: The frequency scale k of f = k g(ζ) where none is given: the thesis's scenes run at 1/2.
#: Every signature with a default k takes it from here.
DEFAULT_K = 0.5
#: Names of the built-in shapes.
PROFILE_NAMES: tuple[str, ...] = tuple(_core.shape_names())

#: How figures and reports name the built-in shapes (identifiers stay in code and files).
DISPLAY_NAMES: dict[str, str] = {
    "plug": "plug flow",
    "simple": "simple shear",
    "linear": "linear shear",
    "bagnold": "Bagnold",
    "shear_band": "shear band",
    "basal_slip": "basal slip",  # a velocity (kinsieve.velocity), drawn beside the profiles
}

#: What ``profile=`` accepts: a name, a vectorised shape g(ζ), or explicit values.
Profile: TypeAlias = str | Callable[[np.ndarray], np.ndarray] | np.ndarray


def shape_values(profile: str | Callable[[np.ndarray], np.ndarray], zeta: np.ndarray) -> np.ndarray:
    """Evaluate the shape g at heights ``zeta``.

    Parameters
    ----------
    profile
        A name from :data:`PROFILE_NAMES` or a vectorised callable ``g(zeta)``.
    zeta
        Heights in [0, 1]; for a named shape, one outside (beyond a few ulps of round-off at
        the walls) is a ValueError.

    Returns
    -------
    numpy.ndarray
        g(ζ), same shape as ``zeta``, finite.
    """
    zeta = np.asarray(zeta, dtype=np.float64)
    if isinstance(profile, str):
        _validate.choice("profile", profile, PROFILE_NAMES)
        return _core.shape_values(profile, np.ascontiguousarray(zeta.ravel())).reshape(zeta.shape)
    if callable(profile):
        return _shape_function_values(profile, zeta)
    raise TypeError(
        f"profile must be one of {PROFILE_NAMES}, a callable g(zeta) or an array; "
        f"got {type(profile).__name__}"
    )


def _shape_function_values(
    shape: Callable[[np.ndarray], np.ndarray], zeta: np.ndarray
) -> np.ndarray:
    """g(ζ) from a user's shape function, checked: real, finite, one value per height (or a
    single value for all)."""
    returned = shape(zeta)
    if returned is None:
        raise TypeError("profile: the shape function returned None; it must return g(zeta)")
    try:
        values = np.asarray(returned)
    except ValueError as err:
        raise ValueError(f"profile: the shape function's result is not an array: {err}") from None
    values = _validate.real_values("profile: the shape function's result", values)
    if values.shape not in ((), zeta.shape):
        raise ValueError(
            f"profile: the shape function must return one value per height, shape "
            f"{zeta.shape}, or a single number; got shape {values.shape}"
        )
    if not np.all(np.isfinite(values)):
        raise ValueError("profile: the shape function returned NaN or infinity")
    return np.array(np.broadcast_to(values.astype(np.float64), zeta.shape))


def frequencies(
    profile: Profile, k: float, zeta: np.ndarray, *, per: str, count: str
) -> np.ndarray:
    """f at heights ``zeta``: ``k * g(zeta)`` for a name or a shape, the values themselves for
    an array (which must have one value per height).

    ``per`` names what each value belongs to and ``count`` how many there must be, for the
    error message (e.g. ``per="bond"``, ``count="height - 1"``).
    """
    if isinstance(profile, str) or callable(profile):
        return k * shape_values(profile, zeta)
    if np.ndim(profile) == 0:
        raise TypeError(
            f"profile must be one of {PROFILE_NAMES}, a callable g(zeta) or an array of "
            f"{count} values; got {type(profile).__name__} {profile!r}"
        )
    f = _validate.finite_array("profile", profile, ndim=1).copy()
    if f.shape != np.shape(zeta):
        raise ValueError(
            f"a profile array gives one value per {per}: length {count} = {np.size(zeta)}, "
            f"got {f.shape[0]}"
        )
    return f


def bond_probabilities(profile: Profile, k: float, height: int, seed_compat: bool) -> np.ndarray:
    """Swap probability of each bond of a ``height``-row column.

    Bond ``i`` joins rows ``i`` and ``i + 1`` and is evaluated at ζ = (i + 1)/height, or, with
    ``seed_compat``, at the seed script's ζ = (i + 1)/(height - 1) with the top bond never tried.
    An array profile gives the probabilities directly (``k`` then only sets the time scale).

    Returns
    -------
    numpy.ndarray
        ``(height - 1,)`` float64 in [0, 1].
    """
    if isinstance(profile, str):
        name = _validate.choice("profile", profile, PROFILE_NAMES)
        p = _core.bond_probabilities(name, k, height, seed_compat)
    else:
        zeta = _core.bond_heights(height, seed_compat)
        p = frequencies(profile, k, zeta, per="bond", count="height - 1")
    bad = np.flatnonzero((p < 0.0) | (p > 1.0))
    if bad.size:
        what = "the profile array" if _is_array(profile) else "k * g(zeta)"
        raise ValueError(
            f"{what} must lie in [0, 1] on every bond; bond {bad[0]} has {p[bad[0]]:.6g}"
        )
    if seed_compat and p.size:  # a column too short to have bonds is the spec's to refuse
        p[-1] = 0.0
    return p


def _is_array(profile: Profile) -> bool:
    return not (isinstance(profile, str) or callable(profile))


def display_name(profile: str) -> str:
    """The name of a profile for titles and reports: ``"Bagnold"`` for ``"bagnold"``,
    ``"shear band"`` for ``"shear_band"``; any other label is returned unchanged."""
    return DISPLAY_NAMES.get(profile, profile)


def describe(profile: Profile) -> str:
    """A short label for a profile (its name, the callable's name, or ``"array"``)."""
    if isinstance(profile, str):
        return profile
    if callable(profile):
        return getattr(profile, "__name__", "callable")
    return "array"
