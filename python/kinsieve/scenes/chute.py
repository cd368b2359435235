"""Steady chute maps φ(x, z), the inlet on the left (Gray & Thornton's Fig. 2.8 redone, and the
thesis's Figs. 4.5C–4.9 as the chutes their captions describe).

One column per panel (velocity, φ0); the automaton on rows of equal flux in the first row of
axes, the continuum of each closure below. Under the constant law Gray & Thornton's
closed-form shocks are drawn over every map, with the automaton's exact current and in their
own mean-field form.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .. import continuum, exact
from ..chute import ChuteSpec, chute
from ..chute.result import chute_map, segregation_length, shock_shares
from ..compare import SEGREGATED
from ..profiles import display_name
from ._context import RunContext
from ._layout import THEORY_STYLE, add_colorbar, closure_name, figure_grid, theory_legend
from .model import Scene, chute_fields

#: Independent automaton runs of each panel (each on columns // CHUTE_REPLICAS columns).
CHUTE_REPLICAS = 4
#: Gray & Thornton's shocks are drawn in both forms: the automaton's exact current and theirs.
CLOSED_FORMS = ("automaton", "mean_field")
#: Panels side by side before the next (velocity, φ0) pairs start a new block of rows.
PANELS_PER_ROW = 4


def render_chute(context: RunContext):
    """The figure, arrays, numbers and differences of a ``"chute"`` scene."""
    s = context.scene
    closures = s.continuum_spec.closures
    sources = 1 + len(closures)
    columns = min(len(s.panels), PANELS_PER_ROW)
    blocks = -(-len(s.panels) // columns)
    figure = figure_grid(columns, sources * blocks, height=2.6)
    grid = figure.add_gridspec(sources * blocks, columns)
    figure.suptitle(s.title)
    arrays: dict[str, np.ndarray] = {}
    numbers: dict[str, Any] = {"panels": []}
    axes = []
    for c, (velocity, phi0) in enumerate(s.panels):
        spec = _panel_spec(context, velocity, phi0, closures[0])
        res = chute(spec)
        maps = [("automaton", res.phi)]
        entry = _panel_numbers(spec, res)
        for closure in closures:
            sol = res.continuum if closure == spec.closure else _continuum(spec, closure, res.x)
            maps.append((closure, sol))
            key = "automaton_closure" if closure == "automaton" else closure
            entry[f"segregation_length_{key}"] = segregation_length(res.x, sol)
        for r, (source, phi) in enumerate(maps):
            ax = figure.add_subplot(grid[(c // columns) * sources + r, c % columns])
            name = "automaton" if r == 0 else f"continuum, {closure_name(source)}"
            title = f"{display_name(velocity)}, φ0 = {phi0:.0%}\n{name}"
            chute_map(res.x, spec.profile, phi, ax=ax, colorbar=False, title=title)
            _overlay_closed_form(ax, spec, res.x)
            axes.append(ax)
            label = "automaton" if r == 0 else f"continuum_{source}"
            arrays[f"{label}/phi_{c}"] = np.asarray(phi, dtype=np.float32)
        arrays[f"x_{c}"] = res.x
        arrays[f"z_{c}"] = res.z
        numbers["panels"].append(entry)
    add_colorbar(figure, axes)
    drawn = {"exact"} if s.law == "constant" else set()
    theory_legend(figure, drawn, closures=CLOSED_FORMS)
    return figure, arrays, numbers, _differences(s)


def _panel_spec(context: RunContext, velocity: str, phi0: float, closure: str) -> ChuteSpec:
    """The chute of one panel at the scene's sizes, seeded by the panel."""
    s = context.scene
    fields = chute_fields(s, velocity, phi0)
    base = ChuteSpec(**fields, height=s.height, columns=1)
    return ChuteSpec(
        **fields,
        height=s.height,
        columns=max(1, s.columns // CHUTE_REPLICAS),
        replicas=CHUTE_REPLICAS,
        seed=context.seed(f"{velocity}/{phi0}"),
        cells=s.continuum_spec.map_cells,
        closure=closure,
        record_every=max(1, base.steps() // s.records),
    )


def _continuum(spec: ChuteSpec, closure: str, x: np.ndarray) -> np.ndarray:
    """The continuum map of ``spec`` with ``closure`` at distances ``x``."""
    solve_spec = dataclasses.replace(spec, closure=closure).solve_spec(x)
    return np.asarray(continuum.solve(solve_spec).phi)


def _panel_numbers(spec: ChuteSpec, res: Any) -> dict[str, Any]:
    """The key numbers of one panel: segregation lengths and, under the constant law, the
    shock lines' distance from the closed form with the exact current, in rows."""
    length = res.segregation_length
    entry: dict[str, Any] = {
        "velocity": spec.velocity,
        "phi0": spec.small_fraction(),
        "law": spec.law,
        "segregation_length_automaton": length.automaton,
        "segregation_length_se": length.sem,
        "flux_exact": bool(np.all(res.small_counts == res.small_counts[:, :1])),
    }
    if spec.law == "constant" and spec.init == "balanced":
        phi0 = spec.small_fraction()
        tau_star, _ = exact.triple_point(phi0, closure="automaton", k=spec.k)
        reach = 1.0 - np.sqrt(1.0 - SEGREGATED)  # s = 1 - (1 - τ/τ*)² (homogeneous_segregation)
        entry["segregation_length_closed_form"] = reach * tau_star / spec.segregation_number()
        closed = exact.homogeneous_shocks(
            res.x * spec.segregation_number(), phi0, closure="automaton", k=spec.k
        )
        measured = shock_shares(np.asarray(res.phi), phi0)
        entry["shock_rows_off"] = float(np.abs(measured - np.array(closed)).max() * spec.height)
    return entry


def _overlay_closed_form(ax: Any, spec: ChuteSpec, x: np.ndarray) -> None:
    """Gray & Thornton's shocks over a map, both closures (the constant law only)."""
    if spec.law != "constant" or spec.init != "balanced":
        return
    phi0, sr = spec.small_fraction(), spec.segregation_number()
    velocity = str(spec.velocity)
    for closure in CLOSED_FORMS:
        tau_star, _ = exact.triple_point(phi0, closure=closure, k=spec.k)
        meet = min(tau_star / sr, float(x[-1]))
        distances = np.union1d(x, [meet])
        lines = exact.gray_thornton_shocks(
            distances, phi0, velocity=velocity, slip=spec.slip, sr=sr, closure=closure, k=spec.k
        )
        style = THEORY_STYLE[closure]
        for line in lines:
            ax.plot(distances, line, color=style["color"], ls=style["ls"], lw=style["lw"])
        if tau_star / sr <= x[-1]:
            at = int(np.searchsorted(distances, meet))
            ax.plot([meet], [lines[0][at]], "o", ms=5, mfc=style["color"], mec="white")


def _differences(s: Scene) -> list[str]:
    """Where this picture differs from the thesis's."""
    if s.law == "constant":
        return [
            "Gray & Thornton's mean-field solutions segregate fully at S_r x = 1; the "
            f"automaton's exact current at k = {s.k:g} moves the shocks faster, so its triple "
            "point lies before x = 1 (both closed forms drawn)."
        ]
    return [
        "Drawn over downslope distance x (inlet on the left), not over τ: for a sheared flow "
        "a layer at height z travels u(z) τ, so the Lagrangian (τ, ζ) map is not the chute."
    ]
