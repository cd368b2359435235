"""The shape of a sweep's results, and their assembly into an :class:`xarray.Dataset`.

Every stored variable is laid out before the first task runs, so a store can be created up
front and each result written where it belongs as soon as its task completes:

- ``observe="phi"``: ``phi`` (grid keys, ``replica``, ``record``, rows), and from the runs
  themselves ``tau`` (the grid keys among ``k`` and ``height``, ``record``) and ``zeta``
  (``height`` if it is a grid key, rows). The ``record`` axis is the union of every task's
  record steps (the core's schedule), so tasks with other steps or ``record_every`` share it;
  records a task did not make are NaN. Rows are ``zeta`` when every task has the same height,
  otherwise ``row`` (NaN above a task's height), with ``zeta`` a variable over (height, row).
- ``observe="gates"``: ``steps`` and ``tau`` (grid keys, ``replica``, ``gate``), NaN where a
  gate was not passed.

A variable that varies along no grid key becomes a coordinate (``tau`` on ``record``,
``zeta``), the others data variables.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .grid import Grid

if TYPE_CHECKING:
    import xarray

    from ..continuum import SolveSpec
    from ..spec import RunSpec

#: Grid keys on which a run's τ axis depends (τ = k t / 2N).
TAU_KEYS = ("k", "height")
#: Grid keys on which a solution's cell heights depend.
ZETA_KEYS = ("cells", "velocity")


@dataclass(frozen=True)
class Variable:
    """A stored variable: the grid keys it varies along, whether it has a value per replica,
    and its trailing axes ``(name, size)``."""

    name: str
    keys: tuple[str, ...]
    per_replica: bool
    axes: tuple[tuple[str, int], ...]

    def dims(self) -> tuple[str, ...]:
        """Dimension names, in order."""
        replica = ("replica",) if self.per_replica else ()
        return (*self.keys, *replica, *(name for name, _ in self.axes))

    def shape(self, grid: Grid, replicas: int) -> tuple[int, ...]:
        """Array shape."""
        lengths = dict(zip(grid.keys, grid.shape, strict=True))
        replica = (replicas,) if self.per_replica else ()
        return (*(lengths[k] for k in self.keys), *replica, *(n for _, n in self.axes))

    def cell(self, grid: Grid, point: tuple[int, ...], replica: int) -> tuple[int, ...]:
        """Index of a task's block (its trailing axes) in this variable."""
        where = dict(zip(grid.keys, point, strict=True))
        return (*(where[k] for k in self.keys), *((replica,) if self.per_replica else ()))


@dataclass(frozen=True)
class Layout:
    """Every stored variable of a sweep and where each task's values go in them."""

    grid: Grid
    replicas: int
    observe: str
    variables: tuple[Variable, ...]
    #: Coordinates of the trailing axes: ``step`` on ``record``, or ``gate``.
    axis_coords: dict[str, tuple[str, np.ndarray]]
    #: Per grid point (C order): the record positions of its runs and its height (its cells,
    #: for a solution).
    schedules: tuple[tuple[np.ndarray, int], ...] = ()
    #: Whether tasks take seeds (a continuum solve is deterministic and takes none).
    seeded: bool = True

    def placement(self, name: str, point: tuple[int, ...]) -> Any:
        """Where a task's ``name`` values go within its block."""
        if self.observe == "gates":
            return slice(None)
        positions, height = self.schedules[self.grid.flat(point)]
        if name == "phi":
            return np.ix_(positions, np.arange(height))
        if name == "tau":
            return positions
        return slice(0, height)

    def variable(self, name: str) -> Variable:
        """The variable called ``name``."""
        return next(v for v in self.variables if v.name == name)


def phi_layout(grid: Grid, replicas: int, specs: Sequence[RunSpec]) -> Layout:
    """The layout of φ records for the grid points' ``specs`` (C order)."""
    from .. import _core

    schedules = [_core.record_steps(s.run_steps(), s.record_every, s.height) for s in specs]
    steps = np.unique(np.concatenate(schedules))
    rows = max(s.height for s in specs)
    keys = grid.keys
    varying_height = "height" in keys
    row_axis = ("row" if varying_height else "zeta", rows)
    variables = (
        Variable("phi", keys, True, (("record", steps.size), row_axis)),
        Variable("tau", tuple(k for k in keys if k in TAU_KEYS), False, (("record", steps.size),)),
        Variable("zeta", ("height",) if varying_height else (), False, (row_axis,)),
    )
    placed = tuple(
        (np.searchsorted(steps, s), spec.height) for s, spec in zip(schedules, specs, strict=True)
    )
    return Layout(grid, replicas, "phi", variables, {"step": ("record", steps)}, placed)


def solution_layout(grid: Grid, specs: Sequence[SolveSpec]) -> Layout:
    """The layout of continuum solutions ``specs`` (C order): φ over the union of their
    output times (NaN where a solve has no output) and their cells. Cells are ``zeta`` when
    every solve has the same cells and velocity, otherwise ``cell`` (NaN beyond a solve's
    cells), with ``zeta`` a variable over the grid keys among ``cells`` and ``velocity``."""
    times = [np.asarray(spec.output_times()) for spec in specs]
    tau = np.unique(np.concatenate(times))
    cells = max(spec.cells for spec in specs)
    zeta_keys = tuple(k for k in grid.keys if k in ZETA_KEYS)
    row_axis = ("cell" if zeta_keys else "zeta", cells)
    variables = (
        Variable("phi", grid.keys, True, (("tau", tau.size), row_axis)),
        Variable("zeta", zeta_keys, False, (row_axis,)),
    )
    placed = tuple(
        (np.searchsorted(tau, t), spec.cells) for t, spec in zip(times, specs, strict=True)
    )
    return Layout(grid, 1, "solution", variables, {"tau": ("tau", tau)}, placed, seeded=False)


def gate_layout(grid: Grid, replicas: int, gates: np.ndarray) -> Layout:
    """The layout of gate times at ``gates``."""
    axes = (("gate", gates.size),)
    variables = (
        Variable("steps", grid.keys, True, axes),
        Variable("tau", grid.keys, True, axes),
    )
    return Layout(grid, replicas, "gates", variables, {"gate": ("gate", gates)})


def empty_arrays(layout: Layout) -> dict[str, np.ndarray]:
    """Every variable of ``layout`` as a NaN array (the in-memory store)."""
    return {
        v.name: np.full(v.shape(layout.grid, layout.replicas), np.nan) for v in layout.variables
    }


def assemble(
    layout: Layout, arrays: dict[str, np.ndarray], seeds: np.ndarray, attrs: dict[str, Any]
) -> xarray.Dataset:
    """The sweep's Dataset from its stored arrays and task seeds."""
    import xarray as xr

    grid = layout.grid
    coords: dict[str, Any] = dict(zip(grid.keys, (list(v) for v in grid.values), strict=True))
    coords["replica"] = np.arange(layout.replicas)
    coords.update(layout.axis_coords)
    data: dict[str, Any] = {}
    for v in layout.variables:
        target = coords if not v.keys and not v.per_replica else data
        target[v.name] = (v.dims(), arrays[v.name])
    if layout.seeded:
        data["seed"] = ((*grid.keys, "replica"), seeds.reshape(*grid.shape, layout.replicas))
    return xr.Dataset(data, coords=coords, attrs=attrs)


def dataset_attrs(description: dict[str, Any]) -> dict[str, Any]:
    """The Dataset's attributes: the sweep's description (the base spec as JSON text) and
    the package version."""
    from .. import __version__

    attrs = {k: v for k, v in description.items() if k not in ("grid", "base", "gates", "format")}
    attrs["base"] = json.dumps(description["base"])
    attrs["seed_order"] = (
        "task (grid point p in C order over the grid keys, replica r) has seed "
        "SeedSequence(seed).spawn(points)[p].spawn(replicas)[r].generate_state(1, uint64)[0]"
    )
    attrs["kinsieve_version"] = __version__
    return {k: v for k, v in attrs.items() if v is not None}
