"""The ``kinsieve`` command itself: its parser, made of every subcommand's, and :func:`main`,
where bad input becomes one line and an exit status."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from typing import NoReturn

from .._io import output_folder
from .bench import add_bench
from .boundary import BAD_INPUT, EXIT_INTERRUPTED, EXIT_USAGE, flag_names, one_line
from .figures import add_figures
from .gates import add_gates
from .run import add_run
from .scene import add_scene
from .sweep import add_sweep


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (exit status 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: {message} (see {self.prog} --help)\n")


#: Functions that register one subcommand each.
SUBCOMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [
    add_figures,
    add_run,
    add_scene,
    add_gates,
    add_sweep,
    add_bench,
]


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``kinsieve``."""
    from .. import __version__

    p = _Parser(
        prog="kinsieve", description="Kinetic-sieving size segregation: figures and studies."
    )
    p.add_argument("--version", action="version", version=f"kinsieve {__version__}")
    subparsers = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in SUBCOMMANDS:
        add(subparsers)
    for sub in subparsers.choices.values():
        sub.set_defaults(cli_flags=flag_names(sub))
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (2 for bad input, 130 after Ctrl-C)."""
    args = parser().parse_args(argv)
    try:
        return _run_with_output(args)
    except _Failed as failed:
        return failed.status
    except KeyboardInterrupt:
        print("kinsieve: interrupted; no partial files were left", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BAD_INPUT as err:
        print(f"kinsieve {args.command}: {one_line(err, args.cli_flags)}", file=sys.stderr)
        return EXIT_USAGE


def _run_with_output(args: argparse.Namespace) -> int:
    """Run the subcommand; its ``--out`` folder is made and proven writable first, and removed
    again if this call made it and the command fails before writing anything into it."""
    out = getattr(args, "out", None)
    if out is None:
        return int(args.handler(args))
    with output_folder(out):
        status = int(args.handler(args))
        if status != 0:
            raise _Failed(status)
        return status


class _Failed(Exception):
    """A subcommand that returned a failing exit status (its message is already printed)."""

    def __init__(self, status: int) -> None:
        super().__init__(status)
        self.status = status
