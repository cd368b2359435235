"""``report.md``: each figure with its key numbers and where it differs from the thesis.

Each scene kind formats its own numbers (its ``report`` in
:data:`kinsieve.scenes.render.REGISTRY`, with the tables and column definitions of
:mod:`kinsieve.scenes.tables`). A report of the built-in thesis scenes is titled as the
thesis's figures and quotes the thesis; the built-in scenes beyond the thesis
(:data:`kinsieve.scenes.builtin.BEYOND_THESIS`) are marked as such in it. A report of other
scenes is titled by their own titles and keeps only their numbers and notes.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .. import _core
from .._io import save_text
from .builtin import BEYOND_THESIS, BUILTIN
from .render import Rendered, scene_kind
from .tables import COLUMNS

__all__ = ["COLUMNS", "is_beyond_thesis_scene", "is_thesis_scene", "write_report"]

_THESIS_TITLE = "kinsieve: the thesis figures of chapter 4, regenerated"
_BEYOND_TITLE = ", and the built-in scenes beyond the thesis"
_BEYOND_NOTE = (
    "Beyond the thesis: the thesis has no such figure; this scene checks the model's "
    "extension against its own closed forms and continuum."
)


def _sizes(scene: Any) -> str:
    if not scene_kind(scene.kind).runs_automaton and scene.continuum is not None:
        return f"continuum, {scene.continuum.map_cells} cells, {scene.continuum.scheme}"
    return f"lattice {scene.height} × {scene.columns}"


def _remix_words(scene: Any) -> str:
    """The scene's remixing q, where it has one (a remix-free scene says nothing)."""
    return f", remix q = {scene.remix:g}" if scene.remix else ""


def _seed_of(result: Rendered, given: int) -> int:
    """The base seed the scene's runs derived theirs from: its own, or the one given."""
    if result.seed is not None:
        return result.seed
    return result.scene.seed if result.scene.seed is not None else given


def _seed_words(results: Sequence[Rendered], given: int) -> str:
    """The header's seed: one base seed when every scene used it, else each scene's own."""
    used = {_seed_of(r, given) for r in results}
    if used == {given}:
        return f"base seed {given}"
    return (
        f"base seed {given} where a scene sets none (each section names the base seed its "
        "runs used)"
    )


def _times(result: Rendered) -> str:
    """What each recorded time measures (wall clock)."""
    if result.run_seconds is None:
        return f"{result.elapsed:.1f} s to run, draw and write."
    return (
        f"{result.run_seconds:.1f} s to run the scene and build its figure (the sidecar's "
        f"`elapsed_seconds`), {result.elapsed:.1f} s with the files drawn and written."
    )


def _is_builtin(scene: Any) -> bool:
    builtin = BUILTIN.get(scene.name)
    return builtin is not None and (builtin.title, builtin.thesis) == (scene.title, scene.thesis)


def is_thesis_scene(scene: Any) -> bool:
    """Whether ``scene`` is one of the built-in thesis scenes (at any size)."""
    return _is_builtin(scene) and scene.name not in BEYOND_THESIS


def is_beyond_thesis_scene(scene: Any) -> bool:
    """Whether ``scene`` is one of the built-in scenes beyond the thesis (at any size)."""
    return _is_builtin(scene) and scene.name in BEYOND_THESIS


def _title(results: Sequence[Rendered], thesis: bool) -> str:
    if thesis:
        beyond = any(is_beyond_thesis_scene(r.scene) for r in results)
        return _THESIS_TITLE + (_BEYOND_TITLE if beyond else "")
    titles = [r.scene.title or r.scene.name for r in results]
    return titles[0] if len(titles) == 1 else "kinsieve: " + "; ".join(titles)


def write_report(
    results: Sequence[Rendered],
    path: str | Path,
    *,
    quick: bool,
    seed: int,
    elapsed: float,
) -> Path:
    """Write ``report.md`` for rendered scenes (atomically).

    Parameters
    ----------
    results
        Rendered scenes, in order.
    path
        The report file.
    quick, seed, elapsed
        How the set was made (recorded in the header).

    Returns
    -------
    Path
    """
    # The built-in set: thesis scenes, with or without the built-in scenes beyond the thesis.
    thesis = any(is_thesis_scene(r.scene) for r in results) and all(
        _is_builtin(r.scene) for r in results
    )
    lines = [
        f"# {_title(results, thesis)}",
        "",
        f"kinsieve {_core.__version__} ({_core.BUILD_PROFILE} build), "
        f"{'quick' if quick else 'full'} sizes, {_seed_words(results, seed)}, "
        f"{elapsed:.1f} s in all (wall clock, every scene with its files). "
        "τ = k t / 2N (t in half-steps); ζ is the height, row 0 at the bottom; "
        "φ is the fraction of small particles. Each figure `NAME.png` comes with its numbers "
        "(`NAME.npz`) and a sidecar (`NAME.json`: parameters, seeds, version).",
        "",
    ]
    defined: set[str] = set()
    for result in results:
        s = result.scene
        lines += [
            f"## {s.title or s.name}",
            "",
            f"![{s.name}]({result.png.name})",
            "",
            f"{_sizes(s).capitalize()}, k = {s.k:g}{_remix_words(s)}, "
            f"base seed {_seed_of(result, seed)}. "
            f"{_times(result)}",
            "",
        ]
        beyond = is_beyond_thesis_scene(s)
        if beyond:
            lines += [_BEYOND_NOTE, ""]
        elif thesis and s.thesis:
            lines += [f"Thesis: {s.thesis}", ""]
        lines += scene_kind(s.kind).report(result.numbers, defined)
        if result.differences:
            heading = "Where this differs from the thesis:" if thesis and not beyond else "Notes:"
            lines += ["", heading, ""]
            lines += [f"- {d[:1].upper()}{d[1:]}" for d in result.differences]
        lines.append("")
    return save_text("\n".join(lines), Path(path))
