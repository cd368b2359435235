"""The current measured on periodic rings, its table over the simplex, and the continuum that
interpolates it (``closure="automaton"`` with a sieve other than all ones)."""

from __future__ import annotations

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import _core
from kinsieve.continuum import current_table as ct
from kinsieve.exact.binary import tasep_current

TARGET_SIEVE = ((0.0, 0.5, 1.0), (0.0, 0.0, 0.7), (0.0, 0.0, 0.0))
ONES3 = ((1.0,) * 3,) * 3


def small_spec(sieve, f, **fields):
    """A cheap plan: rings of 200 sites, 4 words of 64, the default steps."""
    plan = dict(grid=10, length=200, words=4, seed=3)
    plan.update(fields)
    return ct.TableSpec(sieve, f, **plan)


def test_spec_normalises_round_trips_and_keys_by_content():
    spec = small_spec(TARGET_SIEVE, 0.5)
    assert (spec.burn_in, spec.steps) == (300, 500)
    assert ct.TableSpec(TARGET_SIEVE, 0.05).steps == 2000
    assert ct.TableSpec.from_dict(spec.to_dict()) == spec
    assert spec.key() == small_spec(TARGET_SIEVE, 0.5).key()
    assert spec.key() != small_spec(TARGET_SIEVE, 0.5, seed=4).key()
    with pytest.raises(ValueError, match="f"):
        ct.TableSpec(TARGET_SIEVE, 0.0)
    with pytest.raises(ValueError, match="sieve"):
        ct.TableSpec(((0.0, 1.5), (0.0, 0.0)), 0.5)
    with pytest.raises(ValueError, match="grid"):
        ct.build(small_spec(TARGET_SIEVE, 0.5, grid=7))


def test_levels_bracket_the_frequencies():
    assert ct.levels_for([0.5, 0.5]) == (0.5,)
    assert ct.levels_for([0.0, 0.12, 0.45]) == (0.1, 0.2, 0.3, 0.4, 0.5)
    assert ct.levels_for([0.01, 0.03]) == (0.05,)
    assert ct.levels_for([0.0]) == (0.05,)


@pytest.mark.parametrize("f", [0.3, 0.9])
def test_all_ones_rings_carry_the_exact_current(f):
    # Binary and ternary, sieve all ones: every partial sum is the binary rule's ring, whose
    # exact current at fixed count is the canonical pair measure (core). Tolerance 5 SE: the
    # SE comes from 16 words (15 degrees of freedom), whose t quantile for a 1% chance over
    # the ~40 comparisons of a test is 5.
    # The canonical ring current is within 1/length of the N → ∞ TASEP current J.
    for sieve in (((1.0, 1.0), (1.0, 1.0)), ONES3):
        table = ct.build(small_spec(sieve, f, grid=5))
        partial = np.cumsum(table.fractions, axis=1)[:, :-1]
        for row, sums in enumerate(partial):
            for i, y in enumerate(sums):
                particles = round(y * 200)
                exact = _core.canonical_ring_current(200, particles, f)
                se = table.stderr[row, i]
                assert abs(table.current[row, i] - exact) <= 5 * se + 1e-12, (y, f)
                assert abs(exact - float(tasep_current(y, f))) < 1.0 / 200


def test_a_seed_repeats_on_any_thread_count_and_the_cache_returns_it(tmp_path, monkeypatch):
    monkeypatch.setenv("KINSIEVE_CACHE_DIR", str(tmp_path))
    spec = small_spec(TARGET_SIEVE, 0.5, grid=4, words=2)
    first = ct.cached(spec)
    assert list((tmp_path / "current_tables").glob("*.npz"))
    assert ct.cached(spec) == first
    assert ct.build(spec) == first
    np.testing.assert_allclose(first.fractions.sum(axis=1), 1.0, rtol=0, atol=1e-15)
    # a ring of one species carries nothing; the current of a partial sum is positive inside
    pure = np.isclose(first.fractions.max(axis=1), 1.0)
    assert np.all(first.current[pure] == 0.0)
    inside = np.all(first.fractions > 0, axis=1)
    assert np.all(first.current[inside] > 0)


def test_interpolation_error_is_bounded_on_held_out_compositions():
    # Table on shares in steps of 1/10; held out: the compositions of steps of 1/20 that are
    # not nodes, measured by rings with the same plan. Piecewise-linear interpolation errs by
    # at most h²/8 · max|∂²R| with h = 0.1; with the residual's curvature below 2 (it is a
    # fraction of the mean field's, whose curvature is at most 2 · max sieve) that is 0.0025
    # in the units of the flux over f.
    f = 0.5
    table = ct.build(small_spec(TARGET_SIEVE, f))
    held = [(a / 20, b / 20) for a in range(1, 20, 2) for b in range(1, 20 - a, 2)][::3]
    x = np.array([[a, b, 1.0 - a - b] for a, b in held]).T
    measured = np.zeros_like(x)
    se = np.zeros_like(x)
    for p, (a, b) in enumerate(held):
        counts = [round(a * 200), round(b * 200), 200 - round(a * 200) - round(b * 200)]
        mean, err = _core.ring_current(
            counts,
            np.array(TARGET_SIEVE),
            remix=0.0,
            f=f,
            length=200,
            words=4,
            burn_in=300,
            steps=500,
            seed=11 + p,
        )
        k = np.concatenate([[0.0], mean, [0.0]]) / f
        measured[:, p] = k[1:] - k[:-1]
        se[:, p] = np.concatenate([err, [0.0]]) / f + np.concatenate([[0.0], err]) / f
    interpolated = _core.measured_flux(
        np.ascontiguousarray(x),
        np.array(TARGET_SIEVE),
        grid=10,
        levels=[f],
        current=np.ascontiguousarray(table.current[None]),
        f=f,
    )
    error = np.abs(interpolated - measured)
    assert np.all(error <= 0.0025 + 4 * se), error.max()


def test_measured_solve_conserves_and_matches_the_mean_field_plumbing():
    # A "table" that is exactly the mean field must give the mean-field solve.
    sieve = np.array(TARGET_SIEVE)
    f, cells = 0.5, 60
    nodes = ct.build(small_spec(TARGET_SIEVE, f, grid=4, words=2, steps=1, burn_in=0)).fractions
    mf = _core.mixture_flux(np.ascontiguousarray(nodes.T), sieve, closure="mean_field", k=1.0)
    current = f * np.cumsum(mf, axis=0)[:-1].T
    start = np.ascontiguousarray(np.repeat(np.array([[0.3], [0.3], [0.4]]), cells, axis=1))
    freq = np.full(cells - 1, f)
    tau = np.array([0.2, 0.6])
    got = _core.solve_mixture_measured(
        freq,
        start,
        sieve,
        tau,
        grid=4,
        levels=[f],
        current=np.ascontiguousarray(current[None]),
        k=f,
    )
    want = _core.solve_mixture(freq, start, sieve, tau, scheme="godunov", closure="mean_field", k=f)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.sum(axis=2), start.sum(axis=1)[None].repeat(2, 0), atol=1e-12)


@pytest.mark.slow
def test_solve_takes_the_measured_current_for_a_general_sieve(tmp_path, monkeypatch):
    monkeypatch.setenv("KINSIEVE_CACHE_DIR", str(tmp_path))
    fields = dict(fractions=(0.3, 0.3, 0.4), sieve=TARGET_SIEVE, k=0.5, cells=100, tau=[0.4])
    measured = ks.continuum.solve(closure="automaton", **fields)
    mean_field = ks.continuum.solve(closure="mean_field", **fields)
    assert measured.spec.scheme == "godunov"
    np.testing.assert_allclose(np.asarray(measured.fractions).sum(axis=1), 1.0, atol=1e-12)
    assert np.all(np.asarray(measured.fractions) >= 0.0)
    # the automaton's current exceeds the mean field: the smallest species sinks faster and
    # the largest rises faster (mean heights at τ = 0.4: 0.085 against 0.096, 0.281 against
    # 0.267)
    zeta = np.asarray(measured.zeta)
    heights = [np.asarray(sol.fractions)[0] @ zeta / 100 for sol in (measured, mean_field)]
    assert heights[0][0] < heights[1][0] - 0.005
    assert heights[0][2] > heights[1][2] + 0.005
    assert not np.allclose(measured.fractions, mean_field.fractions)
    with pytest.raises(ValueError, match="remix"):
        ks.continuum.solve(closure="automaton", remix=0.2, height=100, **fields)


def test_one_composition_is_measured_with_the_table_plan():
    spec = small_spec(ONES3, 0.5, words=16)
    mean, se = ct.measure(spec, (0.25, 0.25, 0.5))
    for i, y in enumerate((0.25, 0.5)):
        exact = _core.canonical_ring_current(200, round(200 * y), 0.5)
        assert abs(mean[i] - exact) <= 5 * se[i]
    with pytest.raises(ValueError, match="whole counts"):
        ct.measure(spec, (0.3333, 0.3333, 0.3334))
