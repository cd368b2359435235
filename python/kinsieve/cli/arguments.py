"""Argument types and flags that several subcommands share.

Each type runs the API's own check, so the command line accepts exactly what the API accepts;
its ValueError becomes a one-line usage error (exit status 2) that keeps the API's message.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from .. import _validate
from .._io import DEFAULT_DPI, FIGURE_FORMATS
from ..plotting import DEFAULT_STYLE, STYLES


def integer(text: str) -> int:
    """``text`` as an integer, or a usage error."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None


def from_check(check: Callable[[str], Any]) -> Callable[[str], Any]:
    """An argparse ``type=`` from an API check: its ValueError becomes a one-line usage error
    (exit status 2) that keeps the API's message."""

    def parse(text: str) -> Any:
        try:
            return check(text)
        except ValueError as err:
            raise argparse.ArgumentTypeError(str(err)) from None

    return parse


def _figure_formats(text: str) -> tuple[str, ...]:
    from ..scenes.render import figure_formats

    return figure_formats(tuple(f.strip().lower() for f in text.split(",")))


#: ``--seed``: the API's seed rule (an integer in [0, 2**64)).
seed = from_check(lambda text: _validate.seed(integer(text)))
#: ``--format png,pdf``: figure formats, each once.
formats = from_check(_figure_formats)
#: ``--dpi``: a positive integer.
dpi = from_check(lambda text: _validate.integer("dpi", integer(text), minimum=1))


def output_flags(parser: argparse.ArgumentParser) -> None:
    """``--format``, ``--dpi`` and ``--style`` of the commands that draw scenes."""
    parser.add_argument(
        "--format",
        type=formats,
        default=None,
        dest="formats",
        metavar="FMT[,FMT]",
        help=f"figure formats, comma-separated, from {', '.join(FIGURE_FORMATS)} (pdf and "
        "svg are vector formats for papers; default: the style's, "
        + "; ".join(f"{s.name}: {','.join(s.formats)}" for s in STYLES.values())
        + ")",
    )
    journal = STYLES["journal"]
    single, double = journal.widths or (0.0, 0.0)
    parser.add_argument(
        "--style",
        choices=tuple(STYLES),
        default=DEFAULT_STYLE,
        help=f"figure style (default {DEFAULT_STYLE}): journal sizes figures for a "
        f"single or double column ({single:g} or {double:g} in) with text of at least "
        f"{journal.min_text_pt:g} pt",
    )
    parser.add_argument(
        "--dpi",
        type=dpi,
        default=DEFAULT_DPI,
        help=f"resolution of PNG figures (default {DEFAULT_DPI})",
    )
