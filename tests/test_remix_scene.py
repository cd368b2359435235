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
        # the continuum of the remixing rule: its steady column within a few rows' rounding
        # of the exact profile (N·L1 is about 0.27 at fixed k and q, see test_remix_current)
        solved = arrays[f"continuum_{i}"]
        assert entry["l1_continuum_vs_exact"] == pytest.approx(
            np.mean(np.abs(solved - expected)), rel=1e-3
        )
        assert entry["l1_continuum_vs_exact"] < 0.5 / sized.height
        assert entry["continuum_diffusion"] == pytest.approx(
            exact.remix_rule_diffusivity(0.5, scene.k, sized.height, k=scene.k, remix=q),
            rel=1e-3,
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


def test_comparison_and_evolution_scenes_state_the_remixing_closure_and_its_diffusion(tmp_path):
    """With remix set, the comparison scene's exact-current continuum and the evolution
    scene's overlay are the remixing rule's (its current and diffusion), and their reports
    say which closure and what D."""
    q = 0.1
    comparison = scenes.loads(
        scenes.dumps(scenes.builtin("fig4_16")).replace("remix = 0.0", f"remix = {q}")
    )
    result = scenes.render(comparison, tmp_path, quick=True, seed=3, progress=False, dpi=40)
    height = comparison.sized(quick=True).height
    closures = result.numbers["closures"]
    automaton_entry, mean_field_entry = closures["automaton"], closures["mean_field"]
    assert automaton_entry["closure"] == "automaton"
    assert automaton_entry["height"] == height
    # shear band: the largest f is k/4
    expected = exact.remix_rule_diffusivity(0.5, 0.25, height, k=1.0, remix=q)
    assert automaton_entry["diffusion"] == pytest.approx(float(expected), rel=1e-3)
    assert mean_field_entry["diffusion"] == pytest.approx(q / height, rel=1e-3)
    assert any('closure "automaton"' in line for line in result.differences)
    # the exact current with its diffusion is closer to the automaton than the mean field
    assert automaton_entry["l1_mean_over_tau"] < mean_field_entry["l1_mean_over_tau"]

    evolution = scenes.loads(
        scenes.dumps(scenes.builtin("fig4_05")).replace("remix = 0.0", f"remix = {q}")
    )
    result = scenes.render(evolution, tmp_path, quick=True, seed=3, progress=False, dpi=40)
    entries = result.numbers["continuum"]
    assert entries
    assert all(e["closure"] == "automaton" and e["remix"] == q for e in entries)
    assert any("its own collective diffusion" in line for line in result.differences)
