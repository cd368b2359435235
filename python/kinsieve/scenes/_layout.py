"""Figure layout shared by the scene renderers: grids, colour bars, panel labels."""

from __future__ import annotations

from typing import Any, Literal, TypedDict

import numpy as np

from .. import compare, continuum, exact, plotting
from ..profiles import display_name

#: The key of the exact-current continuum at the automaton's finite depth N (``continuum.solve``
#: with ``height=N``), drawn beside the closures' N → ∞ limits where a figure compares them.
FINITE_DEPTH = "automaton_finite_depth"

#: How figures name the continuum closures (and the finite-depth continuum).
CLOSURE_NAMES = {
    "automaton": "automaton's exact current",
    "mean_field": "mean field (thesis)",
    FINITE_DEPTH: "exact current, finite depth",
}
_SHORT_NAMES = {
    "automaton": "exact current",
    "mean_field": "mean field",
    FINITE_DEPTH: "exact current, finite depth",
}


class TheoryStyle(TypedDict):
    """How one theory overlay is drawn: matplotlib colour, line style and width."""

    color: str
    ls: Literal["-", "--", "-.", ":"] | tuple[float, tuple[float, ...]]
    lw: float


#: Line style of each theory overlay, by closure: thin and broken, so the data under a line
#: show between its dashes, in colours no data curve uses (:data:`kinsieve.plotting.CURVE_COLOURS`
#: has no red, black or magenta).
THEORY_STYLE: dict[str, TheoryStyle] = {
    "automaton": {"color": "#D62728", "ls": (0, (4.0, 2.5)), "lw": 0.9},
    "mean_field": {"color": "black", "ls": (0, (1.2, 1.8)), "lw": 1.0},
    FINITE_DEPTH: {"color": "#E0218A", "ls": (0, (5.0, 1.5, 1.2, 1.5)), "lw": 0.9},
}


def add_colorbar(
    figure: Any,
    axes: Any,
    *,
    label: str = plotting.PHI_LABEL,
    norm: Any = None,
    cmap: str = plotting.CMAP,
) -> None:
    """One labelled colour bar for several panels drawn on the same scale (``norm``, ``cmap``;
    φ's fixed [0, 1] scale by default)."""
    from matplotlib.cm import ScalarMappable

    mappable = ScalarMappable(norm or plotting.phi_norm(), cmap=cmap)
    figure.colorbar(mappable, ax=axes, label=label, shrink=0.9)


def panel_label(profile: str, phi0: float) -> str:
    """A panel title: the profile's display name and φ0."""
    return f"{display_name(profile)}, φ0 = {phi0:.0%}"


def closure_name(closure: str, *, short: bool = False) -> str:
    """The display name of a continuum closure (``short``: without the source)."""
    if short:
        return _SHORT_NAMES.get(closure, closure)
    return CLOSURE_NAMES.get(closure, closure)


def theory_kwargs(closure: str) -> dict[str, Any]:
    """The matplotlib line keywords of ``closure``'s theory lines (:data:`THEORY_STYLE`)."""
    style = THEORY_STYLE[closure]
    return {"color": style["color"], "ls": style["ls"], "lw": style["lw"]}


def _theory_line(ax: Any, tau: Any, zeta: Any, closure: str, **extra: Any) -> None:
    ax.plot(tau, zeta, **theory_kwargs(closure), **extra)


def overlay_exact_shocks(
    ax: Any, phi0: float, k: float, tau_end: float, closures: tuple[str, ...]
) -> None:
    """The closed-form constant-f shocks of a uniform start (``kinsieve.exact``) for each
    closure, up to ``tau_end``, with their triple point marked."""
    for closure in closures:
        t_meet, z_meet = exact.triple_point(phi0, closure=closure, k=k)
        tau = np.union1d(np.linspace(0.0, tau_end, 2), [min(t_meet, tau_end)])
        bottom, top = exact.homogeneous_shocks(tau, phi0, closure=closure, k=k)
        _theory_line(ax, tau, bottom, closure)
        _theory_line(ax, tau[tau <= t_meet], top[tau <= t_meet], closure)
        if t_meet <= tau_end:
            colour = THEORY_STYLE[closure]["color"]
            # Hollow: the data at the meeting stay visible inside the ring.
            ax.plot([t_meet], [z_meet], "o", ms=5, mfc="none", mec=colour, mew=1.0, zorder=5)


def remixing_continuum(sol: continuum.Solution) -> dict[str, Any]:
    """What a scene's report says of a continuum ``sol`` it draws with remixing: its closure,
    q, N and the diffusion it reports (for closure ``"automaton"`` the remixing rule's own at
    φ = ½ and the profile's largest f, :func:`kinsieve.exact.remix_rule_diffusivity`; it
    depends on φ and f), beside the mean field's D = q/(kN)."""
    spec = sol.spec
    assert spec.height is not None  # remixing comes with a height
    return {
        "closure": spec.closure,
        "remix": spec.remix,
        "height": spec.height,
        "diffusion": sol.diffusion,
        "diffusion_mean_field": exact.remix_diffusivity(spec.height, k=spec.k, remix=spec.remix),
    }


def remixing_label(entry: dict[str, Any]) -> str:
    """:func:`remixing_continuum`'s ``entry`` in a few words, for a title or a table cell:
    q, the closure and the D it reports."""
    remix, closure, diffusion = entry["remix"], entry["closure"], entry["diffusion"]
    return f'remix q = {remix:g}, closure "{closure}", D = {diffusion:.4g}'


def remixing_note(entry: dict[str, Any]) -> str:
    """The report's sentence on :func:`remixing_continuum`'s ``entry`` (either closure)."""
    if entry["closure"] == "mean_field":
        return (
            f'With remixing q = {entry["remix"]:g} the continuum (closure "mean_field") adds '
            f"the mean field's diffusion to the thesis's current, D = q/(kN) = "
            f"{entry['diffusion']:.4g} (N = {entry['height']})."
        )
    return (
        f'With remixing q = {entry["remix"]:g} the continuum (closure "automaton") takes the '
        "remixing rule's exact current and its own collective diffusion, "
        f"D = {entry['diffusion']:.4g} at φ = ½ and the largest f (N = {entry['height']}; the "
        f"mean field's q/(kN) would be {entry['diffusion_mean_field']:.4g})."
    )


def overlay_continuum_bottom_shock(
    ax: Any,
    profile: str,
    phi0: float,
    k: float,
    tau: np.ndarray,
    cells: int = 400,
    remix: float = 0.0,
    height: int | None = None,
    *,
    top: bool = False,
) -> continuum.Solution:
    """The bottom shock of the continuum with the automaton's exact current (where φ, going
    up from the base, first falls below (1 + φ0)/2), for profiles without a closed form and
    for every profile with remixing (``remix`` q of a column of ``height`` rows: the current
    and diffusion of the remixing rule); ``top`` adds the top front (where φ, going down from
    the surface, first rises above φ0/2), for profiles under which neither front is a shock
    leaving a wall."""
    sol = continuum.solve(
        phi0=phi0,
        profile=profile,
        k=k,
        cells=cells,
        tau=np.asarray(tau),
        closure="automaton",
        remix=remix,
        height=height if remix > 0.0 else None,
    )
    both = compare.fronts(np.asarray(sol.zeta), np.asarray(sol.phi), phi0)
    bottom, upper = both[:, 0], both[:, 1]
    _theory_line(ax, np.asarray(sol.tau), np.where(bottom > 0, bottom, np.nan), "automaton")
    if top:
        _theory_line(ax, np.asarray(sol.tau), np.where(upper < 1, upper, np.nan), "automaton")
    return sol


def theory_legend(
    figure: Any,
    drawn: set[str],
    closures: tuple[str, ...] = ("automaton", "mean_field"),
    *,
    ax: Any = None,
    point: str = "triple point",
) -> None:
    """A legend naming each overlay in ``drawn``: ``"exact"`` (:func:`overlay_exact_shocks`
    of ``closures``), ``"bottom"`` and ``"fronts"`` (:func:`overlay_continuum_bottom_shock`
    without and with ``top``). One entry per line style: the closed-form shocks and the
    continuum's fronts of the exact current share one. Below the panels (a figure legend),
    or below ``ax`` when the overlays are on that panel alone; off the data either way.
    ``point`` names the marks where two shocks meet."""
    from matplotlib.lines import Line2D

    what: dict[str, list[str]] = {}
    if "exact" in drawn:
        for closure in closures:
            what.setdefault(closure, []).append("closed-form shocks")
    if "bottom" in drawn:
        what.setdefault("automaton", []).append("continuum bottom shock")
    if "fronts" in drawn:
        what.setdefault("automaton", []).append("continuum fronts ((1 + φ0)/2 and φ0/2)")
    handles = [
        Line2D([], [], **theory_kwargs(c), label=f"{closure_name(c)}: {' and '.join(kinds)}")
        for c, kinds in what.items()
    ]
    if "exact" in drawn:
        handles += [
            Line2D(
                [],
                [],
                ls="",
                marker="o",
                mfc="none",
                mec=THEORY_STYLE[closure]["color"],
                label=f"{point}, {closure_name(closure, short=True)}",
            )
            for closure in closures
        ]
    if not handles:
        return
    if ax is not None:
        plotting.legend_outside(ax, where="below", handles=handles)
        return
    ncol = min(len(handles), 2 if figure.get_figwidth() < 10 else 4)
    figure.legend(handles=handles, loc="outside lower center", ncol=ncol)


def figure_grid(ncols: int, nrows: int, *, wide: list[float] | None = None, height: float = 3.6):
    """An empty figure sized for ``nrows × ncols`` panels (``wide``: relative column widths)
    in the current style (:func:`kinsieve.plotting.figure_size`)."""
    import matplotlib.pyplot as plt

    size = plotting.figure_size(wide or [1.0] * ncols, nrows, height)
    return plt.figure(figsize=size, layout="constrained")


def wrapped_title(figure: Any, text: str) -> None:
    """A figure title broken into lines that fit the figure's width (a long subtitle would
    otherwise be clipped at the edges of a narrow figure)."""
    import textwrap

    import matplotlib

    points = matplotlib.font_manager.FontProperties(
        size=matplotlib.rcParams["figure.titlesize"]
    ).get_size_in_points()
    # An average glyph is about half as wide as the font is high.
    per_line = max(20, int(figure.get_figwidth() * 72 / (0.55 * points)))
    lines = [textwrap.fill(part, per_line) for part in text.split("\n")]
    figure.suptitle("\n".join(lines))


def unique(items: list[str]) -> list[str]:
    """The items in first-seen order, each once."""
    seen: dict[str, None] = {}
    for item in items:
        seen.setdefault(item, None)
    return list(seen)
