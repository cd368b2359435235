"""Gate times from the continuum: one solver per grid walks the whole study in chunks of τ,
and the grid is refined until the times converge."""

from __future__ import annotations

import dataclasses
import time
from typing import Any, Protocol

import numpy as np

from .. import continuum
from .._arrays import readonly
from .._progress import progress_bar
from .._search import first_crossing
from ..profiles import Profile, describe
from ..timescale import steps_of_tau, tau_of_steps
from .result import GateResult, build_result
from .spec import FIRST_CELLS, MAX_CELLS, GateSpec, interface_subset

#: τ samples per continuum chunk, and per refinement of a bracketed crossing.
_CHUNK_SAMPLES = 200
_REFINE_SAMPLES = 64
#: First continuum chunk length in τ; later chunks double.
_FIRST_CHUNK = 1.0


def max_past(species: str, gates: np.ndarray, contaminant: float) -> np.ndarray:
    """Largest fraction of a continuous contaminant layer that can ever be past each gate.

    A fully segregated column holds the large in the top ``contaminant`` of the height (or the
    small in the bottom), so at most ``min(1, (1 - d) / contaminant)`` of the large can be above
    d and ``min(1, d / contaminant)`` of the small below it.
    """
    room = 1.0 - gates if species == "large" else gates
    if contaminant == 0.0:
        return np.zeros_like(gates)
    return np.minimum(1.0, room / contaminant)


def layer_profile(species: str, contaminant: float, cells: int) -> np.ndarray:
    """Cell averages of φ for a contaminant layer on ``cells`` equal cells of [0, 1].

    ``species="large"``: φ = 0 below ``contaminant``, 1 above; ``"small"``: φ = 1 above
    ``1 - contaminant``, 0 below. A cell cut by the interface holds its exact fraction.
    """
    edges = np.linspace(0.0, 1.0, cells + 1)
    if species == "large":
        large = np.clip(np.minimum(edges[1:], contaminant) - edges[:-1], 0.0, None) * cells
        return 1.0 - np.clip(large, 0.0, 1.0)
    level = 1.0 - contaminant
    small = np.clip(edges[1:] - np.maximum(edges[:-1], level), 0.0, None) * cells
    return np.clip(small, 0.0, 1.0)


def fraction_past(phi: np.ndarray, gates: np.ndarray, species: str) -> np.ndarray:
    """Fraction of the contaminant past each gate, from cell averages on equal cells.

    Parameters
    ----------
    phi : (n_times, cells) array
        Cell averages of the small-particle fraction on equal cells of [0, 1].
    gates : (n_gates,) array
        Gate heights.
    species
        ``"large"``: the large (1 - φ) above d; ``"small"``: the small (φ) below d.

    Returns
    -------
    (n_times, n_gates) array
        Past amount divided by the total amount of that species (piecewise-constant cells,
        the cell containing d split exactly).
    """
    phi = np.atleast_2d(np.asarray(phi, dtype=np.float64))
    cells = phi.shape[1]
    amount = phi if species == "small" else 1.0 - phi
    below = np.concatenate(
        [np.zeros((amount.shape[0], 1)), np.cumsum(amount, axis=1) / cells], axis=1
    )
    position = np.asarray(gates) * cells
    index = np.minimum(np.floor(position).astype(int), cells - 1)
    partial = (position - index) / cells
    under = below[:, index] + amount[:, index] * partial
    total = below[:, -1:]
    past = under if species == "small" else total - under
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, past / total, 0.0)


def continuum_gates(spec: GateSpec, *, progress: bool | None) -> GateResult:
    """Continuum gate times on ``spec.cells`` cells, or converged to ``spec.rtol`` when it is
    None.

    The gate time's error is first order in the cell width (measured: it halves with every
    doubling of the grid), so ``2 t(2n) - t(n)`` removes it; the grid doubles until two
    successive extrapolations agree within ``rtol`` everywhere (NaN gates must agree too).
    """
    gates, rtol = spec.gates_array(), spec.rtol
    if spec.cells is not None:
        return _continuum_on(gates, spec, cells=spec.cells, progress=progress)
    began = time.perf_counter()
    coarse = _continuum_on(gates, spec, cells=FIRST_CELLS, progress=progress)
    previous = None
    n = FIRST_CELLS
    while True:
        n *= 2
        fine = _continuum_on(gates, spec, cells=n, progress=progress)
        estimate = 2.0 * fine.tau - coarse.tau
        if previous is not None and (_agree(estimate, previous, rtol) or n >= MAX_CELLS):
            break
        previous, coarse = estimate, fine
    tau = readonly(np.maximum(estimate, 0.0))
    steps = readonly(steps_of_tau(tau, fine.k, fine.height))
    return dataclasses.replace(
        fine,
        tau=tau,
        steps=steps,
        replica_tau=readonly(tau[np.newaxis]),
        replica_steps=readonly(steps[np.newaxis]),
        elapsed=time.perf_counter() - began,
    )


def _agree(a: np.ndarray, b: np.ndarray, rtol: float) -> bool:
    """True when the two estimates agree within ``rtol`` at every gate, NaN with NaN."""
    same_nan = np.array_equal(np.isnan(a), np.isnan(b))
    ok = np.isfinite(a)
    return same_nan and bool(np.all(np.abs(a[ok] - b[ok]) <= rtol * np.abs(a[ok])))


def _grid_profile(spec: GateSpec, cells: int) -> Profile:
    """The profile of the ``cells``-cell grid: a name, or the spec's values (of the finest grid
    when the study converges the grid, of which this grid takes its own interfaces)."""
    if isinstance(spec.profile, str):
        return spec.profile
    if spec.cells is None:
        return interface_subset(spec.profile, cells)
    return spec.profile_argument()


def _continuum_on(
    gates: np.ndarray, spec: GateSpec, *, cells: int, progress: bool | None
) -> GateResult:
    species, profile, k = spec.species, _grid_profile(spec, cells), spec.k
    height, columns, contaminant, passed = spec.height, spec.columns, spec.contaminant, spec.passed
    steps_limit, closure, scheme = spec.steps_limit(), spec.closure, spec.chosen_scheme()
    model_height = height if spec.finite_height else None
    start = layer_profile(species, contaminant, cells)
    options: dict[str, Any] = {
        "phi0": contaminant,
        "profile": profile,
        "k": k,
        "cells": cells,
        "scheme": scheme,
    }
    sampler: _Sampler
    if model_height is None:
        sampler = _Walk(continuum.Solver(closure=closure, init=start, **options))
    else:
        sampler = _FromStart(start, model_height, closure, options)
    began = time.perf_counter()
    tau_limit = tau_of_steps(steps_limit, k, height)
    reachable = max_past(species, gates, contaminant) >= passed * (1.0 - 1e-12)
    tau_hit = np.full(gates.shape, np.nan)
    start_past = fraction_past(start, gates, species)[0]
    tau_hit[reachable & (start_past >= passed)] = 0.0
    now, chunk = 0.0, _FIRST_CHUNK
    frozen = False
    with progress_bar(steps_limit, f"continuum gates ({species})", progress) as callback:
        while np.any(reachable & np.isnan(tau_hit)) and now < tau_limit and not frozen:
            end = min(now + chunk, tau_limit)
            taus = np.linspace(now, end, _CHUNK_SAMPLES + 1)
            phi = sampler.chunk(taus)
            # The solver returns a settled column bit for bit: nothing will cross any more.
            frozen = bool(np.all(phi == phi[0]))
            past = fraction_past(phi, gates, species)
            for g in np.flatnonzero(reachable & np.isnan(tau_hit)):
                tau_hit[g] = _refined_crossing(taus, past[:, g], gates[g], species, passed, sampler)
            now, chunk = end, 2.0 * chunk
            if callback is not None:
                callback(min(steps_limit, round(steps_of_tau(now, k, height))), steps_limit)
    elapsed = time.perf_counter() - began
    step_times = steps_of_tau(tau_hit, k, height)
    if not np.any(reachable & np.isnan(tau_hit)):
        stop = "gates_settled"
    else:
        stop = "frozen" if frozen else "completed"
    return build_result(
        gates,
        step_times,
        tau_hit,
        reachable,
        stop=stop,
        limit_text=f"τ = {tau_limit:.3g} ({steps_limit} steps)",
        layer_text=f"a layer of thickness {contaminant:g}",
        spec=spec,
        species=species,
        profile=describe(profile),
        k=k,
        height=height,
        columns=columns,
        contaminant=contaminant,
        passed=passed,
        method="continuum",
        closure=closure,
        scheme=scheme,
        cells=cells,
        seed=None,
        seed_compat=False,
        steps_limit=steps_limit,
        steps_taken=steps_of_tau(now, k, height),
        elapsed=elapsed,
        threads=None,
        kernel=None,
    )


class _Sampler(Protocol):
    """φ at the samples of consecutive chunks of τ, and finer samples within the last one."""

    def chunk(self, taus: np.ndarray) -> np.ndarray:
        """φ at ``taus`` (``taus[0]`` the end of the previous chunk), ``(len(taus), cells)``."""
        ...

    def between(self, i: int, fine: np.ndarray) -> np.ndarray:
        """φ at ``fine``, which spans samples ``i - 1`` and ``i`` of the last chunk."""
        ...


class _Walk:
    """One solver walks the whole study; each sample of a chunk keeps a snapshot, so that a
    bracketed crossing is resolved by going back to the sample before it and walking on more
    finely, after which the solver returns to the end of the chunk."""

    def __init__(self, solver: continuum.Solver) -> None:
        self.solver = solver
        self.marks: list[Any] = []

    def chunk(self, taus: np.ndarray) -> np.ndarray:
        rows = [self.solver.phi]
        self.marks = [self.solver.snapshot()]
        for t in taus[1:]:
            self.solver.advance_to(float(t))
            rows.append(self.solver.phi)
            self.marks.append(self.solver.snapshot())
        return np.stack(rows)

    def between(self, i: int, fine: np.ndarray) -> np.ndarray:
        self.solver.restore(self.marks[i - 1])
        try:
            return np.asarray(self.solver.record(fine).phi)
        finally:
            self.solver.restore(self.marks[-1])


class _FromStart:
    """The finite-depth model: a mean over the whole history is not a state to continue from,
    so every sample set is solved from the layer itself."""

    def __init__(
        self, start: np.ndarray, height: int, closure: str, options: dict[str, Any]
    ) -> None:
        self.start, self.height, self.closure, self.options = start, height, closure, options

    def chunk(self, taus: np.ndarray) -> np.ndarray:
        return self._solve(taus)

    def between(self, i: int, fine: np.ndarray) -> np.ndarray:
        return self._solve(fine)

    def _solve(self, taus: np.ndarray) -> np.ndarray:
        times = taus if taus[0] == 0.0 else np.concatenate([[0.0], taus])
        sol = continuum.solve(
            tau=times,
            closure=self.closure,
            init=self.start,
            height=self.height,
            **self.options,
        )
        return np.asarray(sol.phi)[times.size - taus.size :]


def _refined_crossing(
    taus: np.ndarray,
    past: np.ndarray,
    gate: float,
    species: str,
    passed: float,
    sampler: _Sampler,
) -> float:
    """Crossing time, bracketed on the coarse samples then resolved on a finer grid."""
    hit = np.flatnonzero(past >= passed)
    if hit.size == 0:
        return float("nan")
    i = int(hit[0])
    if i == 0:
        return float(taus[0])
    fine = np.linspace(taus[i - 1], taus[i], _REFINE_SAMPLES + 1)
    values = fraction_past(sampler.between(i, fine), np.array([gate]), species)[:, 0]
    return first_crossing(fine, values, passed)
