"""The :class:`ChuteSpec`: every input of a steady chute flow, in one frozen, hashable value.

A steady chute with inflow at x = 0, velocity u(z) and percolation velocity S(z) obeys
``u ∂φ/∂x = ∂/∂z [S φ(1 − φ)]``. With the stream function ψ(z) = ∫₀^z u dz′ and its share
ψ̂ = ψ/ψ(1) this is ``∂φ/∂x = ψ(1)⁻¹ ∂/∂ψ̂ [S(z(ψ̂)) φ(1 − φ)]``: the Lagrangian column problem
with τ → x and ζ → ψ̂. So the chute is the automaton on rows of equal volume flux (row i
holds the shares ψ̂ in [i/N, (i + 1)/N] and lies at z(ψ̂ᵢ), ψ̂ᵢ = (i + ½)/N), with the bond
probability at ψ̂ set by S(z(ψ̂)), each half-step one slice of downslope distance.

With bond probabilities p = c S (c a constant of the law, below), a half-step is the slice

    Δx = c ψ(1) / (2N),      so x = τ c ψ(1) / k      (τ = k t / (2N), t in half-steps).

Laws
----
``"shear"``
    The thesis's law S = k u′ (its "final theory" ``u φ_τ = ∂_ζ(k u′ φ(1 − φ))``): p = k u′
    and c = 1. The map does not depend on u's factor (u and S scale together), so each
    velocity takes the factor of the automaton's f = k g: a velocity named after a shear
    profile has u′ = g (the ``"shear_rate"`` normalisation of :mod:`kinsieve.velocity`),
    ``"basal_slip"`` has depth mean 1 (u′ = 2(1 − α)) and a user's u is taken as given.
    Plug flow (u′ = 0) does not segregate.
``"constant"``
    Gray & Thornton's constant S = S_r with every velocity at depth-mean 1 (a user's u is
    divided by its depth mean): p = k on every bond and c = k/S_r, so x = τ/S_r and every
    profile segregates fully at S_r x = 1 in mean field (:func:`kinsieve.exact.gray_thornton`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _core, _spec, _validate
from ..continuum import CLOSURES, SolveSpec
from ..errors import parameter_error
from ..gates.spec import replica_seeds
from ..profiles import DEFAULT_K
from ..spec import INIT_NAMES, PHI0_DEFAULT, RunSpec
from ..timescale import steps_of_tau
from ..velocity import PROFILE_VELOCITIES, VELOCITY_NAMES, TabulatedVelocity, VelocityProfile

#: The percolation laws S(z) of a chute (see the module's notes).
LAWS: tuple[str, ...] = ("shear", "constant")
#: Heights at which a callable velocity is sampled into the spec (ζ = j/(n − 1)).
VELOCITY_SAMPLES = 1025
#: Records of the map down the chute when ``record_every`` is not given (about this many).
CHUTE_RECORDS = 200
#: Gray & Thornton's segregation number where the constant law names none.
DEFAULT_SR = 1.0

ChuteVelocity = VelocityProfile | TabulatedVelocity


@dataclass(frozen=True)
class ChuteSpec:
    """Every input of a steady chute flow (see :func:`kinsieve.chute`).

    Validated and normalised when made (``dataclasses.replace`` validates too): a callable
    ``velocity`` becomes its values at :data:`VELOCITY_SAMPLES` heights, ``sr`` is filled in
    under the constant law, and the automaton's spec of replica 0 is made once, which checks
    the bond probabilities in the core.

    Attributes
    ----------
    velocity : str or tuple of float
        One of :data:`kinsieve.velocity.VELOCITY_NAMES`, or u sampled at ζ = j/(n − 1) (a
        callable u(ζ) is sampled so). Its normalisation is the law's (module notes).
    law : str
        ``"shear"`` (S = k u′) or ``"constant"`` (S = S_r).
    k : float
        Frequency scale in (0, 1]: the bond probability is k u′ (shear) or k (constant).
    sr : float or None
        Gray & Thornton's segregation number S_r > 0 of the constant law (None: 1); must be
        None under the shear law.
    phi0 : float or None
        Share of the inflow's volume flux that is small (None: 0.5).
    length : float
        Chute length in x, > 0 (units of the law: see the module's notes).
    height, columns : int
        Rows N (of equal volume flux) and columns of the automaton.
    seed : int or None
        Seed of replica 0 (None draws one; ``result.spec`` records it).
    init : str
        The inflow: ``"balanced"`` (homogeneous, φ0 everywhere) or ``"layered"`` (small on
        top, carrying the share φ0 of the flux).
    slip : float or None
        Basal slip α in [0, 1] of ``"basal_slip"`` (only there).
    replicas : int
        Independent automaton runs (seeds as :func:`kinsieve.gates.spec.replica_seeds`);
        ≥ 2 gives standard errors.
    cells : int
        Cells of the continuum, equal in ψ̂.
    closure : str
        The continuum's flux: ``"automaton"`` (the exact current J(φ; p)) or ``"mean_field"``.
    record_every : int or None
        Half-steps between records of the map; None gives about :data:`CHUTE_RECORDS`.
    """

    velocity: str | tuple[float, ...] = "simple"
    law: str = "shear"
    k: float = DEFAULT_K
    sr: float | None = None
    phi0: float | None = None
    length: float = 1.0
    height: int = 200
    columns: int = 1024
    seed: int | None = None
    init: str = "balanced"
    slip: float | None = None
    replicas: int = 4
    cells: int = 400
    closure: str = "automaton"
    record_every: int | None = None

    def __post_init__(self) -> None:
        law = _validate.choice("law", self.law, LAWS)
        normal = {
            "velocity": _velocity_field(self.velocity),
            "law": law,
            "k": _validate.fraction("k", self.k, open_low=True),
            "sr": _segregation_number(law, self.sr),
            "phi0": None if self.phi0 is None else _validate.fraction("phi0", self.phi0),
            "length": _validate.positive("length", self.length),
            "height": _validate.size("height", self.height, minimum=2),
            "columns": _validate.size("columns", self.columns, minimum=1),
            "seed": None if self.seed is None else _validate.seed(self.seed),
            "init": _validate.choice("init", self.init, INIT_NAMES),
            "slip": self.slip,
            "replicas": _validate.size("replicas", self.replicas, minimum=1),
            "cells": _validate.size("cells", self.cells, minimum=2),
            "closure": _validate.choice("closure", self.closure, CLOSURES),
            "record_every": _record_every(self.record_every),
        }
        for name, value in normal.items():
            object.__setattr__(self, name, value)
        profile = _velocity_profile(self.velocity, law, self.slip)
        object.__setattr__(self, "slip", profile.slip)
        self.__dict__["_profile"] = profile
        self.__dict__["_probabilities"] = self._checked_probabilities()

    # --- the mapping onto the column ---------------------------------------------------------

    @property
    def profile(self) -> ChuteVelocity:
        """The velocity in this law's normalisation (u, u′, ψ and ζ(ψ̂))."""
        return self.__dict__["_profile"]  # type: ignore[no-any-return]

    def small_fraction(self) -> float:
        """Share of the inflow's flux that is small: ``phi0``, or 0.5 when not given."""
        return PHI0_DEFAULT if self.phi0 is None else self.phi0

    def percolation(self, zeta: np.ndarray) -> np.ndarray:
        """S(ζ) at heights ``zeta``: k u′ under the shear law, S_r under the constant law."""
        if self.law == "shear":
            return self.k * np.clip(self.profile.shear_rate(zeta), 0.0, None)
        return np.full(np.shape(zeta), self.segregation_number())

    def segregation_number(self) -> float:
        """S_r of the constant law (None under the shear law is refused here)."""
        if self.sr is None:
            raise ValueError("the shear law has no segregation number S_r")
        return self.sr

    def bond_scale(self) -> float:
        """c of p = c S: 1 under the shear law, k/S_r under the constant law."""
        return 1.0 if self.law == "shear" else self.k / self.segregation_number()

    def distance_per_tau(self) -> float:
        """dx/dτ = c ψ(1)/k: the downslope distance of one unit of the column's τ."""
        return self.bond_scale() * self.profile.depth_mean / self.k

    def probabilities_at(self, psi_hat: np.ndarray) -> np.ndarray:
        """The bond probability p = c S(z(ψ̂)) at flux shares ``psi_hat``."""
        if self.law == "constant":  # exactly k, so the chute is the constant-f automaton
            return np.full(np.shape(psi_hat), self.k)
        return self.bond_scale() * self.percolation(self.profile.height_of(psi_hat))

    def bond_probabilities(self) -> np.ndarray:
        """The automaton's bond probabilities at the core's bond heights ψ̂ = (i + 1)/N."""
        return np.array(self.__dict__["_probabilities"])

    def row_heights(self) -> np.ndarray:
        """z of each row: z(ψ̂ᵢ), ψ̂ᵢ = (i + ½)/N."""
        return self.profile.height_of((np.arange(self.height) + 0.5) / self.height)

    def steps(self) -> int:
        """Half-steps of the run: the chute's length over Δx = c ψ(1)/(2N), at least 1."""
        steps = steps_of_tau(self.length / self.distance_per_tau(), self.k, self.height)
        if not steps < _core.MAX_STEPS:
            raise parameter_error(
                "length", f"length {self.length:g} needs {steps:.3g} half-steps; shorten it"
            )
        return max(1, round(steps))

    def record_interval(self) -> int:
        """Half-steps between records: ``record_every`` or about :data:`CHUTE_RECORDS`."""
        if self.record_every is not None:
            return self.record_every
        return max(1, self.steps() // CHUTE_RECORDS)

    def run_spec(self, seed: int | None) -> RunSpec:
        """The automaton's spec of one replica seeded ``seed``."""
        return RunSpec(
            height=self.height,
            columns=self.columns,
            phi0=self.phi0,
            profile=tuple(self.__dict__["_probabilities"]),
            k=self.k,
            init=self.init,
            seed=seed,
            steps=self.steps(),
            record_every=self.record_interval(),
        )

    def replica_seeds(self) -> tuple[int, ...]:
        """The seed of each replica; needs ``seed`` filled in."""
        if self.seed is None:
            raise ValueError("replica seeds need a seed: fill it in first (concrete())")
        return replica_seeds(self.seed, self.replicas)

    def solve_spec(self, x: np.ndarray) -> SolveSpec:
        """The continuum's spec: the column in ψ̂ on ``cells`` cells, output at distances x."""
        interfaces = np.arange(1, self.cells, dtype=np.float64) / self.cells
        return SolveSpec(
            phi0=self.small_fraction(),
            profile=tuple(self.probabilities_at(interfaces).tolist()),
            k=self.k,
            cells=self.cells,
            closure=self.closure,
            init=self.init,
            tau=tuple((np.asarray(x) / self.distance_per_tau()).tolist()),
        )

    def concrete(self) -> ChuteSpec:
        """This spec with its seed drawn (if None)."""
        if self.seed is not None:
            return self
        return dataclasses.replace(self, seed=_validate.seed(None))

    def _checked_probabilities(self) -> tuple[float, ...]:
        """The bond probabilities, checked by the core's run spec once (its error reworded
        to name the chute's parameters)."""
        psi_hat = np.asarray(_core.bond_heights(self.height, False))
        p = self.probabilities_at(psi_hat)
        try:
            _core.RunSpec(
                self.height,
                1,
                np.ascontiguousarray(p),
                init="balanced",
                phi0=0.5,
                fractions=None,
                sieve=None,
                remix=0.0,
                seed=0,
                seed_compat=False,
            )
        except ValueError as err:
            raise parameter_error(
                "k", f"the bond probabilities c S(z(ψ̂)) of law {self.law!r}: {err}; lower k"
            ) from None
        return tuple(p.tolist())

    # --- as data ------------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """The spec as JSON-able data (:meth:`from_dict` is its exact inverse)."""
        return _spec.to_dict(self)

    @classmethod
    def from_dict(cls, data: object) -> ChuteSpec:
        """The spec :meth:`to_dict` gave ``data``; unknown or missing keys are a ValueError."""
        return _spec.from_dict(cls, data)

    def __repr__(self) -> str:
        parts = []
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            shown = f"<{len(value)} values>" if isinstance(value, tuple) else repr(value)
            parts.append(f"{field.name}={shown}")
        return f"ChuteSpec({', '.join(parts)})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (ChuteSpec, tuple(getattr(self, f.name) for f in dataclasses.fields(self)))


def _velocity_field(velocity: object) -> str | tuple[float, ...]:
    """A velocity name (checked), or u sampled at :data:`VELOCITY_SAMPLES` heights."""
    if isinstance(velocity, str):
        return _validate.choice("velocity", velocity, VELOCITY_NAMES)
    if callable(velocity):
        return TabulatedVelocity.of(velocity, VELOCITY_SAMPLES).values  # type: ignore[arg-type]
    return TabulatedVelocity(velocity).values


def _velocity_profile(velocity: str | tuple[float, ...], law: str, slip: object) -> ChuteVelocity:
    """The velocity in the law's normalisation (see the module's notes)."""
    if not isinstance(velocity, str):
        if slip is not None:
            raise ValueError("slip applies only to velocity 'basal_slip'")
        table = TabulatedVelocity(velocity)
        if law == "shear":
            if np.any(np.diff(velocity) < 0.0):
                raise ValueError(
                    "velocity: under the shear law u must not decrease with height "
                    "(the bond probability k u′ cannot be negative)"
                )
            return table
        return TabulatedVelocity(np.array(velocity) / table.depth_mean)
    normalisation = (
        "shear_rate" if law == "shear" and velocity in PROFILE_VELOCITIES else "depth_mean"
    )
    return VelocityProfile(velocity, normalisation=normalisation, slip=slip)  # type: ignore[arg-type]


def _segregation_number(law: str, sr: object) -> float | None:
    """S_r of the constant law (1 when not given); refused under the shear law."""
    if law == "shear":
        if sr is not None:
            raise ValueError("sr is the constant law's S_r; the shear law's S is k u′: drop sr")
        return None
    return DEFAULT_SR if sr is None else _validate.positive("sr", sr)


def _record_every(value: object) -> int | None:
    return None if value is None else _validate.integer("record_every", value, minimum=1)
