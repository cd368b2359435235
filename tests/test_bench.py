"""kinsieve bench --quick: every method measured, errors falling with cost."""

import contextlib
import csv
import io
import itertools
import subprocess
import sys

import numpy as np
import pytest

from kinsieve import bench
from kinsieve.bench.peers import pyclaw as pyclaw_peer
from kinsieve.cli import main

CONVERGING = ("automaton", "numpy_automaton", "godunov", "muscl", "weno5")


def _block_pyclaw(patch: pytest.MonkeyPatch) -> None:
    """Make clawpack unimportable (``import`` raises ImportError), as if not installed."""
    for module in ("clawpack", "clawpack.pyclaw", "clawpack.riemann"):
        patch.setitem(sys.modules, module, None)


@pytest.fixture(scope="module")
def bench_run(tmp_path_factory):
    """One quick bench through the command line, with PyClaw made unimportable (the skip path
    runs whether or not clawpack is installed): its CSV rows, stderr and bench.md."""
    out = tmp_path_factory.mktemp("bench")
    stderr = io.StringIO()
    with pytest.MonkeyPatch.context() as patch, contextlib.redirect_stderr(stderr):
        _block_pyclaw(patch)
        assert main(["bench", "--quick", "--progress", "--out", str(out)]) == 0
        report = (out / "bench.md").read_text()
    with open(out / "speed_vs_error.csv", newline="") as handle:
        table = list(csv.DictReader(handle))
    assert (out / "pareto.png").stat().st_size > 10_000
    assert "speed against error" in report
    return table, stderr.getvalue(), report


@pytest.fixture(scope="module")
def rows(bench_run):
    return bench_run[0]


def test_progress_bar_counts_every_measurement(bench_run, monkeypatch):
    table, stderr, _ = bench_run
    _block_pyclaw(monkeypatch)  # as in the run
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
    ours = set(bench.BENCH_METHODS) - set(pyclaw_peer.PYCLAW_METHODS)
    for scene in bench.SCENES:
        assert {r["method"] for r in rows if r["scene"] == scene} == ours
    assert all(float(r["seconds"]) > 0 for r in rows)


def test_a_missing_pyclaw_is_skipped_with_how_to_install_it(bench_run):
    _, _, report = bench_run
    assert "PyClaw was skipped: clawpack is not installed" in report
    assert "apt-get install gfortran" in report
    assert 'pip install "kinsieve[peers]"' in report


def test_every_method_has_its_own_colour():
    colours = [bench.method_colour(m) for m in bench.BENCH_METHODS]
    assert len(set(colours)) == len(bench.BENCH_METHODS)


def test_pyclaw_first_order_converges_like_our_godunov():
    pytest.importorskip("clawpack")  # the peer imports clawpack.pyclaw away from its log file
    sizes = bench.Sizes(
        columns=(2**6,),
        numpy_columns=(),
        cells=(100, 200, 400),
        closure_cells=(),
        fd_cells=(),
        repeats=1,
    )
    scene = bench.SceneBench("constant", sizes, seed=1)
    peer = {r.size: r.l1_error for r in pyclaw_peer.rows(scene) if r.method == "pyclaw_classic1"}
    ours = {r.size: r.l1_error for r in scene.measurements() if r.method == "godunov"}
    # shocks only: first order, the error halves as the cells double (as ours does) ...
    assert all(1.6 < peer[n] / peer[2 * n] < 2.5 for n in (100, 200)), peer
    assert all(1.6 < ours[n] / ours[2 * n] < 2.5 for n in (100, 200)), ours
    # ... and is within a factor 2 of our Godunov's at the same cells
    assert all(0.5 < peer[n] / ours[n] < 2.0 for n in sizes.cells), (peer, ours)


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


def test_the_report_sets_each_pyclaw_row_against_our_fastest_at_that_error():
    def row(method: str, cells: int, seconds: float, error: float) -> bench.Measurement:
        return bench.Measurement(
            "constant", method, f"cells={cells}", cells, seconds, error, "closed form", 3
        )

    rows = [
        row("godunov", 400, 0.002, 8e-4),
        row("godunov", 800, 0.008, 4e-4),
        row("muscl", 400, 0.004, 3e-4),
        row("weno5", 800, 0.05, 3e-4),
        row("pyclaw_classic2_mc", 400, 0.02, 5e-4),
        row("pyclaw_classic1", 400, 0.01, 7e-4),
        row("pyclaw_sharpclaw", 800, 0.5, 1e-4),
    ]
    report = bench.report_markdown(
        rows, quick=True, elapsed=1.0, draws={"constant": 1.0, "bagnold": 5.25}
    )
    assert "- The automaton draws 5.250 random words per candidate word" in report
    # the fastest of ours at an error at most the peer's: MUSCL, not the slower WENO5 or the
    # faster but less accurate Godunov on 400 cells
    assert (
        "- pyclaw_classic2_mc cells=400: L1 0.0005 in 0.02 s; ours: muscl cells=400, "
        "L1 0.0003 in 0.004 s (5.0× faster)." in report
    )
    assert "- pyclaw_classic1 cells=400: L1 0.0007 in 0.01 s; ours: muscl cells=400" in report
    assert "- pyclaw_sharpclaw cells=800: L1 0.0001 in 0.5 s; none of ours reaches" in report


def test_solvers_timed_in_turns_alternate_and_keep_their_last_results():
    calls = []

    def solve(name: str) -> str:
        calls.append(name)
        return f"{name}{calls.count(name)}"

    timed = bench.timed_in_turns(3, {"ours": lambda: solve("ours"), "peer": lambda: solve("peer")})
    # every repeat calls each once, so a slow spell of the machine is shared by both
    assert calls == ["ours", "peer"] * 3
    assert {name: result for name, (_, result) in timed.items()} == {
        "ours": "ours3",
        "peer": "peer3",
    }
    assert all(seconds >= 0 for seconds, _ in timed.values())


def test_random_words_per_candidate_word_is_one_for_a_one_digit_p_and_more_for_bagnold():
    # Constant f at k = ½ tries every bond at p = ½: each mask takes exactly one word. Bagnold's
    # p has no short binary expansion: a mask takes rounds until its last lane is decided.
    draws = bench.random_words_per_candidate_word(quick=True)
    assert set(draws) == set(bench.SCENES)
    assert draws["constant"] == 1.0
    assert 2.0 < draws["bagnold"] < 8.0


def test_the_former_paths_of_the_peer_and_the_baselines_hand_on_the_same_objects():
    from kinsieve import baselines
    from kinsieve.bench import baselines as bench_baselines
    from kinsieve.peers import pyclaw as former_pyclaw

    for name in former_pyclaw.__all__:
        assert getattr(former_pyclaw, name) is getattr(pyclaw_peer, name)
    for name in baselines.__all__:
        assert getattr(baselines, name) is getattr(bench_baselines, name)


def test_the_bench_package_runs_without_the_command_line():
    # kinsieve.cli sits above kinsieve.bench: importing the bench must not load the command.
    code = "import sys, kinsieve.bench; sys.exit('kinsieve.cli' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
