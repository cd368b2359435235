"""Run a scene and render it: a PNG, the numbers (``.npz``) and a JSON sidecar.

Each figure kind has one renderer. Renderers compute only what their figure shows (profiles at
the plot's resolution, gate runs that stop when the gates are passed) and return the key numbers
for the report with the points where the result differs from the thesis.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core
from .._io import save_figure, save_json, save_npz
from ._context import RunContext
from .comparison import render_comparison
from .continuum_shocks import render_continuum
from .evolution import render_evolution
from .gate_race import render_gate_race
from .loading import to_dict
from .model import Scene


@dataclass(frozen=True)
class Rendered:
    """What rendering a scene produced.

    Attributes
    ----------
    scene : Scene
        The scene as run (quick sizes applied).
    png, npz, json : Path
        The figure, its numbers, and the sidecar (parameters, seeds, version, key numbers).
    numbers : dict
        Key numbers for the report (JSON-ready; NaN written as null).
    differences : tuple of str
        Where the result differs from the thesis.
    elapsed : float
        Wall-clock seconds.
    """

    scene: Scene
    png: Path
    npz: Path
    json: Path
    numbers: dict[str, Any]
    differences: tuple[str, ...]
    elapsed: float


def render(
    scene: Scene,
    out: str | Path,
    *,
    quick: bool = False,
    seed: int = 1,
    progress: bool | None = None,
) -> Rendered:
    """Run ``scene`` and write ``<name>.png``, ``<name>.npz`` and ``<name>.json`` into ``out``.

    Parameters
    ----------
    scene
        What to run.
    out
        Output folder (created if needed). Every file is written to a temporary name and
        renamed, so an interrupted run leaves no half-written file.
    quick
        Use the scene's ``quick`` sizes.
    seed
        Base seed, used when the scene sets none; each run derives its own from it.
    progress
        Progress bars (None: when standard error is a terminal).

    Returns
    -------
    Rendered
    """
    import matplotlib.pyplot as plt

    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
    began = time.perf_counter()
    sized = scene.sized(quick)
    base = scene.seed if scene.seed is not None else seed
    context = RunContext(sized, base, progress)
    renderer = _RENDERERS[sized.kind]
    figure, arrays, numbers, differences = renderer(context)
    out = Path(out)
    try:
        png = save_figure(figure, out / f"{sized.name}.png")
    finally:
        plt.close(figure)
    npz = save_npz(arrays, out / f"{sized.name}.npz")
    elapsed = time.perf_counter() - began
    numbers = _json_safe(numbers)
    sidecar = {
        "scene": to_dict(sized),
        "quick": quick,
        "seed": base,
        "run_seeds": context.seeds,
        "version": _core.__version__,
        "build": _core.BUILD_PROFILE,
        "elapsed_seconds": round(elapsed, 3),
        "png": png.name,
        "npz": npz.name,
        "arrays": {k: {"shape": list(v.shape), "dtype": str(v.dtype)} for k, v in arrays.items()},
        "numbers": numbers,
        "differences_from_thesis": list(differences),
    }
    js = save_json(sidecar, out / f"{sized.name}.json")
    return Rendered(sized, png, npz, js, numbers, tuple(differences), elapsed)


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


_RENDERERS = {
    "evolution": render_evolution,
    "gates": render_gate_race,
    "continuum": render_continuum,
    "comparison": render_comparison,
}
