"""Put an automaton run and a continuum solution on one grid and measure how far apart they are.

Rows are averaged in adjacent pairs (0, 1), (2, 3), ... before comparing, and the continuum's
cell averages are integrated over the same pairs of rows. This only halves the resolution (and
the sampling noise of each value): the column-averaged φ does not stagger between even and odd
rows. At every step half of the columns try the even bonds and half the odd ones, so the
densities ρ ± J/2 of the sending and receiving sublattices, which a single column in one phase
shows, average out over the ensemble. Times must match: solve the continuum at ``run.tau``
(:func:`continuum_for` does that with the run's own profile, k and start).

Fronts: the bottom front is where φ, going up from the base, first falls below ``(1 + φ0)/2``
(the top of the pure-small layer); the top front is where φ, going down from the surface,
first rises above ``φ0 / 2`` (the bottom of the pure-large layer). Both are interpolated
linearly between pair centres; they are the two shocks of a constant profile.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, overload

import numpy as np

from . import continuum, plotting
from ._repr import html_summary, summary
from ._xarray import spec_attrs, spec_from_attrs, xarray_module
from .continuum import SolveSpec
from .profiles import PROFILE_NAMES
from .run import Run
from .spec import RunSpec

if TYPE_CHECKING:
    import xarray
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: The panels of :meth:`Comparison.plot`, in the order of the four-panel figure.
PANELS = ("automaton", "continuum", "difference", "fronts")
#: The degree of segregation (:func:`segregation_degree`) at which a column counts as segregated.
SEGREGATED = 0.9
#: What a printed Comparison shows (and its notebook table).
_SUMMARY = ("height", "phi0", "mean_l1", "automaton")


@dataclass(frozen=True, eq=False)
class Comparison:
    """An automaton run and a continuum solution on the same grid.

    Attributes
    ----------
    tau : (n,) float64
        Common times.
    zeta : (m,) float64
        Centres of the row pairs, m = height // 2.
    automaton, continuum : (n, m) float64
        Pair-averaged φ of the run and of the solution.
    l1 : (n,) float64
        ∫ abs(automaton - continuum) dζ at each time.
    mean_l1 : float
        Mean of ``l1`` over the times.
    fronts_automaton, fronts_continuum : (n, 2) float64
        Bottom and top fronts (see the module notes) of each, in ζ.
    phi0 : float
        Mean fraction used for the front levels.
    height : int
        Rows of the run (one row is 1/height in ζ).
    run_spec : RunSpec or None
        The spec of the compared run (``kinsieve.simulate(run_spec)`` runs it again).
    solve_spec : SolveSpec or None
        The spec of the compared solution (``kinsieve.continuum.solve(solve_spec)`` solves it
        again), so ``compare(simulate(c.run_spec), continuum.solve(c.solve_spec))`` makes the
        Comparison ``c`` again.
    """

    tau: np.ndarray
    zeta: np.ndarray
    automaton: np.ndarray
    continuum: np.ndarray
    l1: np.ndarray
    mean_l1: float
    fronts_automaton: np.ndarray
    fronts_continuum: np.ndarray
    phi0: float
    height: int
    run_spec: RunSpec | None = None
    solve_spec: SolveSpec | None = None

    def __repr__(self) -> str:
        return summary(self, _SUMMARY)

    def _repr_html_(self) -> str:
        return html_summary(self, _SUMMARY)

    @property
    def front_gap_rows(self) -> np.ndarray:
        """(n, 2) absolute difference of the fronts, in rows (bottom, top)."""
        return np.abs(self.fronts_automaton - self.fronts_continuum) * self.height

    def to_xarray(self) -> xarray.Dataset:
        """Both profiles on their common grid and the distances between them, as a labelled
        :class:`xarray.Dataset` that holds everything the Comparison does.

        Variables: ``automaton`` and ``continuum`` (pair-averaged φ) over (``tau``, ``zeta``),
        ``l1`` over ``tau``, ``fronts_automaton``, ``fronts_continuum`` and ``front_gap_rows``
        over (``tau``, ``front``); coordinates ``tau``, ``zeta`` (row-pair centres) and
        ``front`` (``"bottom"``, ``"top"``). Attributes: the run's spec (as
        :func:`kinsieve._xarray.spec_attrs` writes it; absent for a Comparison made without
        one), ``solve_spec`` (JSON text of :attr:`solve_spec`'s ``to_dict``, absent without
        one), ``mean_l1``, ``phi0`` and ``height``. :meth:`from_xarray` turns the dataset,
        also one written to NetCDF and read back, into this Comparison again.

        Returns
        -------
        xarray.Dataset
        """
        xr = xarray_module()
        grid = ("tau", "zeta")
        by_front = ("tau", "front")
        data = {
            "automaton": (grid, self.automaton, {"long_name": "automaton φ, row pairs"}),
            "continuum": (grid, self.continuum, {"long_name": "continuum φ, row pairs"}),
            "l1": ("tau", self.l1, {"long_name": "∫ |automaton − continuum| dζ"}),
            "fronts_automaton": (by_front, self.fronts_automaton),
            "fronts_continuum": (by_front, self.fronts_continuum),
            "front_gap_rows": (by_front, self.front_gap_rows, {"units": "rows"}),
        }
        coords = {"tau": self.tau, "zeta": self.zeta, "front": ["bottom", "top"]}
        return xr.Dataset(data, coords=coords, attrs=self._attrs())  # type: ignore[no-any-return]

    def _attrs(self) -> dict[str, str | int | float]:
        """The dataset attributes: the scalars and the specs of the run and the solution."""
        own: dict[str, str | int | float] = {
            "mean_l1": self.mean_l1,
            "phi0": self.phi0,
            "height": self.height,
        }
        if self.solve_spec is not None:
            own["solve_spec"] = json.dumps(self.solve_spec.to_dict(), sort_keys=True)
        if self.run_spec is None:
            return own
        return spec_attrs(self.run_spec, **own)

    @classmethod
    def from_xarray(cls, dataset: xarray.Dataset) -> Comparison:
        """The Comparison whose :meth:`to_xarray` is ``dataset``.

        Raises
        ------
        ValueError
            When the dataset carries a spec of another engine.
        """
        attrs = dataset.attrs
        run_spec = spec_from_attrs(RunSpec, dataset) if "spec_kind" in attrs else None
        return cls(
            tau=_values(dataset, "tau"),
            zeta=_values(dataset, "zeta"),
            automaton=_values(dataset, "automaton"),
            continuum=_values(dataset, "continuum"),
            l1=_values(dataset, "l1"),
            mean_l1=float(attrs["mean_l1"]),
            fronts_automaton=_values(dataset, "fronts_automaton"),
            fronts_continuum=_values(dataset, "fronts_continuum"),
            phi0=float(attrs["phi0"]),
            height=int(attrs["height"]),
            run_spec=run_spec,
            solve_spec=_solve_spec(attrs),
        )

    @overload
    def plot(self, ax: None = None, *, panel: None = None, fig: Figure | None = None) -> Figure: ...
    @overload
    def plot(self, ax: Axes | None = None, *, panel: str, fig: None = None) -> Axes: ...
    @overload
    def plot(self, ax: Axes, *, panel: str | None = None, fig: None = None) -> Axes: ...

    def plot(
        self, ax: Axes | None = None, *, panel: str | None = None, fig: Figure | None = None
    ) -> Axes | Figure:
        """The thesis's Fig. 4.16 (automaton, continuum, difference, fronts), or one panel of it.

        Parameters
        ----------
        ax
            Axes to draw one panel on (``panel``, the difference map by default). When None
            (and no ``panel``), the four panels on a 2 × 2 grid of ``fig``.
        panel
            One of :data:`PANELS`: ``"automaton"``, ``"continuum"``, ``"difference"``
            (automaton − continuum) or ``"fronts"``; with ``ax=None`` it is drawn on a new
            figure.
        fig
            Figure for the four panels; a new one when None.

        Returns
        -------
        matplotlib.axes.Axes or matplotlib.figure.Figure
            The Axes of the one panel drawn, or the Figure of the four.

        Raises
        ------
        ValueError
            For an unknown ``panel``, or ``fig`` given with ``ax`` or ``panel``.
        """
        if ax is None and panel is None:
            return self._four_panels(fig)
        if fig is not None:
            raise ValueError("fig= is for the four panels; to draw one, pass ax= or panel= alone")
        return self._panel(ax if ax is not None else _new_axes(), panel or "difference")

    def _four_panels(self, fig: Figure | None) -> Figure:
        if fig is None:
            import matplotlib.pyplot as plt

            fig = plt.figure(figsize=(11, 7), layout="constrained")
        for ax, name in zip(fig.subplots(2, 2).ravel(), PANELS, strict=True):
            self._panel(ax, name)
        return fig

    def _panel(self, ax: Axes, name: str) -> Axes:
        if name == "fronts":
            return self._fronts_panel(ax)
        if name == "difference":
            diff = self.automaton - self.continuum
            return plotting.phi_map(
                self.tau,
                self.zeta,
                diff,
                ax=ax,
                title="automaton − continuum",
                cmap=plotting.DIFF_CMAP,
                norm=plotting.difference_norm(diff),
                label="Δφ",
            )
        if name not in PANELS:
            raise ValueError(f"panel must be one of {', '.join(PANELS)}; got {name!r}")
        phi = self.automaton if name == "automaton" else self.continuum
        return plotting.phi_map(self.tau, self.zeta, phi, ax=ax, title=name)

    def _fronts_panel(self, ax: Axes) -> Axes:
        for j, name in enumerate(("bottom", "top")):
            ax.plot(self.tau, self.fronts_automaton[:, j], "o", ms=3, label=f"{name}, automaton")
            ax.plot(self.tau, self.fronts_continuum[:, j], "-", label=f"{name}, continuum")
        ax.set_xlabel(plotting.TAU_LABEL)
        ax.set_ylabel(plotting.ZETA_LABEL)
        ax.set_ylim(0.0, 1.0)
        ax.legend(fontsize="small")
        ax.set_title("fronts")
        return ax


def _new_axes() -> Axes:
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    return ax


def _values(dataset: xarray.Dataset, name: str) -> np.ndarray:
    """A variable or coordinate of ``dataset`` as a float64 array."""
    return np.asarray(dataset[name].values, dtype=np.float64)


def pair_rows(phi: np.ndarray) -> np.ndarray:
    """Average adjacent rows (0, 1), (2, 3), ... of ``(n, height)`` profiles (a lone top row is
    dropped).

    Returns
    -------
    (n, height // 2) numpy.ndarray
    """
    phi = np.atleast_2d(np.asarray(phi, dtype=np.float64))
    pairs = phi.shape[1] // 2
    return 0.5 * (phi[:, 0 : 2 * pairs : 2] + phi[:, 1 : 2 * pairs : 2])


def pair_centres(height: int) -> np.ndarray:
    """Heights ζ of the centres of the row pairs (0, 1), (2, 3), ... of a ``height``-row column:
    ``(2j + 1) / height`` for j < height // 2."""
    return (np.arange(height // 2) + 0.5) * 2.0 / height


def block_average(phi: np.ndarray, factor: int) -> np.ndarray:
    """Average ``factor`` adjacent cells along the last axis (which must divide by ``factor``):
    a fine uniform grid onto a coarser one."""
    phi = np.asarray(phi, dtype=np.float64)
    return phi.reshape(*phi.shape[:-1], phi.shape[-1] // factor, factor).mean(axis=-1)


def onto_pairs(sol: continuum.Solution, height: int) -> np.ndarray:
    """Average a continuum solution over the row pairs of a ``height``-row column.

    The solution's cell averages are integrated exactly (piecewise constant in the conserved
    coordinate, so with a velocity they are u-weighted) over [2i/height, (2i+2)/height].

    Returns
    -------
    (len(sol.tau), height // 2) numpy.ndarray
    """
    pairs = height // 2
    targets = np.arange(pairs + 1) * 2.0 / height
    # Cumulative ∫ φ dζ at the cell edges, interpolated linearly within each cell.
    widths = np.diff(sol.edges)
    cumulative = np.concatenate(
        [np.zeros((sol.phi.shape[0], 1)), np.cumsum(sol.phi * widths, axis=1)], axis=1
    )
    at = np.stack([np.interp(targets, sol.edges, row) for row in cumulative])
    return np.diff(at, axis=1) / np.diff(targets)


def l1_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """∫ abs(a - b) dζ of profiles on one uniform grid of [0, 1] (the mean of abs(a - b) along
    the last axis).

    Returns
    -------
    numpy.ndarray
        One distance per profile: shape ``a.shape[:-1]`` (a 0-d array for 1-D profiles).
    """
    return np.mean(
        np.abs(np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)), axis=-1
    )


def fronts(zeta: np.ndarray, phi: np.ndarray, phi0: float) -> np.ndarray:
    """Bottom and top fronts of ``(n, m)`` profiles at centres ``zeta`` (see module notes).

    Returns
    -------
    (n, 2) numpy.ndarray
        The bottom front is 0 where there is no pure-small layer yet, the top front 1 where
        there is no pure-large layer yet.
    """
    phi = np.atleast_2d(phi)
    out = np.empty((phi.shape[0], 2))
    for i, row in enumerate(phi):
        out[i, 0] = _crossing(zeta, row, (1.0 + phi0) / 2.0, from_top=False, default=0.0)
        out[i, 1] = _crossing(zeta, row, phi0 / 2.0, from_top=True, default=1.0)
    return out


def segregation_degree(phi: np.ndarray) -> np.ndarray:
    """Degree of segregation s(τ) in [0, 1]: 0 at the start, 1 when fully segregated
    (:data:`SEGREGATED` marks "segregated").

    Uses the mean height of the small particles m(τ) = ∫ ζ φ dζ / ∫ φ dζ: s = (m(0) - m) /
    (m(0) - φ̄/2), with φ̄ the mean fraction (a fully segregated column has its small in the
    bottom φ̄, mean height φ̄/2).
    """
    phi = np.atleast_2d(np.asarray(phi, dtype=np.float64))
    zeta = (np.arange(phi.shape[1]) + 0.5) / phi.shape[1]
    mass = phi.sum(axis=1)
    mean_height = (phi @ zeta) / np.where(mass > 0, mass, 1.0)
    mean_fraction = mass[0] / phi.shape[1]
    span = mean_height[0] - mean_fraction / 2.0
    if span <= 0:
        return np.ones_like(mean_height)
    return (mean_height[0] - mean_height) / span


def _crossing(
    zeta: np.ndarray, row: np.ndarray, level: float, *, from_top: bool, default: float
) -> float:
    """First crossing of ``level`` scanning from one end, interpolated between centres."""
    if from_top:
        zeta, row = zeta[::-1], row[::-1]
        beyond = row > level
    else:
        beyond = row < level
    hit = np.flatnonzero(beyond)
    if hit.size == 0 or hit[0] == 0:
        return default
    i = int(hit[0])
    z0, z1, v0, v1 = zeta[i - 1], zeta[i], row[i - 1], row[i]
    return float(z0 + (level - v0) / (v1 - v0) * (z1 - z0))


def compare(run: Run, sol: continuum.Solution) -> Comparison:
    """Compare an automaton run with a continuum solution at the run's record times.

    Parameters
    ----------
    run
        A :class:`kinsieve.Run` (from :func:`kinsieve.simulate`).
    sol
        A :class:`kinsieve.continuum.Solution` solved at ``run.tau`` (any number of cells).

    Returns
    -------
    Comparison

    Raises
    ------
    TypeError
        When ``run`` is not a Run or ``sol`` not a Solution (the order is run, then solution).
    ValueError
        When the times differ or the run has fewer than two rows.
    """
    _check_arguments(run, sol)
    height = int(run.phi.shape[1])
    if height < 2:
        raise ValueError("the run needs at least two rows")
    run_tau = np.asarray(run.tau, dtype=np.float64)
    if sol.tau.shape != run_tau.shape or not np.allclose(sol.tau, run_tau, rtol=1e-12, atol=0):
        raise ValueError(
            "the solution must be solved at the run's times: pass tau=run.tau "
            "(or use kinsieve.compare.continuum_for)"
        )
    automaton = pair_rows(run.phi)
    cont = onto_pairs(sol, height)
    zeta = pair_centres(height)
    l1 = l1_distance(automaton, cont)
    phi0 = float(np.mean(run.phi[0]))
    return Comparison(
        tau=run_tau.copy(),
        zeta=zeta,
        automaton=automaton,
        continuum=cont,
        l1=l1,
        mean_l1=float(l1.mean()),
        fronts_automaton=fronts(zeta, automaton, phi0),
        fronts_continuum=fronts(zeta, cont, phi0),
        phi0=phi0,
        height=height,
        run_spec=run.spec,
        solve_spec=sol.spec,
    )


def _solve_spec(attrs: dict[str, Any]) -> SolveSpec | None:
    """The SolveSpec a Comparison dataset's attributes carry (None where they carry none)."""
    text = attrs.get("solve_spec")
    return None if text is None else SolveSpec.from_dict(json.loads(text))


def continuum_for(run: Run, **kwargs: Any) -> continuum.Solution:
    """Solve the continuum for a run: same swap frequencies, k, start and times.

    With one cell per row (the default) the run's own bond probabilities become the interface
    frequencies, so the two see exactly the same f at the same heights; with another number of
    cells the run's named profile is used.

    Parameters
    ----------
    run
        An automaton run.
    **kwargs
        Passed to :func:`kinsieve.continuum.solve` (``scheme``, ``closure``, ``cells``...).

    Returns
    -------
    kinsieve.continuum.Solution

    Raises
    ------
    TypeError
        When ``run`` is not a Run.
    ValueError
        For a different number of cells with a callable or array profile.
    """
    _check_run("continuum_for", run)
    height = int(run.phi.shape[1])
    kwargs.setdefault("cells", height)
    if "profile" not in kwargs and "velocity" not in kwargs:
        if kwargs["cells"] == height:
            kwargs["profile"] = np.asarray(run.probabilities)
        elif run.profile in PROFILE_NAMES:
            kwargs["profile"] = run.profile
        else:
            raise ValueError(
                "a run with a callable or array profile can only be matched cell for row: "
                "leave cells at the run's height or pass profile="
            )
    kwargs.setdefault("init", "layered" if run.init == "layered" else "balanced")
    kwargs.setdefault("phi0", float(np.mean(run.phi[0])))
    return continuum.solve(k=run.k, tau=run.tau, **kwargs)


def _check_arguments(run: object, sol: object) -> None:
    """compare's two arguments, named by position: swapped or wrong ones would otherwise fail
    later with an AttributeError that says neither."""
    if isinstance(run, continuum.Solution) and isinstance(sol, Run):
        raise TypeError(
            "compare(run, sol) takes the automaton run first and the continuum solution "
            "second; these arguments are the other way round"
        )
    _check_run("compare", run)
    if not isinstance(sol, continuum.Solution):
        raise TypeError(
            "compare: sol (the second argument) must be a kinsieve.continuum.Solution, got "
            f"{type(sol).__name__}"
        )


def _check_run(function: str, run: object) -> None:
    if not isinstance(run, Run):
        raise TypeError(
            f"{function}: run (the first argument) must be a kinsieve.Run, from "
            f"kinsieve.simulate; got {type(run).__name__}"
        )


__all__ = [
    "PANELS",
    "SEGREGATED",
    "Comparison",
    "compare",
    "continuum_for",
    "fronts",
    "l1_distance",
    "onto_pairs",
    "pair_centres",
    "pair_rows",
    "segregation_degree",
]
