"""The ensemble mean of an automaton of finite depth N: the exact-current continuum plus its
leading finite-N corrections, each derived from the rule (nothing is fitted to automaton runs).

:func:`kinsieve.continuum.solve` with ``closure="automaton", height=N`` calls :func:`solve`.
Each column is a totally asymmetric exclusion process (small = particle hopping down into
holes = large) with the sublattice-parallel (brick-wall) update and hop probability p = f(ζ)
per tried bond. Its N → ∞ limit is ``∂φ/∂τ = ∂_ζ [J(φ; f)/k]`` with the exact current
J(ρ, p) = [(2-p) - √((2-p)² - 4p²ρ(1-ρ))]/p per bond per full step (see
``rust/kinsieve-core/src/continuum/flux.rs``); τ = k t/(2N), one full step is Δτ = k/N.
At finite N the ensemble mean is exact for one family of starts (item 0); otherwise three
effects change it and the model adds each at leading order. The O(1/N) wall layers come
out of them (the Gaussian mass reflected at a wall, a fan's excess handed to the pure layer
at a wall).

0. The exact law of a step at constant f (:func:`column_step_mean`). From a step (small
   above, large below: ``init="layered"``, or a gate's contaminant layer) the brick-wall
   TASEP is last-passage percolation: particle i (from the front) makes its j-th hop across
   the bond it shares with hole j, tried at the first half-step after hops (i, j-1) and
   (i-1, j) (both on bonds of the other parity) and then every full step, each try
   succeeding with probability p. So the hop comes at half-step
   ``first - 1 + (i + j - 1) + 2 L(i, j)``, L the last-passage time of i.i.d. geometric
   weights P(w) = p (1-p)^w, whose law is the largest particle of Johansson's Meixner
   ensemble (Johansson 2000, Prop. 1.3). The mean number of small particles below a bond is
   a sum of such probabilities, all with one cut, so the leading minors of one Gram matrix
   of orthonormal Meixner functions give them all (:func:`step_mean_crossed`). The walls of
   a closed column add no constraint: they only end the sum at the last particle and the
   last hole. The columns of the automaton alternate the parity of the first update
   (``first`` = 1, 2), and the model averages the two. Between half-steps the mean is
   interpolated linearly in time. This is exact at every N, with nothing to approximate;
   where its cost (about ``_EXACT_BUDGET`` operations: a thick layer in a deep column) or
   double precision (the Meixner weight underflows past about 170 particles) is out of
   reach, the step takes item 2 instead.

1. Shock wandering from the random start (Ferrari & Fontes 1994; Derrida, Lebowitz & Speer
   1997). The balanced start fixes n = round(φ0 N) small particles per column, uniformly
   arranged, so the number in y sites is hypergeometric with variance
   y φ0(1-φ0)(N-y)/(N-1). Write h(ζ, τ) = ∫₀^ζ φ for the mass below ζ; it obeys
   ``h_τ = F(h_ζ, ζ)`` with F = J/k and h = 0 at the base, h = φ0 at the top (no flux through
   the walls). A small perturbation δh of the start is carried unchanged along the
   characteristics dζ/dτ = -∂F/∂φ (linearise the equation: ``δh_τ = F_φ δh_ζ``). At a shock
   between ρ⁻ (below) and ρ⁺ (above) h stays continuous, so the shock moves by
   ``δX = [δh₀(a⁺) - δh₀(a⁻)] / (ρ⁻ - ρ⁺)``, where a^± are the initial heights (feet) of the
   characteristics that reach the shock from either side: the shock's position is set by the
   initial number of particles between the two feet, which it has swallowed. Hence
   ``Var X = d(1-d) φ0(1-φ0) / ((N-1)(ρ⁻-ρ⁺)²)``, d = |a⁺ - a⁻|. For constant f this is the
   Ferrari–Fontes result Σ χ|c - V| t/(ρ⁺-ρ⁻)² (χ = φ0(1-φ0) on the mixed side, 0 on a pure
   side), with the hypergeometric factor (1 - d) that makes a column's final interface exact:
   when all characteristics have been swallowed, d = 1 and X = φ0 without error. The feet are
   computed by transporting a label field a(ζ, τ) (a = ζ at τ = 0, a = 0 and 1 at the walls)
   along the characteristics of the sharp solution; X is placed by the mass of the numerical
   shock and its own width is added to the spread. The ensemble mean replaces each shock by
   its Gaussian average (mass reflected at a wall). This is done for the shocks onto a pure
   layer (one side within ``_PURE`` of φ = 0 or 1); a shock between two mixed states wanders
   by the same swallowed noise, which item 3 carries up to and into it. Approximate:
   Gaussian, linear in the initial noise, and overlapping shocks are averaged one at a time.

2. The mean excess current of a fan (dynamic noise), for a deterministic start that item 0
   does not cover (f not constant, or a start other than one step). Along every ray of a
   fan from a step the number of particles that crossed exceeds its hydrodynamic value
   t (J - ρ J') on average by :func:`step_excess`, the exact finite-time mean of item 0
   for an infinite column at the local p (computed on a grid of rays, times up to
   t = 200 full steps and, when f varies, hop probabilities, and interpolated). As t → ∞ it
   tends to ``-E[ξ_GUE] (Γ t)^{1/3}`` (Tracy–Widom, mean -1.7711; Γ = ½|J''| χ²,
   :func:`kpz_gamma`, χ from item 3) from below, its deficit being of order one (Ferrari &
   Frings 2011); past t = 200 the model keeps that deficit at its value there (at k = ½ and
   ρ = ½ the exact excess is 0.81 of the Tracy–Widom mean at t = 40, 0.88 at 200, 0.92 at
   1000, 0.95 at 3000). More small particles have sunk: the large lead. The excess vanishes in
   pure regions, and where a fan ends on a shock (a pure layer growing at a wall) it is
   handed to the shock, which moves by excess/jump (mass pushed above φ = 1 moves up, a
   deficit below 0 moves down). A random start gets no such term: for stationary-like initial
   data the KPZ mean shift is zero (Baik–Rains). Approximate: local in ρ and p, and the
   excess of an infinite step is used after the fans have met the walls.

3. The start's noise carried by the flow, to second order (balanced start). J is the current of
   the stationary state, which averages its equilibrium fluctuations at every scale. Where the
   coarse-grained density fluctuates more (or less) than in local equilibrium, the mean current
   is J(φ̄) + ½ J''(φ̄) E (Taylor), E the variance in excess of local equilibrium. The
   stationary state of the sublattice-parallel TASEP just before a half-step is a product over
   the pairs about to be updated with weights w(00) = w(11) = √(1-p) (times fugacities z^∓1),
   w(10) = 1, w(01) = 1-p (Schütz 1993; Rajewsky, Santen, Schadschneider & Schreckenberg 1998);
   its number variance per site is χ(ρ, p) (:func:`pair_compressibility`). The balanced start
   has two excesses. (a) The fixed count: its covariance χ0/(N-1) [δ(ζ-ζ') - 1] holds -χ0/(N-1)
   between every two heights, a uniform E, so a column's current is J + χ |J''| / (2N)
   (Lebowitz, Percus & Verlet 1967), at ρ = ½ exactly J (1 + 1/N) for every p
   (:func:`canonical_current_gain`). (b) The flow: the start's noise is carried along the
   characteristics (item 1), and where they converge (a compression wave) a stretch of the
   start of length ∂a/∂ζ per unit height is squeezed into it, so its noise is ∂a/∂ζ times local
   equilibrium; J'' < 0, the current drops, and the wave lags the sharp solution before it
   breaks (in Fig. 4.16's scene by up to 0.02 near ζ = ½ at τ = 2). The rule's own noise
   relaxes the excess. The model carries the covariance by linearised fluctuating hydrodynamics
   (Landau & Lifshitz; Spohn 2014, at linear order): ``∂_τ u = ∂_ζ [F_φ u + ν ∂_ζ u + η]``, ν =
   D/(kN) with D the diffusivity of a lone particle of the rule
   (:func:`lone_particle_diffusivity`, from its renewal cycle) and η of strength 2νχ/(N-1),
   which keeps local equilibrium (fluctuation-dissipation; the share N/(N-1) is the fixed
   count's, so where the flow is uniform the hypergeometric start is stationary up to the
   difference of φ0(1-φ0) and χ). ``dC/dτ = A C + C Aᵀ + Q`` is integrated from the
   hypergeometric covariance on a grid of at most ``_NOISE_CELLS`` cells of at least two rows,
   and ½ ∂²F/∂φ² (C_jj - χ/((N-1) Δζ)) is added to the flux (operator splitting every
   ``_LABEL_STEP``). (a) comes out of it exactly (``tests``: a uniform column at small p), and
   so does the relaxation of the start's product-like local state to the pair measure. The mean
   takes no viscous term ν ∂²φ: the rule's dynamic correction to the mean is the KPZ excess of
   item 2 (zero from a random start, Baik–Rains), which a viscous term double counts (it would
   put Fig. 4.16's L1 at about 0.0017). Across a shock between two mixed states the carried
   noise is the shock's translation mode, so the Taylor term also averages it over its
   wandering. A pure layer cannot fluctuate (χ = 0, and a Gaussian cannot keep φ ≤ 1): its
   cells and the shocks onto it (marked on the sharp solution, solved alongside) carry no noise
   and have no excess current of their own: the mixed side's passes through them to the shock,
   which it moves (h stays continuous, as for the fan excess of item 2), and item 1 places
   those shocks. Approximate: Gaussian, second order, and relaxed diffusively with a lone
   particle's D where the rule relaxes superdiffusively (KPZ, t^{2/3}). Against the automaton
   the carried excess of the number variance in rows 80-99 of Fig. 4.16's scene at τ = 1.5 is
   1.0 where it is measured at 0.62 ± 0.06 (1.6 times too large); Fig. 4.16's L1 is 0.0024 with
   D halved and 0.0015 with D doubled (0.0009 with D; 0.0011 with the mean-field p/2),
   Bagnold's 0.0024 and 0.0020 (0.0022 with D).

Not modelled: the free diffusion of a lone particle as a viscous term of the mean (exact where
a species is dilute: a random walk with velocity 2p/(2-p) and diffusivity 4p(1-p)/(2-p)³ sites²
per full step; it double counts the KPZ excess of item 2 and overshoots the gate leads, and
on the balanced start it adds to the carried noise's own smoothing), the KPZ t^{2/3} variance
that the dynamic noise adds to a shock's position, the superdiffusive relaxation of the
carried noise (item 3 relaxes it diffusively), non-Gaussian shock statistics, a random start
with a random count per column (i.i.d. sites), and the deterministic k = 1 rule (p = 1: jams).
Propagating the start's noise exactly, by averaging the deterministic continuum over sampled
hypergeometric starts, is not item 3: without the hopping noise the start's fluctuations at
every scale drive a Burgers-turbulence drift of h, of order (χ² |J''| t)^{1/3}/N like the fan
excess, which in the automaton the hopping noise cancels (Baik–Rains); item 3 keeps the
start's noise at second order and lets the rule's noise relax it. On Fig. 4.16's scene such
an average (200 antithetic pairs) is 0.011–0.016 (L1) from the automaton at 25–200 cells.
Which of the start's noise drives the lag there was measured directly: from a start with two
small particles in every four rows (no long-wave noise) the automaton's lag at ζ = ½ and
τ = 2 is 0.009, from the balanced start 0.022, from one that doubles the start's long-wave
variance (pairs of equal rows) 0.030.

Measured against automaton ensembles (``tests/test_finite_depth.py``;
``benchmarks/finite_depth_targets.py`` prints the table): gate leads over the N → ∞ continuum,
constant f, k = ½, d = 0.1 … 0.9 (item 0): N = 100 measured 17.8 … 7.7%, predicted within 0.27
points; N = 400 measured 8.5 … 3.7%, predicted within 0.11 points (what is left is the
automaton's count of whole half-steps: rounded up to them the prediction is within one
half-step). Bagnold, k = ½, φ0 = ½, N = 200 to τ = 3: mean L1 0.0022 to a 2-run mean
(N → ∞: 0.0073; 0.0020 with the earlier canonical time rescaling in place of item 3).
Fig. 4.16's scene (shear band, k = 1, N = 200, to τ = 2.5): 0.0009 to an 8-run mean
(target 0.0015; N → ∞: 0.0038; the 8-run mean's own noise 0.0006; 0.0006 to a 64-run mean,
whose noise is 0.0002), 0.0003 before the shock forms (τ ≤ 2) and 0.0017 after it; with
the canonical time rescaling in place of item 3 it was 0.0034. The same scene at N = 100 and
400 (8-run means, noise 0.0005 and 0.0006): 0.0011 and 0.0011 (N → ∞: 0.0050 and 0.0028).
Other balanced starts, L1 to
4-run means (N → ∞ / canonical time rescaling / item 3): shear band, k = 1, φ0 = 0.3,
N = 200: 0.0029 / 0.0028 / 0.0009; where pure layers grow from the walls item 3 is a little
behind the rescaling: simple shear, k = ½, φ0 = 0.3, N = 100: 0.0083 / 0.0020 / 0.0023;
linear, k = ½, φ0 = ½, N = 100: 0.0130 / 0.0013 / 0.0016; Bagnold, k = ½, φ0 = 0.7,
N = 100: 0.0096 / 0.0030 / 0.0039.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from . import _core, _validate
from ._arrays import readonly
from .exact import current_law, tasep_current
from .profiles import Profile

if TYPE_CHECKING:
    from .continuum.results import Solution
    from .continuum.solver import Solver

#: Largest τ step between updates of the feet of the characteristics.
_LABEL_STEP = 0.01
#: -E[ξ] of the GUE Tracy–Widom distribution.
_TW_MEAN_EXCESS = 1.7710868074
#: Densities (rays) of a step's fan at which its exact excess is computed.
_FAN_RAYS = 17
#: Half-steps at which the exact excess is computed (interpolated between), up to t = 200.
_FAN_NODES = np.unique(np.round(2.0 * 1.4 ** np.arange(17)).astype(np.int64))
#: Hop probabilities at which the excess is computed when f varies (interpolated between).
_FAN_PROBABILITIES = 5
#: A Meixner-ensemble probability below this ends the sum over particles.
_NEGLIGIBLE = 1e-13
#: Work (floating-point operations, roughly) above which a step start takes the fan model.
_EXACT_BUDGET = 3e10
#: Smallest log √w the stable Meixner basis keeps (double precision underflows below).
_UNDERFLOW = -700.0
#: Entries of outer products held at once when the Gram matrices are summed.
_GRAM_BLOCK = 1 << 21
#: CFL number of the transport of the feet.
_LABEL_CFL = 0.45
#: A shock is a run of compressive interfaces, each steeper than this (|∂φ/∂ζ|)...
_STEEP = 4.0
#: ...whose total jump is at least this.
_SHOCK = 0.05
#: Most cells per row of the column on which a balanced start's corrected flow is solved.
_CELLS_PER_ROW = 4
#: Largest number of cells of the grid that carries the start's covariance (item 3).
_NOISE_CELLS = 200
_PURE = 1e-3
#: CFL number (advective and diffusive) of the covariance's time steps.
_NOISE_CFL = 0.4
#: Distance in ζ (at least three cells) kept on either side of a detected shock, where its
#: side states and the feet of its characteristics are read.
_MARGIN = 0.0075


def pair_compressibility(rho: np.ndarray | float, p: np.ndarray | float) -> np.ndarray:
    """Number variance per site χ(ρ, p) of the sublattice-parallel TASEP's stationary state.

    The state before a half-step is a product over pairs with weights (by number of particles
    n = 0, 1, 2) √(1-p)/z, 1 + (1-p), √(1-p) z; z is fixed by the mean 2ρ per pair and
    χ = Var(n)/2. χ = ρ(1-ρ) at p = 0; χ(½, p) = √(1-p)/(2√(1-p) + 2 - p).

    Parameters
    ----------
    rho
        Density in [0, 1].
    p
        Hopping probability in [0, 1).

    Returns
    -------
    numpy.ndarray
    """
    rho = np.asarray(rho, dtype=np.float64)
    s = np.sqrt(1.0 - np.asarray(p, dtype=np.float64))
    c = 1.0 + s * s
    with np.errstate(divide="ignore", invalid="ignore"):
        z = (
            (2.0 * rho - 1.0) * c
            + np.sqrt(((2.0 * rho - 1.0) * c) ** 2 + 16.0 * s * s * rho * (1.0 - rho))
        ) / (4.0 * s * (1.0 - rho))
        weight = s / z + c + s * z
        mean = (c + 2.0 * s * z) / weight
        square = (c + 4.0 * s * z) / weight
        chi = 0.5 * (square - mean * mean)
    return np.where((rho <= 0.0) | (rho >= 1.0), 0.0, chi)


def lone_particle_diffusivity(p: np.ndarray | float) -> np.ndarray:
    """Diffusivity D(p) = 4p(1-p)/(2-p)³ (sites² per full step) of a lone particle of the rule.

    Under the brick-wall update a lone particle waits 1 + 2G half-steps for each hop, G
    geometric (P(G = g) = p(1-p)^g): mean (2-p)/p, variance 4(1-p)/p². The renewal theorem
    gives velocity 2p/(2-p) sites and Var X_t / t → 8p(1-p)/(2-p)³ sites² per full step, i.e.
    D = Var/(2t); D → p/2 as p → 0 (a Poisson walk of rate p).
    """
    p = np.asarray(p, dtype=np.float64)
    return 4.0 * p * (1.0 - p) / (2.0 - p) ** 3


def current_curvature(rho: np.ndarray | float, p: np.ndarray | float) -> np.ndarray:
    """∂²J/∂ρ² of the exact current (J depends on ρ through s = ρ(1-ρ))."""
    return current_law(_core.tasep_current_curvature, rho, p)


def canonical_current_gain(rho: np.ndarray | float, p: np.ndarray | float) -> np.ndarray:
    """Relative current gain ε of a column with a fixed particle count: J_N = J (1 + ε/N).

    ε = χ |J''| / (2J) (Lebowitz–Percus–Verlet); exactly 1 at ρ = ½ for every p.
    """
    return pair_compressibility(rho, p) * -current_curvature(rho, p) / (2.0 * tasep_current(rho, p))


def kpz_gamma(rho: np.ndarray | float, p: np.ndarray | float) -> np.ndarray:
    """KPZ scaling constant Γ = ½ |J''| χ² (particles³ per full step) of the rule."""
    return 0.5 * np.abs(current_curvature(rho, p)) * pair_compressibility(rho, p) ** 2


def shock_spread(
    distance: np.ndarray | float, jump: np.ndarray | float, phi0: float, height: int
) -> np.ndarray:
    """Standard deviation (in ζ) of a shock's position from the randomness of the start.

    ``Var X = d(1-d) φ0(1-φ0) / ((N-1)(ρ⁻-ρ⁺)²)``: the hypergeometric variance of the number of
    small particles between the feet of the two characteristics that reach the shock,
    ``d = |a⁺ - a⁻|`` apart, divided by the jump ``ρ⁻ - ρ⁺``.
    """
    d = np.clip(np.asarray(distance, dtype=np.float64), 0.0, 1.0)
    variance = d * (1.0 - d) * phi0 * (1.0 - phi0) / (height - 1)
    return np.sqrt(variance) / np.abs(np.asarray(jump, dtype=np.float64))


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


def step_excess(rho: np.ndarray | float, p: float, steps: float) -> np.ndarray:
    """Exact mean excess (particles) of h over its hydrodynamic value along a step's fan.

    At the ray where the hydrodynamic density is ρ after t = ``steps`` full steps (bond
    m = t J'(ρ) below the step), the column holds on average :func:`step_mean_crossed`
    particles below the ray, against t (J - ρ J') from the exact current. Evaluated at the
    nearest bond m with m ≡ 2t (mod 2), where the two parities of the first update agree, and
    interpolated in ρ; -E[ξ_GUE] (Γ t)^{1/3} (:func:`kpz_gamma`) is its t → ∞ limit, which it
    approaches from below (by about 0.7 (Γ t)^{1/3}·t^{-1/3}… at k = ½: 0.81 of it at t = 40).
    """
    rho = np.asarray(rho, dtype=np.float64)
    half_steps = round(2.0 * steps)
    if half_steps < 2:
        return np.zeros_like(rho)
    nodes, excess = _excess_nodes(float(p), half_steps)
    return np.interp(rho, nodes, excess)


@functools.lru_cache(maxsize=512)
def _excess_nodes(p: float, half_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Exact step excess at ``_FAN_RAYS`` rays after ``half_steps``, by increasing density."""
    steps = 0.5 * half_steps
    j = np.arange(_FAN_RAYS) + 0.5
    rays = 0.5 * (1.0 - np.cos(np.pi * j / _FAN_RAYS))
    speeds = current_law(_core.tasep_current_slope, rays, p)
    bonds = 2 * np.round((steps * speeds - half_steps % 2) / 2.0).astype(int) + half_steps % 2
    bonds = np.unique(bonds)
    density = _fan_density(bonds / steps, p)
    hydro = steps * tasep_current(density, p) - bonds * density
    mean = np.array([step_mean_crossed(int(m), half_steps, p) for m in bonds])
    order = np.argsort(density)
    nodes = np.concatenate([[0.0], density[order], [1.0]])
    excess = np.concatenate([[0.0], (mean - hydro)[order], [0.0]])
    return readonly(nodes), readonly(excess)


def _fan_density(speed: np.ndarray, p: float) -> np.ndarray:
    """The density ρ of a step's fan on the ray of speed J'(ρ) (0 or 1 outside the fan)."""
    lo, hi = np.zeros_like(speed), np.ones_like(speed)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        faster = current_law(_core.tasep_current_slope, mid, p) > speed
        lo, hi = np.where(faster, mid, lo), np.where(faster, hi, mid)
    return 0.5 * (lo + hi)


def _excess_at(phi: np.ndarray, p: np.ndarray, steps: float) -> np.ndarray:
    """:func:`step_excess` at each cell's density and hop probability (linear in p between
    at most ``_FAN_PROBABILITIES`` nodes when p varies), on a fixed grid of times."""
    if steps <= 0.0:
        return np.zeros_like(phi)
    lo, hi = float(p.min()), float(p.max())
    if hi - lo < 1e-12:
        return _excess_in_time(phi, lo, steps)
    nodes = np.linspace(lo, hi, _FAN_PROBABILITIES)
    table = np.stack([_excess_in_time(phi, float(q), steps) for q in nodes])
    position = (p - lo) / (hi - lo) * (_FAN_PROBABILITIES - 1)
    left = np.minimum(position.astype(int), _FAN_PROBABILITIES - 2)
    weight = position - left
    cells = np.arange(phi.size)
    return (1.0 - weight) * table[left, cells] + weight * table[left + 1, cells]


def _excess_in_time(phi: np.ndarray, p: float, steps: float) -> np.ndarray:
    """:func:`step_excess` at ``steps`` from the two nodes of ``_FAN_NODES`` around it
    (excess / t^{1/3} linear in log t between them; ∝ t^{1/3} below the first node).

    Past the last node the excess is the Tracy–Widom mean less its deficit at that node: the
    first finite-time correction to the mean is of order one (Ferrari & Frings 2011), and
    for the rule it changes by a few per cent per decade of t once t ≥ 200."""
    half_steps = 2.0 * steps
    if half_steps <= _FAN_NODES[0]:
        return step_excess(phi, p, 0.5 * _FAN_NODES[0]) * np.cbrt(half_steps / _FAN_NODES[0])
    if half_steps >= _FAN_NODES[-1]:
        last = 0.5 * float(_FAN_NODES[-1])
        deficit = _tracy_widom_excess(phi, p, last) - step_excess(phi, p, last)
        return _tracy_widom_excess(phi, p, steps) - deficit
    upper = int(np.searchsorted(_FAN_NODES, half_steps))
    h0, h1 = float(_FAN_NODES[upper - 1]), float(_FAN_NODES[upper])
    w = math.log(half_steps / h0) / math.log(h1 / h0)
    scaled = (1.0 - w) * step_excess(phi, p, 0.5 * h0) / np.cbrt(h0) + w * step_excess(
        phi, p, 0.5 * h1
    ) / np.cbrt(h1)
    return scaled * np.cbrt(half_steps)


def _tracy_widom_excess(phi: np.ndarray, p: float, steps: float) -> np.ndarray:
    """The t → ∞ law of :func:`step_excess`: -E[ξ_GUE] (Γ t)^{1/3} (Johansson 2000)."""
    return _TW_MEAN_EXCESS * np.cbrt(kpz_gamma(phi, p) * steps)


def _grid_at_start(
    phi0: float,
    profile: Profile | None,
    k: float,
    cells: int,
    scheme: str,
    init: str | np.ndarray,
    cfl: float | None,
) -> Solution:
    """The N → ∞ (exact-current) solver's start at τ = 0: its grid, frequencies and φ, as
    ``continuum.solve(..., tau=0.0, closure="automaton")`` gives them. Built from the
    :class:`~kinsieve.continuum.Solver`, below ``continuum.solve``, which calls this module."""
    from .continuum.solver import Solver

    solver = Solver(phi0, profile, k, cells, scheme, "automaton", None, init, cfl=cfl)
    return solver.record(np.zeros(1))


def solve(
    phi0: float,
    profile: Profile | None,
    k: float,
    cells: int,
    tau: np.ndarray | float | None,
    scheme: str,
    init: str | np.ndarray,
    cfl: float | None,
    height: int,
) -> Solution:
    """The ensemble-mean profile of an automaton with ``height`` rows (see the module notes).

    Called by :func:`kinsieve.continuum.solve` for ``closure="automaton"`` with a ``height``;
    the other parameters mean what they mean there (no velocity).

    Returns
    -------
    kinsieve.continuum.Solution
        ``phi`` holds the predicted ensemble mean at each τ.
    """
    from .continuum.grid import _output_times

    height = _validate.integer("height", height, minimum=2)
    began = time.perf_counter()
    base = _grid_at_start(phi0, profile, k, cells, scheme, init, cfl)
    times = _output_times(tau, profile)
    f = np.asarray(base.frequencies)
    start = np.array(base.phi[0])
    setup = _Setup(f, k, cells, scheme, cfl)
    small = _step_small_count(start, f, height)
    if base.init == "balanced":
        out = _random_start_on_rows(setup, start, base, profile, times, height)
    else:
        try:
            if small is None:
                raise OverflowError("not a step of constant f")
            out = _exact_step(small, float(f[0]), k, cells, times, height)
        except OverflowError:
            out = _sharp_start(setup, start, times, height)
    return dataclasses.replace(
        base,
        phi=readonly(out),
        tau=readonly(times),
        elapsed=time.perf_counter() - began,
    )


@dataclass(frozen=True)
class _Setup:
    """What every sharp solve shares: interface frequencies, k, cells, scheme, CFL number."""

    f: np.ndarray
    k: float
    cells: int
    scheme: str
    cfl: float | None

    def solver(self, start: np.ndarray) -> Solver:
        """The N → ∞ (exact-current) solver from ``start`` at τ = 0."""
        from .continuum.solver import Solver

        return Solver(
            0.5, self.f, self.k, self.cells, self.scheme, "automaton", init=start, cfl=self.cfl
        )

    def sharp(self, start: np.ndarray, times: object) -> np.ndarray:
        """The N → ∞ (exact-current) solution from ``start`` at ``times`` (τ after it)."""
        return np.asarray(self.solver(start).record(np.asarray(times, dtype=np.float64)).phi)


class _Evolution:
    """The sharp solution and the feet of its characteristics, advanced together."""

    def __init__(self, setup: _Setup, start: np.ndarray) -> None:
        self.setup, self.k = setup, setup.k
        self.dz = 1.0 / setup.cells
        self.solver = setup.solver(start.astype(np.float64))
        self.phi = self.solver.phi
        self.labels = (np.arange(setup.cells) + 0.5) * self.dz
        self.now = 0.0
        #: The τ at which the current solver started (it counts its own τ from 0).
        self.solver_origin = 0.0
        self.f_cells = cell_frequencies(setup.f)

    def advance_to(self, target: float) -> None:
        # One solver for the whole evolution, stopped at every update of the feet.
        while self.now < target - 1e-15:
            step = min(_LABEL_STEP, target - self.now)
            self._transport_labels(step)
            self.solver.advance_to(self.now + step - self.solver_origin)
            self.now = self.solver_origin + self.solver.tau
            self.phi = self.solver.phi

    def correct(self, change: np.ndarray) -> None:
        """Add ``change`` to φ (a flux divergence, so mass is kept) and go on from there."""
        self.phi = _push_into_range(self.phi + change)
        self.solver = self.setup.solver(self.phi)
        self.solver_origin = self.now

    def speeds(self, phi: np.ndarray) -> np.ndarray:
        """Upward characteristic speed -∂F/∂φ at each cell (F = J/k, downward)."""
        return characteristic_speed(phi, self.f_cells, self.k)

    def _transport_labels(self, step: float) -> None:
        """Upwind transport of the feet a along the characteristics (a = 0, 1 at the walls)."""
        c = self.speeds(self.phi)
        top = float(np.abs(c).max())
        substeps = max(1, int(np.ceil(step * top / (_LABEL_CFL * self.dz)))) if top > 0 else 1
        ratio = step / substeps / self.dz
        up, down = np.maximum(c, 0.0), np.minimum(c, 0.0)
        a = self.labels
        for _ in range(substeps):
            below = np.concatenate([[0.0], a[:-1]])
            above = np.concatenate([a[1:], [1.0]])
            a = a - ratio * (up * (a - below) + down * (above - a))
        self.labels = a


def cell_frequencies(f: np.ndarray) -> np.ndarray:
    """f at cell centres from the interior interfaces (the nearest interface at the walls)."""
    padded = np.concatenate([f[:1], f, f[-1:]]) if f.size else np.zeros(2)
    return 0.5 * (padded[:-1] + padded[1:])


def characteristic_speed(phi: np.ndarray, p: np.ndarray, k: float) -> np.ndarray:
    """Upward characteristic speed -∂(J/k)/∂φ of the exact current at swap probability p."""
    return -current_law(_core.tasep_current_slope, phi, p) / k


def _random_start_on_rows(
    setup: _Setup,
    start: np.ndarray,
    base: Solution,
    profile: Profile | None,
    times: np.ndarray,
    height: int,
) -> np.ndarray:
    """:func:`_random_start` from ``start`` on ``setup``'s grid, or, where that is finer than
    ``_CELLS_PER_ROW`` cells per row of the column, on that many, spread back onto the grid
    keeping every cell's mass.

    The ensemble mean of an N-row automaton has no structure finer than a row, and item 3's
    correction, made on a grid of at least two rows, must not act on a shock sharper than a
    fraction of a row: on finer grids it pushes mass ahead of the shock into the pure layer
    (constant f, φ0 = 0.3, N = 200: 3200 cells land 0.007 (L1) from 800 without this cap).
    """
    row_cells = _CELLS_PER_ROW * height
    if setup.cells <= row_cells:
        return _random_start(setup, start, times, base.phi0, height)
    row_base = _grid_at_start(
        base.phi0, profile, setup.k, row_cells, setup.scheme, "balanced", setup.cfl
    )
    row_setup = dataclasses.replace(setup, f=np.asarray(row_base.frequencies), cells=row_cells)
    out = _random_start(row_setup, np.array(row_base.phi[0]), times, base.phi0, height)
    return np.stack([_remap(row, setup.cells) for row in out])


def _remap(phi: np.ndarray, cells: int) -> np.ndarray:
    """Cell averages of the piecewise-constant ``phi`` on ``cells`` equal cells of [0, 1]."""
    mass = np.concatenate([[0.0], np.cumsum(phi)]) / phi.size
    edges = np.linspace(0.0, 1.0, phi.size + 1)
    return np.diff(np.interp(np.linspace(0.0, 1.0, cells + 1), edges, mass)) * cells


def _random_start(
    setup: _Setup, start: np.ndarray, times: np.ndarray, phi0: float, height: int
) -> np.ndarray:
    """The balanced start: the exact-current flow plus the excess current of the start's
    carried noise (item 3) where the column is mixed, each shock onto a pure layer then
    averaged over its spread (item 1)."""
    column_phi0 = round(phi0 * height) / height
    out = np.empty((times.size, setup.cells))
    for i, (evolution, _) in enumerate(_carry(setup, start, times, column_phi0, height)):
        out[i] = evolution.phi
        if 0.0 < column_phi0 < 1.0:
            out[i] = _average_shocks(evolution.phi, evolution, column_phi0, height, pure=True)
    return out


def _carry(
    setup: _Setup, start: np.ndarray, times: np.ndarray, phi0: float, height: int
) -> Iterator[tuple[_Evolution, _CarriedNoise]]:
    """The flow from a balanced start with the excess current of its carried noise, and that
    noise, at each of ``times`` (``phi0`` the column's realised fraction)."""
    evolution = _Evolution(setup, start)
    # The sharp solution alongside marks the pure layers and the shocks onto them.
    sharp = setup.solver(start.astype(np.float64))
    noise = _CarriedNoise(setup, phi0, height)
    for target in times:
        while evolution.now < target - 1e-15:
            step = min(_LABEL_STEP, target - evolution.now)
            noise.advance(evolution.phi, step, _pure_layers(sharp.phi, evolution.speeds))
            evolution.advance_to(evolution.now + step)
            sharp.advance_to(evolution.now)
            layers = _pure_layers(sharp.phi, evolution.speeds)
            evolution.correct(step * noise.divergence(evolution.phi, layers))
        yield evolution, noise


def _masked_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) of every run of True in ``mask``."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def _pure_layers(phi: np.ndarray, speeds: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """Cells (a boolean mask) that are pure (within ``_PURE`` of 0 or 1) or in the window of
    a shock with a pure side: where the linearised noise of item 3 does not apply."""
    mask = (phi < _PURE) | (phi > 1.0 - _PURE)
    for lo, hi in _shock_windows(phi, speeds(phi), pure=True):
        mask[lo : hi + 1] = True
    return mask


def _interface_mean(cells: np.ndarray) -> np.ndarray:
    """The average of each two neighbouring cells: the value at the interface between them."""
    return 0.5 * (cells[:-1] + cells[1:])


@dataclass(frozen=True)
class _Tridiagonal:
    """An (m, m) matrix with nonzero entries only next to its diagonal, as its three bands.

    The covariance's linearised flow and its forcing are of this form (a divergence of
    interface fluxes that depend on the two cells beside each interface), so a product with the
    dense covariance costs O(m²) instead of a matrix product's O(m³)."""

    #: Entries (j, j - 1), j = 1 … m - 1.
    lower: np.ndarray
    #: Entries (j, j).
    diagonal: np.ndarray
    #: Entries (j, j + 1), j = 0 … m - 2.
    upper: np.ndarray

    @classmethod
    def flow(cls, slope: np.ndarray, nu: np.ndarray, dz: float) -> _Tridiagonal:
        """A of ``du/dτ = A u`` for cell averages u with interface flux ``slope · ū + ν ∂_ζ u``
        (``slope`` and ``nu`` at the m - 1 interfaces; no flux through the walls): the flux
        through interface i is ``a_i u_i + b_i u_(i+1)`` and cell j gains that of its upper
        interface and loses that of its lower one."""
        a = 0.5 * slope - nu / dz
        b = 0.5 * slope + nu / dz
        diagonal = (np.append(a, 0.0) - np.insert(b, 0, 0.0)) / dz
        return cls(lower=-a / dz, diagonal=diagonal, upper=b / dz)

    @classmethod
    def forcing(cls, strength: np.ndarray, dz: float) -> _Tridiagonal:
        """Q = D S Dᵀ of a noise of ``strength`` (S, at the interfaces) in the flux, with D the
        divergence from interfaces onto cells."""
        diagonal = (np.append(strength, 0.0) + np.insert(strength, 0, 0.0)) / (dz * dz)
        off = -strength / (dz * dz)
        return cls(lower=off, diagonal=diagonal, upper=off)

    def times(self, matrix: np.ndarray) -> np.ndarray:
        """This matrix times ``matrix`` (m rows)."""
        out = self.diagonal[:, None] * matrix
        out[1:] += self.lower[:, None] * matrix[:-1]
        out[:-1] += self.upper[:, None] * matrix[1:]
        return out

    def dense(self) -> np.ndarray:
        """The full (m, m) matrix."""
        return np.diag(self.diagonal) + np.diag(self.lower, -1) + np.diag(self.upper, 1)


class _CarriedNoise:
    """The covariance of the start's noise carried by the linearised flow (item 3), on a grid
    of at most ``_NOISE_CELLS`` cells (at least two rows each), and the excess current it adds.

    ``∂_τ u = ∂_ζ [F_φ u + ν ∂_ζ u + η]`` with ν = D(p)/(kN) (:func:`lone_particle_diffusivity`)
    and the noise η of strength 2νχ/(N-1) that keeps the local equilibrium χ(ρ, p)/(N-1)
    (:func:`pair_compressibility`); the covariance C of the cell averages obeys
    ``dC/dτ = A C + C Aᵀ + Q`` from the hypergeometric start. The excess current is
    ``½ ∂²F/∂φ² · (C_jj - χ/(N Δζ))`` at each interface. Pure layers and the shocks onto them
    (a mask on the solver's cells) carry no noise; the mixed side's excess current passes
    through them to the shock (item 1 places it)."""

    def __init__(self, setup: _Setup, phi0: float, height: int) -> None:
        self.k, self.height = setup.k, height
        self.cells = max(2, min(_NOISE_CELLS, height // 2, setup.cells))
        self.dz = 1.0 / self.cells
        fine = np.arange(1, setup.cells) / setup.cells
        inner = np.arange(1, self.cells) * self.dz
        self.p = np.interp(inner, fine, setup.f) if setup.f.size else np.zeros(inner.size)
        self.p_cells = np.interp((np.arange(self.cells) + 0.5) * self.dz, inner, self.p)
        self.fine_edges = np.arange(setup.cells + 1) / setup.cells
        self.edges = np.arange(self.cells + 1) * self.dz
        self.nu = lone_particle_diffusivity(self.p) / (self.k * height)
        m = self.cells
        # Hypergeometric: χ0/(N-1) (δ/Δζ - 1), the local part of a cell χ/((N-1) Δζ) (the
        # canonical share N/(N-1) of its sites' variance), the rest the fixed count's -χ0/(N-1).
        self.cell_sites = (height - 1) * self.dz
        chi0 = phi0 * (1.0 - phi0)
        self.cov = chi0 / (height - 1) * (np.eye(m) / self.dz - 1.0)
        speed = current_law(_core.tasep_current_slope, np.zeros_like(self.p), self.p) / self.k
        top_nu, top_speed = float(self.nu.max(initial=0.0)), float(np.abs(speed).max(initial=0.0))
        limits = [_LABEL_STEP]
        if top_nu > 0.0:
            limits.append(_NOISE_CFL * self.dz * self.dz / (2.0 * top_nu))
        if top_speed > 0.0:
            limits.append(_NOISE_CFL * self.dz / top_speed)
        self.substep = min(limits)

    def coarse(self, phi: np.ndarray) -> np.ndarray:
        """Cell averages of the solver's φ on the noise grid (mass kept)."""
        mass = np.concatenate([[0.0], np.cumsum(phi)]) / phi.size
        return np.diff(np.interp(self.edges, self.fine_edges, mass)) / self.dz

    def _coarse_mask(self, layers: np.ndarray) -> np.ndarray:
        """The noise grid's cells that overlap a masked cell of the solver."""
        return self.coarse(layers.astype(np.float64)) > 0.0

    def advance(self, phi: np.ndarray, step: float, layers: np.ndarray) -> None:
        """Carry the covariance over ``step`` in τ along the flow of ``phi`` (Heun's method).

        The cells of ``layers`` (pure layers and the shocks onto them) carry no noise: what a
        shock onto a pure layer swallows places that shock instead (item 1)."""
        m = self.coarse(phi)
        quiet = self._coarse_mask(layers)
        self.cov[quiet, :] = 0.0
        self.cov[:, quiet] = 0.0
        at = _interface_mean(m)
        slope = current_law(_core.tasep_current_slope, at, self.p) / self.k
        flow = _Tridiagonal.flow(slope, self.nu, self.dz)
        strength = 2.0 * self.nu * pair_compressibility(at, self.p) / self.cell_sites
        forcing = _Tridiagonal.forcing(strength, self.dz).dense()
        substeps = max(1, math.ceil(step / self.substep - 1e-9))
        dt = step / substeps
        for _ in range(substeps):
            first = flow.times(self.cov)
            trial = self.cov + dt * (first + first.T + forcing)
            second = flow.times(trial)
            self.cov = 0.5 * (self.cov + trial + dt * (second + second.T + forcing))
            self.cov[np.abs(self.cov) < 1e-200] = 0.0  # no subnormal numbers in the products

    def excess(self, phi: np.ndarray) -> np.ndarray:
        """Variance of the cell averages above local equilibrium, at the noise grid's cells."""
        m = self.coarse(phi)
        return np.diag(self.cov) - pair_compressibility(m, self.p_cells) / self.cell_sites

    def divergence(self, phi: np.ndarray, layers: np.ndarray) -> np.ndarray:
        """∂_ζ of the excess current on the solver's cells, zero at the walls.

        Cells of ``layers`` have no excess current of their own: through a shock onto a pure
        layer and the layer the current is the mixed side's (continuous across an interior
        window), so what the mixed side sends in moves the shock (h stays continuous; mass
        pushed past φ = 1 or 0 at a wall goes back up or down, as in item 2)."""
        at = _interface_mean(self.coarse(phi))
        flux = 0.5 * current_curvature(at, self.p) / self.k * _interface_mean(self.excess(phi))
        fine = np.interp(self.fine_edges, self.edges, np.concatenate([[0.0], flux, [0.0]]))
        masked = np.zeros(fine.size, dtype=bool)
        masked[:-1] |= layers
        masked[1:] |= layers
        last = fine.size - 1
        for first, end in _masked_runs(masked):
            if first == 0 and end == last:
                fine[:] = 0.0
            elif first == 0:
                fine[1 : end + 1] = fine[end + 1]
            elif end == last:
                fine[first:last] = fine[first - 1]
            else:
                fine[first : end + 1] = np.linspace(
                    fine[first - 1], fine[end + 1], end - first + 3
                )[1:-1]
        return np.diff(fine) * phi.size


def _sharp_start(setup: _Setup, start: np.ndarray, times: np.ndarray, height: int) -> np.ndarray:
    """A deterministic start: the sharp solution plus the mean KPZ excess of its fans."""
    sharp = setup.sharp(start, times)
    p = cell_frequencies(setup.f)
    return np.stack(
        [_fan_shift(row, p, setup.k, height, t) for row, t in zip(sharp, times, strict=True)]
    )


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
    half_steps = times * 2.0 * height / k
    cap = min(small, height - small)
    support = _meixner_edge(1, 1.0 - p, cap)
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


def _average_shocks(
    phi: np.ndarray, evolution: _Evolution, phi0: float, height: int, pure: bool = False
) -> np.ndarray:
    """Replace every shock of ``phi`` by its average over the random shock displacement.

    A shock between ρ⁻ and ρ⁺ at X becomes ``ρ⁺ + (ρ⁻ - ρ⁺) P(X' > ζ)`` with X' ~ N(X, σ²);
    X keeps the mass of the numerical shock, σ² adds the numerical shock's own width to the
    spread of :func:`shock_spread`. What falls beyond a wall is reflected back into the column.
    """
    cells = phi.size
    dz = 1.0 / cells
    drop = phi[:-1] - phi[1:]
    # Correction on the column and one column's worth of cells beyond each wall.
    correction = np.zeros(3 * cells)
    edges = np.arange(-cells, 2 * cells + 1) * dz
    for lo, hi in _shock_windows(phi, evolution.speeds(phi), pure):
        below, above = phi[lo], phi[hi]
        jump = below - above
        # The step position that keeps the window's mass, and the numerical shock's width.
        z_lo, z_hi = lo * dz, (hi + 1) * dz
        mass = float(phi[lo : hi + 1].sum()) * dz
        x = (mass - above * z_hi + below * z_lo) / jump
        weights = drop[lo:hi] / jump
        own = float(np.sum(weights * ((np.arange(lo, hi) + 1) * dz - x) ** 2))
        distance = abs(evolution.labels[hi] - evolution.labels[lo])
        spread = float(shock_spread(distance, jump, phi0, height))
        sigma = np.sqrt(spread * spread + max(own, dz * dz / 12.0))
        # The numerical shock's normalised shape (1 below, 0 above), and its average.
        shape = np.zeros(3 * cells)
        shape[: cells + lo] = 1.0
        shape[cells + lo : cells + hi + 1] = (phi[lo : hi + 1] - above) / jump
        correction += jump * (_gaussian_step_average(edges, x, sigma) - shape)
    inside = (
        correction[cells : 2 * cells] + correction[:cells][::-1] + correction[2 * cells :][::-1]
    )
    return np.clip(phi + inside, 0.0, 1.0)


def _shock_windows(
    phi: np.ndarray, speeds: np.ndarray, pure: bool = False
) -> list[tuple[int, int]]:
    """The cells (first, last) of every shock of ``phi`` with ``_MARGIN`` on either side: a
    run of compressive interfaces (characteristics of upward ``speeds`` converging), each
    steeper than ``_STEEP``, whose total jump is at least ``_SHOCK``."""
    cells = phi.size
    drop = phi[:-1] - phi[1:]
    compressive = (speeds[:-1] > speeds[1:]) & (np.abs(drop) > _STEEP / cells)
    margin = max(3, math.ceil(_MARGIN * cells))
    windows = []
    for lo, hi in _merged_windows(np.flatnonzero(compressive), margin, cells):
        sides = np.array([phi[lo], phi[hi]])
        if pure and np.min(np.minimum(sides, 1.0 - sides)) > _PURE:
            continue
        if abs(phi[lo] - phi[hi]) >= _SHOCK:
            windows.append((lo, hi))
    return windows


def _merged_windows(compressive: np.ndarray, margin: int, cells: int) -> list[tuple[int, int]]:
    """The cells (first, last) of each run of ``compressive`` interfaces widened by ``margin``,
    with overlapping windows merged: one shock's structure (a front steepened by the carried
    noise's current just ahead of the main jump, say) is one shock, averaged once."""
    merged: list[tuple[int, int]] = []
    for first, last in _runs(compressive):
        lo, hi = max(first - margin, 0), min(last + 1 + margin, cells - 1)
        if merged and lo <= merged[-1][1]:
            merged[-1] = (merged[-1][0], hi)
        else:
            merged.append((lo, hi))
    return merged


def _fan_shift(phi: np.ndarray, p: np.ndarray, k: float, height: int, tau: float) -> np.ndarray:
    """Add the exact mean excess of the current through the fans of a sharp start.

    Along every ray of a fan from a step, h exceeds its hydrodynamic value on average by
    :func:`step_excess` particles (the exact finite-time mean of the rule from a step,
    Johansson's Meixner ensemble; ``-E[ξ_GUE] (Γ t)^{1/3}`` as t → ∞), t in full steps; it
    vanishes in pure regions. Where a fan ends on a shock the excess is handed to the shock
    (h stays continuous), so it moves the shock: mass pushed above φ = 1 moves up, a deficit
    below φ = 0 moves down.
    """
    steps = tau * height / k
    excess = _excess_at(phi, p, steps) / height
    at_interfaces = np.concatenate([[0.0], 0.5 * (excess[:-1] + excess[1:]), [0.0]])
    shifted = phi + np.diff(at_interfaces) * phi.size
    return _push_into_range(shifted)


def _push_into_range(phi: np.ndarray) -> np.ndarray:
    """Move mass above 1 upwards and mass below 0 downwards until 0 ≤ φ ≤ 1 (mass kept)."""
    phi = phi.copy()
    for j in range(phi.size - 1):
        if phi[j] > 1.0:
            phi[j + 1] += phi[j] - 1.0
            phi[j] = 1.0
    for j in range(phi.size - 1, 0, -1):
        if phi[j] < 0.0:
            phi[j - 1] += phi[j]
            phi[j] = 0.0
    return np.clip(phi, 0.0, 1.0)


def _gaussian_step_average(edges: np.ndarray, x: float, sigma: float) -> np.ndarray:
    """Cell averages of P(X > ζ) for X ~ N(x, σ²): 1 far below x, 0 far above."""
    u = (x - edges) / sigma
    antiderivative = u * _normal_cdf(u) + np.exp(-0.5 * u * u) / np.sqrt(2.0 * np.pi)
    return -np.diff(antiderivative) * sigma / np.diff(edges)


_ERF = np.vectorize(math.erf, otypes=[np.float64])


def _normal_cdf(u: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + _ERF(u / math.sqrt(2.0)))


def _runs(indices: np.ndarray) -> list[tuple[int, int]]:
    """Group sorted interface indices into runs, allowing gaps of up to two interfaces."""
    runs: list[tuple[int, int]] = []
    for i in indices:
        if runs and i - runs[-1][1] <= 3:
            runs[-1] = (runs[-1][0], int(i))
        else:
            runs.append((int(i), int(i)))
    return runs


__all__ = [
    "canonical_current_gain",
    "column_step_mean",
    "current_curvature",
    "kpz_gamma",
    "lone_particle_diffusivity",
    "pair_compressibility",
    "shock_spread",
    "solve",
    "step_excess",
    "step_mean_crossed",
]
