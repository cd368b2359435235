"""The registry of scene kinds: one entry per kind, read by the loader, the checks, the
renderer, the report, the template and the reference."""

from __future__ import annotations

import re
from dataclasses import fields, replace

import pytest

from kinsieve import scenes
from kinsieve.scenes import kinds, loading, model

KINDS = list(kinds.REGISTRY)


def test_the_registry_is_the_list_of_kinds():
    assert kinds.KINDS == model.KINDS == scenes.KINDS == tuple(kinds.REGISTRY)
    for name, kind in kinds.REGISTRY.items():
        assert kind.name == name
        assert kinds.scene_kind(name) is kind
    with pytest.raises(ValueError, match=r"kind must be one of 'evolution', .*; got 'movie'"):
        kinds.scene_kind("movie")


@pytest.mark.parametrize("name", KINDS)
def test_every_kind_round_trips_through_template_load_and_dump(name):
    kind = kinds.REGISTRY[name]
    scene = scenes.loads(scenes.template(name), source=f"{name}.toml")
    assert scene.kind == name
    # the file written back holds only keys the kind accepts, and loads to the same scene
    assert set(loading.to_dict(scene)) <= set(kind.keys)
    assert scenes.loads(scenes.dumps(scene)) == scene
    # every required key is in the template with a value, not commented out
    text = scenes.template(name)
    for key in kind.required:
        assert re.search(rf"^(\[{key}\]|{key} =)", text, flags=re.M), key


@pytest.mark.parametrize("name", KINDS)
def test_the_reference_lists_each_kind_s_keys_in_field_order(name):
    kind = kinds.REGISTRY[name]
    section = scenes.reference().split(f'### kind = "{name}"\n')[1].split("###")[0]
    listed = re.findall(r"^\| `(\w+)` \| [^|]+ \| ([^|]+) \|", section, flags=re.M)
    in_field_order = [f.name for f in fields(scenes.Scene) if f.name in kind.keys]
    assert [key for key, _ in listed] == in_field_order
    assert {key for key, default in listed if default.strip() == "required"} == set(kind.required)


@pytest.mark.parametrize("name", KINDS)
def test_an_unknown_key_names_the_kind_and_the_key(name):
    with pytest.raises(scenes.SceneError) as info:
        scenes.loads("colour = 1\n" + scenes.template(name), source="x.toml")
    assert f"x.toml: colour: unknown key of kind {name!r}; allowed keys: " in str(info.value)


@pytest.mark.parametrize("name", KINDS)
def test_a_key_of_another_kind_names_the_kind_in_files_and_in_python(name):
    kind = kinds.REGISTRY[name]
    scene = scenes.loads(scenes.template(name))
    # one non-default value for each key some kind accepts and this one does not
    foreign = {
        "phi0": (0.5,),
        "combine": "pairs",
        "height": 100,
        "columns": 1000,
        "surfaces": True,
        "slices_at": (0.5,),
        "profiles_at": (0.5,),
        "show_frequency": True,
        "gates": scenes.GatesTable(),
        "continuum": scenes.ContinuumTable(),
    }
    others = [key for key in foreign if key not in kind.keys]
    assert others, name  # every kind leaves out some key of another
    for key in others:
        with pytest.raises(scenes.SceneError, match=rf"^{key}: not used by kind {name!r}"):
            replace(scene, **{key: foreign[key]})


@pytest.mark.parametrize("name", [k.name for k in kinds.REGISTRY.values() if k.required])
def test_a_scene_without_a_required_table_or_list_says_what_the_kind_needs(name):
    kind = kinds.REGISTRY[name]
    scene = scenes.loads(scenes.template(name))
    for key in (k for k in kind.required if k in ("phi0", "gates", "continuum")):
        empty = () if key == "phi0" else None
        needs = "a value" if key == "phi0" else rf"a \[{key}\] table"
        with pytest.raises(scenes.SceneError, match=rf"^{key}: kind {name!r} needs {needs}"):
            replace(scene, **{key: empty})


def test_quick_sizes_shrink_the_automaton_only_for_kinds_that_run_it():
    for name, kind in kinds.REGISTRY.items():
        scene = scenes.loads(scenes.template(name))
        quick = scene.sized(True)
        if kind.runs_automaton:
            assert (quick.height, quick.columns) == (scene.quick.height, scene.quick.columns)
        else:
            assert (quick.height, quick.columns) == (scene.height, scene.columns)


def test_the_kind_key_s_meaning_lists_every_kind_and_what_it_shows():
    meaning = next(f for f in fields(scenes.Scene) if f.name == "kind").metadata["doc"]
    for kind in kinds.REGISTRY.values():
        assert f"{kind.name!r} ({kind.shows})" in meaning
