"""The orthonormal Meixner functions and the leading minors of their Gram matrices.

The numerical kernel of the exact step law (item 0 of :mod:`kinsieve.continuum.finite_depth`,
:mod:`.step_law`): a forward recurrence for the functions' tail, a Lanczos basis that is stable
everywhere, and Gaussian elimination that reads every leading minor of one Gram matrix. Each
says where double precision runs out.
"""

from __future__ import annotations

import math

import numpy as np

#: A Meixner-ensemble probability below this ends the sum over particles.
_NEGLIGIBLE = 1e-13
#: Smallest log √w the stable Meixner basis keeps (double precision underflows below).
_UNDERFLOW = -700.0


def _log_weight(beta: int, q: float, sites: int) -> np.ndarray:
    """log of the normalised Meixner weight w(x) = C(x + β - 1, x) q^x (1 - q)^β, x < sites."""
    x = np.arange(max(sites - 1, 0), dtype=np.float64)
    steps = np.log((x + beta) / (x + 1.0)) + math.log(q)
    return beta * math.log1p(-q) + np.concatenate([[0.0], np.cumsum(steps)])


def _meixner_edge(beta: int, q: float, count: int) -> int:
    """A site beyond which the first ``count`` orthonormal Meixner functions are negligible:
    past the largest zero, (√(q (count + β)) + √count)² / (1 - q), by twelve of its
    fluctuation scales ((count + β)^{1/3} / (1 - q)) and forty decay lengths of q^x."""
    edge = (math.sqrt(q * (count + beta)) + math.sqrt(count)) ** 2 / (1.0 - q)
    return int(edge + (12.0 * (count + beta) ** (1.0 / 3.0) + 40.0) / (1.0 - q))


def _meixner_tail(beta: int, q: float, count: int, start: int) -> np.ndarray:
    """√w(x) p_n(x) for n < ``count`` and x from ``start`` to past the edge of the support:
    the orthonormal Meixner functions (Koekoek & Swarttouw's three-term recurrence).

    The recurrence runs forward in n at each x, which is stable where x lies above the
    ensemble's particles (there φ_n(x) grows with n); below them (a packed region) it is not,
    which is why only a tail is evaluated here."""
    end = max(start, _meixner_edge(beta, q, count)) + 1
    x = np.arange(start, end, dtype=np.float64)
    n = np.arange(count + 1, dtype=np.float64)
    a = (n + (n + beta) * q) / (1.0 - q)
    b = np.sqrt(n * (n + beta - 1.0) * q) / (1.0 - q)
    # p_n(x) is carried with a log scale per x (√w underflows and p_n overflows far out).
    scale = 0.5 * _log_weight(beta, q, end)[start:]
    phi = np.empty((count, x.size))
    previous, current = np.zeros(x.size), np.ones(x.size)
    for j in range(count):
        phi[j] = current * np.exp(np.minimum(scale, 0.0)) * np.exp(np.maximum(scale, 0.0))
        if j + 1 < count:
            previous, current = current, ((x - a[j]) * current - b[j] * previous) / b[j + 1]
            big = np.abs(current) > 1e100
            if np.any(big):
                previous[big] *= 1e-100
                current[big] *= 1e-100
                scale[big] += 100.0 * math.log(10.0)
    return phi


def _meixner_lanczos(beta: int, q: float, count: int) -> np.ndarray:
    """The first ``count`` orthonormal Meixner functions at every x of their support, by
    Lanczos on multiplication by x with full reorthogonalisation (stable everywhere, at
    count² × support cost). OverflowError where √w underflows on the support (beyond about
    170 particles at p = ½), where it would lose the functions' far part."""
    sites = _meixner_edge(beta, q, count) + 1
    x = np.arange(sites, dtype=np.float64)
    phi = np.empty((count, sites))
    half_log = 0.5 * _log_weight(beta, q, sites)
    if half_log.min() < _UNDERFLOW:
        raise OverflowError("the Meixner weight underflows on the support (too many particles)")
    start = np.exp(half_log)
    phi[0] = start / np.linalg.norm(start)
    for j in range(1, count):
        v = x * phi[j - 1]
        for _ in range(2):
            v -= phi[:j].T @ (phi[:j] @ v)
        phi[j] = v / np.linalg.norm(v)
    return phi


def _leading_minors(gram: np.ndarray) -> np.ndarray | None:
    """Determinants of the leading n × n blocks of a Gram matrix of orthonormal functions
    over part of their support, n = 1 … (Gaussian elimination without pivoting; zero once
    they fall below ``_NEGLIGIBLE``). Each pivot is a probability, in [0, 1]: None if one
    is not (to round-off) before the minors are negligible, the sign of lost precision."""
    a = np.array(gram, dtype=np.float64)
    out = np.zeros(a.shape[0])
    product = 1.0
    for j in range(a.shape[0]):
        pivot = a[j, j]
        if not -1e-9 <= pivot <= 1.0 + 1e-9:
            return None
        product *= min(max(pivot, 0.0), 1.0)
        out[j] = product
        if product < _NEGLIGIBLE:
            break
        a[j + 1 :, j + 1 :] -= np.outer(a[j + 1 :, j], a[j, j + 1 :]) / pivot
    return out
