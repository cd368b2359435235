"""Where a sweep's results go as tasks complete: in memory, or a Zarr store that resumes.

A store is a local Zarr (v3) folder holding one array per variable of the layout
(:mod:`kinsieve.sweeps.dataset`), one chunk per task, a completion mask ``done``, and the
sweep's description in the group attributes. Only the process that runs the sweep writes to
it, in this order for each completed task: its values, then its ``done`` flag. Zarr writes
every chunk under a temporary name and renames it into place, so a killed sweep leaves every
chunk either whole or absent, and a task counts as done only once all of its values are
stored. The store is built in a temporary folder and renamed into place, so it either exists
with its description or not at all. Opening it again with the same sweep resumes it (only
tasks not marked done run); a different sweep is refused, naming what differs. One sweep at
a time may write to a store: two processes resuming the same store would run tasks twice.
"""

from __future__ import annotations

import errno
import json
import os
import uuid
from collections.abc import MutableMapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .dataset import Layout
from .tasks import Result, Task

#: Group attribute holding the sweep's description.
DESCRIPTION = "kinsieve_sweep"
#: Version of the store layout; a store of another format is refused.
FORMAT = 1
#: What to install for stores and Dask.
EXTRA_HINT = 'pip install "kinsieve[dask]"'


@dataclass
class Results:
    """The arrays a sweep writes into (numpy arrays in memory, or Zarr arrays) and its
    completion mask ``done`` (grid keys, replica)."""

    layout: Layout
    arrays: MutableMapping[str, Any]
    done: Any

    def write(self, task: Task, result: Result) -> None:
        """Store a completed task's values, then mark it done (in that order, see above)."""
        layout = self.layout
        if layout.observe == "phi":
            _check_schedule(layout, task, result)
        for variable in layout.variables:
            cell = (*variable.cell(layout.grid, task.point, task.replica), Ellipsis)
            block = np.array(self.arrays[variable.name][cell])
            block[layout.placement(variable.name, task.point)] = result[variable.name]
            self.arrays[variable.name][cell] = block
        self.done[(*task.point, task.replica)] = True

    def done_mask(self) -> np.ndarray:
        """Which tasks are stored, ``(grid shape..., replicas)`` bool."""
        return np.asarray(self.done[...], dtype=bool)

    def read(self) -> dict[str, np.ndarray]:
        """Every variable as a numpy array."""
        return {name: np.asarray(array[...]) for name, array in self.arrays.items()}


def _check_schedule(layout: Layout, task: Task, result: Result) -> None:
    """A run must record exactly at the steps its layout planned for it."""
    steps = layout.axis_coords["step"][1]
    positions = layout.placement("tau", task.point)
    if not np.array_equal(steps[positions], result["step"]):
        raise RuntimeError(
            f"task at grid point {task.point}, replica {task.replica} recorded at other steps "
            "than its layout planned; this is a bug in kinsieve"
        )


def in_memory(layout: Layout) -> Results:
    """Results held in numpy arrays (``store=None``)."""
    from .dataset import empty_arrays

    shape = (*layout.grid.shape, layout.replicas)
    return Results(layout, empty_arrays(layout), np.zeros(shape, dtype=bool))


def open_store(
    path: str | os.PathLike[str], layout: Layout, description: dict[str, Any]
) -> Results:
    """The Zarr store at ``path`` for this sweep: created if absent, resumed if it holds the
    same sweep; a ValueError if it holds another one or is not a sweep store."""
    zarr = _zarr()
    folder = Path(path)
    if not _exists(folder):
        _create(folder, layout, description)
    group = zarr.open_group(folder, mode="r+")
    _check_description(folder, dict(group.attrs).get(DESCRIPTION), description)
    arrays = {v.name: group[v.name] for v in layout.variables}
    return Results(layout, arrays, group["done"])


def read_description(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The description of the sweep stored at ``path`` (ValueError if it holds none)."""
    zarr = _zarr()
    folder = Path(path)
    if not _exists(folder):
        raise ValueError(f"store {str(folder)!r}: no sweep store there")
    description = dict(zarr.open_group(folder, mode="r").attrs).get(DESCRIPTION)
    _check_format(folder, description)
    return dict(description)  # type: ignore[arg-type]  # _check_format: it is a dict


def _zarr() -> Any:
    try:
        import zarr
    except ImportError as err:
        raise ModuleNotFoundError(
            f"a sweep store needs zarr: {EXTRA_HINT} (or run with store=None)", name=err.name
        ) from None
    return zarr


def _exists(folder: Path) -> bool:
    """Whether ``folder`` holds a Zarr group; an empty folder is a place to create one."""
    if not folder.exists():
        return False
    if not folder.is_dir():
        raise ValueError(f"store {str(folder)!r} is a file; a sweep store is a folder")
    if (folder / "zarr.json").is_file():
        return True
    if any(folder.iterdir()):
        raise ValueError(
            f"store {str(folder)!r} is a folder that is not a Zarr store; pass a new path "
            "(or an empty folder) to start a sweep store there"
        )
    return False


def _refuse_if_created_meanwhile(folder: Path, err: OSError) -> None:
    """The rename fails when another run put its new store in place since this one looked:
    say so, rather than that a ``.part`` folder could not be renamed."""
    if err.errno in (errno.ENOTEMPTY, errno.EEXIST) and (folder / "zarr.json").is_file():
        raise ValueError(
            f"store {str(folder)!r} is being created by another run at the same time, and one "
            "sweep at a time may write to a store: call again once that run is done (this "
            "call then resumes or reads it), or pass another store= path"
        ) from None


def _create(folder: Path, layout: Layout, description: dict[str, Any]) -> None:
    """Build the store in a temporary folder beside ``folder``, then rename it into place."""
    from .. import __version__

    zarr = _zarr()
    folder.parent.mkdir(parents=True, exist_ok=True)
    building = folder.parent / f".{folder.name}.{uuid.uuid4().hex[:12]}.part"
    group = zarr.open_group(building, mode="w-")
    grid, replicas = layout.grid, layout.replicas
    for v in layout.variables:
        shape = v.shape(grid, replicas)
        lead = len(v.keys) + v.per_replica
        group.create_array(
            v.name,
            shape=shape,
            dtype="float64",
            chunks=(1,) * lead + shape[lead:],
            fill_value=np.nan,
            dimension_names=v.dims(),
        )
    group.create_array(
        "done",
        shape=(*grid.shape, replicas),
        dtype="bool",
        chunks=(*(1 for _ in grid.shape), replicas),
        fill_value=False,
        dimension_names=(*grid.keys, "replica"),
    )
    group.attrs.update({DESCRIPTION: description, "kinsieve_version": __version__})
    try:
        building.rename(folder)
    except OSError as err:
        import shutil

        shutil.rmtree(building, ignore_errors=True)
        _refuse_if_created_meanwhile(folder, err)
        raise


def _check_format(folder: Path, stored: Any) -> None:
    if not isinstance(stored, dict):
        raise ValueError(
            f"store {str(folder)!r} is a Zarr store but not a kinsieve sweep's; pass another path"
        )
    if stored.get("format") != FORMAT:
        raise ValueError(
            f"store {str(folder)!r} has sweep store format {stored.get('format')!r}; this "
            f"kinsieve reads format {FORMAT}: pass another path"
        )


def _check_description(folder: Path, stored: Any, description: dict[str, Any]) -> None:
    _check_format(folder, stored)
    current = json.loads(json.dumps(description))
    differences = _differences(stored, current)
    if differences:
        raise ValueError(
            f"store {str(folder)!r} holds a different sweep: {'; '.join(differences)}. Pass "
            "the stored sweep's arguments to resume it, or another store= path"
        )


def _differences(stored: dict[str, Any], current: dict[str, Any], prefix: str = "") -> list[str]:
    """Each entry that differs, as ``"name: X in the store, Y here"`` (tables entry by
    entry, so a changed base field is named ``base.k``)."""
    out = []
    for name in dict.fromkeys([*stored, *current]):
        old, new = stored.get(name), current.get(name)
        if old == new:
            continue
        if isinstance(old, dict) and isinstance(new, dict):
            out += _differences(old, new, f"{prefix}{name}.")
        else:
            out.append(f"{prefix}{name}: {_show(old)} in the store, {_show(new)} here")
    return out


def _show(value: Any) -> str:
    return json.dumps(value) if not isinstance(value, str) else repr(value)
