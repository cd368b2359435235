"""pareto.png: a diverged method is marked, never sets the axis, and keeps its colour."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgba

from kinsieve import bench


def _rows(fd_error: float) -> list[bench.Measurement]:
    """Two scenes, every method with a falling error; finite differences get ``fd_error`` at
    their largest size on the Bagnold scene."""
    rows = []
    for scene in bench.SCENES:
        for m, method in enumerate(bench.BENCH_METHODS):
            for i, size in enumerate((100, 200, 400)):
                error = 10.0 ** (-2 - 0.1 * m - 0.3 * i)
                if method == "finite_difference" and scene == "bagnold" and size == 400:
                    error = fd_error
                seconds = 1e-3 * (m + 1) * 2**i
                rows.append(
                    bench.Measurement(
                        scene, method, f"cells={size}", size, seconds, error, "closed form", 3
                    )
                )
    return rows


@pytest.fixture
def figures():
    made = []

    def make(rows):
        fig = bench.pareto_figure(rows)
        made.append(fig)
        return fig

    yield make
    for fig in made:
        plt.close(fig)


def _lines(ax, method):
    return [line for line in ax.get_lines() if line.get_gid() in (method, f"{method}/diverged")]


def test_a_diverged_point_does_not_move_the_axis(figures):
    rows = _rows(3e201)
    without = [r for r in rows if r.l1_error < 1.0]
    assert len(without) == len(rows) - 1
    clean_limits = [ax.get_ylim() for ax in figures(without).axes]
    diverged = figures(rows)
    assert [ax.get_ylim() for ax in diverged.axes] == clean_limits
    assert all(high < 1.0 for _, high in clean_limits)
    # the diverged point is drawn on the top edge of the Bagnold panel, in the method's colour
    marks = [
        line
        for line in diverged.axes[1].get_lines()
        if line.get_gid() == "finite_difference/diverged"
    ]
    assert len(marks) == 1
    assert marks[0].get_ydata()[0] == pytest.approx(0.97)
    assert to_rgba(marks[0].get_color()) == to_rgba(bench.method_colour("finite_difference"))


def test_nan_errors_are_marked_too(figures):
    fig = figures(_rows(float("nan")))
    assert [line.get_gid() for line in fig.axes[1].get_lines()].count(
        "finite_difference/diverged"
    ) == 1
    assert np.isfinite(fig.axes[1].get_ylim()).all()


def test_every_method_in_the_legend_with_one_colour_in_both_panels(figures):
    fig = figures(_rows(3e201))
    (legend,) = fig.legends
    labels = [text.get_text() for text in legend.get_texts()]
    assert [label.split(" ")[0] for label in labels] == list(bench.BENCH_METHODS)
    assert "diverged" in labels[bench.BENCH_METHODS.index("finite_difference")]
    assert sum("diverged" in label for label in labels) == 1
    handles = dict(zip(labels, legend.legend_handles, strict=True))
    for label, handle in handles.items():
        method = label.split(" ")[0]
        colour = to_rgba(bench.method_colour(method))
        assert to_rgba(handle.get_color()) == colour
        for ax in fig.axes:
            lines = _lines(ax, method)
            assert lines, (method, ax.get_title())
            assert all(to_rgba(line.get_color()) == colour for line in lines)
    assert len({bench.method_colour(m) for m in bench.BENCH_METHODS}) == len(bench.BENCH_METHODS)


def test_the_legend_is_outside_the_panels(figures):
    fig = figures(_rows(3e201))
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    box = fig.legends[0].get_window_extent(renderer)
    for ax in fig.axes:
        assert not box.overlaps(ax.get_window_extent(renderer))


def test_errors_against_different_references_are_on_different_axes(figures):
    rows = []
    pairs = (("automaton", "automaton, 4096 columns"), ("weno5", "closed form"))
    for scene in bench.SCENES:
        for method, reference in pairs:
            for i, size in enumerate((100, 200)):
                rows.append(
                    bench.Measurement(
                        scene, method, f"n={size}", size, 1e-3 * 2**i, 1e-2 / (i + 1), reference, 3
                    )
                )
    fig = figures(rows)
    assert len(fig.axes) == 2 * len(bench.SCENES)
    for ax in fig.axes:
        methods = {line.get_gid() for line in ax.get_lines()}
        assert len(methods) == 1, ax.get_title()
        (method,) = methods
        reference = "automaton, 4096 columns" if method == "automaton" else "closed form"
        assert ax.get_ylabel().endswith(f"against {reference}")
