"""Timing and error: every method of one scene solved, timed (median of repeats) and measured
against its reference."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Iterator, Mapping
from functools import partial
from typing import Any

import numpy as np

from .. import compare, continuum, exact
from .._progress import progress_bar
from .._seeds import derived_seed
from ..automaton import initial_lattice, simulate
from ..profiles import bond_probabilities, shape_values
from ..scenes._layout import remixing_continuum, remixing_label
from .baselines import finite_difference, numpy_automaton
from .measurement import Measurement
from .peers import pyclaw as pyclaw_peer
from .scene import (
    CLOSURE_VARIANTS,
    SCENES,
    SCHEMES,
    BenchScene,
    Sizes,
    bench_scene,
    check_remix,
    skipped,
)


def l1(a: np.ndarray, b: np.ndarray) -> float:
    """∫|a - b| dζ of two profiles on the same uniform grid of [0, 1], as a float (the error
    of every row; :func:`kinsieve.compare.l1_distance`)."""
    return float(compare.l1_distance(a, b))


def timed(repeats: int, solve: Callable[[], Any]) -> tuple[float, Any]:
    """Median seconds of ``repeats`` calls of ``solve`` and the last result."""
    return timed_in_turns(repeats, {"solve": solve})["solve"]


def timed_in_turns(
    repeats: int, solves: Mapping[str, Callable[[], Any]]
) -> dict[str, tuple[float, Any]]:
    """:func:`timed` for several calls at once, taking turns: each repeat calls every one of
    ``solves`` once, so a slow spell of a shared machine falls on all of them alike and their
    ratios hold. Median seconds and last result of each, by name."""
    times: dict[str, list[float]] = {name: [] for name in solves}
    results: dict[str, Any] = {}
    for _ in range(repeats):
        for name, solve in solves.items():
            began = time.perf_counter()
            results[name] = solve()
            times[name].append(time.perf_counter() - began)
    return {name: (statistics.median(times[name]), results[name]) for name in solves}


class SceneBench:
    """The measurements of one scene, with remixing q = ``remix`` (checked by
    :func:`~kinsieve.bench.scene.bench_scene`): the automaton and its reference then run the
    remixing rule and every continuum solves it; the methods of
    :func:`~kinsieve.bench.scene.skipped` are not run."""

    def __init__(self, name: str, sizes: Sizes, seed: int, remix: float = BenchScene.remix) -> None:
        self.name = name
        self.sizes = sizes
        self.seed = seed
        scene = bench_scene(name, remix)
        self.profile, self.k, self.phi0 = scene.profile, scene.k, scene.phi0
        self.height, self.tau = scene.height, scene.tau
        self.steps = scene.steps
        self.remix = scene.remix
        self.scene = scene
        self.skipped = skipped(self.remix)
        self.reference_columns = 4 * max(sizes.columns)
        self.automaton_reference_name = f"automaton, {self.reference_columns} columns" + (
            f", remix q = {self.remix:g}" if self.remix > 0.0 else ""
        )
        # the package's seed scheme: stream (1,) for the reference, (0, i) for repeat i
        reference_seed = derived_seed(seed, 1)
        self.automaton_reference = self._automaton_pairs(
            self._start(self.reference_columns, reference_seed), reference_seed
        )

    def measurements(self) -> Iterator[Measurement]:
        """Every measurement of this scene, method by method (PyClaw's last, when installed;
        it takes turns with our continuum solvers, see :meth:`solver_rows`)."""
        yield from self._automaton_rows()
        yield from self._numpy_rows()
        installed = pyclaw_peer.PYCLAW_METHODS if pyclaw_peer.missing() is None else ()
        peer = tuple(m for m in installed if m not in self.skipped)
        solvers = self.solver_rows((*SCHEMES, *peer))
        yield from (r for r in solvers if r.method in SCHEMES)
        if "finite_difference" not in self.skipped:
            yield from self._finite_difference_rows()
        yield from self._closure_rows()
        yield from (r for r in solvers if r.method in peer)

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
            remix=self.remix,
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
        """One row of this scene; ``name=size`` is its setting."""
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
        reference = self.automaton_reference_name
        for i, columns in enumerate(self.sizes.columns):
            seed = derived_seed(self.seed, 0, i)
            start = self._start(columns, seed)
            seconds, pairs = timed(self.sizes.repeats, partial(self._automaton_pairs, start, seed))
            yield self.row(
                "automaton",
                "columns",
                columns,
                seconds,
                l1(pairs, self.automaton_reference),
                reference,
            )

    def _numpy_rows(self) -> Iterator[Measurement]:
        reference = self.automaton_reference_name
        p = bond_probabilities(self.profile, self.k, self.height, False)
        for i, columns in enumerate(self.sizes.numpy_columns):
            # the automaton's own start, so only the rule's speed differs
            seed = derived_seed(self.seed, 0, i)
            start = self._start(columns, seed)

            def peer(start: np.ndarray = start, seed: int = seed) -> np.ndarray:
                _, phi = numpy_automaton(
                    start, p, self.steps, seed=seed, record_every=self.steps, remix=self.remix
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
        exists (constant f without remixing), else a WENO5 solution 4× finer than the finest
        grid."""
        if self.profile == "simple" and self.remix == 0.0:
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
        """The continuum at the scene's τ; with remixing at the column's depth (where
        ``height`` sets the diffusion only), else at ``height`` (None: N → ∞)."""
        if self.remix > 0.0:
            height = self.height
        return continuum.solve(
            phi0=self.phi0,
            profile=self.profile,
            k=self.k,
            cells=cells,
            tau=np.array([0.0, self.tau]),
            scheme=scheme,
            closure=closure,
            height=height,
            remix=self.remix,
        )

    def final_profile(self, method: str, cells: int) -> np.ndarray:
        """The mean-field φ at the scene's τ on ``cells`` cells by ``method``: one of our
        schemes (:data:`SCHEMES`) or one of PyClaw's
        (:data:`kinsieve.bench.peers.pyclaw.PYCLAW_METHODS`)."""
        if method in SCHEMES:
            return self._solve(method, cells, "mean_field").phi[-1]
        return pyclaw_peer.final_profile(method, cells, self.profile, self.phi0, self.tau)

    def solver_rows(self, methods: tuple[str, ...]) -> list[Measurement]:
        """The continuum solvers ``methods`` (ours and PyClaw's) at every cells of the sizes,
        against :meth:`continuum_reference`, method by method. At each cells they are timed
        in turns (:func:`timed_in_turns`): their ratios are measured under the same load."""
        measured = {}
        for cells in self.sizes.cells:
            solves = {m: partial(self.final_profile, m, cells) for m in methods}
            for method, result in timed_in_turns(self.sizes.repeats, solves).items():
                measured[method, cells] = result
        rows = []
        for method in methods:
            for cells in self.sizes.cells:
                seconds, phi = measured[method, cells]
                target, reference = self.continuum_reference(cells)
                error = l1(phi, target)
                note = self._remixing_label("mean_field", cells) if method in SCHEMES else ""
                rows.append(self.row(method, "cells", cells, seconds, error, reference, note))
        return rows

    def _remixing_label(self, closure: str, cells: int) -> str:
        """What a continuum row's note says of remixing: q, the closure and D ('' without)."""
        if self.remix == 0.0:
            return ""
        return remixing_label(remixing_entry(self.scene, closure, cells))

    def _finite_difference_rows(self) -> Iterator[Measurement]:
        for cells in self.sizes.fd_cells:
            g = shape_values(self.profile, np.arange(1, cells) / cells)
            start = np.full(cells, self.phi0)
            solve = partial(_final_profile, start, g, self.tau, self._mean_field_diffusion())
            seconds, phi = timed(self.sizes.repeats, solve)
            target, reference = self.continuum_reference(cells)
            yield self.row(
                "finite_difference",
                "cells",
                cells,
                seconds,
                l1(phi, target),
                reference,
                "; ".join(
                    n for n in (_failure(phi), self._remixing_label("mean_field", cells)) if n
                ),
            )

    def _mean_field_diffusion(self) -> float:
        """The mean field's remixing D = q/(kN) of the scene (0 without remixing)."""
        if self.remix == 0.0:
            return 0.0
        return exact.remix_diffusivity(self.height, k=self.k, remix=self.remix)

    # -- the price of the closure ----------------------------------------------------------
    def _closure_rows(self) -> Iterator[Measurement]:
        reference = self.automaton_reference_name
        for method, closure, finite_depth in CLOSURE_VARIANTS:
            if method in self.skipped:
                continue
            height = self.height if finite_depth else None
            for cells in self.sizes.closure_cells:
                seconds, sol = timed(
                    self.sizes.repeats, partial(self._solve, "weno5", cells, closure, height)
                )
                pairs = compare.onto_pairs(sol, self.height)[-1]
                note = remixing_label(remixing_continuum(sol)) if self.remix > 0.0 else ""
                yield self.row(
                    method,
                    "cells",
                    cells,
                    seconds,
                    l1(pairs, self.automaton_reference),
                    reference,
                    note,
                )


def remixing_entry(scene: BenchScene, closure: str, cells: int) -> dict[str, Any]:
    """What the reports say of the remixing continuum of ``scene`` with ``closure`` on
    ``cells`` cells (:func:`kinsieve.scenes._layout.remixing_continuum`: q, N and D; solved
    at τ = 0, since D depends on the grid's f only)."""
    sol = continuum.solve(
        phi0=scene.phi0,
        profile=scene.profile,
        k=scene.k,
        cells=cells,
        tau=0.0,
        closure=closure,
        remix=scene.remix,
        height=scene.height,
    )
    return remixing_continuum(sol)


def remixing_entries(quick: bool, remix: float) -> dict[str, list[dict[str, Any]]]:
    """For each scene, :func:`remixing_entry` of each closure the bench runs, on the
    finest grid of its closure rows ({} without remixing)."""
    if remix == 0.0:
        return {}
    cells = max(Sizes.for_mode(quick).closure_cells)
    closures = [closure for method, closure, _ in CLOSURE_VARIANTS if method not in skipped(remix)]
    return {
        name: [remixing_entry(bench_scene(name, remix), closure, cells) for closure in closures]
        for name in SCENES
    }


def _final_profile(start: np.ndarray, g: np.ndarray, tau: float, diffusion: float) -> np.ndarray:
    """The finite-difference profile at ``tau`` with the remixing ``diffusion`` (0: none; the
    timed call of that method)."""
    return finite_difference(start, g, np.array([tau]), diffusion=diffusion)[0]


def _failure(phi: np.ndarray) -> str:
    """How a finite-difference profile fails, in words ('' when it does not)."""
    if not np.all(np.isfinite(phi)):
        return "blew up (NaN/inf) at the first shock"
    low, high = float(phi.min()), float(phi.max())
    if low < -1e-12 or high > 1 + 1e-12:
        return f"oscillates at the shocks: φ spans [{low:.3g}, {high:.3g}], outside [0, 1]"
    return ""


def random_words_per_candidate_word(quick: bool = False, *, seed: int = 1) -> dict[str, float]:
    """For each scene, the random words its automaton draws per candidate word over the
    scene's steps, from the balanced start of the bench's widest automaton run (the core
    counts them for the thesis's rule only, without remixing)."""
    from ..automaton import Automaton

    columns = max(Sizes.for_mode(quick).columns)
    out = {}
    for name, scene in SCENES.items():
        automaton = Automaton(
            height=scene.height,
            columns=columns,
            phi0=scene.phi0,
            profile=scene.profile,
            k=scene.k,
            seed=seed,
            progress=False,
        )
        out[name] = automaton.random_words_per_candidate_word(scene.steps)
    return out


def run_bench(
    quick: bool = False,
    *,
    seed: int = 1,
    progress: bool | None = False,
    remix: float = BenchScene.remix,
) -> list[Measurement]:
    """Measure every method on both scenes; returns the rows of ``speed_vs_error.csv``.

    ``progress``: a bar over the measurements (``None``: when standard error is a terminal).
    ``remix``: the remixing q of every scene (:class:`SceneBench`), checked before anything
    is measured.
    """
    check_remix(remix)
    sizes = Sizes.for_mode(quick)
    total = len(SCENES) * sizes.measurements_per_scene(remix)
    rows: list[Measurement] = []
    with progress_bar(total, "bench", progress, unit="measurement", leave=True) as callback:
        for name in SCENES:
            for row in SceneBench(name, sizes, seed, remix).measurements():
                rows.append(row)
                if callback:
                    callback(len(rows), total)
    return rows
