"""The exact law of a step at constant f (item 0 of :mod:`kinsieve.continuum.finite_depth`).

From a step (small above large) the brick-wall TASEP is last-passage percolation, whose law is
Johansson's Meixner ensemble: the mean number of small particles below a bond of an infinite
column (:func:`step_mean_crossed`) and of a closed one (:func:`column_step_mean`), exact at
every N, and a closed column's mean profile on the solver's cells when the start is such a step
and its cost and precision are within reach.
"""

from __future__ import annotations

import numpy as np

from ... import _core
from ..._arrays import readonly
from ...exact import current_law, tasep_current
from ...timescale import steps_of_tau
from .meixner import _NEGLIGIBLE, _leading_minors, _meixner_edge, _meixner_lanczos, _meixner_tail

#: Work (floating-point operations, roughly) above which a step start takes the fan model.
_EXACT_BUDGET = 3e10
#: Entries of outer products held at once when the Gram matrices are summed.
_GRAM_BLOCK = 1 << 21


def step_mean_crossed(bond: int, half_steps: int, p: float, first: int = 1) -> float:
    """Exact mean number of particles below ``bond`` of a column's TASEP started from a step.

    All sites above the step are small (particles), all below large (holes), the column
    infinite; ``bond`` counts bonds down from the step's (0; negative above it), after
    ``half_steps`` half-steps of the brick-wall update with hop probability p; the step's bond
    is first updated at half-step ``first`` (1 or 2; the automaton's columns alternate).

    Particle i (counted from the front) makes its j-th hop across the bond shared with hole j.
    That bond is tried at the first half-step after both (i, j-1) and (i-1, j) have happened
    (both sit on bonds of the other parity), then every full step, each try succeeding with
    probability p. So the hop's half-step is ``G(i, j) = first - 1 + (i + j - 1) + 2 L(i, j)``
    with L the last-passage time of i.i.d. geometric weights P(w) = p (1-p)^w, and
    ``P(L(M, n) ≤ l)`` (M ≥ n) is the probability that the largest of n particles of the
    Meixner ensemble with weight C(x + M - n, x) (1-p)^x is below l + n (Johansson 2000,
    Prop. 1.3): the Gram determinant over x < l + n of its first n orthonormal functions.
    The particles below ``bond`` are those with G(i, i + bond) ≤ half_steps; the cut l + n is
    the same for every i, so one Gram matrix gives every i through its leading minors.
    """
    above = max(-bond, 0)
    sites = (half_steps - first - bond) // 2 + 1 - above
    if sites <= 0 or p <= 0.0:
        return float(above)
    if p >= 1.0:
        # Deterministic: G(i, j) = first - 1 + i + j - 1, every try succeeds.
        return float(above + max(0, (half_steps - first - bond) // 2 + 1 - above))
    # No more than ``sites`` particles can pass (L ≥ 0); start from the hydrodynamic count.
    steps = 0.5 * half_steps
    density = float(_fan_density(np.array([bond / steps]), p)[0])
    hydro = steps * float(tasep_current(density, p)) - bond * density - above
    count = min(sites, int(hydro + 8.0 * steps ** (1.0 / 3.0)) + 16)
    beta, q = abs(bond) + 1, 1.0 - p
    while True:
        # P(largest < cut) = det(1 - T) with T the Gram matrix of the tail x ≥ cut.
        tail = _meixner_tail(beta, q, count, sites)
        minors = _leading_minors(np.eye(count) - tail @ tail.T)
        if minors is None:
            # The tail recurrence lost stability (x = cut lies in a packed region): take the
            # stable basis and the Gram matrix of the head x < cut instead.
            head = _meixner_lanczos(beta, q, count)[:, :sites]
            minors = _leading_minors(head @ head.T)
            assert minors is not None
        if minors[-1] < _NEGLIGIBLE or count == sites:
            return float(above + minors.sum())
        count = min(sites, 2 * count)


def column_step_mean(height: int, small: int, p: float, half_steps: np.ndarray) -> np.ndarray:
    """Exact ensemble mean of a closed column of ``height`` sites started from a step.

    The top ``small`` sites hold small particles, the rest large; every bond hops with
    probability p (constant f). Returns, for each entry T of ``half_steps`` (integers ≥ 0),
    the mean number of small particles below each bond y = 0 … height (an array of shape
    ``(len(half_steps), height + 1)``), averaged over the two parities of the first update
    (the automaton's columns alternate them).

    The walls add no constraint to the last-passage picture of :func:`step_mean_crossed`:
    a closed column is the same geometric last-passage percolation restricted to particle
    i ≤ ``small`` and hole j ≤ ``height - small``, so the mean below bond y is the infinite
    step's sum over minors truncated at min(i, j) ≤ ``cap`` — exact at every N.
    """
    half_steps = np.asarray(half_steps, dtype=np.int64)
    large = height - small
    q = 1.0 - p
    out = np.zeros((half_steps.size, height + 1))
    for y in range(height + 1):
        bond = large - y
        above = max(-bond, 0)
        cap = min(small - above, large - max(bond, 0))
        out[:, y] = above
        if cap <= 0 or p <= 0.0:
            continue
        sites = np.stack([(half_steps - first - bond) // 2 + 1 - above for first in (1, 2)])
        if p >= 1.0:
            out[:, y] += 0.5 * np.clip(sites, 0, cap).sum(axis=0)
        else:
            sums = _truncated_minor_sums(abs(bond) + 1, q, cap, sites.ravel())
            out[:, y] += 0.5 * sums.reshape(2, -1).sum(axis=0)
    return out


def _truncated_minor_sums(beta: int, q: float, cap: int, sites: np.ndarray) -> np.ndarray:
    """Σ_{n ≤ cap} P(largest of n Meixner particles < sites), for each entry of ``sites``:
    the leading minors of the Gram matrices of the first ``cap`` orthonormal functions over
    x < sites, from one Lanczos basis and batched Cholesky factorisations."""
    out = np.zeros(sites.size)
    if not np.any(sites > 0):
        return out
    phi = _meixner_lanczos(beta, q, cap)
    # Beyond the support every cut sees the whole (orthonormal) functions.
    sites = np.minimum(sites, phi.shape[1])
    needed = np.unique(sites[sites > 0])
    # Gram matrices at every cut: running sums of the outer products φ(x) φ(x)ᵀ, in blocks
    # of x small enough to keep memory bounded.
    grams = np.empty((needed.size, cap, cap))
    running = np.zeros((cap, cap))
    block = max(1, _GRAM_BLOCK // (cap * cap))
    for lo in range(0, int(needed[-1]), block):
        hi = min(lo + block, int(needed[-1]))
        part = phi[:, lo:hi].T
        cumulative = running + np.cumsum(part[:, :, None] * part[:, None, :], axis=0)
        inside = (needed > lo) & (needed <= hi)
        grams[inside] = cumulative[needed[inside] - lo - 1]
        running = cumulative[-1]
    # Jitter keeps the factorisation defined where the minors have underflowed to zero.
    stacked = grams + _NEGLIGIBLE * np.eye(cap)
    diagonal = np.diagonal(np.linalg.cholesky(stacked), axis1=1, axis2=2)
    sums = np.cumprod(np.minimum(diagonal**2, 1.0), axis=1).sum(axis=1)
    inside = sites > 0
    out[inside] = sums[np.searchsorted(needed, sites[inside])]
    return out


def _fan_density(speed: np.ndarray, p: float) -> np.ndarray:
    """The density ρ of a step's fan on the ray of speed J'(ρ) (0 or 1 outside the fan)."""
    lo, hi = np.zeros_like(speed), np.ones_like(speed)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        faster = current_law(_core.tasep_current_slope, mid, p) > speed
        lo, hi = np.where(faster, mid, lo), np.where(faster, hi, mid)
    return 0.5 * (lo + hi)


def _step_small_count(start: np.ndarray, f: np.ndarray, height: int) -> int | None:
    """The number of small sites of ``start`` if it is a step the exact law covers (small
    above large, its level on a site boundary of the ``height`` rows, f constant), else None."""
    if f.size == 0 or not np.all(f == f[0]):
        return None
    cells = start.size
    small = float(start.sum()) / cells * height
    count = round(small)
    if abs(small - count) > 1e-9 or not 0 < count < height:
        return None
    edges = np.linspace(0.0, 1.0, cells + 1)
    step = np.clip((edges[1:] - np.maximum(edges[:-1], 1.0 - count / height)) * cells, 0.0, 1.0)
    return count if np.allclose(start, step, rtol=0.0, atol=1e-12) else None


def _exact_step(
    small: int, p: float, k: float, cells: int, times: np.ndarray, height: int
) -> np.ndarray:
    """:func:`column_step_mean` at ``times`` (linear in time between half-steps), as cell
    averages of ``cells`` equal cells (φ constant on each row). OverflowError when its
    estimated work (Lanczos bases and factorisations, about ``_EXACT_BUDGET`` floating-point
    operations or more: a thick layer in a deep column) or its precision is out of reach."""
    half_steps = steps_of_tau(times, k, height)
    cap = min(small, height - small)
    # Without hops (p = 0) nothing moves and the law is the start's: no Meixner support.
    support = _meixner_edge(1, 1.0 - p, cap) if p > 0.0 else 0
    work = (height + 1) * (2.0 * cap * cap * support + 2.0 * times.size * cap**3)
    if work > _EXACT_BUDGET:
        raise OverflowError("the exact step law would cost more than the budget")
    below = np.floor(half_steps).astype(np.int64)
    weight = (half_steps - below)[:, None]
    means = _cached_step_means(height, small, p, np.concatenate([below, below + 1]))
    h = (1.0 - weight) * means[: times.size] + weight * means[times.size :]
    edges = np.linspace(0.0, height, cells + 1)
    rows = np.arange(height + 1, dtype=np.float64)
    mass = np.stack([np.interp(edges, rows, row) for row in h]) / height
    return np.clip(np.diff(mass, axis=1) * cells, 0.0, 1.0)


#: Exact step means already computed, by (height, small, p) then half-step.
_STEP_MEANS: dict[tuple[int, int, float], dict[int, np.ndarray]] = {}


#: Rows of :data:`_STEP_MEANS` kept before it is emptied.
_STEP_MEANS_ROWS = 20_000


def _cached_step_means(height: int, small: int, p: float, half_steps: np.ndarray) -> np.ndarray:
    """:func:`column_step_mean` rows, each half-step computed once per process."""
    key = (height, small, p)
    if sum(len(v) for v in _STEP_MEANS.values()) > _STEP_MEANS_ROWS:
        _STEP_MEANS.clear()
    known = _STEP_MEANS.setdefault(key, {})
    missing = np.array(sorted(set(half_steps.tolist()) - known.keys()), dtype=np.int64)
    if missing.size:
        for t, row in zip(
            missing.tolist(), column_step_mean(height, small, p, missing), strict=True
        ):
            known[t] = readonly(row)
    return np.stack([known[t] for t in half_steps.tolist()])
