"""What ``kinsieve figures`` and ``kinsieve run`` share: scenes rendered into ``--out``, one
after another, and the report of them all."""

from __future__ import annotations

import argparse
import time
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

from .._progress import shown


def check_unique_names(scenes: Sequence, sources: Sequence[str]) -> None:
    """Two scenes of one name would write the same files: refuse before computing."""
    counts = Counter(scene.name for scene in scenes)
    for name, count in counts.items():
        if count > 1:
            where = ", ".join(src for src, s in zip(sources, scenes, strict=True) if s.name == name)
            raise ValueError(
                f"{count} scenes are named {name!r} ({where}); each writes {name}.png, .npz and "
                ".json, so names must differ within one run"
            )


def render_all(scenes: Sequence, args: argparse.Namespace) -> int:
    """Render every scene into ``args.out``, then ``report.md``; print what was written."""
    from tqdm.auto import tqdm

    # The package, not its function: render is looked up at call time, so a replacement of
    # kinsieve.scenes.render is the one that runs.
    from .. import scenes as scene_module

    out = Path(args.out)
    began = time.perf_counter()
    results = []
    enabled = shown(args.progress)
    with tqdm(total=len(scenes), desc="figures", unit="figure", disable=not enabled) as bar:
        for scene in scenes:
            bar.set_postfix_str(scene.name)
            rendered = scene_module.render(
                scene,
                out,
                quick=args.quick,
                seed=args.seed,
                progress=args.progress,
                formats=args.formats,
                dpi=args.dpi,
                style=args.style,
            )
            results.append(rendered)
            bar.update()
    report = scene_module.write_report(
        results,
        out / "report.md",
        quick=args.quick,
        seed=args.seed,
        elapsed=time.perf_counter() - began,
    )
    for result in results:
        print(f"{', '.join(map(str, result.figures))}  ({result.elapsed:.1f} s)")
    print(f"{report}  ({time.perf_counter() - began:.1f} s in all)")
    return 0
