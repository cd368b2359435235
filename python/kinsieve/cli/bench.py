"""``kinsieve bench``: the subcommand that writes the benchmark report of
:mod:`kinsieve.bench`."""

from __future__ import annotations

import argparse
from pathlib import Path

from .._progress import progress_flag
from . import arguments


def _bench(args: argparse.Namespace) -> int:
    # Looked up on the package at call time: the command runs whatever the public
    # kinsieve.bench.write_bench is, a replacement of it included.
    from .. import bench

    rows = bench.write_bench(
        Path(args.out),
        args.quick,
        seed=args.seed,
        progress=args.progress,
        remix=args.remix,
    )
    print(f"kinsieve bench: {len(rows)} measurements written to {args.out}")
    return 0


def _remix(text: str) -> float:
    """``--remix``: a number every bench scene takes (:func:`kinsieve.bench.check_remix`)."""
    from ..bench.scene import check_remix

    try:
        q = float(text)
    except ValueError:
        raise ValueError(f"remix: must be a number, got {text!r}") from None
    return check_remix(q)


def add_bench(subparsers: argparse._SubParsersAction) -> None:
    """Register ``kinsieve bench``."""
    p = subparsers.add_parser("bench", help="speed against error of every method, with peers")
    p.add_argument(
        "--out", required=True, help="folder for speed_vs_error.csv, pareto.png, bench.md"
    )
    p.add_argument("--quick", action="store_true", help="smaller sizes (a few minutes)")
    # The command line's --seed rule, checked before anything is measured.
    p.add_argument(
        "--seed", type=arguments.seed, default=1, help="base seed of the automaton runs (default 1)"
    )
    from ..bench.scene import BenchScene

    p.add_argument(
        "--remix",
        type=arguments.from_check(_remix),
        default=BenchScene.remix,
        metavar="Q",
        help="diffusive remixing q of the automaton, which every continuum then solves "
        f"(default {BenchScene.remix:g}: the thesis's rule)",
    )
    progress_flag(p)
    p.set_defaults(handler=_bench)
