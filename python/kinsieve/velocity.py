"""Named downslope velocities u(ζ): their shapes, shear rates u′ and stream functions ψ.

This module owns the velocity names: each means one flow wherever a velocity is named (the
continuum's final theory, Gray & Thornton's chute solutions, the figures). A name shared with a
shear profile (:data:`kinsieve.profiles.PROFILE_NAMES`) is the flow whose shear rate u′ has that
profile's shape g, so that the thesis's final theory, with f = k u′, percolates at the
automaton's f = k g. Gray & Thornton's linear profile with basal slip is ``"basal_slip"``.

========== ========================== ========== ==========================
name       u (``shear_rate``)         u′ = g     u (``depth_mean``)
========== ========================== ========== ==========================
plug       1                          0          1
simple     ζ                          1          2ζ
linear     ζ − ζ²/2                   1 − ζ      3ζ − 3ζ²/2
bagnold    (2/3)(1 − (1 − ζ)^{3/2})   √(1 − ζ)   (5/3)(1 − (1 − ζ)^{3/2})
shear_band ζ²/2 − ζ³/3                ζ(1 − ζ)   6ζ² − 4ζ³
basal_slip (none)                     —          α + 2(1 − α)ζ, slip α in [0, 1]
========== ========================== ========== ==========================

Normalisation
-------------
A shape fixes u only up to a factor. Every use names the factor it means, one of
:data:`NORMALISATIONS`, each a property of u:

``"shear_rate"``
    u′ = g, the same-named shear profile's shape, and u(0) = 0; plug flow (u′ = 0) has u = 1.
    The continuum's named velocities (:func:`kinsieve.continuum.solve`), whose f = k u′.
    ψ(1) = 1 (plug), 1/2 (simple), 1/3 (linear), 2/5 (Bagnold), 1/12 (shear band).
    ``basal_slip`` has none: its u′ = 2(1 − α) is constant while u(0) = α ≠ 0.
``"depth_mean"``
    Depth-mean velocity ψ(1) = ∫₀¹ u dζ = 1: Gray & Thornton's chute
    (:mod:`kinsieve.exact.chute`), in which every profile segregates at S_r x = 1.
``"surface"``
    u(1) = 1, for drawing profiles side by side. ψ(1) = 1 (plug), 1/2 (simple), 2/3 (linear),
    3/5 (Bagnold), 1/2 (shear band), 1/(2 − α) (basal slip).

``basal_slip`` with slip α = 1 is plug flow and with α = 0 simple shear (exactly, in both of
its normalisations). Only ``basal_slip`` takes a slip; giving one with any other name is an
error, so that Gray & Thornton's old ``"linear"`` (α + 2(1 − α)ζ) cannot silently become the
linear shear profile's flow.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from . import _validate
from ._search import bisect_increasing

#: Velocities named after a shear profile (u′ has the profile's shape g), in its order.
PROFILE_VELOCITIES: tuple[str, ...] = ("plug", "simple", "linear", "bagnold", "shear_band")
#: Every velocity name.
VELOCITY_NAMES: tuple[str, ...] = (*PROFILE_VELOCITIES, "basal_slip")
#: What a velocity's overall factor is fixed by (see the module's notes).
NORMALISATIONS: tuple[str, ...] = ("shear_rate", "depth_mean", "surface")

#: A formula of the shape at heights ζ, times the amplitude ``a`` of the normalisation.
_Formula = Callable[[np.ndarray, float], np.ndarray]


@dataclass(frozen=True)
class _Shape:
    """u, u′ and ψ of one shape as formulas in (ζ, a), and the amplitude a of each
    normalisation the shape has."""

    u: _Formula
    shear_rate: _Formula
    stream_function: _Formula
    amplitudes: Mapping[str, float]


# Where each formula applies its amplitude keeps the bits of the formulas the continuum and
# the chute solutions were written with: a = 1.0 multiplies exactly, (0.5 * 2.0) * z * z is
# z * z, and 1.5 * (2/3) rounds to exactly 1.0, so Bagnold's u′ is √(1 - ζ) to the bit.
_SHAPES: dict[str, _Shape] = {
    "plug": _Shape(
        u=lambda z, a: a * np.ones_like(z),
        shear_rate=lambda z, a: a * np.zeros_like(z),
        stream_function=lambda z, a: a * z,
        amplitudes={"shear_rate": 1.0, "depth_mean": 1.0, "surface": 1.0},
    ),
    "simple": _Shape(
        u=lambda z, a: a * z,
        shear_rate=lambda z, a: a * np.ones_like(z),
        stream_function=lambda z, a: (0.5 * a) * z * z,
        amplitudes={"shear_rate": 1.0, "depth_mean": 2.0, "surface": 1.0},
    ),
    "linear": _Shape(
        u=lambda z, a: a * (z - 0.5 * z * z),
        shear_rate=lambda z, a: a * (1.0 - z),
        stream_function=lambda z, a: a * (0.5 * z * z - z**3 / 6.0),
        amplitudes={"shear_rate": 1.0, "depth_mean": 3.0, "surface": 2.0},
    ),
    "bagnold": _Shape(
        u=lambda z, a: a * (1.0 - (1.0 - z) ** 1.5),
        shear_rate=lambda z, a: (1.5 * a) * np.sqrt(1.0 - z),
        stream_function=lambda z, a: a * (z + 0.4 * ((1.0 - z) ** 2.5 - 1.0)),
        amplitudes={"shear_rate": 2.0 / 3.0, "depth_mean": 5.0 / 3.0, "surface": 1.0},
    ),
    "shear_band": _Shape(
        u=lambda z, a: a * (0.5 * z * z - z**3 / 3.0),
        shear_rate=lambda z, a: a * (z * (1.0 - z)),
        stream_function=lambda z, a: a * (z**3 / 6.0 - z**4 / 12.0),
        amplitudes={"shear_rate": 1.0, "depth_mean": 12.0, "surface": 6.0},
    ),
}


def _basal_slip(alpha: float) -> _Shape:
    """Gray & Thornton's u = α + 2(1 - α)ζ (depth mean 1, u(1) = 2 - α)."""
    return _Shape(
        u=lambda z, a: a * (alpha + 2.0 * (1.0 - alpha) * z),
        shear_rate=lambda z, a: a * np.full_like(z, 2.0 * (1.0 - alpha)),
        stream_function=lambda z, a: a * (alpha * z + (1.0 - alpha) * z * z),
        amplitudes={"depth_mean": 1.0, "surface": 1.0 / (2.0 - alpha)},
    )


class VelocityProfile:
    """One named velocity u(ζ) in one normalisation, with its shear rate and stream function.

    Parameters
    ----------
    name
        One of :data:`VELOCITY_NAMES` (see the module's table).
    normalisation
        One of :data:`NORMALISATIONS`: ``"shear_rate"`` (u′ = g), ``"depth_mean"`` (ψ(1) = 1)
        or ``"surface"`` (u(1) = 1).
    slip
        The basal slip α in [0, 1] of ``"basal_slip"`` (u(0) = α times the depth mean); must be
        given for it and only for it.

    Raises
    ------
    ValueError
        An unknown name or normalisation (the message lists the known ones), a slip missing,
        out of [0, 1] or given to a name without one, or ``basal_slip`` normalised by its
        shear rate.

    Examples
    --------
    >>> linear = VelocityProfile("linear", normalisation="shear_rate")
    >>> float(linear.shear_rate(0.25)), round(linear.depth_mean, 12)  # u′ = 1 - ζ, ψ(1) = 1/3
    (0.75, 0.333333333333)
    >>> VelocityProfile("basal_slip", normalisation="depth_mean", slip=0.5).depth_mean
    1.0
    """

    __slots__ = ("_amplitude", "_name", "_normalisation", "_shape", "_slip")

    def __init__(self, name: str, *, normalisation: str, slip: float | None = None) -> None:
        self._name = _validate.choice("velocity", name, VELOCITY_NAMES)
        self._normalisation = _validate.choice("normalisation", normalisation, NORMALISATIONS)
        self._slip = _checked_slip(name, slip)
        self._shape = _SHAPES[name] if self._slip is None else _basal_slip(self._slip)
        if normalisation not in self._shape.amplitudes:
            raise ValueError(
                f"velocity {name!r} has no {normalisation!r} normalisation: its u′ = 2(1 - α) "
                f"is constant while u(0) = α; use one of {tuple(self._shape.amplitudes)}"
            )
        self._amplitude = self._shape.amplitudes[normalisation]

    @property
    def name(self) -> str:
        """The velocity's name."""
        return self._name

    @property
    def normalisation(self) -> str:
        """The normalisation its factor is fixed by."""
        return self._normalisation

    @property
    def slip(self) -> float | None:
        """The basal slip α of ``basal_slip``; None for every other name."""
        return self._slip

    def u(self, zeta: np.ndarray | float) -> np.ndarray:
        """The velocity u at heights ``zeta`` in [0, 1] (not checked: callers check heights)."""
        return self._shape.u(_heights(zeta), self._amplitude)

    def shear_rate(self, zeta: np.ndarray | float) -> np.ndarray:
        """The shear rate u′ = du/dζ at heights ``zeta`` in [0, 1]."""
        return self._shape.shear_rate(_heights(zeta), self._amplitude)

    def stream_function(self, zeta: np.ndarray | float) -> np.ndarray:
        """ψ(ζ) = ∫₀^ζ u dζ′ at heights ``zeta`` in [0, 1]: increasing, ψ(0) = 0."""
        return self._shape.stream_function(_heights(zeta), self._amplitude)

    @property
    def depth_mean(self) -> float:
        """ψ(1) = ∫₀¹ u dζ, the volume flux through the depth (1 when normalised by it)."""
        return float(self.stream_function(np.array(1.0)))

    def height_of(self, psi_hat: np.ndarray | float) -> np.ndarray:
        """The height ζ(ψ̂) below which the share ``psi_hat`` of the volume flux passes.

        The inverse of ψ̂(ζ) = ψ(ζ)/ψ(1), by bisection (ψ increases); ``psi_hat`` in [0, 1]
        (not checked: callers check shares). Plug flow, ψ̂ = ζ, returns ζ itself to the bit.
        """
        return _height_of(self, psi_hat)

    def __repr__(self) -> str:
        slip = "" if self._slip is None else f", slip={self._slip!r}"
        return f"VelocityProfile({self._name!r}, normalisation={self._normalisation!r}{slip})"


def _checked_slip(name: str, slip: object) -> float | None:
    """The slip α of ``basal_slip``, required there and refused for every other name."""
    if name == "basal_slip":
        if slip is None:
            raise ValueError(
                "velocity 'basal_slip' needs slip=α in [0, 1]: u = α + 2(1 - α)ζ "
                "(α = 1 plug flow, α = 0 simple shear)"
            )
        return _validate.fraction("slip", slip)
    if slip is not None:
        hint = (
            " ('linear' is the flow with the linear shear profile, u′ ∝ 1 - ζ; Gray & "
            "Thornton's linear profile with basal slip, u = α + 2(1 - α)ζ, is 'basal_slip')"
            if name == "linear"
            else ""
        )
        raise ValueError(
            f"slip applies only to velocity 'basal_slip'; velocity {name!r} has none{hint}"
        )
    return None


def _heights(zeta: np.ndarray | float) -> np.ndarray:
    # A float64 array passes through as it is, so the formulas see the caller's own values.
    return np.asarray(zeta, dtype=np.float64)


class TabulatedVelocity:
    """A user's velocity u(ζ) as its values at equally spaced heights, linear between them.

    The factor of u is the user's own (the ``"given"`` normalisation): u′ is the slope of
    each segment and ψ(ζ) = ∫₀^ζ u dζ′ is integrated exactly (trapezoids, and a partial
    one). A chute spec samples a callable into one so that the spec reproduces its run.

    Parameters
    ----------
    values
        u at ζ = j/(n - 1), j = 0..n-1 (n ≥ 2): finite, ≥ 0, positive somewhere.
    label
        What figures and reports call it (the callable's name).

    Raises
    ------
    ValueError
        Fewer than two values, a value not finite or negative, or u = 0 everywhere (no flux
        goes down the chute).
    """

    __slots__ = ("_label", "_psi_knots", "_values", "_zeta")

    #: What fixes this velocity's factor: the user's values as given.
    normalisation = "given"
    #: A tabulated velocity has no slip.
    slip = None

    def __init__(self, values: object, *, label: str = "callable") -> None:
        u = _validate.finite_array("velocity", values, ndim=1)
        if u.size < 2:
            raise ValueError(f"velocity: a table needs at least 2 values of u, got {u.size}")
        if np.any(u < 0.0):
            raise ValueError("velocity: u(zeta) must be >= 0 (the flow goes down the chute)")
        self._values = u.copy()
        self._zeta = np.linspace(0.0, 1.0, u.size)
        steps = np.diff(self._zeta) * 0.5 * (u[1:] + u[:-1])
        self._psi_knots = np.concatenate([[0.0], np.cumsum(steps)])
        if not self._psi_knots[-1] > 0.0:
            raise ValueError("velocity: u must be positive somewhere in [0, 1]")
        self._label = str(label)

    @classmethod
    def of(cls, velocity: Callable[[np.ndarray], np.ndarray], samples: int) -> TabulatedVelocity:
        """The table of the callable ``velocity`` at ``samples`` equally spaced heights."""
        zeta = np.linspace(0.0, 1.0, samples)
        values = np.broadcast_to(np.asarray(velocity(zeta), dtype=np.float64), zeta.shape)
        return cls(np.array(values), label=getattr(velocity, "__name__", "callable"))

    @property
    def name(self) -> str:
        """The label of the tabulated velocity."""
        return self._label

    @property
    def values(self) -> tuple[float, ...]:
        """u at the table's heights, as a spec keeps them."""
        return tuple(self._values.tolist())

    def u(self, zeta: np.ndarray | float) -> np.ndarray:
        """u at heights ``zeta``, linear between the table's heights."""
        return np.interp(_heights(zeta), self._zeta, self._values)

    def shear_rate(self, zeta: np.ndarray | float) -> np.ndarray:
        """u′: the slope of the segment holding each height (the upper one at a knot)."""
        segment = self._segment(_heights(zeta))
        slopes = np.diff(self._values) / np.diff(self._zeta)
        return slopes[segment]

    def stream_function(self, zeta: np.ndarray | float) -> np.ndarray:
        """ψ(ζ) = ∫₀^ζ u dζ′, exact for the piecewise linear u."""
        z = _heights(zeta)
        segment = self._segment(z)
        start = self._zeta[segment]
        part = z - start
        slope = (self._values[segment + 1] - self._values[segment]) / np.diff(self._zeta)[segment]
        return self._psi_knots[segment] + part * (self._values[segment] + 0.5 * slope * part)

    @property
    def depth_mean(self) -> float:
        """ψ(1) = ∫₀¹ u dζ."""
        return float(self._psi_knots[-1])

    def height_of(self, psi_hat: np.ndarray | float) -> np.ndarray:
        """The height ζ(ψ̂) below which the share ``psi_hat`` of the volume flux passes."""
        return _height_of(self, psi_hat)

    def _segment(self, zeta: np.ndarray) -> np.ndarray:
        last = self._values.size - 2
        return np.clip(np.searchsorted(self._zeta, zeta, side="right") - 1, 0, last)

    def __repr__(self) -> str:
        return f"TabulatedVelocity({self._label!r}, {self._values.size} values)"


def _height_of(
    profile: VelocityProfile | TabulatedVelocity, psi_hat: np.ndarray | float
) -> np.ndarray:
    """ζ(ψ̂) of ``profile`` (ψ̂ = ψ/ψ(1)); ζ = ψ̂ exactly for plug flow."""
    shares = _heights(psi_hat)
    if profile.name == "plug":
        return shares.copy()
    total = profile.depth_mean
    return bisect_increasing(lambda z: profile.stream_function(z) / total, shares)
