"""Refuse, before allocating, work that cannot fit in this machine's memory."""

from __future__ import annotations

import os


def physical_memory() -> int | None:
    """Bytes of physical memory, or None where the platform does not say."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, OSError, ValueError):
        return None


def ensure_fits(what: str, needed: int, advice: str) -> None:
    """Raise MemoryError when ``needed`` bytes exceed physical memory."""
    available = physical_memory()
    if available is not None and needed > available:
        raise MemoryError(
            f"{what} would need {needed / 2**30:.1f} GiB but this machine has "
            f"{available / 2**30:.1f} GiB; {advice}"
        )
