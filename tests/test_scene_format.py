"""The scene format: one key registry behind the loader, the reference and the template."""

from __future__ import annotations

import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from kinsieve import cli, gates, scenes
from kinsieve.scenes import gate_race, kinds, loading, model

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples" / "scenes").glob("*.toml"))
DOCS_CONF = ROOT / "docs" / "conf.py"

GATES = """
name = "g"
title = "g"
kind = "gates"
profiles = ["simple"]
height = 20
columns = 64
[gates]
heights = [0.5]
replicas = 8
"""


def _docs_conf():
    """The documentation's configuration module, which generates the scene key page."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("kinsieve_docs_conf", DOCS_CONF)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_docs_list_exactly_the_registry_keys():
    text = scenes.reference()
    # the documentation's key page is generated from the reference at build time
    assert _docs_conf().scene_keys_page().endswith(text)
    # and, read back from the tables, the keys are those the loader accepts, kind by kind
    sections = re.split(r"^### ", text, flags=re.M)[1:]
    documented = {
        head.splitlines()[0]: re.findall(r"^\| `(\w+)` \|", head, flags=re.M) for head in sections
    }
    for kind in model.KINDS:
        assert documented[f'kind = "{kind}"'] == list(loading.KIND_KEYS[kind])
    for table, spec in (
        ("gates", scenes.GatesTable),
        ("continuum", scenes.ContinuumTable),
        ("quick", scenes.QuickTable),
    ):
        assert documented[f"[{table}]"] == [f.name for f in model.scene_keys(spec)]


def test_every_registry_key_has_a_meaning_and_a_type():
    for spec in (scenes.Scene, scenes.GatesTable, scenes.ContinuumTable, scenes.QuickTable):
        for entry in model.scene_keys(spec):
            assert entry.metadata["doc"].strip(), entry.name
            assert entry.metadata["type"].strip(), entry.name
    names = {f.name for f in model.scene_keys(scenes.Scene)}
    for kind in kinds.REGISTRY.values():
        # a kind accepts only keys that exist, and requires only keys it accepts
        assert set(kind.keys) <= names, kind.name
        assert set(kind.required) <= set(kind.keys), kind.name


@pytest.mark.parametrize("kind", model.KINDS)
def test_template_of_every_kind_loads_back_and_lists_every_key(kind, capsys):
    assert cli.main(["scene", "template", kind]) == 0
    text = capsys.readouterr().out
    assert text == scenes.template(kind)
    scene = scenes.loads(text, source=f"{kind}.toml")
    assert scene.kind == kind
    for key in loading.KIND_KEYS[kind]:
        assert re.search(rf"^(# )?(\[{key}\]|{key} =)", text, flags=re.M), key
    with pytest.raises(ValueError, match="kind must be one of"):
        scenes.template("movie")


def test_scene_reference_command_prints_the_reference(capsys):
    assert cli.main(["scene", "reference"]) == 0
    assert capsys.readouterr().out == scenes.reference()


def test_examples_cover_every_kind():
    kinds = {scenes.load(path).kind for path in EXAMPLES}
    assert kinds == set(model.KINDS)


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_every_example_scene_loads_and_runs(path, tmp_path):
    scene = scenes.load(path)
    result = scenes.render(scene, tmp_path, quick=True, seed=3, progress=False, dpi=40)
    assert result.png.stat().st_size > 0
    assert result.npz.exists()
    assert result.json.exists()


def test_missing_and_unknown_keys_are_reported_at_once():
    text = 'kind = "evolution"\nphi0 = [0.5]\ncolour = 1\nsize = 2\n[quick]\nheigth = 4\n'
    with pytest.raises(scenes.SceneError) as info:
        scenes.loads(text, source="x.toml")
    message = str(info.value)
    assert message.startswith("x.toml: missing required keys 'name', 'title', 'profiles'")
    for part in ("colour: unknown key", "size: unknown key", "quick.heigth: unknown key"):
        assert part in message
    assert "\n" not in message


def test_unknown_kind_still_reports_the_other_keys():
    with pytest.raises(scenes.SceneError) as info:
        scenes.loads('kind = "movie"\nname = "a"\ncolour = 1\n')
    message = str(info.value)
    assert "kind: must be one of" in message
    assert "missing required keys 'title', 'profiles'" in message
    assert "colour: unknown key" in message


def test_fewer_columns_than_replicas_is_an_error():
    assert scenes.loads(GATES).gates.replicas == 8
    with pytest.raises(scenes.SceneError, match=r"columns: must be at least gates\.replicas = 8"):
        scenes.loads(GATES.replace("columns = 64", "columns = 5"))
    quick = GATES + "[quick]\ncolumns = 4\n"
    with pytest.raises(
        scenes.SceneError, match=r"quick\.columns: must be at least gates\.replicas = 8"
    ):
        scenes.loads(quick)


def test_comparison_draws_one_panel_and_needs_two_row_pairs():
    text = scenes.template("comparison")
    with pytest.raises(scenes.SceneError, match=r"height: kind 'comparison' averages row pairs"):
        scenes.loads(text.replace("height = 200", "height = 2"))
    with pytest.raises(scenes.SceneError, match=r"quick\.height: kind 'comparison'"):
        scenes.loads(text.replace("height = 100", "height = 2"))
    with pytest.raises(scenes.SceneError, match=r"phi0: kind 'comparison' draws one profile"):
        scenes.loads(text.replace("phi0 = [0.5]", "phi0 = [0.3, 0.5]"))


def test_over_long_name_is_an_error():
    text = scenes.template("continuum")
    scenes.loads(text.replace("my_scene", "a" * model.MAX_NAME_LENGTH))
    with pytest.raises(scenes.SceneError, match=r"name: must be at most 80 characters"):
        scenes.loads(text.replace("my_scene", "a" * (model.MAX_NAME_LENGTH + 1)))


@pytest.mark.parametrize("k", ["1e-300", "5e-324"])
def test_tiny_k_says_the_run_would_be_too_long(k):
    text = scenes.template("evolution").replace("k = 0.5", f"k = {k}")
    with pytest.raises(scenes.SceneError, match=r"k: k = .* makes a run of .* steps"):
        scenes.loads(text)


@pytest.mark.parametrize("kind", ['["evolution"]', "{ a = 1 }", "1"])
def test_kind_that_is_not_a_string_is_a_scene_error(kind):
    text = scenes.template("evolution").replace('kind = "evolution"', f"kind = {kind}")
    with pytest.raises(scenes.SceneError, match=r"kind: must be one of"):
        scenes.loads(text)


@pytest.mark.parametrize(
    "content", [bytes(range(256)), "name = 'é'".encode("latin-1"), b"\x00\x01\x02"]
)
def test_binary_or_non_utf8_file_is_a_scene_error_naming_the_file(content, tmp_path):
    path = tmp_path / "odd.toml"
    path.write_bytes(content)
    with pytest.raises(scenes.SceneError, match=r"^odd\.toml: "):
        scenes.load(path)


@pytest.mark.parametrize(("table", "cells"), [("", None), ("cells = 64\n", 64)])
def test_gate_race_converges_the_continuum_grid_unless_cells_are_set(monkeypatch, table, cells):
    scene = scenes.loads(GATES + "[continuum]\n" + table)
    seen = {}

    def record(gates_at, **kwargs):
        seen.update(kwargs)
        return SimpleNamespace(tau=np.zeros(len(gates_at)))

    monkeypatch.setattr(gates, "gate_times", record)
    context = SimpleNamespace(scene=scene, progress=False)
    gate_race._continuum_curves(context, "simple", "large", "automaton")
    assert seen["method"] == "continuum"
    assert seen["cells"] == cells  # None: gate_times converges the grid itself
    # quick runs fix the grid at the quick size, at most the scene's (or the map default)
    expected = min(model.MAP_CELLS if cells is None else cells, scene.quick.cells)
    assert scene.sized(True).continuum.cells == expected
