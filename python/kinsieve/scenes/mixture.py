"""Three sizes under constant f: the automaton's layers against the ternary closed form and the
continuum (kind ``"mixture"``, beyond the thesis).

From a balanced start of three species the column sorts into five layers separated by four
shocks (:func:`kinsieve.exact.ternary_shocks`): pure smallest at the base under a layer of the
two smaller ones, the initial mixture, a layer of the two larger ones and pure largest at the
surface. The figure draws each species' fraction over (τ, ζ) from the automaton ensemble with
the closed-form shock paths on top, and the final layering of the automaton against the
continuum and the closed form. The report gives the shock heights, in rows, at one time before
the shocks first interact.

Where a shock is (:func:`shock_heights`): every shock is a jump of a partial sum of species,
y_0 = x_0 (shocks 1 and 3) or y_1 = x_0 + x_1 (shocks 2 and 4), between two states the closed
form gives; its height is where that partial sum crosses the midpoint of the two states,
interpolated between rows (or cells), scanning from the base for the two lower shocks and from
the surface for the two upper ones (:func:`kinsieve.compare.fronts`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import compare, continuum, exact, plotting
from ._context import RunContext
from ._layout import (
    THEORY_STYLE,
    _theory_line,
    add_colorbar,
    closure_name,
    figure_grid,
    overlay_exact_shocks,
    theory_legend,
    wrapped_title,
)
from .model import MIXTURE_REPLICAS as REPLICAS  # the kind's rules check columns against it

#: The measurement time as a share of the closed form's first shock interaction: halfway, so
#: that all four shocks are apart from each other and from the walls.
MEASURE_AT = 0.5
#: How the report names the five layers, from the base up (species 0 is the smallest).
LAYERS = ("0", "0+1", "mix", "1+2", "2")
#: How the figure names the three species.
SPECIES_LABELS = ("smallest", "middle", "largest")
#: Colour of each species' lines in the layering panel (none of them a theory colour).
SPECIES_COLOURS = tuple(plotting.curve_colours(3))
#: Room beyond [0, 1] on the fraction axis, so pure layers (0 or 1) are off the spines.
_FRACTION_MARGIN = 0.1


def shock_heights(
    zeta: np.ndarray, fractions: np.ndarray, shocks: exact.TernaryShocks
) -> np.ndarray:
    """Heights ζ of the four shocks of ``shocks`` in profiles of the three fractions.

    Parameters
    ----------
    zeta
        ``(m,)`` row or cell centres.
    fractions
        ``(3, m)`` fractions of one profile, or ``(n, 3, m)`` for n profiles.
    shocks
        The closed form whose states set the crossing levels
        (:func:`kinsieve.exact.ternary_shocks`).

    Returns
    -------
    numpy.ndarray
        ``(4,)`` (or ``(n, 4)``) heights from the bottom up; 0 (lower shocks) or 1 (upper ones)
        where a shock has not left its wall.
    """
    x = np.asarray(fractions, dtype=np.float64)
    single = x.ndim == 2
    x = x[None] if single else x
    y0, y1 = x[:, 0], x[:, 0] + x[:, 1]
    states = shocks.states
    # compare.fronts(ζ, y, φ0) crosses (1 + φ0)/2 from the base and φ0/2 from the surface:
    # the midpoints of the jumps 1 → φ0 and φ0 → 0 of y.
    out = np.stack(
        [
            compare.fronts(zeta, y0, float(states[1, 0]))[:, 0],  # pure 0 | 0+1: y0 1 → a
            compare.fronts(zeta, y1, float(1.0 - states[2, 2]))[:, 0],  # 0+1 | mix: y1 1 → x0+x1
            compare.fronts(zeta, y0, float(states[2, 0]))[:, 1],  # mix | 1+2: y0 x0 → 0
            compare.fronts(zeta, y1, float(states[3, 1]))[:, 1],  # 1+2 | pure 2: y1 b → 0
        ],
        axis=1,
    )
    return out[0] if single else out


def render_mixture(context: RunContext):
    """Each species' fraction over (τ, ζ) from the automaton with the closed-form shocks, and
    the final layering against the continuum and the closed form."""
    s = context.scene
    spec = s.continuum_spec
    profile = s.profiles[0]
    sieve = None if s.sieve is None else np.array(s.sieve)
    tau_end = context.tau_max(profile)
    runs = [
        context.simulate_mixture(f"replica{r}", profile, tau_end, s.columns // REPLICAS)
        for r in range(REPLICAS)
    ]
    tau = np.asarray(runs[0].tau)
    zeta = np.asarray(runs[0].zeta)
    replicas = np.stack([np.asarray(run.fractions) for run in runs])  # (R, n, 3, N)
    mean = replicas.mean(axis=0)
    # The theory starts from the mixture the automaton holds (the balanced start's counts).
    x = mean[0].mean(axis=1)
    shocks = {c: exact.ternary_shocks(x, sieve=sieve, closure=c, k=s.k) for c in spec.closures}
    solutions: dict[str, Any] = {
        c: continuum.solve(
            fractions=x,
            sieve=sieve,
            remix=s.remix,
            height=s.height if s.remix > 0.0 else None,
            profile=profile,
            k=s.k,
            cells=spec.map_cells,
            tau=tau,
            scheme=spec.scheme,
            closure=c,
        )
        for c in spec.closures
    }
    first_meeting = min(sh.interaction_tau for sh in shocks.values())
    at = int(np.argmin(np.abs(tau - min(MEASURE_AT * first_meeting, tau_end))))
    closed = _closed_at(zeta, float(tau[-1]), x, s.k, shocks)
    rows = _shock_rows(s.height, tau, at, zeta, mean, replicas, shocks, solutions)
    numbers: dict[str, Any] = {
        "profile": profile,
        "fractions": list(s.fractions),
        "fractions_realised": x.tolist(),
        "remix": s.remix,
        "tau_end": float(tau[-1]),
        "replicas": REPLICAS,
        "interaction_tau": {c: sh.interaction_tau for c, sh in shocks.items()},
        "shocks": rows,
        "final": _final_layering(mean[-1], closed, solutions),
    }
    figure = _draw(context, tau, zeta, mean, shocks, solutions, x, at)
    arrays: dict[str, np.ndarray] = {"tau": tau, "zeta": zeta, "automaton": mean.astype(np.float32)}
    for c, sol in solutions.items():
        arrays["continuum_zeta"] = np.asarray(sol.zeta)
        arrays[f"continuum_{c}"] = np.asarray(sol.fractions).astype(np.float32)
    for c, sh in shocks.items():
        arrays[f"closed_form_states_{c}"] = np.asarray(sh.states)
        arrays[f"closed_form_speeds_{c}"] = np.asarray(sh.speeds)
    return figure, arrays, numbers, _notes(rows, spec.closures)


def _shock_rows(
    height: int,
    tau: np.ndarray,
    at: int,
    zeta: np.ndarray,
    mean: np.ndarray,
    replicas: np.ndarray,
    shocks: dict[str, exact.TernaryShocks],
    solutions: dict[str, Any],
) -> list[dict[str, Any]]:
    """One row per shock at record ``at``: heights in rows (ζ N) of the automaton (± SE over
    the replicas), of each closure's closed form and continuum, and their distances."""
    levels = next(iter(shocks.values()))
    automaton = shock_heights(zeta, mean[at], levels) * height
    each = shock_heights(zeta, replicas[:, at], levels) * height  # (R, 4)
    se = each.std(axis=0, ddof=1) / np.sqrt(each.shape[0])
    rows = []
    for i in range(4):
        row: dict[str, Any] = {
            "shock": f"{LAYERS[i]} / {LAYERS[i + 1]}",
            "tau": float(tau[at]),
            "automaton_rows": float(automaton[i]),
            "automaton_se_rows": float(se[i]),
        }
        for c, sh in shocks.items():
            closed = float(sh.positions(float(tau[at]))[i]) * height
            sol = solutions[c]
            cont = float(shock_heights(np.asarray(sol.zeta), sol.fractions[at], sh)[i]) * height
            row[f"closed_form_rows_{c}"] = closed
            row[f"continuum_rows_{c}"] = cont
            row[f"automaton_minus_closed_form_{c}"] = float(automaton[i]) - closed
            row[f"continuum_minus_automaton_{c}"] = cont - float(automaton[i])
        rows.append(row)
    return rows


def _closed_at(
    zeta: np.ndarray,
    tau_end: float,
    fractions: np.ndarray,
    k: float,
    shocks: dict[str, exact.TernaryShocks],
) -> dict[str, np.ndarray | None]:
    """By closure, the closed form's ``(3, m)`` fractions at ``tau_end``, or None where it does
    not reach that time (past the first interaction with a sieve other than all ones)."""
    out: dict[str, np.ndarray | None] = {}
    for c, sh in shocks.items():
        reaches = tau_end <= sh.interaction_tau or _all_ones(sh)
        out[c] = (
            exact.ternary(zeta, tau_end, fractions, sieve=sh.sieve, closure=c, k=k)
            if reaches
            else None
        )
    return out


def _all_ones(shocks: exact.TernaryShocks) -> bool:
    return bool(np.all(shocks.sieve[np.triu_indices(3, 1)] == 1.0))


def _final_layering(
    final: np.ndarray, closed: dict[str, np.ndarray | None], solutions: dict[str, Any]
) -> dict[str, dict[str, float | None]]:
    """By closure: the L1 distance (:func:`_l1`) of the automaton's last record from the
    continuum (averaged onto the rows) and from the closed form (None where it has none)."""
    out: dict[str, dict[str, float | None]] = {}
    for c, sol in solutions.items():
        cells = np.asarray(sol.fractions[-1])
        factor = cells.shape[1] // final.shape[1]
        rows = compare.block_average(cells, factor) if factor > 1 else cells
        same_grid = rows.shape == final.shape
        form = closed[c]
        out[c] = {
            "l1_automaton_vs_continuum": _l1(final, rows) if same_grid else None,
            "l1_automaton_vs_closed_form": None if form is None else _l1(final, form),
        }
    return out


def _l1(a: np.ndarray, b: np.ndarray) -> float:
    """∫ Σ_i |a_i - b_i| dζ / 2 of two ``(3, m)`` profiles on the same heights: the share of
    the column holding another species than it should."""
    return float(0.5 * np.abs(a - b).sum(axis=0).mean())


def _draw(
    context: RunContext,
    tau: np.ndarray,
    zeta: np.ndarray,
    mean: np.ndarray,
    shocks: dict[str, exact.TernaryShocks],
    solutions: dict[str, Any],
    x: np.ndarray,
    at: int,
) -> Any:
    """Three maps (one per species) with the closed-form shocks, the layers at the time of
    the report's shock heights and the final layering."""
    s = context.scene
    widths = [1.0, 1.0, 1.0, 0.8, 0.8]
    figure = figure_grid(5, 1, wide=widths)
    grid = figure.add_gridspec(1, 5, width_ratios=widths)
    wrapped_title(
        figure,
        f"{s.title}\nautomaton {s.height} × {s.columns} ({REPLICAS} replicas), k = {s.k:g}; "
        f"white dotted: τ = {tau[at]:.3g}, where the report gives the shock heights",
    )
    axes = []
    for i, name in enumerate(SPECIES_LABELS):
        ax = figure.add_subplot(grid[0, i])
        plotting.phi_map(
            tau, zeta, mean[:, i], ax=ax, colorbar=False, title=f"x{i} ({name}),\nautomaton"
        )
        _overlay_shocks(ax, shocks, s.k, float(tau[-1]))
        ax.axvline(float(tau[at]), color="white", lw=0.7, ls=":")
        axes.append(ax)
    add_colorbar(figure, axes, label="fraction of the species")
    # Three sizes have no triple point: the marks are where two shocks of one partial sum meet.
    theory_legend(figure, {"exact"}, closures=tuple(shocks), point="shocks meet")
    any_closed: dict[str, np.ndarray | None] = {}
    for column, record, what in ((3, at, "layers"), (4, len(tau) - 1, "final layering")):
        closed = _closed_at(zeta, float(tau[record]), x, s.k, shocks)
        any_closed.update({c: v for c, v in closed.items() if v is not None})
        ax = figure.add_subplot(grid[0, column])
        _layering_panel(ax, zeta, mean[record], record, solutions, closed)
        ax.set_title(f"{what}\nat τ = {tau[record]:.3g}")
    plotting.legend_outside(ax, handles=_layering_legend(solutions, any_closed))
    return figure


def _overlay_shocks(
    ax: Any, shocks: dict[str, exact.TernaryShocks], k: float, tau_end: float
) -> None:
    """The closed-form shock paths of each closure: with the sieve all ones the two binary
    solutions of x0 and x0 + x1 for every τ (:func:`kinsieve.exact.ternary`), otherwise the
    four ternary shocks up to their first interaction."""
    for closure, sh in shocks.items():
        if _all_ones(sh):
            x0, x1, _ = (float(v) for v in sh.fractions)
            for phi0 in (x0, x0 + x1):
                if 0.0 < phi0 < 1.0:
                    overlay_exact_shocks(ax, phi0, k, tau_end, (closure,))
            continue
        times = np.array([0.0, min(sh.interaction_tau, tau_end)])
        for path in sh.positions(times):
            _theory_line(ax, times, path, closure)


#: The closed form's line in the layering panels (the continua use their closure's dashes).
_CLOSED_STYLE: dict[str, Any] = {"ls": "-", "lw": 0.7}
#: The automaton's line in the layering panels: broad and pale, under the others.
_AUTOMATON_STYLE: dict[str, Any] = {"lw": 2.4, "alpha": 0.45}


def _layering_panel(
    ax: Any,
    zeta: np.ndarray,
    fractions: np.ndarray,
    record: int,
    solutions: dict[str, Any],
    closed: dict[str, np.ndarray | None],
) -> None:
    """The fractions of one record: automaton (thick), each continuum (its closure's line
    style) and the first closure's closed form where it reaches that time (dotted)."""
    shown = [v for v in closed.values() if v is not None][:1]
    for i, colour in enumerate(SPECIES_COLOURS):
        ax.plot(fractions[i], zeta, color=colour, **_AUTOMATON_STYLE)
        for c, sol in solutions.items():
            ax.plot(sol.fractions[record][i], sol.zeta, color=colour, ls=THEORY_STYLE[c]["ls"])
        for form in shown:
            ax.plot(form[i], zeta, color=colour, **_CLOSED_STYLE)
    margin = _FRACTION_MARGIN
    ax.set(xlabel="fraction", ylabel=plotting.ZETA_LABEL, xlim=(-margin, 1 + margin), ylim=(0, 1))


def _layering_legend(solutions: dict[str, Any], closed: dict[str, np.ndarray | None]) -> list[Any]:
    """One entry per species colour and per line drawn in the layering panels: the automaton,
    every continuum (each closure) and the closed form where one is drawn."""
    from matplotlib.lines import Line2D

    grey = "0.3"
    handles = [
        Line2D([], [], color=colour, lw=2.4, label=f"x{i} ({name})")
        for i, (colour, name) in enumerate(zip(SPECIES_COLOURS, SPECIES_LABELS, strict=True))
    ]
    handles.append(Line2D([], [], color=grey, **_AUTOMATON_STYLE, label="automaton"))
    for c in solutions:
        label = f"continuum, {closure_name(c, short=True)}"
        handles.append(Line2D([], [], color=grey, ls=THEORY_STYLE[c]["ls"], label=label))
    drawn = [c for c, v in closed.items() if v is not None][:1]
    for c in drawn:
        label = f"closed form, {closure_name(c, short=True)}"
        handles.append(Line2D([], [], color=grey, **_CLOSED_STYLE, label=label))
    return handles


def _notes(rows: list[dict[str, Any]], closures: tuple[str, ...]) -> list[str]:
    """The report's notes: how far each closure's closed form and continuum put the shocks
    from the automaton's, in rows."""
    se = max(r["automaton_se_rows"] for r in rows)
    notes = []
    for c in closures:
        off = max(abs(r[f"automaton_minus_closed_form_{c}"]) for r in rows)
        worst = max(abs(r[f"continuum_minus_automaton_{c}"]) for r in rows)
        notes.append(
            f"at τ = {rows[0]['tau']:.3g} the automaton's shocks are within {off:.2f} rows of "
            f"the closed form with the {closure_name(c)}, and that closure's continuum within "
            f"{worst:.2f} rows of them (largest standard error of the automaton's "
            f"{se:.2f} rows)"
        )
    return notes
