"""The finite-depth continuum: its ingredients against the rule, and its predictions against
automaton ensembles of the same depth (fixed seeds)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import compare, finite_depth

GATES = np.linspace(0.1, 0.9, 5)


def _pair_moments_by_enumeration(rho, p):
    """χ of the pair-product measure by enumerating one pair, its fugacity found by bisection."""
    weight = {(0, 0): np.sqrt(1 - p), (1, 1): np.sqrt(1 - p), (1, 0): 1.0, (0, 1): 1.0 - p}

    def moments(z):
        w = {s: v * z ** (sum(s) - 1) for s, v in weight.items()}
        total = sum(w.values())
        mean = sum(sum(s) * v for s, v in w.items()) / total
        square = sum(sum(s) ** 2 * v for s, v in w.items()) / total
        return mean, square

    lo, hi = 1e-12, 1e12
    for _ in range(200):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if moments(mid)[0] < 2 * rho else (lo, mid)
    mean, square = moments(np.sqrt(lo * hi))
    return 0.5 * (square - mean * mean)


@pytest.mark.parametrize(
    ("rho", "p"), list(itertools.product([0.05, 0.3, 0.5, 0.8], [0.1, 0.5, 0.9]))
)
def test_pair_compressibility_matches_the_enumerated_pair_measure(rho, p):
    expected = _pair_moments_by_enumeration(rho, p)
    assert finite_depth.pair_compressibility(rho, p) == pytest.approx(expected, rel=1e-9)


def test_pair_compressibility_limits():
    rho = np.linspace(0.0, 1.0, 11)
    assert np.allclose(finite_depth.pair_compressibility(rho, 0.0), rho * (1 - rho))
    s = np.sqrt(1 - 0.5)
    assert finite_depth.pair_compressibility(0.5, 0.5) == pytest.approx(s / (2 * s + 1.5))


def test_canonical_gain_is_exactly_one_at_half_filling():
    p = np.linspace(0.01, 0.99, 25)
    assert np.allclose(finite_depth.canonical_current_gain(0.5, p), 1.0, rtol=1e-12)
    # and it is close to one (within 10%) at all densities for p <= 1/2
    rho = np.linspace(0.05, 0.95, 19)[:, None]
    gain = finite_depth.canonical_current_gain(rho, np.array([0.05, 0.25, 0.5]))
    assert np.all(np.abs(gain - 1.0) < 0.1)


def test_current_curvature_matches_finite_differences():
    rho, p, h = np.linspace(0.1, 0.9, 9), 0.6, 1e-4
    j = ks.exact.tasep_current
    numeric = (j(rho + h, p) - 2 * j(rho, p) + j(rho - h, p)) / h**2
    assert np.allclose(finite_depth.current_curvature(rho, p), numeric, rtol=1e-5)


def test_shock_spread_vanishes_when_the_column_is_swallowed():
    # No characteristics swallowed, or all of them (the column's count is exact): no spread.
    assert finite_depth.shock_spread(0.0, 0.5, 0.5, 200) == 0.0
    assert finite_depth.shock_spread(1.0, 0.5, 0.5, 200) == 0.0
    # Ferrari-Fontes scaling: variance ∝ 1/(N - 1) and ∝ 1/jump².
    a = finite_depth.shock_spread(0.3, 0.5, 0.5, 101)
    assert finite_depth.shock_spread(0.3, 0.5, 0.5, 401) == pytest.approx(a / 2)
    assert finite_depth.shock_spread(0.3, 1.0, 0.5, 101) == pytest.approx(a / 2)


def test_free_step_current_excess_follows_the_tracy_widom_mean():
    # A step (small above, large below) far from the walls: the mean number of small particles
    # that crossed the step exceeds J t by -E[ξ_GUE] (Γ t)^{1/3}. The law is asymptotic; at
    # t = 150 full steps the measured excess is within 20% of it (it approaches from below as
    # t grows), while the excess itself is 34 standard errors from zero.
    height, columns, full_steps, k = 400, 20000, 150, 0.5
    start = np.zeros((height, columns), dtype=np.uint8)
    start[height // 2 :] = 1
    run = ks.simulate(
        height,
        columns,
        profile="simple",
        k=k,
        init=start,
        steps=2 * full_steps,
        seed=5,
        record_every=2 * full_steps,
    )
    crossed = run.phi[-1, : height // 2].sum()
    excess = crossed - ks.exact.tasep_current(0.5, k) * full_steps
    predicted = 1.7710868074 * np.cbrt(finite_depth.kpz_gamma(0.5, k) * full_steps)
    assert 0.8 * predicted < excess < 1.0 * predicted, (excess, predicted)


def test_mass_and_bounds_are_kept():
    for kwargs in (
        {"profile": "shear_band", "k": 1.0, "phi0": 0.5},
        {"profile": "simple", "k": 0.5, "phi0": 0.3, "init": "layered"},
    ):
        sol = ks.continuum.solve(
            cells=200, tau=np.linspace(0, 2.5, 6), closure="automaton", height=100, **kwargs
        )
        assert np.allclose(sol.mass, sol.mass[0], atol=1e-12)
        assert sol.phi.min() >= 0.0
        assert sol.phi.max() <= 1.0


def test_height_none_is_the_infinite_limit():
    tau = np.linspace(0, 1, 5)
    default = ks.continuum.solve(0.4, "bagnold", 0.5, cells=100, tau=tau, closure="automaton")
    explicit = ks.continuum.solve(
        0.4, "bagnold", 0.5, cells=100, tau=tau, closure="automaton", height=None
    )
    assert np.array_equal(default.phi, explicit.phi)
    finite = ks.continuum.solve(
        0.4, "bagnold", 0.5, cells=100, tau=tau, closure="automaton", height=100
    )
    assert not np.allclose(finite.phi, default.phi)
    assert np.array_equal(finite.tau, tau)


def test_bad_input_names_the_parameter():
    with pytest.raises(ValueError, match="height"):
        ks.continuum.solve(0.5, closure="mean_field", height=100)
    with pytest.raises(ValueError, match="height"):
        ks.continuum.solve(0.5, velocity="simple", closure="automaton", height=100)
    with pytest.raises(ValueError, match="height"):
        ks.continuum.solve(0.5, closure="automaton", height=1)
    with pytest.raises(ValueError, match="height"):
        ks.gate_times(
            [0.5], method="continuum", closure="mean_field", height=100, finite_height=True
        )
    # The automaton has finite depth already: the flag must not be silently ignored.
    with pytest.raises(ValueError, match=r'finite_height.*method="continuum"'):
        ks.gate_times([0.5], method="automaton", height=100, finite_height=True)
    with pytest.raises(TypeError, match="finite_height"):
        ks.gate_times([0.5], method="continuum", closure="automaton", finite_height="yes")


def _automaton_mean_l1(profile, k, height, columns, seeds, tau_end, record):
    runs = [
        ks.simulate(
            height,
            columns,
            phi0=0.5,
            profile=profile,
            k=k,
            seed=s,
            record_every=record,
            steps=round(tau_end * 2 * height / k),
        )
        for s in seeds
    ]
    mean = np.mean([r.phi for r in runs], axis=0)
    pairs = compare.pair_rows(mean)

    def l1(**kwargs):
        sol = ks.continuum.solve(
            0.5, profile, k, cells=2 * height, tau=runs[0].tau, closure="automaton", **kwargs
        )
        return float(np.mean(np.abs(pairs - compare.onto_pairs(sol, height)).sum(1) * 2 / height))

    return l1(), l1(height=height)


def test_bagnold_mean_is_at_least_twice_closer_than_the_infinite_limit():
    # Bagnold, k = 0.5, φ0 = 0.5, N = 200, to τ = 3, two runs of 20000 columns: the N → ∞
    # continuum is 0.0071 (L1) from the automaton mean, the finite-depth one 0.0019; the mean's
    # own noise is about 0.0004, far below the margin.
    infinite, finite = _automaton_mean_l1("bagnold", 0.5, 200, 20000, (1, 2), 3.0, 40)
    assert finite <= 0.5 * infinite, (finite, infinite)


def _lead(values, reference):
    return 100.0 * (1.0 - values / reference)


@pytest.mark.slow
def test_gate_leads_at_n400_within_one_and_a_half_points():
    # Constant f, k = 0.5, N = 400: the automaton's gates (four seeds of 20000 columns; their
    # lead has a standard error below 0.05 points) run 3.4-8.5% ahead of the N → ∞ continuum;
    # the finite-depth continuum predicts the lead within 1.5 points at every gate.
    height = 400
    automaton = np.mean(
        [
            ks.gate_times(GATES, height=height, columns=20000, k=0.5, seed=s).tau
            for s in range(1, 5)
        ],
        axis=0,
    )
    common = {"height": height, "k": 0.5, "method": "continuum", "closure": "automaton"}
    infinite = ks.gate_times(GATES, **common).tau
    finite = ks.gate_times(GATES, finite_height=True, **common).tau
    measured, predicted = _lead(automaton, infinite), _lead(finite, infinite)
    assert np.all(measured > 3.0)
    assert np.all(np.abs(predicted - measured) < 1.5), (measured, predicted)


def test_gate_leads_at_n100_more_than_halve_the_gap():
    # N = 100: the automaton leads by 7.3-17.8%; the prediction overshoots (the Tracy-Widom
    # mean is asymptotic) but leaves less than half of the gap at every gate.
    height = 100
    automaton = np.mean(
        [ks.gate_times(GATES, height=height, columns=20000, k=0.5, seed=s).tau for s in (1, 2)],
        axis=0,
    )
    common = {"height": height, "k": 0.5, "method": "continuum", "closure": "automaton"}
    infinite = ks.gate_times(GATES, **common).tau
    finite = ks.gate_times(GATES, finite_height=True, **common).tau
    measured, predicted = _lead(automaton, infinite), _lead(finite, infinite)
    assert np.all(np.abs(predicted - measured) < 0.5 * measured), (measured, predicted)
