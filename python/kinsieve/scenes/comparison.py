"""Automaton against continuum and their difference (thesis Fig. 4.16)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import compare, continuum, plotting
from . import observe
from ._context import RunContext
from ._layout import add_colorbar, figure_grid

DIFF_CMAP = plotting.DIFF_CMAP


def render_comparison(context: RunContext):

    s = context.scene
    spec = s.continuum
    assert spec is not None
    profile, phi0 = s.panels[0]
    run = context.simulate("automaton", profile, phi0, context.tau_max(profile))
    auto, zeta_pairs = observe.pair_average(run.phi)
    bins = auto.shape[1]
    factor = max(1, math.ceil(spec.cells / bins))
    closures = spec.closures
    figure = figure_grid(3, len(closures))
    grid = figure.add_gridspec(len(closures), 3)
    figure.suptitle(s.title)
    arrays: dict[str, np.ndarray] = {
        "tau": np.asarray(run.tau),
        "zeta": zeta_pairs,
        "automaton": auto.astype(np.float32),
    }
    numbers: dict[str, Any] = {
        "profile": profile,
        "phi0": run.phi0_realised,
        "closures": {},
        "grid": f"{len(run.tau)} times × {bins} row pairs",
    }
    differences: list[str] = []
    phi_axes, diff_axes = [], []
    limit = 0.0
    diffs = {}
    for closure in closures:
        sol = continuum.solve(
            phi0=run.phi0_realised,
            profile=profile,
            k=s.k,
            cells=bins * factor,
            tau=np.asarray(run.tau),
            scheme=spec.scheme,
            closure=closure,
            init="uniform",
        )
        cont = compare.block_average(np.asarray(sol.phi), factor)
        diffs[closure] = (cont, auto - cont)
        limit = max(limit, float(np.max(np.abs(auto - cont))))
    limit = max(limit, 1e-6)
    for r, closure in enumerate(closures):
        cont, diff = diffs[closure]
        panels = [
            (auto, phi_axes, {"title": f"automaton ({s.height}×{s.columns}), rows paired"}),
            (cont, phi_axes, {"title": f"continuum, {closure}, {spec.scheme}"}),
            (
                diff,
                diff_axes,
                {
                    "title": f"difference ({closure})",
                    "cmap": DIFF_CMAP,
                    "norm": plotting.phi_norm(-limit, limit),
                },
            ),
        ]
        for c, (values, axes, style) in enumerate(panels):
            ax = figure.add_subplot(grid[r, c])
            plotting.phi_map(run.tau, zeta_pairs, values, ax=ax, colorbar=False, **style)
            axes.append(ax)
        l1 = np.abs(diff).mean(axis=1)
        # Binomial scatter of a row-pair mean over 2 × columns sites, for scale.
        noise = np.sqrt(2.0 / np.pi * np.clip(cont * (1.0 - cont), 0.0, None) / (2 * s.columns))
        numbers["closures"][closure] = {
            "noise_floor_l1": float(noise.mean()),
            "l1_mean_over_tau": float(l1.mean()),
            "l1_max_over_tau": float(l1.max()),
            "tau_of_l1_max": float(run.tau[int(np.argmax(l1))]),
            "max_abs_difference": float(np.abs(diff).max()),
        }
        arrays[f"continuum_{closure}"] = cont.astype(np.float32)
        arrays[f"difference_{closure}"] = diff.astype(np.float32)
    add_colorbar(figure, phi_axes)
    add_colorbar(
        figure,
        diff_axes,
        label="φ automaton − φ continuum",
        cmap=DIFF_CMAP,
        norm=plotting.phi_norm(-limit, limit),
    )
    c = numbers["closures"]
    differences.append(
        "Solved through the shock with a finite-volume scheme; the thesis's finite differences "
        "failed where the discontinuity forms."
    )
    if "automaton" in c and "mean_field" in c:
        a, m = c["automaton"], c["mean_field"]
        closer = "automaton" if a["l1_mean_over_tau"] < m["l1_mean_over_tau"] else "mean_field"
        differences.append(
            f"Mean L1 distance to the automaton: {a['l1_mean_over_tau']:.4f} with the "
            f"automaton's exact current (worst {a['l1_max_over_tau']:.4f} at τ = "
            f"{a['tau_of_l1_max']:.2f}), {m['l1_mean_over_tau']:.4f} with the thesis's "
            f"mean-field flux (worst {m['l1_max_over_tau']:.4f} at τ = "
            f"{m['tau_of_l1_max']:.2f}); sampling noise alone gives about "
            f"{a['noise_floor_l1']:.4f}. The {closer} closure is closer."
        )
    return figure, arrays, numbers, differences
