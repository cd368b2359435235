"""One study of several automaton replicas: the replicas' times, their mean and its standard
error, and the notes of all of them."""

from __future__ import annotations

import dataclasses

import numpy as np

from .._arrays import readonly
from .notes import resolution_note
from .result import GateResult
from .spec import GateSpec

#: Of replicas that ended differently, the stop reported: the first of these any of them has.
_STOP_ORDER = ("completed", "frozen", "gates_settled")


def replica_specs(spec: GateSpec) -> list[GateSpec]:
    """The one-replica spec of each replica of ``spec`` (its seed filled in)."""
    seeds = spec.replica_seeds()
    if spec.replicas == 1:
        return [spec]
    return [dataclasses.replace(spec, seed=seed, replicas=1) for seed in seeds]


def combine(spec: GateSpec, runs: list[GateResult], elapsed: float) -> GateResult:
    """The study ``spec`` of the replica results ``runs``: a single run as it is (with the
    study's spec), several as their mean, standard error and joint notes."""
    if len(runs) == 1:
        return dataclasses.replace(runs[0], spec=spec, elapsed=elapsed)
    steps = np.stack([run.steps for run in runs])
    tau = np.stack([run.tau for run in runs])
    steps_sem = _sem(steps)
    notes = _joint_notes(runs) + resolution_note(runs[0].gates, steps_sem, len(runs))
    return dataclasses.replace(
        runs[0],
        spec=spec,
        steps=readonly(steps.mean(axis=0)),
        tau=readonly(tau.mean(axis=0)),
        replica_steps=readonly(steps),
        replica_tau=readonly(tau),
        steps_sem=readonly(steps_sem),
        tau_sem=readonly(_sem(tau)),
        notes=notes,
        seed=spec.seed,
        stop=_joint_stop([run.stop for run in runs]),
        steps_taken=max(run.steps_taken for run in runs),
        elapsed=elapsed,
    )


def _sem(times: np.ndarray) -> np.ndarray:
    """Standard error of the mean over axis 0: sample SD (ddof 1) over √replicas."""
    return np.asarray(times.std(axis=0, ddof=1) / np.sqrt(times.shape[0]))


def _joint_notes(runs: list[GateResult]) -> tuple[str, ...]:
    """Each replica's notes once, in order; a note not every replica has names those it is
    from."""
    holders: dict[str, list[int]] = {}
    for r, run in enumerate(runs):
        for note in run.notes:
            holders.setdefault(note, []).append(r)
    return tuple(
        note
        if len(where) == len(runs)
        else f"{note} (replica{'s' if len(where) > 1 else ''} "
        f"{', '.join(map(str, where))} of {len(runs)})"
        for note, where in holders.items()
    )


def _joint_stop(stops: list[str]) -> str:
    """The stop of replicas that may have ended differently (see ``GateResult.stop``)."""
    return next(stop for stop in _STOP_ORDER if stop in stops)
