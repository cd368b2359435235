"""Continuum solutions through the shocks (thesis Fig. 4.14) against the closed form."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import compare, continuum, exact, plotting
from . import observe
from ._context import RunContext
from ._layout import (
    add_colorbar,
    closure_name,
    figure_grid,
    overlay_exact_shocks,
    panel_label,
    theory_legend,
)


def render_continuum(context: RunContext):

    s = context.scene
    spec = s.continuum
    assert spec is not None
    panels = s.panels
    closures = spec.closures
    figure = figure_grid(len(panels), len(closures))
    grid = figure.add_gridspec(len(closures), len(panels))
    figure.suptitle(s.title)
    arrays: dict[str, np.ndarray] = {}
    numbers: dict[str, Any] = {"panels": []}
    differences: list[str] = []
    axes = []
    drawn: set[str] = set()
    for r, closure in enumerate(closures):
        for c, (profile, phi0) in enumerate(panels):
            tau = np.linspace(0.0, context.tau_max(profile), s.records + 1)
            sol = continuum.solve(
                phi0=phi0,
                profile=profile,
                k=s.k,
                cells=spec.map_cells,
                tau=tau,
                scheme=spec.scheme,
                closure=closure,
                init="balanced",
            )
            phi = np.asarray(sol.phi)
            ax = figure.add_subplot(grid[r, c])
            plotting.phi_map(
                np.asarray(sol.tau),
                np.asarray(sol.zeta),
                phi,
                ax=ax,
                colorbar=False,
                title=f"{panel_label(profile, phi0)}\n{closure_name(closure)}",
            )
            axes.append(ax)
            arrays[f"{closure}/phi_{c}"] = phi.astype(np.float32)
            arrays[f"{closure}/tau_{c}"] = np.asarray(sol.tau)
            arrays["zeta"] = np.asarray(sol.zeta)
            entry: dict[str, Any] = {"profile": profile, "phi0": phi0, "closure": closure}
            if profile == "simple" and 0 < phi0 < 1:
                measured = observe.measured_triple_point(np.asarray(sol.tau), phi, phi0)
                predicted = exact.triple_point(phi0, closure=closure, k=s.k)
                overlay_exact_shocks(ax, phi0, s.k, float(tau[-1]), (closure,))
                drawn.add(closure)
                closed = _closed_form_cells(sol, phi0, closure, s.k)
                l1 = compare.l1_distance(phi, closed)
                entry.update(
                    triple_point_tau=measured,
                    closed_form_tau=predicted[0],
                    relative_error=abs(measured - predicted[0]) / predicted[0],
                    l1_vs_closed_form_mean=float(l1.mean()),
                    l1_vs_closed_form_max=float(l1.max()),
                )
                if closure == "automaton":
                    differences.append(
                        f"φ0 = {phi0:.0%}: with the automaton's exact current at k = {s.k:g} "
                        f"the triple point is at τ = {predicted[0]:.3f}, not 1 as the "
                        "thesis's mean-field flux gives."
                    )
            numbers["panels"].append(entry)
    add_colorbar(figure, axes)
    theory_legend(figure, {"exact"} if drawn else set(), closures=tuple(sorted(drawn)))
    if any(p == "simple" for p, _ in panels) and "mean_field" in closures:
        differences.append(
            "Shocks captured by a finite-volume scheme (no breakdown at the first shock, "
            "unlike the thesis's finite differences); lines: the closed-form shocks of each "
            "panel's closure, rings: their triple point."
        )
    return figure, arrays, numbers, differences


def _closed_form_cells(sol: Any, phi0: float, closure: str, k: float) -> np.ndarray:
    """Exact cell averages of the homogeneous constant-f solution at every output time."""
    widths = np.diff(sol.edges)
    return np.stack(
        [
            np.diff(exact.homogeneous_mass(sol.edges, t, phi0, closure=closure, k=k)) / widths
            for t in sol.tau
        ]
    )
