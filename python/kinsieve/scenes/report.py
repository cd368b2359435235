"""``report.md``: each figure with its key numbers and where it differs from the thesis."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .. import _core
from .._io import save_text
from .gate_race import MIRROR_SE
from .render import Rendered


def _fmt(value: Any) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return ", ".join(_fmt(v) for v in value) or "none"
    return str(value)


def _table(rows: list[dict[str, Any]]) -> list[str]:
    if not rows:
        return []
    keys = list(rows[0])
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(_fmt(r.get(k)) for k in keys) + " |" for r in rows]
    return lines


def _numbers(result: Rendered) -> list[str]:
    n = result.numbers
    kind = result.scene.kind
    lines: list[str] = []
    if kind in ("evolution", "continuum"):
        lines += _table(n["panels"])
    elif kind == "gates":
        lines.append(
            f"Gate times τ (mean ± standard error over replicas); mirror test: large at d "
            f"against small at 1 - d, tolerance {MIRROR_SE:g} standard errors."
        )
        for profile, entry in n["profiles"].items():
            lines += [
                "",
                f"**{profile}**: mirror images: {_fmt(entry['mirror_images'])} "
                f"(largest difference {_fmt(entry['max_difference_in_se'])} SE)",
                "",
            ]
            rows = [
                {
                    "distance": r["distance"],
                    "large rising τ": f"{_fmt(r['large_tau'])} ± {_fmt(r['large_se'])}",
                    "small sinking τ": f"{_fmt(r['small_tau'])} ± {_fmt(r['small_se'])}",
                    "difference / SE": r["difference_in_se"],
                }
                for r in entry["mirror"]
            ]
            lines += _table(rows)
    elif kind == "comparison":
        lines.append(f"{n['profile']}, φ0 = {_fmt(n['phi0'])}, on {n['grid']}.")
        lines.append("")
        rows = [{"closure": c, **v} for c, v in n["closures"].items()]
        lines += _table(rows)
    return lines


def _sizes(scene: Any) -> str:
    if scene.kind == "continuum" and scene.continuum is not None:
        return f"Continuum, {scene.continuum.cells} cells, {scene.continuum.scheme}"
    return f"Lattice {scene.height} × {scene.columns}"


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
    lines = [
        "# kinsieve: the thesis figures of chapter 4, regenerated",
        "",
        f"kinsieve {_core.__version__} ({_core.BUILD_PROFILE} build), "
        f"{'quick' if quick else 'full'} sizes, base seed {seed}, {elapsed:.1f} s in all. "
        "τ = k t / 2N (t in half-steps); ζ is the height, row 0 at the bottom; "
        "φ is the fraction of small particles.",
        "",
    ]
    for result in results:
        s = result.scene
        lines += [
            f"## {s.title}",
            "",
            f"![{s.name}]({result.png.name})",
            "",
            f"Files: `{result.png.name}`, `{result.npz.name}`, `{result.json.name}`. "
            f"{_sizes(s)}, k = {s.k:g}, {result.elapsed:.1f} s.",
            "",
        ]
        if s.thesis:
            lines += [f"Thesis: {s.thesis}", ""]
        lines += _numbers(result)
        if result.differences:
            lines += ["", "Where this differs from the thesis:", ""]
            lines += [f"- {d}" for d in result.differences]
        lines.append("")
    return save_text("\n".join(lines), Path(path))
