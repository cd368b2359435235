"""``kinsieve figures``: every built-in scene (the thesis's figures and those beyond it)."""

from __future__ import annotations

import argparse

from .._progress import progress_flag
from . import arguments
from .rendering import check_unique_names, render_all


def _figures(args: argparse.Namespace) -> int:
    from ..scenes import BUILTIN

    names = args.only or list(BUILTIN)
    unknown = [n for n in names if n not in BUILTIN]
    if unknown:
        raise ValueError(f"--only: unknown scene {unknown[0]!r}; choose from {', '.join(BUILTIN)}")
    scenes = [BUILTIN[n] for n in names]
    check_unique_names(scenes, names)
    return render_all(scenes, args)


def add_figures(subparsers: argparse._SubParsersAction) -> None:
    """Register ``kinsieve figures``."""
    from ..scenes import BEYOND_THESIS

    p = subparsers.add_parser(
        "figures",
        help="regenerate every thesis figure of chapter 4, and the built-in scenes beyond the "
        f"thesis ({', '.join(BEYOND_THESIS)})",
    )
    p.add_argument("--out", required=True, help="output folder (created if needed)")
    p.add_argument(
        "--quick",
        action="store_true",
        help="smaller lattices and ensembles: a check that everything runs, not the figures",
    )
    p.add_argument(
        "--seed", type=arguments.seed, default=1, help="base seed in [0, 2**64) (default 1)"
    )
    p.add_argument("--only", nargs="+", metavar="SCENE", help="render only these scenes")
    arguments.output_flags(p)
    progress_flag(p)
    p.set_defaults(handler=_figures)
