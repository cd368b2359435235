"""kinsieve.compare: same grid for automaton and continuum; the automaton closure matches."""

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import compare, continuum


def test_pair_rows_removes_a_row_parity_oscillation():
    phi = np.tile(np.r_[0.6, 0.4] * np.ones((3, 1)), 2)  # rows alternate 0.6, 0.4
    np.testing.assert_allclose(compare.pair_rows(phi), 0.5)
    assert compare.pair_rows(np.ones((1, 5))).shape == (1, 2)


def test_onto_pairs_is_exact_for_one_cell_per_row_and_conserves_with_a_velocity():
    sol = continuum.solve(phi0=0.3, cells=40, tau=[0.0, 0.5], scheme="muscl")
    np.testing.assert_allclose(compare.onto_pairs(sol, 40), compare.pair_rows(sol.phi))
    vel = continuum.solve(phi0=0.3, velocity="bagnold", cells=40, tau=[0.0, 0.5])
    paired = compare.onto_pairs(vel, 20)
    assert paired.shape == (2, 10)
    # The row pairs hold ∫ φ dζ of the piecewise-constant cells.
    np.testing.assert_allclose(paired.mean(axis=1), vel.phi @ np.diff(vel.edges))


def test_fronts_of_a_two_shock_profile():
    zeta = (np.arange(100) + 0.5) / 100
    phi = np.where(zeta < 0.2, 1.0, np.where(zeta < 0.7, 0.4, 0.0))[None, :]
    bottom, top = compare.fronts(zeta, phi, 0.4)[0]
    assert bottom == pytest.approx(0.2, abs=0.01)
    assert top == pytest.approx(0.7, abs=0.01)
    np.testing.assert_array_equal(compare.fronts(zeta, np.full((1, 100), 0.4), 0.4), [[0.0, 1.0]])


def test_pair_centres_are_the_middle_of_each_pair_of_rows():
    np.testing.assert_allclose(compare.pair_centres(4), [0.25, 0.75])
    # a lone top row is dropped, as pair_rows drops it: the pairs keep their own centres
    np.testing.assert_allclose(compare.pair_centres(5), [0.2, 0.6])
    assert compare.pair_centres(5).shape == compare.pair_rows(np.zeros((1, 5))).shape[1:]


def test_l1_distance_integrates_over_a_uniform_grid():
    a = np.array([[1.0, 0.0, 0.0, 0.0], [0.5, 0.5, 0.5, 0.5]])
    # one profile per row: ∫ abs(a - b) dζ with cells of width 1/4
    np.testing.assert_allclose(compare.l1_distance(a, np.zeros(4)), [0.25, 0.5])
    assert compare.l1_distance(a[0], a[1]) == pytest.approx(0.5)
    assert compare.l1_distance(a, a).tolist() == [0.0, 0.0]


def test_compare_refuses_mismatched_times():
    run = ks.simulate(20, 64, phi0=0.5, k=0.5, steps=10, seed=1)
    sol = continuum.solve(phi0=0.5, cells=20, tau=[0.0, 0.1])
    with pytest.raises(ValueError, match="run's times"):
        compare.compare(run, sol)


def test_swapped_compare_arguments_are_a_type_error_naming_the_order():
    run = ks.simulate(20, 64, phi0=0.5, k=0.5, steps=10, seed=1)
    sol = continuum.solve(phi0=0.5, cells=20, tau=run.tau)
    with pytest.raises(TypeError, match=r"run first and the continuum solution second"):
        compare.compare(sol, run)
    with pytest.raises(TypeError, match=r"run \(the first argument\) must be a kinsieve.Run"):
        compare.compare(run.phi, sol)
    with pytest.raises(TypeError, match=r"sol \(the second argument\) must be a kinsieve"):
        compare.compare(run, sol.phi)
    with pytest.raises(TypeError, match=r"continuum_for: run \(the first argument\)"):
        compare.continuum_for(sol)
    assert compare.compare(run, sol).l1.shape == run.tau.shape


@pytest.fixture(scope="module")
def ensemble():
    # k = 0.5, φ0 = 0.5, height 200, 2000 columns, to τ = 0.6 (before the triple point
    # τ* = 0.73 of the automaton's flux). Fixed seed.
    return ks.simulate(
        200, 2000, phi0=0.5, profile="simple", k=0.5, steps=480, seed=7, record_every=48
    )


def test_automaton_closure_puts_the_shocks_where_the_automaton_has_them(ensemble):
    sol = compare.continuum_for(ensemble, closure="automaton", scheme="weno5")
    result = compare.compare(ensemble, sol)
    assert result.zeta.shape == (100,)
    # Every front of every record within one row (statistical: 2000 columns; the observed
    # gaps are below 0.8 rows for this seed).
    assert np.all(result.front_gap_rows < 1.0), result.front_gap_rows
    assert result.mean_l1 < 0.03


def test_mean_field_visibly_misplaces_them(ensemble):
    sol = compare.continuum_for(ensemble, closure="mean_field", scheme="weno5")
    result = compare.compare(ensemble, sol)
    # The mean-field shocks lag: by τ = 0.6 they are about 20 rows off.
    assert np.all(result.front_gap_rows[-1] > 15)
    automaton = compare.compare(ensemble, compare.continuum_for(ensemble, closure="automaton"))
    assert result.mean_l1 > 2 * automaton.mean_l1


def test_comparison_plot_has_three_maps_and_the_fronts(ensemble):
    sol = compare.continuum_for(ensemble, closure="automaton")
    fig = compare.compare(ensemble, sol).plot()
    titles = [ax.get_title() for ax in fig.axes]
    for title in ("automaton", "continuum", "automaton − continuum", "fronts"):
        assert title in titles
