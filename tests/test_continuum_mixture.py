"""The multi-component continuum with remixing diffusion against the closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from kinsieve import continuum, exact

#: A hyperbolic uneven ternary sieve (s02 ≥ max(s01, s12)).
UNEVEN = np.array([[0.0, 0.5, 1.0], [0.0, 0.0, 0.7], [0.0, 0.0, 0.0]])
TERNARY = (0.3, 0.3, 0.4)


def _l1_per_cell(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).sum(axis=0).mean())


@pytest.mark.parametrize(
    ("fractions", "sieve", "scheme", "remix"),
    [
        (TERNARY, None, "muscl", 0.0),
        ((0.3, 0.7), None, "weno5", 0.2),
        (TERNARY, UNEVEN, "godunov", 0.2),
        ((0.1, 0.2, 0.3, 0.4), None, "godunov", 0.3),
        ((0.1, 0.2, 0.3, 0.4), np.full((4, 4), 0.6), "godunov", 0.3),
        ((0.15, 0.25, 0.2, 0.4), None, "muscl", 0.0),
    ],
)
def test_every_species_is_conserved_and_bounded(fractions, sieve, scheme, remix):
    height = 20 if remix else None
    sol = continuum.solve(
        fractions=fractions,
        sieve=sieve,
        remix=remix,
        height=height,
        k=0.5,
        cells=120,
        tau=[0.3, 0.9, 2.5],
        scheme=scheme,
        profile="bagnold",
    )
    species = len(fractions)
    assert sol.fractions.shape == (3, species, 120)
    assert np.abs(sol.masses - np.asarray(fractions)).max() < 1e-14
    assert np.abs(sol.fractions.sum(axis=1) - 1.0).max() < 1e-14
    # First order keeps every fraction in [0, 1] exactly; the high-order partial sums are
    # each in [0, 1] and their differences may fall below 0 by round-off only.
    floor = 0.0 if scheme == "godunov" else -1e-15
    assert sol.fractions.min() >= floor
    assert sol.fractions.max() <= 1.0
    assert (sol.peclet is None) == (remix == 0.0)


@pytest.mark.parametrize(
    ("sieve", "scheme", "closure", "tau", "largest"),
    [
        (None, "muscl", "mean_field", 0.4, 0.0008),
        (None, "muscl", "mean_field", 1.0, 0.00025),
        (None, "godunov", "automaton", 0.4, 0.0022),
        (UNEVEN, "godunov", "mean_field", None, 0.014),
    ],
)
def test_ternary_shocks_converge_at_first_order(sieve, scheme, closure, tau, largest):
    if tau is None:  # an uneven sieve's closed form holds up to the first interaction
        tau = 0.8 * exact.ternary_shocks(TERNARY, sieve=sieve).interaction_tau
    errors = []
    grids = np.array([100, 200, 400, 800])
    for cells in grids:
        sol = continuum.solve(
            fractions=TERNARY, sieve=sieve, cells=cells, tau=tau, scheme=scheme, closure=closure
        )
        closed = exact.ternary(sol.zeta, tau, TERNARY, sieve=sieve, closure=closure)
        errors.append(_l1_per_cell(sol.fractions[0], closed))
    order = -np.polyfit(np.log(grids), np.log(errors), 1)[0]
    # Measured (L1 summed over species, mean over cells, at 100 … 800 cells): sieve ones
    # MUSCL-Hancock at its three-species CFL 0.8: 0.0057, 0.0029, 0.0014, 0.00072 (past the
    # first interaction, at τ = 1: 1.6e-3, 8.0e-4, 4.0e-4, 2.0e-4; at τ = 1.5 the column is
    # layered to 2e-16); automaton
    # closure (Godunov) 0.0163, 0.0076, 0.0043, 0.0020; uneven sieve (local Lax-Friedrichs)
    # 0.098, 0.051, 0.0255, 0.0128.
    assert 0.9 < order < 1.15, errors
    assert errors[-1] < largest


def test_binary_remixing_converges_to_gray_chugunov():
    height, k, q, phi0 = 40, 0.25, 0.5, 0.4
    pe = exact.peclet(height, k=k, remix=q)
    errors = []
    for cells in (50, 100, 200):
        sol = continuum.solve(phi0, k=k, cells=cells, tau=[4.0, 6.0], remix=q, height=height)
        assert sol.peclet == pytest.approx(pe)
        assert sol.diffusion == pytest.approx(q / (k * height))
        rows = np.diff(exact.gray_chugunov_mass(sol.edges, phi0, peclet=pe)) * cells
        errors.append(float(np.abs(sol.phi[-1] - rows).mean()))
        assert np.abs(sol.phi[-1] - sol.phi[0]).max() < 1e-7  # settled far below the error
    # Measured 2.3e-4, 5.8e-5, 1.4e-5: second order (the diffusion is centred).
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all(ratios > 3.5), errors
    assert errors[-1] < 2e-5


def test_remixing_steady_state_approaches_the_exact_stationary_state():
    k, q, phi0, per_row = 0.5, 0.25, 0.4, 4
    l1, worst = [], []
    for height in (10, 20, 40):
        cells = per_row * height
        sol = continuum.solve(phi0, k=k, cells=cells, tau=[6.0], remix=q, height=height)
        rows = sol.phi[-1].reshape(height, per_row).mean(axis=1)
        gap = np.abs(rows - exact.remix_stationary(height, phi0=phi0, k=k, remix=q))
        l1.append(float(gap.mean()))
        worst.append(float(gap.max()))
    # Measured L1 0.0218, 0.0114, 0.0057: ∝ 1/N. At fixed k, q the interface stays about
    # 1/log(1 + f/q) rows thick, so the largest row error stays at 0.053.
    ratios = np.array(l1[:-1]) / np.array(l1[1:])
    assert np.all((ratios > 1.85) & (ratios < 2.15)), l1
    assert max(worst) - min(worst) < 0.005


def test_at_fixed_peclet_every_row_of_the_exact_state_approaches_the_continuum():
    k, phi0, pe, per_row = 0.05, 0.4, 10.0, 4
    l1, worst = [], []
    for height in (20, 40):
        q = k * height / pe
        sol = continuum.solve(phi0, k=k, cells=per_row * height, tau=4.0, remix=q, height=height)
        assert sol.peclet == pytest.approx(pe)
        rows = sol.phi[-1].reshape(height, per_row).mean(axis=1)
        gap = np.abs(rows - exact.remix_stationary(height, phi0=phi0, k=k, remix=q))
        l1.append(float(gap.mean()))
        worst.append(float(gap.max()))
    # Measured at N = 10, 20, 40 (80, 160): max 0.040, 0.026, 0.015 (0.0080, 0.0041),
    # L1 0.024, 0.0155, 0.0087 (0.0046, 0.0024): both fall like 1/N once Pe/N is small.
    assert np.all(np.array(worst[:-1]) / np.array(worst[1:]) > 1.6), worst
    assert np.all(np.array(l1[:-1]) / np.array(l1[1:]) > 1.6), l1


@pytest.mark.parametrize(("scheme", "closure"), [("muscl", "mean_field"), ("godunov", "automaton")])
def test_smallest_species_is_the_binary_solution_bit_for_bit(scheme, closure):
    fractions = (0.25, 0.25, 0.5)
    # at one CFL number: three species take a smaller one by default (see the next test)
    common = dict(
        profile="bagnold", cells=150, tau=[0.2, 0.7, 1.5], scheme=scheme, closure=closure, cfl=0.8
    )
    mixture = continuum.solve(fractions=fractions, **common)
    small = continuum.solve(0.25, **common)
    np.testing.assert_array_equal(mixture.fractions[:, 0], small.phi)
    all_but_largest = continuum.solve(0.5, **common)
    np.testing.assert_allclose(1.0 - mixture.fractions[:, 2], all_but_largest.phi, atol=1e-15)


@pytest.mark.parametrize("closure", ["mean_field", "automaton"])
@pytest.mark.parametrize("cells", [200, 400])
def test_three_species_keep_their_partial_sums_ordered_at_the_default_cfl(closure, cells):
    # At the binary default (CFL 1) MUSCL-Hancock lets these partial sums cross by up to 5e-7
    # (a ValueError naming scheme); three species default to a smaller CFL number.
    tau = [0.0, 0.14, 0.28, 0.42, 1.0]
    sol = continuum.solve(fractions=(0.3, 0.3, 0.4), k=0.5, cells=cells, tau=tau, closure=closure)
    assert sol.fractions.min() >= -1e-15
    with pytest.raises(ValueError, match=r"scheme.*cross"):
        continuum.solve(fractions=(0.3, 0.3, 0.4), k=0.5, cells=200, tau=tau, cfl=1.0)


def test_the_core_picks_a_bound_preserving_default_scheme():
    assert continuum.solve(fractions=TERNARY, cells=20, tau=0.1).scheme == "muscl"
    assert continuum.solve(fractions=TERNARY, sieve=UNEVEN, cells=20, tau=0.1).scheme == "godunov"
    assert continuum.solve(0.4, remix=0.1, height=20, cells=20, tau=0.1).scheme == "weno5"


def test_binary_remixing_is_the_mixture_of_two():
    sol = continuum.solve(0.3, cells=60, tau=[0.5, 1.0], remix=0.2, height=30)
    pair = continuum.solve(fractions=(0.3, 0.7), cells=60, tau=[0.5, 1.0], remix=0.2, height=30)
    np.testing.assert_array_equal(sol.fractions, pair.fractions)
    assert sol.fractions.shape == (2, 2, 60)


def test_exact_mixture_flux_is_the_core_flux():
    x = np.array([[0.2, 0.5], [0.3, 0.1], [0.5, 0.4]])
    np.testing.assert_allclose(
        exact.mixture_flux(x, UNEVEN)[:, 0],
        [0.2 * (0.5 * 0.3 + 0.5), 0.3 * (0.7 * 0.5 - 0.5 * 0.2), -0.5 * (0.2 + 0.7 * 0.3)],
    )


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            dict(
                fractions=(0.35, 0.3, 0.35),
                sieve=[[0, 0.7, 0.3], [0, 0, 0.7], [0, 0, 0]],
                scheme="godunov",
            ),
            "not hyperbolic",
        ),
        (dict(phi0=0.4, remix=0.2), "remix needs height"),
        (
            dict(fractions=TERNARY, sieve=UNEVEN, closure="automaton", remix=0.2, height=20),
            "measured without remixing",
        ),
        (
            dict(phi0=0.4, remix=0.6, k=0.5, height=20, closure="automaton"),
            r"f \+ q must be <= 1",
        ),
        (dict(fractions=TERNARY, sieve=UNEVEN, scheme="muscl"), "Lax-Friedrichs"),
        (dict(fractions=TERNARY, scheme="weno5"), "WENO5 does not keep"),
        (dict(phi0=0.4, sieve=np.ones((2, 2))), "sieve needs fractions"),
        (dict(phi0=0.4, remix=0.2, height=20, velocity="bagnold"), "velocity"),
        (dict(fractions=TERNARY, height=20), "height sets the remixing"),
        (dict(fractions=(0.5, 0.6)), "sum to 1"),
        (
            dict(
                fractions=(0.1, 0.2, 0.3, 0.4),
                sieve=np.triu(np.full((4, 4), 0.5)) + np.eye(4) * 0 + np.diag([0, 0, 0.2], 1),
                scheme="godunov",
            ),
            "every entry equal",
        ),
    ],
)
def test_bad_mixture_requests_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        continuum.solve(cells=40, tau=[0.1], **kwargs)


def test_a_remixing_solver_continues_and_reloads_bit_for_bit(tmp_path):
    solver = continuum.Solver(0.35, cells=80, remix=0.2, height=40)
    assert solver.peclet == pytest.approx(exact.peclet(40, k=0.5, remix=0.2))
    solver.advance_to(0.4)
    path = solver.save(tmp_path / "remix.ksv")
    later = solver.record([0.9, 1.6])
    loaded = continuum.Solver.load(path)
    assert loaded.diffusion == solver.diffusion
    assert loaded.remix == 0.2
    np.testing.assert_array_equal(loaded.record([0.9, 1.6]).phi, later.phi)
    straight = continuum.solve(0.35, cells=80, tau=[0.4, 0.9, 1.6], remix=0.2, height=40)
    np.testing.assert_array_equal(straight.phi[1:], later.phi)
    assert later.peclet == solver.peclet
    assert later.remix == 0.2
    with pytest.raises(ValueError, match="remix needs height"):
        continuum.Solver(0.35, remix=0.2)
    with pytest.raises(ValueError, match=r"f \+ q must be <= 1"):
        continuum.Solver(0.35, k=0.5, remix=0.6, height=40, closure="automaton")
