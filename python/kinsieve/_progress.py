"""Progress bars for long calls: tqdm, shown only when a call lasts longer than a second."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from tqdm.auto import tqdm


def progress_flag(parser: argparse.ArgumentParser) -> None:
    """``--progress`` / ``--no-progress`` of a subcommand (unset: :func:`progress_bar`'s
    default, a bar when standard error is a terminal)."""
    parser.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bars (default: when standard error is a terminal)",
    )


def shown(enabled: bool | None) -> bool:
    """Whether a bar is drawn: as asked, or (``None``) when standard error is a terminal."""
    return sys.stderr.isatty() if enabled is None else enabled


@contextmanager
def progress_bar(
    total: int | None, desc: str, enabled: bool | None, unit: str = "step", leave: bool = False
) -> Iterator[Callable[[int, int], None] | None]:
    """Yield a ``callback(done, total)`` that drives a tqdm bar, or None when disabled.

    ``enabled=None`` shows the bar when standard error is a terminal. ``total=None`` takes
    the total from the callback (for work whose size the core decides). ``leave`` keeps the
    finished bar on screen (for a whole command's work rather than one call inside it).
    """
    if not shown(enabled):
        yield None
        return
    with tqdm(total=total, desc=desc, unit=unit, delay=1.0, leave=leave) as bar:

        def update(done: int, total: int) -> None:
            if bar.total != total:
                bar.total = total
            bar.update(done - bar.n)

        yield update
