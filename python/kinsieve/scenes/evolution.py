"""Figures of φ(τ, ζ) from homogeneous starts (thesis Figs. 4.5–4.11)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .. import automaton, continuum, exact, plotting
from .._search import first_crossing
from ..compare import SEGREGATED
from ..profiles import display_name, shape_values
from ..timescale import tau_of_steps
from ..velocity import VelocityProfile
from . import observe
from ._context import RunContext
from ._layout import (
    add_colorbar,
    figure_grid,
    overlay_continuum_bottom_shock,
    overlay_exact_shocks,
    panel_label,
    remixing_continuum,
    remixing_note,
    theory_legend,
    unique,
    wrapped_title,
)


def _velocity(profile: str, zeta: np.ndarray) -> np.ndarray:
    """Downslope velocity u(ζ) with f = k u' (the final theory), scaled to u(1) = 1."""
    return VelocityProfile(profile, normalisation="surface").u(zeta)


#: Profiles whose φ maps carry a theory overlay: closed-form shocks for constant f, the
#: continuum's bottom shock where f has no closed form but one shock at the base, and both of
#: the continuum's fronts where f vanishes at both walls (no shock leaves either).
_EXACT_SHOCKS = ("simple",)
_BOTTOM_SHOCK = ("bagnold", "linear")
_BOTH_FRONTS = ("shear_band",)
#: Segregation degrees at which the φ(ζ) profiles of the second row (Fig. 4.10) are taken:
#: each run's own times, so every profile shows a different state, none the final one.
_PROFILE_DEGREES = (0.2, 0.45, 0.7, 0.9)
#: Room beyond [0, 1] on a φ axis, so segregated layers (φ = 0 or 1) are off the spines.
_PHI_MARGIN = 0.04


def render_evolution(context: RunContext):
    s = context.scene
    panels = s.panels
    # One τ range for every panel, so panels side by side can be read against each other.
    tau_end = max(context.tau_max(p) for p, _ in panels)
    runs = [context.simulate(f"panel{i}", p, phi0, tau_end) for i, (p, phi0) in enumerate(panels)]
    extra_left = 2 if s.show_frequency else 0
    extra_right = int(bool(s.slices_at)) + int(bool(s.profiles_at))
    ncols = extra_left + len(runs) + extra_right
    rows = 2 if s.surfaces else 1
    widths = [0.6] * extra_left + [1.0] * (ncols - extra_left)
    figure = figure_grid(ncols, rows, wide=widths)
    grid = figure.add_gridspec(rows, ncols, width_ratios=widths)
    wrapped_title(figure, s.title + _remix_note(s.remix))
    if s.show_frequency:
        _frequency_panels(figure, grid, panels[0][0], s.k)
    map_axes = []
    overlaid: list[continuum.Solution] = []
    overlays: set[str] = set()
    for i, (run, (profile, phi0)) in enumerate(zip(runs, panels, strict=True)):
        ax = figure.add_subplot(grid[0, extra_left + i])
        # Panels A and B are the frequency panels; the maps go on from C.
        letter = f"{chr(ord('C') + i)}: " if s.show_frequency else ""
        run.plot(ax=ax, colorbar=False, title=letter + panel_label(profile, phi0))
        overlays |= _overlay_theory(ax, run, profile, s.k, s.remix, overlaid)
        for z in s.slices_at:
            _slice_marks(ax, z)
        map_axes.append(ax)
    add_colorbar(figure, map_axes)
    theory_legend(figure, overlays, ax=map_axes[0] if len(map_axes) == 1 else None)
    col = extra_left + len(runs)
    if s.slices_at:
        _slice_panel(figure.add_subplot(grid[0, col]), runs, panels, s.slices_at)
        col += 1
    if s.profiles_at:
        ax = figure.add_subplot(grid[0, col])
        _profile_panel(ax, runs, panels, [s.profiles_at] * len(runs), "profiles")
    if s.surfaces:
        for i, (run, panel) in enumerate(zip(runs, panels, strict=True)):
            times = _profile_times(run, tau_end)
            ax = figure.add_subplot(grid[1, extra_left + i])
            _profile_panel(ax, [run], [panel], [times], f"{panel_label(*panel)}: φ(ζ) at fixed τ")
            for t in times:
                map_axes[i].axvline(t, color="white", lw=0.7, ls=":")
    arrays: dict[str, np.ndarray] = {"zeta": np.asarray(runs[0].zeta)}
    numbers: dict[str, Any] = {"panels": []}
    differences: list[str] = []
    for i, (run, (profile, _)) in enumerate(zip(runs, panels, strict=True)):
        arrays[f"tau_{i}"] = np.asarray(run.tau)
        arrays[f"phi_{i}"] = np.asarray(run.phi, dtype=np.float32)
        numbers["panels"].append(_evolution_numbers(run, profile, s.k, s.remix))
    differences += _evolution_differences(numbers["panels"], s.height, s.k)
    if s.remix > 0.0:
        numbers["continuum"] = [remixing_continuum(sol) for sol in overlaid]
        differences.extend(remixing_note(entry) for entry in numbers["continuum"])
    for run, (profile, _) in zip(runs, panels, strict=True):
        differences.extend(_slice_notes(run, profile, s.slices_at))
    return figure, arrays, numbers, unique(differences)


def _remix_note(remix: float) -> str:
    """What a title adds for a remixing run: q, and that no theory line is drawn."""
    if not remix:
        return ""
    return f" (remix q = {remix:g}; the remix-free shocks are not drawn)"


def _profile_times(run: automaton.Run, tau_end: float) -> tuple[float, ...]:
    """The record times of the φ(ζ) profiles of ``run``: where its segregation degree first
    reaches each of :data:`_PROFILE_DEGREES` (a share of ``tau_end`` where it never does)."""
    pairs, _ = observe.pair_average(run.phi)
    degree = observe.segregation_degree(pairs)
    times = []
    for level in _PROFILE_DEGREES:
        crossed = first_crossing(run.tau, degree, level)
        times.append(round(crossed if crossed is not None else level * tau_end, 2))
    return tuple(times)


def _slice_marks(ax: Any, z: float) -> None:
    """Mark the slice height ``z`` with triangles outside both sides of a φ map, where no line
    of the map can hide them, and a faint line across."""
    ax.axhline(z, color="white", lw=0.6, ls=":", zorder=1.5)
    for x, marker in ((0.0, ">"), (1.0, "<")):
        ax.plot(
            [x],
            [z],
            marker=marker,
            ms=5,
            color="black",
            transform=ax.get_yaxis_transform(),
            clip_on=False,
            zorder=6,
        )


def _frequency_panels(figure: Any, grid: Any, profile: str, k: float) -> None:
    """Fig. 4.5 A and B: the velocity and the percolation frequency of ``profile``.

    u is scaled to u(1) = 1, so its slope is not the shape g of f = k g(ζ): g = u'/max u'.
    """
    z = np.linspace(0.0, 1.0, 201)
    (colour,) = plotting.curve_colours(1)
    ax = figure.add_subplot(grid[0, 0])
    ax.plot(_velocity(profile, z), z, color=colour)
    ax.set(xlabel="u / u(1)", ylabel=plotting.ZETA_LABEL, title="A: velocity", ylim=(0, 1))
    ax = figure.add_subplot(grid[0, 1])
    ax.plot(k * shape_values(profile, z), z, color=colour)
    ax.set(
        xlabel="f = k u′ / max u′", ylabel=plotting.ZETA_LABEL, title="B: frequency", ylim=(0, 1)
    )
    ax.set_xlim(0.0, max(k * 1.05, 1e-3))


def _overlay_theory(
    ax: Any,
    run: automaton.Run,
    profile: str,
    k: float,
    remix: float = 0.0,
    overlaid: list[continuum.Solution] | None = None,
) -> set[str]:
    """Draw the theory the thesis reasons with over a φ map; returns what was drawn. With
    remixing the closed-form shocks (of q = 0) do not apply: the bottom shock of the
    continuum with the remixing rule's current and diffusion is drawn instead, and its
    solution appended to ``overlaid``."""
    phi0 = run.phi0_realised
    if not 0.0 < phi0 < 1.0:
        return set()
    if remix > 0.0:
        height = int(np.asarray(run.phi).shape[1])
        sol = overlay_continuum_bottom_shock(
            ax, profile, phi0, k, run.tau, remix=remix, height=height
        )
        if overlaid is not None:
            overlaid.append(sol)
        return {"bottom"}
    if profile in _EXACT_SHOCKS:
        overlay_exact_shocks(ax, phi0, k, float(run.tau[-1]), ("automaton", "mean_field"))
        return {"exact"}
    if profile in _BOTTOM_SHOCK:
        overlay_continuum_bottom_shock(ax, profile, phi0, k, run.tau)
        return {"bottom"}
    if profile in _BOTH_FRONTS:
        overlay_continuum_bottom_shock(ax, profile, phi0, k, run.tau, top=True)
        return {"fronts"}
    return set()


def _slice_panel(
    ax: Any,
    runs: Sequence[automaton.Run],
    panels: Sequence[tuple[str, float]],
    heights: tuple[float, ...],
) -> None:
    colours = iter(plotting.curve_colours(len(runs) * len(heights)))
    for run, (profile, phi0) in zip(runs, panels, strict=True):
        for z in heights:
            label = f"{panel_label(profile, phi0)}, ζ = {z:g}"
            ax.plot(run.tau, _slice(run, z), color=next(colours), label=label)
    ax.set(xlabel=plotting.TAU_LABEL, ylabel="φ", title="φ(τ) at fixed height", ylim=(0, 1))
    plotting.legend_outside(ax, where="below")


def _profile_panel(
    ax: Any,
    runs: Sequence[automaton.Run],
    panels: Sequence[tuple[str, float]],
    times: Sequence[tuple[float, ...]],
    title: str,
) -> None:
    """φ(ζ) (rows paired) at the records nearest to ``times`` (one tuple per run), one line
    per run and time, each in its own colour."""
    several = len(runs) > 1
    colours = iter(plotting.curve_colours(sum(len(t) for t in times)))
    for run, (profile, phi0), at in zip(runs, panels, times, strict=True):
        for t in at:
            j = int(np.argmin(np.abs(run.tau - t)))
            pairs, zp = observe.pair_average(run.phi[j : j + 1])
            name = f"{panel_label(profile, phi0)}, " if several else ""
            ax.plot(pairs[0], zp, color=next(colours), label=f"{name}τ = {run.tau[j]:.2f}")
    ax.set(
        xlabel="φ",
        ylabel=plotting.ZETA_LABEL,
        title=title,
        xlim=(-_PHI_MARGIN, 1 + _PHI_MARGIN),
        ylim=(0, 1),
    )
    plotting.legend_outside(ax)


def _slice(run: automaton.Run, z: float) -> np.ndarray:
    """φ(τ) at height z: the mean of the two rows whose centres straddle z."""
    row = int(np.clip(np.floor(z * run.height - 0.5), 0, run.height - 2))
    return 0.5 * (run.phi[:, row] + run.phi[:, row + 1])


def _slice_notes(run: automaton.Run, profile: str, heights: tuple[float, ...]) -> list[str]:
    """Explain a slice that ends on the final interface (where it reads half small)."""
    notes = []
    for z in heights:
        if abs(z - run.phi0_realised) <= 1.0 / run.height:
            notes.append(
                f"{panel_label(profile, run.phi0_realised)}: the slice at ζ = {z:g} ends on the "
                f"interface of the segregated state (small below, large above), so it reads "
                f"{_slice(run, z)[-1]:.2f} there: the dip and 'return to the initial value' the "
                "thesis sees is the mixture draining and then the interface arriving, not the "
                "mixture coming back."
            )
    return notes


def _evolution_numbers(
    run: automaton.Run, profile: str, k: float, remix: float = 0.0
) -> dict[str, Any]:
    pairs, _ = observe.pair_average(run.phi)
    degree = observe.segregation_degree(pairs)
    frozen_tau = tau_of_steps(run.steps_taken, run.k, run.height) if run.stopped_early else None
    entry: dict[str, Any] = {
        "profile": profile,
        "phi0": run.phi0_realised,
        "tau_end": float(run.tau[-1]),
        "segregation_at_end": float(degree[-1]),
        "tau_90_segregated": first_crossing(run.tau, degree, SEGREGATED),
        "tau_fully_segregated": frozen_tau,
    }
    if remix:
        entry["remix"] = remix
    elif profile == "simple" and 0 < run.phi0_realised < 1:
        tau_meet = observe.measured_triple_point(run.tau, pairs, run.phi0_realised)
        predicted, _ = exact.triple_point(run.phi0_realised, closure="automaton", k=k)
        entry.update(
            triple_point_tau=tau_meet,
            triple_point_tau_mean_field=1.0,
            triple_point_tau_exact_current=predicted,
        )
    return entry


def _listing(entries: list[dict[str, Any]], key: str) -> str:
    """``0.720, 0.717 (φ0 = 30%, 50%)``: one value per panel, then the panels."""
    values = ", ".join(f"{e[key]:.3f}" for e in entries)
    phi0s = ", ".join(f"{e['phi0']:.0%}" for e in entries)
    return f"{values} (φ0 = {phi0s})"


def _evolution_differences(entries: list[dict[str, Any]], height: int, k: float) -> list[str]:
    """Where the panels differ from the thesis: one sentence per fact, all panels in it."""
    differences = []
    simple = [e for e in entries if "triple_point_tau" in e]
    if simple:
        differences.append(
            f"Simple shear: the shocks meet at τ = {_listing(simple, 'triple_point_tau')}, not "
            "at the thesis's τ = 1 (t = t_c). The automaton's current is that of the "
            "sublattice-parallel TASEP, which puts the meeting at τ = "
            f"{_listing(simple, 'triple_point_tau_exact_current')} for k = {k:g}; the "
            "mean-field flux φ(1 - φ) holds only as k → 0. The meeting height is φ0 by "
            "conservation."
        )
    for profile in unique([e["profile"] for e in entries]):
        frozen = [
            e
            for e in entries
            if e["profile"] == profile
            and e["tau_fully_segregated"] is not None
            and profile in ("linear", "bagnold", "shear_band")
        ]
        if frozen:
            differences.append(
                f"{display_name(profile)}: every column of this {height}-row lattice was fully "
                f"segregated, so the run stopped, at τ = "
                f"{_listing(frozen, 'tau_fully_segregated')}. f vanishes only at a wall and "
                "every bond of a finite column has f > 0, so complete segregation is reached "
                "in finite time; the thesis says it is never reached."
            )
    return differences
