"""Closed forms for mixtures of several sizes (beyond the thesis).

Species are numbered from the smallest (0); the sieve entry [u, l], u < l, scales the rate at
which the smaller u above the larger l swaps down (the rule: :mod:`kinsieve.exact.remix`).

:func:`mixture_flux` is the mean-field multi-component flux of the rule (Gray & Ancey 2011),
and with the sieve all ones also the automaton's exact current (every partial sum of species
is then a binary automaton); :func:`ternary_shocks` and :func:`ternary` the constant-f
solution of three species mixed homogeneously at τ = 0: five piecewise-constant layers
separated by four shocks up to their first interaction, and for all τ when the sieve is all
ones.

Units are kinsieve's throughout: τ = k t / (2N) with t in half-steps, ζ in [0, 1], and the
constant profile has g = 1 (f = k).

References
----------
Gray, J.M.N.T. & Ancey, C. (2011). Multi-component particle-size segregation in shallow
granular avalanches. J. Fluid Mech. 678, 535-588.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .. import _core, _validate
from .._arrays import readonly
from ..profiles import DEFAULT_K
from ._checks import frequency_scale, one_time, times, unit_interval
from .binary import CLOSURES, homogeneous

#: Relative slack when a computed layer or root is checked against its exact bounds.
_SLACK = 1e-12


def mixture_flux(
    fractions: np.ndarray,
    sieve: np.ndarray | None = None,
    *,
    closure: str = "mean_field",
    k: float = DEFAULT_K,
) -> np.ndarray:
    r"""Mean-field downward flux of each species of a mixture, constant profile (g = 1).

    **From the rule.** Across a bond the smaller u above the larger l swaps down with
    probability f·s_ul (+ q, which only diffuses: :func:`kinsieve.exact.remix_diffusivity`).
    With the bond's two sites independent and at the same fractions x, species i goes down by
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
    k = frequency_scale(k) if closure == "automaton" else 0.5  # mean field does not depend on k
    points = np.ascontiguousarray(x.reshape(x.shape[0], -1))
    flux = _core.mixture_flux(points, np.ascontiguousarray(s), closure=closure, k=k)
    return flux.reshape(x.shape)


def _closure(closure: str, s: np.ndarray) -> str:
    """The closure name, checked; the automaton's current needs the sieve all ones."""
    closure = _validate.choice("closure", closure, CLOSURES)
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
        tau = times(tau)
        return self.origins.reshape((4,) + (1,) * tau.ndim) + np.multiply.outer(self.speeds, tau)


def ternary_shocks(
    fractions: tuple[float, float, float] | np.ndarray,
    *,
    sieve: np.ndarray | None = None,
    closure: str = "mean_field",
    k: float = DEFAULT_K,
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
    k: float = DEFAULT_K,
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
    zeta = unit_interval("zeta", zeta)
    tau = one_time(tau)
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
    small = homogeneous(zeta, tau, float(x0), closure=closure, k=k)
    not_large = homogeneous(zeta, tau, float(x0 + x1), closure=closure, k=k)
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
