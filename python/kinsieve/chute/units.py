"""A chute in physical units: depth, grain diameter, surface velocity and length, and back.

A chute of depth H carrying grains of diameter d at surface velocity u_s over a length X is,
in the units of :class:`~kinsieve.chute.ChuteSpec` (heights z = Z/H, distances x = X′/X so
that the chute ends at x = 1, velocities in any scale U):

=========================== ======================================= ====================
physical                    chute spec                              equation
=========================== ======================================= ====================
depth H, grain d            ``height`` N (rows one grain thick)     N = round(H/d)
surface velocity u_s        depth-mean velocity ū                   ū = u_s ψ(1)/u(1)
segregation velocity q      ``sr`` (constant law)                   S_r = q X/(H ū)
q(Z) = κ d ∂u/∂Z            ``k`` (shear law)                       k = κ d X/H²
length X                    ``length`` = 1                          x = X′/X
(half-steps)                steps per metre                         steps/X
=========================== ======================================= ====================

ψ(1)/u(1) is the velocity's depth mean over its surface value (the ``"surface"``
normalisation of :mod:`kinsieve.velocity`): 1 for plug flow, ½ for simple shear, 3/5 for
Bagnold, 1/(2 − α) for basal slip α. Under the constant law a grain layer segregates in the
time H/q, in which the flow travels ū H/q: full segregation (mean field) at X′ = X/S_r. Under
the shear law the segregation velocity is proportional to the shear rate and the grain size,
q = κ d ∂u/∂Z (κ dimensionless); S = q X/(H U) = k u′ with u′ in the velocity scale U, which
cancels. Each conversion has its inverse here, so a spec turns back into physical values.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .. import _validate
from ..errors import parameter_error
from ..velocity import VelocityProfile
from .spec import ChuteSpec


@dataclass(frozen=True)
class ChuteUnits:
    """The physical frame of a chute: its depth, grains, surface velocity and length (SI).

    Parameters
    ----------
    depth : float
        Flow depth H in metres, > 0.
    grain : float
        Grain diameter d in metres, > 0 and at most H/2 (at least two rows).
    surface_velocity : float
        Velocity at the free surface u_s in m/s, > 0.
    length : float
        Chute length X in metres, > 0: the spec's x = 1.

    Examples
    --------
    >>> units = ChuteUnits(depth=0.02, grain=0.0001, surface_velocity=1.0, length=2.0)
    >>> units.height
    200
    >>> round(units.sr(0.005, velocity="bagnold"), 6)  # S_r = q X/(H ū), ū = 3/5 m/s
    0.833333
    """

    depth: float
    grain: float
    surface_velocity: float
    length: float

    def __post_init__(self) -> None:
        for name in ("depth", "grain", "surface_velocity", "length"):
            object.__setattr__(self, name, _validate.positive(name, getattr(self, name)))
        if self.depth / self.grain < 2.0:
            raise parameter_error(
                "grain",
                f"grain {self.grain:g} m leaves fewer than 2 rows in depth {self.depth:g} m; "
                "give a grain at most half the depth",
            )

    @property
    def height(self) -> int:
        """N = round(H/d): rows one grain thick."""
        return round(self.depth / self.grain)

    def grain_of(self, height: int) -> float:
        """d = H/N: the grain diameter of a chute of ``height`` rows."""
        return self.depth / _validate.size("height", height, minimum=2)

    def mean_velocity(self, velocity: str, *, slip: float | None = None) -> float:
        """ū = u_s ψ(1)/u(1) in m/s: the depth-mean velocity of the named profile."""
        ratio = VelocityProfile(velocity, normalisation="surface", slip=slip).depth_mean
        return self.surface_velocity * ratio

    def sr(self, segregation_velocity: float, velocity: str, *, slip: float | None = None) -> float:
        """S_r = q X/(H ū) of a segregation velocity q in m/s (the constant law)."""
        q = _validate.positive("segregation_velocity", segregation_velocity)
        return q * self.length / (self.depth * self.mean_velocity(velocity, slip=slip))

    def segregation_velocity(self, sr: float, velocity: str, *, slip: float | None = None) -> float:
        """q = S_r H ū/X in m/s: the inverse of :meth:`sr`."""
        sr = _validate.positive("sr", sr)
        return sr * self.depth * self.mean_velocity(velocity, slip=slip) / self.length

    def k(self, kappa: float) -> float:
        """k = κ d X/H² of the shear law q = κ d ∂u/∂Z (κ dimensionless)."""
        kappa = _validate.positive("kappa", kappa)
        return kappa * self.grain * self.length / self.depth**2

    def kappa(self, k: float) -> float:
        """κ = k H²/(d X): the inverse of :meth:`k`."""
        k = _validate.positive("k", k)
        return k * self.depth**2 / (self.grain * self.length)

    def metres(self, x: float) -> float:
        """X′ = x X: a spec's distance in metres."""
        return x * self.length

    def spec(
        self,
        velocity: str,
        *,
        law: str,
        segregation_velocity: float | None = None,
        kappa: float | None = None,
        slip: float | None = None,
        **fields: Any,
    ) -> ChuteSpec:
        """The :class:`ChuteSpec` of this chute: ``height`` N, ``length`` 1, and ``sr`` from
        ``segregation_velocity`` (constant law) or ``k`` from ``kappa`` (shear law); other
        fields (``phi0``, ``columns``, ``seed``, and ``k`` under the constant law) pass on."""
        if law == "constant":
            if segregation_velocity is None or kappa is not None:
                raise ValueError("the constant law takes segregation_velocity= (m/s), not kappa")
            fields["sr"] = self.sr(segregation_velocity, velocity, slip=slip)
        elif law == "shear":
            if kappa is None or segregation_velocity is not None:
                raise ValueError("the shear law takes kappa= (q = κ d ∂u/∂Z), not a velocity")
            fields["k"] = self.k(kappa)
        return ChuteSpec(
            velocity=velocity, law=law, slip=slip, height=self.height, length=1.0, **fields
        )

    def steps_per_metre(self, spec: ChuteSpec) -> float:
        """Half-steps of ``spec``'s automaton per metre of this chute."""
        return spec.steps() / self.metres(spec.length)
