"""Shock-capturing solvers of the continuum segregation equation (the Rust core does the work).

Without a velocity the equation is the thesis's ``∂φ/∂τ = ∂/∂ζ (g φ(1-φ))`` (``closure=
"mean_field"``, g = f/k) or the automaton's exact hydrodynamic limit ``∂φ/∂τ = ∂/∂ζ
(J(φ; f)/k)`` (``closure="automaton"``, J the sublattice-parallel TASEP current), in the same
τ = k t / (2N) as :func:`kinsieve.simulate`: one full automaton step advances τ by k/N and J is
the current per bond per full step, so a row changes by ΔJ per k/N of τ, i.e. by ∂_ζ(J/k) per
unit τ. The constant-profile triple point sits at τ = 1 in mean field.

With a velocity u(ζ) it is the thesis's "final theory" ``u ∂φ/∂τ = ∂/∂ζ (k u' φ(1-φ))`` with
f = k u'. In the units of τ the k is absorbed (τ_thesis = τ / k), and the equation is solved in
the stream-function coordinate ψ = ∫₀^ζ u dζ', where it reads ``∂φ/∂τ = ∂/∂ψ (u' φ(1-φ))``:
the cells are equal in ψ (narrow in ζ where u is large, wide where u → 0, so u = ζ at the base
is harmless), ``phi`` holds u-weighted cell averages and ∫ u φ dζ = Σ φ Δψ is conserved.

Beyond the thesis, ``solve(fractions=..., sieve=..., remix=q, height=N)`` solves a mixture of
S ≥ 2 sizes (Gray & Ancey 2011) with the remixing diffusion D = q/(kN) of Gray & Chugunov
(2006), both derived from the automaton's rule (see :mod:`kinsieve.exact_mixture`), and
returns a :class:`MixtureSolution` with the fractions of every species and the Péclet number.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, overload

import numpy as np

from . import _core, _io, _validate, plotting
from ._arrays import readonly
from ._repr import summary
from ._search import bisect_increasing
from .profiles import PROFILE_NAMES, Profile, describe, display_name, frequencies

if TYPE_CHECKING:
    from matplotlib.axes import Axes

#: Names of the schemes and of the flux closures, as the core defines them.
SCHEMES: tuple[str, ...] = tuple(_core.scheme_names())
CLOSURES: tuple[str, ...] = tuple(_core.closure_names())
#: Named velocities, scaled so that u' is the same-named shape g (f = k u' = k g).
VELOCITY_NAMES = ("plug", "simple", "linear", "bagnold", "shear_band")
INIT_NAMES = ("uniform", "layered")
#: Output times when none are given.
DEFAULT_TAU = np.linspace(0.0, 3.0, 61)
#: Points of the table from which ψ(ζ) of a callable velocity is integrated and inverted.
_VELOCITY_TABLE = 1 << 16
#: Step of the centred difference that gives u' of a callable velocity.
_DERIVATIVE_STEP = 1e-6

Velocity = str | Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True, eq=False)
class Solution:
    """A continuum solution on ``cells`` cells.

    Attributes
    ----------
    phi : (len(tau), cells) float64
        Cell averages of the small-particle fraction (u-weighted with a velocity), row 0 of
        each record is the bottom cell. Zero copy from the core.
    tau : (len(tau),) float64
        Output times τ = k t / (2N), exactly as requested.
    zeta : (cells,) float64
        Cell-centre heights: ``(j + ½)/cells`` without a velocity, the height at the middle of
        each cell's ψ range with one.
    edges : (cells + 1,) float64
        Cell edges in ζ (0 and 1 at the walls).
    weights : (cells,) float64
        ∫ u dζ over each cell (the cell width without a velocity); ``phi @ weights`` is the
        conserved amount at each time.
    frequencies : (cells - 1,) float64
        Swap frequency f on each interior interface, as given to the solver.
    phi0 : float
        Initial fraction (for ``init="uniform"``/``"layered"``; the mean of an array start).
    profile : str
        Profile label (name, callable's name, ``"array"``), or ``"velocity"``.
    velocity : str or None
        Velocity label, None without one.
    k : float
        Frequency scale.
    cells : int
        Number of cells.
    scheme, closure, init : str
        Scheme, closure and kind of start used.
    elapsed : float
        Wall time of the solve in seconds.
    remix : float
        q of the rule (0 without remixing: :class:`Solver` with ``remix``).
    peclet : float or None
        The Péclet number of the remixing diffusion (None without).
    """

    phi: np.ndarray
    tau: np.ndarray
    zeta: np.ndarray
    edges: np.ndarray
    weights: np.ndarray
    frequencies: np.ndarray
    phi0: float
    profile: str
    velocity: str | None
    k: float
    cells: int
    scheme: str
    closure: str
    init: str
    elapsed: float
    remix: float = 0.0
    peclet: float | None = None

    def __repr__(self) -> str:
        return summary(
            self, ("profile", "velocity", "closure", "scheme", "cells", "phi0", "k", "init", "phi")
        )

    @property
    def mass(self) -> np.ndarray:
        """(len(tau),) conserved amount ∫ u φ dζ (∫ φ dζ without a velocity) at each time."""
        return self.phi @ self.weights

    def plot(self, ax: Axes | None = None, **kwargs: Any) -> Axes:
        """φ over (τ, ζ) cell by cell: τ across, ζ up, labelled colour bar.

        Parameters
        ----------
        ax
            Axes to draw on; a new figure when None.
        **kwargs
            Passed to :func:`kinsieve.plotting.phi_map` (``title``, ``cmap``, ...).

        Returns
        -------
        matplotlib.axes.Axes
        """
        title = f"continuum: {display_name(self.profile)}, {self.closure}, {self.scheme}"
        kwargs.setdefault("title", f"{title}, {self.cells} cells")
        return plotting.phi_map(self.tau, self.zeta, self.phi, ax=ax, **kwargs)


@dataclass(frozen=True, eq=False)
class MixtureSolution:
    """A continuum solution of a mixture of S ≥ 2 sizes, or of a binary column with remixing.

    Attributes
    ----------
    fractions : (len(tau), S, cells) float64
        Cell averages of every species' fraction, smallest species first; each cell's
        fractions sum to 1 (to round-off). Row 0 of each record is the bottom cell.
    tau : (len(tau),) float64
        Output times, exactly as requested.
    zeta, edges, weights, frequencies
        As in :class:`Solution` (no velocity: equal cells in ζ).
    sieve : (S, S) float64
        The sieve used (entries [u, l], u < l).
    profile : str
        Profile label.
    k : float
        Frequency scale.
    cells : int
        Number of cells.
    scheme, closure, init : str
        Scheme, closure and kind of start (``"uniform"`` or ``"array"``). With a sieve other
        than all ones the first-order scheme is the local Lax–Friedrichs one.
    remix : float
        q of the rule (0 without remixing).
    height : int or None
        N, which sets the diffusion (None without remixing).
    diffusion : float
        D = q/(kN) in ζ, τ units (:func:`kinsieve.exact.remix_diffusivity`); 0 without.
    peclet : float or None
        Pe = max(s)·max(g)/D (:func:`kinsieve.exact.peclet` with the largest sieve entry
        and the largest g = f/k); None without remixing.
    elapsed : float
        Wall time of the solve in seconds.
    """

    fractions: np.ndarray
    tau: np.ndarray
    zeta: np.ndarray
    edges: np.ndarray
    weights: np.ndarray
    frequencies: np.ndarray
    sieve: np.ndarray
    profile: str
    k: float
    cells: int
    scheme: str
    closure: str
    init: str
    remix: float
    height: int | None
    diffusion: float
    peclet: float | None
    elapsed: float

    def __repr__(self) -> str:
        return summary(
            self,
            ("profile", "closure", "scheme", "cells", "k", "remix", "height", "peclet", "init"),
        )

    @property
    def species(self) -> int:
        """Number of species S."""
        return int(self.fractions.shape[1])

    @property
    def phi(self) -> np.ndarray:
        """(len(tau), cells) fraction of the smallest species (φ of a binary column)."""
        return self.fractions[:, 0]

    @property
    def mass(self) -> np.ndarray:
        """(len(tau), S) ∫ x_i dζ of every species at each time."""
        return self.fractions @ self.weights

    def plot(self, species: int = 0, ax: Axes | None = None, **kwargs: Any) -> Axes:
        """One species' fraction over (τ, ζ) cell by cell.

        Parameters
        ----------
        species
            Which species (0 = smallest).
        ax
            Axes to draw on; a new figure when None.
        **kwargs
            Passed to :func:`kinsieve.plotting.phi_map`.

        Returns
        -------
        matplotlib.axes.Axes
        """
        species = _validate.integer("species", species, minimum=0, maximum=self.species - 1)
        kwargs.setdefault("title", f"continuum mixture: species {species}, {self.closure}")
        return plotting.phi_map(self.tau, self.zeta, self.fractions[:, species], ax=ax, **kwargs)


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
        [0, 3].
    scheme
        ``"godunov"`` (first order), ``"muscl"`` (MC-limited, SSP-RK2) or ``"weno5"``
        (WENO-Z, SSP-RK3). All are bound-preserving and conservative to round-off. None:
        ``"weno5"``, or for a mixture the core's choice (``"weno5"`` for two species,
        ``"muscl"`` for more, ``"godunov"`` with a sieve other than all ones).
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
        CFL number in (0, 1]; None takes the scheme's default (0.9, 0.45, 0.5).
    height
        None: the N → ∞ limit. An integer N ≥ 2 (``closure="automaton"``, no velocity): the
        ensemble mean of an automaton with N rows, with the finite-depth corrections of
        :mod:`kinsieve.finite_depth` (shock wandering, hopping noise, canonical current).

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


class Solver:
    """A continuum solver that keeps its state: advance it, read it, save it, go on later.

    Takes the keywords of :func:`solve` except ``tau`` (the solver starts at τ = 0 and goes
    where it is told), ``fractions`` and ``sieve``, and ``height`` other than with ``remix``
    (the finite-depth model is a mean over the whole history, not a state to continue from).
    Advancing in any pieces gives the φ of one straight :func:`solve` at the same output
    times, bit for bit, and so does saving, loading and going on; :func:`solve` is this
    solver recording every output.

    Parameters
    ----------
    phi0, profile, k, cells, scheme, closure, velocity, init, cfl
        As in :func:`solve`.
    remix, height
        Remixing q and the rows N that set its diffusion D = q/(kN), as in :func:`solve`
        (mean field, no velocity); a binary column only (mixtures: :func:`solve`).

    Examples
    --------
    >>> s = Solver(phi0=0.5, profile="bagnold", cells=200)
    >>> s.advance_to(0.5)
    >>> s.tau, s.phi.shape
    (0.5, (200,))
    >>> later = s.record([1.0, 2.0])   # a Solution at τ = 1 and 2
    """

    def __init__(
        self,
        phi0: float = 0.5,
        profile: Profile | None = None,
        k: float = 0.5,
        cells: int = 400,
        scheme: str = "weno5",
        closure: str = "mean_field",
        velocity: Velocity | None = None,
        init: str | np.ndarray = "uniform",
        *,
        cfl: float | None = None,
        remix: float = 0.0,
        height: int | None = None,
    ) -> None:
        cells = _validate.integer("cells", cells, minimum=1)
        phi0 = _validate.fraction("phi0", phi0)
        k = _validate.positive("k", k)
        _validate.choice("scheme", scheme, SCHEMES)
        _validate.choice("closure", closure, CLOSURES)
        if cfl is not None:
            cfl = _validate.real("cfl", cfl)
        if velocity is None:
            label = describe("simple" if profile is None else profile)
            edges = np.linspace(0.0, 1.0, cells + 1)
            psi_edges = edges
            f = _interface_frequencies("simple" if profile is None else profile, k, cells)
            velocity_label = None
            centres = 0.5 * (edges[:-1] + edges[1:])
        else:
            if profile is not None:
                raise ValueError(
                    "give either profile or velocity: with a velocity the profile is f = k u'"
                )
            label = "velocity"
            velocity_label, psi_edges, edges, f, centres = _velocity_grid(velocity, k, cells)
        start, init_label, phi0 = _initial(init, phi0, psi_edges, edges, cells)
        remix = _validate.fraction("remix", remix)
        if height is not None and remix == 0.0:
            # As for an unknown keyword: the finite-depth model is not a state to continue.
            raise TypeError(
                "Solver() takes height only with remix > 0 (it sets the remixing diffusion); "
                "the finite-depth model is continuum.solve(height=...)"
            )
        if remix > 0.0 and velocity is not None:
            raise ValueError("velocity: remixing is solved without a velocity (f = k g)")
        diffusion, peclet = _remixing(remix, height, k, f, np.ones((2, 2)))
        core = _core.ContinuumSolver(
            np.ascontiguousarray(f),
            np.ascontiguousarray(start),
            scheme=scheme,
            closure=closure,
            k=k,
            length=float(psi_edges[-1]),
            cfl=cfl,
            diffusion=diffusion,
        )
        spec = {
            "phi0": phi0,
            "profile": label,
            "velocity": velocity_label,
            "init": init_label,
            "zeta": centres,
            "edges": edges,
            "weights": np.diff(psi_edges),
        }
        if remix > 0.0:  # only then, so that files without remixing keep their spec
            spec.update(remix=remix, peclet=peclet)
        self._attach(core, spec)

    def _attach(self, core: _core.ContinuumSolver, spec: dict[str, Any]) -> None:
        """Hold ``core`` and the grid and labels of ``spec`` (shared by build and load)."""
        self._core = core
        self._spec = spec
        #: (cells,) cell-centre heights, as :attr:`Solution.zeta`.
        self.zeta: np.ndarray = readonly(np.array(spec["zeta"], dtype=np.float64))
        #: (cells + 1,) cell edges in ζ.
        self.edges: np.ndarray = readonly(np.array(spec["edges"], dtype=np.float64))
        #: (cells,) ∫ u dζ over each cell (the cell width without a velocity).
        self.weights: np.ndarray = readonly(np.array(spec["weights"], dtype=np.float64))
        #: (cells - 1,) swap frequency f on each interior interface.
        self.frequencies: np.ndarray = readonly(core.frequencies)

    # --- what the solver is --------------------------------------------------------------

    @property
    def phi0(self) -> float:
        """Initial fraction (the mean of an array start)."""
        return float(self._spec["phi0"])

    @property
    def profile(self) -> str:
        """Profile label (name, callable's name, ``"array"``), or ``"velocity"``."""
        return str(self._spec["profile"])

    @property
    def velocity(self) -> str | None:
        """Velocity label, None without one."""
        return self._spec["velocity"]

    @property
    def init(self) -> str:
        """Kind of start: ``"uniform"``, ``"layered"`` or ``"array"``."""
        return str(self._spec["init"])

    @property
    def cells(self) -> int:
        """Number of cells."""
        return int(self.zeta.size)

    @property
    def k(self) -> float:
        """Frequency scale."""
        return self._core.k

    @property
    def scheme(self) -> str:
        """Spatial scheme and integrator."""
        return self._core.scheme

    @property
    def closure(self) -> str:
        """Flux closure."""
        return self._core.closure

    @property
    def cfl(self) -> float:
        """CFL number in use (the given one or the scheme's default)."""
        return self._core.cfl

    @property
    def remix(self) -> float:
        """Remixing q (0 without)."""
        return float(self._spec.get("remix", 0.0))

    @property
    def diffusion(self) -> float:
        """The remixing diffusion D = q/(kN) in ζ, τ units (0 without)."""
        return self._core.diffusion

    @property
    def peclet(self) -> float | None:
        """The Péclet number of the remixing (None without)."""
        return self._spec.get("peclet")

    # --- where it is -----------------------------------------------------------------------

    @property
    def phi(self) -> np.ndarray:
        """(cells,) current cell averages (a read-only copy)."""
        return readonly(self._core.phi)

    @property
    def tau(self) -> float:
        """Current time τ."""
        return self._core.tau

    @property
    def steps(self) -> int:
        """Time steps taken so far (those skipped over a steady state included)."""
        return self._core.steps

    @property
    def steady(self) -> bool:
        """True once the state is final (unchanged to the last bit over a full step)."""
        return self._core.steady

    @property
    def mass(self) -> float:
        """Conserved amount ∫ u φ dζ (∫ φ dζ without a velocity) now."""
        return self._core.mass

    def __repr__(self) -> str:
        return summary(
            self,
            ("profile", "velocity", "closure", "scheme", "cells", "phi0", "k", "init", "tau"),
            times=None,
        )

    # --- moving it -------------------------------------------------------------------------

    def advance_to(self, tau: float) -> None:
        """Advance to exactly ``tau`` (≥ the current τ).

        Runs without the interpreter lock; Ctrl-C is noticed every few million cell updates
        and leaves the solver at a consistent τ between the two (see :attr:`tau`), from which
        advancing again continues exactly.

        Raises
        ------
        ValueError
            ``tau`` before the current τ or not finite; a time beyond the core's budget of
            cell updates when the column does not settle first (see :func:`solve`).
        """
        self._core.advance_to(_validate.real("tau", tau))

    def record(self, tau: np.ndarray | float) -> Solution:
        """Advance through the output times ``tau`` and return φ at each as a Solution.

        Parameters
        ----------
        tau
            Output times: strictly increasing, none before the current τ; a scalar is one.

        Returns
        -------
        Solution
            ``phi`` at each of ``tau``, with this solver's grid and labels.
        """
        times = _output_times(tau, None)
        began = time.perf_counter()
        phi = self._core.record(np.ascontiguousarray(times))
        elapsed = time.perf_counter() - began
        return Solution(
            phi=readonly(phi),
            tau=readonly(times),
            zeta=self.zeta,
            edges=self.edges,
            weights=self.weights,
            frequencies=self.frequencies,
            phi0=self.phi0,
            profile=self.profile,
            velocity=self.velocity,
            k=self.k,
            cells=self.cells,
            scheme=self.scheme,
            closure=self.closure,
            init=self.init,
            elapsed=elapsed,
            remix=float(self._spec.get("remix", 0.0)),
            peclet=self._spec.get("peclet"),
        )

    def snapshot(self) -> _core.ContinuumState:
        """A copy of the changing state (φ, τ, steps, steadiness), for :meth:`restore`."""
        return self._core.snapshot()

    def restore(self, state: _core.ContinuumState) -> None:
        """Go back to a state taken by :meth:`snapshot`; what follows repeats bit for bit."""
        self._core.restore(state)

    # --- keeping it --------------------------------------------------------------------------

    def save(self, path: str | Path) -> Path:
        """Write a checkpoint (kind ``"continuum"``) to ``path``, atomically.

        The file holds the grid, the labels, the core's inputs and its state bit for bit;
        :meth:`load` continues exactly where this solver is.

        Returns
        -------
        pathlib.Path
        """
        data = self._checkpoint()
        return _io.write_bytes_with(Path(path), lambda handle: handle.write(data))

    @classmethod
    def load(cls, path: str | Path) -> Solver:
        """The solver saved at ``path`` by :meth:`save`.

        Raises
        ------
        ValueError
            The file is not a kinsieve checkpoint, holds another kind of state, comes from an
            incompatible version, or is truncated or corrupted (the message says which).
        """
        return _solver_from_checkpoint(Path(path).read_bytes())

    def _checkpoint(self) -> bytes:
        spec = {
            name: (value.tolist() if isinstance(value, np.ndarray) else value)
            for name, value in self._spec.items()
        }
        return self._core.to_checkpoint(json.dumps(spec, allow_nan=False))

    def __reduce__(self) -> tuple[Callable[[bytes], Solver], tuple[bytes]]:
        return (_solver_from_checkpoint, (self._checkpoint(),))


#: The keys of a continuum checkpoint's spec, with the type each value must have.
_SPEC_KEYS: dict[str, tuple[type, ...]] = {
    "phi0": (float, int),
    "profile": (str,),
    "velocity": (str, type(None)),
    "init": (str,),
    "zeta": (list,),
    "edges": (list,),
    "weights": (list,),
}


#: Keys a continuum checkpoint's spec holds only with remixing.
_ALL_SPEC_KEYS: dict[str, tuple[type, ...]] = {
    **_SPEC_KEYS,
    "remix": (float, int),
    "peclet": (float, int),
}


def _solver_from_checkpoint(data: bytes) -> Solver:
    """Rebuild a :class:`Solver` from checkpoint bytes (also what unpickling calls)."""
    text, core = _core.ContinuumSolver.from_checkpoint(bytes(data))
    try:
        spec = json.loads(text)
    except ValueError:
        raise ValueError("checkpoint: the spec is not valid JSON") from None
    if not isinstance(spec, dict) or not set(_SPEC_KEYS) <= set(spec) <= set(_ALL_SPEC_KEYS):
        raise ValueError(f"checkpoint: the spec must hold exactly the keys {sorted(_SPEC_KEYS)}")
    if ("remix" in spec) != ("peclet" in spec) or ("remix" in spec) != (core.diffusion > 0.0):
        raise ValueError("checkpoint: the spec's remixing does not match the saved solver")
    for name, types in _ALL_SPEC_KEYS.items():
        if name in spec and not isinstance(spec[name], types):
            raise ValueError(f"checkpoint: the spec's {name} has the wrong type")
    cells = len(core.phi)
    lengths = {"zeta": cells, "edges": cells + 1, "weights": cells}
    for name, length in lengths.items():
        if len(spec[name]) != length:
            raise ValueError(f"checkpoint: the spec's {name} does not fit {cells} cells")
    solver = Solver.__new__(Solver)
    solver._attach(core, spec)
    return solver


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


def _remixing(
    remix: float, height: int | None, k: float, f: np.ndarray, s: np.ndarray
) -> tuple[float, float | None]:
    """The diffusion D and the Péclet number (0 and None without remixing)."""
    from . import exact_mixture

    if remix == 0.0:
        if height is not None:
            raise ValueError(
                "height sets the remixing diffusion of a mixture; give remix > 0 or drop height"
            )
        return 0.0, None
    if height is None:
        raise ValueError("remix needs height=N: the remixing diffusion is D = q/(kN)")
    height = _validate.size("height", height, minimum=2)
    diffusion = exact_mixture.remix_diffusivity(height, k=k, remix=remix)
    largest_sieve = float(np.max(s[np.triu_indices(s.shape[0], 1)]))
    largest_g = float(np.max(f, initial=0.0)) / k
    if largest_sieve * largest_g == 0.0:
        return diffusion, 0.0
    pe = exact_mixture.peclet(height, k=k, remix=remix, sieve=largest_sieve, scale=largest_g)
    return diffusion, pe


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


def _output_times(tau: object, profile: object) -> np.ndarray:
    """Validated output times (a fresh float64 array)."""
    if tau is None:
        if isinstance(profile, str) and profile in PROFILE_NAMES and profile != "plug":
            end = float(_core.seed_run_length(profile))
            return np.linspace(0.0, end, 61)
        return DEFAULT_TAU.copy()
    times = np.atleast_1d(_validate.finite_array("tau", tau)).astype(np.float64)
    if times.ndim != 1 or times.size == 0:
        raise ValueError(f"tau must be a scalar or a non-empty 1-D array, got shape {times.shape}")
    if np.any(times < 0.0):
        raise ValueError(f"tau must be >= 0, got {times.min()}")
    if np.any(np.diff(times) <= 0.0):
        raise ValueError("tau must be strictly increasing")
    return times


def _interface_frequencies(profile: Profile, k: float, cells: int) -> np.ndarray:
    """f on the interior interfaces ζ = j/cells, j = 1..cells-1."""
    zeta = np.arange(1, cells, dtype=np.float64) / cells
    f = frequencies(profile, k, zeta, per="interior interface", count="cells - 1")
    if np.any(f < 0.0):
        bad = int(np.flatnonzero(f < 0.0)[0])
        raise ValueError(f"profile: f must be >= 0; interface {bad} has {f[bad]:.6g}")
    return f


def _named_velocity(name: str) -> tuple[Callable, Callable, Callable]:
    """(u, u', ψ) of a named velocity, vectorised."""
    if name == "plug":
        return (np.ones_like, np.zeros_like, lambda z: z.copy())
    if name == "simple":
        return (lambda z: z.copy(), np.ones_like, lambda z: 0.5 * z * z)
    if name == "linear":
        return (lambda z: z - 0.5 * z * z, lambda z: 1.0 - z, lambda z: 0.5 * z * z - z**3 / 6.0)
    if name == "bagnold":
        return (
            lambda z: 2.0 / 3.0 * (1.0 - (1.0 - z) ** 1.5),
            lambda z: np.sqrt(1.0 - z),
            lambda z: 2.0 / 3.0 * (z + 0.4 * ((1.0 - z) ** 2.5 - 1.0)),
        )
    return (
        lambda z: 0.5 * z * z - z**3 / 3.0,
        lambda z: z * (1.0 - z),
        lambda z: z**3 / 6.0 - z**4 / 12.0,
    )


def _velocity_grid(
    velocity: Velocity, k: float, cells: int
) -> tuple[str, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Label, ψ edges (equal cells), ζ edges, interface frequencies f = k u', cell centres."""
    if isinstance(velocity, str):
        _validate.choice("velocity", velocity, VELOCITY_NAMES)
        _, du, psi = _named_velocity(velocity)
        total = float(psi(np.array(1.0)))
        psi_edges = np.linspace(0.0, total, cells + 1)
        edges = bisect_increasing(psi, psi_edges)
        edges[0], edges[-1] = 0.0, 1.0
        centres = bisect_increasing(psi, 0.5 * (psi_edges[:-1] + psi_edges[1:]))
        f = k * du(edges[1:-1])
        return velocity, psi_edges, edges, np.clip(f, 0.0, None), centres
    if not callable(velocity):
        raise ValueError(
            f"velocity must be None, one of {VELOCITY_NAMES} or a callable u(zeta); "
            f"got {type(velocity).__name__} {velocity!r}"
        )
    table = np.linspace(0.0, 1.0, _VELOCITY_TABLE + 1)
    u = _evaluate_velocity(velocity, table)
    if np.any(np.diff(u) < -1e-12 * max(1.0, float(np.abs(u).max()))):
        raise ValueError("velocity: u must be non-decreasing (f = k u' is a frequency)")
    psi_table = np.concatenate([[0.0], np.cumsum(0.5 * (u[1:] + u[:-1]) * np.diff(table))])
    total = float(psi_table[-1])
    if not total > 0.0:
        raise ValueError("velocity: u must be positive somewhere in (0, 1]")
    psi_edges = np.linspace(0.0, total, cells + 1)
    edges = np.interp(psi_edges, psi_table, table)
    edges[0], edges[-1] = 0.0, 1.0
    inner = edges[1:-1]
    lo = np.clip(inner - _DERIVATIVE_STEP, 0.0, 1.0)
    hi = np.clip(inner + _DERIVATIVE_STEP, 0.0, 1.0)
    du = (_evaluate_velocity(velocity, hi) - _evaluate_velocity(velocity, lo)) / (hi - lo)
    f = k * np.clip(du, 0.0, None)
    centres = np.interp(0.5 * (psi_edges[:-1] + psi_edges[1:]), psi_table, table)
    return describe(velocity), psi_edges, edges, f, centres


def _evaluate_velocity(velocity: Callable, zeta: np.ndarray) -> np.ndarray:
    values = np.broadcast_to(np.asarray(velocity(zeta), dtype=np.float64), zeta.shape)
    if not np.all(np.isfinite(values)):
        raise ValueError("velocity: u(zeta) returned NaN or infinity")
    if np.any(values < 0.0):
        raise ValueError("velocity: u(zeta) must be >= 0")
    return np.array(values)


def _initial(
    init: object, phi0: float, psi_edges: np.ndarray, edges: np.ndarray, cells: int
) -> tuple[np.ndarray, str, float]:
    """Initial cell averages, the init label and the initial mean fraction."""
    if isinstance(init, str):
        _validate.choice("init", init, INIT_NAMES)
        if init == "uniform":
            return np.full(cells, phi0), init, phi0
        # Pure small above ζ = 1 - phi0: the fraction of each cell's ψ range above it.
        cut = float(np.interp(1.0 - phi0, edges, psi_edges))
        width = np.diff(psi_edges)
        above = np.clip(psi_edges[1:] - np.maximum(psi_edges[:-1], cut), 0.0, None)
        return np.clip(above / width, 0.0, 1.0), init, phi0
    start = _validate.finite_array("init", init, ndim=1).astype(np.float64)
    if start.shape != (cells,):
        raise ValueError(f"init array must have one value per cell ({cells}), got {start.shape}")
    if np.any((start < 0.0) | (start > 1.0)):
        raise ValueError("init array values must lie in [0, 1]")
    mean = float(start @ np.diff(psi_edges) / psi_edges[-1])
    return start, "array", mean
