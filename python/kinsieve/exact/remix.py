"""The remixing automaton's exact long-time state, at any height (beyond the thesis).

The rule (one column, bond h joining rows h and h + 1, f_h = f at ζ = (h + 1)/N): a tried
bond holding two different species swaps with probability ``f_h·s + q`` when the upper one is
the smaller and with probability ``q`` when the upper one is the larger (``s`` the sieve entry
of the pair, ``q = remix``).

:func:`remix_stationary` is the canonical product measure of detailed balance, computed
without overflow or cancellation at N = 1000 and beyond by :func:`canonical_occupation`.

Units are kinsieve's throughout: ζ in [0, 1], row i centred at (i + 0.5)/N.
"""

from __future__ import annotations

import numpy as np

from .. import _core, _validate, profiles
from ._checks import frequency_scale

#: Largest DP table (rows × particles) :func:`canonical_occupation` builds, 128 MiB each.
_TABLE_MAX = 2**24


def remix_stationary(
    height: int,
    columns: int | None = None,
    *,
    phi0: float,
    profile: profiles.Profile = "simple",
    k: float = profiles.DEFAULT_K,
    remix: float,
    sieve: float | np.ndarray = 1.0,
) -> np.ndarray:
    r"""Exact long-time row fractions of small particles of the remixing automaton.

    **Detailed balance.** Take bond h (rows h, h + 1) with the smaller particle above and
    the larger below (configuration A) and the same column with the pair exchanged (B). One
    try of the bond moves A → B with probability p_h = f_h·s + q and B → A with probability
    q; every other configuration of the pair is left alone. A product weight
    π(config) ∝ Π_{small at h} w(h) satisfies π(A)·p_h = π(B)·q for every such pair exactly
    when

    .. math:: \frac{w(h+1)}{w(h)} = \frac{q}{f_h s + q},

    so π is invariant under the update of each bond. A half-step updates disjoint bonds (their
    kernels commute) and two half-steps try every bond once, so π is invariant under every
    half-step, whatever the parity order: the automaton is not reversible as a whole, yet π is
    its stationary state. A column keeps its particle count n, so π restricted to n small
    particles, the *canonical* measure

    .. math:: P(\text{small at } h_1, \dots, h_n) = \frac{w(h_1)\cdots w(h_n)}{e_n(w)},

    with e_n the elementary symmetric polynomial, is stationary. For 0 < q < 1 every
    exchange can happen and a try can leave the column alone, so the chain on the columns
    with n particles is irreducible and aperiodic and every start converges to it. (q = 1
    forces f·s = 0 and makes the rule a deterministic permutation that need not converge.)
    Row h is occupied with probability w(h)·e_{n-1}(w without h)/e_n(w), computed here from
    prefix and suffix tables of log e_m (:func:`canonical_occupation`): every term is
    positive, so no cancellation can occur, logarithms cannot overflow, and the weights are
    measured from the ground state so that rounding does not grow with the column.

    **The balanced start** fixes the count of each column: every column holds the same count,
    or the counts differ by one and the share of columns with the larger count is exactly the
    one the balanced initialiser places (the core's margins rule). The row fractions are the
    same mixture of the canonical profiles; their sum is the realised small fraction times
    ``height``.

    **Limits.** ``remix=0`` gives the q → 0 limit, the sorted column (n small at the bottom),
    which the q = 0 automaton reaches when f·s > 0 on every bond; with f = 0 (``"plug"``)
    and q > 0 every row holds n/N.

    Parameters
    ----------
    height
        Rows N ≥ 2.
    columns
        Columns of the balanced start whose counts to mix; None: every column holds
        ``round(phi0 * height)`` small particles.
    phi0
        Small fraction of the balanced start, in [0, 1].
    profile, k
        As in :func:`kinsieve.simulate` (f on bond h at ζ = (h + 1)/N).
    remix
        q in [0, 1] with f_h·s + q ≤ 1 on every bond.
    sieve
        s in [0, 1], or a 2 × 2 sieve array whose entry [0, 1] is s (the pair small above
        large).

    Returns
    -------
    numpy.ndarray
        ``(height,)`` float64, φ of each row, row 0 at the bottom.
    """
    height = _validate.size("height", height, minimum=2)
    phi0 = _validate.fraction("phi0", phi0)
    segregation, q = _remix_rates(height, profile, k, remix, sieve)
    counts, shares = _column_counts(height, columns, phi0)
    log_w = _log_weights(segregation, q) if q > 0.0 else None
    phi = np.zeros(height)
    for n, share in zip(counts, shares, strict=True):
        phi += share * (_sorted_column(height, n) if log_w is None else _occupation(log_w, n))
    return phi


def canonical_occupation(log_weights: np.ndarray | list[float], n: int) -> np.ndarray:
    """Occupation probabilities of the canonical measure of ``n`` particles on weighted sites.

    P(site h occupied) = w_h e_{n-1}(w without h) / e_n(w), evaluated in log space from
    prefix and suffix tables of log e_m, so that weights spanning thousands of orders of
    magnitude neither overflow nor cancel.

    Parameters
    ----------
    log_weights
        log w_h of each site (finite).
    n
        Particles, 0 ≤ n ≤ number of sites.

    Returns
    -------
    numpy.ndarray
        One probability per site; they sum to ``n``.
    """
    log_w = _validate.finite_array("log_weights", log_weights, ndim=1)
    n = _validate.integer("n", n, minimum=0, maximum=log_w.size)
    return _occupation(log_w, n)


def _remix_rates(
    height: int, profile: profiles.Profile, k: float, remix: float, sieve: float | np.ndarray
) -> tuple[np.ndarray, float]:
    """f_h·s on every bond and q, checked: f_h·s + q is a probability on every bond."""
    k = frequency_scale(k)
    q = _validate.fraction("remix", remix)
    s = (
        float(_validate.sieve(sieve, 2)[0, 1])
        if np.ndim(sieve) == 2
        else _validate.fraction("sieve", sieve)
    )
    segregation = profiles.bond_probabilities(profile, k, height, seed_compat=False) * s
    over = np.flatnonzero(segregation + q > 1.0)
    if over.size:
        h = over[0]
        raise ValueError(
            f"remix: f·sieve + remix must be at most 1 on every bond; bond {h} has "
            f"{segregation[h]:.6g} + {q:.6g}; lower remix, k or sieve"
        )
    if q == 0.0 and np.any(segregation == 0.0):
        raise ValueError(
            "remix=0 with f·sieve = 0 on a bond: that bond never moves a particle, so the "
            "long-time state depends on the start; give remix > 0"
        )
    return segregation, q


def _column_counts(height: int, columns: int | None, phi0: float) -> tuple[list[int], list[float]]:
    """The small counts of the balanced start's columns and the share of columns with each."""
    if columns is None:
        columns = 1  # the margins of one column: round(phi0 * height) small particles
    else:
        columns = _validate.size("columns", columns, minimum=1)
        _core.check_shape(height, columns)
    _, col_sums = _core.balanced_margins(height, columns, phi0)
    counts, tallies = np.unique(col_sums, return_counts=True)
    return [int(n) for n in counts], [int(t) / columns for t in tallies]


def _log_weights(segregation: np.ndarray, q: float) -> np.ndarray:
    """log w(h), w(0) = 1, log w(h+1) - log w(h) = -log(1 + f_h s/q)."""
    with np.errstate(over="ignore"):
        ratio = segregation / q
    finite = np.isfinite(ratio)
    step = np.empty_like(ratio)
    step[finite] = -np.log1p(ratio[finite])
    # f s/q overflows only for a subnormal q; log q - log(f s + q) is then still exact.
    step[~finite] = np.log(q) - np.log(segregation[~finite] + q)
    return np.concatenate(([0.0], np.cumsum(step)))


def _log_elementary_table(log_occupied: np.ndarray, log_empty: np.ndarray, n: int) -> np.ndarray:
    """T[j, m] = log of the total weight of sites 0 … j-1 holding m particles, a site h
    weighing ``exp(log_occupied[h])`` when occupied and ``exp(log_empty[h])`` when empty
    (-inf where no such arrangement exists)."""
    table = np.full((log_occupied.size + 1, n + 1), -np.inf)
    table[0, 0] = 0.0
    for j, (occupied, empty) in enumerate(zip(log_occupied, log_empty, strict=True)):
        table[j + 1, 0] = table[j, 0] + empty
        table[j + 1, 1:] = np.logaddexp(table[j, 1:] + empty, table[j, :-1] + occupied)
    return table


def _occupation(log_w: np.ndarray, n: int) -> np.ndarray:
    """P(site h occupied) of the canonical measure of n particles (see canonical_occupation).

    The weights are first measured from the ground state: with the n heaviest sites filled
    and μ a level between the n-th and (n+1)-th log weight, a filled heavy site weighs 1
    and an empty one e^{μ - log w}, an empty light site 1 and a filled one e^{log w - μ}.
    Every configuration of n particles changes weight by the same factor, so the measure is
    unchanged, but now every factor is at most 1 and the ground state weighs exactly 1: the
    logarithms that matter stay of order one, and their rounding does not grow with the
    column (in plain log space it grows like the total log weight, ~N² f s/q).
    """
    sites = log_w.size
    if n == 0:
        return np.zeros(sites)
    if n == sites:
        return np.ones(sites)
    if sites * (n + 1) > _TABLE_MAX:
        raise MemoryError(
            f"height: the exact stationary state of {n} particles on {sites} rows needs "
            f"{sites * (n + 1)} table entries (limit {_TABLE_MAX}); use fewer rows"
        )
    order = np.argsort(-log_w, kind="stable")
    heavy = np.zeros(sites, dtype=bool)
    heavy[order[:n]] = True
    level = 0.5 * (log_w[order[n - 1]] + log_w[order[n]])
    log_occupied = np.where(heavy, 0.0, log_w - level)
    log_empty = np.where(heavy, level - log_w, 0.0)
    prefix = _log_elementary_table(log_occupied, log_empty, n)
    suffix = _log_elementary_table(log_occupied[::-1], log_empty[::-1], n)
    # Site h: a of the other n - 1 particles below it (prefix row h), n - 1 - a above it
    # (suffix over the sites h + 1 … of which there are sites - 1 - h).
    terms = prefix[:sites, :n] + suffix[sites - 1 :: -1, n - 1 :: -1]
    peak = terms.max(axis=1)
    log_others = peak + np.log(np.exp(terms - peak[:, None]).sum(axis=1))
    return np.clip(np.exp(log_occupied + log_others - prefix[sites, n]), 0.0, 1.0)


def _sorted_column(height: int, n: int) -> np.ndarray:
    return (np.arange(height) < n).astype(np.float64)
