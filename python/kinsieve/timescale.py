"""τ ↔ steps: the package's one owner of its time scale.

The automaton's clock is the step (a half-step of the checkerboard: one bond sublattice per
column); the continuum's is τ = k t / (2N), the thesis's t / t_c with t_c = 2N / k, where N is
the automaton's ``height`` (rows per column) and k its frequency scale. Every conversion
between the two goes through these functions, so that a result in τ and one in steps agree to
the bit wherever they meet.
"""

from __future__ import annotations

from typing import TypeVar

import numpy as np

#: A number or an array of them.
Times = TypeVar("Times", float, np.ndarray)


def tau_of_steps(steps: Times, k: float, height: int) -> Times:
    """τ = k t / (2 height) of ``steps`` steps (a number or an array)."""
    return k * steps / (2.0 * height)


def steps_of_tau(tau: Times, k: float, height: int) -> Times:
    """Steps t = τ · 2 height / k of ``tau`` (a number or an array; not rounded)."""
    return tau * 2.0 * height / k
