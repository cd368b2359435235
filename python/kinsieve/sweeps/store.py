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

A task's values count only once its ``done`` flag is stored: reading a store (a partial one
too) gives NaN wherever no task marked done has written. Every chunk a finished task wrote
is stored (all-NaN ones too) with zstd's checksum of its content, so damage is found and
refused with a :class:`DamagedStoreError` naming the store and the part: a chunk missing
although its task is marked done (it would read as NaN, like a record never made), a chunk
whose bytes changed, an array's metadata or the description missing or unreadable.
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

from .._extras import install_hint
from .dataset import Layout, Variable
from .tasks import Result, Task

#: Group attribute holding the sweep's description.
DESCRIPTION = "kinsieve_sweep"
#: Version of the store layout; a store of another format is refused. Format 2 stores every
#: chunk a finished task wrote, all-NaN ones too, each with a checksum, so that a chunk gone
#: missing or changed is damage (format 1 left all-NaN chunks out).
FORMAT = 2
#: What to install for stores and Dask.
EXTRA_HINT = install_hint("dask")


#: Errors of reading a store that say nothing of what it holds: passed on as they are.
_NOT_DAMAGE = (MemoryError, PermissionError)


class DamagedStoreError(ValueError):
    """A sweep store that lost or garbled part of what it holds; the message names the store
    and the part (:attr:`store` is the store's path)."""

    def __init__(self, folder: Path, damage: str) -> None:
        self.store = str(folder)
        super().__init__(
            f"store {self.store!r} is damaged: {damage}. Run the sweep again with another "
            "store= path (or after deleting this one)"
        )


@dataclass
class Results:
    """The arrays a sweep writes into (numpy arrays in memory, or Zarr arrays) and its
    completion mask ``done`` (grid keys, replica); ``folder`` is the store's (None in
    memory), named when it is found damaged."""

    layout: Layout
    arrays: MutableMapping[str, Any]
    done: Any
    folder: Path | None = None

    def write(self, task: Task, result: Result) -> None:
        """Store a completed task's values, then mark it done (in that order, see above)."""
        layout = self.layout
        if layout.observe == "phi":
            _check_schedule(layout, task, result)
        for variable in layout.variables:
            cell = variable.cell(layout.grid, task.point, task.replica)
            block = self._block(variable, cell)
            block[layout.placement(variable.name, task.point)] = result[variable.name]
            self.arrays[variable.name][(*cell, Ellipsis)] = block
        self.done[(*task.point, task.replica)] = True

    def _block(self, variable: Variable, cell: tuple[int, ...]) -> np.ndarray:
        """A cell's values before a task writes into it. A variable with a value per replica
        gives the task a cell of its own: it starts from NaN, so that a chunk an unfinished
        run left damaged is replaced, not read. A shared cell keeps what other tasks wrote."""
        if variable.per_replica:
            return np.full([n for _, n in variable.axes], np.nan)
        part = None if self.folder is None else self._chunk(variable, cell)
        return np.array(self._get(variable.name, (*cell, Ellipsis), part))

    def done_mask(self) -> np.ndarray:
        """Which tasks are stored, ``(grid shape..., replicas)`` bool."""
        return np.asarray(self._get("done", Ellipsis), dtype=bool)

    def read(self) -> dict[str, np.ndarray]:
        """Every variable as a numpy array, NaN in every cell no task marked done wrote."""
        done = self.done_mask()
        return {
            v.name: self._read_written(v, written_cells(self.layout, v, done))
            for v in self.layout.variables
        }

    def check_chunks(self) -> None:
        """Refuse a store missing a chunk that a task marked done wrote: read, it would be NaN,
        like a record the run never made."""
        assert self.folder is not None, "only a store has chunks"
        done = self.done_mask()
        for variable in self.layout.variables:
            written = written_cells(self.layout, variable, done)
            for cell in np.ndindex(written.shape):
                if written[cell] and not (self.folder / self._chunk_key(variable, cell)).is_file():
                    raise DamagedStoreError(
                        self.folder,
                        f"{self._chunk(variable, cell)} is missing although its task is "
                        "marked done",
                    )

    def _read_written(self, variable: Variable, written: np.ndarray) -> np.ndarray:
        """A variable's values where a done task wrote them, NaN elsewhere. Read whole; when
        that fails, cell by cell, naming the first written cell that cannot be read (a damaged
        cell no done task wrote is left NaN: resuming rewrites it)."""
        try:
            values = np.array(self.arrays[variable.name][...], dtype=np.float64)
        except _NOT_DAMAGE:
            raise
        except Exception:
            if self.folder is None:
                raise
            values = self._read_cells(variable, written)
        trailing = (1,) * len(variable.axes)
        values[~np.broadcast_to(written.reshape(written.shape + trailing), values.shape)] = np.nan
        return values

    def _read_cells(self, variable: Variable, written: np.ndarray) -> np.ndarray:
        values = np.full(variable.shape(self.layout.grid, self.layout.replicas), np.nan)
        for cell in np.ndindex(written.shape):
            if written[cell]:
                values[cell] = self._get(variable.name, cell, self._chunk(variable, cell))
        return values

    def _get(self, name: str, selection: Any, part: str | None = None) -> Any:
        """``selection`` of the array ``name`` (``"done"`` or a variable); a store that cannot
        give it is damaged, and the error names ``part`` (by default the whole array)."""
        array = self.done if name == "done" else self.arrays[name]
        try:
            return np.asarray(array[selection])
        except _NOT_DAMAGE:
            raise
        except Exception as err:
            if self.folder is None:
                raise
            part = f"array {name!r}" if part is None else part
            raise DamagedStoreError(
                self.folder, f"{part} cannot be read ({type(err).__name__}: {err})"
            ) from err

    def _chunk_key(self, variable: Variable, cell: tuple[int, ...]) -> str:
        """The path, in the store, of the chunk of one cell (it holds the trailing axes)."""
        trailing = (0,) * len(variable.axes)
        key = self.arrays[variable.name].metadata.encode_chunk_key((*cell, *trailing))
        return f"{variable.name}/{key}"

    def _chunk(self, variable: Variable, cell: tuple[int, ...]) -> str:
        """A cell's chunk, named by its path and by the grid values (and replica) of the
        tasks that write it, as the Dataset labels them."""
        grid = dict(zip(self.layout.grid.keys, self.layout.grid.values, strict=True))
        labels = [f"{key}={grid[key][i]!r}" for key, i in zip(variable.keys, cell, strict=False)]
        if variable.per_replica:
            labels.append(f"replica {cell[len(variable.keys)]}")
        return f"chunk {self._chunk_key(variable, cell)} ({', '.join(labels) or 'every task'})"


def written_cells(layout: Layout, variable: Variable, done: np.ndarray) -> np.ndarray:
    """Which cells of ``variable`` some task marked done wrote: ``done`` (grid keys, replica)
    reduced over the axes the variable does not vary along. (A variable's keys keep the
    grid's order, so the axes left are its own, in order.)"""
    kept = {*variable.keys, *(("replica",) if variable.per_replica else ())}
    axes = [i for i, key in enumerate((*layout.grid.keys, "replica")) if key not in kept]
    return np.any(done, axis=tuple(axes))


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
    folder = Path(path)
    if not _exists(folder):
        _create(folder, layout, description)
    group = _open_group(folder, "r+")
    _check_description(folder, dict(group.attrs).get(DESCRIPTION), description)
    grid, replicas = layout.grid, layout.replicas
    arrays = {
        v.name: _member(group, folder, v.name, v.shape(grid, replicas)) for v in layout.variables
    }
    done = _member(group, folder, "done", (*grid.shape, replicas))
    results = Results(layout, arrays, done, folder)
    results.check_chunks()
    return results


def read_description(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The description of the sweep stored at ``path`` (ValueError if it holds none)."""
    folder = Path(path)
    if not _exists(folder):
        raise ValueError(f"store {str(folder)!r}: no sweep store there")
    description = dict(_open_group(folder, "r").attrs).get(DESCRIPTION)
    _check_format(folder, description)
    return dict(description)  # type: ignore[arg-type]  # _check_format: it is a dict


def stored_seed(path: str | os.PathLike[str]) -> int | None:
    """The root seed the sweep stored at ``path`` was run with; None where no store is yet."""
    if not _exists(Path(path)):
        return None
    seed = read_description(path).get("seed")
    return seed if isinstance(seed, int) else None


def _open_group(folder: Path, mode: str) -> Any:
    """The store's Zarr group; metadata that cannot be read is damage."""
    zarr = _zarr()
    try:
        return zarr.open_group(folder, mode=mode)
    except _NOT_DAMAGE:
        raise
    except Exception as err:
        raise DamagedStoreError(
            folder, f"its group metadata (zarr.json) cannot be read ({type(err).__name__}: {err})"
        ) from err


def _member(group: Any, folder: Path, name: str, shape: tuple[int, ...]) -> Any:
    """The array ``name`` of the store, of the sweep's ``shape``; anything else is damage."""
    zarr = _zarr()
    try:
        array = group[name]
    except KeyError:
        missing = f"array {name!r} is missing (no {name}/zarr.json)"
        raise DamagedStoreError(folder, missing) from None
    except _NOT_DAMAGE:
        raise
    except Exception as err:
        raise DamagedStoreError(
            folder, f"the metadata of array {name!r} cannot be read ({type(err).__name__}: {err})"
        ) from err
    if not isinstance(array, zarr.Array) or array.shape != shape:
        held = f"shape {array.shape}" if isinstance(array, zarr.Array) else "a group"
        raise DamagedStoreError(folder, f"{name!r} is {held}, the sweep's layout {shape}")
    # Zarr leaves out a chunk that is all fill value (NaN): a task that passed no gate would
    # then look like one whose chunk was deleted.
    return array.with_config({"write_empty_chunks": True})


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
    if (folder / "done" / "zarr.json").is_file():
        raise DamagedStoreError(folder, "its group metadata (zarr.json) is missing")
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
            compressors=_compressors(),
            dimension_names=v.dims(),
        )
    group.create_array(
        "done",
        shape=(*grid.shape, replicas),
        dtype="bool",
        chunks=(*(1 for _ in grid.shape), replicas),
        fill_value=False,
        compressors=_compressors(),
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


def _compressors() -> list[Any]:
    """Zstd, as Zarr compresses by default, with the checksum of each chunk's content: a
    chunk whose bytes changed is refused when read instead of decoding to other values."""
    from zarr.codecs import ZstdCodec

    return [ZstdCodec(level=0, checksum=True)]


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
    differences = _differences(_in_current_words(stored), current)
    if differences:
        raise ValueError(
            f"store {str(folder)!r} holds a different sweep: {'; '.join(differences)}. Pass "
            "the stored sweep's arguments to resume it, or another store= path"
        )


def _in_current_words(stored: dict[str, Any]) -> dict[str, Any]:
    """A stored description as this version writes it: a base's stored lattice names its
    number of species ``n_species``, where stores written before named it ``species``."""
    base = stored.get("base")
    if not isinstance(base, dict):
        return stored
    init = base.get("init")
    if not isinstance(init, dict) or "species" not in init or "n_species" in init:
        return stored
    renamed = {("n_species" if key == "species" else key): value for key, value in init.items()}
    return {**stored, "base": {**base, "init": renamed}}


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
