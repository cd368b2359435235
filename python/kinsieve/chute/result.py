"""The :class:`ChuteResult`: a steady chute's maps φ(x, z) from the automaton and the continuum,
with its shock lines, outflow and segregation length, and the spec that reproduces it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import compare, plotting
from .._repr import html_summary, summary
from .._search import first_crossing
from .._xarray import spec_attrs, xarray_module
from .spec import ChuteSpec, ChuteVelocity

if TYPE_CHECKING:
    import xarray
    from matplotlib.axes import Axes

#: Axis labels of a chute map.
X_LABEL = "x (downslope, inlet at 0)"
Z_LABEL = "z (height)"
_SUMMARY = ("spec", "phi", "continuum", "segregation_length")


@dataclass(frozen=True)
class SegregationLength:
    """The downslope distance at which the degree of segregation of the small grains' flux
    (:func:`kinsieve.compare.segregation_degree`) reaches 0.9 (:data:`kinsieve.compare.
    SEGREGATED`): the automaton's replica mean and its standard error (NaN with one replica),
    and the continuum's. NaN where not reached."""

    automaton: float
    sem: float
    continuum: float


@dataclass(frozen=True, eq=False)
class ChuteResult:
    """A steady chute flow (see :func:`kinsieve.chute`).

    Attributes
    ----------
    spec : ChuteSpec
        What reproduces this result (seed filled in): ``kinsieve.chute(res.spec)``.
    phi : (len(x), height) float64
        The automaton's φ, the replica mean, row i (of equal volume flux) at height ``z[i]``.
    phi_sem : (len(x), height) float64
        Its standard error over the replicas (NaN with one).
    x : (len(x),) float64
        Downslope distances of the records (x = 0 the inflow).
    z : (height,) float64
        Height of each row, z(ψ̂ᵢ) with ψ̂ᵢ = (i + ½)/N.
    continuum : (len(x), cells) float64
        The continuum's φ at the same distances, cell j at ``continuum_z[j]``.
    continuum_z : (cells,) float64
        Height of each cell centre, z((j + ½)/cells).
    shocks : (2, len(x)) float64
        Heights of the lower and upper shock lines of the automaton (replica mean): its fronts
        (:func:`kinsieve.compare.fronts`) on the rows of equal flux, drawn at their heights.
    shocks_sem : (2, len(x)) float64
        Their standard errors (NaN with one replica), in z.
    continuum_shocks : (2, len(x)) float64
        The same lines of the continuum.
    small_counts : (replicas, len(x)) int64
        Small particles in each cross-section of each replica: the small-particle flux in
        units of one row's flux per column, the inflow's at every x.
    segregation_length : SegregationLength
        Distance to 90% segregation, automaton (with its standard error) and continuum.
    elapsed : float
        Wall time in seconds.
    """

    spec: ChuteSpec
    phi: np.ndarray
    phi_sem: np.ndarray
    x: np.ndarray
    z: np.ndarray
    continuum: np.ndarray
    continuum_z: np.ndarray
    shocks: np.ndarray
    shocks_sem: np.ndarray
    continuum_shocks: np.ndarray
    small_counts: np.ndarray
    segregation_length: SegregationLength
    elapsed: float

    @property
    def outflow(self) -> np.ndarray:
        """The automaton's φ(z) leaving the chute (the last record), one value per row."""
        return self.phi[-1]

    @property
    def continuum_outflow(self) -> np.ndarray:
        """The continuum's φ(z) leaving the chute, one value per cell."""
        return self.continuum[-1]

    def plot(
        self,
        ax: Axes | None = None,
        *,
        source: str = "automaton",
        shocks: bool = True,
        **kwargs: Any,
    ) -> Axes:
        """φ over (x, z), the inlet on the left, with the shock lines drawn over it.

        Parameters
        ----------
        ax
            Axes to draw on; a new figure when None.
        source
            ``"automaton"`` or ``"continuum"``.
        shocks
            Draw that source's shock lines (white).
        **kwargs
            Passed to :func:`kinsieve.plotting.phi_map` (``title``, ``cmap``, ...).

        Returns
        -------
        matplotlib.axes.Axes
        """
        if source not in ("automaton", "continuum"):
            raise ValueError(f"source must be 'automaton' or 'continuum', got {source!r}")
        automaton = source == "automaton"
        phi = self.phi if automaton else self.continuum
        lines = self.shocks if automaton else self.continuum_shocks
        kwargs.setdefault("title", _title(self.spec, source))
        ax = chute_map(self.x, self.spec.profile, phi, ax=ax, **kwargs)
        if shocks:
            for line in lines:
                ax.plot(self.x, line, color="white", linewidth=0.8)
        return ax

    def to_xarray(self) -> xarray.Dataset:
        """The maps, shock lines and counts as an ``xarray.Dataset`` carrying the spec."""
        xr = xarray_module()
        side = ("bottom", "top")
        return xr.Dataset(
            {
                "phi": (("x", "z"), self.phi),
                "phi_sem": (("x", "z"), self.phi_sem),
                "continuum": (("x", "z_continuum"), self.continuum),
                "shocks": (("shock", "x"), self.shocks),
                "shocks_sem": (("shock", "x"), self.shocks_sem),
                "continuum_shocks": (("shock", "x"), self.continuum_shocks),
                "small_counts": (("replica", "x"), self.small_counts),
            },
            coords={"x": self.x, "z": self.z, "z_continuum": self.continuum_z, "shock": list(side)},
            attrs=spec_attrs(
                self.spec,
                segregation_length=self.segregation_length.automaton,
                segregation_length_sem=self.segregation_length.sem,
                continuum_segregation_length=self.segregation_length.continuum,
            ),
        )

    def __repr__(self) -> str:
        return summary(self, _SUMMARY, times="x")

    def _repr_html_(self) -> str:
        return html_summary(self, _SUMMARY, times="x")


def chute_map(
    x: np.ndarray,
    profile: ChuteVelocity,
    phi: np.ndarray,
    *,
    ax: Axes | None = None,
    title: str | None = None,
    colorbar: bool = True,
    cmap: str = plotting.CMAP,
) -> Axes:
    """φ over (x, z) as it is, one cell per record and per row of equal flux.

    Each row is drawn over the heights it holds, z(i/n) to z((i + 1)/n) (so the map reaches
    the bed and the surface however unequal the rows are in z), each record from halfway to
    its neighbours; the colour scale is :func:`kinsieve.plotting.phi_norm`'s.

    Parameters
    ----------
    x : (n_x,) array
        Distances of the records, increasing.
    profile
        The chute's velocity (``spec.profile``), which places the rows.
    phi : (n_x, n) array
        φ on ``n`` rows (or cells) of equal flux.
    ax, title, colorbar, cmap
        As for :func:`kinsieve.plotting.phi_map`.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    rows = phi.shape[1]
    z_edges = profile.height_of(np.arange(rows + 1) / rows)
    mids = 0.5 * (x[1:] + x[:-1])
    x_edges = np.concatenate([[x[0]], mids, [x[-1]]])
    mesh = ax.pcolormesh(
        x_edges, z_edges, np.asarray(phi).T, cmap=cmap, norm=plotting.phi_norm(), rasterized=True
    )
    ax.set_xlabel(X_LABEL)
    ax.set_ylabel(Z_LABEL)
    ax.set_xlim(float(x[0]), float(x[-1]))
    ax.set_ylim(0.0, 1.0)
    if title:
        ax.set_title(title)
    if colorbar:
        ax.figure.colorbar(mesh, ax=ax, label=plotting.PHI_LABEL)
    return ax


def _title(spec: ChuteSpec, source: str) -> str:
    law = "S = k u′" if spec.law == "shear" else f"S_r = {spec.sr:g}"
    name = spec.profile.name
    return f"chute, {source}: {name}, {law}, φ0 = {spec.small_fraction():g}"


def shock_shares(phi: np.ndarray, phi0: float) -> np.ndarray:
    """The flux shares ψ̂ of the lower and upper shock lines of maps on equal rows in ψ̂: the
    fronts of :func:`kinsieve.compare.fronts` (for a homogeneous inflow, the two shocks).

    Returns
    -------
    (2, n) numpy.ndarray
    """
    rows = phi.shape[1]
    return compare.fronts((np.arange(rows) + 0.5) / rows, phi, phi0).T


def segregation_length(x: np.ndarray, phi: np.ndarray) -> float:
    """The first x at which the degree of segregation (:func:`kinsieve.compare.
    segregation_degree`, on rows of equal flux: the mean flux share of the small grains)
    reaches :data:`kinsieve.compare.SEGREGATED`; NaN if never."""
    return first_crossing(x, compare.segregation_degree(phi), compare.SEGREGATED)
