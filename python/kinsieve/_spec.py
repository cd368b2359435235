"""What every engine's spec shares: exact JSON-able ``to_dict``/``from_dict`` of its fields.

A spec is a frozen, hashable dataclass whose fields hold only JSON-able values (numbers,
strings, None, and tuples of them, nested); :func:`to_dict` turns the tuples into lists and
:func:`from_dict` turns them back, so ``Spec.from_dict(json.loads(json.dumps(spec.to_dict())))
== spec`` (floats survive JSON exactly: Python writes the shortest repr that reads back to
the same double). A spec with other field values (a stored lattice) converts those itself and
calls these for the rest.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

SpecT = TypeVar("SpecT")


def to_json(value: Any) -> Any:
    """``value`` with every tuple (at any depth) made a list."""
    if isinstance(value, tuple | list):
        return [to_json(item) for item in value]
    return value


def from_json(value: Any) -> Any:
    """``value`` with every list (at any depth) made a tuple: the inverse of :func:`to_json`."""
    if isinstance(value, list | tuple):
        return tuple(from_json(item) for item in value)
    return value


def to_dict(spec: Any) -> dict[str, Any]:
    """The fields of ``spec`` as JSON-able data."""
    return {field.name: to_json(getattr(spec, field.name)) for field in dataclasses.fields(spec)}


def checked_fields(kind: type, data: object) -> dict[str, Any]:
    """``data`` as the keyword arguments of ``kind``: a dict with only ``kind``'s field names
    (a TypeError if not a dict, a ValueError naming unknown and missing keys)."""
    name = kind.__name__
    if not isinstance(data, dict):
        raise TypeError(f"a {name} dict must be a dict, got {type(data).__name__}")
    fields = dataclasses.fields(kind)  # type: ignore[arg-type]
    names = {field.name for field in fields}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ValueError(f"{name}: unknown keys {unknown}; known are {sorted(names)}")
    required = {
        field.name
        for field in fields
        if field.default is dataclasses.MISSING and field.default_factory is dataclasses.MISSING
    }
    missing = sorted(required - set(data))
    if missing:
        raise ValueError(f"{name}: missing keys {missing}")
    return {key: from_json(value) for key, value in data.items()}


def from_dict(kind: type[SpecT], data: object) -> SpecT:
    """The ``kind`` spec whose :func:`to_dict` is ``data``."""
    return kind(**checked_fields(kind, data))
