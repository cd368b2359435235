"""The driver: the ensemble mean of a column of N rows, each start taken to its model.

:func:`solve` (called by :func:`kinsieve.continuum.solve` for ``closure="automaton",
height=N``) sends a step at constant f to its exact law (item 0 of
:mod:`kinsieve.continuum.finite_depth`), a balanced start to the carried noise and the shocks'
wandering (items 1 and 3), and any other deterministic start to the sharp flow shifted by the
excess of its fans (item 2), as does a step whose exact law is out of reach.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING

import numpy as np

from ... import _validate
from ..._arrays import readonly
from ...profiles import Profile
from ..grid import _output_times
from .balanced import _random_start_on_rows
from .fans import _sharp_start
from .sharp import _grid_at_start, _Setup
from .step_law import _exact_step, _step_small_count

if TYPE_CHECKING:
    from ..results import Solution


def evolve(
    phi0: float,
    profile: Profile | None,
    k: float,
    cells: int,
    tau: np.ndarray | float | None,
    scheme: str,
    init: str | np.ndarray,
    cfl: float | None,
    height: int,
) -> Solution:
    """The ensemble-mean profile of an automaton with ``height`` rows (see the notes of
    :mod:`kinsieve.continuum.finite_depth`).

    Called by :func:`kinsieve.continuum.solve` for ``closure="automaton"`` with a ``height``;
    the other parameters mean what they mean there (no velocity).

    Returns
    -------
    kinsieve.continuum.Solution
        ``phi`` holds the predicted ensemble mean at each τ.
    """
    height = _validate.integer("height", height, minimum=2)
    began = time.perf_counter()
    base = _grid_at_start(phi0, profile, k, cells, scheme, init, cfl)
    times = _output_times(tau, profile)
    f = np.asarray(base.frequencies)
    start = np.array(base.phi[0])
    setup = _Setup(f, k, cells, scheme, cfl)
    small = _step_small_count(start, f, height)
    if base.init == "balanced":
        out = _random_start_on_rows(setup, start, base, profile, times, height)
    else:
        try:
            if small is None:
                raise OverflowError("not a step of constant f")
            out = _exact_step(small, float(f[0]), k, cells, times, height)
        except OverflowError:
            out = _sharp_start(setup, start, times, height)
    return dataclasses.replace(
        base,
        phi=readonly(out),
        tau=readonly(times),
        elapsed=time.perf_counter() - began,
    )
