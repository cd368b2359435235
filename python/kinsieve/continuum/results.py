"""The results of :func:`kinsieve.continuum.solve`: a binary column and a mixture."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _validate, plotting
from .._repr import summary
from ..profiles import display_name

if TYPE_CHECKING:
    from matplotlib.axes import Axes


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

    def plot(self, ax: Axes | None = None, *, species: int = 0, **kwargs: Any) -> Axes:
        """One species' fraction over (τ, ζ) cell by cell (``ax`` first, as every result's
        ``plot``).

        Parameters
        ----------
        ax
            Axes to draw on; a new figure when None.
        species
            Which species (0 = smallest).
        **kwargs
            Passed to :func:`kinsieve.plotting.phi_map`.

        Returns
        -------
        matplotlib.axes.Axes
        """
        species = _validate.integer("species", species, minimum=0, maximum=self.species - 1)
        kwargs.setdefault("title", f"continuum mixture: species {species}, {self.closure}")
        return plotting.phi_map(self.tau, self.zeta, self.fractions[:, species], ax=ax, **kwargs)
