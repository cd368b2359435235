"""Sweeps on a real Dask cluster: two one-thread worker processes, shared by the module's
tests (a cluster takes seconds to start)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import kinsieve as ks
from kinsieve.cli import main

xr = pytest.importorskip("xarray")
distributed = pytest.importorskip("distributed")

BASE = ks.RunSpec(height=12, columns=128, steps=60, record_every=20)
GRID = {"phi0": [0.3, 0.5], "profile": ["simple", "bagnold"]}
GATE_BASE = ks.RunSpec(height=20, columns=256)


@pytest.fixture(scope="module")
def client():
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        yield client


def test_a_local_cluster_gives_the_in_process_dataset(client, tmp_path):
    in_process = ks.sweep(GRID, base=BASE, replicas=2, seed=7)
    on_dask = ks.sweep(GRID, base=BASE, replicas=2, seed=7, executor=client)
    xr.testing.assert_identical(on_dask, in_process)
    stored = ks.sweep(
        GRID, base=BASE, replicas=2, seed=7, executor=client, store=tmp_path / "s.zarr"
    )
    xr.testing.assert_identical(stored, in_process)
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


def test_cli_runs_on_a_scheduler_address(client, tmp_path, capsys):
    grid_file = tmp_path / "grid.toml"
    grid_file.write_text(
        "seed = 7\nreplicas = 2\n[base]\nheight = 12\ncolumns = 128\nsteps = 60\n"
        'record_every = 20\n[grid]\nphi0 = [0.3, 0.5]\nprofile = ["simple", "bagnold"]\n'
    )
    out = tmp_path / "out"
    address = client.scheduler.address
    assert main(["sweep", str(grid_file), "--out", str(out), "--scheduler", address]) == 0
    in_process = ks.sweep(GRID, base=BASE, replicas=2, seed=7)
    xr.testing.assert_identical(ks.open_sweep(out / "sweep.zarr"), in_process)
    seed = int(in_process.seed.sel(phi0=0.3, profile="simple", replica=1))
    run = ks.simulate(replace(BASE, phi0=0.3, seed=seed))
    np.testing.assert_array_equal(in_process.phi.sel(phi0=0.3, profile="simple")[1], run.phi)


def test_cli_refuses_workers_and_scheduler_together(tmp_path, capsys):
    with pytest.raises(SystemExit) as caught:
        main(["sweep", "g.toml", "--out", str(tmp_path), "--workers", "2", "--scheduler", "x"])
    assert caught.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err
