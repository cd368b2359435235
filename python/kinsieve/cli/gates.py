"""``kinsieve gates``: a one-off gate study, printed as a table (and, with ``--out``, a figure
and its JSON)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from .._progress import progress_flag
from ..continuum import CLOSURES, SCHEMES
from ..gates import METHODS, SPECIES
from ..profiles import PROFILE_NAMES
from . import arguments
from .boundary import cli_names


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
    # The package, not its function: gate_times is looked up at call time, so a replacement
    # of kinsieve.gates.gate_times is the one that runs.
    from .. import gates
    from .._io import save_figure, save_json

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
        from .. import __version__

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
        "--seed",
        type=arguments.seed,
        default=None,
        help="seed in [0, 2**64) (default: a fresh one)",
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
