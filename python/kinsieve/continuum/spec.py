"""The :class:`SolveSpec`: every input of a continuum solve, in one frozen, hashable value.

A spec reproduces its solution: a callable profile is sampled into its interface frequencies
and a callable velocity into its grid when the spec is made, an array start becomes a tuple,
and the spec of a solution (``sol.spec``) has its output times and scheme filled in, so that
``continuum.solve(sol.spec) == sol``. ``to_dict``/``from_dict`` turn a spec into JSON-able
data and back exactly.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _core, _spec, _validate
from ..exact.binary import CLOSURES
from ..profiles import DEFAULT_K, PROFILE_NAMES
from ..spec import INIT_NAMES, mixture_fields, small_fraction
from .grid import _interface_frequencies, _named_velocity, _output_times, _velocity_grid

#: Names of the schemes, as the core defines them (the closures' names are the exact
#: currents', :data:`kinsieve.exact.CLOSURES`).
SCHEMES: tuple[str, ...] = tuple(_core.scheme_names())


def default_scheme(n_species: int = 2, sieve: object = None) -> str:
    """The scheme of a solve that names none: the core's choice for ``n_species`` sizes.

    ``"weno5"`` for a binary column (with or without remixing, at any depth), ``"muscl"``
    for three or more species, ``"godunov"`` (local Lax–Friedrichs) with a sieve other than
    all ones. The same rule serves :func:`kinsieve.continuum.solve` and
    :class:`kinsieve.continuum.Solver` (which holds a binary column: always ``"weno5"``).
    """
    s = _validate.sieve(sieve, n_species)
    return str(_core.mixture_scheme(np.ascontiguousarray(s), None))


@dataclass(frozen=True)
class SampledVelocity:
    """A callable velocity u(ζ), sampled into the grid the solver uses (for one cell count).

    ``psi_edges`` are the equal cells in ψ = ∫₀^ζ u, ``edges`` the same edges in ζ,
    ``slopes`` u' (clipped at 0) on the interior edges, ``centres`` the height at the middle
    of each cell's ψ range; ``label`` is the callable's name. f = k · slopes.
    """

    label: str
    psi_edges: tuple[float, ...]
    edges: tuple[float, ...]
    slopes: tuple[float, ...]
    centres: tuple[float, ...]

    def __post_init__(self) -> None:
        cells = len(self.centres)
        lengths = (len(self.psi_edges), len(self.edges), len(self.slopes))
        if lengths != (cells + 1, cells + 1, max(cells - 1, 0)):
            raise ValueError(
                f"velocity: a sampled grid of {cells} cells needs {cells + 1} edges and "
                f"{max(cells - 1, 0)} slopes, got {lengths[0]} ψ edges, {lengths[1]} ζ edges "
                f"and {lengths[2]} slopes"
            )

    @classmethod
    def of(cls, velocity: object, cells: int) -> SampledVelocity:
        """The grid of the callable ``velocity`` on ``cells`` cells (checked as the solver
        checks a callable: finite, non-negative, non-decreasing, positive somewhere)."""
        # k = 1 gives u' itself: the solver's f = k u' is then k · slopes, bit for bit.
        label, psi_edges, edges, slopes, centres = _velocity_grid(velocity, 1.0, cells)  # type: ignore[arg-type]
        return cls(
            label,
            tuple(psi_edges.tolist()),
            tuple(edges.tolist()),
            tuple(slopes.tolist()),
            tuple(centres.tolist()),
        )

    @property
    def cells(self) -> int:
        """Number of cells the grid has."""
        return len(self.centres)

    def __repr__(self) -> str:
        return f"SampledVelocity(label={self.label!r}, cells={self.cells})"

    def grid(self, k: float) -> tuple[str, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Label, ψ edges, ζ edges, interface frequencies f = k u' and cell centres."""
        return (
            self.label,
            np.array(self.psi_edges),
            np.array(self.edges),
            k * np.array(self.slopes),
            np.array(self.centres),
        )

    def to_dict(self) -> dict[str, Any]:
        """The grid as JSON-able data (:meth:`from_dict` is its exact inverse)."""
        return _spec.to_dict(self)

    @classmethod
    def from_dict(cls, data: object) -> SampledVelocity:
        """The sampled velocity :meth:`to_dict` gave ``data``."""
        return _spec.from_dict(cls, data)


_Velocity = str | SampledVelocity
_Init = str | tuple[float, ...] | tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class SolveSpec:
    """Every input of a continuum solve (see :func:`kinsieve.continuum.solve` for their
    meaning and :class:`kinsieve.continuum.Solver`, which takes the same fields).

    Validated and normalised when made (``dataclasses.replace`` validates again): a callable
    ``profile`` becomes its ``cells - 1`` interface frequencies f, an array ``profile`` a
    tuple of them, a callable ``velocity`` a :class:`SampledVelocity`, an array ``init`` a
    tuple (of tuples for a mixture), ``tau`` a tuple of floats. What only the engine can
    judge (a CFL number, a sieve that keeps the equation hyperbolic, f a probability for the
    automaton's closure, and f + q one with remixing, a finite depth with the mean-field
    closure or a velocity) is checked when the spec is solved.

    The fields, in the order positional arguments fill them: ``phi0, profile, k, cells,
    scheme, closure, velocity, init, cfl, height, fractions, sieve, remix, tau`` (``tau``
    last: :class:`~kinsieve.continuum.Solver` takes the same fields and ignores it).

    Attributes
    ----------
    phi0 : float or None
        Fraction of small particles of a balanced start, or the thickness of the small top
        layer of a layered one; None (not given) is 0.5 for a binary column and must stay
        None with ``fractions`` (as for :class:`kinsieve.RunSpec`; :meth:`small_fraction`
        gives the share either way).
    profile : str, tuple of float or None
        A profile name, the f on the interior interfaces, or None: constant f (``"simple"``,
        but see ``tau``), and the only choice with a velocity.
    k : float
        Frequency scale, > 0.
    cells : int
        Number of cells, ≥ 1.
    scheme : str or None
        ``"godunov"``, ``"muscl"`` or ``"weno5"``; None is :func:`default_scheme`.
    closure : str
        ``"mean_field"`` or ``"automaton"``.
    velocity : str, SampledVelocity or None
        A velocity name, a sampled callable velocity, or None.
    init : str or tuple
        ``"balanced"`` (φ0 everywhere) or ``"layered"`` (the automaton's start names,
        :data:`kinsieve.spec.INIT_NAMES`), or the start's cell averages (``(species,
        cells)`` for a mixture).
    cfl : float or None
        CFL number; None is the scheme's own.
    height : int or None
        Rows N of a finite column (≥ 2): the finite-depth model, or the depth that sets the
        remixing diffusion; None is the N → ∞ limit.
    fractions : tuple of float or None
        A mixture of ``len(fractions)`` sizes, smallest first (replaces ``phi0``).
    sieve : tuple of tuple of float or None
        The mixture's ``(S, S)`` sieve; None is all ones. Needs ``fractions``.
    remix : float
        Remixing q in [0, 1].
    tau : tuple of float or None
        Output times; None is :func:`default_tau`.
    """

    phi0: float | None = None
    profile: str | tuple[float, ...] | None = None
    k: float = DEFAULT_K
    cells: int = 400
    scheme: str | None = None
    closure: str = "mean_field"
    velocity: str | SampledVelocity | None = None
    init: str | tuple[float, ...] | tuple[tuple[float, ...], ...] = "balanced"
    cfl: float | None = None
    height: int | None = None
    fractions: tuple[float, ...] | None = None
    sieve: tuple[tuple[float, ...], ...] | None = None
    remix: float = 0.0
    tau: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        # Every field that builds a grid needs `cells` first: refuse one that cannot fit.
        cells = _validate.size("cells", self.cells, minimum=1)
        _core.check_cells(cells)
        k = _validate.positive("k", self.k)
        phi0 = None if self.phi0 is None else _validate.fraction("phi0", self.phi0)
        if self.fractions is None and self.sieve is not None:
            raise ValueError("sieve needs fractions=(x_0, …): give the mixture it acts on")
        fractions, sieve = mixture_fields(self.fractions, self.sieve, phi0)
        velocity = _velocity(self.velocity, cells)
        normal = {
            "phi0": phi0,
            "profile": _profile(self.profile, k, cells, velocity),
            "k": k,
            "cells": cells,
            "scheme": _unless_none(self.scheme, lambda v: _validate.choice("scheme", v, SCHEMES)),
            "closure": _validate.choice("closure", self.closure, CLOSURES),
            "velocity": velocity,
            "init": _init(self.init, cells, None if fractions is None else len(fractions)),
            "cfl": _unless_none(self.cfl, lambda v: _validate.real("cfl", v)),
            "height": _unless_none(self.height, lambda v: _validate.size("height", v, minimum=2)),
            "fractions": fractions,
            "sieve": sieve,
            "remix": _validate.fraction("remix", self.remix),
            "tau": _unless_none(self.tau, lambda v: tuple(_output_times(v, None).tolist())),
        }
        for name, value in normal.items():
            object.__setattr__(self, name, value)
        self._check_combination()

    def _check_combination(self) -> None:
        """Refuse fields that do not go together (each message says what to drop)."""
        mixed = self.fractions is not None or self.remix > 0.0
        if mixed and self.velocity is not None:
            raise ValueError(
                "velocity: mixtures and remixing are solved without a velocity (f = k g)"
            )
        if self.remix > 0.0 and self.height is None:
            raise ValueError("remix needs height=N: the remixing diffusion is D = q/(kN)")
        # (The finite-depth model's own needs, the automaton's closure and no velocity, are
        # its check: a Solver refuses any height without remixing first.)
        if self.height is not None and self.remix == 0.0 and self.fractions is not None:
            raise ValueError(
                "height sets the remixing diffusion of a mixture; give remix > 0 or drop height"
            )

    def __repr__(self) -> str:
        # a sampled profile or an array start is hundreds of numbers: say how many instead
        parts = [
            f"{field.name}={_short(getattr(self, field.name))}"
            for field in dataclasses.fields(self)
        ]
        return f"SolveSpec({', '.join(parts)})"

    # --- what the fields imply -------------------------------------------------------------

    @property
    def n_species(self) -> int:
        """Number of species: ``len(fractions)`` for a mixture, else 2."""
        return 2 if self.fractions is None else len(self.fractions)

    @property
    def mixture(self) -> bool:
        """Whether the mixture solver solves this (fractions or remixing)."""
        return self.fractions is not None or self.remix > 0.0

    @property
    def finite_depth(self) -> bool:
        """Whether this is the finite-depth model (a height without remixing)."""
        return self.height is not None and self.remix == 0.0

    def small_fraction(self) -> float:
        """Share of species 0 (the small, or the smallest): ``phi0`` (0.5 when not given), or
        ``fractions[0]`` of a mixture."""
        return small_fraction(self.phi0, self.fractions)

    def chosen_scheme(self) -> str:
        """``scheme``, or :func:`default_scheme` of this spec's number of species and
        sieve."""
        if self.scheme is not None:
            return self.scheme
        return default_scheme(self.n_species, self.sieve)

    def output_times(self) -> np.ndarray:
        """``tau`` as an array, or :func:`default_tau` of this spec."""
        if self.tau is not None:
            return np.array(self.tau, dtype=np.float64)
        return default_tau(self.profile)

    def profile_argument(self) -> str | np.ndarray | None:
        """The profile as the grid takes it: a name, None, or the frequencies array."""
        if isinstance(self.profile, tuple):
            return np.array(self.profile, dtype=np.float64)
        return self.profile

    def init_argument(self) -> str | np.ndarray:
        """The start as the grid takes it: a name or an array."""
        return self.init if isinstance(self.init, str) else np.array(self.init, dtype=np.float64)

    def sieve_argument(self) -> np.ndarray:
        """The sieve as the core takes it: ``(S, S)`` float64 (all ones when None)."""
        return _validate.sieve(self.sieve, self.n_species)

    def concrete(self, times: np.ndarray) -> SolveSpec:
        """This spec with the output times ``times`` and the scheme filled in."""
        return dataclasses.replace(self, tau=tuple(times.tolist()), scheme=self.chosen_scheme())

    # --- as data ---------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """The spec as JSON-able data (:meth:`from_dict` is its exact inverse)."""
        data = _spec.to_dict(self)
        if isinstance(self.velocity, SampledVelocity):
            data["velocity"] = self.velocity.to_dict()
        return data

    @classmethod
    def from_dict(cls, data: object) -> SolveSpec:
        """The spec :meth:`to_dict` gave ``data``; unknown or missing keys are a ValueError."""
        fields = _spec.checked_fields(cls, data)
        velocity = data.get("velocity") if isinstance(data, dict) else None
        if isinstance(velocity, dict):
            try:
                fields["velocity"] = SampledVelocity.from_dict(velocity)
            except (TypeError, ValueError) as err:
                raise ValueError(f"SolveSpec: velocity is not a sampled velocity: {err}") from None
        return cls(**fields)


def default_tau(profile: object) -> np.ndarray:
    """The output times of a spec without ``tau``: 61 equally spaced times on [0, T].

    T is the seed script's run length (``kinsieve._core.seed_run_length``) of a profile
    given by name: 1.5 for ``"simple"``, 2.5 for ``"linear"`` and ``"shear_band"``, 3 for
    ``"bagnold"``. Every other column runs to T = 3: the profile left at None (constant f),
    ``"plug"``, a profile array, and every velocity (whose profile is None).
    """
    return _output_times(None, profile)


#: Tuples longer than this print as their length in a spec's repr.
_REPR_VALUES = 8


def _short(value: object) -> str:
    """``repr(value)``, or ``<n values>`` for a tuple longer than :data:`_REPR_VALUES`
    (``<rows × columns values>`` for a tuple of tuples with a long row or many rows)."""
    if not isinstance(value, tuple) or not value:
        return repr(value)
    if isinstance(value[0], tuple):
        if len(value) > _REPR_VALUES or any(len(row) > _REPR_VALUES for row in value):
            return f"<{len(value)} × {len(value[0])} values>"
        return repr(value)
    return f"<{len(value)} values>" if len(value) > _REPR_VALUES else repr(value)


def _unless_none(value: object, check: Callable[[Any], Any]) -> Any:
    """None, or ``value`` checked and normalised by ``check``."""
    return None if value is None else check(value)


def _velocity(velocity: object, cells: int) -> _Velocity | None:
    """A velocity name (checked), a sampled velocity of ``cells`` cells, or None."""
    if velocity is None:
        return None
    if isinstance(velocity, str):
        return _named_velocity(velocity).name  # the owner's check, and its advice
    if isinstance(velocity, SampledVelocity):
        if velocity.cells != cells:
            raise ValueError(
                f"velocity: the sampled velocity has {velocity.cells} cells, the solve {cells}; "
                f"give the callable velocity again to sample it on {cells} cells"
            )
        return velocity
    return SampledVelocity.of(velocity, cells)


def _profile(
    profile: object, k: float, cells: int, velocity: _Velocity | None
) -> str | tuple[float, ...] | None:
    """A name (checked), None, or the interface frequencies as a tuple (a callable sampled)."""
    if velocity is not None and profile is not None:
        raise ValueError("give either profile or velocity: with a velocity the profile is f = k u'")
    if profile is None:
        return None
    if isinstance(profile, str):
        return _validate.choice("profile", profile, PROFILE_NAMES)
    if not callable(profile):
        profile = _validate.finite_array("profile", profile, ndim=1)
    return tuple(_interface_frequencies(profile, k, cells).tolist())  # type: ignore[arg-type]


def _init(init: object, cells: int, n_species: int | None) -> _Init:
    """A start name (checked), or the start's cell averages as a tuple (of tuples for a
    mixture of ``n_species`` sizes). Their values are the solver's check."""
    if isinstance(init, str):
        if init == "uniform":
            raise ValueError(
                "init: 'uniform' is now called 'balanced', as in the automaton; use init='balanced'"
            )
        return _validate.choice("init", init, INIT_NAMES)
    if n_species is None:
        start = _validate.finite_array("init", init, ndim=1)
        if start.shape != (cells,):
            raise ValueError(
                f"init array must have one value per cell ({cells}), got {start.shape}"
            )
        return tuple(start.tolist())
    start = _validate.finite_array("init", init, ndim=2)
    if start.shape != (n_species, cells):
        raise ValueError(
            f"init: a mixture's start array must have shape (species, cells) = "
            f"({n_species}, {cells}), got {start.shape}"
        )
    return tuple(tuple(row) for row in start.tolist())
