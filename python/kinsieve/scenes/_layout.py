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
    """How one theory overlay is drawn: matplotlib colour, line style and width, outline."""

    color: str
    ls: Literal["-", "--", "-.", ":"]
    lw: float
    outline: str


#: Line style of each theory overlay, by closure (readable on every colour of the φ map: a
#: contrasting outline around each line).
THEORY_STYLE: dict[str, TheoryStyle] = {
    "automaton": {"color": "tab:red", "ls": "-", "lw": 1.4, "outline": "white"},
    "mean_field": {"color": "black", "ls": "--", "lw": 1.2, "outline": "white"},
    FINITE_DEPTH: {"color": "tab:blue", "ls": "-.", "lw": 1.4, "outline": "white"},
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


def _theory_line(ax: Any, tau: Any, zeta: Any, closure: str, **extra: Any) -> None:
    from matplotlib import patheffects

    style = THEORY_STYLE[closure]
    effects = [patheffects.withStroke(linewidth=style["lw"] + 1.6, foreground=style["outline"])]
    ax.plot(
        tau,
        zeta,
        path_effects=effects,
        color=style["color"],
        ls=style["ls"],
        lw=style["lw"],
        **extra,
    )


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
            ax.plot([t_meet], [z_meet], "o", ms=6, mfc=colour, mec="white", zorder=5)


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


def remixing_note(entry: dict[str, Any]) -> str:
    """The report's sentence on :func:`remixing_continuum`'s ``entry``."""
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
) -> continuum.Solution:
    """The bottom shock of the continuum with the automaton's exact current (where φ, going
    up from the base, first falls below (1 + φ0)/2), for profiles without a closed form and
    for every profile with remixing (``remix`` q of a column of ``height`` rows: the current
    and diffusion of the remixing rule)."""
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
    bottom = compare.fronts(np.asarray(sol.zeta), np.asarray(sol.phi), phi0)[:, 0]
    _theory_line(ax, np.asarray(sol.tau), np.where(bottom > 0, bottom, np.nan), "automaton")
    return sol


def theory_legend(
    figure: Any, drawn: set[str], closures: tuple[str, ...] = ("automaton", "mean_field")
) -> None:
    """A figure legend (below the panels, off the data) naming each overlay in ``drawn``:
    ``"exact"`` (:func:`overlay_exact_shocks` of ``closures``) and ``"bottom"``
    (:func:`overlay_continuum_bottom_shock`)."""
    from matplotlib.lines import Line2D

    def line(closure: str, label: str) -> Line2D:
        style = THEORY_STYLE[closure]
        return Line2D(
            [],
            [],
            color=style["color"],
            ls=style["ls"],
            lw=style["lw"],
            label=f"{label}, {closure_name(closure)}",
        )

    def point(closure: str) -> Line2D:
        colour = THEORY_STYLE[closure]["color"]
        return Line2D(
            [],
            [],
            ls="",
            marker="o",
            mfc=colour,
            mec="white",
            label=f"triple point, {closure_name(closure)}",
        )

    handles = []
    if "exact" in drawn:
        for closure in closures:
            handles += [line(closure, "closed-form shocks"), point(closure)]
    if "bottom" in drawn:
        handles.append(line("automaton", "continuum bottom shock"))
    if handles:
        ncol = 2 if figure.get_figwidth() < 10 else len(handles)
        figure.legend(handles=handles, loc="outside lower center", ncol=ncol, fontsize="small")


def figure_grid(ncols: int, nrows: int, *, wide: list[float] | None = None, height: float = 3.6):
    """An empty figure sized for ``nrows × ncols`` panels (``wide``: relative column widths)."""
    import matplotlib.pyplot as plt

    width = sum(wide) * 3.8 if wide else ncols * 3.8
    return plt.figure(figsize=(max(width, 6.0) + 1.0, height * nrows + 0.6), layout="constrained")


def unique(items: list[str]) -> list[str]:
    """The items in first-seen order, each once."""
    seen: dict[str, None] = {}
    for item in items:
        seen.setdefault(item, None)
    return list(seen)
