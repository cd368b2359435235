"""Parameter sweeps: a grid of runs on any executor, as a labelled Dataset, stored as they go.

>>> import kinsieve as ks
>>> ds = ks.sweep({"phi0": [0.3, 0.5]}, base=ks.RunSpec(height=10, columns=64, steps=40,
...               record_every=10), replicas=2, seed=7)
>>> ds.phi.dims
('phi0', 'replica', 'record', 'zeta')

The grid is run as the Cartesian product of its keys, each point ``replicas`` times, on
``executor``: ``None`` (in this process), any :class:`concurrent.futures.Executor`, or a
``dask.distributed.Client``. Each task's seed is spawned from ``seed`` in a fixed order
(:mod:`kinsieve.sweeps.grid`), so the Dataset is bit-identical on any executor and worker
count, and ``ds.seed`` reruns any task: ``simulate(replace(base, **point, seed=s))``.
``store=`` writes each result to a Zarr folder as its task completes
(:mod:`kinsieve.sweeps.store`); the same call again resumes it, running only what is missing
(with ``seed=None`` too: the store records the seed drawn, and resuming reuses it).
A store needs zarr and a cluster dask.distributed, both in the ``dask`` extra (xarray comes
with kinsieve); the messages that say so name both ways to install it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _validate
from .._progress import progress_bar
from .._xarray import xarray_module
from .dataset import (
    Layout,
    assemble,
    dataset_attrs,
    gate_layout,
    phi_layout,
    solution_layout,
)
from .grid import Grid, make_grid, task_seeds
from .store import (
    FORMAT,
    DamagedStoreError,
    Results,
    in_memory,
    open_store,
    read_description,
    stored_seed,
)
from .tasks import (
    GateObserver,
    Observer,
    PhiObserver,
    SolutionObserver,
    StudyObserver,
    SweepError,
    Task,
    TaskFailure,
    runner,
)

if TYPE_CHECKING:
    import xarray

    from ..continuum import SolveSpec
    from ..gates import GateSpec
    from ..spec import RunSpec

__all__ = ["OBSERVABLES", "DamagedStoreError", "SweepError", "TaskFailure", "open_sweep", "sweep"]

#: What a sweep records per task.
OBSERVABLES = ("phi", "gates")
#: RunSpec fields a gate run does not use, and why: it starts from a contaminant layer of
#: small and large particles and times gates instead of recording profiles.
_UNUSED_BY_GATES = {
    "phi0": "a gate run starts from a contaminant layer and times it",
    "init": "a gate run starts from a contaminant layer and times it",
    "record_every": "a gate run times gates instead of recording profiles",
    # the core refuses gates with remixing, and with more than two species
    "remix": "gate runs time the thesis's rule only",
    "fractions": "gate runs time small and large particles, not a mixture",
    "sieve": "gate runs time small and large particles, not a mixture",
}


def sweep(
    grid: dict[str, Any],
    *,
    base: RunSpec | SolveSpec | GateSpec,
    replicas: int = 1,
    seed: int | None = None,
    observe: str | None = None,
    gates: Any = None,
    species: str = "large",
    executor: Any = None,
    store: str | os.PathLike[str] | None = None,
    threads: int | None = 1,
    progress: bool | None = None,
) -> xarray.Dataset:
    """Run every point of ``grid`` ``replicas`` times and return the labelled results.

    Parameters
    ----------
    grid
        ``{field: [values]}`` over the base spec's fields (any but ``seed``), in the order the
        Dataset's dimensions take; values are names or numbers, each checked by the spec.
        ``{}`` runs ``base`` alone, ``replicas`` times.
    base
        The spec every point starts from, of any engine: a :class:`kinsieve.RunSpec`
        (automaton runs), a :class:`kinsieve.SolveSpec` (continuum solves: deterministic, so
        one replica and no seed; ``tau`` is the time axis, not a grid key) or a
        :class:`kinsieve.GateSpec` (gate studies: each task one study with ``replicas=1``,
        the sweep's replicas its replicas; ``gates`` and ``replicas`` are not grid keys).
        ``base.seed`` must be None: the sweep seeds tasks.
    replicas
        Runs per grid point, each with its own seed.
    seed
        Root of every task's seed (:mod:`kinsieve.sweeps.grid` gives the order); None draws one,
        recorded in ``ds.attrs["seed"]`` and in the store: with ``store=``, the same call
        (``seed=None``) again resumes that store with the seed it recorded.
    observe
        None: the base's own observable (``"phi"`` for a RunSpec or a SolveSpec, ``"gates"``
        for a GateSpec). ``"phi"``: φ per row at the records (:func:`kinsieve.simulate`).
        ``"gates"``: 90% gate times; of a GateSpec's study, or, for a RunSpec, of a
        contaminant layer (:func:`kinsieve.gate_times` with the spec's size, profile, k,
        seed, rule and ``steps`` as the step limit; ``phi0``, ``init``, ``record_every``,
        ``remix``, ``fractions`` and ``sieve`` do not apply and must keep their defaults: a
        mixture base is a ValueError naming ``fractions``).
    gates, species
        ``observe="gates"`` with a RunSpec base only: gate heights in [0, 1] and the
        contaminant, ``"large"`` (rising) or ``"small"`` (sinking).
    executor
        None (this process), a :class:`concurrent.futures.Executor`, or a
        ``dask.distributed.Client``.
    store
        A local folder for a Zarr store: each result is written as its task completes, and
        the same sweep with the same store resumes it (only unfinished tasks run); a store of
        another sweep is a ValueError naming what differs. None keeps results in memory.
    threads
        Threads per task (1 by default, so executors with one slot per core are never
        oversubscribed; None = all cores). Results do not depend on it.
    progress
        A progress bar over tasks (None: when standard error is a terminal).

    Returns
    -------
    xarray.Dataset
        ``observe="phi"``: ``phi`` (grid keys, ``replica``, ``record``, ``zeta``) with
        coordinates for every grid key, ``step`` and ``tau`` on ``record`` (``tau`` is a data
        variable over the grid keys among ``k`` and ``height`` when those vary), and ``zeta``.
        When ``height`` varies, rows are a ``row`` dimension (NaN above each height) and
        ``zeta`` a data variable over (height, row). Tasks recording at different steps
        share the union of their record steps, with NaN where a task made no record.
        ``observe="gates"``: ``steps`` and ``tau`` (grid keys, ``replica``, ``gate``), NaN
        where a gate was not passed. Always ``seed`` (grid keys, ``replica``, uint64), and
        attributes with the base spec (JSON), the seed, replicas and the package version.

    Raises
    ------
    SweepError
        When tasks raised; it lists each with its grid point and seed, after the others
        finished (and were stored).
    DamagedStoreError
        When ``store`` lost or garbled part of what it holds (see :func:`open_sweep`).
    ModuleNotFoundError
        Without zarr, with a store (or without xarray, a dependency of kinsieve); the message
        says what to install.
    """
    xarray_module("kinsieve.sweep")
    if seed is None and store is not None:
        seed = stored_seed(store)  # None where no store is yet: a seed is drawn
    plan = _plan(grid, base, replicas, seed, observe, gates, species)
    threads = _validate.threads(threads)
    progress = _validate.optional_flag("progress", progress)
    run_on = runner(executor)
    results = (
        in_memory(plan.layout)
        if store is None
        else open_store(store, plan.layout, plan.description)
    )
    todo = plan.tasks(results.done_mask(), threads)
    failures = _run(todo, plan, results, run_on, executor, progress)
    if failures:
        raise SweepError(failures, len(todo), None if store is None else os.fspath(store))
    return plan.dataset(results)


def _run(
    todo: list[Task],
    plan: _Plan,
    results: Results,
    run_on: Any,
    executor: Any,
    progress: bool | None,
) -> list[TaskFailure]:
    """Run ``todo``, storing each result as it arrives; returns the tasks that raised."""
    failures: list[TaskFailure] = []
    with progress_bar(len(todo), "sweep", progress, unit="task", leave=True) as bar:
        count = 0

        def tick() -> None:
            nonlocal count
            count += 1
            if bar is not None:
                bar(count, len(todo))

        def finished(task: Task, result: dict[str, np.ndarray]) -> None:
            results.write(task, result)
            tick()

        def failed(task: Task, error: BaseException) -> None:
            failures.append(plan.failure(task, error))
            tick()

        run_on(todo, executor, finished, failed)
    return failures


def open_sweep(store: str | os.PathLike[str], *, partial: bool = False) -> xarray.Dataset:
    """The Dataset of the sweep stored in ``store`` (a folder written by :func:`sweep`).

    Parameters
    ----------
    store
        The sweep's Zarr folder.
    partial
        Accept a sweep whose tasks are not all done (their values are NaN); otherwise that
        is a ValueError saying how many are missing.

    Returns
    -------
    xarray.Dataset
        What :func:`sweep` returned (or will return, once every task is done); with
        ``partial=True``, NaN wherever no task marked done wrote.

    Raises
    ------
    DamagedStoreError
        When the store lost or garbled part of what it holds (a chunk of a finished task, an
        array's metadata, the description); the message names the store and the part.
    """
    xarray_module("kinsieve.sweep")
    partial = _validate.flag("partial", partial)
    plan = _stored_plan(store)
    results = open_store(store, plan.layout, plan.description)
    done = results.done_mask()
    if not (partial or done.all()):
        raise ValueError(
            f"store {os.fspath(store)!r} holds {int(done.sum())} of {done.size} tasks; run the "
            "sweep again with this store to finish it, or pass partial=True"
        )
    return plan.dataset(results)


def _stored_plan(store: str | os.PathLike[str]) -> _Plan:
    """The plan of the sweep a store describes; a description that does not make one is
    damage."""
    description = read_description(store)
    try:
        grid = {key: description["grid"][key] for key in description["grid_keys"]}
        kind = _kinds()[description.get("base_kind", "RunSpec")]
        return _plan(
            grid,
            kind.spec.from_dict(description["base"]),
            description["replicas"],
            description["seed"],
            description["observe"],
            description["gates"],
            description["species"] or "large",
        )
    except (KeyError, TypeError, ValueError) as err:
        what = f"lacks {err}" if isinstance(err, KeyError) else f"is refused: {err}"
        raise DamagedStoreError(Path(store), f"its sweep description {what}") from None


@dataclass(frozen=True)
class _Plan:
    """Everything a sweep decides before running: grid, point specs, seeds, layout."""

    grid: Grid
    specs: tuple[RunSpec | SolveSpec | GateSpec, ...]
    seeds: np.ndarray
    observer: Observer
    layout: Layout
    description: dict[str, Any]

    def tasks(self, done: np.ndarray, threads: int | None) -> list[Task]:
        """The tasks not yet done, in C order."""
        out = []
        for p, (index, _) in enumerate(self.grid.points()):
            for r, seed in enumerate(self.seeds[p]):
                if not done[(*index, r)]:
                    spec = self.specs[p]
                    if self.layout.seeded:
                        spec = replace(spec, seed=int(seed))  # type: ignore[arg-type]
                    out.append(Task(index, r, spec, self.observer, threads))
        return out

    def failure(self, task: Task, error: BaseException) -> TaskFailure:
        """A failed task, named by its grid point and seed."""
        seed = int(self.seeds[self.grid.flat(task.point), task.replica])
        return TaskFailure(self.grid.point(task.point), task.replica, seed, error)

    def dataset(self, results: Results) -> xarray.Dataset:
        """The results as a Dataset."""
        attrs = dataset_attrs(self.description)
        return assemble(self.layout, results.read(), self.seeds, attrs)


def _plan(
    grid: object,
    base: object,
    replicas: object,
    seed: object,
    observe: object,
    gates: object,
    species: object,
) -> _Plan:
    kind = _base_kind(base)
    seeded = getattr(base, "seed", None)
    if seeded is not None:
        raise ValueError(
            f"base.seed is {seeded}; the sweep gives every task its own seed from seed=, "
            "so leave base.seed None"
        )
    replicas = _validate.integer("replicas", replicas, minimum=1)
    root = _validate.seed(seed)
    observe = _validate.choice(
        "observe", kind.observable if observe is None else observe, OBSERVABLES
    )
    checked = make_grid(grid, base)
    specs: tuple[Any, ...] = tuple(replace(base, **point) for _, point in checked.points())  # type: ignore[type-var]
    seeds = task_seeds(root, checked.size, replicas)
    observer, layout = kind.plan(base, checked, specs, replicas, observe, gates, species)
    description = {
        "format": FORMAT,
        "observe": observe,
        "grid_keys": list(checked.keys),
        "grid": checked.to_dict(),
        "base": base.to_dict(),  # type: ignore[attr-defined]
        "replicas": replicas,
        "seed": root,
        "gates": list(observer.gates) if isinstance(observer, GateObserver) else None,
        "species": observer.species if isinstance(observer, GateObserver) else None,
    }
    if kind.name != "RunSpec":
        # stores of RunSpec sweeps, written before other bases were possible, have no kind
        description["base_kind"] = kind.name
    return _Plan(checked, specs, seeds, observer, layout, description)


@dataclass(frozen=True)
class _Kind:
    """What a sweep does with one engine's spec as its base: the observable it records by
    default and how it lays out and observes its tasks."""

    name: str
    observable: str
    plan: Any  # (base, grid, specs, replicas, observe, gates, species) -> (observer, layout)
    spec: Any  # the spec class


def _kinds() -> dict[str, _Kind]:
    """Every engine a sweep can run, by the name of its spec class."""
    from ..continuum import SolveSpec
    from ..gates import GateSpec
    from ..spec import RunSpec

    return {
        "RunSpec": _Kind("RunSpec", "phi", _run_plan, RunSpec),
        "SolveSpec": _Kind("SolveSpec", "phi", _solution_plan, SolveSpec),
        "GateSpec": _Kind("GateSpec", "gates", _study_plan, GateSpec),
    }


def _base_kind(base: object) -> _Kind:
    kinds = _kinds()
    kind = kinds.get(type(base).__name__)
    if kind is None or not isinstance(base, kind.spec):
        names = ", ".join(f"kinsieve.{name}" for name in kinds)
        raise TypeError(f"base must be a spec of an engine ({names}), got {type(base).__name__}")
    return kind


def _run_plan(
    base: RunSpec,
    grid: Grid,
    specs: tuple[RunSpec, ...],
    replicas: int,
    observe: str,
    gates: object,
    species: object,
) -> tuple[Observer, Layout]:
    """Automaton runs: φ records, or the gate times of a contaminant layer."""
    if observe == "gates":
        observer = _gate_observer(base, grid, gates, species)
        return observer, gate_layout(grid, replicas, np.asarray(observer.gates))
    if gates is not None:
        raise ValueError('gates= is for observe="gates"; pass observe="gates" to time them')
    return PhiObserver(), phi_layout(grid, replicas, specs)


def _solution_plan(
    base: SolveSpec,
    grid: Grid,
    specs: tuple[SolveSpec, ...],
    replicas: int,
    observe: str,
    gates: object,
    species: object,
) -> tuple[Observer, Layout]:
    """Continuum solves: φ (of species 0, the smallest) at the spec's output times. A solve
    is deterministic, so it has no seed and one replica."""
    if observe != "phi":
        raise ValueError(
            f'observe={observe!r}: a SolveSpec base records φ; pass observe="phi" (gate times '
            "of the continuum are a GateSpec base with method='continuum')"
        )
    if gates is not None:
        raise ValueError('gates= is for observe="gates" with a RunSpec base')
    _one_replica(replicas, "a continuum solve")
    if "tau" in grid.keys:
        raise ValueError(
            "grid: 'tau' cannot be a grid key of a SolveSpec sweep; it is the time axis"
        )
    return SolutionObserver(), solution_layout(grid, specs)


def _study_plan(
    base: GateSpec,
    grid: Grid,
    specs: tuple[GateSpec, ...],
    replicas: int,
    observe: str,
    gates: object,
    species: object,
) -> tuple[Observer, Layout]:
    """Gate studies: each task one study of the base's gates, the sweep's replicas its
    replicas (so each has its own seed, as every sweep task has)."""
    if observe != "gates":
        raise ValueError(f'observe={observe!r}: a GateSpec base times gates; pass observe="gates"')
    if gates is not None or species != "large":
        raise ValueError(
            "gates= and species= are for a RunSpec base; a GateSpec holds its own gates and "
            "species: set them in base"
        )
    for key in ("gates", "replicas"):
        if key in grid.keys:
            raise ValueError(
                f"grid: {key!r} cannot be a grid key of a GateSpec sweep; "
                + ("it is the gate axis" if key == "gates" else "use the sweep's replicas=")
            )
    if base.replicas != 1:
        raise ValueError(
            f"base.replicas is {base.replicas}; the sweep runs replicas itself (each task its own "
            "seed): pass replicas= to the sweep and leave base.replicas 1"
        )
    if base.method == "continuum":
        _one_replica(replicas, "a continuum gate study")
    return StudyObserver(), gate_layout(grid, replicas, np.asarray(base.gates))


def _one_replica(replicas: int, what: str) -> None:
    """Refuse replicas of a deterministic task: each would repeat the first."""
    if replicas != 1:
        raise ValueError(
            f"replicas={replicas}: {what} is deterministic, so every replica would repeat the "
            "first; pass replicas=1"
        )


def _gate_observer(base: RunSpec, grid: Grid, gates: object, species: object) -> GateObserver:
    """Gate heights and species checked by the gate observable's owner, and no spec field
    set that a gate run would ignore."""
    from ..gates import SPECIES, _gate_heights

    if gates is None:
        raise ValueError('observe="gates" needs gates=, the gate heights in [0, 1]')
    defaults = {f.name: f.default for f in fields(base)}
    for name, reason in _UNUSED_BY_GATES.items():
        if name in grid.keys or getattr(base, name) != defaults[name]:
            raise ValueError(
                f'{name}: {reason}, so {name} does not apply to observe="gates"; leave it '
                f"out of the grid and at its default {defaults[name]!r} in base"
            )
    if "steps" in grid.keys:
        raise ValueError(
            'steps: with observe="gates" it is the step limit, and "steps" names the gate '
            "times in the Dataset; set the limit in base instead of sweeping it"
        )
    heights = tuple(float(d) for d in _gate_heights(gates))
    return GateObserver(heights, _validate.choice("species", species, SPECIES))
