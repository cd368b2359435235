"""Figures of φ(τ, ζ) from homogeneous starts (thesis Figs. 4.5–4.11)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import automaton, exact, plotting
from ..profiles import shape_values
from . import observe
from ._context import RunContext
from ._layout import add_colorbar, figure_grid, panel_label, unique


def _velocity(profile: str, zeta: np.ndarray) -> np.ndarray:
    """Downslope velocity u(ζ) with f = k u' (the final theory), scaled to u(1) = 1."""
    g = shape_values(profile, zeta)
    u = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(zeta))])
    return u / u[-1] if u[-1] > 0 else np.ones_like(zeta)


def render_evolution(context: RunContext):
    s = context.scene
    panels = s.panels
    runs = [
        context.simulate(f"panel{i}", p, phi0, context.tau_max(p))
        for i, (p, phi0) in enumerate(panels)
    ]
    extra_left = 2 if s.show_frequency else 0
    extra_right = int(bool(s.slices_at)) + int(bool(s.profiles_at))
    ncols = extra_left + len(runs) + extra_right
    rows = 2 if s.surfaces else 1
    figure = figure_grid(ncols, rows, wide=[0.6] * extra_left + [1.0] * (ncols - extra_left))
    grid = figure.add_gridspec(
        rows, ncols, width_ratios=[0.6] * extra_left + [1.0] * (ncols - extra_left)
    )
    figure.suptitle(s.title)
    if s.show_frequency:
        z = np.linspace(0.0, 1.0, 201)
        profile = panels[0][0]
        ax = figure.add_subplot(grid[0, 0])
        ax.plot(_velocity(profile, z), z)
        ax.set(xlabel="u / u(1)", ylabel=plotting.ZETA_LABEL, title="A: velocity", ylim=(0, 1))
        ax = figure.add_subplot(grid[0, 1])
        ax.plot(s.k * shape_values(profile, z), z)
        ax.set(xlabel="f = k u'", ylabel=plotting.ZETA_LABEL, title="B: frequency", ylim=(0, 1))
        ax.set_xlim(0.0, max(s.k * 1.05, 1e-3))
    contour_axes = []
    for i, (run, (profile, phi0)) in enumerate(zip(runs, panels, strict=True)):
        ax = figure.add_subplot(grid[0, extra_left + i])
        letter = "C: " if s.show_frequency else ""
        plotting.phi_contour(
            run.tau,
            run.zeta,
            run.phi,
            ax=ax,
            colorbar=False,
            title=letter + panel_label(profile, phi0),
        )
        for z in s.slices_at:
            ax.axhline(z, color="white", lw=0.8, ls="--")
        contour_axes.append(ax)
    add_colorbar(figure, contour_axes)
    col = extra_left + len(runs)
    if s.slices_at:
        ax = figure.add_subplot(grid[0, col])
        for run, (profile, phi0) in zip(runs, panels, strict=True):
            for z in s.slices_at:
                ax.plot(run.tau, _slice(run, z), label=f"{panel_label(profile, phi0)}, ζ = {z:g}")
        ax.set(xlabel=plotting.TAU_LABEL, ylabel="φ", title="slice", ylim=(0, 1))
        ax.legend(fontsize="small")
        col += 1
    if s.profiles_at:
        ax = figure.add_subplot(grid[0, col])
        for run, (profile, phi0) in zip(runs, panels, strict=True):
            for t in s.profiles_at:
                j = int(np.argmin(np.abs(run.tau - t)))
                pairs, zp = observe.pair_average(run.phi[j : j + 1])
                ax.plot(pairs[0], zp, label=f"{panel_label(profile, phi0)}, τ = {run.tau[j]:.2f}")
        ax.set(xlabel="φ", ylabel=plotting.ZETA_LABEL, title="profiles", xlim=(0, 1), ylim=(0, 1))
        ax.legend(fontsize="small")
    if s.surfaces:
        for i, run in enumerate(runs):
            ax = figure.add_subplot(grid[1, extra_left + i], projection="3d")
            stride = max(1, len(run.tau) // 120)
            plotting.phi_surface(run.tau[::stride], run.zeta, run.phi[::stride], ax=ax)
    arrays: dict[str, np.ndarray] = {"zeta": np.asarray(runs[0].zeta)}
    numbers: dict[str, Any] = {"panels": []}
    differences: list[str] = []
    for i, (run, (profile, phi0)) in enumerate(zip(runs, panels, strict=True)):
        arrays[f"tau_{i}"] = np.asarray(run.tau)
        arrays[f"phi_{i}"] = np.asarray(run.phi, dtype=np.float32)
        entry, diff = _evolution_numbers(run, profile, phi0, s.k)
        numbers["panels"].append(entry)
        differences.extend(diff)
    for run, (profile, _) in zip(runs, panels, strict=True):
        differences.extend(_slice_notes(run, profile, s.slices_at))
    return figure, arrays, numbers, unique(differences)


def _slice(run: automaton.Run, z: float) -> np.ndarray:
    """φ(τ) at height z: the mean of the two rows whose centres straddle z (adjacent rows, so
    the even/odd staggering cancels too)."""
    row = int(np.clip(np.floor(z * run.height - 0.5), 0, run.height - 2))
    return 0.5 * (run.phi[:, row] + run.phi[:, row + 1])


def _slice_notes(run: automaton.Run, profile: str, heights: tuple[float, ...]) -> list[str]:
    """Explain a slice that ends on the final interface (where it reads half small)."""
    notes = []
    for z in heights:
        if abs(z - run.phi0_realised) <= 1.0 / run.height:
            notes.append(
                f"{profile}, φ0 = {run.phi0_realised:.0%}: the slice at ζ = {z:g} ends on the "
                f"interface of the segregated state (small below, large above), so it reads "
                f"{_slice(run, z)[-1]:.2f} there: the dip and 'return to the initial value' the "
                "thesis sees is the mixture draining and then the interface arriving, not the "
                "mixture coming back."
            )
    return notes


def _evolution_numbers(run: automaton.Run, profile: str, phi0: float, k: float):
    pairs, _ = observe.pair_average(run.phi)
    degree = observe.segregation_degree(pairs)
    frozen_tau = run.k * run.steps_taken / (2.0 * run.height) if run.stopped_early else None
    entry: dict[str, Any] = {
        "profile": profile,
        "phi0": run.phi0_realised,
        "tau_end": float(run.tau[-1]),
        "segregation_at_end": float(degree[-1]),
        "tau_90_segregated": observe.first_time(run.tau, degree, 0.9),
        "tau_fully_segregated": frozen_tau,
    }
    differences = []
    if profile == "simple" and 0 < phi0 < 1:
        tau_meet = observe.triple_point(run.tau, pairs, run.phi0_realised)
        predicted, _ = exact.triple_point(run.phi0_realised, closure="automaton", k=k)
        entry.update(
            triple_point_tau=tau_meet,
            triple_point_tau_mean_field=1.0,
            triple_point_tau_exact_current=predicted,
        )
        differences.append(
            f"Simple shear, φ0 = {phi0:.0%}: the shocks meet at τ = {tau_meet:.3f}, not at "
            f"the thesis's τ = 1 (t = t_c). The automaton's current is that of the "
            f"sublattice-parallel TASEP, which puts the meeting at τ = {predicted:.3f} for "
            f"k = {k:g}; the mean-field flux φ(1 - φ) holds only as k → 0. (The meeting height "
            "is φ0 by conservation.)"
        )
    if profile in ("linear", "bagnold", "shear_band") and frozen_tau is not None:
        differences.append(
            f"{profile}, φ0 = {phi0:.0%}: every column of this {run.height}-row lattice was "
            f"fully segregated, so the run stopped, at τ = {frozen_tau:.2f}. f vanishes only at "
            "a wall, and every bond of a finite column has f > 0, so complete segregation is "
            "reached in finite time; the thesis says it is never reached."
        )
    return entry, differences
