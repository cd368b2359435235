"""``kinsieve gates``: a one-off gate study, printed as a table (and, with ``--out``, a figure
and its JSON)."""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from .._progress import progress_flag
from ..continuum import CLOSURES, SCHEMES, default_scheme
from ..gates import GATE_RUN_LENGTH, METHODS, SPECIES, GateResult, GateSpec
from ..profiles import PROFILE_NAMES
from . import arguments
from .boundary import cli_names

#: The defaults of the options that are GateSpec fields: the spec's own, never restated.
SPEC_DEFAULTS = {
    field.name: field.default
    for field in dataclasses.fields(GateSpec)
    if field.default is not dataclasses.MISSING
}
#: The GateSpec fields the command sets from its options (``gates`` and ``species`` it sets
#: itself: heights have no default in the spec, and the command times both species by default).
SPEC_OPTIONS = (
    "profile",
    "k",
    "height",
    "columns",
    "contaminant",
    "passed",
    "steps",
    "seed",
    "method",
    "closure",
    "cells",
    "scheme",
    "replicas",
)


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
    fields = {name: getattr(args, name) for name in SPEC_OPTIONS}
    results = [
        gates.gate_times(args.gates, species=sp, progress=args.progress, **fields) for sp in species
    ]
    _print_table(args, results)
    for r in results:
        for note in r.notes:
            print(f"note ({r.species}): {cli_names(note, args.cli_flags)}")
    if args.out:
        out = Path(args.out)
        import matplotlib.pyplot as plt

        # Wider than tall: the legend sits to the right of the curves.
        fig, ax = plt.subplots(figsize=(7.5, 4), layout="constrained")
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
                    "tau_sem": [None if np.isnan(t) else float(t) for t in r.tau_sem],
                    "replicas": r.replicas,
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


def _print_table(args: argparse.Namespace, results: list[GateResult]) -> None:
    """The times of each species at each gate (means, with their standard errors when there
    are several replicas)."""
    several = args.replicas > 1
    error = "".join(f"{'± se':>10}" for _ in results) if several else ""
    header = "d".rjust(6) + "".join(f"{r.species + ' τ':>14}{'steps':>10}" for r in results)
    replicas = f", mean of {args.replicas} replicas" if several else ""
    print(
        f"{args.passed:.0%} gate times, {args.profile}, k = {args.k:g}, method {args.method}"
        f"{replicas}"
    )
    print(header + error)
    for i, d in enumerate(results[0].gates):
        row = "".join(f"{r.tau[i]:14.4f}{r.steps[i]:10.0f}" for r in results)
        if several:
            row += "".join(f"{r.tau_sem[i]:10.4f}" for r in results)
        print(f"{d:6.3f}{row}")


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
        default=SPEC_DEFAULTS["profile"],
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
        "--k",
        type=float,
        default=SPEC_DEFAULTS["k"],
        help="frequency scale k in (0, 1] (default %(default)s)",
    )
    p.add_argument(
        "--height",
        type=int,
        default=SPEC_DEFAULTS["height"],
        help="N, the rows of the automaton modelled (default %(default)s)",
    )
    p.add_argument(
        "--columns",
        type=int,
        default=SPEC_DEFAULTS["columns"],
        help="automaton columns, the ensemble (default %(default)s)",
    )
    p.add_argument(
        "--contaminant",
        type=float,
        default=SPEC_DEFAULTS["contaminant"],
        help="thickness of the layer, in (0, 1) (default %(default)s)",
    )
    p.add_argument(
        "--passed",
        type=float,
        default=SPEC_DEFAULTS["passed"],
        help="fraction of the layer past a gate that counts, in (0, 1] (default %(default)s)",
    )
    p.add_argument(
        "--steps",
        type=int,
        default=SPEC_DEFAULTS["steps"],
        help=f"step limit in half-steps (default {GATE_RUN_LENGTH:g} t_c)",
    )
    p.add_argument(
        "--seed",
        type=arguments.seed,
        default=SPEC_DEFAULTS["seed"],
        help="seed in [0, 2**64) of replica 0 (default: a fresh one)",
    )
    p.add_argument(
        "--replicas",
        type=arguments.integer,
        default=SPEC_DEFAULTS["replicas"],
        help="independent automaton replicas; more than one adds standard errors "
        "(default %(default)s)",
    )
    p.add_argument(
        "--method",
        choices=METHODS,
        default=SPEC_DEFAULTS["method"],
        help="automaton runs, or the continuum theory (default %(default)s)",
    )
    p.add_argument(
        "--closure",
        choices=CLOSURES,
        default=SPEC_DEFAULTS["closure"],
        help=f"continuum flux closure: {choices(CLOSURES)} (default %(default)s)",
    )
    p.add_argument(
        "--cells",
        type=int,
        default=SPEC_DEFAULTS["cells"],
        # argparse reads % in help as a format: the percentage's sign is doubled
        help="continuum cells (default: doubled until the gate times agree to "
        f"{SPEC_DEFAULTS['rtol']:.2%})".replace("%", "%%"),
    )
    p.add_argument(
        "--scheme",
        choices=SCHEMES,
        default=SPEC_DEFAULTS["scheme"],
        help=f"continuum scheme: {choices(SCHEMES)} (default: the continuum's own, "
        f"{default_scheme()} for two species)",
    )
    p.add_argument("--out", default=None, help="also write a PNG and JSON into this folder")
    progress_flag(p)
    p.set_defaults(handler=_gates)
