"""Kind ``"remixing"``: steady profiles of the remixing automaton against the exact stationary
state and Gray & Chugunov's closed form."""

from pathlib import Path

import numpy as np
import pytest

from kinsieve import exact, scenes

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "scenes" / "remixing.toml"


def test_quick_example_matches_the_exact_profile_within_sampling_noise(tmp_path):
    """The late time average of every q lies within the sampling error of one record.

    Tolerance: a row fraction of one record over C independent columns has standard
    deviation √(φ(1 - φ)/C) about the exact φ, so its mean absolute error is at most that;
    averaging the correlated records of the window can only lower it. The L1 (mean over
    rows) of the average must therefore lie below the mean over rows of √(φ(1 - φ)/C), with
    C the quick scene's columns (measured: 0.06 to 0.24 of it). An unrelaxed or wrong
    profile misses it: Gray–Chugunov at Pe = 20 is 2.5 such bounds away at this depth. The
    report's numbers are rounded to four digits, hence rel=1e-3 when they are compared.
    """
    scene = scenes.load(EXAMPLE)
    result = scenes.render(scene, tmp_path, quick=True, seed=3, progress=False, dpi=40)
    sized = scene.sized(quick=True)
    arrays = np.load(result.npz)
    entries = result.numbers["remixes"]
    assert [e["remix"] for e in entries] == list(scene.remixes)
    for i, entry in enumerate(entries):
        q = entry["remix"]
        expected = exact.remix_stationary(
            sized.height, sized.columns, phi0=0.4, profile="simple", k=scene.k, remix=q
        )
        np.testing.assert_allclose(arrays[f"exact_{i}"], expected, rtol=0, atol=1e-12)
        bound = np.mean(np.sqrt(expected * (1 - expected) / sized.columns))
        l1 = np.mean(np.abs(arrays[f"automaton_{i}"] - expected))
        assert l1 == pytest.approx(entry["l1_automaton_vs_exact"], rel=1e-3)
        assert l1 < bound, f"q = {q}: L1 {l1:.4g} over the noise bound {bound:.4g}"
        assert entry["peclet"] == pytest.approx(exact.peclet(sized.height, k=scene.k, remix=q))
        closed = arrays[f"gray_chugunov_{i}"]
        assert entry["l1_gray_chugunov_vs_exact"] == pytest.approx(
            np.mean(np.abs(closed - expected)), rel=1e-3
        )
    report = scenes.write_report([result], tmp_path / "report.md", quick=True, seed=3, elapsed=1)
    text = report.read_text(encoding="utf-8")
    assert "| q | Pe | records | L1 automaton | L1 noise bound | L1 Gray–Chugunov |" in text


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ('profiles = ["bagnold"]', r"profiles: kind 'remixing' .* needs profiles = \['simple'\]"),
        ("remixes = [0.0]", r"remixes\[0\]: must lie in"),
        ("remixes = [0.97]", r"remixes\[0\]: at bond \d+ .* > 1.*profile 'simple'"),
        ("phi0 = [0.3, 0.5]", "phi0: kind 'remixing' draws one profile at one φ0"),
        ("remixes = []", "remixes: kind 'remixing' needs a value"),
    ],
)
def test_a_bad_remixing_scene_names_the_key(change, words):
    name = change.split(" = ")[0]
    lines = [
        change if line.startswith(f"{name} =") else line
        for line in EXAMPLE.read_text(encoding="utf-8").splitlines()
    ]
    with pytest.raises(scenes.SceneError, match=words):
        scenes.loads("\n".join(lines))
