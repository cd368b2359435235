"""The one calling convention of every engine: a spec, or the spec's fields.

``engine(spec)``, ``engine(spec, field=value)``, ``engine(a, b, field=value)`` and
``engine(field_a=a, field_b=b, ...)`` are the same call: the fields a spec constructor takes
(positionally in the spec's field order, or by keyword) make the spec, and keywords given
with a spec replace its fields (``dataclasses.replace``, so they are validated again). The
options that are not part of a spec (``threads``, ``progress``, ...) stay keyword arguments of
the engine itself. :class:`kinsieve.Automaton`, :func:`kinsieve.simulate`,
:func:`kinsieve.initial_lattice`, :func:`kinsieve.continuum.solve`,
:class:`kinsieve.continuum.Solver` and :func:`kinsieve.gate_times` all take their inputs so.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

SpecT = TypeVar("SpecT")


def spec_of(kind: type[SpecT], args: tuple[Any, ...], fields: dict[str, Any]) -> SpecT:
    """The ``kind`` spec a call with positional ``args`` and keyword ``fields`` names.

    A ``kind`` instance as the only positional argument is the spec, with ``fields``
    replacing its fields; otherwise ``kind(*args, **fields)``. An unknown field, a spec of
    another engine, or positional fields after a spec is a TypeError that says what the call
    takes.
    """
    names = [field.name for field in dataclasses.fields(kind)]  # type: ignore[arg-type]
    unknown = sorted(set(fields) - set(names))
    if unknown:
        raise TypeError(
            f"unknown {kind.__name__} field{'s' if len(unknown) > 1 else ''} "
            f"{', '.join(unknown)}; its fields are {', '.join(names)}"
        )
    if args and isinstance(args[0], kind):
        if len(args) > 1:
            raise TypeError(
                f"after a {kind.__name__}, give the fields to change by keyword "
                f"(e.g. {names[-1]}=...), not positionally"
            )
        return dataclasses.replace(args[0], **fields) if fields else args[0]  # type: ignore[type-var]
    if args and _is_spec(args[0]):
        raise TypeError(f"expected a {kind.__name__} or its fields, got a {type(args[0]).__name__}")
    if len(args) > len(names):
        raise TypeError(
            f"{kind.__name__} takes at most {len(names)} positional fields "
            f"({', '.join(names)}), got {len(args)}"
        )
    doubled = sorted(set(names[: len(args)]) & set(fields))
    if doubled:
        raise TypeError(f"{', '.join(doubled)} given both positionally and by keyword")
    return kind(*args, **fields)


def _is_spec(value: object) -> bool:
    """Whether ``value`` is some engine's spec (a frozen dataclass with ``to_dict``)."""
    return dataclasses.is_dataclass(value) and hasattr(value, "to_dict")
