"""kinsieve bench --quick: every method measured, errors falling with cost."""

import contextlib
import csv
import io
import itertools

import numpy as np
import pytest

from kinsieve import bench
from kinsieve.cli import main

CONVERGING = ("automaton", "numpy_automaton", "godunov", "muscl", "weno5")


@pytest.fixture(scope="module")
def bench_run(tmp_path_factory):
    """One quick bench through the command line: its CSV rows and what it wrote to stderr."""
    out = tmp_path_factory.mktemp("bench")
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        assert main(["bench", "--quick", "--progress", "--out", str(out)]) == 0
    with open(out / "speed_vs_error.csv", newline="") as handle:
        table = list(csv.DictReader(handle))
    assert (out / "pareto.png").stat().st_size > 10_000
    assert "speed against error" in (out / "bench.md").read_text()
    return table, stderr.getvalue()


@pytest.fixture(scope="module")
def rows(bench_run):
    return bench_run[0]


def test_progress_bar_counts_every_measurement(bench_run):
    table, stderr = bench_run
    # the total is counted up front from the sizes, so it must equal the rows measured
    total = 2 * bench.Sizes.for_mode(quick=True).measurements_per_scene()
    assert len(table) == total
    assert "bench:" in stderr
    assert f" {total}/{total} " in stderr


@pytest.mark.parametrize(
    ("flags", "progress"), [([], None), (["--progress"], True), (["--no-progress"], False)]
)
def test_progress_flags_reach_the_bench(monkeypatch, tmp_path, flags, progress):
    seen = {}

    def record(out, quick, *, seed, progress):
        seen["progress"] = progress
        return []

    monkeypatch.setattr(bench, "write_bench", record)
    assert main(["bench", "--quick", "--out", str(tmp_path), *flags]) == 0
    # None: the bar shows exactly when standard error is a terminal
    assert seen == {"progress": progress}


def test_every_method_is_measured_on_both_scenes(rows):
    for scene in bench.SCENES:
        assert {r["method"] for r in rows if r["scene"] == scene} == set(bench.METHODS)
    assert all(float(r["seconds"]) > 0 for r in rows)


@pytest.mark.parametrize("scene", list(bench.SCENES))
@pytest.mark.parametrize("method", CONVERGING)
def test_error_falls_as_cost_grows(rows, scene, method):
    mine = sorted(
        (r for r in rows if r["scene"] == scene and r["method"] == method),
        key=lambda r: int(r["size"]),
    )
    errors = [float(r["l1_error"]) for r in mine]
    assert len(errors) >= 2
    assert all(b < a for a, b in itertools.pairwise(errors)), errors


def test_ensemble_error_follows_one_over_root_columns(rows):
    auto = sorted(
        (r for r in rows if r["scene"] == "constant" and r["method"] == "automaton"),
        key=lambda r: int(r["size"]),
    )
    # 4x the columns halves the error, up to the reference's own noise (it is 4x the largest)
    first, second = float(auto[0]["l1_error"]), float(auto[1]["l1_error"])
    assert 1.6 < first / second < 2.5


def test_the_thesis_method_is_reported_as_failing(rows):
    fd = [r for r in rows if r["method"] == "finite_difference"]
    assert fd
    assert all(r["note"] for r in fd)


def test_mean_field_leaves_a_floor_the_exact_current_removes(rows):
    for scene in bench.SCENES:
        mf = [
            float(r["l1_error"])
            for r in rows
            if r["scene"] == scene and r["method"] == "continuum_mean_field"
        ]
        exact = [
            float(r["l1_error"])
            for r in rows
            if r["scene"] == scene and r["method"] == "continuum_automaton"
        ]
        # refinement does not remove the mean-field error ...
        assert min(mf) > 0.9 * max(mf)
        # ... which is several times what the automaton's own current leaves
        assert min(mf) > 3 * max(exact)
        assert np.isfinite(mf).all()


def test_the_finite_depth_continuum_removes_most_of_what_the_exact_current_leaves(rows):
    def errors(scene: str, method: str) -> list[float]:
        return [float(r["l1_error"]) for r in rows if r["scene"] == scene and r["method"] == method]

    for scene in bench.SCENES:
        limit = errors(scene, "continuum_automaton")
        finite = errors(scene, "continuum_finite_depth")
        assert len(finite) == len(bench.Sizes.for_mode(True).closure_cells)
        assert np.isfinite(finite).all()
        # the automaton reference has 200 rows: at that depth its mean is several times closer
        # to the finite-depth continuum than to the N → ∞ limit, at every resolution
        assert 3 * max(finite) < min(limit), (finite, limit)
