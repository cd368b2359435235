"""Closed-form solutions of the continuum equation and exact results of the automaton.

Usable as oracles for the solvers and on their own. Every name is re-exported here
(``kinsieve.exact.homogeneous``, ``kinsieve.exact.remix_stationary`` and so on); the modules
below each own one family:

* :mod:`kinsieve.exact.binary`: two sizes under a constant profile: the homogeneous and
  layered starts, their shocks and gate times, the mean-field and automaton fluxes.
* :mod:`kinsieve.exact.chute`: Gray & Thornton's steady chute solutions for every named
  velocity of :mod:`kinsieve.velocity` (plug, basal slip, simple shear, Bagnold and more).
* :mod:`kinsieve.exact.remix`: the remixing automaton's exact long-time state at any height.
* :mod:`kinsieve.exact.remix_continuum`: the remixing continuum's diffusion and Péclet number
  derived from the rule, and Gray & Chugunov's steady profile and travelling wave.
* :mod:`kinsieve.exact.mixture`: the multi-component flux of the rule and the ternary shock
  solution.

All times are the model's τ = k t / (2N) with t in half-steps, heights ζ in [0, 1].
"""

from .binary import (
    CLOSURES,
    current_law,
    flux,
    gate_time,
    homogeneous,
    homogeneous_mass,
    homogeneous_segregation,
    homogeneous_shocks,
    layered,
    layered_completion,
    layered_mass,
    layered_shocks,
    tasep_current,
    triple_point,
)
from .chute import GT_VELOCITIES, gray_thornton, gray_thornton_shocks, stream_function
from .mixture import TernaryShocks, mixture_flux, ternary, ternary_shocks
from .remix import canonical_occupation, remix_stationary
from .remix_continuum import (
    gray_chugunov,
    gray_chugunov_mass,
    gray_chugunov_wave,
    gray_chugunov_wave_speed,
    peclet,
    remix_current,
    remix_diffusivity,
    remix_rule_diffusivity,
)

__all__ = [
    "CLOSURES",
    "GT_VELOCITIES",
    "TernaryShocks",
    "canonical_occupation",
    "current_law",
    "flux",
    "gate_time",
    "gray_chugunov",
    "gray_chugunov_mass",
    "gray_chugunov_wave",
    "gray_chugunov_wave_speed",
    "gray_thornton",
    "gray_thornton_shocks",
    "homogeneous",
    "homogeneous_mass",
    "homogeneous_segregation",
    "homogeneous_shocks",
    "layered",
    "layered_completion",
    "layered_mass",
    "layered_shocks",
    "mixture_flux",
    "peclet",
    "remix_current",
    "remix_diffusivity",
    "remix_rule_diffusivity",
    "remix_stationary",
    "stream_function",
    "tasep_current",
    "ternary",
    "ternary_shocks",
    "triple_point",
]
