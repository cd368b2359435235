"""``solve``: one binary column, a mixture with remixing, or a column of finite depth."""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from .. import _core
from .._arrays import readonly
from .._calling import spec_of
from .grid import _interface_frequencies
from .results import Solution
from .solver import Solver, _remixing
from .spec import SolveSpec


def solve(*args: Any, **fields: Any) -> Solution:
    """Solve the continuum segregation equation through its shocks.

    ``solve(spec)``, ``solve(spec, cells=200)``, ``solve(0.3, "bagnold")`` and
    ``solve(phi0=0.3, profile="bagnold")`` are the same call: a :class:`SolveSpec`, or its
    fields (positionally in the order ``phi0, profile, k, cells, scheme, closure, velocity,
    init, cfl, height, fractions, sieve, remix, tau``, or by keyword). The result is always
    a :class:`Solution` with a species axis, and ``solve(sol.spec) == sol``.

    With ``fractions`` (a mixture of S ≥ 2 sizes) or ``remix > 0`` it solves Gray & Ancey's
    multi-component equation ``∂_τ x_i = ∂_ζ (g F_i(x) + D ∂_ζ x_i)`` with the flux of the
    automaton's rule (:func:`kinsieve.exact.mixture_flux`) and, in mean field, the remixing
    diffusion D = q/(kN) (:func:`kinsieve.exact.remix_diffusivity`). With
    ``closure="automaton"`` and remixing (binary, or the sieve all ones) each partial sum
    takes the remixing rule's exact current (:func:`kinsieve.exact.remix_current`) and its
    own collective diffusion D(φ) (:func:`kinsieve.exact.remix_rule_diffusivity`, about
    1/(1 - q) times the mean field's), whose zero-flux column is the rule's exact stationary
    logistic. With the sieve all ones the partial
    sums x_0 + … + x_i are each solved as a binary column (so the smallest species is, bit for
    bit, the binary solution from ``phi0 = x_0``); with another sieve a first-order local
    Lax–Friedrichs scheme on the fractions (``scheme="godunov"``) keeps every fraction ≥ 0 and
    each cell's sum at 1. Every species is conserved to round-off.

    Parameters
    ----------
    phi0
        Fraction of small particles in [0, 1] (balanced start: φ0 in every cell), or the
        thickness of the pure small top layer (``init="layered"``). Ignored for an array
        ``init``.
    profile
        Shape of f = k g: a name from :data:`kinsieve.PROFILE_NAMES`, a vectorised callable
        ``g(zeta)``, or an array of ``cells - 1`` frequencies f on the interior interfaces
        ζ = j/cells (then ``k`` only sets the time scale); the spec holds a callable as those
        frequencies. None means ``"simple"`` (constant f, but see ``tau``). Must be None when
        ``velocity`` is given (f = k u' then).
    k
        Frequency scale, > 0 (≤ 1 where f must be a probability, ``closure="automaton"``).
    cells
        Number of cells, ≥ 1.
    tau
        Output times: ≥ 0, strictly increasing; a scalar is one output. None:
        :func:`~kinsieve.continuum.default_tau`, 61 times on [0, T] with T the seed script's
        run length of a profile given by name (``kinsieve._core.seed_run_length``: 1.5
        ``"simple"``, 2.5 ``"linear"`` and ``"shear_band"``, 3 ``"bagnold"``) and T = 3 for
        every other column: the profile left at None (constant f), ``"plug"``, a shape
        function or an array, and any velocity (a velocity named ``"simple"`` or ``"linear"``
        too).
    scheme
        ``"godunov"`` (first order), ``"muscl"`` (MUSCL–Hancock, MC limiter: second order
        in one stage per step) or ``"weno5"`` (WENO-Z, SSP-RK3). All are bound-preserving
        and conservative to round-off. None: :func:`~kinsieve.continuum.default_scheme`, the
        core's choice: ``"weno5"`` for a binary column (also with remixing or a finite
        depth, and in :class:`Solver`), ``"muscl"`` for three or more species, ``"godunov"``
        with a sieve other than all ones.
    closure
        ``"mean_field"`` (g φ(1-φ)) or ``"automaton"`` (J(φ; f)/k, the automaton's own flux).
        For a mixture whose sieve is not all ones the automaton's current is measured on
        periodic rings and interpolated (:mod:`kinsieve.continuum.current_table`; the tables
        are computed once per sieve and level of f and cached, about a minute each).
    velocity
        None, a name (``"plug"`` u = 1, ``"simple"`` u = ζ, ``"linear"`` u = ζ - ζ²/2,
        ``"bagnold"`` u = ⅔(1 - (1-ζ)^{3/2}), ``"shear_band"`` u = ζ²/2 - ζ³/3: scaled so
        that u' is the same-named shape), or a vectorised callable ``u(zeta)``, non-negative
        and non-decreasing (the spec holds it sampled on the grid, a
        :class:`~kinsieve.continuum.SampledVelocity`). Solves ``u φ_τ = ∂_ζ(u' φ(1-φ))``
        (f = k u'). The scale of u does
        not matter in mean field.
    init
        ``"balanced"`` (φ0 in every cell; a mixture: its fractions), ``"layered"`` (pure
        small above ζ = 1 - phi0; binary only) — the automaton's start names,
        :data:`kinsieve.spec.INIT_NAMES` — or an array of ``cells`` initial cell averages in
        [0, 1] (``(S, cells)`` for a mixture). ``"uniform"`` is refused: it is ``"balanced"``.
    cfl
        CFL number in (0, 1]; None takes the scheme's default (0.9, 1, 0.5).
    height
        None: the N → ∞ limit. An integer N ≥ 2 (``closure="automaton"``, no velocity): the
        ensemble mean of an automaton with N rows, with the finite-depth corrections of
        :mod:`kinsieve.continuum.finite_depth` (shock wandering, the fans' excess current, the
        start's noise carried by the flow).

    Returns
    -------
    Solution
        Species 0 (the smallest) as ``phi``, every species in ``concentrations``; ``height``
        and ``spec`` say what was solved.

    Raises
    ------
    ValueError
        Negative or zero ``cells``; ``tau`` negative, not increasing or NaN; unknown
        ``scheme``, ``closure``, ``velocity`` or ``init``; NaN in any input; f outside its
        domain. Also a last output time that needs more than the core's budget of cell updates
        (``MAX_CELL_UPDATES`` = 2^34, cells × stages × time steps) when the column does not
        settle first: a settled column (unchanged to the last bit over a full step) returns
        its final state at any later time without stepping. ``height`` below 2, or given
        with another closure or with a velocity (without remixing). ``init="uniform"``
        (use ``"balanced"``).
        ``remix > 0`` without ``height``; a mixture or remixing with a velocity; a sieve
        whose ternary equation is not hyperbolic; ``closure="automaton"`` with remixing
        where f + q > 1 or q = 1, or with remixing and a sieve other than all ones.

    Other Parameters
    ----------------
    fractions
        ``(x_0, …, x_{S-1})``, S ≥ 2 species ordered from the smallest, each in [0, 1] and
        summing to 1 (to 1e-12): a mixture, balanced at τ = 0 (or ``init`` an ``(S, cells)``
        array). Replaces ``phi0`` (giving both is a ValueError).
    sieve
        ``(S, S)`` array; entry [u, l], u < l, in [0, 1] scales the swap of the smaller u
        above the larger l (other entries ignored, finite). None: all ones. Needs
        ``fractions``. Any sieve but all ones needs ``scheme="godunov"`` (first order), and
        for three species one that keeps the equation hyperbolic (it is whenever
        s02 ≥ max(s01, s12)); for four or more, every entry equal.
    remix
        q in [0, 1] of the rule, with N = ``height`` (required) and no velocity: the mean
        field adds the diffusion D = q/(kN); ``closure="automaton"`` takes the remixing
        rule's current and collective diffusion (q < 1, f + q ≤ 1). The result states D
        (for the automaton's closure its value at φ = ½ and the largest f) and the Péclet
        number. A binary column with remixing (``phi0``, no ``fractions``) is the mixture of
        two. With remixing ``height`` sets the diffusion and, for ``closure="automaton"``
        from the balanced start, the shocks' wandering: each shock of the column (of each
        partial sum of a mixture) is averaged over the spread of its position that the
        start's hypergeometric count between the feet of the characteristics it swallowed
        gives (:mod:`kinsieve.continuum.finite_depth.remixing`). The other finite-depth
        corrections of ``height`` without remixing (the carried noise's and the fans'
        excess currents) are not added.
    """
    spec = spec_of(SolveSpec, args, fields)
    if spec.mixture:
        return _mixture(spec)
    if spec.finite_depth:
        return _finite_depth(spec)
    return Solver(spec).record(spec.output_times())


def _mixture(spec: SolveSpec) -> Solution:
    """Solve a mixture (or a binary column with remixing: the mixture of two) in the core."""
    phi0 = spec.small_fraction()
    shares = (phi0, 1.0 - phi0) if spec.fractions is None else spec.fractions
    x = np.array(shares, dtype=np.float64)
    s = spec.sieve_argument()
    scheme = _core.mixture_scheme(np.ascontiguousarray(s), spec.scheme)
    profile = spec.profile_argument()
    f = _interface_frequencies("simple" if profile is None else profile, spec.k, spec.cells)
    diffusion, peclet = _remixing(spec, f, s)
    start = _mixture_start(spec, x)
    edges = np.linspace(0.0, 1.0, spec.cells + 1)
    weights = np.diff(edges)
    times = spec.output_times()
    began = time.perf_counter()
    if spec.closure == "automaton" and not _core.sieve_all_ones(np.ascontiguousarray(s)):
        fractions_out = _measured_mixture(spec, f, start, s, times)
    else:
        fractions_out = _core.solve_mixture(
            np.ascontiguousarray(f),
            start,
            np.ascontiguousarray(s),
            np.ascontiguousarray(times),
            scheme=scheme,
            closure=spec.closure,
            k=spec.k,
            cfl=spec.cfl,
            remix=spec.remix,
            height=spec.height,
        )
        if _wanders(spec):
            fractions_out = _with_shock_wandering(spec, f, fractions_out, times, scheme)
    elapsed = time.perf_counter() - began
    fractions_out = readonly(fractions_out)
    # the initial mean as the binary solver takes it, so that both give one phi0
    phi0 = float(x[0]) if isinstance(spec.init, str) else float(start[0] @ weights / edges[-1])
    return Solution(
        spec=dataclasses.replace(spec.concrete(times), scheme=scheme),
        phi=fractions_out[:, 0],
        tau=readonly(times),
        zeta=readonly(0.5 * (edges[:-1] + edges[1:])),
        edges=readonly(edges),
        weights=readonly(weights),
        frequencies=readonly(f),
        phi0=phi0,
        elapsed=elapsed,
        diffusion=diffusion,
        peclet=peclet,
        species_fractions=fractions_out,
    )


def _wanders(spec: SolveSpec) -> bool:
    """Whether the remixing rule's shocks wander from the start's noise in this solve: its
    exact current (``closure="automaton"``, so the sieve is all ones) from a balanced start."""
    return spec.closure == "automaton" and spec.remix > 0.0 and spec.init == "balanced"


def _with_shock_wandering(
    spec: SolveSpec, f: np.ndarray, fractions: np.ndarray, times: np.ndarray, scheme: str
) -> np.ndarray:
    """The ``(times, species, cells)`` fractions with each shock of every partial sum
    x_0 + … + x_i (a binary column of the remixing rule, balanced at its own share) averaged
    over its wandering (:mod:`kinsieve.continuum.finite_depth.remixing`)."""
    from .finite_depth.remixing import remix_wandering

    assert spec.height is not None  # remixing comes with a height (the spec checks)
    phi0 = spec.small_fraction()
    shares = (phi0, 1.0 - phi0) if spec.fractions is None else spec.fractions
    partial = np.cumsum(fractions, axis=1)
    for i, share in enumerate(np.cumsum(shares)[:-1]):
        partial[:, i] = remix_wandering(
            partial[:, i],
            times,
            f,
            spec.k,
            spec.remix,
            float(share),
            spec.height,
            scheme,
            spec.cfl,
        )
    partial[:, -1] = 1.0
    return np.diff(partial, axis=1, prepend=0.0)


def _measured_mixture(
    spec: SolveSpec, f: np.ndarray, start: np.ndarray, s: np.ndarray, times: np.ndarray
) -> np.ndarray:
    """A sieve other than all ones with ``closure="automaton"``: the current measured on rings
    (:mod:`kinsieve.continuum.current_table`, cached), interpolated by the core."""
    from . import current_table

    if spec.remix > 0.0:
        raise ValueError(
            'remix: closure="automaton" with a sieve other than all ones takes the current '
            'measured without remixing; pass remix=0 or closure="mean_field"'
        )
    tables = current_table.tables_for(s, f)
    return _core.solve_mixture_measured(
        np.ascontiguousarray(f),
        start,
        np.ascontiguousarray(s),
        np.ascontiguousarray(times),
        grid=tables[0].spec.grid,
        levels=[table.spec.f for table in tables],
        current=np.ascontiguousarray(np.stack([table.current for table in tables])),
        k=spec.k,
        cfl=spec.cfl,
    )


def _mixture_start(spec: SolveSpec, x: np.ndarray) -> np.ndarray:
    """The ``(S, cells)`` start: balanced, or the spec's array (a binary column's φ and
    1 - φ; the sums are checked in the core)."""
    if spec.init == "balanced":
        return np.ascontiguousarray(np.repeat(x[:, None], spec.cells, axis=1))
    if isinstance(spec.init, str):
        raise ValueError(
            f"init: a mixture starts balanced or from an (species, cells) array; got {spec.init!r}"
        )
    start = np.array(spec.init, dtype=np.float64)
    if spec.fractions is None:
        start = np.stack([start, 1.0 - start])
    return np.ascontiguousarray(start)


def _finite_depth(spec: SolveSpec) -> Solution:
    """Delegate ``height=N`` to :mod:`kinsieve.continuum.finite_depth` (automaton closure only)."""
    from . import finite_depth

    if spec.closure != "automaton" or spec.velocity is not None:
        raise ValueError(
            'height= needs closure="automaton" and no velocity (the finite-depth model '
            "corrects the automaton's own current); pass height=None otherwise"
        )
    assert spec.height is not None  # a finite depth is a height without remixing
    times = spec.output_times()
    sol = finite_depth.evolve(
        spec.small_fraction(),
        spec.profile_argument(),
        spec.k,
        spec.cells,
        times,
        spec.chosen_scheme(),
        spec.init_argument(),
        spec.cfl,
        spec.height,
    )
    return dataclasses.replace(sol, spec=spec.concrete(times))
