"""Gate times from the automaton: the core counts crossings from the swap flux in the run."""

from __future__ import annotations

import time
from typing import cast

import numpy as np

from .. import _core
from .._progress import progress_bar
from ..profiles import bond_probabilities, describe
from ..timescale import tau_of_steps
from .result import GateResult, build_result
from .spec import GateSpec

#: The core's start of each contaminant species.
_START = {"large": "large_bottom", "small": "small_top"}


def core_spec(spec: GateSpec) -> _core.RunSpec:
    """The core's spec of one replica's run: its contaminant layer (``round(contaminant *
    height)`` rows at the species' wall), the profile's bond probabilities and the seed.

    ``_core.initial_lattice(core_spec(spec))`` is the start every replica of ``spec`` runs
    from.
    """
    return _core.RunSpec(
        spec.height,
        spec.columns,
        np.ascontiguousarray(
            bond_probabilities(spec.profile_argument(), spec.k, spec.height, spec.seed_compat)
        ),
        init=_START[spec.species],
        phi0=spec.contaminant,
        fractions=None,
        sieve=None,
        remix=0.0,
        seed=spec.seed,
        seed_compat=spec.seed_compat,
    )


def automaton_gates(spec: GateSpec, *, threads: int | None, progress: bool | None) -> GateResult:
    """The gate times of one automaton run: ``spec`` of one replica, its seed filled in."""
    if spec.seed is None or spec.replicas != 1:
        raise ValueError("automaton_gates runs one replica of a given seed")
    gates = spec.gates_array()
    species, profile, k = spec.species, spec.profile_argument(), spec.k
    height, columns, contaminant = spec.height, spec.columns, spec.contaminant
    passed, seed, seed_compat = spec.passed, spec.seed, spec.seed_compat
    steps_limit = spec.steps_limit()
    _core.check_run_memory(
        height,
        columns,
        steps=steps_limit,
        record_every=max(steps_limit, 1),
        gates=gates.size,
        threads=threads,
    )
    began = time.perf_counter()
    automaton = _core.Automaton(core_spec(spec), threads=threads)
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
        tau_of_steps(step_times, k, height),
        reachable,
        stop="gates_settled" if settled else out.stop,
        limit_text=f"{steps_limit} steps (τ = {tau_of_steps(steps_limit, k, height):.3g})",
        layer_text=f"a layer of {layer_rows} of {height} rows",
        spec=spec,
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
