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
from kinsieve.scenes.kinds import scene_kind
from kinsieve.velocity import VELOCITY_NAMES


def _draw(name: str):
    scene = builtin(name).sized(True)
    figure, arrays, numbers, _ = scene_kind(scene.kind).render(RunContext(scene, 1, False))
    return figure, arrays, numbers


@pytest.fixture(scope="module", params=["fig4_10", "fig4_12", "fig4_16", "mixture"])
def drawn(request):
    figure, arrays, numbers = _draw(request.param)
    yield request.param, figure, arrays, numbers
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


def test_every_profile_and_velocity_has_a_display_name():
    assert set(profiles.DISPLAY_NAMES) == set(profiles.PROFILE_NAMES) | set(VELOCITY_NAMES)
    assert profiles.display_name("shear_band") == "shear band"
    assert profiles.display_name("bagnold") == "Bagnold"


def test_titles_and_legends_use_display_names(drawn):
    _, figure, _, _ = drawn
    for text in _texts(figure):
        for identifier in ("shear_band", "mean_field", "bagnold", "_flipped", "_finite_depth"):
            assert identifier not in text, text


def test_no_three_d_axes_and_one_tau_range_side_by_side(drawn):
    name, figure, _, _ = drawn
    assert all(ax.name == "rectilinear" for ax in figure.axes)
    maps = [
        ax
        for ax in figure.axes
        if ax.get_label() != "<colorbar>" and any(isinstance(c, QuadMesh) for c in ax.collections)
    ]
    if name == "fig4_10":
        assert len(maps) == 2
        assert maps[0].get_xlim() == maps[1].get_xlim()


@pytest.fixture(scope="module")
def fig4_16():
    figure, arrays, numbers = _draw("fig4_16")
    yield figure, arrays, numbers
    plt.close(figure)


def test_fig4_16_draws_the_automaton_once_and_centres_the_difference(fig4_16):
    figure, arrays, _ = fig4_16
    titles = [ax.get_title() for ax in figure.axes]
    assert titles.count("automaton") == 1
    diffs = [ax for ax in figure.axes if ax.get_title().startswith("automaton − continuum")]
    assert len(diffs) == 3
    largest = max(np.abs(v).max() for k, v in arrays.items() if k.startswith("difference_"))
    for ax in diffs:
        (mesh,) = [c for c in ax.collections if isinstance(c, QuadMesh)]
        assert mesh.norm.vmin == -mesh.norm.vmax
        assert mesh.norm.vmax >= largest
        assert mesh.get_cmap().name == "RdBu_r"


def test_fig4_16_sets_the_finite_depth_continuum_beside_the_limits(fig4_16):
    figure, arrays, numbers = fig4_16
    closures = numbers["closures"]
    assert list(closures) == ["automaton", "automaton_finite_depth", "mean_field"]
    height = builtin("fig4_16").sized(True).height
    assert any(ax.get_title().endswith(f"finite depth N = {height}") for ax in figure.axes)
    (l1_ax,) = [ax for ax in figure.axes if ax.get_title() == "L1 distance"]
    labels = [t.get_text() for t in l1_ax.get_legend().get_texts()]
    assert f"exact current, finite depth N = {height}" in labels
    assert arrays["continuum_automaton_finite_depth"].shape == arrays["automaton"].shape
    finite = closures["automaton_finite_depth"]["l1_mean_over_tau"]
    assert np.isfinite(finite)
    assert finite < closures["mean_field"]["l1_mean_over_tau"]
