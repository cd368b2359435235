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

The package is laid out by job, one module each: ``stationary`` (the rule's χ, D, J'', Γ),
``meixner`` and ``step_law`` (item 0), ``sharp`` (the N → ∞ flow and the feet of its
characteristics), ``fans`` (item 2), ``shocks`` (item 1's spread, and the Gaussian average of
a shock), ``segregation`` (item 1: the shocks onto pure layers, column by column), ``noise``
(item 3), ``balanced`` (the balanced start: items 3 and 1 together) and ``evolution``
(:func:`evolve`, which takes each start to its model).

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
   ``Var X = d(1-d) φ0(1-φ0) / ((N-1)(ρ⁻-ρ⁺)²)``, ``d = |a⁺ - a⁻|``. For constant f this is the
   Ferrari–Fontes result Σ χ|c - V| t/(ρ⁺-ρ⁻)² (χ = φ0(1-φ0) on the mixed side, 0 on a pure
   side), with the hypergeometric factor (1 - d) that makes a column's final interface exact:
   when all characteristics have been swallowed, d = 1 and X = φ0 without error. The feet are
   computed by transporting a label field a(ζ, τ) (a = ζ at τ = 0, a = 0 and 1 at the walls)
   along the characteristics. The shocks onto a pure layer at a wall are placed column by
   column (:mod:`.segregation`): a column's h rises with slope in [0, 1] from 0 to φ0, so it
   lies between L = max(0, ζ - (1 - φ0)) and U = min(ζ, φ0), reaching U on a pure small layer
   at the base (h = ζ) and under a pure large layer at the top (h = φ0). The sharp solution
   is h = clamp(H, L, U) with H the free flow, the same start's flow without the walls' pure
   layers (the column extended by one height on either side, empty below and full above, so
   that nothing flows back in; the characteristics a shock onto a pure layer swallows go on
   past it). A column's start moves H by δh₀(a), a the foot of the free flow's characteristic
   through ζ, of variance a(1-a) φ0(1-φ0)/(N-1); the ensemble mean is the closed form of
   E[clamp(H̄ + δh₀(a), L, U)] for Gaussian δh₀, with H̄ moved by item 3's excess current as
   the flow is (the corrected flow less the sharp one). So each shock is averaged over its
   wandering (the Ferrari–Fontes variance above, from the same a), the two shocks of a column
   merge at a random time, and a column whose shocks have merged is an exact step: once
   every column has segregated (H̄ - U many σ above zero everywhere) the mean is the exact
   segregated step. Only a wall whose cell is pure in the sharp solution bounds h this way:
   where the mixed flow merely approaches a wall (f → 0 at it) the counts are bounded too,
   but not with the carried start's Gaussian law. A shock between two mixed states wanders
   by the same swallowed noise, which item 3 carries up to and into it. Approximate:
   Gaussian and linear in the initial noise.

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
   data the KPZ mean shift is zero (Baik–Rains). The same fluctuation makes such a shock
   wander: h is continuous across it and fixed on its pure side, so it moves by δh/(ρ⁻ - ρ⁺)
   with δh the fan's fluctuation of h at the shock, of standard deviation
   ``√Var[ξ_GUE] (Γ t)^{1/3}`` (variance 0.8132; Γ at the fan's side state and the local p),
   and the mean averages each shock onto a pure layer over that Gaussian spread (mass
   reflected at a wall). Checked against item 0 at constant f (forced onto this model): the
   mid-depth gate lead at k = ½ is within 0.21 points of the exact law at N = 50 and 0.17 at
   N = 100, where without the wandering it was 3.3 and 1.1 points ahead; Bagnold's leads come
   from the same model at the local p. Approximate: local in ρ and p, Gaussian at the
   Tracy–Widom variance, and the excess of an infinite step is used after the fans have met
   the walls.

3. The start's noise carried by the flow, to second order (balanced start). J is the current of
   the stationary state, which averages its equilibrium fluctuations at every scale. Where the
   coarse-grained density fluctuates more (or less) than in local equilibrium, the mean current
   is J(φ̄) + ½ J''(φ̄) E (Taylor), E the variance in excess of local equilibrium. The
   stationary state of the sublattice-parallel TASEP just before a half-step is a product over
   the pairs about to be updated with weights w(00) = w(11) = √(1-p) (times fugacities z^∓1),
   w(10) = 1, w(01) = 1-p (Schütz 1993; Rajewsky, Santen, Schadschneider & Schreckenberg 1998);
   its number variance per site is χ(ρ, p) (:func:`pair_compressibility`). The balanced start
   has two excesses. (a) The fixed count: its covariance χ0/(N-1) [δ(ζ-ζ') - 1] holds -χ0/(N-1)
   between every two heights, a uniform E, so a column's current is ``J + χ |J''| / (2N)``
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
that the dynamic noise adds to a shock's position on the balanced start (item 2 gives it to
the shocks of a deterministic start), the superdiffusive relaxation of the
carried noise (item 3 relaxes it diffusively), non-Gaussian shock statistics, a random start
with a random count per column (i.i.d. sites), and the deterministic k = 1 rule (p = 1: jams).
Propagating the start's noise exactly, by averaging the deterministic continuum over sampled
hypergeometric starts, is not item 3: without the hopping noise the start's fluctuations at
every scale drive a Burgers-turbulence drift of h, of order ``(χ² |J''| t)^{1/3}/N`` like the fan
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
At τ = 2.5 alone it is 0.0023, 0.0034 and 0.0043 at N = 100, 200 and 400 (N → ∞: 0.0202,
0.0155, 0.0115): the shock between two mixed states that forms after τ = 2 is smeared more
than the automaton's as N grows (by the carried noise's Taylor term, whose second order does
not hold for a shock's wandering). Once every column has segregated the mean is the exact
step (constant f and Bagnold, φ0 = ½, N = 200, τ = 3, 6, 12: L1 below 1e-15). Bagnold,
k = ½, φ0 = ½, N = 100, to τ = 2 (4-run mean): at no record farther from the automaton than
N → ∞; at τ = 1.4, where the two shocks onto the pure layers merge, 0.0048 (N → ∞: 0.0120;
0.0147 when overlapping shocks were averaged one at a time). Bagnold mid-depth gate leads
(d = ½, large rising, 4 seeds of 20000 columns), measured / predicted at N = 50, 100, 200,
400: k = 0.1 13.5/14.4, 10.2/10.7, 7.2/7.6, 4.9/5.2%; k = ½ 13.4/14.3, 9.9/10.5, 7.2/7.6,
4.9/5.2%; k = 1 13.1/14.0, 9.9/10.6, 7.0/7.6% at N ≤ 200: within 0.90 points, always a little
ahead (17.7, 11.9, 8.0 and 5.2% at k = ½ before the shocks' wandering of item 2).
In N (k = ½, d = ½, N = 50 … 1600) the automaton's lead is not a power law: its local
exponent between successive doublings is 0.37, 0.50, 0.56, 0.63, 0.63 at constant f (leads
12.7 … 1.96%, predicted 13.2 … 2.00%) and 0.44, 0.47, 0.56, 0.61, 0.64 for Bagnold (13.4 …
2.03%, predicted 14.3 … 2.18%). Fig. 4.16's mean L1 at N = 50 … 1600 is 0.0028, 0.0011,
0.0009, 0.0013, 0.0017, 0.0016 (N → ∞: 0.0070 … 0.0020; the automaton means' noise 0.0003 …
0.0012, 16 runs at N = 50 down to 2 at N ≥ 800).
Other balanced starts, L1 to
4-run means (N → ∞ / canonical time rescaling / item 3): shear band, k = 1, φ0 = 0.3,
N = 200: 0.0029 / 0.0028 / 0.0009; where pure layers grow from the walls item 3 is a little
behind the rescaling: simple shear, k = ½, φ0 = 0.3, N = 100: 0.0083 / 0.0020 / 0.0023;
linear, k = ½, φ0 = ½, N = 100: 0.0130 / 0.0013 / 0.0016; Bagnold, k = ½, φ0 = 0.7,
N = 100: 0.0096 / 0.0030 / 0.0039.
"""

from .evolution import evolve
from .fans import step_excess
from .shocks import shock_spread
from .stationary import (
    canonical_current_gain,
    current_curvature,
    kpz_gamma,
    lone_particle_diffusivity,
    pair_compressibility,
)
from .step_law import column_step_mean, step_mean_crossed

__all__ = [
    "canonical_current_gain",
    "column_step_mean",
    "current_curvature",
    "evolve",
    "kpz_gamma",
    "lone_particle_diffusivity",
    "pair_compressibility",
    "shock_spread",
    "step_excess",
    "step_mean_crossed",
]
