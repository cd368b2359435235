"""The chute scene kind: its keys are checked as kinsieve.ChuteSpec checks them, and its
figure's numbers are the chute's."""

import pytest

from kinsieve.scenes import model, render

_BASE = dict(name="c", title="c", kind="chute", phi0=(0.3,), length=1.0, height=20, columns=64)


@pytest.mark.parametrize(
    ("fields", "key"),
    [
        (dict(profiles=("basal_slip",), law="constant"), "slip"),
        (dict(profiles=("simple",), law="shear", sr=2.0), "sr"),
        (dict(profiles=("basal_slip",), slip=0.0, k=0.8), "k"),
        (dict(profiles=("spiral",)), "profiles[0]"),
    ],
)
def test_a_chute_scene_names_the_key_at_fault(fields, key):
    with pytest.raises(model.SceneError, match=rf"{re_key(key)}: "):
        model.Scene(**_BASE, **fields)


def re_key(key):
    return key.replace("[", r"\[").replace("]", r"\]")


def test_a_chute_scene_needs_a_length_and_takes_no_tau_max():
    with pytest.raises(model.SceneError, match="length"):
        model.Scene(**{**_BASE, "length": None}, profiles=("simple",))
    with pytest.raises(model.SceneError, match="tau_max"):
        model.Scene(**_BASE, profiles=("simple",), tau_max=1.0)


def test_a_chute_figure_reports_the_chutes_numbers(tmp_path):
    # 4 replicas of 256 columns: the shock lines' noise well inside 2 rows at N = 20
    scene = model.Scene(
        **{**_BASE, "columns": 1024},
        profiles=("plug", "bagnold"),
        law="constant",
        continuum=model.ContinuumTable(cells=40, closures=("automaton",)),
    )
    rendered = render(scene, tmp_path)
    for panel in rendered.numbers["panels"]:
        assert panel["flux_exact"] is True
        assert panel["shock_rows_off"] <= 2.0
    assert rendered.png.exists()
