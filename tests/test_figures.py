"""What the thesis figures show: display names, one τ range, a centred difference scale."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.collections import QuadMesh

from kinsieve import profiles
from kinsieve.scenes._context import RunContext
from kinsieve.scenes.builtin import builtin
from kinsieve.scenes.render import _RENDERERS


def _draw(name: str):
    scene = builtin(name).sized(True)
    figure, arrays, _, _ = _RENDERERS[scene.kind](RunContext(scene, 1, False))
    return figure, arrays


@pytest.fixture(scope="module", params=["fig4_10", "fig4_12", "fig4_16"])
def drawn(request):
    figure, arrays = _draw(request.param)
    yield request.param, figure, arrays
    plt.close(figure)


def _texts(figure) -> list[str]:
    out = [figure.get_suptitle()]
    for ax in figure.axes:
        out.append(ax.get_title())
        legend = ax.get_legend()
        out += [t.get_text() for t in legend.get_texts()] if legend else []
    for legend in figure.legends:
        out += [t.get_text() for t in legend.get_texts()]
    return out


def test_every_profile_has_a_display_name():
    assert set(profiles.DISPLAY_NAMES) == set(profiles.PROFILE_NAMES)
    assert profiles.display_name("shear_band") == "shear band"
    assert profiles.display_name("bagnold") == "Bagnold"


def test_titles_and_legends_use_display_names(drawn):
    _, figure, _ = drawn
    for text in _texts(figure):
        for identifier in ("shear_band", "mean_field", "bagnold", "_flipped"):
            assert identifier not in text, text


def test_no_three_d_axes_and_one_tau_range_side_by_side(drawn):
    name, figure, _ = drawn
    assert all(ax.name == "rectilinear" for ax in figure.axes)
    maps = [
        ax
        for ax in figure.axes
        if ax.get_label() != "<colorbar>" and any(isinstance(c, QuadMesh) for c in ax.collections)
    ]
    if name == "fig4_10":
        assert len(maps) == 2
        assert maps[0].get_xlim() == maps[1].get_xlim()


def test_fig4_16_draws_the_automaton_once_and_centres_the_difference():
    figure, arrays = _draw("fig4_16")
    titles = [ax.get_title() for ax in figure.axes]
    assert titles.count("automaton") == 1
    diffs = [ax for ax in figure.axes if ax.get_title().startswith("automaton − continuum")]
    assert len(diffs) == 2
    for ax in diffs:
        (mesh,) = [c for c in ax.collections if isinstance(c, QuadMesh)]
        assert mesh.norm.vmin == -mesh.norm.vmax
        assert mesh.norm.vmax >= np.abs(arrays["difference_automaton"]).max()
        assert mesh.get_cmap().name == "RdBu_r"
    plt.close(figure)
