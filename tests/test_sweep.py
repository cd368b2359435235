"""Parameter sweeps (kinsieve.sweep): labels, seeds, executors (in process, thread and process
pools, a real Dask LocalCluster), stores and resume, failures, the gate observable and the
command line. Tiny lattices: every test takes well under a second of automaton time."""

from __future__ import annotations

import concurrent.futures
import json
import multiprocessing
import os
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import kinsieve as ks
from kinsieve.cli import main
from kinsieve.sweeps.tasks import PhiObserver

xr = pytest.importorskip("xarray")
zarr = pytest.importorskip("zarr")

BASE = ks.RunSpec(height=12, columns=128, steps=60, record_every=20)
GRID = {"phi0": [0.3, 0.5], "profile": ["simple", "bagnold"]}
GATE_BASE = ks.RunSpec(height=20, columns=256)
EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "sweeps"


@pytest.fixture(scope="module")
def reference() -> xr.Dataset:
    """The sweep of GRID, in process, without a store."""
    return ks.sweep(GRID, base=BASE, replicas=2, seed=7)


def _task_seed(ds: xr.Dataset, replica: int, **point: object) -> int:
    return int(ds.seed.sel(point).sel(replica=replica))


def test_dataset_is_labelled_and_each_task_reruns_with_simulate(reference):
    ds = reference
    assert ds.phi.dims == ("phi0", "profile", "replica", "record", "zeta")
    assert list(ds.profile.values) == ["simple", "bagnold"]
    assert ds.seed.dims == ("phi0", "profile", "replica")
    assert ds.seed.dtype == np.uint64
    assert list(ds.step.values) == [0, 20, 40, 60]
    assert ds.attrs["kinsieve_version"] == ks.__version__
    assert ks.RunSpec.from_dict(json.loads(ds.attrs["base"])) == BASE
    for point in ({"phi0": 0.3, "profile": "bagnold"}, {"phi0": 0.5, "profile": "simple"}):
        for replica in (0, 1):
            seed = _task_seed(ds, replica, **point)
            run = ks.simulate(replace(BASE, **point, seed=seed), threads=1)
            stored = ds.phi.sel(point).sel(replica=replica).values
            np.testing.assert_array_equal(stored, run.phi)
            np.testing.assert_array_equal(ds.tau.values, run.tau)
            np.testing.assert_array_equal(ds.zeta.values, run.zeta)
    # the replica mean the example takes
    assert ds.phi.sel(phi0=0.5, profile="bagnold").mean("replica").dims == ("record", "zeta")


def test_an_empty_grid_runs_the_base_spec_replicas_times():
    ds = ks.sweep({}, base=BASE, replicas=3, seed=2)
    assert ds.phi.dims == ("replica", "record", "zeta")
    for replica, seed in enumerate(ds.seed.values):
        run = ks.simulate(replace(BASE, seed=int(seed)))
        np.testing.assert_array_equal(ds.phi.values[replica], run.phi)


def test_seeds_are_spawned_in_the_documented_order(reference):
    root = np.random.SeedSequence(7)
    expected = [
        [r.generate_state(1, dtype=np.uint64)[0] for r in point.spawn(2)] for point in root.spawn(4)
    ]
    np.testing.assert_array_equal(
        reference.seed.values.reshape(4, 2), np.array(expected, dtype=np.uint64)
    )


def test_thread_and_process_pools_give_the_same_dataset(reference):
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        threaded = ks.sweep(GRID, base=BASE, replicas=2, seed=7, executor=pool)
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=context) as pool:
        processes = ks.sweep(GRID, base=BASE, replicas=2, seed=7, executor=pool)
    xr.testing.assert_identical(threaded, reference)
    xr.testing.assert_identical(processes, reference)


def test_tasks_recording_at_other_steps_and_heights_share_one_record_axis():
    ds = ks.sweep(
        {"height": [6, 10], "steps": [30, 40]},
        base=replace(BASE, record_every=20),
        seed=3,
    )
    assert ds.phi.dims == ("height", "steps", "replica", "record", "row")
    assert list(ds.step.values) == [0, 20, 30, 40]
    assert ds.tau.dims == ("height", "record")
    assert ds.zeta.dims == ("height", "row")
    seed = _task_seed(ds, 0, height=6, steps=30)
    run = ks.simulate(replace(BASE, height=6, steps=30, record_every=20, seed=seed), threads=1)
    phi = ds.phi.sel(height=6, steps=30, replica=0).values
    np.testing.assert_array_equal(phi[[0, 1, 2], :6], run.phi)
    assert np.isnan(phi[3]).all()  # a 30-step run makes no record at step 40
    assert np.isnan(phi[:, 6:]).all()  # six rows of ten
    np.testing.assert_array_equal(ds.zeta.sel(height=6).values[:6], run.zeta)
    np.testing.assert_array_equal(ds.tau.sel(height=6).values[[0, 1, 2]], run.tau)


class _Counting(concurrent.futures.ThreadPoolExecutor):
    """A thread pool that remembers the seed of every task submitted to it."""

    def __init__(self) -> None:
        super().__init__(max_workers=2)
        self.seeds: list[int] = []

    def submit(self, fn, /, *args, **kwargs):
        self.seeds.append(args[0].spec.seed)
        return super().submit(fn, *args, **kwargs)


class _InterruptAfter(concurrent.futures.ThreadPoolExecutor):
    """One worker thread that runs the first ``n`` tasks; the next one waits until the store
    marks those ``n`` done, then sends Ctrl-C (SIGINT) to the main thread, like a user would."""

    def __init__(self, n: int, store) -> None:
        super().__init__(max_workers=1)
        self.n, self.store, self.submitted = n, store, 0
        self.released = threading.Event()

    def submit(self, fn, /, *args, **kwargs):
        self.submitted += 1
        if self.submitted <= self.n:
            return super().submit(fn, *args, **kwargs)
        return super().submit(self._interrupt)

    def _interrupt(self):
        deadline = time.monotonic() + 30
        while self._done() < self.n and time.monotonic() < deadline:
            time.sleep(0.01)
        signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)
        self.released.wait(30)
        raise RuntimeError("interrupted before it ran")

    def _done(self) -> int:
        # the sweep creates its store before it submits any task
        return int(zarr.open_group(self.store, mode="r")["done"][...].sum())


def test_an_interrupted_sweep_resumes_running_only_the_missing_tasks(tmp_path, reference):
    store = tmp_path / "sweep.zarr"
    interrupting = _InterruptAfter(4, store)
    with pytest.raises(KeyboardInterrupt):
        ks.sweep(GRID, base=BASE, replicas=2, seed=7, executor=interrupting, store=store)
    interrupting.released.set()
    interrupting.shutdown()
    done_before = zarr.open_group(store, mode="r")["done"][...]
    assert done_before.sum() == 4  # the tasks finished before Ctrl-C were all kept
    with _Counting() as counting:
        resumed = ks.sweep(GRID, base=BASE, replicas=2, seed=7, executor=counting, store=store)
    missing = reference.seed.values[~done_before]
    assert sorted(counting.seeds) == sorted(int(s) for s in missing)
    assert zarr.open_group(store, mode="r")["done"][...].all()
    xr.testing.assert_identical(resumed, reference)
    xr.testing.assert_identical(ks.open_sweep(store), reference)
    # a finished store runs nothing
    with _Counting() as counting:
        again = ks.sweep(GRID, base=BASE, replicas=2, seed=7, executor=counting, store=store)
    assert counting.seeds == []
    xr.testing.assert_identical(again, reference)


def test_a_failing_task_is_reported_with_its_point_and_seed_while_the_others_finish(tmp_path):
    store = tmp_path / "sweep.zarr"
    # k = 0 is a valid spec, but a gate run without steps= has no time scale at k = 0: the
    # gate observable refuses it when the task runs.
    options = {"base": GATE_BASE, "replicas": 2, "seed": 5, "observe": "gates", "gates": [0.5]}
    with pytest.raises(ks.SweepError) as caught:
        ks.sweep({"k": [0.0, 0.5]}, store=store, **options)
    failures = caught.value.failures
    assert [f.point for f in failures] == [{"k": 0.0}] * 2
    assert [f.replica for f in failures] == [0, 1]
    assert all(isinstance(f.error, ValueError) for f in failures)
    message = str(caught.value)
    assert "2 of 4 tasks failed" in message
    assert f"k=0.0, replica 1, seed {failures[1].seed}: ValueError: k = 0 sets no" in message
    done = zarr.open_group(store, mode="r")["done"][...]
    np.testing.assert_array_equal(done, [[False, False], [True, True]])
    partial = ks.open_sweep(store, partial=True)
    assert np.isfinite(partial.tau.sel(k=0.5).values).all()
    assert np.isnan(partial.tau.sel(k=0.0).values).all()
    assert [f.seed for f in failures] == [int(s) for s in partial.seed.sel(k=0.0).values]
    with pytest.raises(ValueError, match="holds 2 of 4 tasks"):
        ks.open_sweep(store)
    # the failed tasks, rerun with what they lacked, are the only ones run again
    with pytest.raises(ValueError, match=r"base\.steps: null in the store, 400 here"):
        ks.sweep(
            {"k": [0.0, 0.5]}, store=store, **{**options, "base": replace(GATE_BASE, steps=400)}
        )


def test_a_store_of_another_sweep_is_refused_naming_the_difference(tmp_path):
    store = tmp_path / "sweep.zarr"
    ks.sweep({"phi0": [0.3]}, base=BASE, seed=1, store=store)
    with pytest.raises(ValueError, match=r"base\.k: 0\.5 in the store, 0\.25 here"):
        ks.sweep({"phi0": [0.3]}, base=replace(BASE, k=0.25), seed=1, store=store)
    with pytest.raises(ValueError, match=r"grid\.phi0: \[0\.3\] in the store, \[0\.4\] here"):
        ks.sweep({"phi0": [0.4]}, base=BASE, seed=1, store=store)
    with pytest.raises(ValueError, match="replicas: 1 in the store, 2 here"):
        ks.sweep({"phi0": [0.3]}, base=BASE, replicas=2, seed=1, store=store)
    with pytest.raises(ValueError, match="seed: 1 in the store, 2 here"):
        ks.sweep({"phi0": [0.3]}, base=BASE, seed=2, store=store)
    other = tmp_path / "notes"
    other.mkdir()
    (other / "a.txt").write_text("x")
    with pytest.raises(ValueError, match="not a Zarr store"):
        ks.sweep({"phi0": [0.3]}, base=BASE, seed=1, store=other)


def test_a_sweep_without_a_seed_resumes_its_store_with_the_seed_it_drew(tmp_path):
    store = tmp_path / "sweep.zarr"
    interrupting = _InterruptAfter(3, store)
    with pytest.raises(KeyboardInterrupt):
        ks.sweep(GRID, base=BASE, replicas=2, executor=interrupting, store=store)
    interrupting.released.set()
    interrupting.shutdown()
    drawn = zarr.open_group(store, mode="r").attrs["kinsieve_sweep"]["seed"]
    uninterrupted = ks.sweep(GRID, base=BASE, replicas=2, seed=drawn)
    done_before = zarr.open_group(store, mode="r")["done"][...]
    assert done_before.sum() == 3
    # the same call again: no seed given, the store's is reused
    with _Counting() as counting:
        resumed = ks.sweep(GRID, base=BASE, replicas=2, executor=counting, store=store)
    missing = uninterrupted.seed.values[~done_before]
    assert sorted(counting.seeds) == sorted(int(s) for s in missing)
    xr.testing.assert_identical(resumed, uninterrupted)
    assert resumed.attrs["seed"] == drawn
    # without a store, seed=None still draws a new root every time
    assert ks.sweep({}, base=BASE).attrs["seed"] != ks.sweep({}, base=BASE).attrs["seed"]


# --- damaged stores ------------------------------------------------------------------------


@pytest.fixture
def finished(tmp_path, reference) -> Path:
    """A finished store of the reference sweep, to damage."""
    store = tmp_path / "sweep.zarr"
    xr.testing.assert_identical(
        ks.sweep(GRID, base=BASE, replicas=2, seed=7, store=store), reference
    )
    return store


def _resume(store: Path) -> xr.Dataset:
    return ks.sweep(GRID, base=BASE, replicas=2, seed=7, store=store)


#: The chunk of phi of the task (phi0=0.5, profile="simple", replica 1), as Zarr names it.
PHI_CHUNK = "phi/c/1/0/1/0/0"
PHI_CHUNK_TASK = "phi0=0.5, profile='simple', replica 1"


def test_a_store_missing_a_chunk_of_a_finished_task_is_refused_naming_the_chunk(finished):
    (finished / PHI_CHUNK).unlink()
    for read in (ks.open_sweep, _resume, lambda s: ks.open_sweep(s, partial=True)):
        with pytest.raises(ks.DamagedStoreError) as caught:
            read(finished)
        message = str(caught.value)
        assert message.startswith(f"store {str(finished)!r} is damaged: chunk {PHI_CHUNK} ")
        assert f"({PHI_CHUNK_TASK}) is missing although its task is marked done" in message
        assert caught.value.store == str(finished)
        assert isinstance(caught.value, ValueError)


def _flip_a_byte(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x10
    path.write_bytes(bytes(data))


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[:-4])


def _overwrite(path: Path) -> None:
    path.write_bytes(b"\x00" * len(path.read_bytes()))


@pytest.mark.parametrize("damage", [_flip_a_byte, _truncate, _overwrite])
def test_a_chunk_whose_bytes_changed_is_refused_naming_the_chunk(finished, damage):
    damage(finished / PHI_CHUNK)
    with pytest.raises(ks.DamagedStoreError) as caught:
        ks.open_sweep(finished)
    message = str(caught.value)
    assert message.startswith(f"store {str(finished)!r} is damaged: chunk {PHI_CHUNK} ")
    assert f"({PHI_CHUNK_TASK}) cannot be read" in message


def test_a_damaged_completion_mask_is_refused_naming_it(finished):
    _flip_a_byte(finished / "done/c/0/1/0")
    for read in (ks.open_sweep, _resume):
        with pytest.raises(ks.DamagedStoreError, match="damaged: array 'done' cannot be read"):
            read(finished)


def _drop_description_key(store: Path) -> None:
    metadata = json.loads((store / "zarr.json").read_text())
    del metadata["attributes"]["kinsieve_sweep"]["base"]
    (store / "zarr.json").write_text(json.dumps(metadata))


@pytest.mark.parametrize(
    ("damage", "part"),
    [
        (lambda s: (s / "zarr.json").unlink(), r"its group metadata \(zarr\.json\) is missing"),
        (lambda s: (s / "zarr.json").write_text("{"), r"its group metadata \(zarr\.json\)"),
        (lambda s: (s / "phi/zarr.json").unlink(), r"array 'phi' is missing \(no phi/zarr"),
        (lambda s: (s / "done/zarr.json").unlink(), "array 'done' is missing"),
        (lambda s: (s / "tau/zarr.json").write_text("["), "the metadata of array 'tau'"),
        (_drop_description_key, "its sweep description lacks 'base'"),
    ],
)
def test_lost_or_garbled_metadata_is_refused_naming_it(finished, damage, part):
    damage(finished)
    with pytest.raises(ks.DamagedStoreError, match=f"is damaged: {part}") as caught:
        ks.open_sweep(finished)
    assert str(caught.value).startswith(f"store {str(finished)!r}")


def _unmark(store: Path, *tasks: tuple[int, ...]) -> None:
    """Clear the done flag of ``tasks``, as a sweep killed between a task's values and its
    flag leaves them."""
    done = zarr.open_group(store, mode="r+")["done"]
    for task in tasks:
        done[task] = False


def test_a_partial_store_shows_nan_for_every_task_not_marked_done(tmp_path):
    store = tmp_path / "sweep.zarr"
    complete = ks.sweep({"k": [0.25, 0.5]}, base=BASE, replicas=2, seed=3, store=store)
    _unmark(store, (0, 0), (0, 1), (1, 0))  # every task of k = 0.25, one of k = 0.5
    partial = ks.open_sweep(store, partial=True)
    assert np.isnan(partial.phi.sel(k=0.25).values).all()
    assert np.isnan(partial.phi.sel(k=0.5, replica=0).values).all()
    np.testing.assert_array_equal(
        partial.phi.sel(k=0.5, replica=1).values, complete.phi.sel(k=0.5, replica=1).values
    )
    # τ on the record axis is written by every task of its k: none of k = 0.25 is done
    assert np.isnan(partial.tau.sel(k=0.25).values).all()
    np.testing.assert_array_equal(partial.tau.sel(k=0.5).values, complete.tau.sel(k=0.5).values)
    with pytest.raises(ValueError, match="holds 1 of 4 tasks"):
        ks.open_sweep(store)
    xr.testing.assert_identical(
        ks.sweep({"k": [0.25, 0.5]}, base=BASE, replicas=2, seed=3, store=store), complete
    )


def test_resuming_replaces_a_damaged_chunk_of_an_unfinished_task(finished, reference):
    # a chunk an unfinished task left damaged is no part of the results: it reads as NaN,
    # and the task's rerun replaces it
    _overwrite(finished / PHI_CHUNK)
    _unmark(finished, (1, 0, 1))
    partial = ks.open_sweep(finished, partial=True)
    unfinished = {"phi0": 0.5, "profile": "simple", "replica": 1}
    assert np.isnan(partial.phi.sel(unfinished).values).all()
    expected = reference.phi.copy()
    expected.loc[unfinished] = np.nan
    xr.testing.assert_identical(partial.phi, expected)
    xr.testing.assert_identical(_resume(finished), reference)


def test_a_finished_task_that_passed_no_gate_keeps_its_all_nan_chunks(tmp_path):
    store = tmp_path / "sweep.zarr"
    options = {"base": replace(GATE_BASE, steps=1), "seed": 1, "observe": "gates"}
    ran = ks.sweep({}, gates=[0.9], store=store, **options)
    assert np.isnan(ran.steps.values).all()  # one step passes no gate
    xr.testing.assert_identical(ks.open_sweep(store), ran)


def test_a_store_of_format_1_is_refused_naming_the_format_read(finished):
    metadata = json.loads((finished / "zarr.json").read_text())
    metadata["attributes"]["kinsieve_sweep"]["format"] = 1
    (finished / "zarr.json").write_text(json.dumps(metadata))
    with pytest.raises(ValueError, match="has sweep store format 1; this kinsieve reads format 2"):
        ks.open_sweep(finished)


def test_a_gate_sweep_refuses_a_mixture_base_naming_fractions():
    mixture = replace(GATE_BASE, fractions=(0.2, 0.3, 0.5))
    options = {"seed": 1, "observe": "gates", "gates": [0.5]}
    with pytest.raises(ValueError, match=r"^fractions: gate runs time small and large"):
        ks.sweep({}, base=mixture, **options)
    # as the direct call does
    with pytest.raises(ValueError, match="gates time small and large particles"):
        ks.Automaton(replace(mixture, seed=1)).advance(10, gates=[0.5])
    # two sizes with a sieve are a mixture rule gate_times cannot run either
    sieved = replace(GATE_BASE, fractions=(0.5, 0.5), sieve=((1.0, 0.5), (1.0, 1.0)))
    with pytest.raises(ValueError, match=r"^fractions: .* leave it out of the grid and at its "):
        ks.sweep({}, base=sieved, **options)


def test_a_thread_pool_sweep_runs_its_tasks_at_the_same_time(monkeypatch, reference):
    # Two tasks must be in flight together: a task that ran alone would wait at the barrier
    # until it broke, and fail.
    both_running = threading.Barrier(2, timeout=20)
    observe = PhiObserver.__call__

    def meeting_the_other(self, spec, threads):
        both_running.wait()
        return observe(self, spec, threads)

    monkeypatch.setattr(PhiObserver, "__call__", meeting_the_other)
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        threaded = ks.sweep(GRID, base=BASE, replicas=2, seed=7, executor=pool)
    xr.testing.assert_identical(threaded, reference)


#: A child process under an address-space limit of what it uses plus 1 GiB: it makes the spec
#: of a 1.25 GB lattice, opens a finished store whose base is that spec, then runs the spec.
LIMITED_CHILD = """
import resource, sys
import xarray, zarr
import kinsieve as ks

with open("/proc/self/status") as status:
    used = next(int(l.split()[1]) * 1024 for l in status if l.startswith("VmSize:"))
resource.setrlimit(resource.RLIMIT_AS, (used + (1 << 30), used + (1 << 30)))
spec = ks.RunSpec(height=100, columns=10**8, steps=40, record_every=20)
print("spec", spec.columns)
print("store", dict(ks.open_sweep(sys.argv[1]).phi.sizes))
try:
    ks.simulate(spec)
except MemoryError as err:
    print("MemoryError:", err)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="limits the address space")
def test_memory_is_checked_where_a_run_is_allocated_not_where_its_spec_is_made(tmp_path):
    # a head node plans runs for bigger workers: the spec and its store are data
    large = ks.RunSpec(height=100, columns=10**8, steps=40, record_every=20)
    store = tmp_path / "sweep.zarr"
    ks.sweep({"columns": [64, 128]}, base=large, seed=1, store=store)
    child = subprocess.run(
        [sys.executable, "-c", LIMITED_CHILD, str(store)],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "RUST_BACKTRACE": "0"},
    )
    assert child.returncode == 0, child.stderr[-1000:]
    spec, opened, ran = child.stdout.strip().splitlines()
    assert spec == "spec 100000000"
    assert opened == "store {'columns': 2, 'replica': 1, 'record': 3, 'zeta': 100}"
    assert ran.startswith("MemoryError: this run would need "), ran
    assert ran.endswith("reduce columns or height"), ran


def test_gate_observable_gives_gate_times_on_a_gate_dimension():
    ds = ks.sweep(
        {"k": [0.5, 1.0]},
        base=GATE_BASE,
        replicas=2,
        seed=11,
        observe="gates",
        gates=[0.3, 0.6],
        species="small",
    )
    assert ds.steps.dims == ("k", "replica", "gate")
    assert ds.tau.dims == ("k", "replica", "gate")
    assert list(ds.gate.values) == [0.3, 0.6]
    assert ds.attrs["species"] == "small"
    seed = _task_seed(ds, 1, k=1.0)
    direct = ks.gate_times([0.3, 0.6], species="small", k=1.0, height=20, columns=256, seed=seed)
    np.testing.assert_array_equal(ds.steps.sel(k=1.0, replica=1).values, direct.steps)
    np.testing.assert_array_equal(ds.tau.sel(k=1.0, replica=1).values, direct.tau)
    assert np.isfinite(ds.tau.values).all()


def test_the_summary_figure_draws_each_point_s_replica_mean(reference):
    import matplotlib.pyplot as plt

    from kinsieve.sweeps.plot import summary

    ax = summary(reference)
    lines = ax.get_lines()
    assert [line.get_label() for line in lines][:2] == [
        "phi0 = 0.3, profile = simple",
        "phi0 = 0.3, profile = bagnold",
    ]
    final = reference.phi.sel(phi0=0.3, profile="bagnold").mean("replica").values[-1]
    np.testing.assert_array_equal(lines[1].get_xdata(), final)
    np.testing.assert_array_equal(lines[1].get_ydata(), reference.zeta.values)
    plt.close(ax.figure)


@pytest.mark.parametrize(
    ("grid", "base", "options", "error", "match"),
    [
        ({"seed": [1, 2]}, BASE, {}, ValueError, "'seed' cannot be a grid key"),
        ({"colour": [1]}, BASE, {}, ValueError, "unknown key 'colour'"),
        ({"phi0": 0.3}, BASE, {}, TypeError, "must be a list of values"),
        ({"phi0": [0.3, 0.3]}, BASE, {}, ValueError, "holds 0.3 twice"),
        ({"phi0": []}, BASE, {}, ValueError, "is empty"),
        ({"phi0": [1.5]}, BASE, {}, ValueError, "phi0"),
        ({}, replace(BASE, seed=3), {}, ValueError, "leave base.seed None"),
        ({}, BASE, {"replicas": 0}, ValueError, "replicas must be at least 1"),
        ({}, BASE, {"observe": "lattice"}, ValueError, "observe must be one of"),
        ({}, BASE, {"gates": [0.5]}, ValueError, 'gates= is for observe="gates"'),
        ({}, BASE, {"observe": "gates"}, ValueError, "needs gates="),
        ({"phi0": [0.3]}, BASE, {"observe": "gates", "gates": [0.5]}, ValueError, "phi0: a gate"),
        ({}, BASE, {"executor": object()}, TypeError, "executor must be None"),
        ({"steps": [9]}, GATE_BASE, {"observe": "gates", "gates": [0.5]}, ValueError, "limit"),
    ],
)
def test_bad_sweep_arguments_are_refused_before_anything_runs(grid, base, options, error, match):
    with pytest.raises(error, match=match):
        ks.sweep(grid, base=base, seed=1, **options)


def test_without_xarray_the_error_says_to_install_it(monkeypatch):
    # xarray is a base dependency, not part of the dask extra: the error names the package
    monkeypatch.setitem(sys.modules, "xarray", None)
    with pytest.raises(ModuleNotFoundError, match=r"dependency of kinsieve.*pip install xarray$"):
        ks.sweep({}, base=BASE, seed=1)


def test_without_zarr_a_sweep_runs_in_process_and_a_store_names_the_extra(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "zarr", None)
    assert ks.sweep({}, base=BASE, seed=1).phi.dims == ("replica", "record", "zeta")
    # both spellings: the package from an index, and a source tree (pip install ".[dask]")
    hint = r'pip install "kinsieve\[dask\]" \(in a source tree: pip install "\.\[dask\]"\)'
    with pytest.raises(ModuleNotFoundError, match=r"needs zarr: " + hint):
        ks.sweep({}, base=BASE, seed=1, store=tmp_path / "s.zarr")


def test_without_distributed_the_sweep_command_names_both_ways_to_install_it(
    monkeypatch, tmp_path, capsys
):
    from kinsieve.cli import main

    monkeypatch.setitem(sys.modules, "distributed", None)
    grid = tmp_path / "grid.toml"
    grid.write_text(GRID_FILE, encoding="utf-8")
    assert main(["sweep", str(grid), "--out", str(tmp_path / "out"), "--workers", "2"]) == 2
    err = capsys.readouterr().err
    assert 'pip install "kinsieve[dask]"' in err
    assert 'pip install ".[dask]"' in err


GRID_FILE = """
replicas = 2
seed = 7

[base]
height = 12
columns = 128
steps = 60
record_every = 20

[grid]
phi0 = [0.3, 0.5]
profile = ["simple", "bagnold"]
"""


def test_cli_writes_the_store_and_a_figure_and_resumes(tmp_path, capsys, reference):
    grid_file = tmp_path / "grid.toml"
    grid_file.write_text(GRID_FILE)
    out = tmp_path / "out"
    assert main(["sweep", str(grid_file), "--out", str(out), "--no-progress"]) == 0
    assert (out / "sweep.png").stat().st_size > 0
    xr.testing.assert_identical(ks.open_sweep(out / "sweep.zarr"), reference)
    assert '"tasks": 8' in capsys.readouterr().out
    # again: the store is complete, nothing runs, the same result
    assert main(["sweep", str(grid_file), "--out", str(out), "--no-progress"]) == 0
    xr.testing.assert_identical(ks.open_sweep(out / "sweep.zarr"), reference)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("colour = 1\n" + GRID_FILE, "colour: unknown key; allowed keys: base, gates, grid"),
        (GRID_FILE.replace("[grid]", "[grid]\nsize = [1]"), "grid.size: unknown key"),
        (GRID_FILE.replace("[base]", "[other]"), r"missing required key 'base' \(a \[base\]"),
        (GRID_FILE.replace("phi0 = [0.3, 0.5]", "phi0 = [0.3, 1.5]"), "phi0"),
        (GRID_FILE.replace("columns = 128", "columns = 0"), r"grid.toml: \[base\] columns"),
        ("replicas = [", "not valid TOML"),
    ],
)
def test_cli_refuses_a_bad_grid_file_in_one_line(tmp_path, capsys, text, match):
    grid_file = tmp_path / "grid.toml"
    grid_file.write_text(text)
    assert main(["sweep", str(grid_file), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("kinsieve sweep: ")
    assert re.search(match, err), err


@pytest.mark.parametrize("name", ["phi0_profile.toml", "gates_k.toml"])
def test_example_grid_files_run(tmp_path, name):
    from kinsieve.sweeps import gridfile

    declared = gridfile.load(EXAMPLES / name)
    ds = ks.sweep(**declared.arguments())
    assert ds.seed.size == {"phi0_profile.toml": 16, "gates_k.toml": 24}[name]
    assert all(np.isfinite(ds[v]).any() for v in ds.data_vars)


def test_cli_refuses_a_grid_file_that_is_not_text(tmp_path, capsys):
    grid_file = tmp_path / "grid.toml"
    grid_file.write_bytes(b"seed = 1\n\xff")
    assert main(["sweep", str(grid_file), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err == (
        "kinsieve sweep: grid.toml: not a grid file: byte 9 (0xff) is not UTF-8 text; grid "
        "files are TOML text\n"
    )


def test_cli_reports_failed_tasks_and_keeps_the_others(tmp_path, capsys):
    grid_file = tmp_path / "grid.toml"
    grid_file.write_text(
        'seed = 3\nobserve = "gates"\ngates = [0.5]\n[base]\nheight = 20\ncolumns = 256\n'
        "[grid]\nk = [0.0, 0.5]\n"
    )
    out = tmp_path / "out"
    assert main(["sweep", str(grid_file), "--out", str(out), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert err.count("task failed: ") == 1
    assert "task failed: k=0.0, replica 0, seed " in err
    assert zarr.open_group(out / "sweep.zarr", mode="r")["done"][...].tolist() == [[False], [True]]


# --- on a Dask cluster ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def client():
    """A real Dask cluster of two one-thread worker processes, shared by this module's tests
    (a cluster takes seconds to start)."""
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        yield client


def test_a_local_cluster_gives_the_in_process_dataset(client, tmp_path, reference):
    on_dask = ks.sweep(GRID, base=BASE, replicas=2, seed=7, executor=client)
    xr.testing.assert_identical(on_dask, reference)
    store = tmp_path / "s.zarr"
    stored = ks.sweep(GRID, base=BASE, replicas=2, seed=7, executor=client, store=store)
    xr.testing.assert_identical(stored, reference)
    assert len(client.scheduler_info()["workers"]) == 2  # two worker processes


def test_a_failing_task_on_a_worker_is_reported_and_the_others_finish(client):
    options = {"base": GATE_BASE, "seed": 2, "observe": "gates", "gates": [0.5]}
    with pytest.raises(ks.SweepError) as caught:
        ks.sweep({"k": [0.0, 0.5]}, executor=client, **options)
    (failure,) = caught.value.failures
    assert failure.point == {"k": 0.0}
    assert isinstance(failure.error, ValueError)
    assert "1 of 2 tasks failed" in str(caught.value)


def test_the_gate_observable_on_workers(client):
    options = {"base": GATE_BASE, "replicas": 2, "seed": 4, "observe": "gates", "gates": [0.4]}
    on_dask = ks.sweep({"k": [0.5, 1.0]}, executor=client, **options)
    xr.testing.assert_identical(on_dask, ks.sweep({"k": [0.5, 1.0]}, **options))


def test_cli_runs_on_a_scheduler_address(client, tmp_path, reference):
    grid_file = tmp_path / "grid.toml"
    grid_file.write_text(GRID_FILE)
    out = tmp_path / "out"
    address = client.scheduler.address
    assert main(["sweep", str(grid_file), "--out", str(out), "--scheduler", address]) == 0
    xr.testing.assert_identical(ks.open_sweep(out / "sweep.zarr"), reference)


def test_cli_refuses_workers_and_scheduler_together(tmp_path, capsys):
    with pytest.raises(SystemExit) as caught:
        main(["sweep", "g.toml", "--out", str(tmp_path), "--workers", "2", "--scheduler", "x"])
    assert caught.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


GATE_STUDY = ks.GateSpec(gates=(0.3, 0.6), height=12, columns=64, steps=400)


def test_a_gate_study_is_a_sweeps_base_and_each_task_reruns_from_its_seed():
    ds = ks.sweep({"k": [0.25, 0.5]}, base=GATE_STUDY, replicas=2, seed=3)
    assert ds["tau"].dims == ("k", "replica", "gate")
    assert ds.attrs["observe"] == "gates"
    for i, k in enumerate(ds["k"].values):
        for r in range(2):
            seed = int(ds["seed"][i, r])
            alone = ks.gate_times(GATE_STUDY, k=float(k), seed=seed)
            np.testing.assert_array_equal(ds["tau"][i, r], alone.tau)


def test_a_gate_study_sweep_resumes_from_its_store(tmp_path):
    store = tmp_path / "study"
    first = ks.sweep({"columns": [32, 64]}, base=GATE_STUDY, seed=5, store=store)
    again = ks.sweep({"columns": [32, 64]}, base=GATE_STUDY, seed=5, store=store)
    xr.testing.assert_identical(first, again)
    xr.testing.assert_identical(ks.open_sweep(store), first)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"grid": {"replicas": [1, 2]}}, "cannot be a grid key"),
        ({"base": replace(GATE_STUDY, replicas=2)}, "base.replicas is 2"),
        ({"gates": [0.5]}, "a GateSpec holds its own gates"),
        ({"observe": "phi"}, 'a GateSpec base times gates; pass observe="gates"'),
        (
            {"base": replace(GATE_STUDY, method="continuum", cells=50), "replicas": 2},
            "deterministic",
        ),
    ],
)
def test_a_gate_study_sweep_refuses_what_its_spec_holds(change, message):
    arguments = {"grid": {}, "base": GATE_STUDY, "seed": 1, **change}
    with pytest.raises(ValueError, match=message):
        ks.sweep(**arguments)


def test_a_base_of_no_engine_is_a_type_error():
    with pytest.raises(TypeError, match="spec of an engine"):
        ks.sweep({}, base={"height": 10})


SOLVE = ks.SolveSpec(phi0=0.3, profile="simple", cells=40, tau=(0.0, 0.2, 0.4))


def test_a_continuum_solve_is_a_sweeps_base_and_each_point_is_its_solve():
    ds = ks.sweep({"k": [0.25, 0.5], "closure": ["mean_field", "automaton"]}, base=SOLVE)
    assert ds["phi"].dims == ("k", "closure", "replica", "tau", "zeta")
    assert "seed" not in ds
    np.testing.assert_array_equal(ds["tau"], SOLVE.tau)
    for i, k in enumerate(ds["k"].values):
        for j, closure in enumerate(ds["closure"].values):
            alone = ks.continuum.solve(SOLVE, k=float(k), closure=str(closure))
            np.testing.assert_array_equal(ds["phi"][i, j, 0], alone.phi)
            np.testing.assert_array_equal(ds["zeta"], alone.zeta)


def test_a_solve_sweep_over_cells_pads_each_column_and_resumes(tmp_path):
    store = tmp_path / "cells"
    ds = ks.sweep({"cells": [20, 40]}, base=SOLVE, store=store)
    assert ds["phi"].dims == ("cells", "replica", "tau", "cell")
    coarse = ks.continuum.solve(SOLVE, cells=20)
    np.testing.assert_array_equal(ds["phi"][0, 0, :, :20], coarse.phi)
    assert np.isnan(ds["phi"][0, 0, :, 20:]).all()
    np.testing.assert_array_equal(ds["zeta"][0, :20], coarse.zeta)
    xr.testing.assert_identical(ks.open_sweep(store), ds)
    xr.testing.assert_identical(ks.sweep({"cells": [20, 40]}, base=SOLVE, store=store), ds)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"replicas": 2}, "deterministic"),
        ({"observe": "gates"}, "a SolveSpec base records φ"),
    ],
)
def test_a_solve_sweep_refuses_what_does_not_apply(change, message):
    with pytest.raises(ValueError, match=message):
        ks.sweep({}, base=SOLVE, **change)


def test_the_summary_figure_bands_one_standard_error_and_names_profile_and_n(reference):
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    from kinsieve.sweeps.plot import summary

    ax = summary(reference)
    title = ax.get_title()
    assert "profile by point" in title
    assert f"N = {BASE.height}" in title
    assert "mean of 2 replicas" in title
    bands = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(bands) == len(ax.get_lines()) == 4
    point = reference.phi.sel(phi0=0.3, profile="bagnold")
    se = point.std("replica", ddof=1).values[-1] / np.sqrt(2)
    x_edges = bands[1].get_paths()[0].vertices[:, 0]
    mean = point.mean("replica").values[-1]
    assert x_edges.max() == pytest.approx(float(np.max(mean + se)))
    widths = [line.get_linewidth() for line in ax.get_lines()]
    assert widths == sorted(widths, reverse=True)
    assert len(set(widths)) == 4  # coinciding curves still show, one inside the other
    plt.close(ax.figure)
