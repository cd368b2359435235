"""The ``kinsieve`` command.

``kinsieve figures --out DIR [--quick] [--seed N] [--format png,pdf,svg] [--dpi N]``
    Regenerate every thesis figure of chapter 4, and the built-in scenes beyond the thesis
    (remixing, mixtures of three sizes): the figure, the numbers (``.npz``) and a JSON sidecar
    per figure, and ``report.md``.
``kinsieve run SCENE.toml [...] --out DIR``
    Run scene files.
``kinsieve scene template KIND`` / ``kinsieve scene reference``
    A commented scene file of one kind; the reference of every scene key.
``kinsieve gates --profile NAME ...``
    A one-off 90% gate study.
``kinsieve sweep GRID.toml --out DIR [--workers N | --scheduler ADDRESS]``
    A parameter sweep, stored in ``DIR/sweep.zarr`` as it runs (rerun to resume), with a
    summary figure.

Bad input never shows a traceback: :func:`main` turns the errors of bad input (ValueError,
TypeError, MemoryError, OSError, OverflowError) into one line and exit status 2, naming
command-line flags instead of the API's parameter names; any other exception is a bug and
surfaces. ``--out`` is created and proven writable before anything is computed. Every file is
written to a temporary name and renamed (a figure with its numbers as one group), so Ctrl-C
(exit status 130) leaves no half-written file. To add a subcommand, write
``add_parser(subparsers)`` that registers it and sets ``handler=`` with
:meth:`argparse.ArgumentParser.set_defaults`, then list it in :data:`SUBCOMMANDS`.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from . import _validate, bench
from ._io import DEFAULT_DPI, FIGURE_FORMATS, ensure_writable_folder
from ._progress import progress_flag, shown
from .continuum import CLOSURES, SCHEMES
from .gates import METHODS, SPECIES
from .profiles import PROFILE_NAMES

EXIT_INTERRUPTED = 130
EXIT_USAGE = 2
#: Errors that bad input raises; anything else is a bug and keeps its traceback.
#: OverflowError is what the binding raises for an integer beyond 64 bits.
BAD_INPUT = (ValueError, TypeError, MemoryError, OSError, OverflowError)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (exit status 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: {message} (see {self.prog} --help)\n")


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None


def _argument(check: Callable[[str], Any]) -> Callable[[str], Any]:
    """An argparse ``type=`` from an API check: its ValueError becomes a one-line usage error
    (exit status 2) that keeps the API's message."""

    def parse(text: str) -> Any:
        try:
            return check(text)
        except ValueError as err:
            raise argparse.ArgumentTypeError(str(err)) from None

    return parse


def _figure_formats(text: str) -> tuple[str, ...]:
    from .scenes.render import figure_formats

    return figure_formats(tuple(f.strip().lower() for f in text.split(",")))


#: ``--seed``: the API's seed rule (an integer in [0, 2**64)).
_seed = _argument(lambda text: _validate.seed(_integer(text)))
#: ``--format png,pdf``: figure formats, each once.
_formats = _argument(_figure_formats)
_dpi = _argument(lambda text: _validate.integer("dpi", _integer(text), minimum=1))


def _output_flags(parser: argparse.ArgumentParser) -> None:
    """``--format`` and ``--dpi`` of the commands that draw scenes."""
    parser.add_argument(
        "--format",
        type=_formats,
        default=("png",),
        dest="formats",
        metavar="FMT[,FMT]",
        help=f"figure formats, comma-separated, from {', '.join(FIGURE_FORMATS)} (pdf and "
        "svg are vector formats for papers; default png)",
    )
    parser.add_argument(
        "--dpi",
        type=_dpi,
        default=DEFAULT_DPI,
        help=f"resolution of PNG figures (default {DEFAULT_DPI})",
    )


def _check_unique_names(scenes: Sequence, sources: Sequence[str]) -> None:
    """Two scenes of one name would write the same files: refuse before computing."""
    counts = Counter(scene.name for scene in scenes)
    for name, count in counts.items():
        if count > 1:
            where = ", ".join(src for src, s in zip(sources, scenes, strict=True) if s.name == name)
            raise ValueError(
                f"{count} scenes are named {name!r} ({where}); each writes {name}.png, .npz and "
                ".json, so names must differ within one run"
            )


def _render_all(scenes: Sequence, args: argparse.Namespace) -> int:
    from tqdm.auto import tqdm

    from . import scenes as scene_module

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


# --- figures --------------------------------------------------------------------------------


def _figures(args: argparse.Namespace) -> int:
    from .scenes import BUILTIN

    names = args.only or list(BUILTIN)
    unknown = [n for n in names if n not in BUILTIN]
    if unknown:
        raise ValueError(f"--only: unknown scene {unknown[0]!r}; choose from {', '.join(BUILTIN)}")
    scenes = [BUILTIN[n] for n in names]
    _check_unique_names(scenes, names)
    return _render_all(scenes, args)


def add_figures(subparsers: argparse._SubParsersAction) -> None:
    """Register ``kinsieve figures``."""
    from .scenes import BEYOND_THESIS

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
    p.add_argument("--seed", type=_seed, default=1, help="base seed in [0, 2**64) (default 1)")
    p.add_argument("--only", nargs="+", metavar="SCENE", help="render only these scenes")
    _output_flags(p)
    progress_flag(p)
    p.set_defaults(handler=_figures)


# --- run ------------------------------------------------------------------------------------


def _run(args: argparse.Namespace) -> int:
    from .scenes import load

    scenes = [load(path) for path in args.scene]
    _check_unique_names(scenes, args.scene)
    return _render_all(scenes, args)


def add_run(subparsers: argparse._SubParsersAction) -> None:
    """Register ``kinsieve run``."""
    p = subparsers.add_parser("run", help="run scene files (TOML; see kinsieve scene)")
    p.add_argument("scene", nargs="+", help="scene file(s)")
    p.add_argument("--out", required=True, help="output folder (created if needed)")
    p.add_argument("--quick", action="store_true", help="use each scene's quick sizes")
    p.add_argument(
        "--seed", type=_seed, default=1, help="base seed when a scene sets none (default 1)"
    )
    _output_flags(p)
    progress_flag(p)
    p.set_defaults(handler=_run)


# --- scene ----------------------------------------------------------------------------------


def _scene_template(args: argparse.Namespace) -> int:
    from .scenes import template

    print(template(args.kind), end="")
    return 0


def _scene_reference(args: argparse.Namespace) -> int:
    from .scenes import reference

    print(reference(), end="")
    return 0


def add_scene(subparsers: argparse._SubParsersAction) -> None:
    """Register ``kinsieve scene template KIND`` and ``kinsieve scene reference``."""
    from .scenes import KINDS

    p = subparsers.add_parser("scene", help="scene files: a commented template, the key reference")
    actions = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    t = actions.add_parser(
        "template", help="print a commented scene file of one kind (it loads as it is)"
    )
    t.add_argument("kind", choices=KINDS, help=f"scene kind: {', '.join(KINDS)}")
    t.set_defaults(handler=_scene_template)
    r = actions.add_parser("reference", help="print every key of every kind (Markdown)")
    r.set_defaults(handler=_scene_reference)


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
    results = [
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
        for sp in species
    ]
    header = "d".rjust(6) + "".join(f"{r.species + ' τ':>14}{'steps':>10}" for r in results)
    print(f"{args.passed:.0%} gate times, {args.profile}, k = {args.k:g}, method {args.method}")
    print(header)
    for i, d in enumerate(results[0].gates):
        print(f"{d:6.3f}" + "".join(f"{r.tau[i]:14.4f}{r.steps[i]:10.0f}" for r in results))
    for r in results:
        for note in r.notes:
            print(f"note ({r.species}): {cli_names(note, args.cli_flags)}")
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

        skipped = ("handler", "gates", "out", "cli_flags")
        data = {
            "version": __version__,
            "parameters": {k: v for k, v in vars(args).items() if k not in skipped},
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
    p = subparsers.add_parser(
        "gates",
        help="90%% gate times of a contaminant layer",
        description="Time at which a fraction --passed of a contaminant layer (large particles "
        "at the bottom, or small on top) is past each gate height d.",
    )
    choices = ", ".join
    p.add_argument(
        "--profile",
        choices=PROFILE_NAMES,
        default="simple",
        metavar="NAME",
        help=f"shear profile f = k g(ζ): {choices(PROFILE_NAMES)} (default %(default)s)",
    )
    p.add_argument(
        "--species",
        choices=(*SPECIES, "both"),
        default="both",
        help="contaminant: large (rising from the bottom), small (sinking from the top) or "
        "both (default %(default)s)",
    )
    p.add_argument(
        "--gates",
        type=_heights,
        default="0.1:0.9:9",
        help="gate heights d in [0, 1]: 'd1,d2,...' or 'start:stop:count' (inclusive; "
        "default 0.1:0.9:9)",
    )
    p.add_argument(
        "--k", type=float, default=0.5, help="frequency scale k in (0, 1] (default %(default)s)"
    )
    p.add_argument("--height", type=int, default=100, help="automaton rows (default %(default)s)")
    p.add_argument(
        "--columns",
        type=int,
        default=10000,
        help="automaton columns, the ensemble (default %(default)s)",
    )
    p.add_argument(
        "--contaminant",
        type=float,
        default=0.1,
        help="thickness of the layer, in (0, 1) (default %(default)s)",
    )
    p.add_argument(
        "--passed",
        type=float,
        default=0.9,
        help="fraction of the layer past a gate that counts, in (0, 1] (default %(default)s)",
    )
    p.add_argument(
        "--steps", type=int, default=None, help="step limit in half-steps (default 40 t_c)"
    )
    p.add_argument(
        "--seed", type=_seed, default=None, help="seed in [0, 2**64) (default: a fresh one)"
    )
    p.add_argument(
        "--method",
        choices=METHODS,
        default="automaton",
        help="automaton runs, or the continuum theory (default %(default)s)",
    )
    p.add_argument(
        "--closure",
        choices=CLOSURES,
        default="mean_field",
        help=f"continuum flux closure: {choices(CLOSURES)} (default %(default)s)",
    )
    p.add_argument(
        "--cells",
        type=int,
        default=None,
        help="continuum cells (default: doubled until the gate times agree to 0.05%%)",
    )
    p.add_argument(
        "--scheme",
        choices=SCHEMES,
        default="godunov",
        help=f"continuum scheme: {choices(SCHEMES)} (default %(default)s)",
    )
    p.add_argument("--out", default=None, help="also write a PNG and JSON into this folder")
    progress_flag(p)
    p.set_defaults(handler=_gates)


# --- sweep ----------------------------------------------------------------------------------


def _sweep(args: argparse.Namespace) -> int:
    from ._io import save_figure
    from .sweeps import SweepError, gridfile, sweep
    from .sweeps.plot import summary

    declared = gridfile.load(args.grid)
    out = Path(args.out)
    store = out / "sweep.zarr"
    try:
        with _sweep_executor(args) as executor:
            ds = sweep(
                **declared.arguments(), executor=executor, store=store, progress=args.progress
            )
    except ModuleNotFoundError as err:
        print(f"kinsieve sweep: {err}", file=sys.stderr)
        return EXIT_USAGE
    except SweepError as err:
        for failure in err.failures:
            print(f"kinsieve sweep: task failed: {failure}", file=sys.stderr)
        print(
            f"kinsieve sweep: {len(err.failures)} tasks failed; the others are in {store} "
            "(run the same command again to retry only the failed ones)",
            file=sys.stderr,
        )
        return 1
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
    try:
        summary(ds, ax=ax)
        figure = save_figure(fig, out / "sweep.png")
    finally:
        plt.close(fig)
    tasks = int(ds["seed"].size)
    print(json.dumps({"store": str(store), "png": str(figure), "tasks": tasks}))
    return 0


@contextmanager
def _sweep_executor(args: argparse.Namespace) -> Iterator[Any]:
    """None (this process), a local cluster of ``--workers`` one-thread processes, or a
    client of the scheduler at ``--scheduler``."""
    if args.workers is None and args.scheduler is None:
        yield None
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ModuleNotFoundError(
            'running on Dask workers needs dask.distributed: pip install "kinsieve[dask]"'
        ) from None
    if args.scheduler is not None:
        with Client(args.scheduler) as client:
            yield client
        return
    with (
        LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True) as cluster,
        Client(cluster) as client,
    ):
        yield client


_workers = _argument(lambda text: _validate.integer("workers", _integer(text), minimum=1))


def add_sweep(subparsers: argparse._SubParsersAction) -> None:
    """Register ``kinsieve sweep``."""
    p = subparsers.add_parser(
        "sweep",
        help="a parameter sweep from a grid file (TOML), stored as Zarr as it runs",
        description="Run every point of a grid file's [grid] over its [base] spec, writing "
        "each result to DIR/sweep.zarr as it completes (the same command again resumes it) and "
        "a summary figure DIR/sweep.png.",
    )
    p.add_argument(
        "grid", metavar="GRID", help="grid file (TOML: [base], [grid], replicas, seed, observe)"
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created if needed)")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=_workers,
        default=None,
        metavar="N",
        help="run on a local Dask cluster of N one-thread worker processes (default: in this "
        "process)",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on the Dask cluster whose scheduler is at ADDRESS (e.g. tcp://host:8786)",
    )
    progress_flag(p)
    p.set_defaults(handler=_sweep)


# --- the boundary between the command line and the API --------------------------------------


def _flag_names(parser: argparse.ArgumentParser) -> dict[str, str]:
    """API parameter name -> command-line flag, for every option of ``parser``."""
    return {
        action.dest: action.option_strings[-1]
        for action in parser._actions
        if action.option_strings and action.option_strings[-1].startswith("--")
    }


def cli_names(text: str, flags: dict[str, str]) -> str:
    """``text`` (an API message) with parameter names as the command-line flags that set them.

    ``pass steps= explicitly`` becomes ``pass --steps explicitly``, ``k must ...`` becomes
    ``--k must ...`` and ``'columns'`` becomes ``--columns``.
    """
    for name, flag in flags.items():
        word = re.escape(name)
        text = re.sub(rf"(?<![\w-]){word}=", flag, text)
        text = re.sub(rf"^{word} (must )", rf"{flag} \1", text)
        text = re.sub(rf"^{word} = ", f"{flag} ", text)
        text = re.sub(rf"'{word}'", flag, text)
    return text


def _one_line(err: BaseException, flags: dict[str, str]) -> str:
    """The message of a bad-input error on one line, in the command line's names."""
    if isinstance(err, OSError) and err.strerror and err.filename:
        text = f"{err.filename}: {err.strerror}"
    elif isinstance(err, MemoryError) and not str(err):
        text = "out of memory; ask for a smaller run"
    else:
        text = str(err) or type(err).__name__
    text = " ".join([text, *getattr(err, "__notes__", ())])
    return cli_names(" ".join(text.split()), flags)


#: Functions that register one subcommand each.
SUBCOMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [
    add_figures,
    add_run,
    add_scene,
    add_gates,
    add_sweep,
    bench.add_parser,
]


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``kinsieve``."""
    from . import __version__

    p = _Parser(
        prog="kinsieve", description="Kinetic-sieving size segregation: figures and studies."
    )
    p.add_argument("--version", action="version", version=f"kinsieve {__version__}")
    subparsers = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in SUBCOMMANDS:
        add(subparsers)
    for sub in subparsers.choices.values():
        sub.set_defaults(cli_flags=_flag_names(sub))
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (2 for bad input, 130 after Ctrl-C)."""
    args = parser().parse_args(argv)
    try:
        if getattr(args, "out", None) is not None:
            ensure_writable_folder(args.out)
        return int(args.handler(args))
    except KeyboardInterrupt:
        print("kinsieve: interrupted; no partial files were left", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BAD_INPUT as err:
        print(f"kinsieve {args.command}: {_one_line(err, args.cli_flags)}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
