"""The tables of ``report.md``: every column defined once, and each scene kind's section.

Tables use readable column headings; a short legend under each table defines its columns (one
definition per key, in :data:`COLUMNS`). Each scene kind's report section is one function here
(its ``report`` in :data:`kinsieve.scenes.render.REGISTRY`), from the numbers its renderer
returned.
"""

from __future__ import annotations

from typing import Any

from ..profiles import display_name
from ._layout import closure_name
from .gate_race import MIRROR_SE

#: Heading and definition of every column a report table can have, by key.
COLUMNS: dict[str, tuple[str, str]] = {
    "velocity": ("velocity", "the chute's velocity profile (kinsieve.velocity)"),
    "law": ("law", "the chute's percolation law: shear (S = k u′) or constant (S_r)"),
    "segregation_length_automaton": (
        "x (s = 0.9)",
        "downslope distance at which the small flux's degree of segregation reaches 0.9, "
        "automaton (replica mean)",
    ),
    "segregation_length_se": ("SE", "its standard error over the replicas"),
    "segregation_length_closed_form": (
        "x (s = 0.9), closed form",
        "Gray & Thornton's solution with the automaton's exact current, (1 - √0.1) τ*/S_r",
    ),
    "segregation_length_automaton_closure": (
        "x (s = 0.9), continuum, exact current",
        "the continuum's, with the automaton's exact current",
    ),
    "segregation_length_mean_field": (
        "x (s = 0.9), continuum, mean field",
        "the continuum's, with the mean-field flux φ(1 - φ)",
    ),
    "shock_rows_off": (
        "rows off",
        "largest distance of the automaton's shock lines from the closed form with the exact "
        "current, in rows of equal flux",
    ),
    "flux_exact": (
        "flux exact",
        "the small particles through every cross-section equal the inflow's, in every replica",
    ),
    "profile": ("shear", "the shear profile, f = k g(ζ)"),
    "phi0": ("φ0", "fraction of small particles placed"),
    "closure": (
        "closure",
        "the continuum's flux: mean field φ(1 - φ) (the thesis's) or the "
        "automaton's exact current J(φ; k)/k, both in the limit of infinite depth; "
        "exact current, finite depth: the ensemble mean of an automaton of the scene's "
        "height N (kinsieve.continuum.finite_depth)",
    ),
    "tau_end": ("τ end", "length of the run"),
    "segregation_at_end": (
        "s at end",
        "degree of segregation at the last record, s = (m(0) - m) / (m(0) - φ̄/2) with m the "
        "mean height of the small particles and φ̄ their mean fraction: 0 mixed as at the "
        "start, 1 fully segregated (all small in the bottom φ̄ of the column)",
    ),
    "tau_90_segregated": ("τ (s = 0.9)", "first time the degree of segregation s reaches 0.9"),
    "tau_fully_segregated": (
        "τ frozen",
        "time at which every column was fully segregated, so nothing could move and the run "
        "stopped (n/a: not within the run)",
    ),
    "triple_point_tau": (
        "τ meet",
        "when the two shocks meet (from the flux through ζ = φ0, fitted as a straight line)",
    ),
    "triple_point_tau_mean_field": ("τ meet, mean field", "the thesis's prediction (τ = 1)"),
    "triple_point_tau_exact_current": (
        "τ meet, exact current",
        "the prediction with the automaton's exact current at this k",
    ),
    "closed_form_tau": ("τ meet, closed form", "the closed-form triple point of that closure"),
    "relative_error": ("rel. error", "relative distance of τ meet from the closed form"),
    "l1_vs_closed_form_mean": (
        "L1 mean",
        "∫ abs(φ - φ exact) dζ between the solver's and the exact cell averages, mean over τ",
    ),
    "l1_vs_closed_form_max": ("L1 max", "the same, largest over τ"),
    "noise_floor_l1": (
        "L1 noise",
        "the L1 distance binomial sampling noise alone would give (row pairs of the ensemble)",
    ),
    "l1_mean_over_tau": (
        "L1 mean",
        "∫ abs(φ automaton - φ continuum) dζ on the row pairs, mean over τ",
    ),
    "l1_max_over_tau": ("L1 max", "the same, largest over τ"),
    "tau_of_l1_max": ("τ of L1 max", "when the largest L1 distance occurs"),
    "max_abs_difference": (
        "max abs Δφ",
        "largest absolute φ automaton - φ continuum at any τ and ζ",
    ),
    "remix": ("q", "diffusive remixing q of the run"),
    "peclet": ("Pe", "Péclet number s k N / q of the remixing continuum (kinsieve.exact.peclet)"),
    "records_averaged": (
        "records",
        "records averaged into the automaton's steady profile (those of the second half of "
        "the run; the first half is the burn-in)",
    ),
    "l1_automaton_vs_exact": (
        "L1 automaton",
        "∫ abs(φ automaton - φ exact) dζ, row by row, with φ exact the canonical stationary "
        "profile (kinsieve.exact.remix_stationary)",
    ),
    "l1_noise_bound": (
        "L1 noise bound",
        "mean over rows of √(φ exact (1 - φ exact) / columns): the mean absolute sampling "
        "error of one record, which a time average can only lower",
    ),
    "l1_gray_chugunov_vs_exact": (
        "L1 Gray–Chugunov",
        "∫ abs(φ Gray–Chugunov - φ exact) dζ, row averages of the closed form at the same Pe",
    ),
    "continuum_diffusion": (
        "D continuum",
        "collective diffusion of the remixing rule at φ = ½ and f = k, in ζ² per τ "
        "(kinsieve.exact.remix_rule_diffusivity), with which the continuum of closure "
        '"automaton" solves the column',
    ),
    "l1_continuum_vs_exact": (
        "L1 continuum",
        '∫ abs(φ continuum - φ exact) dζ, row by row, the continuum of closure "automaton" '
        "(the remixing rule's exact current and diffusion) at the run's end, one cell a row",
    ),
    "shock": (
        "shock",
        "the two layers it separates, from the base up: 0 pure smallest, 0+1 the two smaller "
        "sizes, mix the initial mixture, 1+2 the two larger sizes, 2 pure largest",
    ),
    "automaton_rows": (
        "automaton",
        "shock height in rows (ζ N) in the automaton's ensemble mean: where the partial sum "
        "x0 or x0 + x1 that jumps there crosses the midpoint of its two closed-form states, "
        "interpolated between rows (± standard error over the replicas' heights)",
    ),
    "closed_form_rows_automaton": (
        "closed form, exact current",
        "height in rows of the ternary closed form (kinsieve.exact.ternary_shocks) with the "
        "automaton's exact current",
    ),
    "continuum_rows_automaton": (
        "continuum, exact current",
        "height in rows of the continuum (kinsieve.continuum.solve) with the exact current, "
        "measured as the automaton's",
    ),
    "closed_form_rows_mean_field": (
        "closed form, mean field",
        "the same with the mean-field flux (Gray & Ancey's, the thesis's closure)",
    ),
    "continuum_rows_mean_field": ("continuum, mean field", "the same with the mean-field flux"),
    "distance": ("distance", "how far the contaminant has moved from its starting wall, d"),
    "large_tau": (
        "large rising τ",
        "τ at which 90% of a bottom layer of large has risen past height d (mean ± standard "
        "error over replicas; no ± where every replica gave the same time)",
    ),
    "small_tau": (
        "small sinking τ",
        "τ at which 90% of a top layer of small has sunk past height 1 - d (the same distance)",
    ),
    "difference_in_se": (
        "difference / SE",
        f"(large - small) in standard errors; within ±{MIRROR_SE:g}: mirror images",
    ),
}


def _fmt(value: Any) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return ", ".join(_fmt(v) for v in value) or "none"
    return str(value)


def _cell(key: str, value: Any) -> str:
    if key == "profile" and isinstance(value, str):
        return display_name(value)
    if key == "closure" and isinstance(value, str):
        return closure_name(value, short=True)
    return _fmt(value)


def _with_se(value: float | None, se: float | None) -> str:
    """``τ ± SE``; the ± is left out where the standard error is 0 (identical replicas)."""
    if value is None or se is None or se == 0:
        return _fmt(value)
    return f"{value:.4g} ± {se:.1g}"


def _table(
    rows: list[dict[str, Any]], defined: set[str], cells: dict[str, Any] | None = None
) -> list[str]:
    """A Markdown table of ``rows`` (keys of :data:`COLUMNS`) and a legend defining the columns
    not yet in ``defined`` (which it extends: each column is defined once per report).
    ``cells`` gives preformatted values by key (e.g. τ ± SE)."""
    if not rows:
        return []
    keys = list(rows[0])
    cells = cells or {}
    head = [COLUMNS.get(k, (k, ""))[0] for k in keys]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(keys)]
    for i, r in enumerate(rows):
        values = [cells[k][i] if k in cells else _cell(k, r.get(k)) for k in keys]
        lines.append("| " + " | ".join(values) + " |")
    new = [k for k in keys if k in COLUMNS and k not in defined]
    defined.update(new)
    if not new:
        return lines
    legend = "; ".join(f"{COLUMNS[k][0]}: {COLUMNS[k][1]}" for k in new)
    rest = " Other columns as defined above." if len(new) < len(keys) else ""
    return [*lines, "", f"Columns: {legend}.{rest}"]


def gate_tables(n: dict[str, Any], defined: set[str]) -> list[str]:
    """Per profile: whether the curves are mirror images, and the gate times of both species."""
    lines: list[str] = []
    for profile, entry in n["profiles"].items():
        lines += [
            "",
            f"**{display_name(profile)}**: mirror images: {_fmt(entry['mirror_images'])} "
            f"(largest difference {entry['max_difference_in_se']:.1f} SE)",
            "",
        ]
        rows = [
            {k: r[k] for k in ("distance", "large_tau", "small_tau", "difference_in_se")}
            for r in entry["mirror"]
        ]
        cells = {
            "large_tau": [_with_se(r["large_tau"], r["large_se"]) for r in entry["mirror"]],
            "small_tau": [_with_se(r["small_tau"], r["small_se"]) for r in entry["mirror"]],
            "difference_in_se": [f"{r['difference_in_se']:.1f}" for r in entry["mirror"]],
        }
        lines += _table(rows, defined, cells)
    return lines


def panel_table(n: dict[str, Any], defined: set[str]) -> list[str]:
    """One row per panel (kinds ``"evolution"`` and ``"continuum"``)."""
    return _table(n["panels"], defined)


def comparison_table(n: dict[str, Any], defined: set[str]) -> list[str]:
    """The panel, its grid, and one row per continuum drawn against the automaton."""
    rows = [{"closure": c, **v} for c, v in n["closures"].items()]
    return [
        f"{display_name(n['profile']).capitalize()}, φ0 = {_fmt(n['phi0'])}, on {n['grid']}.",
        "",
        *_table(rows, defined),
    ]


def remixing_table(n: dict[str, Any], defined: set[str]) -> list[str]:
    """The panel and one row per q (kind ``"remixing"``)."""
    return [
        f"{display_name(n['profile']).capitalize()}, φ0 = {_fmt(n['phi0'])}, "
        f"τ end = {_fmt(n['tau_end'])}.",
        "",
        *_table(n["remixes"], defined),
    ]


def mixture_table(n: dict[str, Any], defined: set[str]) -> list[str]:
    """The mixture, one row per shock, and the final layering (kind ``"mixture"``)."""
    x = ", ".join(f"{v:.4g}" for v in n["fractions_realised"])
    meetings = "; ".join(
        f"{closure_name(c, short=True)} τ = {_fmt(t)}" for c, t in n["interaction_tau"].items()
    )
    shown = ("shock", "automaton_rows", "closed_form_rows_", "continuum_rows_")
    rows = [{k: v for k, v in r.items() if k.startswith(shown)} for r in n["shocks"]]
    cells = {
        "automaton_rows": [
            _with_se(r["automaton_rows"], r["automaton_se_rows"]) for r in n["shocks"]
        ]
    }
    final = "; ".join(
        f"{closure_name(c, short=True)}: {_fmt(v['l1_automaton_vs_continuum'])} from the "
        f"continuum, {_fmt(v['l1_automaton_vs_closed_form'])} from the closed form"
        for c, v in n["final"].items()
    )
    return [
        f"{display_name(n['profile']).capitalize()}, fractions (x0, x1, x2) = ({x}) as placed, "
        f"remix q = {_fmt(n['remix'])}, τ end = {_fmt(n['tau_end'])}, {n['replicas']} "
        f"replicas. First shock interaction of the closed form: {meetings}. Shock heights "
        f"in rows at τ = {_fmt(n['shocks'][0]['tau'])}, the record nearest half the earlier "
        "of the two (every shock apart from the others and from the walls):",
        "",
        *_table(rows, defined, cells),
        "",
        "Final layering at τ end, the share of the column holding another species than "
        f"predicted (∫ Σ_i abs(Δx_i) dζ / 2, the automaton's last record): {final}.",
    ]
