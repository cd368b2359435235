"""The result of :func:`kinsieve.continuum.solve`: one :class:`Solution` for every column."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _validate, plotting
from .._arrays import readonly
from .._repr import html_summary, summary
from .._xarray import spec_attrs, xarray_module
from ..profiles import display_name
from .spec import SampledVelocity, SolveSpec

if TYPE_CHECKING:
    import xarray
    from matplotlib.axes import Axes

#: What the printed and the notebook summaries show.
_SUMMARY = (
    "profile",
    "velocity",
    "closure",
    "scheme",
    "cells",
    "n_species",
    "phi0",
    "k",
    "init",
    "height",
    "remix",
    "phi",
)
#: The arrays two equal solutions hold bit for bit.
_ARRAYS = ("phi", "fractions", "tau", "zeta", "edges", "weights", "frequencies")


@dataclass(frozen=True, eq=False)
class Solution:
    """A continuum solution on ``cells`` cells: a binary column, a mixture of S sizes, a
    column with remixing or one of finite depth, all with a species axis.

    ``continuum.solve(sol.spec) == sol``: equal specs and bit-identical arrays (the wall
    time aside; for a :meth:`Solver.record` see there).

    Attributes
    ----------
    spec : SolveSpec
        What reproduces this solution: the inputs, with the output times and the scheme
        filled in.
    phi : (len(tau), cells) float64
        Cell averages of the smallest species' fraction (φ of the small particles; u-weighted
        with a velocity), row 0 of each record the bottom cell. Zero copy from the core.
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
        Initial fraction of the smallest species (the mean of an array start; the thickness
        of the small top layer of a layered start).
    elapsed : float
        Wall time of the solve in seconds.
    diffusion : float
        The remixing diffusion in ζ, τ units (0 without remixing): D = q/(kN) in mean
        field; for ``closure="automaton"`` the rule's collective diffusion at φ = ½ and the
        largest f (:func:`kinsieve.exact.remix_rule_diffusivity`; the solver evaluates it
        at every interface and state).
    peclet : float or None
        The Péclet number of the remixing (None without): Pe = max(s)·max(g)/D.
    """

    spec: SolveSpec
    phi: np.ndarray
    tau: np.ndarray
    zeta: np.ndarray
    edges: np.ndarray
    weights: np.ndarray
    frequencies: np.ndarray
    phi0: float
    elapsed: float
    diffusion: float = 0.0
    peclet: float | None = None
    #: The mixture solver's ``(len(tau), species, cells)`` fractions; None for a binary
    #: column solved as one (whose large fraction is 1 - φ).
    species_fractions: np.ndarray | None = field(default=None, repr=False)

    # --- what was solved -------------------------------------------------------------------

    @property
    def n_species(self) -> int:
        """Number of species S (2 for small and large)."""
        return self.spec.n_species

    @property
    def species_labels(self) -> tuple[str, ...]:
        """A name for each species: ``("small", "large")``, or ``("x0", "x1", …)``."""
        if self.n_species == 2:
            return ("small", "large")
        return tuple(f"x{i}" for i in range(self.n_species))

    @cached_property
    def fractions(self) -> np.ndarray:
        """(len(tau), species, cells) every species' fraction, smallest first (as
        ``Run.fractions``); each cell's fractions sum to 1 (to round-off)."""
        if self.species_fractions is not None:
            return self.species_fractions
        return readonly(np.stack([self.phi, 1.0 - self.phi], axis=1))

    @property
    def concentrations(self) -> np.ndarray:
        """(species, len(tau), cells) every species' fraction, species 0 the smallest (a
        view of :attr:`fractions`); ``concentrations[0]`` is :attr:`phi`."""
        return self.fractions.transpose(1, 0, 2)

    @property
    def profile(self) -> str:
        """Profile label: its name (``"simple"`` for constant f), ``"array"``, or
        ``"velocity"``."""
        if self.spec.velocity is not None:
            return "velocity"
        if isinstance(self.spec.profile, tuple):
            return "array"
        return "simple" if self.spec.profile is None else self.spec.profile

    @property
    def velocity(self) -> str | None:
        """Velocity label (a name or the callable's name), None without one."""
        if isinstance(self.spec.velocity, SampledVelocity):
            return self.spec.velocity.label
        return self.spec.velocity

    @property
    def init(self) -> str:
        """Kind of start: ``"balanced"``, ``"layered"`` or ``"array"``."""
        return self.spec.init if isinstance(self.spec.init, str) else "array"

    @property
    def k(self) -> float:
        """Frequency scale."""
        return self.spec.k

    @property
    def cells(self) -> int:
        """Number of cells."""
        return self.spec.cells

    @property
    def scheme(self) -> str:
        """The scheme used (with a sieve other than all ones the first-order scheme is the
        local Lax–Friedrichs one)."""
        return self.spec.chosen_scheme()

    @property
    def closure(self) -> str:
        """Flux closure."""
        return self.spec.closure

    @property
    def remix(self) -> float:
        """Remixing q (0 without)."""
        return self.spec.remix

    @property
    def height(self) -> int | None:
        """Rows N of the column (finite depth, or the depth of the remixing); None for the
        N → ∞ limit."""
        return self.spec.height

    @property
    def sieve(self) -> np.ndarray:
        """(species, species) the sieve used (all ones but for a mixture given one)."""
        return readonly(self.spec.sieve_argument())

    @property
    def mass(self) -> np.ndarray:
        """(len(tau),) conserved amount ∫ u φ dζ of the smallest species (∫ φ dζ without a
        velocity) at each time."""
        return self.phi @ self.weights

    @property
    def masses(self) -> np.ndarray:
        """(len(tau), species) ∫ x_i dζ of every species at each time."""
        return self.fractions @ self.weights

    # --- comparing and showing -------------------------------------------------------------

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Solution):
            return NotImplemented
        return (
            self.spec == other.spec
            and all(_same_bits(getattr(self, n), getattr(other, n)) for n in _ARRAYS)
            and _same_bits(
                np.array([self.phi0, self.diffusion]), np.array([other.phi0, other.diffusion])
            )
            and _same_bits(np.array(self.peclet, dtype=float), np.array(other.peclet, dtype=float))
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return summary(self, _SUMMARY)

    def _repr_html_(self) -> str:
        return html_summary(self, _SUMMARY)

    def to_xarray(self) -> xarray.Dataset:
        """The solution as an :class:`xarray.Dataset`.

        ``concentration`` has dims ``("species", "tau", "zeta")`` (species 0 the smallest;
        ``species_label`` names each); ``edges`` (dim ``"edge"``), ``weights`` (``"zeta"``) and
        ``frequencies`` (``"interface"``) are variables; the attributes hold the spec
        (``kinsieve._xarray.spec_from_attrs(SolveSpec, ds) == sol.spec``), ``phi0``,
        ``diffusion`` and, with remixing, ``peclet``.
        """
        xr = xarray_module()
        extra: dict[str, float] = {"phi0": self.phi0, "diffusion": self.diffusion}
        if self.peclet is not None:
            extra["peclet"] = self.peclet
        return xr.Dataset(
            {
                "concentration": (("species", "tau", "zeta"), np.asarray(self.concentrations)),
                "edges": (("edge",), np.asarray(self.edges)),
                "weights": (("zeta",), np.asarray(self.weights)),
                "frequencies": (("interface",), np.asarray(self.frequencies)),
            },
            coords={
                "species": np.arange(self.n_species),
                "species_label": (("species",), list(self.species_labels)),
                "tau": np.asarray(self.tau),
                "zeta": np.asarray(self.zeta),
            },
            attrs=spec_attrs(self.spec, **extra),
        )

    def plot(self, ax: Axes | None = None, *, species: int | str = 0, **kwargs: Any) -> Axes:
        """One species' fraction over (τ, ζ) cell by cell: τ across, ζ up, labelled colour bar.

        Parameters
        ----------
        ax
            Axes to draw on; a new figure when None.
        species
            Which species, as ``sel``/``isel`` pick one on the ``species`` axis of
            :meth:`to_xarray`: a label of :attr:`species_labels` (``"small"``/``"large"``
            for a binary column) or an index (0 = the smallest: φ).
        **kwargs
            Passed to :func:`kinsieve.plotting.phi_map` (``title``, ``cmap``, ...).

        Returns
        -------
        matplotlib.axes.Axes
        """
        if isinstance(species, str):
            species = self.species_labels.index(
                _validate.choice("species", species, self.species_labels)
            )
        species = _validate.integer("species", species, minimum=0, maximum=self.n_species - 1)
        title = f"continuum: {display_name(self.profile)}, {self.closure}, {self.scheme}"
        title += f", {self.cells} cells"
        if species > 0:
            title += f", species {species} ({self.species_labels[species]})"
        kwargs.setdefault("title", title)
        return plotting.phi_map(self.tau, self.zeta, self.concentrations[species], ax=ax, **kwargs)


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two arrays hold the same values bit for bit (NaN equal to itself)."""
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
