"""The ``kinsieve`` command.

``kinsieve figures --out DIR [--quick] [--seed N]``
    Regenerate every thesis figure of chapter 4: a PNG, the numbers (``.npz``) and a JSON
    sidecar per figure, and ``report.md``.
``kinsieve run SCENE.toml [...] --out DIR``
    Run scene files.
``kinsieve gates --profile NAME ...``
    A one-off 90% gate study.

Every file is written to a temporary name and renamed, so Ctrl-C (exit status 130) leaves no
half-written file. To add a subcommand, write ``add_parser(subparsers)`` that registers it and
sets ``handler=`` with :meth:`argparse.ArgumentParser.set_defaults`, then list it in
:data:`SUBCOMMANDS`.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from . import bench

EXIT_INTERRUPTED = 130
EXIT_USAGE = 2


def _progress_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bars (default: when standard error is a terminal)",
    )


def _render_all(scenes: Sequence, out: Path, quick: bool, seed: int, progress: bool | None):
    from tqdm.auto import tqdm

    from .scenes import render, write_report

    began = time.perf_counter()
    results = []
    enabled = sys.stderr.isatty() if progress is None else progress
    with tqdm(total=len(scenes), desc="figures", unit="figure", disable=not enabled) as bar:
        for scene in scenes:
            bar.set_postfix_str(scene.name)
            results.append(render(scene, out, quick=quick, seed=seed, progress=progress))
            bar.update()
    report = write_report(
        results, out / "report.md", quick=quick, seed=seed, elapsed=time.perf_counter() - began
    )
    for result in results:
        print(f"{result.png}  ({result.elapsed:.1f} s)")
    print(f"{report}  ({time.perf_counter() - began:.1f} s in all)")
    return 0


# --- figures --------------------------------------------------------------------------------


def _figures(args: argparse.Namespace) -> int:
    from .scenes import BUILTIN

    names = args.only or list(BUILTIN)
    unknown = [n for n in names if n not in BUILTIN]
    if unknown:
        print(
            f"kinsieve figures: unknown scene {unknown[0]!r}; choose from {', '.join(BUILTIN)}",
            file=sys.stderr,
        )
        return EXIT_USAGE
    scenes = [BUILTIN[n] for n in names]
    return _render_all(scenes, Path(args.out), args.quick, args.seed, args.progress)


def add_figures(subparsers: argparse._SubParsersAction) -> None:
    """Register ``kinsieve figures``."""
    p = subparsers.add_parser("figures", help="regenerate every thesis figure of chapter 4")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quick", action="store_true", help="smaller ensembles (under two minutes)")
    p.add_argument("--seed", type=int, default=1, help="base seed (default 1)")
    p.add_argument("--only", nargs="+", metavar="SCENE", help="render only these scenes")
    _progress_flag(p)
    p.set_defaults(handler=_figures)


# --- run ------------------------------------------------------------------------------------


def _run(args: argparse.Namespace) -> int:
    from .scenes import SceneError, load

    try:
        scenes = [load(path) for path in args.scene]
    except (SceneError, OSError) as err:
        print(f"kinsieve run: {err}", file=sys.stderr)
        return EXIT_USAGE
    return _render_all(scenes, Path(args.out), args.quick, args.seed, args.progress)


def add_run(subparsers: argparse._SubParsersAction) -> None:
    """Register ``kinsieve run``."""
    p = subparsers.add_parser("run", help="run scene files (TOML)")
    p.add_argument("scene", nargs="+", help="scene file(s)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--quick", action="store_true", help="use each scene's quick sizes")
    p.add_argument("--seed", type=int, default=1, help="base seed when a scene sets none")
    _progress_flag(p)
    p.set_defaults(handler=_run)


# --- gates ----------------------------------------------------------------------------------


def _heights(text: str) -> np.ndarray:
    """``0.1,0.5,0.9`` or ``start:stop:count`` (inclusive, like numpy.linspace)."""
    try:
        if ":" in text:
            start, stop, count = text.split(":")
            return np.linspace(float(start), float(stop), int(count))
        return np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"gate heights must be 'd1,d2,...' or 'start:stop:count', got {text!r}"
        ) from None


def _gates(args: argparse.Namespace) -> int:
    from . import gates
    from ._io import save_figure, save_json

    species = gates.SPECIES if args.species == "both" else (args.species,)
    results = []
    for sp in species:
        try:
            results.append(
                gates.gate_times(
                    args.gates,
                    species=sp,
                    profile=args.profile,
                    k=args.k,
                    height=args.height,
                    columns=args.columns,
                    contaminant=args.contaminant,
                    passed=args.passed,
                    steps=args.steps,
                    seed=args.seed,
                    method=args.method,
                    closure=args.closure,
                    cells=args.cells,
                    scheme=args.scheme,
                    progress=args.progress,
                )
            )
        except (TypeError, ValueError) as err:
            print(f"kinsieve gates: {err}", file=sys.stderr)
            return EXIT_USAGE
    header = "d".rjust(6) + "".join(f"{r.species + ' τ':>14}{'steps':>10}" for r in results)
    print(f"{args.passed:.0%} gate times, {args.profile}, k = {args.k:g}, method {args.method}")
    print(header)
    for i, d in enumerate(results[0].gates):
        print(f"{d:6.3f}" + "".join(f"{r.tau[i]:14.4f}{r.steps[i]:10.0f}" for r in results))
    for r in results:
        for note in r.notes:
            print(f"note ({r.species}): {note}")
    if args.out:
        out = Path(args.out)
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
        for r in results:
            r.plot(ax=ax)
        stem = f"gates_{args.profile}_{args.method}"
        try:
            save_figure(fig, out / f"{stem}.png")
        finally:
            plt.close(fig)
        from . import __version__

        data = {
            "version": __version__,
            "parameters": {
                k: v for k, v in vars(args).items() if k not in ("handler", "gates", "out")
            },
            "results": [
                {
                    "species": r.species,
                    "gates": r.gates.tolist(),
                    "tau": [None if np.isnan(t) else float(t) for t in r.tau],
                    "steps": [None if np.isnan(t) else float(t) for t in r.steps],
                    "reachable": r.reachable.tolist(),
                    "notes": list(r.notes),
                    "seed": r.seed,
                    "stop": r.stop,
                    "elapsed_seconds": r.elapsed,
                }
                for r in results
            ],
        }
        save_json(data, out / f"{stem}.json")
        print(json.dumps({"png": str(out / f"{stem}.png"), "json": str(out / f"{stem}.json")}))
    return 0


def add_gates(subparsers: argparse._SubParsersAction) -> None:
    """Register ``kinsieve gates``."""
    p = subparsers.add_parser("gates", help="90%% gate times of a contaminant layer")
    p.add_argument("--profile", default="simple", help="shear profile name (default simple)")
    p.add_argument("--species", choices=("large", "small", "both"), default="both")
    p.add_argument(
        "--gates",
        type=_heights,
        default=np.linspace(0.1, 0.9, 9),
        help="gate heights: 'd1,d2,...' or 'start:stop:count' (default 0.1:0.9:9)",
    )
    p.add_argument("--k", type=float, default=0.5)
    p.add_argument("--height", type=int, default=100)
    p.add_argument("--columns", type=int, default=10000)
    p.add_argument("--contaminant", type=float, default=0.1)
    p.add_argument("--passed", type=float, default=0.9)
    p.add_argument("--steps", type=int, default=None, help="step limit (default 40 t_c)")
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--method", choices=("automaton", "continuum"), default="automaton")
    p.add_argument("--closure", default="mean_field", help="continuum closure")
    p.add_argument(
        "--cells", type=int, default=None, help="continuum cells (default: converged to 0.05%%)"
    )
    p.add_argument("--scheme", default="godunov", help="continuum scheme")
    p.add_argument("--out", default=None, help="also write a PNG and JSON here")
    _progress_flag(p)
    p.set_defaults(handler=_gates)


#: Functions that register one subcommand each.
SUBCOMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [
    add_figures,
    add_run,
    add_gates,
    bench.add_parser,
]


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``kinsieve``."""
    from . import __version__

    p = argparse.ArgumentParser(
        prog="kinsieve", description="Kinetic-sieving size segregation: figures and studies."
    )
    p.add_argument("--version", action="version", version=f"kinsieve {__version__}")
    subparsers = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in SUBCOMMANDS:
        add(subparsers)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (130 after Ctrl-C)."""
    args = parser().parse_args(argv)
    try:
        return int(args.handler(args))
    except KeyboardInterrupt:
        print("kinsieve: interrupted; no partial files were left", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
