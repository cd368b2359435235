"""Files that are either complete or absent: write to a temporary name, then rename.

A group of files that belong together (a figure, its numbers and their sidecar) is written the
same way, all under temporary names first and then renamed together, so an interrupt never
leaves a new figure beside old numbers.
"""

from __future__ import annotations

import json
import os
import signal
import stat
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np

#: Resolution of PNG figures unless asked otherwise (print quality).
DEFAULT_DPI = 200
#: Figure formats matplotlib writes that this package offers.
FIGURE_FORMATS = ("png", "pdf", "svg")

#: Writes the content of one file into an open binary handle.
Writer = Callable[[IO[bytes]], object]


def _temporary(path: Path) -> Path:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
    os.close(fd)
    # mkstemp makes the file private; give it the permissions a plain open() would
    os.chmod(tmp, 0o666 & ~_umask())
    return Path(tmp)


def write_group(writers: dict[Path, Writer]) -> tuple[Path, ...]:
    """Write several files that belong together, replacing all of them or none.

    Every file is written under a temporary name first; only when all are complete are they
    renamed, with Ctrl-C held back during the renames (a few system calls) so that it cannot
    fall between two of them. On any exception while writing, every temporary file is removed
    and the old files are left as they were.
    """
    paths = tuple(Path(p) for p in writers)
    for path in paths:
        _check_replaceable(path)
        _make_parent(path)
    written: dict[Path, Path] = {}
    try:
        for path in paths:
            written[path] = _temporary(path)
            with open(written[path], "wb") as handle:
                writers[path](handle)
        for path in paths:
            _check_replaceable(path)  # again: something may have appeared there meanwhile
        with _sigint_held():
            for path, tmp in written.items():
                os.replace(tmp, path)
    except BaseException:
        for tmp in written.values():
            tmp.unlink(missing_ok=True)
        raise
    return paths


def target_path(path: str | os.PathLike[str]) -> Path:
    """``path`` as the file a ``save`` writes; an empty path (which would name the current
    folder) is a ValueError."""
    if not os.fspath(path):
        raise ValueError("save: the path is empty; give the name of the file to write")
    return Path(path)


#: What an existing path that is not a regular file is, by its file-type bits.
_NOT_REGULAR = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISLNK, "a symbolic link"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _check_replaceable(path: Path) -> None:
    """Refuse to write over anything at ``path`` but a regular file: a rename would replace a
    folder's entry, a device node, a FIFO or a symbolic link with a regular file. A symbolic
    link is not followed (its target is not written either): the caller saves to the target."""
    try:
        mode = os.lstat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return  # nothing to replace (a parent that is a file is named by _make_parent)
    if stat.S_ISREG(mode):
        return
    kind = next((name for test, name in _NOT_REGULAR if test(mode)), "not a regular file")
    advice = (
        f"; save to the file it points to ({os.path.realpath(path)}) or remove the link"
        if stat.S_ISLNK(mode)
        else "; only a regular file is replaced, so give another path"
    )
    raise OSError(f"{path}: exists and is {kind}{advice}")


def _make_parent(path: Path) -> None:
    """Create the folders above ``path``; a file where a folder must be is named."""
    existing = next((p for p in path.parents if p.exists() or p.is_symlink()), None)
    if existing is not None and not existing.is_dir():
        raise OSError(f"{path}: {existing} is a file, not a folder")
    path.parent.mkdir(parents=True, exist_ok=True)


@contextmanager
def _sigint_held() -> Iterator[None]:
    """Hold Ctrl-C (SIGINT) back until the block ends, then deliver it.

    The handler is swapped rather than the signal masked: a signal masked in this thread would
    still reach Python through any other thread.
    """
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield  # only the main thread receives KeyboardInterrupt
        return
    received: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda number, frame: received.append(number))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if received:
            signal.raise_signal(signal.SIGINT)


def ensure_writable_folder(path: str | Path, *, flag: str = "--out") -> Path:
    """Create the folder ``path`` if needed and prove it writable with a probe file.

    Called before any computing, so that a bad output folder costs nothing.

    Raises
    ------
    OSError
        With a one-line message naming ``flag`` and the folder: an existing file, a parent
        that is not a folder, no permission, a read-only file system.
    ValueError
        For an empty path, which ``Path`` would read as the current folder.
    """
    if not str(path):
        raise ValueError(f"{flag} is empty; give a folder (. for the current one)")
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise OSError(f"{flag} {folder}: exists and is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        _temporary(folder / "probe").unlink()
    except NotADirectoryError:
        raise OSError(f"{flag} {folder}: a parent of it is not a folder") from None
    except OSError as err:
        raise OSError(f"{flag} {folder}: cannot write there ({err.strerror or err})") from None
    return folder


@contextmanager
def output_folder(path: str | Path, *, flag: str = "--out") -> Iterator[Path]:
    """:func:`ensure_writable_folder`, undone when the work in the ``with`` block fails.

    The folders this call creates (``path`` and any missing parents) are removed again, innermost
    first, if the block raises while they are still empty, so a failed command leaves no empty
    output folder behind. A folder that existed before is never removed.
    """
    created = _missing_folders(Path(path)) if str(path) else []
    try:
        yield ensure_writable_folder(path, flag=flag)
    except BaseException:
        _remove_if_empty(created)
        raise


def _missing_folders(folder: Path) -> list[Path]:
    """``folder`` and its ancestors that do not exist yet, innermost first."""
    missing = []
    while not folder.exists() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    return missing


def _remove_if_empty(folders: list[Path]) -> None:
    """Remove each folder while it is empty, innermost first; stop at the first that is not."""
    for folder in folders:
        try:
            folder.rmdir()
        except OSError:
            return


def _umask() -> int:
    """The process's file-creation mask (reading it means setting it, so set it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def read_toml_text(path: Path, kind: str, error: type[ValueError] = ValueError) -> str:
    """The text of the ``kind`` file (a TOML format) at ``path``; a file that is not UTF-8
    raises ``error`` naming the file and the first bad byte, an unreadable one OSError."""
    raw = path.read_bytes()
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise error(
            f"{path.name}: not a {kind} file: byte {err.start} (0x{raw[err.start]:02x}) is not "
            f"UTF-8 text; {kind} files are TOML text"
        ) from None


def read_checkpoint(path: str | os.PathLike[str]) -> bytes:
    """The bytes of the checkpoint at ``path``; a file too large to read into the memory
    available is a MemoryError that says so (Python's own has no message)."""
    path = Path(path)
    try:
        return path.read_bytes()
    except MemoryError:
        size = path.stat().st_size
        raise MemoryError(
            f"reading the checkpoint {path} ({size / 2**20:.0f} MiB) needs more memory than is "
            "available; free some, or load it where more is free"
        ) from None


def write_bytes_with(path: Path, writer: Writer) -> Path:
    """Write ``path`` atomically with ``writer(handle)`` (a group of one file)."""
    return write_group({Path(path): writer})[0]


def figure_writer(figure: Any, fmt: str = "png", dpi: int = DEFAULT_DPI) -> Writer:
    """A writer of ``figure`` in ``fmt`` (one of :data:`FIGURE_FORMATS`; ``dpi`` for rasters)."""
    return lambda handle: figure.savefig(handle, format=fmt, dpi=dpi)


def npz_writer(arrays: dict[str, np.ndarray]) -> Writer:
    """A writer of ``arrays`` as a compressed ``.npz``."""
    # numpy's stub reads any ``**`` mapping as possibly holding its ``allow_pickle`` flag
    return lambda handle: np.savez_compressed(handle, **arrays)  # type: ignore[arg-type]


def json_writer(data: dict[str, Any]) -> Writer:
    """A writer of ``data`` as indented UTF-8 JSON."""
    text = json.dumps(data, indent=2, ensure_ascii=False, default=_plain) + "\n"
    return lambda handle: handle.write(text.encode("utf-8"))


def save_figure(figure: Any, path: Path, dpi: int = DEFAULT_DPI) -> Path:
    """Save a matplotlib figure as PNG, atomically."""
    return write_bytes_with(path, figure_writer(figure, "png", dpi))


def save_npz(arrays: dict[str, np.ndarray], path: Path) -> Path:
    """Save arrays to a compressed ``.npz``, atomically."""
    return write_bytes_with(path, npz_writer(arrays))


def save_json(data: dict[str, Any], path: Path) -> Path:
    """Save JSON (UTF-8, indented), atomically."""
    return write_bytes_with(path, json_writer(data))


def save_text(text: str, path: Path) -> Path:
    """Save UTF-8 text, atomically."""
    return write_bytes_with(path, lambda h: h.write(text.encode("utf-8")))


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple):
        return list(value)
    raise TypeError(f"cannot write {type(value).__name__} to JSON")
