"""Files that are either complete or absent: write to a temporary name, then rename."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np


@contextmanager
def atomic_path(path: Path) -> Iterator[IO[bytes]]:
    """Yield a binary file in ``path``'s folder; on success it replaces ``path``.

    On any exception (Ctrl-C included) the temporary file is removed and ``path`` is left as
    it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
    try:
        with os.fdopen(fd, "wb") as handle:
            yield handle
        # mkstemp makes the file private; give it the permissions a plain open() would
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _umask() -> int:
    """The process's file-creation mask (reading it means setting it, so set it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_bytes_with(path: Path, writer: Callable[[IO[bytes]], None]) -> Path:
    """Write ``path`` atomically with ``writer(handle)``."""
    with atomic_path(path) as handle:
        writer(handle)
    return Path(path)


def save_figure(figure: Any, path: Path, dpi: int = 110) -> Path:
    """Save a matplotlib figure as PNG, atomically."""
    return write_bytes_with(path, lambda h: figure.savefig(h, format="png", dpi=dpi))


def save_npz(arrays: dict[str, np.ndarray], path: Path) -> Path:
    """Save arrays to a compressed ``.npz``, atomically."""
    return write_bytes_with(path, lambda h: np.savez_compressed(h, **arrays))


def save_json(data: dict[str, Any], path: Path) -> Path:
    """Save JSON (UTF-8, indented), atomically."""
    text = json.dumps(data, indent=2, ensure_ascii=False, default=_plain) + "\n"
    return write_bytes_with(path, lambda h: h.write(text.encode("utf-8")))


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
