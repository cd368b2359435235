"""Run a scene and render it: a PNG, the numbers (``.npz``) and a JSON sidecar.

Each scene kind's schema (:data:`kinsieve.scenes.model.KIND_SCHEMAS`) is paired here with its
renderer, one module per kind, and its report section (:mod:`kinsieve.scenes.tables`), in
:data:`REGISTRY`: the schema sits below the renderers, which import it, and this pairing above
both. Renderers compute only what their figure shows (profiles at the plot's resolution, gate
runs that stop when the gates are passed) and return the key numbers for the report with the
points where the result differs from the thesis.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core, _validate, plotting
from .._io import DEFAULT_DPI, FIGURE_FORMATS, figure_writer, json_writer, npz_writer, write_group
from ._context import RunContext
from .chute import render_chute
from .comparison import render_comparison
from .continuum_shocks import render_continuum
from .evolution import render_evolution
from .gate_race import render_gate_race
from .loading import to_dict
from .mixture import render_mixture
from .model import KIND_SCHEMAS, KindSchema, Scene, kind_schema
from .remixing import render_remixing
from .tables import comparison_table, gate_tables, mixture_table, panel_table, remixing_table


@dataclass(frozen=True)
class SceneKind(KindSchema):
    """One scene kind: its schema with the renderer that draws it and its report section.

    Attributes
    ----------
    render : callable
        ``render(context)`` -> (figure, arrays, numbers, differences).
    report : callable
        ``report(numbers, defined)`` -> the Markdown lines of its section of ``report.md``
        (``defined``: the table columns already defined in the report, extended).

    The other attributes are the schema's (:class:`kinsieve.scenes.model.KindSchema`).
    """

    render: Callable[[RunContext], Any]
    report: Callable[[dict[str, Any], set[str]], list[str]]


#: Each kind's renderer and report section, by kind name.
_DRAWN_BY = {
    "evolution": (render_evolution, panel_table),
    "gates": (render_gate_race, gate_tables),
    "continuum": (render_continuum, panel_table),
    "comparison": (render_comparison, comparison_table),
    "remixing": (render_remixing, remixing_table),
    "mixture": (render_mixture, mixture_table),
    "chute": (render_chute, panel_table),
}


def _paired(schema: KindSchema) -> SceneKind:
    render, report = _DRAWN_BY[schema.name]
    declared = {f.name: getattr(schema, f.name) for f in fields(schema)}
    return SceneKind(**declared, render=render, report=report)


#: Every scene kind, by name, in the order of the reference: the schemas with their renderers.
REGISTRY: dict[str, SceneKind] = {name: _paired(schema) for name, schema in KIND_SCHEMAS.items()}


def scene_kind(name: str) -> SceneKind:
    """The registry entry of kind ``name`` (a ValueError naming the kinds when unknown)."""
    return REGISTRY[kind_schema(name).name]


@dataclass(frozen=True)
class Rendered:
    """What rendering a scene produced.

    Attributes
    ----------
    scene : Scene
        The scene as run (quick sizes applied).
    png : Path
        The figure shown in the report: the PNG, or the first format asked for without PNG.
    npz, json : Path
        The figure's numbers, and the sidecar (parameters, seeds, version, key numbers).
    numbers : dict
        Key numbers for the report (JSON-ready; NaN written as null).
    differences : tuple of str
        Where the result differs from the thesis.
    elapsed : float
        Wall-clock seconds, the drawing and writing of the files included.
    figures : tuple of Path
        Every figure file, one per format asked for.
    seed : int or None
        The base seed the scene's runs derived theirs from (the scene's own seed when it
        sets one, else the one given to :func:`render`).
    run_seconds : float or None
        Wall-clock seconds of the runs and the figure's construction, before the files are
        written: the sidecar's ``elapsed_seconds``.
    """

    scene: Scene
    png: Path
    npz: Path
    json: Path
    numbers: dict[str, Any]
    differences: tuple[str, ...]
    elapsed: float
    figures: tuple[Path, ...] = ()
    seed: int | None = None
    run_seconds: float | None = None


def render(
    scene: Scene,
    out: str | Path,
    *,
    quick: bool = False,
    seed: int = 1,
    progress: bool | None = None,
    formats: tuple[str, ...] | None = None,
    dpi: int = DEFAULT_DPI,
    style: str = plotting.DEFAULT_STYLE,
) -> Rendered:
    """Run ``scene`` and write ``<name>.png``, ``<name>.npz`` and ``<name>.json`` into ``out``.

    Parameters
    ----------
    scene
        What to run.
    out
        Output folder (created if needed). The figure(s), the ``.npz`` and the ``.json`` are
        written under temporary names and renamed together, so an interrupted run leaves the
        previous group of files, complete, or no file at all.
    quick
        Use the scene's ``quick`` sizes.
    seed
        Base seed, used when the scene sets none; each run derives its own from it.
    progress
        Progress bars (None: when standard error is a terminal).
    formats
        Figure formats, from :data:`kinsieve._io.FIGURE_FORMATS` (``"pdf"`` and ``"svg"`` are
        vector formats for papers); None: the style's (PNG on screens, PNG and PDF in print).
    dpi
        Resolution of raster formats (PNG is written in full colour, losslessly).
    style
        Figure style, one of :data:`kinsieve.plotting.STYLES`: ``"screen"`` or ``"journal"``
        (single- and double-column widths, text of at least 7 pt at print size).

    Returns
    -------
    Rendered
    """
    import matplotlib.pyplot as plt

    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
    chosen = plotting.figure_style(style)
    formats = figure_formats(chosen.formats if formats is None else formats)
    began = time.perf_counter()
    sized = scene.sized(quick)
    base = scene.seed if scene.seed is not None else seed
    context = RunContext(sized, base, progress)
    with plotting.use_style(chosen.name):
        figure, arrays, numbers, differences = scene_kind(sized.kind).render(context)
    out = Path(out)
    figures = tuple(out / f"{sized.name}.{fmt}" for fmt in formats)
    npz = out / f"{sized.name}.npz"
    js = out / f"{sized.name}.json"
    shown = out / f"{sized.name}.png" if "png" in formats else figures[0]
    elapsed = time.perf_counter() - began
    numbers = _json_safe(numbers)
    sidecar = {
        "scene": to_dict(sized),
        "quick": quick,
        "seed": base,
        "style": chosen.name,
        "run_seeds": context.seeds,
        "version": _core.__version__,
        "build": _core.BUILD_PROFILE,
        "elapsed_seconds": round(elapsed, 3),  # the runs, before the files are drawn
        "png": shown.name,
        "figures": [f.name for f in figures],
        "npz": npz.name,
        "arrays": {k: {"shape": list(v.shape), "dtype": str(v.dtype)} for k, v in arrays.items()},
        "numbers": numbers,
        "differences_from_thesis": list(differences),
    }
    run_seconds = elapsed
    writers = {f: figure_writer(figure, f.suffix[1:], dpi) for f in figures}
    writers.update({npz: npz_writer(arrays), js: json_writer(sidecar)})
    try:
        with plotting.use_style(chosen.name):
            write_group(writers)
    finally:
        plt.close(figure)
    elapsed = time.perf_counter() - began  # now with the drawing and writing of the files
    return Rendered(
        sized, shown, npz, js, numbers, tuple(differences), elapsed, figures, base, run_seconds
    )


def figure_formats(formats: object) -> tuple[str, ...]:
    """Check a list of figure formats (each once, from :data:`kinsieve._io.FIGURE_FORMATS`)."""
    if isinstance(formats, str) or not isinstance(formats, list | tuple) or not formats:
        raise TypeError(f"formats must be a non-empty tuple of format names, got {formats!r}")
    for fmt in formats:
        _validate.choice("formats", fmt, FIGURE_FORMATS)
    if len(set(formats)) != len(formats):
        raise ValueError(f"formats lists a format twice: {', '.join(formats)}")
    return tuple(formats)


def _json_safe(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return None if not math.isfinite(value) else round(value, 6)
    return value
