"""``kinsieve sweep``: a parameter sweep from a grid file, stored as it runs, in this process
or on Dask workers."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from .. import _validate
from .._extras import install_hint
from .._progress import progress_flag
from . import arguments
from .boundary import EXIT_USAGE


def _sweep(args: argparse.Namespace) -> int:
    from .._io import save_figure
    from ..sweeps import SweepError, gridfile, sweep
    from ..sweeps.plot import summary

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

    # Wider than tall: the legend sits to the right of the curves.
    fig, ax = plt.subplots(figsize=(8, 4), layout="constrained")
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
            f"running on Dask workers needs dask.distributed: {install_hint('dask')}"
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


#: ``--workers``: a positive integer.
_workers = arguments.from_check(
    lambda text: _validate.integer("workers", arguments.integer(text), minimum=1)
)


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
