"""Every figure of kinsieve. Functions take ``ax=None`` and return what they drew on.

This module owns the figure styles (:data:`STYLES`: the ``"screen"`` default and the
``"journal"`` preset), the curve palette (:func:`curve_colours`) and the legend placement
(:func:`legend_outside`) that every figure of the package uses.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

#: Colour map of concentration plots (perceptually uniform).
CMAP = "viridis"
#: Colour map of signed differences (diverging, neutral at 0 with :func:`difference_norm`).
DIFF_CMAP = "RdBu_r"
PHI_LABEL = "φ (fraction of small particles)"
TAU_LABEL = "τ = k t / 2N"
ZETA_LABEL = "ζ (height)"


@dataclass(frozen=True)
class FigureStyle:
    """How figures are sized and lettered.

    Attributes
    ----------
    name : str
        The preset's name (``--style`` of ``kinsieve figures`` and ``kinsieve run``).
    rc : dict
        matplotlib settings applied while a figure is drawn.
    widths : tuple of float or None
        (single column, double column) print widths in inches; None sizes figures for
        screens, :data:`SCREEN_PANEL_WIDTH` inches per panel.
    formats : tuple of str
        Figure formats written when none are asked for (vector formats beside PNG for print).
    min_text_pt : float
        Smallest text size of a figure at its drawn (= print) size, in points.
    """

    name: str
    rc: dict[str, Any] = field(default_factory=dict)
    widths: tuple[float, float] | None = None
    formats: tuple[str, ...] = ("png",)
    min_text_pt: float = 0.0


#: Inches per panel of a screen figure, and its smallest width.
SCREEN_PANEL_WIDTH = 3.8
_SCREEN_MIN_WIDTH = 7.0
#: Smallest panel height of a print figure, in inches (titles and labels need the room).
_PRINT_MIN_PANEL_HEIGHT = 1.9

_SCREEN = FigureStyle("screen", rc={"legend.fontsize": "small"})
_JOURNAL_TEXT_PT = 7.0
_JOURNAL = FigureStyle(
    "journal",
    rc={
        "font.size": 8.0,
        "axes.titlesize": 8.0,
        "axes.labelsize": 8.0,
        "figure.titlesize": 8.5,
        "xtick.labelsize": _JOURNAL_TEXT_PT,
        "ytick.labelsize": _JOURNAL_TEXT_PT,
        "legend.fontsize": _JOURNAL_TEXT_PT,
        "legend.title_fontsize": _JOURNAL_TEXT_PT,
        "lines.linewidth": 1.0,
        "lines.markersize": 3.0,
        "axes.linewidth": 0.6,
        "xtick.major.width": 0.6,
        "ytick.major.width": 0.6,
        "errorbar.capsize": 1.5,
        # Text stays text in vector formats (editable, searchable, embedded as TrueType).
        "pdf.fonttype": 42,
        "svg.fonttype": "none",
    },
    widths=(3.5, 7.2),
    formats=("png", "pdf"),
    min_text_pt=_JOURNAL_TEXT_PT,
)
#: The figure styles, by name: ``"screen"`` (the default) and ``"journal"`` (single and
#: double column widths of 3.5 and 7.2 in, text of at least 7 pt at print size, PDF beside
#: PNG).
STYLES: dict[str, FigureStyle] = {s.name: s for s in (_SCREEN, _JOURNAL)}
#: The style of figures drawn outside :func:`use_style`.
DEFAULT_STYLE = "screen"
_CURRENT: ContextVar[FigureStyle] = ContextVar("figure_style", default=_SCREEN)


def figure_style(name: str) -> FigureStyle:
    """The style ``name`` (one of :data:`STYLES`); a ParameterError naming ``style`` when
    unknown."""
    from . import _validate

    return STYLES[_validate.choice("style", name, tuple(STYLES))]


def current_style() -> FigureStyle:
    """The style figures are drawn in now (see :func:`use_style`)."""
    return _CURRENT.get()


@contextmanager
def use_style(name: str) -> Iterator[FigureStyle]:
    """Draw the figures made inside the ``with`` block in the style ``name``."""
    import matplotlib

    chosen = figure_style(name)
    token = _CURRENT.set(chosen)
    try:
        settings: Any = chosen.rc  # matplotlib's stub lists keys as literals
        with matplotlib.rc_context(settings):
            yield chosen
    finally:
        _CURRENT.reset(token)


def figure_size(widths: Sequence[float], nrows: int, panel_height: float) -> tuple[float, float]:
    """Width and height in inches of a figure of panels of relative ``widths`` in a row and
    ``nrows`` rows, ``panel_height`` inches high each on a screen.

    On a screen each unit of width is :data:`SCREEN_PANEL_WIDTH` inches. In a print style the
    figure takes the single-column width when it is one panel wide, else the double-column
    width, and the panels keep their screen proportions down to a smallest height.
    """
    style = current_style()
    screen_width = max(sum(widths) * SCREEN_PANEL_WIDTH, _SCREEN_MIN_WIDTH - 1.0) + 1.0
    screen_height = panel_height * nrows + 0.6
    if style.widths is None:
        return screen_width, screen_height
    single, double = style.widths
    width = single if sum(widths) <= 1.25 else double
    row = max(panel_height * width / screen_width, _PRINT_MIN_PANEL_HEIGHT)
    return width, row * nrows + 0.4


#: Curve colours for up to six curves: the Okabe–Ito colours without red and black, which
#: :data:`kinsieve.scenes._layout.THEORY_STYLE` keeps for theory lines.
CURVE_COLOURS = ("#0072B2", "#E69F00", "#009E73", "#56B4E9", "#CC79A7", "#8C564B")
#: The colour map sampled for more curves (it has no red and ends before its pale yellow).
_MANY_CURVES_CMAP = "viridis"
_MANY_CURVES_RANGE = (0.0, 0.88)


def curve_colours(n: int) -> list[Any]:
    """``n`` distinct colours, one per curve: :data:`CURVE_COLOURS` when they suffice, else
    ``n`` evenly spaced samples of a perceptually uniform colour map (never a repeated
    cycle)."""
    if n <= len(CURVE_COLOURS):
        return list(CURVE_COLOURS[:n])
    import matplotlib

    cmap = matplotlib.colormaps[_MANY_CURVES_CMAP]
    return [cmap(x) for x in np.linspace(*_MANY_CURVES_RANGE, n)]


def legend_outside(ax: Axes, *, where: str = "right", **kwargs: Any) -> Any:
    """A legend of ``ax`` outside its axes, so it covers no data: to the right of the panel
    (``where="right"``) or under its x label (``"below"``). Returns the Legend."""
    if where == "right":
        kwargs.setdefault("loc", "center left")
        kwargs.setdefault("bbox_to_anchor", (1.02, 0.5))
    elif where == "below":
        from matplotlib.transforms import ScaledTranslation

        kwargs.setdefault("loc", "upper center")
        kwargs.setdefault("bbox_to_anchor", (0.5, 0.0))
        drop = ScaledTranslation(0.0, -_below_labels_pt() / 72.0, ax.figure.dpi_scale_trans)
        kwargs.setdefault("bbox_transform", ax.transAxes + drop)
    else:
        raise ValueError(f"where must be 'right' or 'below', got {where!r}")
    kwargs.setdefault("borderaxespad", 0.0)
    return ax.legend(**kwargs)


def legend_columns(wanted: int) -> int:
    """Columns of a legend under one panel: ``wanted`` on screens, one in print, where a
    panel is too narrow for more."""
    return wanted if current_style().widths is None else 1


def _below_labels_pt() -> float:
    """How far the tick labels and the x label of an Axes reach below it, in points."""
    import matplotlib
    from matplotlib.font_manager import FontProperties

    rc: Any = matplotlib.rcParams

    def size(key: str) -> float:
        return FontProperties(size=rc[key]).get_size_in_points()

    ticks = rc["xtick.major.size"] + rc["xtick.major.pad"] + 1.2 * size("xtick.labelsize")
    return ticks + rc["axes.labelpad"] + 1.3 * size("axes.labelsize") + 2.0


def _axes(ax: Axes | None) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    return ax


def phi_norm(vmin: float = 0.0, vmax: float = 1.0) -> Normalize:
    """The fixed linear colour scale of every φ map: [0, 1] unless told otherwise.

    A continuous norm, not levels: φ = 0 and φ = 1e-26 differ in colour only as much as the
    colour map resolves them, and no value sits on a level boundary.
    """
    from matplotlib.colors import Normalize

    return Normalize(vmin=vmin, vmax=vmax)


def difference_norm(values: np.ndarray, *, floor: float = 1e-6) -> Normalize:
    """A colour scale for a signed difference: symmetric about 0, so 0 is the neutral colour of
    :data:`DIFF_CMAP` and equal excesses of either sign look equally strong."""
    finite = np.abs(np.asarray(values, dtype=float))
    finite = finite[np.isfinite(finite)]
    limit = max(float(finite.max()) if finite.size else 0.0, floor)
    return phi_norm(-limit, limit)


def phi_map(
    tau: np.ndarray,
    zeta: np.ndarray,
    phi: np.ndarray,
    *,
    ax: Axes | None = None,
    title: str | None = None,
    cmap: str = CMAP,
    norm: Normalize | None = None,
    colorbar: bool = True,
    label: str = PHI_LABEL,
) -> Axes:
    """φ over (τ, ζ) as it is: one cell per record and per row, τ across, ζ up.

    The values are drawn unsmoothed (``pcolormesh``, each cell centred on its record time and
    row height) on a fixed, continuous colour scale, so the picture shows no structure the data
    do not have (no contour levels, no staircases, no false slivers at level boundaries).

    Parameters
    ----------
    tau : (n,) array
        Record times, increasing.
    zeta : (m,) array
        Row (or cell) centre heights, increasing.
    phi : (n, m) array
        φ at each time (rows) and height (columns).
    ax
        Axes to draw on; a new figure when None.
    title
        Axes title.
    cmap
        Colour map (perceptually uniform :data:`CMAP` by default; :data:`DIFF_CMAP` for
        differences).
    norm
        Colour scale; :func:`phi_norm` ([0, 1]) by default, :func:`difference_norm` for a
        signed difference.
    colorbar
        Draw a colour bar labelled ``label`` next to the Axes.
    label
        Colour-bar label.

    Returns
    -------
    matplotlib.axes.Axes
        The Axes; the drawn mesh is the last of ``ax.collections`` (its array is ``phi.T``).
    """
    ax = _axes(ax)
    phi = np.asarray(phi, dtype=float)
    tau = np.asarray(tau, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    if phi.shape != (len(tau), len(zeta)):
        raise ValueError(f"phi must have shape (len(tau), len(zeta)), got {phi.shape}")
    if len(tau) < 2:
        raise ValueError("a φ map needs at least two times (record_every too large?)")
    mesh = ax.pcolormesh(
        tau, zeta, phi.T, shading="nearest", cmap=cmap, norm=norm or phi_norm(), rasterized=True
    )
    ax.set_xlabel(TAU_LABEL)
    ax.set_ylabel(ZETA_LABEL)
    ax.set_xlim(float(tau[0]), float(tau[-1]))
    ax.set_ylim(0.0, 1.0)
    if title:
        ax.set_title(title)
    if colorbar:
        ax.figure.colorbar(mesh, ax=ax, label=label)
    return ax


#: The former name of :func:`phi_map` (filled contours were replaced by the data as they are).
phi_contour = phi_map


def profile_lines(
    zeta: np.ndarray,
    curves: dict[str, np.ndarray],
    *,
    ax: Axes | None = None,
    title: str | None = None,
    **style: Any,
) -> Axes:
    """φ(ζ) curves on one Axes, φ across and ζ up, one line per entry of ``curves``."""
    ax = _axes(ax)
    colours = curve_colours(len(curves))
    for (name, phi), colour in zip(curves.items(), colours, strict=True):
        ax.plot(phi, zeta, label=name, **{"color": colour, **style})
    ax.set_xlabel(PHI_LABEL)
    ax.set_ylabel(ZETA_LABEL)
    ax.set_xlim(-0.02, 1.02)
    ax.set_ylim(0.0, 1.0)
    if title:
        ax.set_title(title)
    legend_outside(ax)
    return ax


def new_figure(nrows: int = 1, ncols: int = 1, **kwargs: Any) -> tuple[Figure, Any]:
    """A figure with a grid of Axes, constrained layout."""
    import matplotlib.pyplot as plt

    kwargs.setdefault("layout", "constrained")
    return plt.subplots(nrows, ncols, **kwargs)
