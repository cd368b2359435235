"""Automaton against continuum and their difference (thesis Fig. 4.16)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import compare, continuum, plotting
from . import observe
from ._context import RunContext
from ._layout import (
    FINITE_DEPTH,
    add_colorbar,
    closure_name,
    figure_grid,
    remixing_continuum,
    remixing_note,
    theory_kwargs,
    wrapped_title,
)


def _continuum_entries(
    closures: tuple[str, ...], height: int, remix: float = 0.0
) -> dict[str, dict[str, Any]]:
    """The continua drawn against the automaton, by key: the N → ∞ limit of each closure and,
    after the exact current's, the same at the automaton's depth N
    (:mod:`kinsieve.continuum.finite_depth`: the ensemble mean of an automaton with N rows).
    Values are ``continuum.solve`` arguments.
    With remixing (q > 0) each closure solves the rule with remixing at the automaton's depth
    N: the exact current of the remixing rule with its own collective diffusion, and the mean
    field with D = q/(kN)."""
    entries: dict[str, dict[str, Any]] = {}
    for closure in closures:
        entries[closure] = {"closure": closure}
        if remix > 0.0:
            entries[closure].update(remix=remix, height=height)
        elif closure == "automaton":
            entries[FINITE_DEPTH] = {"closure": closure, "height": height}
    return entries


def _broken(title: str) -> str:
    """A panel title in lines short enough for a panel of a print figure."""
    return title.replace(", finite", ",\nfinite")


def _label(key: str, height: int, *, short: bool = False) -> str:
    """A continuum's display name; the finite-depth one names its N."""
    name = closure_name(key, short=short)
    return f"{name} N = {height}" if key == FINITE_DEPTH else name


def render_comparison(context: RunContext):

    s = context.scene
    spec = s.continuum
    assert spec is not None
    profile, phi0 = s.panels[0]
    run = context.simulate("automaton", profile, phi0, context.tau_max(profile))
    auto, zeta_pairs = observe.pair_average(run.phi)
    bins = auto.shape[1]
    factor = max(1, math.ceil(spec.map_cells / bins))
    entries = _continuum_entries(spec.closures, s.height, s.remix)
    ncols = 1 + len(entries)
    figure = figure_grid(ncols, 2)
    grid = figure.add_gridspec(2, ncols)
    scheme = spec.scheme or continuum.default_scheme()
    wrapped_title(
        figure,
        f"{s.title}\nk = {s.k:g}{f', remix q = {s.remix:g}' if s.remix else ''}; automaton "
        f"{s.height} × {s.columns} (rows paired) and the continuum ({scheme}) with each "
        "closure; bottom: their differences",
    )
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
    conts = {}
    solutions: dict[str, continuum.Solution] = {}
    for key, which in entries.items():
        sol = continuum.solve(
            phi0=run.phi0_realised,
            profile=profile,
            k=s.k,
            cells=bins * factor,
            tau=np.asarray(run.tau),
            scheme=spec.scheme,
            init="balanced",
            **which,
        )
        conts[key] = compare.block_average(np.asarray(sol.phi), factor)
        solutions[key] = sol
    diff_norm = plotting.difference_norm(np.stack([auto - c for c in conts.values()]))
    phi_axes = [figure.add_subplot(grid[0, 0])]
    plotting.phi_map(run.tau, zeta_pairs, auto, ax=phi_axes[0], colorbar=False, title="automaton")
    l1_ax = figure.add_subplot(grid[1, 0])
    diff_axes = []
    for c, (closure, cont) in enumerate(conts.items(), start=1):
        diff = auto - cont
        ax = figure.add_subplot(grid[0, c])
        plotting.phi_map(
            run.tau,
            zeta_pairs,
            cont,
            ax=ax,
            colorbar=False,
            title=f"continuum:\n{_broken(_label(closure, s.height, short=True))}",
        )
        phi_axes.append(ax)
        ax = figure.add_subplot(grid[1, c])
        plotting.phi_map(
            run.tau,
            zeta_pairs,
            diff,
            ax=ax,
            colorbar=False,
            cmap=plotting.DIFF_CMAP,
            norm=diff_norm,
            title=f"automaton − continuum:\n{_broken(_label(closure, s.height, short=True))}",
        )
        diff_axes.append(ax)
        l1 = compare.l1_distance(auto, cont)
        # Binomial scatter of a row-pair mean over 2 × columns sites, for scale.
        noise = np.sqrt(2.0 / np.pi * np.clip(cont * (1.0 - cont), 0.0, None) / (2 * s.columns))
        # The closures' colours and dashes, a little heavier: here they are the data.
        drawn = {**theory_kwargs(closure), "lw": 1.3}
        l1_ax.plot(run.tau, l1, **drawn, label=_label(closure, s.height))
        numbers["closures"][closure] = {
            "noise_floor_l1": float(noise.mean()),
            "l1_mean_over_tau": float(l1.mean()),
            "l1_max_over_tau": float(l1.max()),
            "tau_of_l1_max": float(run.tau[int(np.argmax(l1))]),
            "max_abs_difference": float(np.abs(diff).max()),
        }
        arrays[f"continuum_{closure}"] = cont.astype(np.float32)
        arrays[f"difference_{closure}"] = diff.astype(np.float32)
    floor = numbers["closures"][next(iter(entries))]["noise_floor_l1"]
    l1_ax.axhline(floor, color="0.5", lw=0.8, ls=":", label="sampling noise (binomial)")
    l1_ax.set(
        xlabel=plotting.TAU_LABEL,
        ylabel="∫ |φ automaton − φ continuum| dζ"
        if plotting.current_style().widths is None
        else "∫ |Δφ| dζ",
        title="L1 distance",
        xlim=(float(run.tau[0]), float(run.tau[-1])),
    )
    l1_ax.set_ylim(bottom=0.0)
    # Under the whole figure: a panel's width is too narrow for these names in print.
    figure.legend(
        handles=l1_ax.get_lines(),
        loc="outside lower center",
        ncol=len(l1_ax.get_lines()) if plotting.current_style().widths is None else 2,
    )
    add_colorbar(figure, phi_axes)
    add_colorbar(
        figure,
        diff_axes,
        label="automaton − continuum",
        cmap=plotting.DIFF_CMAP,
        norm=diff_norm,
    )
    c = numbers["closures"]
    differences.append(
        "Solved through the shock with a finite-volume scheme; the thesis's finite differences "
        "failed where the discontinuity forms."
    )
    if "automaton" in c and "mean_field" in c:
        a, m = c["automaton"], c["mean_field"]
        closer = "exact current" if a["l1_mean_over_tau"] < m["l1_mean_over_tau"] else "mean field"
        differences.append(
            f"Mean L1 distance to the automaton: {a['l1_mean_over_tau']:.4f} with the "
            f"automaton's exact current (worst {a['l1_max_over_tau']:.4f} at τ = "
            f"{a['tau_of_l1_max']:.2f}), {m['l1_mean_over_tau']:.4f} with the thesis's "
            f"mean-field flux (worst {m['l1_max_over_tau']:.4f} at τ = "
            f"{m['tau_of_l1_max']:.2f}); sampling noise alone gives about "
            f"{a['noise_floor_l1']:.4f}. The closure with the {closer} is closer. The excess "
            "over the noise is systematic: the automaton's shocks at finite N are smeared "
            "by the diffusive wandering of each column's shock, which the N → ∞ continuum "
            "does not have."
        )
    if s.remix > 0.0:
        for closure in c:
            c[closure].update(remixing_continuum(solutions[closure]))
            differences.append(remixing_note(c[closure]))
    if FINITE_DEPTH in c:
        f = c[FINITE_DEPTH]
        differences.append(
            f"The exact-current continuum at the automaton's depth N = {s.height} (each "
            "shock averaged over its wandering, the fans' excess current and the start's "
            "noise carried by the flow; no fitted parameter) has mean L1 "
            f"{f['l1_mean_over_tau']:.4f} "
            f"(worst {f['l1_max_over_tau']:.4f} at τ = {f['tau_of_l1_max']:.2f})."
        )
    return figure, arrays, numbers, differences
