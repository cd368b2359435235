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

The package's parts: :mod:`.result` (:class:`GateResult`), :mod:`.automaton` and
:mod:`.continuum` (the two drivers), :mod:`.notes` (why a gate has no time).

Swapping the species and flipping the column (φ → 1 - φ, ζ → 1 - ζ) maps a profile f(ζ) to
f(1 - ζ), so for a profile symmetric about ζ = 1/2 (constant f, the shear band) the large-rising
time at d equals the small-sinking time at 1 - d. For Bagnold and linear shear it does not: the
large start where f is largest, the small where it is smallest.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import _core, _validate
from .._search import first_crossing
from ..automaton import steps_for_length
from ..profiles import Profile
from .automaton import automaton_gates
from .continuum import continuum_gates, fraction_past, layer_profile, max_past
from .result import GateResult

SPECIES = ("large", "small")
METHODS = ("automaton", "continuum")
#: Default cap on a gate run, in units of t_c = 2N/k (the seed's longest run is 3 t_c).
GATE_RUN_LENGTH = 40.0


def gate_times(
    gates: Any,
    *,
    species: str = "large",
    profile: Profile = "simple",
    k: float = 0.5,
    height: int = 100,
    columns: int = 10000,
    contaminant: float = 0.1,
    passed: float = 0.9,
    steps: int | None = None,
    seed: int | None = None,
    threads: int | None = None,
    seed_compat: bool = False,
    method: str = "automaton",
    closure: str = "mean_field",
    cells: int | None = None,
    scheme: str = "godunov",
    rtol: float = 5e-4,
    progress: bool | None = None,
    finite_height: bool = False,
) -> GateResult:
    """Time for a fraction ``passed`` of a contaminant layer to get past each gate height.

    Parameters
    ----------
    gates
        Gate heights d in [0, 1] (a number or a 1-D sequence, at least one).
    species
        ``"large"``: pure large layer at the bottom, rising; ``"small"``: pure small layer on
        top, sinking.
    profile
        Shear profile, as for :func:`kinsieve.simulate` (name, callable shape g(ζ), or an array
        of per-bond probabilities for the automaton / per-interface values for the continuum).
    k
        Frequency scale in [0, 1]; τ = k t / (2 height).
    height, columns
        Lattice size of the automaton. The continuum uses ``height`` only to express τ in steps.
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
        Automaton seed (drawn when None, recorded in the result).
    threads
        Automaton worker threads, 1 to ``kinsieve._core.MAX_THREADS`` = 1024 (None = all
        cores); results do not depend on it.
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
    progress
        Progress bar for runs longer than a second (None: when standard error is a terminal).
    finite_height
        Continuum with ``closure="automaton"`` only: predict the automaton of ``height`` rows
        (:mod:`kinsieve.finite_depth`) instead of the N → ∞ limit.

    Returns
    -------
    GateResult
        ``steps`` and ``tau`` are NaN where a gate was not passed; ``notes`` says why.

    Examples
    --------
    >>> g = gate_times([0.3, 0.5], species="small", height=50, columns=512, seed=1)
    >>> bool(g.tau[0] < g.tau[1])
    True
    """
    gates_arr = _gate_heights(gates)
    species = _validate.choice("species", species, SPECIES)
    method = _validate.choice("method", method, METHODS)
    k = _validate.fraction("k", k)
    height = _validate.size("height", height)
    columns = _validate.size("columns", columns)
    _core.check_shape(height, columns)
    contaminant = _validate.fraction("contaminant", contaminant, open_low=True, open_high=True)
    passed = _validate.fraction("passed", passed, open_low=True)
    seed_compat = _validate.flag("seed_compat", seed_compat)
    progress = _validate.optional_flag("progress", progress)
    finite_height = _validate.flag("finite_height", finite_height)
    if finite_height and (method != "continuum" or closure != "automaton"):
        raise ValueError(
            'finite_height=True needs method="continuum" and closure="automaton" (the '
            "finite-depth model corrects the automaton's own current; the automaton itself "
            f'has {height} rows already); got method="{method}", closure="{closure}"'
        )
    n_threads = _validate.threads(threads)
    if steps is None:
        steps_limit = steps_for_length(GATE_RUN_LENGTH, k, height)
    else:
        steps_limit = _validate.steps(steps)
    if method == "automaton":
        return automaton_gates(
            gates_arr,
            species=species,
            profile=profile,
            k=k,
            height=height,
            columns=columns,
            contaminant=contaminant,
            passed=passed,
            steps_limit=steps_limit,
            seed=_validate.seed(seed),
            threads=n_threads,
            seed_compat=seed_compat,
            progress=progress,
        )
    if k == 0.0:
        raise ValueError("the continuum needs k > 0 (τ = k t / 2N sets its time)")
    if cells is not None:
        cells = _validate.integer("cells", cells, minimum=2)
    rtol = _validate.fraction("rtol", rtol, open_low=True, open_high=True)
    return continuum_gates(
        gates_arr,
        species=species,
        profile=profile,
        k=k,
        height=height,
        columns=columns,
        contaminant=contaminant,
        passed=passed,
        steps_limit=steps_limit,
        closure=closure,
        cells=cells,
        scheme=scheme,
        rtol=rtol,
        progress=progress,
        model_height=height if finite_height else None,
    )


def _gate_heights(gates: Any) -> np.ndarray:
    array = _validate.finite_array("gates", np.atleast_1d(gates))
    if array.ndim != 1 or array.size == 0:
        raise ValueError(f"gates must be a number or a non-empty 1-D sequence, got {array.shape}")
    bad = np.flatnonzero((array < 0.0) | (array > 1.0))
    if bad.size:
        raise ValueError(f"gate heights must lie in [0, 1]; gates[{bad[0]}] = {array[bad[0]]:g}")
    return array


__all__ = [
    "GATE_RUN_LENGTH",
    "METHODS",
    "SPECIES",
    "GateResult",
    "first_crossing",
    "fraction_past",
    "gate_times",
    "layer_profile",
    "max_past",
]
