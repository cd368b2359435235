"""Scenes: the model's validation, strict TOML loading, round trips, and the observables."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from kinsieve import compare, exact, scenes
from kinsieve.scenes import observe

BASE = """
name = "tiny"
title = "Tiny"
kind = "evolution"
profiles = ["simple"]
phi0 = [0.3, 0.5]
height = 20
columns = 64
"""


def test_builtin_scenes_cover_the_thesis_figures():
    names = set(scenes.BUILTIN)
    expected = {"fig4_05", "fig4_06", "fig4_07", "fig4_08", "fig4_09", "fig4_10", "fig4_11"}
    chutes = {
        "fig2_08",
        *(f"{name}_chute" for name in ("fig4_05", "fig4_06", "fig4_07", "fig4_08", "fig4_09")),
    }
    assert (
        expected | {"fig4_12", "fig4_14", "fig4_16"} | chutes | set(scenes.BEYOND_THESIS) == names
    )
    assert scenes.BEYOND_THESIS == ("remixing", "mixture")
    for name in scenes.BEYOND_THESIS:
        assert scenes.builtin(name).title.startswith("Beyond the thesis: ")
        assert not scenes.builtin(name).thesis
    assert [p for p, _ in scenes.builtin("fig4_10").panels] == ["simple", "bagnold"]
    assert scenes.builtin("fig4_14").k == 1.0
    with pytest.raises(ValueError, match="fig4_05"):
        scenes.builtin("fig9")


@pytest.mark.parametrize("name", sorted(scenes.BUILTIN))
def test_round_trip(name):
    scene = scenes.builtin(name)
    text = scenes.dumps(scene)
    assert scenes.loads(text) == scene
    assert scenes.loads(scenes.dumps(scene.sized(True))) == scene.sized(True)


def test_round_trip_of_every_optional_key(tmp_path):
    scene = scenes.Scene(
        name="all_keys",
        title='Quotes " and unicode φ ζ',
        kind="evolution",
        profiles=("linear",),
        phi0=(0.25,),
        tau_max=0.75,
        seed=2**63,
        slices_at=(0.25, 0.5),
        profiles_at=(0.1,),
        surfaces=True,
        show_frequency=True,
        quick=scenes.QuickTable(height=10, columns=8, cells=16),
    )
    path = tmp_path / "s.toml"
    path.write_text(scenes.dumps(scene), encoding="utf-8")
    assert scenes.load(path) == scene


def test_panels_are_the_grid_of_profiles_and_phi0_unless_paired():
    scene = scenes.loads(BASE)
    assert scene.panels == (("simple", 0.3), ("simple", 0.5))
    two = BASE.replace('["simple"]', '["simple", "bagnold"]')
    assert scenes.loads(two).panels == (
        ("simple", 0.3),
        ("simple", 0.5),
        ("bagnold", 0.3),
        ("bagnold", 0.5),
    )
    assert scenes.loads(two + 'combine = "pairs"\n').panels == (("simple", 0.3), ("bagnold", 0.5))
    three = two.replace("[0.3, 0.5]", "[0.1, 0.2, 0.3]")
    assert len(scenes.loads(three).panels) == 6
    with pytest.raises(scenes.SceneError, match=r"phi0: has 3 entries for 2 profiles"):
        scenes.loads(three + 'combine = "pairs"\n')
    with pytest.raises(scenes.SceneError, match=r"combine: must be one of 'grid', 'pairs'"):
        scenes.loads(BASE + 'combine = "zip"\n')


@pytest.mark.parametrize(
    ("edit", "pattern"),
    [
        (
            "colour = 'red'",
            r"colour: unknown key of kind 'evolution'; allowed keys: .*columns.*profiles",
        ),
        ("surfaces = 1", r"surfaces: must be True or False, got int 1"),
        ("[gates]\nheights = [0.5]", r"gates: not used by kind 'evolution'; allowed keys"),
        (
            "[quick]\nheigth = 10",
            r"quick\.heigth: unknown key; allowed keys: cells, columns, height",
        ),
        ("[quick]\nheight = 11", r"quick\.height: must be even"),
        ("records = 1", r"records: must be at least 2, got 1"),
        ("seed = -1", r"seed: must be at least 0, got -1"),
        ("k = 1.5", r"k: must lie in \(0, 1\]"),
        ("slices_at = [1.5]", r"slices_at\[0\]: must lie in \[0, 1\]"),
        ("tau_max = -1", r"tau_max: must be > 0, got -1\.0"),
    ],
)
def test_bad_keys_name_the_key_and_the_allowed_values(edit, pattern):
    with pytest.raises(scenes.SceneError, match=pattern):
        scenes.loads(BASE + edit + "\n", source="x.toml")


@pytest.mark.parametrize(
    ("old", "new", "pattern"),
    [
        (
            'profiles = ["simple"]',
            'profiles = ["bagnol"]',
            r"profiles\[0\]: must be one of .*'bagnold'.*'shear_band'; got 'bagnol'",
        ),
        (
            'kind = "evolution"',
            'kind = "movie"',
            r"kind: must be one of 'evolution', 'gates', 'continuum', 'comparison', "
            r"'remixing', 'mixture', 'chute'; got 'movie'",
        ),
        ("height = 20", "height = 21", r"height: must be even"),
        ("height = 20", 'height = "20"', r"height: must be an integer, got str '20'"),
        ("phi0 = [0.3, 0.5]", "phi0 = [0.3, 1.5]", r"phi0\[1\]: must lie in \[0, 1\]"),
        ("phi0 = [0.3, 0.5]", "phi0 = 0.3", r"phi0: must be a list"),
        ('name = "tiny"', 'name = "Tiny scene"', r"name: must be lower-case"),
        ('name = "tiny"', "", r"missing required key 'name'"),
        ("phi0 = [0.3, 0.5]", "", r"missing required key 'phi0'"),
    ],
)
def test_bad_values(old, new, pattern):
    with pytest.raises(scenes.SceneError, match=pattern):
        scenes.loads(BASE.replace(old, new))


def test_kind_specific_keys():
    gates = """
name = "g"
title = "g"
kind = "gates"
profiles = ["simple"]
[gates]
heights = [0.2, 0.8]
replicas = 2
"""
    scene = scenes.loads(gates)
    assert scene.gates.heights == (0.2, 0.8)
    with pytest.raises(scenes.SceneError, match=r"phi0: not used by kind 'gates'"):
        scenes.loads(gates.replace('kind = "gates"', 'kind = "gates"\nphi0 = [0.5]'))
    with pytest.raises(scenes.SceneError, match=r"gates\.replicas: must be at least 2, got 1"):
        scenes.loads(gates.replace("replicas = 2", "replicas = 1"))
    with pytest.raises(scenes.SceneError, match=r"gates\.heights\[1\]: must lie in \[0, 1\]"):
        scenes.loads(gates.replace("0.8]", "1.8]"))
    with pytest.raises(
        scenes.SceneError, match=r"missing required key 'gates' \(a \[gates\] table"
    ):
        scenes.loads(gates.split("[gates]")[0])
    cont = BASE.replace('kind = "evolution"', 'kind = "continuum"').replace(
        "height = 20\ncolumns = 64\n", ""
    )
    with pytest.raises(scenes.SceneError, match=r"missing required key 'continuum'"):
        scenes.loads(cont)
    with pytest.raises(
        scenes.SceneError,
        match=r"continuum\.closures\[0\]: must be one of "
        r"'mean_field', 'automaton'; got 'exact'",
    ):
        scenes.loads(cont + '[continuum]\nclosures = ["exact"]\n')
    with pytest.raises(scenes.SceneError, match=r"continuum\.scheme: must be one of 'godunov'"):
        scenes.loads(cont + '[continuum]\nscheme = "upwind"\n')
    with pytest.raises(scenes.SceneError, match=r"height: not used by kind 'continuum'"):
        scenes.loads(cont + "height = 20\n")


def test_invalid_toml_and_file_names_in_messages(tmp_path):
    with pytest.raises(scenes.SceneError, match=r"scene: not valid TOML"):
        scenes.loads("name = ")
    path = tmp_path / "broken.toml"
    path.write_text(BASE + "extra = 1\n", encoding="utf-8")
    with pytest.raises(scenes.SceneError, match=r"^broken\.toml: extra: unknown key"):
        scenes.load(path)


def test_scene_is_frozen_and_validated_in_python():
    scene = scenes.loads(BASE)
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.k = 0.1  # type: ignore[misc]
    with pytest.raises(scenes.SceneError, match=r"profiles: must be a list"):
        scenes.Scene(name="a", title="a", kind="evolution", profiles="simple", phi0=(0.5,))
    quick = scenes.builtin("fig4_06").sized(True)
    assert (quick.height, quick.columns) == (100, scenes.builtin("fig4_06").quick.columns)


def test_fronts_and_triple_point_on_the_closed_form():
    edges = np.linspace(0.0, 1.0, 401)
    tau = np.linspace(0.0, 1.5, 151)
    for phi0, closure in ((0.3, "mean_field"), (0.8, "automaton")):
        meeting, _ = exact.triple_point(phi0, closure=closure, k=0.5)
        phi = np.stack(
            [
                np.diff(exact.homogeneous_mass(edges, t, phi0, closure=closure, k=0.5)) * 400
                for t in tau
            ]
        )
        zeta = 0.5 * (edges[1:] + edges[:-1])
        bottom, top = compare.fronts(zeta, phi, phi0).T
        early = tau < meeting
        # both shocks move at constant speed and meet at (meeting, φ0); the level crossings
        # find each within the one cell whose average the shock splits
        np.testing.assert_allclose(bottom[early], phi0 * tau[early] / meeting, atol=1 / 400)
        np.testing.assert_allclose(top[early], 1 - (1 - phi0) * tau[early] / meeting, atol=1 / 400)
        assert observe.measured_triple_point(tau, phi, phi0) == pytest.approx(meeting, rel=1e-9)
        degree = observe.segregation_degree(phi)
        assert degree[0] == pytest.approx(0.0, abs=1e-12)
        assert degree[-1] == pytest.approx(1.0, abs=1e-9)


def test_pair_and_block_averages():
    phi = np.array([[1.0, 0.0, 0.5, 0.5, 0.2, 0.4]])
    pairs, zeta = observe.pair_average(phi)
    np.testing.assert_allclose(pairs, [[0.5, 0.5, 0.3]])
    np.testing.assert_allclose(zeta, [1 / 6, 0.5, 5 / 6])
    np.testing.assert_allclose(compare.block_average(phi, 3), [[0.5, 11 / 30]])
