"""90% gate timings (thesis Fig. 4.12): how fast a contaminant layer gets past a height d.

A contaminant layer starts pure at one wall: ``species="large"`` puts a fraction ``contaminant``
of the rows at the bottom as pure large under pure small, ``species="small"`` puts pure small on
top of pure large. A large particle is past gate d when its row centre is above d, a small one
when it is below d. The gate time is the first step at which a fraction ``passed`` of the
contaminant is past the gate, counted over all columns.

The automaton counts crossings from the swap flux inside the Rust run (no stored history) and
stops as soon as every gate that can be passed has been, or when nothing can move any more.
The continuum gives the same observable from the integrated profiles, interpolated in τ; one
:class:`kinsieve.continuum.Solver` per grid walks the whole study.

The package's parts: :mod:`.spec` (:class:`GateSpec`, every input of a study),
:mod:`.result` (:class:`GateResult`), :mod:`.automaton` and :mod:`.continuum` (the two
drivers, one replica each), :mod:`.replicas` (a study of several automaton replicas),
:mod:`.notes` (why a gate has no time, and when a standard error is finer than the times).

Swapping the species and flipping the column (φ → 1 - φ, ζ → 1 - ζ) maps a profile f(ζ) to
f(1 - ζ), so for a profile symmetric about ζ = 1/2 (constant f, the shear band) the large-rising
time at d equals the small-sinking time at 1 - d. For Bagnold and linear shear it does not: the
large start where f is largest, the small where it is smallest.
"""

from __future__ import annotations

import time
from typing import Any

from .. import _validate
from .._calling import spec_of
from .._search import first_crossing
from .automaton import automaton_gates
from .continuum import continuum_gates, fraction_past, layer_profile, max_past
from .replicas import combine, replica_specs
from .result import GateResult
from .spec import GATE_RUN_LENGTH, METHODS, SPECIES, GateSpec, gate_heights, replica_seeds

#: The gate-height check under its former name, which the sweeps' gate observable imports.
_gate_heights = gate_heights


def gate_times(
    *args: Any, threads: int | None = None, progress: bool | None = None, **fields: Any
) -> GateResult:
    """Time for a fraction ``passed`` of a contaminant layer to get past each gate height.

    Takes a :class:`GateSpec`, or its fields (``gates`` may be given positionally), or a spec
    and fields to replace (the package's calling convention): ``gate_times(spec)``,
    ``gate_times([0.3, 0.6], height=100)`` and ``gate_times(spec, replicas=4)``.

    Parameters
    ----------
    gates
        Gate heights d in [0, 1] (a number or a 1-D sequence, at least one).
    species
        ``"large"``: pure large layer at the bottom, rising; ``"small"``: pure small layer on
        top, sinking.
    profile
        Shear profile, as for :func:`kinsieve.simulate` (name, callable shape g(ζ), or an array
        of per-bond probabilities for the automaton / per-interface values for the continuum;
        a callable is sampled when the spec is made, see :class:`GateSpec`).
    k
        Frequency scale in [0, 1]; τ = k t / (2 height).
    height, columns
        Lattice size of the automaton: ``height`` is the N of the automaton modelled, which
        the continuum uses to express τ in steps.
    contaminant
        Layer thickness as a fraction of the column, in (0, 1); the automaton uses
        ``round(contaminant * height)`` rows.
    passed
        Fraction of the contaminant that must be past a gate, in (0, 1].
    steps
        Largest number of steps to run (the run stops earlier once every reachable gate is
        passed, or when nothing can move). None allows 40 t_c = 80 height / k, far longer than
        any gate needs under the built-in profiles.
    seed
        Automaton seed (drawn when None, recorded in ``result.spec``); the seed of replica 0.
    seed_compat
        Use the seed script's variant of the rule (automaton).
    method
        ``"automaton"`` or ``"continuum"`` (:func:`kinsieve.continuum.solve`).
    closure, cells, scheme
        Continuum flux closure (``"mean_field"`` or ``"automaton"``), cells and scheme. With
        ``cells=None`` the resolution is converged (see ``rtol``); an integer fixes it.
    rtol
        Relative accuracy of the continuum gate times when ``cells`` is None: the grid is
        doubled from 400 cells, each pair of grids Richardson-extrapolated (the error is first
        order in the cell width), until two successive extrapolations agree within ``rtol``
        at every gate, or the grid reaches 12,800 cells (``GateResult.cells`` then says so).
        Measured, the default 5e-4 puts the times within 0.05% of the closed form (constant
        f) and of a 3200/6400-cell extrapolation (Bagnold).
    finite_height
        Continuum with ``closure="automaton"`` only: predict the automaton of ``height`` rows
        (:mod:`kinsieve.continuum.finite_depth`) instead of the N → ∞ limit.
    replicas
        Independent automaton runs (default 1). Replica 0 is seeded with ``seed``, replica
        r ≥ 1 with the 64-bit word of ``numpy.random.SeedSequence(seed).spawn(replicas)[r]``
        (:func:`replica_seeds`); one replica is the single run of ``seed``, bit for bit. The
        result's ``steps``/``tau`` are then the means, with standard errors ``steps_sem``/
        ``tau_sem``. The continuum is deterministic: more than one replica is a ValueError.
    threads
        Automaton worker threads, 1 to ``kinsieve._core.MAX_THREADS`` = 1024 (None = all
        cores); results do not depend on it.
    progress
        Progress bar for runs longer than a second (None: when standard error is a terminal).

    Returns
    -------
    GateResult
        ``steps`` and ``tau`` are NaN where a gate was not passed; ``notes`` says why.

    Examples
    --------
    >>> g = gate_times([0.3, 0.5], species="small", height=50, columns=512, seed=1)
    >>> bool(g.tau[1] < g.tau[0])  # sinking from the top, the small pass 0.5 first
    True
    >>> gate_times(g.spec) == g
    True
    >>> gate_times(g.spec, replicas=4).tau_sem.shape
    (2,)
    """
    spec = spec_of(GateSpec, args, fields).concrete()
    n_threads = _validate.threads(threads)
    progress = _validate.optional_flag("progress", progress)
    began = time.perf_counter()
    if spec.method == "continuum":
        runs = [continuum_gates(spec, progress=progress)]
    else:
        runs = [
            automaton_gates(one, threads=n_threads, progress=progress)
            for one in replica_specs(spec)
        ]
    return combine(spec, runs, time.perf_counter() - began)


__all__ = [
    "GATE_RUN_LENGTH",
    "METHODS",
    "SPECIES",
    "GateResult",
    "GateSpec",
    "first_crossing",
    "fraction_past",
    "gate_times",
    "layer_profile",
    "max_past",
    "replica_seeds",
]
