"""Former home of the remixing and mixture closed forms, kept so that old imports still work.

The code now lives in the :mod:`kinsieve.exact` package: :mod:`kinsieve.exact.remix` (the
remixing automaton's exact state), :mod:`kinsieve.exact.remix_continuum` (its diffusion, Péclet
number and Gray & Chugunov's closed forms) and :mod:`kinsieve.exact.mixture` (the
multi-component flux and the ternary shocks). Import the names from :mod:`kinsieve.exact`.
"""

from .exact.mixture import TernaryShocks, mixture_flux, ternary, ternary_shocks
from .exact.remix import canonical_occupation, remix_stationary
from .exact.remix_continuum import (
    gray_chugunov,
    gray_chugunov_mass,
    gray_chugunov_wave,
    gray_chugunov_wave_speed,
    peclet,
    remix_diffusivity,
)

__all__ = [
    "TernaryShocks",
    "canonical_occupation",
    "gray_chugunov",
    "gray_chugunov_mass",
    "gray_chugunov_wave",
    "gray_chugunov_wave_speed",
    "mixture_flux",
    "peclet",
    "remix_diffusivity",
    "remix_stationary",
    "ternary",
    "ternary_shocks",
]
