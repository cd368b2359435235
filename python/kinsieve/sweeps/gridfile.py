"""Sweep grid files for ``kinsieve sweep``: TOML, as strict as scene files.

A grid file holds the sweep's arguments at the top level and two tables::

    replicas = 4          # runs per grid point (default 1)
    seed = 7              # root of the task seeds (default 1, so a rerun resumes its store)
    observe = "phi"       # or "gates", with gates = [0.1, 0.5, 0.9] and species = "large"

    [base]                # RunSpec fields every point starts from
    height = 100
    columns = 4096
    steps = 800
    record_every = 20

    [grid]                # RunSpec fields to sweep, each a list of values
    phi0 = [0.3, 0.5]
    profile = ["simple", "bagnold"]

Every missing and unknown key is reported at once, with the allowed keys (the scene loader's
checks); ``[base]`` is judged by :class:`kinsieve.RunSpec` and the rest by :func:`kinsieve.sweep`,
before anything runs.
"""

from __future__ import annotations

import inspect
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..spec import RunSpec

#: The two tables every grid file has.
_REQUIRED = ("base", "grid")
#: Top-level keys that are arguments of :func:`kinsieve.sweep`, with its defaults.
_OPTIONS = ("replicas", "seed", "observe", "gates", "species")
#: A grid file's seed when it sets none: fixed, so the same command again resumes its store.
DEFAULT_SEED = 1


def _defaults() -> dict[str, Any]:
    """Every top-level key: the tables, and the options with :func:`kinsieve.sweep`'s
    defaults (but a fixed seed)."""
    from . import sweep

    parameters = inspect.signature(sweep).parameters
    options = {name: parameters[name].default for name in _OPTIONS}
    return {**dict.fromkeys(_REQUIRED), **options, "seed": DEFAULT_SEED}


@dataclass(frozen=True)
class GridFile:
    """A parsed grid file: the arguments of :func:`kinsieve.sweep` it declares, checked by
    :func:`kinsieve.sweep` itself (the one owner of those checks) before anything runs."""

    grid: dict[str, Any]
    base: RunSpec
    replicas: Any
    seed: Any
    observe: Any
    gates: Any
    species: Any

    def arguments(self) -> dict[str, Any]:
        """Keyword arguments of :func:`kinsieve.sweep` (``grid`` included)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


def load(path: str | Path) -> GridFile:
    """Read a grid file (UTF-8 TOML); a ValueError starting with the file name says what is
    wrong, an OSError that it cannot be read."""
    from .._io import read_toml_text

    path = Path(path)
    return loads(read_toml_text(path, "grid"), source=path.name)


def loads(text: str, *, source: str = "grid file") -> GridFile:
    """Parse grid-file TOML text (see :func:`from_dict` for the errors)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{source}: not valid TOML: {err}") from None
    return from_dict(data, source=source)


def from_dict(data: dict[str, Any], *, source: str = "grid file") -> GridFile:
    """A :class:`GridFile` from a parsed TOML document.

    Raises
    ------
    ValueError, TypeError
        Every missing and unknown key at once (with the allowed keys), or a bad ``[base]``
        value, named with what it accepts; the message starts with ``source``.
    """
    from ..scenes.loading import _allowed, _table_problems
    from ..spec import RunSpec

    defaults = _defaults()
    problems = _missing_and_unknown(data, tuple(defaults), _allowed)
    problems += [
        problem
        for table in _REQUIRED
        if table in data
        for problem in _table_problems(table, data[table], RunSpec)
    ]
    if problems:
        raise ValueError(f"{source}: " + "; ".join(problems))
    values = {**defaults, **data}
    try:
        base = RunSpec(**values["base"])
    except (ValueError, TypeError) as err:
        # the same kind of error with the file and table in front; its attributes (the
        # ParameterError's parameter) are kept, since the constructor takes only the message
        again = type(err)(f"{source}: [base] {err}")
        again.__dict__.update(err.__dict__)
        raise again from None
    return GridFile(
        grid=values["grid"],
        base=base,
        replicas=values["replicas"],
        seed=values["seed"],
        observe=values["observe"],
        gates=values["gates"],
        species=values["species"],
    )


def _missing_and_unknown(data: dict[str, Any], keys: tuple[str, ...], allowed: Any) -> list[str]:
    missing = [repr(k) + f" (a [{k}] table)" for k in _REQUIRED if k not in data]
    problems = [f"missing required key{'s' if len(missing) > 1 else ''} {', '.join(missing)}"]
    unknown = [f"{key}: unknown key" for key in data if key not in keys]
    if unknown:
        unknown.append(f"allowed keys: {allowed(keys)}")
    return (problems if missing else []) + unknown
