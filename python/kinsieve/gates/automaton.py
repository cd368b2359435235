"""Gate times from the automaton: the core counts crossings from the swap flux in the run."""

from __future__ import annotations

import time
from typing import cast

import numpy as np

from .. import _core
from .._progress import progress_bar
from ..profiles import Profile, bond_probabilities, describe
from .result import GateResult, build_result

#: The core's start of each contaminant species.
_START = {"large": "large_bottom", "small": "small_top"}


def automaton_gates(
    gates: np.ndarray,
    *,
    species: str,
    profile: Profile,
    k: float,
    height: int,
    columns: int,
    contaminant: float,
    passed: float,
    steps_limit: int,
    seed: int,
    threads: int | None,
    seed_compat: bool,
    progress: bool | None,
) -> GateResult:
    _core.check_run_memory(
        height,
        columns,
        steps=steps_limit,
        record_every=max(steps_limit, 1),
        gates=gates.size,
        threads=threads,
    )
    probabilities = bond_probabilities(profile, k, height, seed_compat)
    began = time.perf_counter()
    spec = _core.RunSpec(
        height,
        columns,
        np.ascontiguousarray(probabilities),
        init=_START[species],
        phi0=contaminant,
        fractions=None,
        sieve=None,
        remix=0.0,
        seed=seed,
        seed_compat=seed_compat,
    )
    automaton = _core.Automaton(spec, threads=threads)
    automaton.watch_gates(np.ascontiguousarray(gates), species=species, passed=passed)
    reached = cast(np.ndarray, automaton.gate_steps())  # gates are watched: not None
    reachable = cast(np.ndarray, automaton.gate_reachable())
    # Gates settled at the start stop nothing in an advance (see Automaton.watch_gates).
    settled = bool(np.all((reached >= 0) | ~reachable))
    with progress_bar(steps_limit, f"gates ({species})", progress) as callback:
        out = automaton.advance(
            0 if settled else steps_limit,
            record_every=max(steps_limit, 1),
            threads=threads,
            progress=callback,
        )
    elapsed = time.perf_counter() - began
    reached = cast(np.ndarray, automaton.gate_steps())
    step_times = np.where(reached >= 0, reached.astype(np.float64), np.nan)
    layer_rows = int(np.round(contaminant * height))
    return build_result(
        gates,
        step_times,
        k * step_times / (2.0 * height),
        reachable,
        stop="gates_settled" if settled else out.stop,
        limit_text=f"{steps_limit} steps (τ = {k * steps_limit / (2 * height):.3g})",
        layer_text=f"a layer of {layer_rows} of {height} rows",
        species=species,
        profile=describe(profile),
        k=k,
        height=height,
        columns=columns,
        contaminant=contaminant,
        passed=passed,
        method="automaton",
        closure=None,
        scheme=None,
        cells=None,
        seed=seed,
        seed_compat=seed_compat,
        steps_limit=steps_limit,
        steps_taken=float(out.steps_taken),
        elapsed=elapsed,
        threads=threads,
        kernel=out.kernel,
    )
