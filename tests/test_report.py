"""report.md: readable columns defined once, thesis sections only for the thesis's scenes."""

import re

import numpy as np
import pytest

from kinsieve import scenes
from kinsieve.scenes import report, tables


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    mine = scenes.Scene(
        name="my_study",
        title="Mixing under simple shear, two fractions",
        kind="evolution",
        profiles=("simple",),
        phi0=(0.3, 0.6),
        height=20,
        columns=256,
    )
    thesis = scenes.builtin("fig4_06").sized(True)
    comparison = scenes.builtin("fig4_16").sized(True)
    written = {}
    for label, scene in (("mine", mine), ("thesis", thesis), ("comparison", comparison)):
        result = scenes.render(scene, out / label, seed=3, progress=False)
        path = scenes.write_report(
            [result], out / label / "report.md", quick=True, seed=3, elapsed=1.0
        )
        written[label] = path.read_text(encoding="utf-8")
    return written


def test_a_user_scene_report_has_its_own_title_and_no_thesis_sections(reports):
    text = reports["mine"]
    assert text.startswith("# Mixing under simple shear, two fractions\n")
    assert "thesis figures" not in text
    assert "Thesis:" not in text
    assert "differs from the thesis" not in text
    assert "Notes:" in text  # the triple-point note is still worth reading


def test_the_thesis_report_quotes_the_thesis(reports):
    text = reports["thesis"]
    assert text.startswith("# kinsieve: the thesis figures of chapter 4, regenerated\n")
    assert "Thesis:" in text
    assert "Where this differs from the thesis:" in text


@pytest.mark.parametrize("which", ["mine", "thesis"])
def test_columns_are_readable_and_defined_once(reports, which):
    text = reports[which]
    header = next(line for line in text.splitlines() if line.startswith("| shear"))
    for identifier in ("segregation_at_end", "tau_90_segregated", "phi0", "triple_point"):
        assert identifier not in header
    heading, definition = report.COLUMNS["segregation_at_end"]
    assert heading in header
    assert text.count(definition) == 1
    assert "degree of segregation" in definition
    assert report.COLUMNS["tau_90_segregated"][1] in text


def test_sentences_are_not_repeated_per_panel(reports):
    bullets = [line for line in reports["mine"].splitlines() if line.startswith("- ")]
    assert len(bullets) == len(set(bullets))
    assert sum("sublattice-parallel TASEP" in b for b in bullets) == 1
    assert re.search(r"τ = [0-9.]+, [0-9.]+ \(φ0 = 30%, 60%\)", reports["mine"])


def _l1_means(text: str) -> dict[str, float]:
    """The comparison table's mean L1 by closure heading."""
    lines = [line for line in text.splitlines() if line.startswith("| ")]
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    column = head.index(report.COLUMNS["l1_mean_over_tau"][0])
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in lines[1:]]
    return {row[0]: float(row[column]) for row in cells}


def test_the_comparison_lists_the_finite_depth_continuum_beside_the_limits(reports):
    text = reports["comparison"]
    means = _l1_means(text)
    assert list(means) == ["exact current", "exact current, finite depth", "mean field"]
    assert np.isfinite(means["exact current, finite depth"])
    assert means["exact current, finite depth"] < means["mean field"]
    assert "automaton_finite_depth" not in text
    assert "the ensemble mean of an automaton of the scene's height N" in text


def test_no_plus_minus_zero():
    assert tables._with_se(0.25, 0.0) == "0.25"
    assert tables._with_se(0.25, 0.004) == "0.25 ± 0.004"


def test_every_table_key_has_a_definition():
    for heading, definition in report.COLUMNS.values():
        assert heading
        assert definition
        assert "|" not in heading + definition  # would break a Markdown table


def test_the_report_gives_each_scene_s_own_seed_and_says_what_its_times_measure(tmp_path):
    import json

    seeded = scenes.Scene(
        name="seeded",
        title="A scene with its own seed",
        kind="evolution",
        profiles=("simple",),
        phi0=(0.5,),
        height=20,
        columns=128,
        seed=5,
    )
    result = scenes.render(seeded, tmp_path, seed=3, progress=False)
    assert result.seed == 5
    text = scenes.write_report(
        [result], tmp_path / "report.md", quick=False, seed=3, elapsed=1.0
    ).read_text(encoding="utf-8")
    assert "base seed 5." in text
    assert "base seed 3," not in text.splitlines()[2]  # the header does not claim 3 for it
    sidecar = json.loads(result.json.read_text(encoding="utf-8"))
    assert sidecar["seed"] == 5
    assert f"{result.run_seconds:.1f} s to run the scene and build its figure" in text
    assert "`elapsed_seconds`" in text
    assert sidecar["elapsed_seconds"] == pytest.approx(result.run_seconds, abs=1e-3)
    assert result.run_seconds <= result.elapsed


def test_a_report_of_scenes_on_the_given_seed_names_it_once(reports):
    header = reports["mine"].splitlines()[2]
    assert "base seed 3," in header
    assert "where a scene sets none" not in header


def test_a_remixing_evolution_reports_q_and_no_remix_free_triple_point(tmp_path):
    remixed = scenes.Scene(
        name="remixed",
        title="Remixing under simple shear",
        kind="evolution",
        profiles=("simple",),
        phi0=(0.5,),
        remix=0.3,
        height=20,
        columns=128,
    )
    result = scenes.render(remixed, tmp_path, seed=3, progress=False)
    text = scenes.write_report(
        [result], tmp_path / "report.md", quick=False, seed=3, elapsed=1.0
    ).read_text(encoding="utf-8")
    header = next(line for line in text.splitlines() if line.startswith("| shear"))
    heading, _ = report.COLUMNS["remix"]
    assert f"| {heading} |" in header
    assert "| 0.3 |" in text
    assert "triple point" not in text.lower()
    assert "q = 0.3" in text  # the title says it too
