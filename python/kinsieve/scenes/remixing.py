"""Steady profiles of the remixing automaton against its exact stationary state, the
Gray–Chugunov closed form and the continuum with the remixing rule's current and diffusion
(kind ``"remixing"``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import automaton, continuum, exact, plotting
from ._context import RunContext
from ._layout import figure_grid, panel_label, remixing_continuum, wrapped_title

#: Share of the run left out of the time average: the first half is the burn-in. From the
#: balanced start the simple-shear row fractions reach their noise floor by τ = 0.7 and then
#: relax by e every 0.08 τ or faster (k = 0.5, q = 0.2; ``tests/test_remix.py``); at other k
#: and q the report's L1 against its noise bound shows whether the window had relaxed.
BURN_IN_SHARE = 0.5


def render_remixing(context: RunContext):
    """One column per q: the automaton's time-averaged rows, the exact profile and
    Gray–Chugunov (top), and each one's difference from the exact profile (bottom)."""
    s = context.scene
    ((profile, phi0),) = s.panels
    tau_end = context.tau_max(profile)
    figure = figure_grid(len(s.remixes), 2, height=3.0)
    axes = figure.subplots(2, len(s.remixes), squeeze=False, sharey=True)
    wrapped_title(
        figure,
        f"{s.title}\nk = {s.k:g}, N = {s.height} rows × {s.columns} columns; bottom: "
        "difference from the exact stationary profile, grey: ± one record's sampling "
        "deviation",
    )
    arrays: dict[str, np.ndarray] = {}
    entries = []
    for i, q in enumerate(s.remixes):
        run = context.simulate(f"remix{i}", profile, phi0, tau_end, remix=q)
        entry, curves = _steady_profile(run, s.k, q)
        title = f"{panel_label(profile, phi0)}\n{_label(entry)}"
        _draw(axes[0, i], np.asarray(run.zeta), curves, title)
        _draw_residuals(axes[1, i], np.asarray(run.zeta), curves, run.columns)
        arrays["zeta"] = np.asarray(run.zeta)
        for name, values in curves.items():
            arrays[f"{name}_{i}"] = values
        entries.append(entry)
    figure.legend(
        handles=axes[0, 0].get_lines(), loc="outside lower center", ncol=len(curves_styles())
    )
    numbers = {"profile": profile, "phi0": phi0, "tau_end": tau_end, "remixes": entries}
    return figure, arrays, numbers, []


def _label(entry: dict[str, Any]) -> str:
    return f"q = {entry['remix']:g}, Pe = {entry['peclet']:.3g}"


def _steady_profile(run: automaton.Run, k: float, q: float):
    """The late time average of ``run``'s rows, the exact and the Gray–Chugunov row fractions,
    and their L1 distances (∫ dζ: the mean over rows)."""
    height, columns = run.phi.shape[1], run.columns
    late = run.tau > BURN_IN_SHARE * run.tau[-1]
    measured = np.asarray(run.phi[late]).mean(axis=0)
    expected = exact.remix_stationary(
        height, columns, phi0=run.phi0, profile=run.profile, k=k, remix=q
    )
    pe = exact.peclet(height, k=k, remix=q)
    edges = np.linspace(0.0, 1.0, height + 1)
    closed = np.diff(exact.gray_chugunov_mass(edges, run.phi0_realised, peclet=pe)) * height
    entry = {
        "remix": q,
        "peclet": pe,
        "records_averaged": int(late.sum()),
        "l1_automaton_vs_exact": float(np.mean(np.abs(measured - expected))),
        "l1_noise_bound": noise_bound(expected, columns),
        "l1_gray_chugunov_vs_exact": float(np.mean(np.abs(closed - expected))),
    }
    # The continuum with the rule's current and diffusion at the run's end, one cell per row
    # (the row fractions themselves).
    sol = continuum.solve(
        phi0=run.phi0_realised,
        profile=run.profile,
        k=k,
        cells=height,
        closure="automaton",
        remix=q,
        height=height,
        tau=float(run.tau[-1]),
    )
    solved = np.asarray(sol.phi)[-1]
    entry.update(
        continuum_diffusion=remixing_continuum(sol)["diffusion"],
        l1_continuum_vs_exact=float(np.mean(np.abs(solved - expected))),
    )
    curves = {
        "automaton": measured,
        "exact": expected,
        "gray_chugunov": closed,
        "continuum": solved,
    }
    return entry, curves


def noise_bound(expected: np.ndarray, columns: int) -> float:
    """Mean over rows of the binomial standard deviation √(φ(1 - φ)/columns) of one record's
    row fraction: the mean absolute sampling error of one record is at most this, and a time
    average over several records can only lower it."""
    return float(np.mean(np.sqrt(expected * (1.0 - expected) / columns)))


def curves_styles() -> dict[str, dict[str, Any]]:
    """How each curve of the figure is drawn, by name: the automaton as points, the exact
    profile as a line under them, Gray–Chugunov dashed, the continuum (the rule's exact current
    and diffusion) dotted, each in its own colour."""
    automaton_colour, exact_colour, gray_colour, continuum_colour = plotting.curve_colours(4)
    return {
        "automaton": {
            "marker": "o",
            "ls": "",
            "ms": 3,
            "mfc": "none",
            "color": automaton_colour,
            "label": "automaton (late mean)",
            "zorder": 3,
        },
        "exact": {"ls": "-", "lw": 1.0, "color": exact_colour, "label": "exact stationary"},
        "gray_chugunov": {"ls": "--", "lw": 1.0, "color": gray_colour, "label": "Gray–Chugunov"},
        "continuum": {
            "ls": ":",
            "lw": 1.2,
            "color": continuum_colour,
            "label": "continuum, exact current",
        },
    }


def _draw(ax: Any, zeta: np.ndarray, curves: dict[str, np.ndarray], title: str) -> None:
    for name, style in curves_styles().items():
        ax.plot(curves[name], zeta, **style)
    ax.set(xlabel="φ", ylabel=plotting.ZETA_LABEL, title=title, xlim=(0, 1), ylim=(0, 1))


def _draw_residuals(ax: Any, zeta: np.ndarray, curves: dict[str, np.ndarray], columns: int) -> None:
    """The automaton, Gray–Chugunov and the continuum minus the exact profile, with the
    binomial deviation of one record's row fraction (a time average scatters less) shaded."""
    expected = curves["exact"]
    spread = np.sqrt(expected * (1.0 - expected) / columns)
    ax.fill_betweenx(zeta, -spread, spread, color="0.88", lw=0)
    ax.axvline(0.0, color="0.5", lw=0.6)
    styles = curves_styles()
    for name in ("automaton", "gray_chugunov", "continuum"):
        ax.plot(curves[name] - expected, zeta, **styles[name])
    from matplotlib.ticker import MaxNLocator

    ax.set(xlabel="φ − φ exact", ylabel=plotting.ZETA_LABEL, ylim=(0, 1))
    # Few ticks, centred on 0: small differences have long tick labels.
    ax.xaxis.set_major_locator(MaxNLocator(nbins=4, symmetric=True))
