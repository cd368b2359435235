"""``solve``: one binary column, a mixture with remixing, or a column of finite depth."""

from __future__ import annotations

import time
from typing import Literal, overload

import numpy as np

from .. import _core, _validate
from .._arrays import readonly
from ..profiles import Profile, describe
from .grid import Velocity, _interface_frequencies, _output_times
from .results import MixtureSolution, Solution
from .solver import CLOSURES, SCHEMES, Solver, _remixing


@overload
def solve(
    phi0: float = ...,
    profile: Profile | None = ...,
    k: float = ...,
    cells: int = ...,
    tau: np.ndarray | float | None = ...,
    scheme: str | None = ...,
    closure: str = ...,
    velocity: Velocity | None = ...,
    init: str | np.ndarray = ...,
    *,
    cfl: float | None = ...,
    height: int | None = ...,
    fractions: None = ...,
    sieve: None = ...,
    remix: Literal[0] = ...,
) -> Solution: ...


@overload
def solve(
    phi0: float = ...,
    profile: Profile | None = ...,
    k: float = ...,
    cells: int = ...,
    tau: np.ndarray | float | None = ...,
    scheme: str | None = ...,
    closure: str = ...,
    velocity: Velocity | None = ...,
    init: str | np.ndarray = ...,
    *,
    cfl: float | None = ...,
    height: int | None = ...,
    fractions: np.ndarray | tuple[float, ...] | None = ...,
    sieve: np.ndarray | None = ...,
    remix: float = ...,
) -> Solution | MixtureSolution: ...


def solve(
    phi0: float = 0.5,
    profile: Profile | None = None,
    k: float = 0.5,
    cells: int = 400,
    tau: np.ndarray | float | None = None,
    scheme: str | None = None,
    closure: str = "mean_field",
    velocity: Velocity | None = None,
    init: str | np.ndarray = "uniform",
    *,
    cfl: float | None = None,
    height: int | None = None,
    fractions: np.ndarray | tuple[float, ...] | None = None,
    sieve: np.ndarray | None = None,
    remix: float = 0.0,
) -> Solution | MixtureSolution:
    """Solve the continuum segregation equation through its shocks.

    With ``fractions`` (a mixture of S ≥ 2 sizes) or ``remix > 0`` it solves Gray & Ancey's
    multi-component equation ``∂_τ x_i = ∂_ζ (g F_i(x) + D ∂_ζ x_i)`` with the flux of the
    automaton's rule (:func:`kinsieve.exact.mixture_flux`) and the remixing diffusion
    D = q/(kN) (:func:`kinsieve.exact.remix_diffusivity`), and returns a
    :class:`MixtureSolution`. With the sieve all ones the partial sums x_0 + … + x_i are
    each solved as a binary column (so the smallest species is, bit for bit, the binary
    solution from ``phi0 = x_0``); with another sieve a first-order local Lax–Friedrichs
    scheme on the fractions (``scheme="godunov"``) keeps every fraction ≥ 0 and each cell's
    sum at 1. Every species is conserved to round-off.

    Parameters
    ----------
    phi0
        Fraction of small particles in [0, 1] (uniform start), or the thickness of the pure
        small top layer (``init="layered"``). Ignored for an array ``init``.
    profile
        Shape of f = k g: a name from :data:`kinsieve.PROFILE_NAMES`, a vectorised callable
        ``g(zeta)``, or an array of ``cells - 1`` frequencies f on the interior interfaces
        ζ = j/cells (then ``k`` only sets the time scale). None means ``"simple"`` (constant f).
        Must be None when ``velocity`` is given (f = k u' then).
    k
        Frequency scale, > 0 (≤ 1 where f must be a probability, ``closure="automaton"``).
    cells
        Number of cells, ≥ 1.
    tau
        Output times: ≥ 0, strictly increasing; a scalar is one output. None: 61 times on
        [0, T], T the seed script's run length of a named profile
        (``kinsieve._core.seed_run_length``: 1.5 simple, 2.5 linear and shear band, 3
        Bagnold), and 3 for plug flow, a shape function or an array.
    scheme
        ``"godunov"`` (first order), ``"muscl"`` (MUSCL–Hancock, MC limiter: second order
        in one stage per step) or ``"weno5"`` (WENO-Z, SSP-RK3). All are bound-preserving
        and conservative to round-off. None: ``"weno5"``, or for a mixture the core's
        choice (``"weno5"`` for two species, ``"muscl"`` for more, ``"godunov"`` with a
        sieve other than all ones).
    closure
        ``"mean_field"`` (g φ(1-φ)) or ``"automaton"`` (J(φ; f)/k, the automaton's own flux).
    velocity
        None, a name (``"plug"`` u = 1, ``"simple"`` u = ζ, ``"linear"`` u = ζ - ζ²/2,
        ``"bagnold"`` u = ⅔(1 - (1-ζ)^{3/2}), ``"shear_band"`` u = ζ²/2 - ζ³/3: scaled so
        that u' is the same-named shape), or a vectorised callable ``u(zeta)``, non-negative
        and non-decreasing. Solves ``u φ_τ = ∂_ζ(u' φ(1-φ))`` (f = k u'). The scale of u does
        not matter in mean field.
    init
        ``"uniform"``, ``"layered"`` (pure small above ζ = 1 - phi0) or an array of ``cells``
        initial cell averages in [0, 1].
    cfl
        CFL number in (0, 1]; None takes the scheme's default (0.9, 1, 0.5).
    height
        None: the N → ∞ limit. An integer N ≥ 2 (``closure="automaton"``, no velocity): the
        ensemble mean of an automaton with N rows, with the finite-depth corrections of
        :mod:`kinsieve.finite_depth` (shock wandering, the fans' excess current, the start's
        noise carried by the flow).

    Returns
    -------
    Solution or MixtureSolution
        A :class:`MixtureSolution` with ``fractions`` or ``remix > 0``.

    Raises
    ------
    ValueError
        Negative or zero ``cells``; ``tau`` negative, not increasing or NaN; unknown
        ``scheme``, ``closure``, ``velocity`` or ``init``; NaN in any input; f outside its
        domain. Also a last output time that needs more than the core's budget of cell updates
        (``MAX_CELL_UPDATES`` = 2^34, cells × stages × time steps) when the column does not
        settle first: a settled column (unchanged to the last bit over a full step) returns
        its final state at any later time without stepping. ``height`` below 2, or given
        with another closure or with a velocity (without remixing).
        ``remix > 0`` without ``height``; a mixture or remixing with a velocity; a sieve
        whose ternary equation is not hyperbolic; ``closure="automaton"`` with a sieve other
        than all ones or with remixing.

    Other Parameters
    ----------------
    fractions
        ``(x_0, …, x_{S-1})``, S ≥ 2 species ordered from the smallest, each in [0, 1] and
        summing to 1 (to 1e-12): a mixture, uniform at τ = 0 (or ``init`` an ``(S, cells)``
        array). Replaces ``phi0``.
    sieve
        ``(S, S)`` array; entry [u, l], u < l, in [0, 1] scales the swap of the smaller u
        above the larger l (other entries ignored, finite). None: all ones. Needs
        ``fractions``. Any sieve but all ones needs ``scheme="godunov"`` (first order), and
        for three species one that keeps the equation hyperbolic (it is whenever
        s02 ≥ max(s01, s12)); for four or more, every entry equal.
    remix
        q in [0, 1] of the rule: adds the diffusion D = q/(kN), N = ``height`` (required),
        with the mean-field closure and no velocity; the result states the Péclet number.
        A binary column with remixing (``phi0``, no ``fractions``) is the mixture of two.
    """
    remix = _validate.fraction("remix", remix)
    # Every path builds a grid of `cells` first: refuse one that cannot fit before it does.
    _core.check_cells(_validate.integer("cells", cells, minimum=1))
    if fractions is not None or remix > 0.0 or sieve is not None:
        return _mixture(
            fractions,
            sieve,
            remix,
            phi0,
            profile,
            k,
            cells,
            tau,
            scheme,
            closure,
            init,
            cfl,
            height,
            velocity,
        )
    scheme = "weno5" if scheme is None else scheme
    if height is not None:
        return _finite_depth(
            phi0, profile, k, cells, tau, scheme, closure, velocity, init, cfl, height
        )
    solver = Solver(phi0, profile, k, cells, scheme, closure, velocity, init, cfl=cfl)
    return solver.record(_output_times(tau, profile if velocity is None else None))


def _mixture(
    fractions: object,
    sieve: object,
    remix: float,
    phi0: float,
    profile: Profile | None,
    k: float,
    cells: int,
    tau: np.ndarray | float | None,
    scheme: str | None,
    closure: str,
    init: str | np.ndarray,
    cfl: float | None,
    height: int | None,
    velocity: Velocity | None,
) -> MixtureSolution:
    """Solve a mixture (or a binary column with remixing) in the core."""

    if velocity is not None:
        raise ValueError("velocity: mixtures and remixing are solved without a velocity (f = k g)")
    cells = _validate.integer("cells", cells, minimum=1)
    k = _validate.real("k", k)
    if scheme is not None:
        _validate.choice("scheme", scheme, SCHEMES)
    _validate.choice("closure", closure, CLOSURES)
    if fractions is None:
        if sieve is not None:
            raise ValueError("sieve needs fractions=(x_0, …): give the mixture it acts on")
        phi0 = _validate.fraction("phi0", phi0)
        fractions = (phi0, 1.0 - phi0)
    x = _validate.fractions(fractions)
    s = _validate.sieve(sieve, x.size)
    scheme = _core.mixture_scheme(np.ascontiguousarray(s), scheme)
    label = describe("simple" if profile is None else profile)
    f = _interface_frequencies("simple" if profile is None else profile, k, cells)
    diffusion, peclet = _remixing(remix, height, k, f, s)
    start, init_label = _mixture_start(init, x, cells)
    times = _output_times(tau, profile)
    began = time.perf_counter()
    fractions_out = _core.solve_mixture(
        np.ascontiguousarray(f),
        start,
        np.ascontiguousarray(s),
        np.ascontiguousarray(times),
        scheme=scheme,
        closure=closure,
        k=k,
        cfl=None if cfl is None else _validate.real("cfl", cfl),
        diffusion=diffusion,
    )
    elapsed = time.perf_counter() - began
    edges = np.linspace(0.0, 1.0, cells + 1)
    return MixtureSolution(
        fractions=readonly(fractions_out),
        tau=readonly(times),
        zeta=readonly(0.5 * (edges[:-1] + edges[1:])),
        edges=readonly(edges),
        weights=readonly(np.diff(edges)),
        frequencies=readonly(f),
        sieve=readonly(s),
        profile=label,
        k=k,
        cells=cells,
        scheme=scheme,
        closure=closure,
        init=init_label,
        remix=remix,
        height=None if diffusion == 0.0 else height,
        diffusion=diffusion,
        peclet=peclet,
        elapsed=elapsed,
    )


def _mixture_start(init: object, x: np.ndarray, cells: int) -> tuple[np.ndarray, str]:
    """The ``(S, cells)`` start: uniform, or an array (its sums are checked in the core)."""
    if isinstance(init, str):
        _validate.choice("init", init, ("uniform",))
        return np.ascontiguousarray(np.repeat(x[:, None], cells, axis=1)), "uniform"
    start = _validate.finite_array("init", init, ndim=2).astype(np.float64)
    if start.shape != (x.size, cells):
        raise ValueError(
            f"init: a mixture's start array must have shape (species, cells) = "
            f"({x.size}, {cells}), got {start.shape}"
        )
    return np.ascontiguousarray(start), "array"


def _finite_depth(
    phi0: float,
    profile: Profile | None,
    k: float,
    cells: int,
    tau: np.ndarray | float | None,
    scheme: str,
    closure: str,
    velocity: Velocity | None,
    init: str | np.ndarray,
    cfl: float | None,
    height: int,
) -> Solution:
    """Delegate ``height=N`` to :mod:`kinsieve.finite_depth` (automaton closure only)."""
    from . import finite_depth

    if closure != "automaton" or velocity is not None:
        raise ValueError(
            'height= needs closure="automaton" and no velocity (the finite-depth model '
            "corrects the automaton's own current); pass height=None otherwise"
        )
    return finite_depth.solve(phi0, profile, k, cells, tau, scheme, init, cfl, height)
