"""Exact results for remixing and mixtures: the stationary state, Gray-Chugunov, ternary shocks."""

import itertools
import pickle

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import exact

# --------------------------------------------------------------------------------------------
# The exact stationary state of remixing
# --------------------------------------------------------------------------------------------


def _brute_force_occupation(log_w, n):
    """Occupations of the canonical measure by listing every arrangement."""
    weights, occupied = 0.0, np.zeros(len(log_w))
    for sites in itertools.combinations(range(len(log_w)), n):
        w = np.exp(sum(log_w[h] for h in sites))
        weights += w
        occupied[list(sites)] += w
    return occupied / weights


@pytest.mark.parametrize(
    "log_w",
    [[0.0, -1.0, -3.0, -3.5, -10.0, -10.2, -40.0], [-5.0, 0.0, 3.0, -1.0, -2.0, 7.0, 7.0]],
)
def test_canonical_occupation_matches_enumeration(log_w):
    for n in range(len(log_w) + 1):
        got = exact.canonical_occupation(log_w, n)
        np.testing.assert_allclose(got, _brute_force_occupation(log_w, n), rtol=1e-12, atol=1e-15)


def _half_step_kernel(states, bonds, segregation, q):
    """Exact transition matrix of one half-step: every bond in ``bonds`` tried once."""
    index = {s: i for i, s in enumerate(states)}
    kernel = np.zeros((len(states), len(states)))
    for i, state in enumerate(states):
        outcomes = {state: 1.0}
        for h in bonds:
            lower, upper = state[h], state[h + 1]
            if lower == upper:
                continue
            # 1 = small: small above large swaps with f s + q, large above small with q.
            p = segregation[h] + q if upper == 1 else q
            branched = {}
            for config, weight in outcomes.items():
                swapped = list(config)
                swapped[h], swapped[h + 1] = swapped[h + 1], swapped[h]
                branched[tuple(swapped)] = branched.get(tuple(swapped), 0.0) + weight * p
                branched[config] = branched.get(config, 0.0) + weight * (1.0 - p)
            outcomes = branched
        for config, weight in outcomes.items():
            kernel[i, index[config]] += weight
    return kernel


def test_stationary_state_is_invariant_under_the_rule_itself():
    """The product measure of detailed balance is left unchanged by both half-steps of the
    automaton's own rule (exact transition matrices), and a sorted start converges to it."""
    height, n, q, sieve = 7, 3, 0.15, 0.8
    f = np.array([0.9, 0.3, 0.6, 0.05, 0.5, 0.7])
    states = [
        tuple(1 if h in c else 0 for h in range(height))
        for c in itertools.combinations(range(height), n)
    ]
    log_w = np.concatenate(([0.0], np.cumsum(np.log(q / (f * sieve + q)))))
    pi = np.array([np.exp(sum(log_w[h] for h in range(height) if s[h])) for s in states])
    pi /= pi.sum()
    even = _half_step_kernel(states, range(0, height - 1, 2), f * sieve, q)
    odd = _half_step_kernel(states, range(1, height - 1, 2), f * sieve, q)
    np.testing.assert_allclose(pi @ even, pi, atol=1e-15)
    np.testing.assert_allclose(pi @ odd, pi, atol=1e-15)
    start = np.zeros(len(states))
    start[states.index((1,) * n + (0,) * (height - n))] = 1.0
    long_run = start @ np.linalg.matrix_power(even @ odd, 4000)
    rows = long_run @ np.array(states, dtype=float)
    expected = exact.remix_stationary(height, phi0=n / height, profile=f, remix=q, sieve=sieve)
    np.testing.assert_allclose(rows, expected, atol=1e-12)


@pytest.mark.parametrize("profile", ["simple", "bagnold", "shear_band"])
@pytest.mark.parametrize("remix", [0.3, 1e-3, 1e-200, 5e-324])
def test_stationary_state_at_height_1000_with_extreme_weights(profile, remix):
    phi = exact.remix_stationary(1000, phi0=0.3, profile=profile, k=0.5, remix=remix)
    assert np.all(np.isfinite(phi))
    assert np.all((phi >= 0.0) & (phi <= 1.0))
    assert phi.sum() == pytest.approx(300.0, abs=1e-9)
    assert np.all(np.diff(phi) <= 1e-15)  # f ≥ 0: small particles never favour the top
    if remix < 1e-100:
        np.testing.assert_allclose(phi, np.arange(1000) < 300, atol=1e-150)


def test_stationary_state_limits_sorted_and_uniform():
    np.testing.assert_array_equal(
        exact.remix_stationary(20, phi0=0.25, remix=0.0), np.arange(20) < 5
    )
    near = exact.remix_stationary(20, phi0=0.25, remix=1e-9)
    np.testing.assert_allclose(near, np.arange(20) < 5, atol=1e-8)
    np.testing.assert_allclose(
        exact.remix_stationary(20, phi0=0.25, profile="plug", remix=0.4), np.full(20, 0.25)
    )


def test_balanced_start_with_unequal_columns_mixes_two_counts():
    height, columns, phi0, k, q = 10, 7, 0.33, 0.5, 0.2
    # round(0.33 * 70) = 23 small particles: five columns of 3 and two of 4, as placed.
    start = ks.initial_lattice(height, columns, phi0=phi0, seed=4)
    counts, tallies = np.unique(start.sum(axis=0), return_counts=True)
    assert counts.tolist() == [3, 4]
    assert tallies.tolist() == [5, 2]
    log_w = np.concatenate(([0.0], np.cumsum(-np.log1p(k / q * np.ones(height - 1)))))
    expected = (
        5 * exact.canonical_occupation(log_w, 3) + 2 * exact.canonical_occupation(log_w, 4)
    ) / 7
    got = exact.remix_stationary(height, columns, phi0=phi0, k=k, remix=q)
    np.testing.assert_allclose(got, expected, rtol=1e-13)
    assert got.sum() == pytest.approx(23 / 7, rel=1e-14)
    plug = exact.remix_stationary(height, columns, phi0=phi0, profile="plug", remix=q)
    np.testing.assert_allclose(plug, np.full(height, 23 / 70), rtol=1e-13)


def test_remix_arguments_are_checked():
    with pytest.raises(ValueError, match="remix"):
        exact.remix_stationary(10, phi0=0.5, k=0.9, remix=0.2)  # f + q > 1
    with pytest.raises(ValueError, match="remix"):
        exact.remix_stationary(10, phi0=0.5, profile="plug", remix=0.0)
    with pytest.raises(ValueError, match="sieve"):
        exact.remix_stationary(10, phi0=0.5, remix=0.2, sieve=1.5)
    with pytest.raises(ValueError, match="sieve"):
        exact.remix_stationary(10, phi0=0.5, remix=0.2, sieve=np.ones((3, 3)))
    as_array = exact.remix_stationary(10, phi0=0.5, remix=0.2, sieve=[[0.0, 0.4], [0.0, 0.0]])
    np.testing.assert_array_equal(
        as_array, exact.remix_stationary(10, phi0=0.5, remix=0.2, sieve=0.4)
    )
    with pytest.raises(TypeError, match="height"):
        exact.remix_stationary(10.0, phi0=0.5, remix=0.2)
    with pytest.raises(ValueError, match="columns"):
        exact.remix_stationary(10, 0, phi0=0.5, remix=0.2)
    with pytest.raises(ValueError, match="remix"):
        exact.peclet(10, k=0.5, remix=0.0)


# --------------------------------------------------------------------------------------------
# Gray & Chugunov: the continuum counterpart
# --------------------------------------------------------------------------------------------


def _derivative(func, x, h):
    """Fourth-order central difference."""
    return (-func(x + 2 * h) + 8 * func(x + h) - 8 * func(x - h) + func(x - 2 * h)) / (12 * h)


def test_peclet_mapping():
    assert exact.remix_diffusivity(200, k=0.5, remix=0.1) == pytest.approx(0.1 / (0.5 * 200))
    assert exact.peclet(200, k=0.5, remix=0.1, sieve=0.5) == pytest.approx(500.0)


@pytest.mark.parametrize("pe", [0.5, 10.0, 80.0])
@pytest.mark.parametrize("phi0", [0.1, 0.5, 0.85])
def test_gray_chugunov_solves_its_ode_and_keeps_its_mass(pe, phi0):
    zeta = np.linspace(0.01, 0.99, 99)
    h = 1e-3 / pe
    profile = lambda z: exact.gray_chugunov(z, phi0, peclet=pe)  # noqa: E731
    phi = profile(zeta)
    residual = _derivative(profile, zeta, h) + pe * phi * (1 - phi)  # zero-flux condition
    assert np.max(np.abs(residual)) < 1e-8 * pe
    assert float(exact.gray_chugunov_mass(1.0, phi0, peclet=pe)) == pytest.approx(phi0, abs=1e-14)
    mass = lambda z: exact.gray_chugunov_mass(z, phi0, peclet=pe)  # noqa: E731
    np.testing.assert_allclose(_derivative(mass, zeta, h), phi, atol=1e-9)


def test_gray_chugunov_tends_to_the_segregated_state():
    zeta = (np.arange(2000) + 0.5) / 2000
    sharp = (zeta < 0.3).astype(float)
    errors = [
        np.mean(np.abs(exact.gray_chugunov(zeta, 0.3, peclet=pe) - sharp)) for pe in (1e2, 1e3, 1e4)
    ]
    assert errors[0] > 5 * errors[1] > 25 * errors[2]  # L1 ∝ 1/Pe (2 log 2 / Pe)
    assert errors[2] < 2e-4
    np.testing.assert_array_equal(
        exact.gray_chugunov([0.0, 0.5, 1.0], 0.3, peclet=1e300), [1.0, 0.0, 0.0]
    )


def test_canonical_profile_converges_to_gray_chugunov_like_one_over_height():
    """At fixed Pe = k N / q (k = Pe q / N) the exact automaton profile approaches the row
    averages of Gray-Chugunov with error ≈ 0.73/N (the automaton's logit falls by
    log(1 + Pe/N) per row against Pe/N, and the column holds exactly n particles)."""
    pe, q, phi0 = 10.0, 0.5, 0.3
    errors = []
    for height in (100, 200, 400, 800):
        k = pe * q / height
        assert exact.peclet(height, k=k, remix=q) == pytest.approx(pe)
        phi = exact.remix_stationary(height, phi0=phi0, k=k, remix=q)
        edges = np.arange(height + 1) / height
        rows = np.diff(exact.gray_chugunov_mass(edges, phi0, peclet=pe)) * height
        errors.append(np.max(np.abs(phi - rows)))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    np.testing.assert_allclose(ratios, 2.0, atol=0.1)
    assert errors[-1] * 800 < 0.8


def test_travelling_wave_solves_the_pde_and_moves_at_the_jump_speed():
    pe, sieve, below, above = 40.0, 0.7, 0.9, 0.2
    diffusion = sieve / pe
    wave = lambda z, t: exact.gray_chugunov_wave(  # noqa: E731
        z, t, below, above, peclet=pe, sieve=sieve, position=0.4
    )
    zeta, tau, h = np.linspace(0.2, 0.6, 41), 0.3, 1e-3
    flux = lambda z: (  # noqa: E731
        sieve * wave(z, tau) * (1 - wave(z, tau))
        + diffusion * _derivative(lambda y: wave(y, tau), z, h)
    )
    residual = _derivative(lambda t: wave(zeta, t), tau, h) - _derivative(flux, zeta, h)
    assert np.max(np.abs(residual)) < 1e-6
    speed = exact.gray_chugunov_wave_speed(below, above, sieve=sieve)
    assert speed == pytest.approx(-sieve * (1 - below - above))
    # Smoothing moves no mass: the same integral as the sharp shock at 0.4 + c τ.
    centre = 0.4 + speed * tau
    side = np.linspace(0.0, 3.0, 300001)
    excess = np.trapezoid(wave(centre + side, tau) - above, side)
    deficit = np.trapezoid(below - wave(centre - side, tau), side)
    assert excess > 1e-3
    assert excess == pytest.approx(deficit, abs=1e-12)
    # The binary homogeneous start's bottom shock is this wave's sharp limit.
    bottom, _ = exact.homogeneous_shocks(0.5, 0.3)
    assert exact.gray_chugunov_wave_speed(1.0, 0.3) * 0.5 == pytest.approx(float(bottom))
    steep = exact.gray_chugunov_wave(
        np.array([0.39, 0.41]), 0.0, below, above, peclet=1e5, sieve=sieve, position=0.4
    )
    np.testing.assert_allclose(steep, [below, above], atol=1e-12)
    with pytest.raises(ValueError, match="below must exceed above"):
        exact.gray_chugunov_wave(0.5, 0.0, 0.2, 0.9, peclet=pe)


# --------------------------------------------------------------------------------------------
# Mixtures: the multi-component flux and the ternary shocks
# --------------------------------------------------------------------------------------------

GENERAL_SIEVE = np.array([[0.0, 0.6, 1.0], [0.0, 0.0, 0.8], [0.0, 0.0, 0.0]])
MIXTURES = [(0.3, 0.3, 0.4), (0.1, 0.7, 0.2), (0.6, 0.05, 0.35)]


def test_mixture_flux_reduces_to_binary_with_the_sieve_all_ones():
    x = np.random.default_rng(1).dirichlet([1, 1, 1, 1], size=50).T  # (4, 50)
    flux = exact.mixture_flux(x)
    np.testing.assert_allclose(flux.sum(axis=0), 0.0, atol=1e-16)
    np.testing.assert_allclose(flux[0], x[0] * (1 - x[0]), rtol=1e-14)
    not_largest = 1 - x[3]
    np.testing.assert_allclose(flux[:3].sum(axis=0), not_largest * (1 - not_largest), rtol=1e-13)


CLOSURES = [(None, "mean_field"), (GENERAL_SIEVE, "mean_field"), (None, "automaton")]


@pytest.mark.parametrize("fractions", MIXTURES)
@pytest.mark.parametrize(("sieve", "closure"), CLOSURES)
def test_ternary_shocks_obey_jump_conditions_and_conserve_mass(fractions, sieve, closure):
    shocks = exact.ternary_shocks(fractions, sieve=sieve, closure=closure, k=0.7)
    flux = exact.mixture_flux(shocks.states.T, sieve, closure=closure, k=0.7).T  # (5, 3)
    for i in range(4):
        jump = shocks.states[i + 1] - shocks.states[i]
        np.testing.assert_allclose(shocks.speeds[i] * jump, -(flux[i + 1] - flux[i]), atol=1e-14)
    for tau in np.linspace(0.0, shocks.interaction_tau, 7):
        edges = np.concatenate(([0.0], shocks.positions(tau), [1.0]))
        widths = np.diff(edges)
        assert np.all(widths >= -1e-15)
        np.testing.assert_allclose(widths @ shocks.states, fractions, atol=1e-14)
        x = exact.ternary(
            np.linspace(0, 1, 201), tau, fractions, sieve=sieve, closure=closure, k=0.7
        )
        np.testing.assert_allclose(x.sum(axis=0), 1.0, atol=1e-15)
        assert np.all((x >= 0.0) & (x <= 1.0))


@pytest.mark.parametrize("fractions", MIXTURES)
def test_ternary_with_sieve_ones_is_two_binary_solutions(fractions):
    """Built from the jump conditions, it must equal x0 = binary(x0) and x0 + x1 =
    binary(x0 + x1) up to the first interaction τ₁ = 1/(1 + x1)."""
    x0, x1, _ = fractions
    shocks = exact.ternary_shocks(fractions)
    assert shocks.interaction_tau == pytest.approx(1 / (1 + x1), rel=1e-14)
    assert shocks.interaction_zeta == pytest.approx((x0 + x1) / (1 + x1), rel=1e-14)
    np.testing.assert_allclose(shocks.speeds, [x0, x0 + x1, -(1 - x0), -(1 - x0 - x1)], atol=1e-15)
    zeta = np.random.default_rng(2).uniform(0, 1, 500)
    for tau in np.linspace(0.0, shocks.interaction_tau, 6):
        x = exact.ternary(zeta, tau, fractions)
        np.testing.assert_allclose(x[0], exact.homogeneous(zeta, tau, x0), atol=1e-12)
        np.testing.assert_allclose(x[0] + x[1], exact.homogeneous(zeta, tau, x0 + x1), atol=1e-12)
    final = exact.ternary(zeta, 1.5, fractions)  # fully layered by size
    expected = np.stack([zeta < x0, (zeta >= x0) & (zeta < x0 + x1), zeta >= x0 + x1])
    np.testing.assert_allclose(final, expected, atol=1e-12)


def test_mixture_flux_with_the_automaton_current():
    x = np.random.default_rng(4).dirichlet([1, 1, 1, 1], size=50).T
    auto = exact.mixture_flux(x, closure="automaton", k=0.5)
    np.testing.assert_allclose(auto.sum(axis=0), 0.0, atol=1e-15)
    np.testing.assert_allclose(auto[0], exact.flux(x[0], closure="automaton", k=0.5), rtol=1e-14)
    assert np.all(np.abs(auto[0]) > np.abs(exact.mixture_flux(x)[0]))  # J exceeds mean field
    # As k → 0 the exact current tends to mean field, so the partial-sum form must agree
    # with the pairwise form (a check of both).
    np.testing.assert_allclose(
        exact.mixture_flux(x, closure="automaton", k=1e-7), exact.mixture_flux(x), atol=1e-7
    )
    with pytest.raises(ValueError, match="sieve all ones"):
        exact.mixture_flux(x, GENERAL_SIEVE[[0, 1, 2, 2]][:, [0, 1, 2, 2]], closure="automaton")


@pytest.mark.parametrize("fractions", MIXTURES)
def test_ternary_with_the_automaton_current_is_two_binary_automata(fractions):
    x0, x1, _ = fractions
    k = 0.5
    shocks = exact.ternary_shocks(fractions, closure="automaton", k=k)
    zeta = np.random.default_rng(5).uniform(0, 1, 500)
    for tau in (0.1, shocks.interaction_tau, 0.9, 1.5):
        x = exact.ternary(zeta, tau, fractions, closure="automaton", k=k)
        small = exact.homogeneous(zeta, tau, x0, closure="automaton", k=k)
        not_large = exact.homogeneous(zeta, tau, x0 + x1, closure="automaton", k=k)
        np.testing.assert_allclose(x[0], small, atol=1e-12)
        np.testing.assert_allclose(x[0] + x[1], not_large, atol=1e-12)
    mean_field = exact.ternary_shocks(fractions)
    assert shocks.interaction_tau < mean_field.interaction_tau  # the exact current is faster


def test_ternary_without_the_middle_size_is_the_binary_solution():
    zeta = np.random.default_rng(3).uniform(0, 1, 400)
    for tau in (0.0, 0.2, 0.6, 0.99):
        x = exact.ternary(zeta, tau, (0.35, 0.0, 0.65))
        np.testing.assert_allclose(x[0], exact.homogeneous(zeta, tau, 0.35), atol=1e-12)
        np.testing.assert_allclose(x[1], 0.0, atol=1e-12)
    slow = GENERAL_SIEVE.copy()
    slow[0, 2] = 0.5  # the 0-2 pair alone sets the time scale
    shocks = exact.ternary_shocks((0.35, 0.0, 0.65), sieve=slow)
    assert shocks.interaction_tau == pytest.approx(2.0)
    for tau in (0.3, 1.9):
        x = exact.ternary(zeta, tau, (0.35, 0.0, 0.65), sieve=slow)
        np.testing.assert_allclose(x[0], exact.homogeneous(zeta, 0.5 * tau, 0.35), atol=1e-12)


def _rusanov(fractions, sieve, tau_end, cells):
    """First-order finite volumes of ∂τ x = ∂ζ F(x), zero flux at both walls."""
    dz = 1.0 / cells
    x = np.repeat(np.asarray(fractions, float)[:, None], cells, axis=1)
    alpha = 2.0  # bounds every characteristic speed for sieve entries ≤ 1
    steps = int(np.ceil(tau_end / (0.45 * dz / alpha)))
    dt = tau_end / steps
    for _ in range(steps):
        up = -exact.mixture_flux(x, sieve)
        inner = 0.5 * (up[:, :-1] + up[:, 1:]) - 0.5 * alpha * (x[:, 1:] - x[:, :-1])
        faces = np.pad(inner, ((0, 0), (1, 1)))
        x = x - dt / dz * np.diff(faces, axis=1)
    return x


def test_ternary_general_sieve_agrees_with_finite_volumes():
    """The shock structure for an uneven sieve (states from quadratic roots, Lax-checked) is
    what a conservative scheme converges to: L1 halves with the grid (first order)."""
    fractions = (0.3, 0.3, 0.4)
    tau = 0.8 * exact.ternary_shocks(fractions, sieve=GENERAL_SIEVE).interaction_tau
    errors = []
    for cells in (200, 400):
        centres = (np.arange(cells) + 0.5) / cells
        closed = exact.ternary(centres, tau, fractions, sieve=GENERAL_SIEVE)
        errors.append(np.abs(_rusanov(fractions, GENERAL_SIEVE, tau, cells) - closed).mean())
    assert errors[1] < 0.015
    assert errors[0] / errors[1] > 1.8


def test_ternary_arguments_are_checked():
    with pytest.raises(ValueError, match="sum to 1"):
        exact.ternary_shocks((0.3, 0.3, 0.3))
    with pytest.raises(ValueError, match="3 values"):
        exact.ternary_shocks((0.5, 0.5))
    with pytest.raises(ValueError, match="sieve"):
        exact.ternary_shocks((0.3, 0.3, 0.4), sieve=np.full((3, 3), 2.0))
    with pytest.raises(ValueError, match="past the first shock interaction"):
        exact.ternary(0.5, 0.95, (0.3, 0.3, 0.4), sieve=GENERAL_SIEVE)
    uneven = np.array([[0.0, 0.7, 0.3], [0.0, 0.0, 0.7], [0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="not hyperbolic"):
        exact.ternary_shocks((0.35, 0.3, 0.35), sieve=uneven)
    with pytest.raises(ValueError, match="no admissible state"):
        exact.ternary_shocks((0.7, 0.2, 0.1), sieve=uneven)
    with pytest.raises(ValueError, match="entropy condition"):
        exact.ternary_shocks((0.5, 0.45, 0.05), sieve=uneven)


# --------------------------------------------------------------------------------------------
# The former module path
# --------------------------------------------------------------------------------------------


def test_the_former_module_hands_on_the_same_objects():
    from kinsieve import exact_mixture

    assert set(exact_mixture.__all__) <= set(exact.__all__)
    for name in exact_mixture.__all__:
        assert getattr(exact_mixture, name) is getattr(exact, name)


def test_a_ternary_solution_pickled_under_the_former_module_loads():
    shocks = exact.ternary_shocks((0.3, 0.3, 0.4))
    # Protocol 0 names the class as "module\nname": the path such a pickle held before.
    data = pickle.dumps(shocks, protocol=0)
    old = data.replace(
        b"kinsieve.exact.mixture\nTernaryShocks", b"kinsieve.exact_mixture\nTernaryShocks"
    )
    assert old != data
    loaded = pickle.loads(old)
    assert isinstance(loaded, exact.TernaryShocks)
    np.testing.assert_array_equal(loaded.speeds, shocks.speeds)
    assert loaded.interaction_tau == shocks.interaction_tau
