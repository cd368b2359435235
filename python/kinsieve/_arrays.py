"""Result arrays handed to users: read-only, so a result cannot change behind its back."""

from __future__ import annotations

import numpy as np


def readonly(array: np.ndarray) -> np.ndarray:
    """Mark ``array`` read-only in place and return it (no copy of an ndarray)."""
    array = np.asarray(array)
    array.flags.writeable = False
    return array
