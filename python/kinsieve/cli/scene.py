"""``kinsieve scene template KIND`` and ``kinsieve scene reference``: writing scene files."""

from __future__ import annotations

import argparse


def _scene_template(args: argparse.Namespace) -> int:
    from ..scenes import template

    print(template(args.kind), end="")
    return 0


def _scene_reference(args: argparse.Namespace) -> int:
    from ..scenes import reference

    print(reference(), end="")
    return 0


def add_scene(subparsers: argparse._SubParsersAction) -> None:
    """Register ``kinsieve scene template KIND`` and ``kinsieve scene reference``."""
    from ..scenes import KINDS

    p = subparsers.add_parser("scene", help="scene files: a commented template, the key reference")
    actions = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    t = actions.add_parser(
        "template", help="print a commented scene file of one kind (it loads as it is)"
    )
    t.add_argument("kind", choices=KINDS, help=f"scene kind: {', '.join(KINDS)}")
    t.set_defaults(handler=_scene_template)
    r = actions.add_parser("reference", help="print every key of every kind (Markdown)")
    r.set_defaults(handler=_scene_reference)
