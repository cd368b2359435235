"""``kinsieve run``: scene files rendered into ``--out``."""

from __future__ import annotations

import argparse

from .._progress import progress_flag
from . import arguments
from .rendering import check_unique_names, render_all


def _run(args: argparse.Namespace) -> int:
    from ..scenes import load

    scenes = [load(path) for path in args.scene]
    check_unique_names(scenes, args.scene)
    return render_all(scenes, args)


def add_run(subparsers: argparse._SubParsersAction) -> None:
    """Register ``kinsieve run``."""
    p = subparsers.add_parser("run", help="run scene files (TOML; see kinsieve scene)")
    p.add_argument("scene", nargs="+", help="scene file(s)")
    p.add_argument("--out", required=True, help="output folder (created if needed)")
    p.add_argument("--quick", action="store_true", help="use each scene's quick sizes")
    p.add_argument(
        "--seed",
        type=arguments.seed,
        default=1,
        help="base seed when a scene sets none (default 1)",
    )
    arguments.output_flags(p)
    progress_flag(p)
    p.set_defaults(handler=_run)
