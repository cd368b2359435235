"""kinsieve bench --quick: every method measured, errors falling with cost."""

import contextlib
import csv
import io
import itertools
import subprocess
import sys

import numpy as np
import pytest

from kinsieve import bench, exact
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

    def record(out, quick, *, seed, progress, remix):
        seen.update(progress=progress, remix=remix)
        return []

    monkeypatch.setattr(bench, "write_bench", record)
    assert main(["bench", "--quick", "--out", str(tmp_path), *flags]) == 0
    # None: the bar shows exactly when standard error is a terminal; no remixing by default
    assert seen == {"progress": progress, "remix": 0.0}
    assert main(["bench", "--quick", "--out", str(tmp_path), "--remix", "0.25"]) == 0
    assert seen["remix"] == 0.25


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


# -- with remixing ---------------------------------------------------------------------------
REMIX = 0.2
#: Small enough for the fast suite: a 4096-column reference, one grid of each kind.
SMALL = bench.Sizes(
    columns=(2**10,),
    numpy_columns=(2**8,),
    cells=(100, 200),
    closure_cells=(100, 200),
    fd_cells=(100, 200),
    repeats=1,
)


@pytest.fixture(scope="module")
def remixing_benches():
    """Each scene measured at the small sizes with remixing q = REMIX: its bench and rows."""
    benches = {name: bench.SceneBench(name, SMALL, seed=1, remix=REMIX) for name in bench.SCENES}
    return {name: (b, list(b.measurements())) for name, b in benches.items()}


def _errors(rows, method):
    return [r.l1_error for r in rows if r.method == method]


def test_with_remix_the_reference_is_the_remixing_automaton(remixing_benches):
    from kinsieve import compare
    from kinsieve._seeds import derived_seed
    from kinsieve.automaton import initial_lattice, simulate

    scene_bench, rows = remixing_benches["constant"]
    scene = bench.SCENES["constant"]
    seed = derived_seed(1, 1)  # the reference's stream
    columns = 4 * max(SMALL.columns)
    start = initial_lattice(scene.height, columns, phi0=scene.phi0, seed=seed)

    def pairs(remix):
        run = simulate(
            scene.height,
            columns,
            init=start,
            profile=scene.profile,
            k=scene.k,
            steps=scene.steps,
            seed=seed,
            record_every=scene.steps,
            remix=remix,
            progress=False,
        )
        return compare.pair_rows(run.phi[-1])[0]

    np.testing.assert_array_equal(scene_bench.automaton_reference, pairs(REMIX))
    # the rule matters: the remix-free run is far outside the sampling noise (a 1024-column
    # ensemble's distance from the reference)
    noise = _errors(rows, "automaton")[0]
    assert bench.l1(pairs(0.0), scene_bench.automaton_reference) > 10 * noise
    assert all(f"remix q = {REMIX:g}" in r.reference for r in rows if "automaton," in r.reference)


def test_the_numpy_peer_runs_the_same_remixing_rule(remixing_benches):
    for _, rows in remixing_benches.values():
        ours, peer = _errors(rows, "automaton")[0], _errors(rows, "numpy_automaton")[0]
        # A quarter of the columns: twice the sampling error, if the rule is the same. One
        # draw of the ratio spreads widely (over seeds 1 to 60 it is 1.9 with a standard
        # deviation of 0.5, below 1.3 or above 3.0 for one seed in seven), so a single run
        # bounds it only from above, 4 standard deviations out; a peer running another rule
        # errs systematically and lands far beyond. The rules' laws are compared within a
        # stated number of standard errors by tests/test_stream_law.py.
        assert peer / ours < 1.9 + 4 * 0.5, (peer, ours)


def test_with_remix_the_automatons_closure_beats_mean_field(remixing_benches):
    for _, rows in remixing_benches.values():
        noise = _errors(rows, "automaton")[0]
        exact_current = _errors(rows, "continuum_automaton")
        mean_field = _errors(rows, "continuum_mean_field")
        assert len(exact_current) == len(mean_field) == len(SMALL.closure_cells)
        # the gap is many times the sampling noise at every grid
        assert min(mean_field) - max(exact_current) > 10 * noise, (mean_field, exact_current)


def test_with_remix_the_thesis_method_takes_the_diffusion_and_converges(remixing_benches):
    for _, rows in remixing_benches.values():
        errors = _errors(rows, "finite_difference")
        assert len(errors) == len(SMALL.fd_cells)
        assert np.isfinite(errors).all()
        # the remixing diffusion smooths the shocks the centred differences break at: once a
        # cell is narrow against D / g (cell Péclet near 2) the error falls faster than first order
        assert errors[0] > 3 * errors[1], errors


def test_with_remix_the_methods_without_remixing_are_left_out(remixing_benches):
    for scene_bench, rows in remixing_benches.values():
        methods = {r.method for r in rows}
        assert not methods & set(bench.WITHOUT_REMIXING)
        assert {"automaton", "numpy_automaton", *bench.SCHEMES} <= methods
        assert len(rows) == SMALL.measurements_per_scene(REMIX)
        # every continuum solves the remixing problem: no closed form to measure against
        assert all(r.reference.startswith("weno5") for r in rows if r.method in bench.SCHEMES)
        assert scene_bench.skipped == dict(bench.WITHOUT_REMIXING)


def test_with_remix_every_output_names_q_the_closure_and_d(remixing_benches):
    rows = [r for _, (_, mine) in remixing_benches.items() for r in mine]
    remixing = bench.remixing_entries(True, REMIX)
    # constant f: the rule's diffusion at φ = ½ and f = k, and the mean field's q/(kN)
    scene = bench.SCENES["constant"]
    rule = float(exact.remix_rule_diffusivity(0.5, scene.k, scene.height, k=scene.k, remix=REMIX))
    expected = {"automaton": f"D = {rule:.4g}", "mean_field": f"D = {REMIX / (scene.k * 200):.4g}"}
    assert expected["mean_field"] == "D = 0.002"
    for r in rows:
        if r.method.startswith("continuum_") or r.method in (*bench.SCHEMES, "finite_difference"):
            closure = "automaton" if r.method == "continuum_automaton" else "mean_field"
            assert f'remix q = 0.2, closure "{closure}", D = ' in r.note, r
    constant_notes = {r.method: r.note for r in remixing_benches["constant"][1]}
    assert constant_notes["continuum_automaton"].endswith(expected["automaton"])
    assert constant_notes["continuum_mean_field"].endswith(expected["mean_field"])

    draws = dict.fromkeys(bench.SCENES, 1.0)
    report = bench.report_markdown(rows, True, 1.0, draws, remixing)
    assert "a 200-row column, remix q = 0.2, error" in report
    assert '(closure "automaton") takes the remixing rule\'s exact current' in report
    assert f"{expected['automaton']} at φ = ½" in report
    assert '(closure "mean_field") adds the mean field\'s diffusion' in report
    assert "D = q/(kN) = 0.002 (N = 200)" in report
    for method, reason in bench.WITHOUT_REMIXING.items():
        assert f"- {method}: {reason}." in report
    assert "PyClaw was not run: it solves the remix-free equation only" in report
    table = list(csv.DictReader(io.StringIO(bench.to_csv(rows))))
    assert [r["note"] for r in table] == [r.note for r in rows]

    figure = bench.pareto_figure(rows, remixing)
    titles = [ax.get_title() for ax in figure.axes]
    assert titles
    assert all("remix q = 0.2" in t for t in titles)
    assert any(f'closure "automaton", {expected["automaton"]}' in t for t in titles)
    assert all('closure "mean_field", D = 0.002' in t for t in titles)


def test_without_remix_the_outputs_say_nothing_of_remixing(bench_run):
    table, _, report = bench_run
    assert "remix" not in report
    assert not any("remix" in r["note"] or "remix" in r["reference"] for r in table)


@pytest.mark.parametrize(
    ("value", "words"),
    [
        ("0.6", "f · sieve + remix = 1.1 > 1"),
        ("1", "f · sieve + remix = 1.5 > 1"),
        ("-0.1", "must lie in [0, 1], got -0.1"),
        ("nan", "must be finite"),
        ("much", "must be a number, got 'much'"),
    ],
)
def test_a_bad_remix_is_refused_before_anything_runs(tmp_path, capsys, value, words):
    with pytest.raises(SystemExit) as info:
        main(["bench", "--quick", "--out", str(tmp_path), "--remix", value])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "argument --remix: remix: " in err
    assert words in err, err
    assert not list(tmp_path.iterdir())


def test_the_api_refuses_a_bad_remix_naming_it_and_the_scene():
    from kinsieve import ParameterError

    with pytest.raises(ParameterError) as caught:
        bench.run_bench(True, remix=0.6)
    assert caught.value.parameter == "remix"
    assert "bench scene 'constant': profile 'simple', k = 0.5, 200 rows" in str(caught.value)
