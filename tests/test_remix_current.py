"""The remixing rule's exact current and diffusion, checked independently of the core.

A tried bond of the remixing rule swaps a small particle forward (down) with p = f + q and
back with q: a sublattice-parallel ASEP. Here it runs on rings: the two half-steps are
enumerated exactly (every configuration of 8 and 12 sites), and a vectorised numpy ring
simulation (its own code, not the core's automaton) measures the current with standard errors
from independent rings. The continuum with ``closure="automaton"`` and ``remix`` is checked
against the column's exact stationary profile (:func:`kinsieve.exact.remix_stationary`).
"""

from __future__ import annotations

import numpy as np
import pytest

from kinsieve import compare, continuum, exact

CASES = [(0.1, 0.2), (0.1, 0.5), (0.1, 0.8), (0.3, 0.4), (0.05, 0.9)]


def _half_step(prob: np.ndarray, sites: int, first: int, p: float, q: float) -> np.ndarray:
    """One half-step on a distribution over all 2**sites configurations (bit i = site i
    small): the pairs (first + 2m, first + 2m + 1), each swapping forward (small at the first
    site, large at the second) with p and back with q."""
    states = np.arange(2**sites)
    for m in range(sites // 2):
        i, j = (first + 2 * m) % sites, (first + 2 * m + 1) % sites
        bit_i, bit_j = (states >> i) & 1, (states >> j) & 1
        swapped = states ^ ((1 << i) | (1 << j))
        forward = (bit_i == 1) & (bit_j == 0)
        backward = (bit_i == 0) & (bit_j == 1)
        moved = np.where(forward, p, np.where(backward, q, 0.0)) * prob
        prob = prob - moved
        np.add.at(prob, swapped, moved)
    return prob


def _pair_measure(sites: int, first: int, z: float, r: float) -> np.ndarray:
    """The product over the pairs of a half-step (from ``first``) with w(10) = 1,
    w(01) = r, w(00) = w(11) = √r, times the fugacity z per particle, normalised."""
    states = np.arange(2**sites)
    weight = np.ones(2**sites)
    for m in range(sites // 2):
        i, j = (first + 2 * m) % sites, (first + 2 * m + 1) % sites
        a, b = (states >> i) & 1, (states >> j) & 1
        pair = np.select([(a == 1) & (b == 0), (a == 0) & (b == 1)], [1.0, r], np.sqrt(r))
        weight *= pair * z ** (a + b)
    return weight / weight.sum()


@pytest.mark.parametrize("sites", [8, 12])
@pytest.mark.parametrize(("f", "q"), CASES)
def test_the_pair_measure_is_stationary_under_both_half_steps(sites, f, q):
    p = f + q
    r = (1.0 - p) / (1.0 - q)
    for z in (0.4, 1.0, 2.5):
        before_a = _pair_measure(sites, 0, z, r)
        after_a = _half_step(before_a, sites, 0, p, q)
        np.testing.assert_allclose(after_a, _pair_measure(sites, 1, z, r), rtol=0, atol=1e-12)
        after_b = _half_step(after_a, sites, 1, p, q)
        np.testing.assert_allclose(after_b, before_a, rtol=0, atol=1e-12)


@pytest.mark.parametrize(("f", "q"), CASES)
def test_the_canonical_stationary_state_is_the_pair_measure_and_unique(f, q):
    sites, n = 10, 4
    p = f + q
    r = (1.0 - p) / (1.0 - q)
    states = np.arange(2**sites)
    mask = np.array([bin(s).count("1") == n for s in states])
    columns = []
    for s in states[mask]:
        start = np.zeros(2**sites)
        start[s] = 1.0
        full = _half_step(_half_step(start, sites, 0, p, q), sites, 1, p, q)
        columns.append(full[mask])
    step = np.array(columns).T
    values, vectors = np.linalg.eig(step)
    ones = np.abs(values - 1.0) < 1e-9
    assert ones.sum() == 1  # one stationary state among the n-particle configurations
    pi = np.real(vectors[:, ones][:, 0])
    pi /= pi.sum()
    expected = _pair_measure(sites, 0, 1.0, r)[mask]
    np.testing.assert_allclose(pi, expected / expected.sum(), rtol=0, atol=1e-12)


@pytest.mark.parametrize("sites", [8, 12])
@pytest.mark.parametrize(("f", "q"), CASES)
def test_the_current_is_the_cores_to_1e_12(sites, f, q):
    p = f + q
    r = (1.0 - p) / (1.0 - q)
    states = np.arange(2**sites)
    first, second = states & 1, (states >> 1) & 1
    for z in (0.3, 1.0, 3.0):
        pi = _pair_measure(sites, 0, z, r)
        # the density of the ring: its two sublattices differ by the current (±J/2)
        rho = 0.5 * float(pi @ (first + second))
        # Bond (0, 1) is tried once per full step, in the first half-step.
        current = p * float(pi @ (first * (1 - second))) - q * float(pi @ ((1 - first) * second))
        core = float(exact.remix_current(rho, f, remix=q))
        assert abs(current - core) < 1e-12, (rho, current, core)


def _ring_current(f: float, q: float, rho: float, seed: int) -> tuple[float, float]:
    """The current per bond per full step of rings of 1024 sites at density ``rho``, measured
    by a numpy simulation of the rule, and its standard error over 32 independent rings."""
    rings, sites, burn, steps = 32, 1024, 400, 2000
    rng = np.random.default_rng(seed)
    lattice = np.zeros((rings, sites), dtype=bool)
    n = round(rho * sites)
    for ring in lattice:
        ring[rng.choice(sites, n, replace=False)] = True
    crossings = np.zeros(rings)
    for step in range(burn + steps):
        for first in (0, 1):
            upper = lattice[:, first::2]
            lower = np.roll(lattice, -1, axis=1)[:, first::2]
            u = rng.random(upper.shape)
            forward = upper & ~lower & (u < f + q)
            backward = ~upper & lower & (u < q)
            swap = forward | backward
            new = lattice.copy()
            idx = np.arange(first, sites, 2)
            new[:, idx] = np.where(swap, lower, upper)
            new[:, (idx + 1) % sites] = np.where(swap, upper, lower)
            lattice = new
            if step >= burn:
                crossings += forward.sum(axis=1) - backward.sum(axis=1)
    per_ring = crossings / (steps * sites)
    return float(per_ring.mean()), float(per_ring.std(ddof=1) / np.sqrt(rings))


@pytest.mark.slow
@pytest.mark.parametrize(("f", "q", "rho"), [(0.1, 0.5, 0.5), (0.1, 0.2, 0.3), (0.1, 0.8, 0.3)])
def test_the_current_matches_long_ring_runs_within_four_standard_errors(f, q, rho):
    measured, error = _ring_current(f, q, rho, seed=21)
    expected = float(exact.remix_current(rho, f, remix=q))
    assert abs(measured - expected) < 4.0 * error, (measured, error, expected)
    # and the mean field (p - q) ρ(1 - ρ) is far outside
    assert abs(measured - f * rho * (1.0 - rho)) > 10.0 * error


def test_the_stirring_limit_diffuses_as_a_persistent_walk():
    """At f = 0 every tried pair swaps with q whatever it holds, so the density follows one
    particle's walk exactly; its variance grows by 2q/(1-q) per full step."""
    for q in (0.2, 0.5, 0.8):
        width = 4001
        # probability of (position, next partner to the right / left)
        right = np.zeros(width)
        left = np.zeros(width)
        right[width // 2] = 1.0
        positions = np.arange(width) - width // 2
        variances = []
        for half_step in range(2 * 400):
            # a swap moves the walker to its partner, whose next partner lies further on;
            # no swap leaves it, and its next partner is on the other side
            right, left = (
                np.roll(right, 1) * q + left * (1.0 - q),
                np.roll(left, -1) * q + right * (1.0 - q),
            )
            if half_step % 2 == 1:
                total = right + left
                variances.append(float(total @ positions**2 - (total @ positions) ** 2))
        growth = (variances[-1] - variances[-101]) / 100.0
        expected = 2.0 * float(exact.remix_rule_diffusivity(0.3, 0.0, 2, k=1.0, remix=q)) * 2
        assert abs(growth - 2.0 * q / (1.0 - q)) < 1e-9
        assert abs(growth - expected) < 1e-9


@pytest.mark.parametrize("q", [0.2, 0.5])
def test_the_steady_state_is_the_exact_stationary_profile_as_n_grows(q):
    """The continuum's steady column against the canonical stationary state of the rule, row
    by row: L1 falls as 1/N (its interface is a few rows thick at fixed k and q, so the
    difference is the continuum's row average against the lattice's occupation), and the
    automaton's closure is closer than the mean field's. (At q = 0.8 the interface is 8 rows
    thick and N·L1 still grows by 12% from 60 to 120 rows, the canonical measure's tilt;
    the logit slope below checks that case.)"""
    k, phi0 = 0.1, 0.3
    scaled = []
    for height in (30, 60, 120):
        stationary = exact.remix_stationary(height, phi0=phi0, k=k, remix=q)
        l1 = {}
        for closure in ("automaton", "mean_field"):
            sol = continuum.solve(
                phi0=phi0, k=k, cells=4 * height, closure=closure, remix=q, height=height, tau=10.0
            )
            rows = compare.block_average(np.asarray(sol.phi), 4)[-1]
            l1[closure] = float(np.mean(np.abs(rows - stationary)))
        # (at 30 rows the canonical measure's own finite-size tilt still dominates)
        assert height == 30 or l1["automaton"] < l1["mean_field"], (height, l1)
        scaled.append(l1["automaton"] * height)
    assert max(scaled) < 0.5
    # N·L1 settles: the last doubling changes it by under 5%
    assert abs(scaled[-1] / scaled[-2] - 1.0) < 0.05, scaled


def test_the_steady_logit_slope_is_the_stationary_measures():
    """The zero-flux column of the automaton's closure is the logistic whose logit falls by
    ln(1 + f/q) per row, the stationary product measure's (grand canonical: the canonical
    profile of 60 rows is 2.6% steeper still, a finite-size effect of fixing n)."""
    height, k, q, phi0 = 60, 0.1, 0.8, 0.3
    sol = continuum.solve(
        phi0=phi0, k=k, cells=8 * height, closure="automaton", remix=q, height=height, tau=5.0
    )
    phi = np.asarray(sol.phi)[-1]
    middle = (phi > 0.1) & (phi < 0.9)
    logit = np.log(phi[middle] / (1.0 - phi[middle]))
    slope = np.polyfit(np.asarray(sol.zeta)[middle], logit, 1)[0]
    expected = -height * np.log1p(k / q)
    assert abs(slope / expected - 1.0) < 1e-3, (slope, expected)


def test_a_solver_of_the_remixing_rule_continues_bit_for_bit_and_refuses_a_checkpoint(tmp_path):
    """From a deterministic start (φ0 in every cell) the solver continues solve bit for bit;
    from the balanced start solve also averages the shocks over their wandering, a mean over
    the history that the stepping solver does not hold."""
    fields = dict(k=0.1, cells=80, closure="automaton", remix=0.5, height=40)
    solver = continuum.Solver(0.3, init=np.full(80, 0.3), **fields)
    solver.advance_to(0.2)
    later = solver.record([0.5])
    straight = continuum.solve(0.3, init=np.full(80, 0.3), tau=[0.2, 0.5], **fields)
    np.testing.assert_array_equal(straight.phi[1:], later.phi)
    balanced = continuum.solve(0.3, tau=[0.2, 0.5], **fields)
    assert np.abs(np.asarray(balanced.phi) - np.asarray(straight.phi)).max() > 1e-6
    assert later.diffusion == straight.diffusion > 0.0
    with pytest.raises(ValueError, match="checkpoint of the automaton closure with remixing"):
        solver.save(tmp_path / "remix.ksv")


def test_a_mixture_with_remixing_takes_the_rule_in_each_partial_sum():
    """With the sieve all ones the smallest species is, bit for bit, the binary column of the
    remixing rule, and every species is conserved."""
    fields = dict(
        k=0.1,
        cells=60,
        closure="automaton",
        remix=0.4,
        height=30,
        tau=[0.3, 0.8],
        scheme="muscl",
        cfl=0.8,
    )
    mixture = continuum.solve(fractions=(0.3, 0.3, 0.4), **fields)
    binary = continuum.solve(phi0=0.3, **fields)
    np.testing.assert_array_equal(mixture.phi, binary.phi)
    totals = np.asarray(mixture.concentrations).mean(axis=-1)
    np.testing.assert_allclose(totals, [[0.3] * 2, [0.3] * 2, [0.4] * 2], rtol=0, atol=1e-13)
