"""The package's two searches: the first crossing of a level in samples, and bisection of an
increasing function. Every module that looks for either calls these."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def first_crossing(x: np.ndarray, values: np.ndarray, level: float) -> float:
    """First x at which ``values`` reaches ``level``, linear between samples; NaN if never.

    Parameters
    ----------
    x : (n,) array
        Increasing sample positions (times, usually).
    values : (n,) array
        The samples.
    level
        The level to reach (``values >= level``).

    Returns
    -------
    float
        ``x[0]`` when the first sample already reaches it.
    """
    values = np.asarray(values)
    hit = np.flatnonzero(values >= level)
    if hit.size == 0:
        return float("nan")
    i = int(hit[0])
    if i == 0:
        return float(x[0])
    v0, v1 = values[i - 1], values[i]
    weight = (level - v0) / (v1 - v0) if v1 > v0 else 1.0
    return float(x[i - 1] + weight * (x[i] - x[i - 1]))


def bracket_increasing(
    function: Callable[[np.ndarray], np.ndarray],
    targets: np.ndarray | float,
    *,
    lo: float = 0.0,
    hi: float = 1.0,
    iterations: int = 60,
) -> tuple[np.ndarray, np.ndarray]:
    """Bisect an increasing ``function`` on [lo, hi] for ``function(x) = target``, elementwise.

    After every halving ``function(low) < target <= function(high)`` wherever the target lies
    in the function's range on [lo, hi]; ``iterations`` halvings leave brackets of width
    ``(hi - lo) / 2**iterations``.

    Returns
    -------
    (low, high) : tuple of numpy.ndarray
        The final brackets, shaped like ``targets``.
    """
    shape = np.shape(targets)
    low = np.full(shape, lo, dtype=np.float64)
    high = np.full(shape, hi, dtype=np.float64)
    for _ in range(iterations):
        mid = 0.5 * (low + high)
        below = function(mid) < targets
        low = np.where(below, mid, low)
        high = np.where(below, high, mid)
    return low, high


def bisect_increasing(
    function: Callable[[np.ndarray], np.ndarray],
    targets: np.ndarray | float,
    *,
    lo: float = 0.0,
    hi: float = 1.0,
    iterations: int = 60,
) -> np.ndarray:
    """The x in [lo, hi] with ``function(x) = target`` of an increasing function: the middle
    of the brackets of :func:`bracket_increasing`."""
    low, high = bracket_increasing(function, targets, lo=lo, hi=hi, iterations=iterations)
    return 0.5 * (low + high)
