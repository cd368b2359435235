"""The 90% gate race (thesis Fig. 4.12) and the mirror-symmetry test of every shear."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import _core, gates, plotting
from ..profiles import display_name, shape_values
from ..timescale import tau_of_steps
from ._context import RunContext
from ._layout import (
    FINITE_DEPTH,
    THEORY_STYLE,
    add_colorbar,
    closure_name,
    figure_grid,
    wrapped_title,
)

#: Cells of the finite-depth prediction where the scene leaves the grid to convergence: the
#: converged grid takes minutes per curve at N = 100 (doubling to 12,800 cells), and at
#: 400 cells the Bagnold gate times at N = 100 are within 0.16% of it (largest gap, the
#: large at d = 0.9: 2.0493 against 2.0526).
FINITE_DEPTH_CELLS = 400
#: Stated tolerance of the mirror test in the report, in standard errors.
MIRROR_SE = 4.0


def _symmetric(profile: str) -> bool:
    """Whether f(ζ) = f(1 - ζ) (checked on a grid)."""
    z = np.linspace(0.0, 1.0, 101)
    return bool(np.allclose(shape_values(profile, z), shape_values(profile, 1.0 - z)))


def _flipped(profile: str):
    """The shape g(1 - ζ) of a named profile, as a callable."""

    def flipped(zeta: np.ndarray) -> np.ndarray:
        return shape_values(profile, 1.0 - np.asarray(zeta))

    flipped.__name__ = f"{profile}_flipped"
    return flipped


def _gate_curves(
    context: RunContext, profile: Any, species: str, label: str | None = None
) -> dict[str, np.ndarray]:
    s = context.scene
    spec = s.gates
    assert spec is not None
    columns = max(1, s.columns // spec.replicas)
    steps = np.array(
        [
            gates.gate_times(
                spec.heights,
                species=species,
                profile=profile,
                k=s.k,
                height=s.height,
                columns=columns,
                contaminant=spec.contaminant,
                passed=spec.passed,
                seed=context.seed(f"gates/{label or profile}/{species}/{r}"),
                progress=context.progress,
            ).steps
            for r in range(spec.replicas)
        ]
    )
    mean = steps.mean(axis=0)
    se = steps.std(axis=0, ddof=1) / math.sqrt(spec.replicas)
    tau, tau_se = (tau_of_steps(value, s.k, s.height) for value in (mean, se))
    return {"steps": steps, "tau": tau, "tau_se": tau_se}


def _continuum_curves(
    context: RunContext, profile: str, species: str, closure: str, finite_height: bool = False
) -> np.ndarray:
    """The continuum's gate times of ``closure``: its N → ∞ limit, or with ``finite_height``
    its prediction for the automaton of the scene's N rows
    (:mod:`kinsieve.continuum.finite_depth`)."""
    s = context.scene
    spec = s.gates
    cont = s.continuum_spec
    assert spec is not None
    cells = cont.cells
    if finite_height and cells is None:
        cells = FINITE_DEPTH_CELLS
    return gates.gate_times(
        spec.heights,
        species=species,
        profile=profile,
        k=s.k,
        height=s.height,
        contaminant=spec.contaminant,
        passed=spec.passed,
        method="continuum",
        closure=closure,
        cells=cells,
        scheme=cont.scheme,
        finite_height=finite_height,
        progress=context.progress,
    ).tau


def _contaminant_start(height: int, columns: int, start: str, gate_spec: Any) -> _core.RunSpec:
    """The core's spec of the gate race's start ``start`` (no bond swaps: only the start is
    built from it)."""
    return _core.RunSpec(
        height,
        columns,
        np.zeros(height - 1),
        init=start,
        phi0=gate_spec.contaminant,
        fractions=None,
        sieve=None,
        remix=0.0,
        seed=0,
        seed_compat=False,
    )


def _mirror_pairs(heights: tuple[float, ...]) -> list[tuple[int, int]]:
    """Index pairs (i, j) with heights[j] = 1 - heights[i]."""
    h = np.asarray(heights)
    pairs = []
    for i, d in enumerate(h):
        j = np.flatnonzero(np.abs(h - (1.0 - d)) < 1e-9)
        if j.size:
            pairs.append((i, int(j[0])))
    return pairs


def render_gate_race(context: RunContext):
    s = context.scene
    spec = s.gates
    assert spec is not None
    heights = np.asarray(spec.heights)
    closures = s.continuum_spec.closures if spec.continuum else ()
    curves: dict[str, dict[str, dict[str, np.ndarray]]] = {}
    for profile in s.profiles:
        curves[profile] = {}
        for species in gates.SPECIES:
            entry = _gate_curves(context, profile, species)
            for closure in closures:
                entry[f"continuum_{closure}"] = _continuum_curves(
                    context, profile, species, closure
                )
            if "automaton" in closures and profile == s.profiles[0]:
                # The finite-depth prediction takes minutes per curve: drawn for the profile
                # of the gate-time panel only.
                entry[f"continuum_{FINITE_DEPTH}"] = _continuum_curves(
                    context, profile, species, "automaton", finite_height=True
                )
            curves[profile][species] = entry
        if not _symmetric(profile):
            curves[profile]["small_flipped"] = _gate_curves(
                context, _flipped(profile), "small", label=f"{profile}_flipped"
            )
    first = s.profiles[0]
    # φ maps of the first profile's two runs, long enough to show every gate being passed.
    evolutions = {}
    for species in gates.SPECIES:
        finite = curves[first][species]["tau"][np.isfinite(curves[first][species]["tau"])]
        tau_end = 1.15 * float(finite.max()) if finite.size else context.tau_max(first)
        start = "large_bottom" if species == "large" else "small_top"
        lattice = _core.initial_lattice(_contaminant_start(s.height, s.columns, start, spec))
        evolutions[species] = context.simulate(
            f"evolution/{species}", first, 0.5, tau_end, init=lattice
        )
    figure = figure_grid(2, 2, wide=[1.6, 1.6], height=4.2)
    grid = figure.add_gridspec(2, 2)
    wrapped_title(figure, s.title)
    top_axes = []
    for col, species in enumerate(gates.SPECIES):
        ax = figure.add_subplot(grid[0, col])
        run = evolutions[species]
        run.plot(
            ax=ax,
            colorbar=False,
            title=f"{_MOTION[species]}, {display_name(first)}\n(dots: {spec.passed:.0%} past "
            "gate height d)",
        )
        ax.plot(curves[first][species]["tau"], heights, "o", ms=4, mfc="white", mec="black")
        top_axes.append(ax)
    add_colorbar(figure, top_axes)
    _gate_time_panel(figure.add_subplot(grid[1, 0]), curves[first], heights, closures, spec)
    ax = figure.add_subplot(grid[1, 1])
    numbers: dict[str, Any] = {"heights": heights.tolist(), "profiles": {}}
    differences: list[str] = []
    mirror = _mirror_pairs(spec.heights)
    for profile in s.profiles:
        large, small = curves[profile]["large"], curves[profile]["small"]
        flipped = curves[profile].get("small_flipped")
        numbers["profiles"][profile] = _race_numbers(
            profile, large, small, flipped, mirror, heights
        )
    differences += _race_differences(numbers["profiles"])
    if "automaton" in closures:
        cells = s.continuum_spec.cells
        gap = _continuum_gap(curves, "automaton", s.height, cells)
        if gap is not None:
            numbers["continuum_gap"] = gap
            differences.append(_gap_sentence(gap))
        finite_cells = cells if cells is not None else FINITE_DEPTH_CELLS
        finite = _continuum_gap({first: curves[first]}, FINITE_DEPTH, s.height, finite_cells)
        if finite is not None:
            numbers["finite_depth_gap"] = finite
            differences.append(_finite_depth_sentence(finite))
    _mirror_panel(ax, curves, mirror, heights)
    arrays: dict[str, np.ndarray] = {"heights": heights}
    for profile, by_species in curves.items():
        for species, entry in by_species.items():
            for key, value in entry.items():
                arrays[f"{profile}/{species}/{key}"] = np.asarray(value)
    for species, run in evolutions.items():
        arrays[f"evolution/{species}/tau"] = np.asarray(run.tau)
        arrays[f"evolution/{species}/phi"] = np.asarray(run.phi, dtype=np.float32)
    arrays["zeta"] = np.asarray(evolutions["large"].zeta)
    return figure, arrays, numbers, differences


_MOTION = {"large": "large rising", "small": "small sinking"}
_SPECIES_COLOURS = dict(zip(gates.SPECIES, plotting.curve_colours(len(gates.SPECIES)), strict=True))
#: The gate axis of every panel of the figure: the gate height d, up (as ζ on the φ maps and
#: in the figure of ``kinsieve gates``, :meth:`kinsieve.gates.GateResult.plot`).
_GATE_LABEL = "gate height d"


def _gate_time_panel(ax: Any, curves: dict, heights: np.ndarray, closures, spec) -> None:
    """τ to pass each gate (across) against its height d (up), as on the φ maps above: the
    automaton's means with ± 1 SE bars, and the continuum of each closure (the N → ∞ limits,
    and the prediction at the automaton's depth where it was computed) as broken lines."""
    keys = [*closures, FINITE_DEPTH]
    for species in gates.SPECIES:
        c = curves[species]
        colour = _SPECIES_COLOURS[species]
        largest_se = float(np.nanmax(c["tau_se"])) if np.any(np.isfinite(c["tau_se"])) else 0.0
        ax.errorbar(
            c["tau"],
            heights,
            xerr=c["tau_se"],
            fmt="o",
            ms=3.5,
            mfc="none",
            capsize=2.0,
            color=colour,
            label=f"{species}, automaton (± SE ≤ {largest_se:.2g})",
        )
        for key in keys:
            if f"continuum_{key}" not in c:
                continue
            style = THEORY_STYLE[key]
            name = closure_name(key, short=True)
            ax.plot(
                c[f"continuum_{key}"],
                heights,
                ls=style["ls"],
                lw=style["lw"] + 0.3,
                color=colour,
                label=f"{species}, {name}",
            )
    ax.set(
        xlabel=f"τ for {spec.passed:.0%} past d",
        ylabel=_GATE_LABEL,
        ylim=(0, 1),
        title=f"{spec.passed:.0%} gate times",
    )
    plotting.legend_outside(ax, where="below", ncol=plotting.legend_columns(2))


def _in_se(first: dict, second: dict, mirror) -> tuple[np.ndarray, np.ndarray]:
    """Gate indices i and (τ₁(d_i) − τ₂(1 − d_i)) / SE of the difference, at mirror pairs."""
    i, j = (np.array(idx, dtype=int) for idx in zip(*mirror, strict=True))
    se = np.hypot(first["tau_se"][i], second["tau_se"][j])
    with np.errstate(divide="ignore", invalid="ignore"):
        return i, (first["tau"][i] - second["tau"][j]) / se


def _mirror_panel(ax: Any, curves: dict, mirror, heights: np.ndarray) -> None:
    """The symmetry test of every shear in one panel, in standard errors: how much sooner the
    large rising to a gate d get there than the small sinking the same distance, to 1 − d
    (0: mirror images). Linear within ± 2 × the tolerance, logarithmic beyond, so the ties
    of the symmetric shears and the gaps of the others both show."""
    ax.axvspan(-MIRROR_SE, MIRROR_SE, color="0.9", lw=0, label=f"± {MIRROR_SE:g} SE (tolerance)")
    ax.axvline(0.0, color="0.4", lw=0.8)
    colours = iter(plotting.curve_colours(sum(1 + ("small_flipped" in c) for c in curves.values())))
    for profile, by_species in curves.items():
        series = [("small", {"marker": "o", "ls": "-"}, display_name(profile))]
        if "small_flipped" in by_species:
            flipped_label = f"{display_name(profile)}, small under f(1 − ζ)"
            series.append(("small_flipped", {"marker": "s", "ls": "--"}, flipped_label))
        for key, style, label in series:
            i, z = _in_se(by_species["large"], by_species[key], mirror)
            ax.plot(z, heights[i], color=next(colours), ms=3.5, label=label, **style)
    ax.set_xscale("symlog", linthresh=2 * MIRROR_SE, linscale=2.0)
    _se_ticks(ax)
    ax.set(
        xlabel="(τ large at d − τ small at 1 − d) / SE",
        ylabel=f"{_GATE_LABEL} (the small: 1 − d)",
        ylim=(0, 1),
        title="mirror test, in standard errors",
    )
    plotting.legend_outside(ax, where="below", ncol=plotting.legend_columns(2))


def _se_ticks(ax: Any) -> None:
    """Plain-number ticks on the symmetric-log SE axis: the tolerance, then decades."""
    from matplotlib.ticker import FixedLocator, FuncFormatter

    lo, hi = ax.get_xlim()
    decades = [10.0**n for n in range(2, 6)]
    ticks = [0.0, MIRROR_SE, -MIRROR_SE] + [sign * d for d in decades for sign in (1, -1)]
    ax.xaxis.set_major_locator(FixedLocator([t for t in sorted(ticks) if lo <= t <= hi]))
    ax.xaxis.set_minor_locator(FixedLocator([]))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))


def _mirror_rows(first, second, mirror, heights):
    """Rows comparing ``first`` at d with ``second`` at 1 - d, in standard errors."""
    rows = []
    for i, j in mirror:
        diff = first["tau"][i] - second["tau"][j]
        se = math.hypot(first["tau_se"][i], second["tau_se"][j])
        z = diff / se if se > 0 else (0.0 if diff == 0 else math.copysign(math.inf, diff))
        rows.append(
            {
                "distance": float(heights[i]),
                "large_tau": float(first["tau"][i]),
                "large_se": float(first["tau_se"][i]),
                "small_tau": float(second["tau"][j]),
                "small_se": float(second["tau_se"][j]),
                "difference_in_se": z,
            }
        )
    finite = [
        abs(r["difference_in_se"]) for r in rows if math.isfinite(r["large_tau"] - r["small_tau"])
    ]
    return rows, max(finite, default=math.nan)


def _race_numbers(profile, large, small, flipped, mirror, heights) -> dict[str, Any]:
    """Mirror test: large at d against small at 1 - d, in standard errors."""
    rows, worst = _mirror_rows(large, small, mirror, heights)
    entry: dict[str, Any] = {
        "mirror": rows,
        "max_difference_in_se": worst,
        "mirror_images": bool(worst <= MIRROR_SE),
        "large_first_at": [r["distance"] for r in rows if r["difference_in_se"] < -MIRROR_SE],
        "small_first_at": [r["distance"] for r in rows if r["difference_in_se"] > MIRROR_SE],
    }
    if flipped is not None:
        _, worst_flipped = _mirror_rows(large, flipped, mirror, heights)
        entry["max_difference_in_se_against_flipped_profile"] = worst_flipped
    return entry


def _names(profiles) -> str:
    return ", ".join(display_name(p) for p in profiles)


def _race_differences(entries: dict[str, dict[str, Any]]) -> list[str]:
    """The mirror test in words: one sentence for the symmetric shears, one per other shear,
    and the reason once."""
    symmetric = {p: e for p, e in entries.items() if e["mirror_images"]}
    other = {p: e for p, e in entries.items() if not e["mirror_images"]}
    differences = []
    if symmetric:
        worst = ", ".join(f"{e['max_difference_in_se']:.1f}" for e in symmetric.values())
        differences.append(
            f"{_names(symmetric)}: the large-rising and small-sinking gate curves are mirror "
            f"images (large at d against small at 1 - d: at most {worst} standard errors "
            f"apart, tolerance {MIRROR_SE:g}), so neither species is faster. Swapping the "
            "species and flipping the column is a symmetry of the rule, and these profiles "
            "are symmetric about ζ = 1/2."
        )
    for profile, e in other.items():
        lead = ", ".join(f"{d:g}" for d in e["large_first_at"]) or "none"
        trail = ", ".join(f"{d:g}" for d in e["small_first_at"]) or "none"
        differences.append(
            f"{display_name(profile)}: the curves are not mirror images (up to "
            f"{e['max_difference_in_se']:.0f} standard errors apart). The large are faster "
            f"over distances {lead}; the small over {trail}; the rest are ties."
        )
    flipped = {
        p: e for p, e in other.items() if "max_difference_in_se_against_flipped_profile" in e
    }
    if flipped:
        within = ", ".join(
            f"{e['max_difference_in_se_against_flipped_profile']:.1f} ({display_name(p)})"
            for p, e in flipped.items()
        )
        differences.append(
            "This is the profile, not the species: the small sinking under the flipped "
            f"profile f(1 - ζ) take the large-rising times to within {within} standard "
            "errors. Under these shears f is largest at the bottom, where the large start, and "
            "smallest at the top, where the small start."
        )
    return differences


def _continuum_gap(curves, closure: str, height: int, cells: int | None) -> dict[str, Any] | None:
    """How far the continuum's gate times (``closure``) are from the automaton's, per shear:
    the range of (τ automaton − τ continuum) / τ continuum over the gates and species
    (``cells`` None: each gate time on a converged grid)."""
    key = f"continuum_{closure}"
    gaps: dict[str, list[float]] = {}
    for profile, by_species in curves.items():
        for species in gates.SPECIES:
            c = by_species[species]
            if key not in c:
                return None
            rel = (c["tau"] - c[key]) / c[key]
            gaps.setdefault(profile, []).extend(rel[np.isfinite(rel)].tolist())
    ranges = {p: (min(g), max(g)) for p, g in gaps.items() if g}
    grid = "converged" if cells is None else cells
    return {"closure": closure, "height": height, "cells": grid, "relative_gap": ranges}


def _finite_depth_sentence(gap: dict[str, Any]) -> str:
    parts = ", ".join(
        f"{display_name(p)} {100 * lo:+.1f}% to {100 * hi:+.1f}%"
        for p, (lo, hi) in gap["relative_gap"].items()
    )
    return (
        f"The continuum's prediction at the automaton's depth N = {gap['height']} "
        "(`kinsieve.continuum.finite_depth`, no fitted parameter) against the "
        f"automaton's gate times, (τ automaton − τ continuum) / τ continuum: {parts}."
    )


def _gap_sentence(gap: dict[str, Any]) -> str:
    parts = ", ".join(
        f"{display_name(p)} {100 * lo:+.0f}% to {100 * hi:+.0f}%"
        for p, (lo, hi) in gap["relative_gap"].items()
    )
    sentence = (
        "The continuum with the automaton's exact current does not give the automaton's gate "
        f"times at N = {gap['height']} rows: (τ automaton − τ continuum) / τ continuum over "
        f"the gates of both species is {parts}."
    )
    if not all(hi < 0 for _, hi in gap["relative_gap"].values()):
        return sentence
    # Every gate passed early: the signature of the finite-size smearing explained here.
    return sentence + (
        " The gap is a finite-size effect, not the closure: each column of the automaton is a "
        "finite exclusion process whose shocks wander diffusively, so the ensemble profile is "
        "the sharp continuum solution smeared over the spread of shock positions (a width "
        "∝ N^(-1/2) in ζ). A 90% mark is reached when the leading tail of that spread gets "
        "there, so the automaton passes gates early, by an amount that depends on the gate and "
        "shrinks with N, though not as a power law (its local exponent rises from about 0.4 "
        "at N = 50 to about 0.63 at N = 1600); the continuum is the N → ∞ limit."
    )
