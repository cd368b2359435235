"""Speed against error: the reproducible benchmark report behind ``kinsieve bench``.

Every method solves the same scene (a profile, φ0, k, a 200-row column, up to τ = 0.5) in the
same process, so its seconds can be set against its error and against its peers':

* ``automaton``: kinsieve's automaton at growing ensembles (columns 2^8 … 2^18); error = L1
  distance of its pair-averaged profile from a reference run 4× larger than the largest
  (so the 1/√columns law and the reference's own noise floor both show);
* ``numpy_automaton``: the peer, the same rule in plain numpy, measured the same way. Both
  start from the same balanced lattice, built outside the timing (the initialiser has its own
  criterion bench), so their ratio is the ratio of the two implementations of the rule;
* ``godunov``, ``muscl``, ``weno5``: the continuum solvers (mean-field closure) at growing
  cells; error against the closed form (constant f) or a 4× finer WENO5 solution (Bagnold);
* ``finite_difference``: the thesis's method, centred differences without shock capturing,
  against the same reference; it is reported with how it fails;
* ``continuum_mean_field`` and ``continuum_automaton``: the continuum (WENO5) against the
  automaton reference. Mean field leaves an error floor no resolution removes; the automaton's
  exact current removes most of it;
* ``continuum_finite_depth``: the exact-current continuum at the scene's 200 rows
  (``height=``, :mod:`kinsieve.finite_depth`), which predicts what is left: the finite-depth
  smearing of the automaton's ensemble mean.
* ``pyclaw_classic1``, ``pyclaw_classic2_mc``, ``pyclaw_sharpclaw``: the optional peer,
  Clawpack's PyClaw on the same mean-field problem at the same cells, against the same
  reference (:mod:`kinsieve.peers.pyclaw`); skipped, with a note in ``bench.md``, when
  clawpack is not installed.

Each time is the median of several repeats. Figures are comparable only within one run.
"""

from __future__ import annotations

import argparse
import csv
import io
import os
import platform
import statistics
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, fields
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from . import BUILD_PROFILE, __version__, compare, continuum, exact, plotting
from ._io import save_figure, save_text
from ._progress import progress_bar, progress_flag
from .automaton import initial_lattice, simulate
from .baselines import finite_difference, numpy_automaton
from .peers import pyclaw as pyclaw_peer
from .profiles import bond_probabilities, display_name, shape_values


@dataclass(frozen=True)
class BenchScene:
    """What every method of one scene solves: a named profile, its parameters and the end time.

    Attributes
    ----------
    profile : str
        A named profile shape (:data:`kinsieve.profiles` names).
    k : float
        Swap probability scale.
    phi0 : float
        Uniform starting concentration of small particles.
    height : int
        Rows of the automaton's column.
    tau : float
        Final dimensionless time.
    """

    profile: str
    k: float
    phi0: float
    height: int
    tau: float


#: The two scenes: the headline (constant f) and Bagnold shear.
SCENES = {
    "constant": BenchScene(profile="simple", k=0.5, phi0=0.3, height=200, tau=0.5),
    "bagnold": BenchScene(profile="bagnold", k=0.5, phi0=0.3, height=200, tau=0.5),
}
SCHEMES = continuum.SCHEMES
METHODS = (
    "automaton",
    "numpy_automaton",
    *SCHEMES,
    "finite_difference",
    "continuum_mean_field",
    "continuum_automaton",
    "continuum_finite_depth",
    *pyclaw_peer.METHODS,
)
#: The price of the closure: (method, closure, at the automaton's finite depth?). Each
#: closure's N → ∞ limit, and the exact current at the scene's own number of rows.
CLOSURE_VARIANTS = (
    ("continuum_mean_field", "mean_field", False),
    ("continuum_automaton", "automaton", False),
    ("continuum_finite_depth", "automaton", True),
)


@dataclass(frozen=True)
class Sizes:
    """How far each method is pushed."""

    columns: tuple[int, ...]
    numpy_columns: tuple[int, ...]
    cells: tuple[int, ...]
    closure_cells: tuple[int, ...]
    fd_cells: tuple[int, ...]
    repeats: int

    def measurements_per_scene(self) -> int:
        """How many rows :meth:`SceneBench.measurements` yields with these sizes."""
        return (
            len(self.columns)
            + len(self.numpy_columns)
            + len(SCHEMES) * len(self.cells)
            + len(self.fd_cells)
            + len(CLOSURE_VARIANTS) * len(self.closure_cells)
            + (len(pyclaw_peer.METHODS) * len(self.cells) if pyclaw_peer.missing() is None else 0)
        )

    @classmethod
    def for_mode(cls, quick: bool) -> Sizes:
        """The full report, or the quick one (CI: a few minutes on two cores)."""
        if quick:
            return cls(
                columns=(2**8, 2**10, 2**12, 2**14),
                numpy_columns=(2**8, 2**10),
                cells=(100, 200, 400, 800),
                closure_cells=(100, 200, 400),
                fd_cells=(50, 100, 200),
                repeats=3,
            )
        return cls(
            columns=tuple(2**e for e in range(8, 19, 2)),
            numpy_columns=(2**8, 2**10, 2**12),
            cells=(100, 200, 400, 800, 1600, 3200),
            closure_cells=(100, 200, 400, 800, 1600),
            fd_cells=(50, 100, 200, 400, 800),
            repeats=3,
        )


@dataclass(frozen=True)
class Measurement:
    """One row of ``speed_vs_error.csv``.

    Attributes
    ----------
    scene : str
        ``"constant"`` or ``"bagnold"``.
    method : str
        One of :data:`METHODS`.
    setting : str
        What was varied, e.g. ``"columns=4096"`` or ``"cells=400"``.
    size : int
        The varied number (columns or cells).
    seconds : float
        Median wall time of one solve over ``repeats``.
    l1_error : float
        ∫|φ - φ_ref| dζ at the final time (NaN where the method blew up).
    reference : str
        What the error is measured against.
    repeats : int
        Timed repeats.
    note : str
        How a failing method failed, or anything else worth reading.
    """

    scene: str
    method: str
    setting: str
    size: int
    seconds: float
    l1_error: float
    reference: str
    repeats: int
    note: str = ""


def l1(a: np.ndarray, b: np.ndarray) -> float:
    """∫|a - b| dζ of two profiles on the same uniform grid of [0, 1]."""
    return float(np.mean(np.abs(np.asarray(a) - np.asarray(b))))


def timed(repeats: int, solve: Callable[[], Any]) -> tuple[float, Any]:
    """Median seconds of ``repeats`` calls of ``solve`` and the last result."""
    times, result = [], None
    for _ in range(repeats):
        began = time.perf_counter()
        result = solve()
        times.append(time.perf_counter() - began)
    return statistics.median(times), result


class SceneBench:
    """The measurements of one scene."""

    def __init__(self, name: str, sizes: Sizes, seed: int) -> None:
        self.name = name
        self.sizes = sizes
        self.seed = seed
        scene = SCENES[name]
        self.profile, self.k, self.phi0 = scene.profile, scene.k, scene.phi0
        self.height, self.tau = scene.height, scene.tau
        self.steps = round(self.tau * 2 * self.height / self.k)
        self.reference_columns = 4 * max(sizes.columns)
        reference_seed = seed + 10**6
        self.automaton_reference = self._automaton_pairs(
            self._start(self.reference_columns, reference_seed), reference_seed
        )

    def measurements(self) -> Iterator[Measurement]:
        """Every measurement of this scene, method by method."""
        yield from self._automaton_rows()
        yield from self._numpy_rows()
        yield from self._continuum_rows()
        yield from self._finite_difference_rows()
        yield from self._closure_rows()
        if pyclaw_peer.missing() is None:
            yield from pyclaw_peer.rows(self)

    # -- the automaton and its peer ------------------------------------------------------
    def _start(self, columns: int, seed: int) -> np.ndarray:
        """The balanced start both automata run from (built outside the timing)."""
        return initial_lattice(self.height, columns, phi0=self.phi0, seed=seed)

    def _automaton_pairs(self, start: np.ndarray, seed: int) -> np.ndarray:
        run = simulate(
            self.height,
            start.shape[1],
            init=start,
            profile=self.profile,
            k=self.k,
            steps=self.steps,
            seed=seed,
            record_every=self.steps,
            progress=False,
        )
        return compare.pair_rows(run.phi[-1])[0]

    def row(
        self,
        method: str,
        name: str,
        size: int,
        seconds: float,
        error: float,
        reference: str,
        note: str = "",
    ) -> Measurement:
        return Measurement(
            self.name,
            method,
            f"{name}={size}",
            size,
            seconds,
            error,
            reference,
            self.sizes.repeats,
            note,
        )

    def _automaton_rows(self) -> Iterator[Measurement]:
        reference = f"automaton, {self.reference_columns} columns"
        for i, columns in enumerate(self.sizes.columns):
            start = self._start(columns, self.seed + i)
            seconds, pairs = timed(
                self.sizes.repeats, partial(self._automaton_pairs, start, self.seed + i)
            )
            yield self.row(
                "automaton",
                "columns",
                columns,
                seconds,
                l1(pairs, self.automaton_reference),
                reference,
            )

    def _numpy_rows(self) -> Iterator[Measurement]:
        reference = f"automaton, {self.reference_columns} columns"
        p = bond_probabilities(self.profile, self.k, self.height, False)
        for i, columns in enumerate(self.sizes.numpy_columns):
            # the automaton's own start, so only the rule's speed differs
            start = self._start(columns, self.seed + i)

            def peer(start: np.ndarray = start, i: int = i) -> np.ndarray:
                _, phi = numpy_automaton(
                    start, p, self.steps, seed=self.seed + i, record_every=self.steps
                )
                return compare.pair_rows(phi[-1])[0]

            seconds, pairs = timed(self.sizes.repeats, peer)
            yield self.row(
                "numpy_automaton",
                "columns",
                columns,
                seconds,
                l1(pairs, self.automaton_reference),
                reference,
            )

    # -- continuum against the closed form -------------------------------------------------
    def continuum_reference(self, cells: int) -> tuple[np.ndarray, str]:
        """The mean-field solution on ``cells`` cells: exact cell averages where a closed form
        exists (constant f), else a WENO5 solution 4× finer than the finest grid."""
        if self.profile == "simple":
            edges = np.linspace(0.0, 1.0, cells + 1)
            mass = exact.homogeneous_mass(edges, self.tau, self.phi0, k=self.k)
            return np.diff(mass) * cells, "closed form"
        fine = 4 * max(self.sizes.cells)
        if not hasattr(self, "_fine"):
            self._fine = self._solve("weno5", fine, "mean_field").phi[-1]
        return compare.block_average(self._fine, fine // cells), f"weno5, {fine} cells"

    def _solve(
        self, scheme: str, cells: int, closure: str, height: int | None = None
    ) -> continuum.Solution:
        return continuum.solve(
            phi0=self.phi0,
            profile=self.profile,
            k=self.k,
            cells=cells,
            tau=np.array([0.0, self.tau]),
            scheme=scheme,
            closure=closure,
            height=height,
        )

    def _continuum_rows(self) -> Iterator[Measurement]:
        for scheme in SCHEMES:
            for cells in self.sizes.cells:
                seconds, sol = timed(
                    self.sizes.repeats, partial(self._solve, scheme, cells, "mean_field")
                )
                target, reference = self.continuum_reference(cells)
                yield self.row(scheme, "cells", cells, seconds, l1(sol.phi[-1], target), reference)

    def _finite_difference_rows(self) -> Iterator[Measurement]:
        for cells in self.sizes.fd_cells:
            g = shape_values(self.profile, np.arange(1, cells) / cells)
            start = np.full(cells, self.phi0)
            seconds, phi = timed(self.sizes.repeats, partial(_final_profile, start, g, self.tau))
            target, reference = self.continuum_reference(cells)
            yield self.row(
                "finite_difference",
                "cells",
                cells,
                seconds,
                l1(phi, target),
                reference,
                _failure(phi),
            )

    # -- the price of the closure ----------------------------------------------------------
    def _closure_rows(self) -> Iterator[Measurement]:
        reference = f"automaton, {self.reference_columns} columns"
        for method, closure, finite_depth in CLOSURE_VARIANTS:
            height = self.height if finite_depth else None
            for cells in self.sizes.closure_cells:
                seconds, sol = timed(
                    self.sizes.repeats, partial(self._solve, "weno5", cells, closure, height)
                )
                pairs = compare.onto_pairs(sol, self.height)[-1]
                yield self.row(
                    method,
                    "cells",
                    cells,
                    seconds,
                    l1(pairs, self.automaton_reference),
                    reference,
                )


def _final_profile(start: np.ndarray, g: np.ndarray, tau: float) -> np.ndarray:
    """The finite-difference profile at ``tau`` (the timed call of that method)."""
    return finite_difference(start, g, np.array([tau]))[0]


def _failure(phi: np.ndarray) -> str:
    """How a finite-difference profile fails, in words ('' when it does not)."""
    if not np.all(np.isfinite(phi)):
        return "blew up (NaN/inf) at the first shock"
    low, high = float(phi.min()), float(phi.max())
    if low < -1e-12 or high > 1 + 1e-12:
        return f"oscillates at the shocks: φ spans [{low:.3g}, {high:.3g}], outside [0, 1]"
    return ""


def run_bench(
    quick: bool = False, *, seed: int = 1, progress: bool | None = False
) -> list[Measurement]:
    """Measure every method on both scenes; returns the rows of ``speed_vs_error.csv``.

    ``progress``: a bar over the measurements (``None``: when standard error is a terminal).
    """
    sizes = Sizes.for_mode(quick)
    total = len(SCENES) * sizes.measurements_per_scene()
    rows: list[Measurement] = []
    with progress_bar(total, "bench", progress, unit="measurement", leave=True) as callback:
        for name in SCENES:
            for row in SceneBench(name, sizes, seed).measurements():
                rows.append(row)
                if callback:
                    callback(len(rows), total)
    return rows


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


#: One colour per method of :data:`METHODS`, in order: matplotlib's ten, then two more.
COLOURS = (*(f"C{i}" for i in range(10)), "black", "darkgoldenrod")


def method_colour(method: str) -> str:
    """The one colour of ``method`` in every panel (fixed by its place in :data:`METHODS`)."""
    return COLOURS[METHODS.index(method)]


def _diverged(row: Measurement) -> bool:
    return not (np.isfinite(row.l1_error) and row.l1_error <= DIVERGED_L1)


def _pareto_panel(ax: Any, rows: list[Measurement], scene: str) -> set[str]:
    """One scene's methods on ``ax``; returns the methods that diverged somewhere."""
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
    """Methods present in ``rows``, in :data:`METHODS` order."""
    seen = {r.method for r in rows}
    return [m for m in METHODS if m in seen]


def pareto_figure(rows: list[Measurement]) -> Any:
    """Log seconds against log error, one line per method, one panel per scene.

    Each method keeps one colour in every panel (:func:`method_colour`). A measurement whose
    error is not finite or above :data:`DIVERGED_L1` is drawn as a triangle on the top edge at
    its cost and marked "diverged" in the legend; the error axis is set by the others only.
    The legend sits outside the panels.
    """
    from matplotlib.lines import Line2D

    fig, axes = plotting.new_figure(1, len(SCENES), figsize=(13, 4.5))
    diverged: set[str] = set()
    for ax, scene in zip(np.atleast_1d(axes), SCENES, strict=True):
        diverged |= _pareto_panel(ax, rows, scene)
        ax.set_xlabel("seconds (median)")
        ax.set_ylabel("L1 error at τ = 0.5")
        setup = SCENES[scene]
        ax.set_title(f"{display_name(setup.profile)}, φ0 = {setup.phi0}")
        ax.grid(True, which="both", alpha=0.3)
    handles = [
        Line2D([], [], color=method_colour(m), marker="o", ms=4, label=m) for m in _methods(rows)
    ]
    for handle in handles:
        if handle.get_label() in diverged:
            handle.set_label(f"{handle.get_label()} (▲ diverged: error not finite or > 1)")
    fig.legend(handles=handles, loc="outside right upper", fontsize=8)
    return fig


def report_markdown(rows: list[Measurement], quick: bool, elapsed: float) -> str:
    """``bench.md``: the machine, the scene, one table per scene, and how to read it."""
    lines = [
        "# kinsieve: speed against error",
        "",
        f"kinsieve {__version__} ({BUILD_PROFILE} build), {'quick' if quick else 'full'} mode, "
        f"{os.cpu_count()} cores ({platform.processor() or platform.machine()}), "
        f"{elapsed:.0f} s in all. Times are medians of repeats, all measured in this one run: "
        "compare them with each other, not with another machine's.",
        "",
        "Scenes: k = 0.5, φ0 = 0.3, a 200-row column, error = ∫|φ - φ_ref| dζ at τ = 0.5.",
        "",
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
        lines += ["", *_speedups(rows, scene), ""]
    return "\n".join([*lines, *_peer_note()]) + "\n"


def _peer_note() -> list[str]:
    """Whether the optional PyClaw peer ran, and how to add it when it did not."""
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


def write_bench(
    out: Path, quick: bool = False, *, seed: int = 1, progress: bool | None = False
) -> list[Measurement]:
    """Run the benchmark and write ``speed_vs_error.csv``, ``pareto.png`` and ``bench.md``
    (``progress`` as in :func:`run_bench`)."""
    if BUILD_PROFILE != "release":
        raise RuntimeError("refusing to time a debug build of kinsieve; install with pip install .")
    began = time.perf_counter()
    rows = run_bench(quick, seed=seed, progress=progress)
    out = Path(out)
    save_text(to_csv(rows), out / "speed_vs_error.csv")
    save_figure(pareto_figure(rows), out / "pareto.png")
    save_text(report_markdown(rows, quick, time.perf_counter() - began), out / "bench.md")
    return rows


def _bench(args: argparse.Namespace) -> int:
    rows = write_bench(
        Path(args.out),
        args.quick,
        seed=args.seed,
        progress=args.progress,
    )
    print(f"kinsieve bench: {len(rows)} measurements written to {args.out}")
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``kinsieve bench``."""
    p = subparsers.add_parser("bench", help="speed against error of every method, with peers")
    p.add_argument(
        "--out", required=True, help="folder for speed_vs_error.csv, pareto.png, bench.md"
    )
    p.add_argument("--quick", action="store_true", help="smaller sizes (a few minutes)")
    p.add_argument("--seed", type=int, default=1, help="base seed of the automaton runs")
    progress_flag(p)
    p.set_defaults(handler=_bench)
