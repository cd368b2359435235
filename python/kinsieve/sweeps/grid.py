"""The grid of a sweep: its points, replicas, tasks and their seeds.

A sweep runs the Cartesian product of its grid keys (in the order given), each point
``replicas`` times. Tasks are numbered in C order: the first key varies slowest, the last
key fastest, and the replica fastest of all. Task (point ``p``, replica ``r``) gets the seed

    ``np.random.SeedSequence(seed).spawn(points)[p].spawn(replicas)[r].generate_state(1,
    np.uint64)[0]``

so a task's seed depends only on the sweep's seed and its place in the grid, never on the
executor, the worker count or the order in which tasks finish.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, fields, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _validate
from .._seeds import derived_seed

if TYPE_CHECKING:
    pass

#: Types a grid value may have once its spec has normalised it: values label coordinates.
_LABEL_TYPES = (str, int, float, bool)


@dataclass(frozen=True)
class Grid:
    """Grid keys (fields of the base spec) and the values each takes, in the order given."""

    keys: tuple[str, ...]
    values: tuple[tuple[Any, ...], ...]

    @property
    def shape(self) -> tuple[int, ...]:
        """Values per key."""
        return tuple(len(v) for v in self.values)

    @property
    def size(self) -> int:
        """Number of grid points."""
        return int(np.prod(self.shape, dtype=np.int64))

    def points(self) -> Iterator[tuple[tuple[int, ...], dict[str, Any]]]:
        """Every point in C order: its index along each key, and its ``{key: value}``."""
        for index in itertools.product(*(range(n) for n in self.shape)):
            yield index, self.point(index)

    def point(self, index: tuple[int, ...]) -> dict[str, Any]:
        """The ``{key: value}`` of the point at ``index``."""
        return {
            key: values[i] for key, values, i in zip(self.keys, self.values, index, strict=True)
        }

    def flat(self, index: tuple[int, ...]) -> int:
        """Number of the point at ``index`` in C order."""
        return int(np.ravel_multi_index(index, self.shape))

    def to_dict(self) -> dict[str, list[Any]]:
        """``{key: [values]}``, in the order of the keys (JSON-able)."""
        return {key: list(values) for key, values in zip(self.keys, self.values, strict=True)}


def make_grid(grid: object, base: Any) -> Grid:
    """Check ``grid`` against ``base`` and normalise its values through the spec.

    Every value is applied to ``base`` with :func:`dataclasses.replace`, so the spec's own
    checks (the package's one owner of them) judge it, and the value kept is the one the spec
    holds. Values must be names or numbers (they label coordinates), distinct within a key.
    """
    if not isinstance(grid, Mapping):
        raise TypeError(
            f"grid must be a mapping of {type(base).__name__} fields to lists, got {grid!r}"
        )
    allowed = [f.name for f in fields(base) if f.name != "seed"]
    keys, values = [], []
    for key, given in grid.items():
        if key == "seed":
            raise ValueError(
                "grid: 'seed' cannot be a grid key; every task gets its own seed from seed= "
                "(use replicas= for more runs of each point)"
            )
        if key not in allowed:
            raise ValueError(
                f"grid: unknown key {key!r}; grid keys are {type(base).__name__} fields: {allowed}"
            )
        keys.append(key)
        values.append(_key_values(key, given, base))
    return Grid(tuple(keys), tuple(values))


def _key_values(key: str, given: object, base: Any) -> tuple[Any, ...]:
    if isinstance(given, str | bytes) or not hasattr(given, "__iter__"):
        raise TypeError(f"grid[{key!r}] must be a list of values, got {given!r}")
    normalised = tuple(_normalised(key, value, base) for value in given)  # type: ignore[attr-defined]
    if not normalised:
        raise ValueError(f"grid[{key!r}] is empty; give at least one value")
    seen = set()
    for value in normalised:
        if value in seen:
            raise ValueError(f"grid[{key!r}] holds {value!r} twice; values of a key must differ")
        seen.add(value)
    return normalised


def _normalised(key: str, value: object, base: Any) -> Any:
    """``value`` as the spec holds it; the spec's checks name the field."""
    changed: dict[str, Any] = {key: value}
    held = getattr(replace(base, **changed), key)
    if isinstance(held, np.generic):
        held = held.item()
    if not isinstance(held, _LABEL_TYPES):
        raise ValueError(
            f"grid[{key!r}]: values label a coordinate and must be names or numbers, got "
            f"{type(value).__name__}; put an array {key} in base= and sweep other keys"
        )
    return held


def task_seeds(seed: int, points: int, replicas: int) -> np.ndarray:
    """Seed of every task, ``(points, replicas)`` uint64, spawned from ``seed`` in C order
    (see the module docstring)."""
    root = _validate.seed(seed)
    seeds = np.empty((points, replicas), dtype=np.uint64)
    for p in range(points):
        for r in range(replicas):
            seeds[p, r] = derived_seed(root, p, r)
    return seeds
