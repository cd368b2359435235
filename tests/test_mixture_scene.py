"""Kind ``"mixture"``: three sizes under constant f against the ternary closed form and the
continuum; the built-in scenes beyond the thesis; remixing in comparison scenes."""

from pathlib import Path

import numpy as np
import pytest

from kinsieve import cli, exact, scenes
from kinsieve.scenes import mixture, report

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "scenes" / "mixture.toml"


def _changed(change: str, text: str | None = None) -> str:
    """The example with the line of ``change``'s key replaced (or ``change`` added on top)."""
    text = EXAMPLE.read_text(encoding="utf-8") if text is None else text
    name = change.split(" = ")[0]
    lines = text.splitlines()
    if not any(line.startswith(f"{name} =") for line in lines):
        return change + "\n" + text
    return "\n".join(change if line.startswith(f"{name} =") else line for line in lines)


def test_the_example_loads_and_round_trips():
    scene = scenes.load(EXAMPLE)
    assert scene.kind == "mixture"
    assert scene.fractions == (0.2, 0.5, 0.3)
    assert scene.sieve is None
    assert scenes.loads(scenes.dumps(scene)) == scene
    sieved = scenes.loads(_changed("sieve = [[1, 0.8, 1], [0, 1, 0.9], [0, 0, 1]]", _mf_only()))
    assert sieved.sieve == ((1.0, 0.8, 1.0), (0.0, 1.0, 0.9), (0.0, 0.0, 1.0))
    assert scenes.loads(scenes.dumps(sieved)) == sieved


def _mf_only() -> str:
    return (
        EXAMPLE.read_text(encoding="utf-8")
        .replace('closures = ["automaton", "mean_field"]', 'closures = ["mean_field"]')
        .replace('scheme = "muscl"', 'scheme = "godunov"')
    )


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ("fractions = [0.5, 0.5]", r"fractions: kind 'mixture' .* needs three fractions"),
        ("fractions = [0.2, 0.5, 0.4]", r"fractions: must sum to 1"),
        (
            "fractions = [0.2, 1.2, -0.4]",
            r"fractions: fraction 1 is 1.2; each must lie in \[0, 1\]",
        ),
        ("fractions = []", r"fractions: kind 'mixture' needs a value"),
        ('fractions = ["a", "b", "c"]', r"fractions: must hold real numbers"),
        ("sieve = [[1, 1], [1, 1]]", r"sieve: must be 3 × 3"),
        ("sieve = [[1, 1.5, 1], [1, 1, 1], [1, 1, 1]]", r"sieve: entry \[0, 1\] is 1.5"),
        # the exact current is the closed form of the sieve all ones only
        ("sieve = [[1, 1, 1], [1, 1, 0.5], [1, 1, 1]]", r"continuum.closures\[0\]: .*all ones"),
        ("remix = 0.6", r"remix: at bond \d+ .* > 1"),
        ('profiles = ["bagnold"]', r"profiles: kind 'mixture' .* needs profiles = \['simple'\]"),
        ("phi0 = [0.5]", r"phi0: not used by kind 'mixture'"),
        ("columns = 4", r"columns: kind 'mixture' splits the ensemble into 8 replicas"),
    ],
)
def test_a_bad_mixture_scene_names_the_key(change, words):
    with pytest.raises(scenes.SceneError, match=words):
        scenes.loads(_changed(change))


def test_a_sieve_that_breaks_the_closed_form_is_refused_by_name():
    """s02 below s01 and s12: the ternary equation is not hyperbolic at some mixtures, and the
    closed form's own check refuses the sieve."""
    bad = "sieve = [[1, 0.7, 0.3], [1, 1, 0.7], [1, 1, 1]]"
    text = _changed("fractions = [0.35, 0.3, 0.35]", _mf_only())
    with pytest.raises(scenes.SceneError, match=r"sieve: .*(hyperbolic|entropy|admissible)"):
        scenes.loads(_changed(bad, text))


@pytest.mark.parametrize(
    ("kind", "extra"),
    [("evolution", "fractions = [0.5, 0.5]"), ("remixing", "sieve = [[1, 1], [1, 1]]")],
)
def test_other_kinds_refuse_the_mixture_keys(kind, extra):
    scene = next(s for s in scenes.BUILTIN.values() if s.kind == kind)
    key = extra.split(" = ")[0]
    with pytest.raises(scenes.SceneError, match=f"{key}: not used by kind '{kind}'"):
        scenes.loads(extra + "\n" + scenes.dumps(scene))


def test_a_sieve_needs_fractions():
    with pytest.raises(scenes.SceneError, match="sieve: needs fractions"):
        scenes.Scene(name="s", title="s", kind="mixture", profiles=("simple",), sieve=((1.0,),))


def test_shock_heights_of_the_closed_form_lie_within_half_a_row_of_its_shocks():
    """On the closed form sampled at row centres every jump falls between two centres, and
    the midpoint crossing interpolated between them is within half a row of the shock."""
    height = 400
    zeta = (np.arange(height) + 0.5) / height
    for closure in ("automaton", "mean_field"):
        for x in ((0.3, 0.3, 0.4), (0.2, 0.5, 0.3)):
            shocks = exact.ternary_shocks(x, closure=closure, k=0.5)
            for tau in (0.1, 0.25, 0.9 * shocks.interaction_tau):
                profile = exact.ternary(zeta, tau, x, closure=closure, k=0.5)
                measured = mixture.shock_heights(zeta, profile, shocks) * height
                expected = shocks.positions(tau) * height
                np.testing.assert_array_less(np.abs(measured - expected), 0.5 + 1e-9)
            both = mixture.shock_heights(zeta, np.stack([profile, profile]), shocks)
            assert both.shape == (2, 4)


def test_comparison_scenes_remix_with_either_closure():
    base = scenes.dumps(scenes.builtin("fig4_16"))
    both = scenes.loads(base.replace("remix = 0.0", "remix = 0.1"))
    assert both.remix == 0.1
    assert "automaton" in both.continuum_spec.closures
    mean_field = base.replace('closures = ["automaton", "mean_field"]', 'closures = ["mean_field"]')
    scene = scenes.loads(mean_field.replace("remix = 0.0", "remix = 0.1"))
    assert scene.remix == 0.1


@pytest.fixture(scope="module")
def quick_example(tmp_path_factory):
    out = tmp_path_factory.mktemp("mixture")
    scene = scenes.load(EXAMPLE)
    result = scenes.render(scene, out, quick=True, seed=4, progress=False, dpi=40)
    path = scenes.write_report([result], out / "report.md", quick=True, seed=4, elapsed=1.0)
    return scene.sized(True), result, path.read_text(encoding="utf-8")


def test_rendering_writes_the_figure_numbers_and_report_rows(quick_example):
    scene, result, text = quick_example
    assert result.png.exists()
    assert result.png.stat().st_size > 0
    arrays = np.load(result.npz)
    records = arrays["tau"].size
    assert arrays["automaton"].shape == (records, 3, scene.height)
    np.testing.assert_allclose(arrays["automaton"].sum(axis=1), 1.0, atol=1e-6)
    assert arrays["continuum_automaton"].shape == (records, 3, scene.continuum.map_cells)
    rows = result.numbers["shocks"]
    assert [r["shock"] for r in rows] == ["0 / 0+1", "0+1 / mix", "mix / 1+2", "1+2 / 2"]
    x = result.numbers["fractions_realised"]
    assert sum(x) == pytest.approx(1.0, abs=1e-6)
    for closure in ("automaton", "mean_field"):
        shocks = exact.ternary_shocks(x, closure=closure, k=scene.k)
        expected = shocks.positions(rows[0]["tau"]) * scene.height
        got = [r[f"closed_form_rows_{closure}"] for r in rows]
        np.testing.assert_allclose(got, expected, atol=1e-5)  # rounded to 6 digits
        assert result.numbers["interaction_tau"][closure] == pytest.approx(
            shocks.interaction_tau, abs=1e-6
        )
    assert rows[0]["tau"] < min(result.numbers["interaction_tau"].values())
    heading = (
        "| shock | automaton | closed form, exact current | continuum, exact current | "
        "closed form, mean field | continuum, mean field |"
    )
    assert heading in text
    for r in rows:
        assert f"| {r['shock']} | {r['automaton_rows']:.4g} ± " in text
    assert "Final layering at τ end" in text
    assert report.COLUMNS["automaton_rows"][1] in text


def test_the_built_in_scenes_beyond_the_thesis_are_marked(tmp_path):
    """kinsieve figures makes them with the thesis's scenes; the report says which is which."""
    thesis = scenes.render(scenes.builtin("fig4_14"), tmp_path, quick=True, progress=False, dpi=30)
    beyond = scenes.render(scenes.builtin("remixing"), tmp_path, quick=True, progress=False, dpi=30)
    text = scenes.write_report(
        [thesis, beyond], tmp_path / "report.md", quick=True, seed=1, elapsed=1.0
    ).read_text(encoding="utf-8")
    assert text.startswith(
        "# kinsieve: the thesis figures of chapter 4, regenerated, and the built-in scenes "
        "beyond the thesis\n"
    )
    own = text.split("## Beyond the thesis: ")[1]
    assert own.count("Beyond the thesis: the thesis has no such figure") == 1
    assert "Thesis:" not in own
    assert "differs from the thesis" not in own
    assert "Thesis:" in text.split("## Beyond the thesis: ")[0]
    assert report.is_beyond_thesis_scene(beyond.scene)
    assert not report.is_thesis_scene(beyond.scene)
    assert report.is_thesis_scene(thesis.scene)


def test_the_figures_command_lists_the_scenes_beyond_the_thesis(capsys):
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    assert "beyond the thesis (remixing, mixture)" in capsys.readouterr().out.replace("\n", " ")
