"""The benchmark's outputs: ``speed_vs_error.csv``, ``pareto.png`` and ``bench.md``."""

from __future__ import annotations

import csv
import io
import os
import platform
import time
from collections.abc import Mapping
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import numpy as np

from .. import BUILD_PROFILE, __version__, plotting
from .._io import save_figure, save_text
from ..profiles import display_name
from ..scenes._layout import remixing_label, remixing_note
from .measure import random_words_per_candidate_word, remixing_entries, run_bench
from .measurement import Measurement
from .peers import pyclaw as pyclaw_peer
from .scene import BENCH_METHODS, SCENES, SCHEMES, BenchScene, skipped

#: What :func:`kinsieve.bench.measure.remixing_entries` gives: by scene, what the reports
#: say of each closure's remixing continuum.
Remixing = Mapping[str, list[dict[str, Any]]]


def to_csv(rows: list[Measurement]) -> str:
    """The rows as CSV text."""
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=[f.name for f in fields(Measurement)])
    writer.writeheader()
    for row in rows:
        writer.writerow(
            {**asdict(row), "seconds": f"{row.seconds:.6g}", "l1_error": f"{row.l1_error:.6g}"}
        )
    return out.getvalue()


#: Errors above this are a method that left the physical range (∫|φ - φ_ref| dζ ≤ 1 for any
#: φ in [0, 1]): drawn as diverged on the plot edge, never allowed to set the axis.
DIVERGED_L1 = 1.0


#: One colour per method of :data:`BENCH_METHODS`, in order: matplotlib's ten, then two more.
COLOURS = (*(f"C{i}" for i in range(10)), "black", "darkgoldenrod")


def method_colour(method: str) -> str:
    """The one colour of ``method`` in every panel (fixed by its place in :data:`BENCH_METHODS`)."""
    return COLOURS[BENCH_METHODS.index(method)]


def _diverged(row: Measurement) -> bool:
    return not (np.isfinite(row.l1_error) and row.l1_error <= DIVERGED_L1)


def _reference_family(row: Measurement) -> str:
    """What a row's error is measured against, in the words of a panel: a larger automaton
    run, or a mean-field solution (closed form or a finer grid). Errors against different
    references never share an axis."""
    return "automaton" if row.reference.startswith("automaton") else "mean field"


def _families(rows: list[Measurement]) -> list[str]:
    """The reference families of ``rows``, the automaton's first."""
    seen = {_reference_family(r) for r in rows}
    return [f for f in ("automaton", "mean field") if f in seen]


def _pareto_panel(ax: Any, rows: list[Measurement], scene: str) -> set[str]:
    """One scene's methods on ``ax`` (rows of one reference family); returns the methods that
    diverged somewhere."""
    diverged: set[str] = set()
    edge = ax.get_xaxis_transform()  # x in seconds, y in axes fractions
    for method in _methods(rows):
        mine = [r for r in rows if r.scene == scene and r.method == method]
        good = [r for r in mine if not _diverged(r)]
        bad = [r for r in mine if _diverged(r)]
        style = {"color": method_colour(method), "gid": method}
        if good:
            ax.loglog([r.seconds for r in good], [r.l1_error for r in good], "o-", ms=4, **style)
        if bad:
            diverged.add(method)
            ax.plot(
                [r.seconds for r in bad],
                [0.97] * len(bad),
                "^",
                ms=8,
                transform=edge,
                clip_on=False,
                **{**style, "gid": f"{method}/diverged"},
            )
    finite = [r.l1_error for r in rows if r.scene == scene and not _diverged(r)]
    if finite:
        ax.set_ylim(min(finite) / 2.0, max(finite) * 2.0)
    ax.set_xscale("log")
    ax.set_yscale("log")
    return diverged


def _methods(rows: list[Measurement]) -> list[str]:
    """Methods present in ``rows``, in :data:`BENCH_METHODS` order."""
    seen = {r.method for r in rows}
    return [m for m in BENCH_METHODS if m in seen]


def pareto_figure(rows: list[Measurement], remixing: Remixing | None = None) -> Any:
    """Log seconds against log error, one line per method, one panel per scene.

    Errors measured against different references are never on one axis: one row of panels
    per reference family (a larger automaton run; the mean-field solution), each panel's
    error axis naming its reference. Each method keeps one colour in every panel
    (:func:`method_colour`). A measurement whose
    error is not finite or above :data:`DIVERGED_L1` is drawn as a triangle on the top edge at
    its cost and marked "diverged" in the legend; the error axis is set by the others only.
    The legend sits outside the panels. With ``remixing`` (:func:`remixing_entries` of a
    bench with remixing) each panel's title states q and each closure's D.
    """
    from matplotlib.lines import Line2D

    families = _families(rows)
    fig, axes = plotting.new_figure(
        len(families), len(SCENES), figsize=(13, 4.2 * len(families)), squeeze=False
    )
    diverged: set[str] = set()
    for family, row_axes in zip(families, axes, strict=True):
        mine = [r for r in rows if _reference_family(r) == family]
        for ax, scene in zip(row_axes, SCENES, strict=True):
            diverged |= _pareto_panel(ax, mine, scene)
            references = sorted({r.reference for r in mine if r.scene == scene})
            ax.set_xlabel("seconds (median)")
            ax.set_ylabel(f"L1 error at τ = 0.5\nagainst {'; '.join(references)}")
            setup = SCENES[scene]
            ax.set_title(
                f"{display_name(setup.profile)}, φ0 = {setup.phi0}: against {family}"
                + "".join(f"\n{remixing_label(e)}" for e in (remixing or {}).get(scene, []))
            )
            ax.grid(True, which="both", alpha=0.3)
    handles = [
        Line2D([], [], color=method_colour(m), marker="o", ms=4, label=m) for m in _methods(rows)
    ]
    for handle in handles:
        if handle.get_label() in diverged:
            handle.set_label(f"{handle.get_label()} (▲ diverged: error not finite or > 1)")
    fig.legend(handles=handles, loc="outside right upper", fontsize=8)
    return fig


def report_markdown(
    rows: list[Measurement],
    quick: bool,
    elapsed: float,
    draws: dict[str, float],
    remixing: Remixing | None = None,
) -> str:
    """``bench.md``: the machine, the scene, one table per scene, and how to read it;
    ``draws`` the random words per candidate word of each scene's automaton (a scene without
    one: not counted); ``remixing``
    (:func:`remixing_entries` of a bench with remixing) adds q, each closure's D and the
    methods not run with remixing."""
    remix = _remix_of(remixing)
    lines = [
        "# kinsieve: speed against error",
        "",
        f"kinsieve {__version__} ({BUILD_PROFILE} build), {'quick' if quick else 'full'} mode, "
        f"{os.cpu_count()} cores ({platform.processor() or platform.machine()}), "
        f"{elapsed:.0f} s in all. Times are medians of repeats, all measured in this one run: "
        "compare them with each other, not with another machine's.",
        "",
        "Scenes: k = 0.5, φ0 = 0.3, a 200-row column"
        + (f", remix q = {remix:g}" if remix > 0.0 else "")
        + ", error = ∫|φ - φ_ref| dζ at τ = 0.5.",
        "",
        *_skipped_note(remix),
    ]
    for scene in SCENES:
        lines += [
            f"## {scene} ({SCENES[scene].profile})",
            "",
            "| method | setting | seconds | L1 error | against | note |",
            "|---|---|---|---|---|---|",
        ]
        for r in (r for r in rows if r.scene == scene):
            lines.append(
                f"| {r.method} | {r.setting} | {r.seconds:.4g} | {r.l1_error:.3g} | "
                f"{r.reference} | {r.note} |"
            )
        lines += [
            "",
            _draws_line(draws.get(scene)),
            *_speedups(rows, scene),
            *_against_pyclaw(rows, scene),
            *(f"- {remixing_note(e)}" for e in (remixing or {}).get(scene, [])),
            "",
        ]
    return "\n".join([*lines, *_peer_note(remix)]) + "\n"


def _draws_line(draws: float | None) -> str:
    """What the automaton's random words per candidate word cost (None: not counted)."""
    if draws is None:
        return (
            "- Random words per candidate word are not counted with remixing (the core "
            "counts them for the thesis's rule only)."
        )
    return (
        f"- The automaton draws {draws:.3f} random words per candidate word "
        "(the price of its exact Bernoulli masks; 1 for a p of one binary digit)."
    )


def _remix_of(remixing: Remixing | None) -> float:
    """The q of :func:`remixing_entries`'s ``remixing`` (the bench's default without)."""
    for entries in (remixing or {}).values():
        return float(entries[0]["remix"])
    return BenchScene.remix


def _skipped_note(remix: float) -> list[str]:
    """The methods a bench with remixing q = ``remix`` did not run, and why ([] without)."""
    reasons = skipped(remix)
    if not reasons:
        return []
    return [
        "Not run with remixing (they cannot solve the remixing rule):",
        "",
        *(f"- {method}: {reason}." for method, reason in reasons.items()),
        "",
    ]


def _peer_note(remix: float = BenchScene.remix) -> list[str]:
    """Whether the optional PyClaw peer ran, and how to add it when it did not."""
    if any(method in skipped(remix) for method in pyclaw_peer.PYCLAW_METHODS):
        return ["PyClaw was not run: it solves the remix-free equation only (see above)."]
    reason = pyclaw_peer.missing()
    if reason is None:
        return ["PyClaw ran as a peer: the same mean-field problem in x = 1 - ζ (traffic_vc)."]
    return [f"PyClaw was skipped: {reason}. To include it: {pyclaw_peer.INSTALL}."]


def _speedups(rows: list[Measurement], scene: str) -> list[str]:
    """Our automaton against the numpy peer at equal columns."""
    ours = {r.size: r.seconds for r in rows if r.scene == scene and r.method == "automaton"}
    out = []
    for r in rows:
        if r.scene == scene and r.method == "numpy_automaton" and r.size in ours:
            out.append(
                f"- {r.size} columns: the automaton is {r.seconds / ours[r.size]:.0f}× "
                "faster than the numpy peer."
            )
    return out


def _against_pyclaw(rows: list[Measurement], scene: str) -> list[str]:
    """For every PyClaw row, the fastest of our continuum solvers at an error as small or
    smaller, and how many times faster it is (or that none reaches that error)."""
    ours = [
        r
        for r in rows
        if r.scene == scene and r.method in SCHEMES and not _diverged(r) and r.seconds > 0
    ]
    out = []
    for peer in rows:
        if peer.scene != scene or peer.method not in pyclaw_peer.PYCLAW_METHODS or _diverged(peer):
            continue
        enough = [r for r in ours if r.l1_error <= peer.l1_error]
        head = f"- {peer.method} {peer.setting}: L1 {peer.l1_error:.3g} in {peer.seconds:.3g} s"
        if not enough:
            out.append(f"{head}; none of ours reaches that error.")
            continue
        best = min(enough, key=lambda r: r.seconds)
        out.append(
            f"{head}; ours: {best.method} {best.setting}, L1 {best.l1_error:.3g} in "
            f"{best.seconds:.3g} s ({peer.seconds / best.seconds:.1f}× faster)."
        )
    return out


def write_bench(
    out: Path,
    quick: bool = False,
    *,
    seed: int = 1,
    progress: bool | None = False,
    remix: float = BenchScene.remix,
) -> list[Measurement]:
    """Run the benchmark and write ``speed_vs_error.csv``, ``pareto.png`` and ``bench.md``
    (``progress`` and ``remix`` as in :func:`run_bench`)."""
    if BUILD_PROFILE != "release":
        raise RuntimeError("refusing to time a debug build of kinsieve; install with pip install .")
    began = time.perf_counter()
    rows = run_bench(quick, seed=seed, progress=progress, remix=remix)
    # counted for the thesis's rule only: a bench with remixing reports none
    draws = random_words_per_candidate_word(quick, seed=seed) if remix == 0.0 else {}
    remixing = remixing_entries(quick, remix)
    out = Path(out)
    save_text(to_csv(rows), out / "speed_vs_error.csv")
    save_figure(pareto_figure(rows, remixing), out / "pareto.png")
    report = report_markdown(rows, quick, time.perf_counter() - began, draws, remixing)
    save_text(report, out / "bench.md")
    return rows
