"""Steady profiles of the remixing automaton against its exact stationary state, the
Gray–Chugunov closed form and the continuum with the remixing rule's current and diffusion
(kind ``"remixing"``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import automaton, continuum, exact, plotting
from ._context import RunContext
from ._layout import figure_grid, panel_label, remixing_continuum

#: Share of the run left out of the time average: the first half is the burn-in. From the
#: balanced start the simple-shear row fractions reach their noise floor by τ = 0.7 and then
#: relax by e every 0.08 τ or faster (k = 0.5, q = 0.2; ``tests/test_remix.py``); at other k
#: and q the report's L1 against its noise bound shows whether the window had relaxed.
BURN_IN_SHARE = 0.5


def render_remixing(context: RunContext):
    """One panel per q: the automaton's time-averaged rows, the exact profile, Gray–Chugunov."""
    s = context.scene
    ((profile, phi0),) = s.panels
    tau_end = context.tau_max(profile)
    figure = figure_grid(len(s.remixes), 1)
    axes = figure.subplots(1, len(s.remixes), squeeze=False)[0]
    figure.suptitle(s.title)
    arrays: dict[str, np.ndarray] = {}
    entries = []
    for i, q in enumerate(s.remixes):
        run = context.simulate(f"remix{i}", profile, phi0, tau_end, remix=q)
        entry, curves = _steady_profile(run, s.k, q)
        _draw(
            axes[i], np.asarray(run.zeta), curves, f"{panel_label(profile, phi0)}, {_label(entry)}"
        )
        arrays["zeta"] = np.asarray(run.zeta)
        for name, values in curves.items():
            arrays[f"{name}_{i}"] = values
        entries.append(entry)
    axes[0].legend(fontsize="small")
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


def _draw(ax: Any, zeta: np.ndarray, curves: dict[str, np.ndarray], title: str) -> None:
    ax.plot(curves["automaton"], zeta, "o", ms=3, label="automaton (late mean)")
    ax.plot(curves["exact"], zeta, "-", label="exact stationary")
    ax.plot(curves["gray_chugunov"], zeta, "--", label="Gray–Chugunov")
    ax.plot(curves["continuum"], zeta, ":", label="continuum, exact current")
    ax.set(xlabel="φ", ylabel=plotting.ZETA_LABEL, title=title, xlim=(0, 1), ylim=(0, 1))
