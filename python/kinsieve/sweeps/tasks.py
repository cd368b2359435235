"""Running a sweep's tasks: what one task computes, and the executors that run them.

A task is one grid point and one replica: a concrete spec (its seed filled in) and what to
observe. It runs on one thread by default, so an executor with one slot per core is never
oversubscribed. Executors: ``None`` (in this process, one task after another), any
:class:`concurrent.futures.Executor`, or a ``dask.distributed.Client``. Results are handed to
a callback as each task completes, in whatever order they complete; where a result goes
depends only on its task, so the sweep's result does not depend on that order.
"""

from __future__ import annotations

import concurrent.futures
import sys
import uuid
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from ..continuum import SolveSpec
    from ..gates import GateSpec
    from ..spec import RunSpec

#: What a task hands back: one array per stored variable.
Result = dict[str, np.ndarray]


@dataclass(frozen=True)
class PhiObserver:
    """``observe="phi"``: φ per row at the run's records (:func:`kinsieve.simulate`)."""

    def __call__(self, spec: RunSpec, threads: int | None) -> Result:
        from .. import simulate

        run = simulate(spec, threads=threads, progress=False)
        return {"phi": run.phi, "tau": run.tau, "zeta": run.zeta, "step": run.steps}


@dataclass(frozen=True)
class GateObserver:
    """``observe="gates"``: 90% gate times of a contaminant layer (:func:`kinsieve.gate_times`)
    with the spec's size, profile, k, step limit, seed and rule."""

    gates: tuple[float, ...]
    species: str

    def __call__(self, spec: RunSpec, threads: int | None) -> Result:
        from .. import gate_times

        result = gate_times(
            np.asarray(self.gates),
            species=self.species,
            profile=spec.profile_argument(),
            k=spec.k,
            height=spec.height,
            columns=spec.columns,
            steps=spec.steps,
            seed=spec.seed,
            threads=threads,
            seed_compat=spec.seed_compat,
            progress=False,
        )
        return {"steps": result.steps, "tau": result.tau}


@dataclass(frozen=True)
class StudyObserver:
    """A :class:`kinsieve.GateSpec` base: the study's mean gate times
    (:func:`kinsieve.gate_times` of the task's spec)."""

    def __call__(self, spec: GateSpec, threads: int | None) -> Result:
        from .. import gate_times

        result = gate_times(spec, threads=threads, progress=False)
        return {"steps": result.steps, "tau": result.tau}


@dataclass(frozen=True)
class SolutionObserver:
    """A :class:`kinsieve.SolveSpec` base: φ of species 0 (the smallest) at the spec's output
    times, and the cells' heights (:func:`kinsieve.continuum.solve`)."""

    def __call__(self, spec: SolveSpec, threads: int | None) -> Result:
        from ..continuum import solve

        solution = solve(spec)
        return {"phi": solution.phi, "zeta": solution.zeta}


Observer = PhiObserver | GateObserver | StudyObserver | SolutionObserver


@dataclass(frozen=True)
class Task:
    """One run of a sweep: grid point ``point`` (its index along each key), replica
    ``replica``, and the concrete ``spec`` (seed filled in)."""

    point: tuple[int, ...]
    replica: int
    spec: RunSpec | SolveSpec | GateSpec
    observer: Observer
    threads: int | None

    def run(self) -> Result:
        """Compute the task (this is what an executor's worker calls)."""
        return self.observer(self.spec, self.threads)  # type: ignore[arg-type]  # planned together


def run_task(task: Task) -> Result:
    """Run ``task``: a module-level function, so that process pools can pickle it."""
    return task.run()


#: Called with each finished task and its result.
OnResult = Callable[[Task, Result], None]
#: Called with each task that raised and its exception.
OnFailure = Callable[[Task, BaseException], None]


def runner(executor: object) -> Callable[[Sequence[Task], Any, OnResult, OnFailure], None]:
    """The function that runs tasks on ``executor``: ``run(tasks, executor, on_result,
    on_failure)`` hands each outcome to a callback as it arrives. A task that raises goes to
    ``on_failure`` and the others carry on; an exception raised by a callback, or Ctrl-C,
    cancels the tasks not yet finished and propagates, so the tasks in flight are all that is
    lost. A TypeError for anything that is not an executor (asked before a sweep creates its
    store)."""
    if executor is None:
        return lambda tasks, _, on_result, on_failure: _in_process(tasks, on_result, on_failure)
    if isinstance(executor, concurrent.futures.Executor):
        return _on_futures_executor
    if _is_dask_client(executor):
        return _on_dask
    raise TypeError(
        "executor must be None (run in this process), a concurrent.futures.Executor or a "
        f"dask.distributed.Client, got {type(executor).__name__}"
    )


def _in_process(tasks: Iterable[Task], on_result: OnResult, on_failure: OnFailure) -> None:
    for task in tasks:
        try:
            result = task.run()
        except Exception as err:
            on_failure(task, err)
        else:
            on_result(task, result)


def _on_futures_executor(
    tasks: Sequence[Task],
    executor: concurrent.futures.Executor,
    on_result: OnResult,
    on_failure: OnFailure,
) -> None:
    pending = {executor.submit(run_task, task): task for task in tasks}
    _drain(pending, concurrent.futures.as_completed, _cancel_each, on_result, on_failure)


def _cancel_each(futures: list[concurrent.futures.Future[Result]]) -> None:
    for future in futures:
        future.cancel()


def _is_dask_client(executor: object) -> bool:
    # A Client exists only where distributed is imported: never import it just to ask.
    distributed = sys.modules.get("distributed")
    return distributed is not None and isinstance(executor, distributed.Client)


def _on_dask(
    tasks: Sequence[Task], client: Any, on_result: OnResult, on_failure: OnFailure
) -> None:
    from distributed import as_completed

    # One call submits every task. A fresh key per task and sweep: never a cached future of
    # an earlier sweep, and the key still names the task on the dashboard.
    sweep = uuid.uuid4().hex[:8]
    futures = client.map(run_task, tasks, key=[_dask_key(task, sweep) for task in tasks])
    pending = dict(zip(futures, tasks, strict=True))
    _drain(pending, as_completed, client.cancel, on_result, on_failure)


def _drain(
    pending: dict[Any, Task],
    as_completed: Callable[[list[Any]], Iterable[Any]],
    cancel: Callable[[list[Any]], object],
    on_result: OnResult,
    on_failure: OnFailure,
) -> None:
    """Hand each future's outcome over as it completes; whatever stops the loop (Ctrl-C, an
    exception of ``on_result``) cancels the futures not yet handed over."""
    try:
        for future in as_completed(list(pending)):
            _hand_over(pending.pop(future), future, on_result, on_failure)
    finally:
        if pending:
            cancel(list(pending))


def _hand_over(task: Task, future: Any, on_result: OnResult, on_failure: OnFailure) -> None:
    """Pass a finished future's result on, or its exception (the task's, or the executor's
    when it lost the task); an exception of ``on_result`` itself propagates."""
    try:
        result = future.result()
    except Exception as err:
        on_failure(task, err)
    else:
        on_result(task, result)


def _dask_key(task: Task, sweep: str) -> str:
    point = "-".join(map(str, task.point))
    return f"kinsieve-sweep-{sweep}-{point or 'point'}-r{task.replica}"


@dataclass(frozen=True)
class TaskFailure:
    """A task that raised: its grid point ``{key: value}``, replica, seed and exception.
    ``simulate(replace(base, **point, seed=seed))`` reruns it."""

    point: dict[str, Any]
    replica: int
    seed: int
    error: BaseException

    def __str__(self) -> str:
        where = ", ".join(
            [*(f"{k}={v!r}" for k, v in self.point.items()), f"replica {self.replica}"]
        )
        return f"{where}, seed {self.seed}: {type(self.error).__name__}: {self.error}"


class SweepError(RuntimeError):
    """Some tasks of a sweep raised; the others finished (and are stored, with a store).

    Attributes
    ----------
    failures : tuple of TaskFailure
        Every task that raised, with its grid point and seed.
    """

    def __init__(self, failures: Sequence[TaskFailure], total: int, store: str | None) -> None:
        self.failures = tuple(failures)
        kept = (
            f"; the others finished and are stored in {store!r} (run the sweep again to retry "
            "only the failed tasks)"
            if store is not None
            else "; the others finished"
        )
        listed = "; ".join(map(str, self.failures))
        super().__init__(f"{len(self.failures)} of {total} tasks failed{kept}: {listed}")
