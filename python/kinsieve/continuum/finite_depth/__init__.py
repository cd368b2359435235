"""The ensemble mean of an automaton of finite depth N: the exact-current continuum plus its
leading finite-N corrections, each derived from the rule (nothing is fitted to automaton runs).

:func:`kinsieve.continuum.solve` with ``closure="automaton", height=N`` uses it. One module per
job: ``stationary`` (the rule's χ, D, J'', Γ), ``meixner`` and ``step_law`` (the exact law of a
step), ``sharp`` (the N → ∞ flow and the feet of its characteristics), ``fans`` (the excess
current of a fan), ``shocks`` (shock wandering and a shock's Gaussian average),
``segregation`` (the shocks onto pure layers, column by column, so that a column ends as an
exact step), ``noise`` (the start's noise carried by the flow), ``balanced`` (the balanced
start), ``evolution`` (:func:`evolve`, which takes each start to its model) and
``remixing`` (the shocks' wandering in the remixing rule's continuum, which
:func:`kinsieve.continuum.solve` adds with ``remix`` and ``height``). The theory,
its derivations and references, what it leaves out and how close it comes to the automaton
are the documentation's explanation page "Finite depth" (``docs/explanation/finite-depth.md``).
"""

from .evolution import evolve
from .fans import step_excess
from .shocks import shock_spread
from .stationary import (
    canonical_current_gain,
    current_curvature,
    kpz_gamma,
    lone_particle_diffusivity,
    pair_compressibility,
)
from .step_law import column_step_mean, step_mean_crossed

__all__ = [
    "canonical_current_gain",
    "column_step_mean",
    "current_curvature",
    "evolve",
    "kpz_gamma",
    "lone_particle_diffusivity",
    "pair_compressibility",
    "shock_spread",
    "step_excess",
    "step_mean_crossed",
]
