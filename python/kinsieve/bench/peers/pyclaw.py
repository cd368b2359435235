"""PyClaw (Clawpack) as a peer of the continuum solvers in ``kinsieve bench``.

The mean-field equation ``∂φ/∂τ = ∂/∂ζ (g φ(1-φ))`` is, in x = 1 - ζ, the variable-coefficient
traffic equation ``q_t + (u q(1-q))_x = 0`` with u(x) = g(1 - x), which Clawpack's ``traffic_vc``
Riemann solver handles (u in each cell's aux). The walls need no flux: the ghost cells copy the
interior state and carry u = 0, so every Riemann problem at a wall has zero flux and no wave.

Clawpack is optional (the ``peers`` extra, which compiles Fortran: it needs
``apt-get install gfortran`` first); :func:`missing` says why it cannot run and
:data:`INSTALL` how to add it.
"""

from __future__ import annotations

import contextlib
import logging
import sys
import tempfile
import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np

from ..._extras import install_hint
from ...profiles import shape_values
from ..measurement import Measurement, SolverBench

#: The peer's methods (rows of ``speed_vs_error.csv``), each with its solver settings.
PYCLAW_METHODS = ("pyclaw_classic1", "pyclaw_classic2_mc", "pyclaw_sharpclaw")

#: How to install the peer, for the report's skip note.
INSTALL = f"apt-get install gfortran, then {install_hint('peers')} (clawpack)"


def missing() -> str | None:
    """Why PyClaw cannot run here (``None`` when it can)."""
    try:
        _clawpack()
    except ImportError as error:
        return f"clawpack is not installed ({error})"
    return None


def _clawpack() -> tuple[Any, Any]:
    """PyClaw and its Riemann solvers.

    PyClaw's first import configures logging: a ``pyclaw.log`` in the working folder (made in
    a scratch folder instead, so that a bench leaves nothing beside its report), handlers on
    the root logger (removed again: the process's logging is not PyClaw's) and a syslog
    socket it never uses (its ResourceWarning silenced).
    """
    if "clawpack.pyclaw" in sys.modules:
        from clawpack import pyclaw, riemann

        return pyclaw, riemann
    root = logging.getLogger()
    handlers, level = list(root.handlers), root.level
    with (
        tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as scratch,
        contextlib.chdir(scratch),
        warnings.catch_warnings(),
    ):
        warnings.simplefilter("ignore", ResourceWarning)
        try:
            from clawpack import pyclaw, riemann
        finally:
            root.handlers[:] = handlers
            root.setLevel(level)
    return pyclaw, riemann


def final_profile(method: str, cells: int, profile: str, phi0: float, tau: float) -> np.ndarray:
    """φ at ``tau`` on ``cells`` equal cells of ζ in [0, 1] (bottom first), solved by PyClaw.

    Parameters
    ----------
    method
        One of :data:`PYCLAW_METHODS`.
    cells
        Number of cells.
    profile
        A named shape g (:data:`kinsieve.profiles` names).
    phi0
        Uniform starting concentration.
    tau
        Final time.
    """
    claw = _controller(_solver(method), cells, profile, phi0, tau)
    claw.run()
    q = claw.frames[-1].q[0]
    return np.ascontiguousarray(q[::-1])  # x = 1 - ζ: PyClaw's first cell is the top


def _solver(method: str) -> Any:
    pyclaw, riemann = _clawpack()

    if method == "pyclaw_sharpclaw":
        solver = pyclaw.SharpClawSolver1D(riemann.traffic_vc_1D)
    else:
        solver = pyclaw.ClawSolver1D(riemann.traffic_vc_1D)
        if method == "pyclaw_classic1":
            solver.order = 1
        elif method == "pyclaw_classic2_mc":
            solver.order = 2
            solver.limiters = pyclaw.limiters.tvd.MC
        else:
            raise ValueError(f"method must be one of {PYCLAW_METHODS}; got {method!r}")
    solver.bc_lower[0] = solver.bc_upper[0] = pyclaw.BC.extrap
    solver.aux_bc_lower[0] = solver.aux_bc_upper[0] = pyclaw.BC.custom
    solver.user_aux_bc_lower = solver.user_aux_bc_upper = _still_beyond_the_walls
    return solver


def _still_beyond_the_walls(
    state: Any, dim: Any, t: float, qbc: np.ndarray, auxbc: np.ndarray, num_ghost: int
) -> None:
    """u = 0 in every ghost cell (both walls: the upper call sees the same array)."""
    auxbc[:, :num_ghost] = 0.0
    auxbc[:, -num_ghost:] = 0.0


def _controller(solver: Any, cells: int, profile: str, phi0: float, tau: float) -> Any:
    pyclaw, _ = _clawpack()

    x = pyclaw.Dimension(0.0, 1.0, cells, name="x")
    domain = pyclaw.Domain([x])
    state = pyclaw.State(domain, num_eqn=1, num_aux=1)
    state.aux[0, :] = shape_values(profile, 1.0 - x.centers)
    state.q[0, :] = phi0
    solver.dt_initial = 0.5 / cells  # wave speeds are at most max|u| ≤ 1
    claw = pyclaw.Controller()
    claw.solution = pyclaw.Solution(state, domain)
    claw.solver = solver
    claw.tfinal = tau
    claw.num_output_times = 1
    claw.output_format = None
    claw.keep_copy = True
    claw.verbosity = 0
    return claw


def rows(bench: SolverBench) -> Iterator[Measurement]:
    """PyClaw's rows for one scene, at the cells of our schemes, timed and measured like them
    (:meth:`kinsieve.bench.SceneBench.solver_rows`)."""
    yield from bench.solver_rows(PYCLAW_METHODS)
