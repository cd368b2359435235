"""Figures draw the data as they are: one cell per record and row, on a fixed [0, 1] scale."""

import inspect

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.collections import QuadMesh
from matplotlib.colors import BoundaryNorm
from matplotlib.figure import Figure

import kinsieve as ks
from kinsieve import plotting


@pytest.fixture
def axes():
    figure, ax = plt.subplots()
    yield ax
    plt.close(figure)


def _mesh(ax) -> QuadMesh:
    meshes = [c for c in ax.collections if isinstance(c, QuadMesh)]
    assert len(meshes) == 1
    return meshes[0]


def test_the_drawn_array_is_the_data(axes):
    rng = np.random.default_rng(3)
    tau, zeta = np.linspace(0.0, 1.5, 7), (np.arange(5) + 0.5) / 5
    phi = rng.random((7, 5))
    plotting.phi_map(tau, zeta, phi, ax=axes, colorbar=False)
    drawn = np.asarray(_mesh(axes).get_array())
    assert drawn.shape == (5, 7)
    np.testing.assert_array_equal(drawn, phi.T)
    assert axes.get_xlim() == (0.0, 1.5)
    assert axes.get_ylim() == (0.0, 1.0)


def test_zero_and_a_tiny_fraction_differ_only_through_the_continuous_norm(axes):
    # φ = 0 above the top shock and φ = 1e-26 from round-off, and φ0 = 0.8 next to a value a
    # hair away: contour levels split these; a continuous norm gives them one colour.
    tau, zeta = np.array([0.0, 1.0]), np.array([0.25, 0.75])
    phi = np.array([[0.0, 0.8], [1e-26, 0.8 + 1e-9]])
    plotting.phi_map(tau, zeta, phi, ax=axes, colorbar=False)
    mesh = _mesh(axes)
    assert not isinstance(mesh.norm, BoundaryNorm)
    assert (mesh.norm.vmin, mesh.norm.vmax) == (0.0, 1.0)
    colours = mesh.to_rgba(mesh.get_array())
    np.testing.assert_array_equal(colours[0, 0], colours[0, 1])  # φ = 0 and 1e-26
    np.testing.assert_array_equal(colours[1, 0], colours[1, 1])  # φ0 = 0.8 and 0.8 + 1e-9
    assert not np.array_equal(colours[0, 0], colours[1, 0])
    # the scale is the data's, not the panel's: a panel without φ = 1 keeps the [0, 1] norm
    assert mesh.norm(0.5) == 0.5


def test_the_old_name_still_works(axes):
    assert plotting.phi_contour is plotting.phi_map
    ax = plotting.phi_contour(np.array([0.0, 1.0]), np.array([0.5]), np.ones((2, 1)), ax=axes)
    assert ax is axes


def test_a_signed_difference_is_centred_on_zero(axes):
    diff = np.array([[-0.02, 0.05], [0.01, 0.0]])
    norm = plotting.difference_norm(diff)
    assert (norm.vmin, norm.vmax) == (-0.05, 0.05)
    assert norm(0.0) == 0.5


def test_shape_mismatch_is_a_value_error(axes):
    with pytest.raises(ValueError, match="shape"):
        plotting.phi_map(np.arange(3.0), np.arange(2.0), np.zeros((2, 3)), ax=axes)


def _results():
    run = ks.simulate(ks.RunSpec(height=10, columns=64, steps=20, seed=1))
    yield "Run", run
    yield "Comparison", ks.compare.compare(run, ks.compare.continuum_for(run))
    yield "Solution", ks.continuum.solve(cells=20, tau=[0.0, 0.1])
    mixture = ks.continuum.solve(cells=20, tau=[0.0, 0.1], fractions=(0.3, 0.3, 0.4))
    yield "Solution (mixture)", mixture
    yield "GateResult", ks.gate_times([0.3, 0.6], height=10, columns=64, seed=1)


@pytest.mark.parametrize(("name", "result"), list(_results()), ids=lambda v: str(v)[:16])
def test_every_result_plots_on_the_axes_given_first(name, result, axes):
    # one leading signature for every result: plot(ax=None, ...), so plot(ax) works everywhere
    assert result.plot(axes) is axes, name


@pytest.mark.parametrize(("name", "result"), list(_results()), ids=lambda v: str(v)[:16])
def test_every_result_plot_takes_ax_first_and_none_by_default(name, result):
    parameters = list(inspect.signature(type(result).plot).parameters.values())
    assert parameters[1].name == "ax", name
    assert parameters[1].kind is inspect.Parameter.POSITIONAL_OR_KEYWORD, name
    assert parameters[1].default is None, name


@pytest.mark.parametrize(("name", "result"), list(_results()), ids=lambda v: str(v)[:16])
def test_every_result_plots_on_a_new_figure_without_ax(name, result):
    # one panel returns its Axes; a result of several panels (Comparison) returns their Figure
    drawn = result.plot(ax=None)
    figure = drawn if isinstance(drawn, Figure) else drawn.figure
    try:
        assert figure.axes, name
        if not isinstance(drawn, Figure):
            assert drawn in figure.axes, name
    finally:
        plt.close(figure)


@pytest.mark.parametrize("panel", ks.compare.PANELS)
def test_a_comparison_draws_any_one_of_its_panels_on_the_axes_given(panel, axes):
    run = ks.simulate(ks.RunSpec(height=10, columns=64, steps=20, seed=1))
    comparison = ks.compare.compare(run, ks.compare.continuum_for(run))
    assert comparison.plot(axes, panel=panel) is axes
    titles = {"difference": "automaton − continuum"}
    assert axes.get_title() == titles.get(panel, panel)


def test_a_comparison_on_one_axes_shows_the_difference_and_refuses_fig_or_unknown_panels(axes):
    run = ks.simulate(ks.RunSpec(height=10, columns=64, steps=20, seed=1))
    comparison = ks.compare.compare(run, ks.compare.continuum_for(run))
    comparison.plot(axes)
    assert axes.get_title() == "automaton − continuum"
    with pytest.raises(ValueError, match="panel must be one of automaton, continuum"):
        comparison.plot(axes, panel="map")
    with pytest.raises(ValueError, match="fig= is for the four panels"):
        comparison.plot(axes, fig=axes.figure)
    figure = plt.figure()
    try:
        assert comparison.plot(fig=figure) is figure
        assert len([ax for ax in figure.axes if ax.get_title()]) == 4
    finally:
        plt.close(figure)


# -- styles, palette, legends --------------------------------------------------------------


def test_the_journal_preset_takes_a_column_and_letters_at_7_pt_or_more():
    journal = plotting.figure_style("journal")
    single, double = journal.widths
    assert (single, double) == pytest.approx((3.5, 7.2))
    assert {"png", "pdf"} <= set(journal.formats)
    with plotting.use_style("journal"):
        assert plotting.figure_size([1.0], 1, 3.6)[0] == single
        assert plotting.figure_size([1.0, 1.0, 1.0], 2, 3.6)[0] == double
        rc = matplotlib.rcParams
        for key in ("font.size", "xtick.labelsize", "ytick.labelsize", "legend.fontsize"):
            assert rc[key] >= journal.min_text_pt, key
    # the screen default is back, as it was
    assert plotting.current_style().name == plotting.DEFAULT_STYLE
    assert plotting.figure_size([1.0, 1.0], 1, 3.6) == (2 * plotting.SCREEN_PANEL_WIDTH + 1.0, 4.2)


def test_an_unknown_style_names_the_parameter():
    with pytest.raises(ks.ParameterError, match="style must be one of 'screen', 'journal'"):
        plotting.figure_style("poster")


@pytest.mark.parametrize("n", [1, 2, 6, 7, 12, 30])
def test_every_curve_gets_its_own_colour_and_none_is_a_theory_colour(n):
    from matplotlib.colors import to_rgba

    from kinsieve.scenes._layout import THEORY_STYLE

    colours = [to_rgba(c) for c in plotting.curve_colours(n)]
    assert len(colours) == n
    assert len(set(colours)) == n
    theory = {to_rgba(style["color"]) for style in THEORY_STYLE.values()}
    assert not theory & set(colours)


def _data_boxes(figure, renderer):
    """Window extents of every line and collection of the figure's panels, clipped to them."""
    boxes = []
    for ax in figure.axes:
        if ax.get_label() == "<colorbar>":
            continue
        frame = ax.get_window_extent(renderer)
        for artist in [*ax.get_lines(), *ax.collections]:
            box = artist.get_window_extent(renderer)
            clipped = box.intersection(box, frame) if artist.get_clip_on() else box
            if clipped is not None and clipped.width > 0 and clipped.height > 0:
                boxes.append(clipped)
    return boxes


def legend_overlaps(figure) -> list[str]:
    """Labels of the legends whose frame covers a data artist of any panel."""
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    data = _data_boxes(figure, renderer)
    legends = [ax.get_legend() for ax in figure.axes if ax.get_legend()] + list(figure.legends)
    bad = []
    for legend in legends:
        frame = legend.get_window_extent(renderer)
        if any(frame.overlaps(box) for box in data):
            bad.append(legend.get_texts()[0].get_text())
    return bad


@pytest.mark.parametrize("where", ["right", "below"])
def test_a_legend_outside_covers_no_data(where):
    figure, ax = plt.subplots(figsize=(4, 3), layout="constrained")
    zeta = np.linspace(0, 1, 50)
    for i in range(5):
        ax.plot(np.linspace(0, 1, 50) ** (i + 1), zeta, label=f"curve {i}")
    plotting.legend_outside(ax, where=where)
    assert legend_overlaps(figure) == []
    plt.close(figure)
    # the check can fail: a legend in the middle of the curves is caught
    figure, ax = plt.subplots(figsize=(4, 3))
    ax.plot(zeta, zeta, label="diagonal")
    ax.legend(loc="center")
    assert legend_overlaps(figure) == ["diagonal"]
    plt.close(figure)


def test_png_figures_are_written_in_full_colour(tmp_path):
    from PIL import Image

    from kinsieve._io import save_figure

    figure, ax = plt.subplots(figsize=(3, 3))
    ramp = np.linspace(-1, 1, 300)[None, :] * np.linspace(-1, 1, 300)[:, None]
    ax.imshow(ramp, cmap=plotting.DIFF_CMAP)
    path = save_figure(figure, tmp_path / "ramp.png")
    plt.close(figure)
    with Image.open(path) as image:
        assert image.mode in ("RGB", "RGBA")  # not "P", a palette of at most 256 colours
        assert len(image.getcolors(maxcolors=1 << 20)) > 256
