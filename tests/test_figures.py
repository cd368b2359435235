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


@pytest.fixture(
    scope="module",
    params=[
        "fig4_05",
        "fig4_08",
        "fig4_10",
        "fig4_11",
        "fig4_12",
        "fig4_16",
        "remixing",
        "mixture",
    ],
)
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
    assert [ax.get_title() for ax in figure.axes].count("L1 distance") == 1
    labels = [t.get_text() for legend in figure.legends for t in legend.get_texts()]
    assert f"exact current, finite depth N = {height}" in labels
    assert arrays["continuum_automaton_finite_depth"].shape == arrays["automaton"].shape
    finite = closures["automaton_finite_depth"]["l1_mean_over_tau"]
    assert np.isfinite(finite)
    assert finite < closures["mean_field"]["l1_mean_over_tau"]


# -- what issue-free figures look like: legends off the data, a colour per curve, styles -----

from matplotlib.colors import to_rgba  # noqa: E402

from kinsieve import plotting, scenes  # noqa: E402
from kinsieve.scenes._layout import FINITE_DEPTH, THEORY_STYLE  # noqa: E402
from test_plotting import legend_overlaps  # noqa: E402


def _labelled_lines(ax):
    return [line for line in ax.get_lines() if not line.get_label().startswith("_")]


def test_no_legend_covers_data(drawn):
    _, figure, _, _ = drawn
    assert legend_overlaps(figure) == []


def test_no_theory_line_is_solid_or_haloed(drawn):
    _, figure, _, _ = drawn
    theory = {to_rgba(style["color"]) for style in THEORY_STYLE.values()}
    for ax in figure.axes:
        for line in ax.get_lines():
            if to_rgba(line.get_color()) in theory and line.get_marker() in ("None", "", None):
                assert line.get_linestyle() != "-", ax.get_title()
                assert not line.get_path_effects(), ax.get_title()


def test_legend_entries_are_unique(drawn):
    _, figure, _, _ = drawn
    legends = [ax.get_legend() for ax in figure.axes if ax.get_legend()] + list(figure.legends)
    for legend in legends:
        labels = [t.get_text() for t in legend.get_texts()]
        assert len(labels) == len(set(labels)), labels


def _render(scene, quick=True, style="screen"):
    figure, _arrays, numbers, differences = None, None, None, None
    with plotting.use_style(style):
        sized = scene.sized(quick)
        figure, _arrays, numbers, differences = scene_kind(sized.kind).render(
            RunContext(sized, 1, False)
        )
    return figure, numbers, differences


def test_fig4_10_profiles_are_distinct_states_off_the_spines_in_data_colours():
    figure, _, _ = _render(builtin("fig4_10"))
    profile_axes = [ax for ax in figure.axes if ax.get_title().endswith("φ(ζ) at fixed τ")]
    assert len(profile_axes) == 2
    theory = {to_rgba(style["color"]) for style in THEORY_STYLE.values()}
    for ax in profile_axes:
        lines = _labelled_lines(ax)
        assert len(lines) == 4
        colours = [to_rgba(line.get_color()) for line in lines]
        assert len(set(colours)) == 4
        assert not theory & set(colours)
        states = [np.asarray(line.get_xdata()) for line in lines]
        for a in range(4):
            for b in range(a + 1, 4):
                assert np.abs(states[a] - states[b]).max() > 0.1
        low, high = ax.get_xlim()
        assert low < 0.0
        assert high > 1.0
    plt.close(figure)


def test_a_twelve_curve_scene_has_twelve_colours_and_its_legend_off_the_data():
    scene = scenes.Scene(
        name="twelve",
        title="twelve",
        kind="evolution",
        profiles=("simple",),
        phi0=(0.3, 0.5, 0.8),
        profiles_at=(0.1, 0.3, 0.5, 0.7),
        height=20,
        columns=256,
    )
    figure, _, _ = _render(scene, quick=False)
    (ax,) = [ax for ax in figure.axes if ax.get_title() == "profiles"]
    colours = [to_rgba(line.get_color()) for line in _labelled_lines(ax)]
    assert len(colours) == 12
    assert len(set(colours)) == 12
    assert legend_overlaps(figure) == []
    plt.close(figure)


def test_frequency_panels_are_lettered_once_each_and_f_is_scaled_by_max_u_prime():
    scene = scenes.Scene(
        name="letters",
        title="letters",
        kind="evolution",
        profiles=("bagnold",),
        phi0=(0.3, 0.6),
        show_frequency=True,
        height=20,
        columns=256,
    )
    figure, _, _ = _render(scene, quick=False)
    letters = [ax.get_title().split(":")[0] for ax in figure.axes if ":" in ax.get_title()]
    assert letters == ["A", "B", "C", "D"]
    (b,) = [ax for ax in figure.axes if ax.get_title() == "B: frequency"]
    assert b.get_xlabel() == "f = k u′ / max u′"
    plt.close(figure)


def test_a_remixing_evolution_names_q_and_draws_the_remixing_continuum_only():
    scene = scenes.Scene(
        name="remixed",
        title="remixed",
        kind="evolution",
        profiles=("simple",),
        phi0=(0.5,),
        remix=0.3,
        height=20,
        columns=256,
    )
    figure, numbers, _ = _render(scene, quick=False)
    assert "q = 0.3" in figure.get_suptitle()
    # The q = 0 closed forms (mean field, finite depth) are no prediction with remixing: the
    # one theory line is the bottom shock of the remixing rule's own continuum.
    remix_free = {to_rgba(THEORY_STYLE[name]["color"]) for name in ("mean_field", FINITE_DEPTH)}
    drawn = [
        line
        for ax in figure.axes
        for line in ax.get_lines()
        if to_rgba(line.get_color()) == to_rgba(THEORY_STYLE["automaton"]["color"])
    ]
    assert drawn
    for ax in figure.axes:
        assert not any(to_rgba(line.get_color()) in remix_free for line in ax.get_lines())
    assert numbers["panels"][0]["remix"] == 0.3
    assert "triple_point_tau" not in numbers["panels"][0]
    (entry,) = numbers["continuum"]
    assert entry["closure"] == "automaton"
    assert entry["remix"] == 0.3
    assert entry["diffusion"] > entry["diffusion_mean_field"]
    plt.close(figure)


@pytest.mark.parametrize("drawn", ["fig4_12"], indirect=True)
def test_fig4_12_mirror_test_is_in_standard_errors_with_one_gate_axis(drawn):
    name, figure, _arrays, numbers = drawn
    assert name == "fig4_12"
    for ax in figure.axes:
        assert "gate height" not in ax.get_xlabel()
        assert "distance" not in ax.get_xlabel()
    (mirror,) = [ax for ax in figure.axes if ax.get_title().startswith("mirror test")]
    assert mirror.get_xlabel().endswith("/ SE")
    bagnold = numbers["profiles"]["bagnold"]["mirror"]
    (line,) = [line for line in mirror.get_lines() if line.get_label() == "Bagnold"]
    np.testing.assert_allclose(
        line.get_xdata(), [row["difference_in_se"] for row in bagnold], rtol=1e-12
    )
    np.testing.assert_allclose(line.get_ydata(), [row["distance"] for row in bagnold])
    # the symmetric shears' ties are drawn on the linear part of the axis, where they show
    assert mirror.get_xscale() == "symlog"


@pytest.mark.parametrize("drawn", ["fig4_12"], indirect=True)
def test_fig4_12_draws_the_finite_depth_prediction(drawn):
    name, figure, arrays, numbers = drawn
    assert name == "fig4_12"
    (times,) = [ax for ax in figure.axes if ax.get_title().endswith("gate times")]
    labels = [line.get_label() for line in times.get_lines()]
    assert "large, exact current, finite depth" in labels
    assert "small, exact current, finite depth" in labels
    finite = arrays["bagnold/large/continuum_automaton_finite_depth"]
    assert np.isfinite(finite).all()
    assert "finite_depth_gap" in numbers


@pytest.mark.parametrize("name", ["fig4_05", "fig4_10", "fig4_16", "remixing", "mixture"])
def test_journal_figures_fit_a_column_with_text_of_7_pt_or_more(name, tmp_path):
    scene = builtin(name)
    result = scenes.render(scene, tmp_path, quick=True, progress=False, style="journal")
    assert {f.suffix for f in result.figures} == {".png", ".pdf"}
    figure, _, _ = _render(scene, style="journal")
    journal = plotting.figure_style("journal")
    assert figure.get_figwidth() <= journal.widths[1] + 1e-9
    figure.canvas.draw()
    sizes = [
        text.get_fontsize()
        for text in figure.findobj(matplotlib.text.Text)
        if text.get_visible() and text.get_text().strip()
    ]
    assert sizes
    assert min(sizes) >= journal.min_text_pt
    plt.close(figure)


def test_a_two_column_comparison_keeps_its_whole_subtitle_on_the_figure():
    from kinsieve.scenes.model import ContinuumTable

    scene = scenes.Scene(
        name="two_columns",
        title="Automaton against the remixing continuum under a shear band, φ0 = 50%",
        kind="comparison",
        profiles=("shear_band",),
        phi0=(0.5,),
        k=1.0,
        remix=0.2,
        height=20,
        columns=256,
        continuum=ContinuumTable(cells=40, closures=("mean_field",)),
    )
    figure, _, _ = _render(scene, quick=False)
    assert len([ax for ax in figure.axes if ax.get_title() == "L1 distance"]) == 1
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    title = figure._suptitle
    assert "(None)" not in title.get_text()
    box, page = title.get_window_extent(renderer), figure.bbox
    assert box.x0 >= page.x0
    assert box.x1 <= page.x1
    plt.close(figure)


def test_the_journal_style_option_writes_a_pdf_beside_a_double_column_png(tmp_path, capsys):
    from PIL import Image

    from kinsieve import _io, cli

    out = tmp_path / "out"
    args = ["figures", "--only", "fig4_05", "--quick", "--no-progress", "--out", str(out)]
    assert cli.main([*args, "--style", "journal"]) == 0
    assert (out / "fig4_05.pdf").read_bytes().startswith(b"%PDF")
    with Image.open(out / "fig4_05.png") as image:
        width = image.size[0]
        assert image.mode in ("RGB", "RGBA")
    assert width / _io.DEFAULT_DPI == pytest.approx(plotting.figure_style("journal").widths[1])
    capsys.readouterr()
    with pytest.raises(SystemExit):
        cli.main([*args, "--style", "poster"])
    assert "invalid choice: 'poster'" in capsys.readouterr().err
