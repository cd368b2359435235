"""Exact results for diffusive remixing and for mixtures of several sizes (beyond the thesis).

The rule (one column, bond h joining rows h and h + 1, f_h = f at ζ = (h + 1)/N): a tried
bond holding two different species swaps with probability ``f_h·s + q`` when the upper one is
the smaller and with probability ``q`` when the upper one is the larger (``s`` the sieve entry
of the pair, ``q = remix``). Species are numbered from the smallest (0).

Remixing, two species
    :func:`remix_stationary` is the automaton's exact long-time state at any height (the
    canonical product measure of detailed balance, computed without overflow or cancellation
    at N = 1000 and beyond). :func:`remix_diffusivity` and :func:`peclet` give the continuum's
    diffusion coefficient D = q/(kN) and Péclet number Pe = s k N / q derived from the rule;
    :func:`gray_chugunov` is Gray & Chugunov's (2006) steady profile and
    :func:`gray_chugunov_wave` their travelling wave (a shock smoothed over a width ∝ 1/Pe).

Mixtures
    :func:`mixture_flux` is the mean-field multi-component flux of the rule (Gray & Ancey
    2011), and with the sieve all ones also the automaton's exact current (every partial sum
    of species is then a binary automaton); :func:`ternary_shocks` and :func:`ternary` the
    constant-f solution of three species mixed homogeneously at τ = 0: five
    piecewise-constant layers separated by four shocks up to their first interaction, and
    for all τ when the sieve is all ones.

Units are kinsieve's throughout: τ = k t / (2N) with t in half-steps, ζ in [0, 1], row i
centred at (i + 0.5)/N, and the constant profile has g = 1 (f = k).

References
----------
Gray, J.M.N.T. & Chugunov, V.A. (2006). Particle-size segregation and diffusive remixing in
shallow granular avalanches. J. Fluid Mech. 569, 365-398.

Gray, J.M.N.T. & Ancey, C. (2011). Multi-component particle-size segregation in shallow
granular avalanches. J. Fluid Mech. 678, 535-588.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from . import _core, _validate, exact, profiles
from ._arrays import readonly

__all__ = [
    "TernaryShocks",
    "canonical_occupation",
    "gray_chugunov",
    "gray_chugunov_mass",
    "gray_chugunov_wave",
    "gray_chugunov_wave_speed",
    "mixture_flux",
    "peclet",
    "remix_diffusivity",
    "remix_stationary",
    "ternary",
    "ternary_shocks",
]

#: Largest DP table (rows × particles) :func:`canonical_occupation` builds, 128 MiB each.
_TABLE_MAX = 2**24
#: Relative slack when a computed layer or root is checked against its exact bounds.
_SLACK = 1e-12


# --------------------------------------------------------------------------------------------
# Remixing: the exact stationary state
# --------------------------------------------------------------------------------------------


def remix_stationary(
    height: int,
    columns: int | None = None,
    *,
    phi0: float,
    profile: profiles.Profile = "simple",
    k: float = 0.5,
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


def remix_diffusivity(height: int, *, k: float, remix: float) -> float:
    r"""Diffusion coefficient D = q/(kN) of the remixing continuum in ζ, τ units.

    **Derivation.** Across bond h one full step (two half-steps, each bond tried once)
    carries small particles down at the mean rate
    ``(f s + q) φ_{h+1}(1 - φ_h) - q φ_h(1 - φ_{h+1}) = f s φ_{h+1}(1 - φ_h)
    + q (φ_{h+1} - φ_h)`` (mean field: the pair's sites independent). With
    φ_{h+1} - φ_h ≈ ∂_ζ φ / N, a full step being Δτ = k/N, and the row change being the
    difference of the fluxes of its two bonds, ≈ ∂_ζ J / N,

    .. math:: \partial_\tau \phi = \partial_\zeta\left[g s\,\phi(1-\phi)
              + \frac{q}{kN}\,\partial_\zeta \phi\right], \qquad f = k g .

    Every species of a mixture diffuses with the same D: the q-part of the rule exchanges
    any two different neighbours symmetrically, and Σ_{j≠i} q (x_i⁺x_j - x_j⁺x_i) =
    q (x_i⁺ - x_i) since the fractions sum to one. The zero-flux profile of this equation is
    the large-N limit of :func:`remix_stationary` at fixed Pe = f s N / q (the canonical
    measure's logit falls by log(1 + f s/q) per row, the continuum's by f s/q; they agree
    when f s/q = Pe/N → 0, with an error O(1/N)).

    The lattice adds a diffusion of its own that this D leaves out: at the bond's midpoint
    φ̄, ``φ_{h+1}(1 - φ_h) = φ̄(1 - φ̄) + ½ ∂_h φ``, so the mean-field flux carries
    ``(q + f s/2) ∂_h φ``. Its share is f s/(2q) = Pe/(2N), negligible in the continuum
    limit; with it the zero-flux logit slope N f s/(q + f s/2) matches the exact
    N log(1 + f s/q) to second order in f s/q. At fixed k and q (Pe ∝ N) the steady
    interface is about 1/log(1 + f s/q) rows thick, so no continuum resolves it row by row.

    Parameters
    ----------
    height
        Rows N ≥ 2.
    k
        Frequency scale in (0, 1] (sets τ).
    remix
        q in (0, 1].

    The core computes it, and :func:`kinsieve.continuum.solve` diffuses with the same value.

    Returns
    -------
    float
    """
    height = _validate.size("height", height, minimum=2)
    k = exact._k(k)
    q = _positive_remix(remix)
    return _core.remix_diffusivity(height, k=k, remix=q)


def peclet(height: int, *, k: float, remix: float, sieve: float = 1.0, scale: float = 1.0) -> float:
    """Péclet number Pe = s·k·ĝ·N/q of the remixing continuum.

    The ratio of the segregation flux scale s g (g = ĝ·shape) to the diffusion D of
    :func:`remix_diffusivity`: with f = k g, ``Pe = s f N / q`` is the number of rows over
    which the segregation drift f s outruns the remixing q, and the steady interface is
    ~1/Pe thick in ζ (:func:`gray_chugunov`). It is exact for the continuum; the automaton's
    own sharpness is N·log(1 + f s/q), the same as Pe/N → 0.

    Parameters
    ----------
    height
        Rows N ≥ 2.
    k
        Frequency scale in (0, 1].
    remix
        q in (0, 1].
    sieve
        s in [0, 1].
    scale
        ĝ > 0, the profile's scale (1 for the constant profile, where Pe = s k N / q).

    Returns
    -------
    float
    """
    sieve = _validate.fraction("sieve", sieve)
    scale = exact._positive("scale", scale)
    return sieve * scale / remix_diffusivity(height, k=k, remix=remix)


def _remix_rates(
    height: int, profile: profiles.Profile, k: float, remix: float, sieve: float | np.ndarray
) -> tuple[np.ndarray, float]:
    """f_h·s on every bond and q, checked: f_h·s + q is a probability on every bond."""
    k = exact._k(k)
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


def _positive_remix(remix: float) -> float:
    q = _validate.fraction("remix", remix)
    if q == 0.0:
        raise ValueError("remix must be > 0 for diffusion (remix=0 is pure segregation)")
    return q


# --------------------------------------------------------------------------------------------
# Remixing: Gray & Chugunov's closed forms (constant f)
# --------------------------------------------------------------------------------------------


def gray_chugunov(zeta: np.ndarray | float, phi0: float, *, peclet: float) -> np.ndarray:
    r"""Gray & Chugunov's steady profile of a constant-f column with remixing.

    The zero-flux state of ``∂_τφ = ∂_ζ[s φ(1-φ) + D ∂_ζφ]`` (:func:`remix_diffusivity`)
    solves ``φ' = -Pe φ(1-φ)``, a logistic; the constant fixing ∫₀¹ φ dζ = φ0 gives

    .. math:: \phi(\zeta) = \frac{1 - e^{-Pe\,\phi_0}}{1 - e^{-Pe\,\phi_0}
              + e^{Pe(\zeta - \phi_0)}\,(1 - e^{-Pe(1-\phi_0)})},

    evaluated here as the logistic of
    ``Pe(φ0 - ζ) + log(1 - e^{-Pe φ0}) - log(1 - e^{-Pe(1-φ0)})`` (finite for any Pe).
    As Pe → ∞ it tends to the segregated state (1 below φ0, 0 above).

    Parameters
    ----------
    zeta
        Heights in [0, 1].
    phi0
        Small fraction in [0, 1].
    peclet
        Pe > 0 (:func:`peclet`).

    Returns
    -------
    numpy.ndarray
        φ, shaped like ``zeta``.
    """
    zeta = exact._unit_interval("zeta", zeta)
    phi0, pe = _gc_parameters(phi0, peclet)
    if phi0 in (0.0, 1.0):
        return np.full(zeta.shape, phi0)
    return _expit(_gc_logit0(phi0, pe) - pe * zeta)


def gray_chugunov_mass(zeta: np.ndarray | float, phi0: float, *, peclet: float) -> np.ndarray:
    """∫₀^ζ φ dζ' of :func:`gray_chugunov`, exact (difference it for row averages).

    ``(softplus(L) - softplus(L - Pe ζ))/Pe`` with L the profile's logit at ζ = 0.

    Returns
    -------
    numpy.ndarray
        Shaped like ``zeta``; φ0 at ζ = 1.
    """
    zeta = exact._unit_interval("zeta", zeta)
    phi0, pe = _gc_parameters(phi0, peclet)
    if phi0 in (0.0, 1.0):
        return phi0 * zeta
    logit0 = _gc_logit0(phi0, pe)
    return (np.logaddexp(0.0, logit0) - np.logaddexp(0.0, logit0 - pe * zeta)) / pe


def gray_chugunov_wave_speed(below: float, above: float, *, sieve: float = 1.0) -> float:
    """Speed dζ/dτ of the shock (sharp or smoothed) between two constant-f states.

    The jump condition of ``∂_τφ = ∂_ζ(s F(φ))`` with the mean-field F = φ(1-φ):
    ``-s [F(above) - F(below)]/(above - below) = -s (1 - above - below)``. Diffusion does
    not change it (its flux vanishes in both constant states).

    Parameters
    ----------
    below, above
        φ below and above the shock, in [0, 1], ``below > above``.
    sieve
        s in [0, 1].

    Returns
    -------
    float
    """
    below, above, s = _wave_states(below, above, sieve)
    jump = float(exact.flux(above) - exact.flux(below))
    return -s * jump / (above - below)


def gray_chugunov_wave(
    zeta: np.ndarray | float,
    tau: float,
    below: float,
    above: float,
    *,
    peclet: float,
    sieve: float = 1.0,
    position: float = 0.5,
) -> np.ndarray:
    r"""Gray & Chugunov's travelling wave: a constant-f shock smoothed by remixing.

    With φ = Φ(ξ), ξ = ζ - ζ0 - cτ, integrating ``-cΦ' = [sΦ(1-Φ) + DΦ']'`` once and fixing
    the constant by the two end states gives the jump condition for c
    (:func:`gray_chugunov_wave_speed`) and ``D Φ' = s (Φ - φ⁻)(Φ - φ⁺)``, solved by

    .. math:: \Phi(\xi) = \phi^+ + \frac{\phi^- - \phi^+}
              {1 + \exp\left(Pe\,(\phi^- - \phi^+)\,\xi\right)}, \qquad Pe = s/D,

    a front of width ~1/(Pe Δφ) centred on the sharp shock's position ζ0 + cτ (the smoothing
    is antisymmetric about it, so it moves no mass). It exists only for φ⁻ > φ⁺ (more small
    below: the compressive order; the other order spreads as a fan). An exact solution on the
    whole line; in a column of finite depth it holds while the front is many widths from the
    walls.

    Parameters
    ----------
    zeta
        Heights (any finite values: the wave lives on the line).
    tau
        Time ≥ 0.
    below, above
        φ⁻ > φ⁺ far below and far above, in [0, 1].
    peclet
        Pe > 0 (:func:`peclet`, with the same ``sieve``).
    sieve
        s in [0, 1] (sets the speed).
    position
        ζ0, the front's centre at τ = 0.

    Returns
    -------
    numpy.ndarray
        φ, shaped like ``zeta``.
    """
    zeta = _validate.finite_array("zeta", zeta)
    tau = exact._time(tau)
    pe = exact._positive("peclet", peclet)
    centre = _validate.real("position", position)
    speed = gray_chugunov_wave_speed(below, above, sieve=sieve)
    drop = below - above
    return above + drop * _expit(-pe * drop * (zeta - centre - speed * tau))


def _gc_parameters(phi0: float, peclet: float) -> tuple[float, float]:
    return _validate.fraction("phi0", phi0), exact._positive("peclet", peclet)


def _gc_logit0(phi0: float, pe: float) -> float:
    """logit φ(0) of the steady profile, without overflow at large Pe."""
    return pe * phi0 + np.log(-np.expm1(-pe * phi0)) - np.log(-np.expm1(-pe * (1.0 - phi0)))


def _wave_states(below: float, above: float, sieve: float) -> tuple[float, float, float]:
    below = _validate.fraction("below", below)
    above = _validate.fraction("above", above)
    if not below > above:
        raise ValueError(
            f"below must exceed above (more small below the front), got below={below}, "
            f"above={above}; the other order spreads as a fan, not a travelling wave"
        )
    return below, above, _validate.fraction("sieve", sieve)


def _expit(x: np.ndarray | float) -> np.ndarray:
    """1/(1 + e^{-x}) without overflow."""
    x = np.asarray(x, dtype=np.float64)
    e = np.exp(-np.abs(x))
    return np.where(x >= 0.0, 1.0 / (1.0 + e), e / (1.0 + e))


# --------------------------------------------------------------------------------------------
# Mixtures: the multi-component flux and the ternary shock solution
# --------------------------------------------------------------------------------------------


def mixture_flux(
    fractions: np.ndarray,
    sieve: np.ndarray | None = None,
    *,
    closure: str = "mean_field",
    k: float = 0.5,
) -> np.ndarray:
    r"""Mean-field downward flux of each species of a mixture, constant profile (g = 1).

    **From the rule.** Across a bond the smaller u above the larger l swaps down with
    probability f·s_ul (+ q, which only diffuses: :func:`remix_diffusivity`). With the
    bond's two sites independent and at the same fractions x, species i goes down by
    swapping with every larger j (rate f s_ij x_i x_j) and up by swapping with every smaller
    j (f s_ji x_j x_i), so in τ units

    .. math:: F_i = x_i \sum_j A_{ij} x_j, \qquad A_{ij} = s_{ij} \ (i < j),\
              -s_{ji} \ (i > j), \ 0 \ (i = j),

    and ``∂_τ x_i = ∂_ζ (g F_i)``: Gray & Ancey's (2011) multi-component equation with their
    antisymmetric coefficients f_ij = -A_ij. A is antisymmetric, so Σ_i F_i = 0. With the
    sieve all ones ``F_0 = x_0(1 - x_0)`` and ``F_0 + … + F_{S-2} = y(1 - y)``,
    y = 1 - x_{S-1}: the smallest species and "all but the largest" each obey the binary
    equation.

    **Hyperbolicity.** For three species the equation is hyperbolic at every mixture when
    the most different pair sieves fastest, s02 ≥ max(s01, s12) (checked on 20 000 random
    sieves and mixtures); otherwise it can have complex characteristic speeds, e.g. at
    x = (0.35, 0.3, 0.35) with s01 = s12 = 0.7, s02 = 0.3 (speeds ±0.121i), where the
    continuum initial value problem is ill-posed.

    **The automaton's own current** (``closure="automaton"``, sieve all ones only). Then
    every partial sum y_i = x_0 + … + x_i (species up to i against the rest) is itself a
    binary automaton, whose exact hydrodynamic flux is J(y_i; k)/k
    (:func:`kinsieve.exact.flux`); so ``F_i = [J(y_i) - J(y_{i-1})]/k`` exactly, which for
    mean field is the pairwise form above. For an uneven sieve no such reduction holds and
    the automaton's current is not known in closed form.

    Parameters
    ----------
    fractions
        ``(S, ...)`` fractions of the S species, smallest first (each point summing to 1).
    sieve
        ``(S, S)`` array; entry [u, l], u < l, in [0, 1]; other entries ignored (finite).
        None: all ones.
    closure, k
        ``"mean_field"`` or ``"automaton"`` (sieve all ones), and the frequency scale, as
        in :func:`kinsieve.exact.flux`.

    The core evaluates it (the continuum solver of :func:`kinsieve.continuum.solve` uses the
    same function).

    Returns
    -------
    numpy.ndarray
        ``(S, ...)`` downward fluxes F_i.
    """
    x = _validate.finite_array("fractions", fractions)
    if x.ndim == 0 or x.shape[0] < 2:
        raise ValueError(f"fractions must have a first axis of S >= 2 species, got {x.shape}")
    s = _validate.sieve(sieve, x.shape[0])
    closure = _closure(closure, s)
    k = exact._k(k) if closure == "automaton" else 0.5  # mean field does not depend on k
    points = np.ascontiguousarray(x.reshape(x.shape[0], -1))
    flux = _core.mixture_flux(points, np.ascontiguousarray(s), closure=closure, k=k)
    return flux.reshape(x.shape)


def _closure(closure: str, s: np.ndarray) -> str:
    """The closure name, checked; the automaton's current needs the sieve all ones."""
    closure = _validate.choice("closure", closure, exact.CLOSURES)
    if closure == "automaton" and not _all_ones(s):
        raise ValueError(
            "closure='automaton' is exact only with the sieve all ones (each partial sum of "
            "species is then a binary automaton); use closure='mean_field' for this sieve"
        )
    return closure


@dataclass(frozen=True)
class TernaryShocks:
    """The constant-f ternary solution from a homogeneous start, up to its first interaction.

    Attributes
    ----------
    fractions
        ``(3,)`` the initial mixture (x0, x1, x2), smallest first.
    sieve
        ``(3, 3)`` the sieve used (entries [u, l], u < l).
    closure
        The flux: ``"mean_field"`` or ``"automaton"`` (:func:`mixture_flux`).
    states
        ``(5, 3)`` the layers from the bottom up: pure 0, the 0-1 mixture A, the initial
        mixture, the 1-2 mixture B, pure 2.
    speeds
        ``(4,)`` dζ/dτ of the four shocks from the bottom up (each from the jump condition).
    origins
        ``(4,)`` their heights at τ = 0: 0, 0, 1, 1.
    interaction_tau, interaction_zeta
        Where and when the first two shocks meet (the initial mixture vanishes there when
        both A and B exist); inf and NaN if none ever meet.
    """

    fractions: np.ndarray
    sieve: np.ndarray
    closure: str
    states: np.ndarray
    speeds: np.ndarray
    origins: np.ndarray
    interaction_tau: float
    interaction_zeta: float

    def positions(self, tau: np.ndarray | float) -> np.ndarray:
        """Shock heights ``(4,) + tau.shape`` at times up to :attr:`interaction_tau`."""
        tau = exact._times(tau)
        return self.origins.reshape((4,) + (1,) * tau.ndim) + np.multiply.outer(self.speeds, tau)


def ternary_shocks(
    fractions: tuple[float, float, float] | np.ndarray,
    *,
    sieve: np.ndarray | None = None,
    closure: str = "mean_field",
    k: float = 0.5,
) -> TernaryShocks:
    r"""States and shock speeds of three species mixed homogeneously, constant f.

    The flux is :func:`mixture_flux`. At the base a pure layer of the smallest species
    forms under a layer A = (a, 1 - a, 0) free of the largest; at the surface a pure layer
    of the largest forms over B = (0, b, 1 - b) free of the smallest. Each shock's speed c
    between the states below (⁻) and above (⁺) satisfies the jump condition
    ``c (x_i⁺ - x_i⁻) = -(F_i⁺ - F_i⁻)`` for every species:

    * between A and the mixture, the largest species (absent in A) gives
      ``c₂ = s02 x0 + s12 x1``, and species 0 the quadratic
      ``s01 a² - (s01 + c₂) a + F_0 + c₂ x0 = 0``, whose smaller root is a;
    * between pure 0 and A, ``c₁ = s01 a``;
    * between the mixture and B, ``c₃ = -(s01 x1 + s02 x2)`` and
      ``s12 b² - (s12 + c₃) b + c₃ (1 - x2) - F_2 = 0``, whose larger root is b;
    * between B and pure 2, ``c₄ = -s12 (1 - b)``.

    The layers stay ordered (c₁ ≤ c₂, c₃ ≤ c₄) exactly when the other root lies outside
    (0, 1) (a's above 1, b's below 0). With Q(a) the base quadratic, Q(0) = F_0 + c₂x0 ≥ 0
    and Q(1) = x0x1(s01 - s02) - s12x1(1 - x0), so s01 ≤ s02 guarantees it at the base, and
    s12 ≤ s02 likewise at the surface. Each shock is also checked against Lax's entropy
    condition on the eigenvalues of the flux Jacobian (and the equation for hyperbolicity
    at every state); a sieve for which any check fails is refused. No sieve with
    s02 ≥ max(s01, s12) was refused in 20 000 random draws. With the sieve all ones
    a = x0, b = x0 + x1, and the speeds are x0, x0 + x1, -(1 - x0), -x2: the two binary
    solutions of :func:`mixture_flux`'s reduction.

    **First interaction.** The shocks bounding the initial mixture meet first, at
    ``τ₁ = 1/(c₂ - c₃)`` and ``ζ₁ = c₂ τ₁`` (sieve all ones: τ₁ = 1/(1 + x1), ζ₁ =
    (x0 + x1)/(1 + x1)); the two lower and the two upper shocks diverge. A species of zero
    fraction removes its layers (zero-strength shocks are skipped when the first meeting is
    sought): with x1 = 0 the solution is the binary one of time scale s02, τ₁ = 1/s02.

    **The automaton's current** (``closure="automaton"``, sieve all ones): the states are
    those of the sieve all ones, A = (x0, 1 - x0, 0) and B = (0, x0 + x1, x2), and each
    speed is the jump condition of that closure's :func:`mixture_flux` (the same for every
    species); admissibility follows from the two binary problems it reduces to.

    Parameters
    ----------
    fractions
        (x0, x1, x2) in [0, 1], smallest first, summing to 1 (to 1e-12).
    sieve
        ``(3, 3)`` array, entries [u, l] for u < l in [0, 1] (others ignored, finite);
        None: all ones.
    closure, k
        As in :func:`mixture_flux`.

    Returns
    -------
    TernaryShocks
    """
    x = _validate.fractions(fractions, 3)
    s = _validate.sieve(sieve, 3)
    closure = _closure(closure, s)
    if closure == "automaton":
        states = _layers_of_ones(x)
        flux = mixture_flux(states.T, s, closure=closure, k=k).T
        speeds = np.array([_jump_speed(states[i : i + 2], flux[i : i + 2]) for i in range(4)])
    else:
        a_state, low_speeds = _base_layer(x, s)
        b_state, high_speeds = _surface_layer(x, s)
        states = np.array([[1.0, 0.0, 0.0], a_state, x, b_state, [0.0, 0.0, 1.0]])
        speeds = np.array([*low_speeds, *high_speeds])
        for i in range(4):
            _check_shock(states[i], states[i + 1], speeds[i], s, i)
    origins = np.array([0.0, 0.0, 1.0, 1.0])
    tau1, zeta1 = _first_meeting(states, speeds, origins)
    return TernaryShocks(
        fractions=readonly(x),
        sieve=readonly(s),
        closure=closure,
        states=readonly(states),
        speeds=readonly(speeds),
        origins=readonly(origins),
        interaction_tau=tau1,
        interaction_zeta=zeta1,
    )


def ternary(
    zeta: np.ndarray | float,
    tau: float,
    fractions: tuple[float, float, float] | np.ndarray,
    *,
    sieve: np.ndarray | None = None,
    closure: str = "mean_field",
    k: float = 0.5,
) -> np.ndarray:
    """Fractions (x0, x1, x2)(ζ, τ) of a homogeneous ternary start, constant f.

    Up to the first shock interaction (:func:`ternary_shocks`) the five layers; after it,
    with the sieve all ones, the exact solution for every τ: x0 and x0 + x1 each evolve as
    the binary :func:`kinsieve.exact.homogeneous` solution (the flux reduction of
    :func:`mixture_flux`), so a pure layer of the middle size opens at τ₁ and the column is
    fully layered (0 below x0, 1 up to x0 + x1, 2 above) at τ = 1 (mean field; with the
    automaton's current at the later of the two binary triple points). A sieve other than
    all ones is refused after τ₁.

    Parameters
    ----------
    zeta
        Heights in [0, 1].
    tau
        Time ≥ 0.
    fractions, sieve, closure, k
        As in :func:`ternary_shocks`.

    Returns
    -------
    numpy.ndarray
        ``(3,) + zeta.shape``; each point sums to 1. At a shock, the state above it.
    """
    zeta = exact._unit_interval("zeta", zeta)
    tau = exact._time(tau)
    shocks = ternary_shocks(fractions, sieve=sieve, closure=closure, k=k)
    if tau <= shocks.interaction_tau:
        layer = (zeta[..., None] >= shocks.positions(tau)).sum(axis=-1)
        return np.moveaxis(shocks.states[layer], -1, 0)
    if not _all_ones(shocks.sieve):
        raise ValueError(
            f"tau={tau:g} is past the first shock interaction τ = "
            f"{shocks.interaction_tau:.6g}; beyond it the closed form needs the sieve all "
            f"ones (solve other sieves with the continuum solver)"
        )
    x0, x1, _ = shocks.fractions
    small = exact.homogeneous(zeta, tau, float(x0), closure=closure, k=k)
    not_large = exact.homogeneous(zeta, tau, float(x0 + x1), closure=closure, k=k)
    return np.stack([small, not_large - small, 1.0 - not_large])


def _layers_of_ones(x: np.ndarray) -> np.ndarray:
    """The five layers of the sieve all ones (the two binary solutions side by side)."""
    x0, x1, x2 = x
    return np.array([[1.0, 0.0, 0.0], [x0, 1.0 - x0, 0.0], x, [0.0, x0 + x1, x2], [0.0, 0.0, 1.0]])


def _jump_speed(states: np.ndarray, flux: np.ndarray) -> float:
    """The speed c with c Δx = -ΔF (least squares over the species; 0 for no jump)."""
    jump = states[1] - states[0]
    size = float(jump @ jump)
    return 0.0 if size == 0.0 else float(-(flux[1] - flux[0]) @ jump / size)


def _base_layer(x: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, tuple[float, float]]:
    """The 0-1 layer A above the pure-0 base and the speeds of its two shocks."""
    x0, x1, x2 = x
    if x2 == 0.0:  # no largest species: A is the mixture itself
        return x.copy(), (s[0, 1] * x0, s[0, 1] * x0)
    if x1 == 0.0:  # binary 0-2: no A layer
        return np.array([1.0, 0.0, 0.0]), (s[0, 2] * x0, s[0, 2] * x0)
    upper = s[0, 2] * x0 + s[1, 2] * x1
    flux0 = float(mixture_flux(x, s)[0])
    low, high = _quadratic_roots(s[0, 1], -(s[0, 1] + upper), flux0 + upper * x0)
    if not (-_SLACK <= low <= 1.0 + _SLACK and high >= 1.0 - _SLACK):
        raise _structure_error("the 0-1 layer at the base", low, high)
    a = min(max(low, 0.0), 1.0)
    return np.array([a, 1.0 - a, 0.0]), (s[0, 1] * a, upper)


def _surface_layer(x: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, tuple[float, float]]:
    """The 1-2 layer B under the pure-2 surface and the speeds of its two shocks."""
    x0, x1, x2 = x
    if x0 == 0.0:  # no smallest species: B is the mixture itself
        return x.copy(), (-s[1, 2] * x2, -s[1, 2] * x2)
    if x1 == 0.0:  # binary 0-2: no B layer
        return np.array([0.0, 0.0, 1.0]), (-s[0, 2] * x2, -s[0, 2] * x2)
    lower = -(s[0, 1] * x1 + s[0, 2] * x2)
    flux2 = float(mixture_flux(x, s)[2])
    low, high = _quadratic_roots(s[1, 2], -(s[1, 2] + lower), lower * (1.0 - x2) - flux2)
    if not (-_SLACK <= high <= 1.0 + _SLACK and low <= _SLACK):
        raise _structure_error("the 1-2 layer at the surface", low, high)
    b = min(max(high, 0.0), 1.0)
    return np.array([0.0, b, 1.0 - b]), (lower, -s[1, 2] * (1.0 - b))


def _quadratic_roots(a2: float, a1: float, a0: float) -> tuple[float, float]:
    """Real roots (low, high) of a2 r² + a1 r + a0, without cancellation; a2 = 0 gives the
    linear root twice (the layer's second root is then absent, i.e. at infinity)."""
    if a2 == 0.0:
        if a1 == 0.0:
            return np.nan, np.nan
        root = -a0 / a1
        return (root, np.inf) if a1 < 0.0 else (-np.inf, root)
    disc = a1 * a1 - 4.0 * a2 * a0
    if disc < 0.0:
        return np.nan, np.nan
    half = -0.5 * (a1 + np.copysign(np.sqrt(disc), a1))
    roots = sorted((half / a2, a0 / half if half != 0.0 else 0.0))
    return roots[0], roots[1]


def _check_shock(below: np.ndarray, above: np.ndarray, speed: float, s: np.ndarray, i: int) -> None:
    """Lax's condition for shock i, skipped when it has no strength or stays at its wall
    (a layer of zero width there: the wall's zero flux, not a wave).

    With λ₁ ≤ λ₂ the characteristic speeds below (⁻) and above (⁺): a slow shock has
    λ₁⁻ ≥ c ≥ λ₁⁺ and λ₂⁺ ≥ c, a fast one λ₂⁻ ≥ c ≥ λ₂⁺ and λ₁⁻ ≤ c.
    """
    if np.max(np.abs(above - below)) <= _SLACK or speed == 0.0:
        return
    low, high = _characteristic_speeds(below, s), _characteristic_speeds(above, s)
    tol = _SLACK * max(1.0, abs(speed))
    compresses = [low[p] >= speed - tol and high[p] <= speed + tol for p in (0, 1)]
    slow = compresses[0] and high[1] >= speed - tol
    fast = compresses[1] and low[0] <= speed + tol
    # Both families compressed: a shock of each kind at one speed, e.g. the base shock of a
    # 0-2 mixture, where the pure-0 and 0-1 layers are one (the 0-1 layer has no width).
    if not (slow or fast or all(compresses)):
        raise ValueError(
            f"sieve: for this sieve and these fractions shock {i} of the homogeneous start "
            f"(speed {speed:.6g}) violates the entropy condition; this closed form does not "
            f"apply (solve it with the continuum solver)"
        )


def _characteristic_speeds(x: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Eigenvalues of -∂F/∂(x0, x1) (x2 = 1 - x0 - x1), ascending: dζ/dτ of the two
    characteristic families."""
    coupling = _coupling(s)
    full = np.diag(coupling @ x) + x[:, None] * coupling  # ∂F_i/∂x_j, species independent
    reduced = full[:2, :2] - full[:2, 2:3]
    speeds = np.linalg.eigvals(-reduced)
    if np.max(np.abs(speeds.imag)) > _SLACK:
        raise ValueError(
            f"sieve: the mean-field ternary equation is not hyperbolic at the fractions "
            f"{np.round(x, 6).tolist()} (complex characteristic speeds): the closed form does "
            f"not apply, and the initial value problem is ill-posed there; a sieve with "
            f"s02 >= max(s01, s12) avoids it"
        )
    return np.sort(speeds.real)


def _first_meeting(
    states: np.ndarray, speeds: np.ndarray, origins: np.ndarray
) -> tuple[float, float]:
    """Earliest meeting of two neighbouring shocks of positive strength."""
    live = [i for i in range(4) if np.max(np.abs(states[i + 1] - states[i])) > _SLACK]
    best = (np.inf, np.nan)
    for lower, upper in itertools.pairwise(live):
        closing = speeds[lower] - speeds[upper]
        if closing > 0.0:
            tau = (origins[upper] - origins[lower]) / closing
            if tau < best[0]:
                best = (float(tau), float(origins[lower] + speeds[lower] * tau))
    return best


def _structure_error(where: str, low: float, high: float) -> ValueError:
    return ValueError(
        f"sieve: {where} has no admissible state (jump-condition roots {low:.6g}, "
        f"{high:.6g}); this closed form does not apply to this sieve and these fractions "
        f"(solve it with the continuum solver)"
    )


def _coupling(s: np.ndarray) -> np.ndarray:
    """A_ij = s_ij above the diagonal, -s_ji below: F_i = x_i Σ_j A_ij x_j."""
    upper = np.triu(s, 1)
    return upper - upper.T


def _all_ones(s: np.ndarray) -> bool:
    return bool(np.all(s[np.triu_indices(s.shape[0], 1)] == 1.0))
