"""Three sizes under constant f: the automaton's shocks against the ternary closed form and the
continuum at N = 400.

From a balanced start of x = (0.3, 0.3, 0.4) the column forms five layers separated by four
shocks (:func:`kinsieve.exact.ternary_shocks`). A shock's height in the automaton is where the
ensemble mean of the partial sum that jumps there (x0 or x0 + x1) crosses the midpoint of its
two closed-form states, interpolated between rows (:func:`kinsieve.scenes.mixture.shock_heights`,
the scene's own measure). The ensemble is split into independent replicas; the spread of their
heights gives the standard error of the pooled one.
"""

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import continuum, exact
from kinsieve.scenes.mixture import shock_heights

HEIGHT = 400
K = 0.5
FRACTIONS = (0.3, 0.3, 0.4)
REPLICAS = 16
COLUMNS = 2048  # per replica: 32 768 in all
#: Half-steps between records, and the records measured: τ = k t / (2N) = 0.14, 0.28, 0.42,
#: all before the first shock interaction (τ = 0.562 with the exact current, 0.769 mean field).
RECORD_EVERY = 224
STEPS = 3 * RECORD_EVERY
#: The target: every shock within one row of the exact-current closed form and continuum.
WITHIN_ROWS = 1.0
#: The standard error must be well below the target, so that the target tests the shocks and
#: not the sampling: one row is at least this many standard errors.
SE_PER_ROW = 5.0


def measure():
    """Record times, the automaton's shock heights in rows (pooled, and their standard
    errors), and by closure those of the closed form and the continuum: each ``(times, 4)``."""
    runs = [
        ks.simulate(
            HEIGHT,
            COLUMNS,
            fractions=FRACTIONS,
            profile="simple",
            k=K,
            init="balanced",
            seed=8100 + r,
            steps=STEPS,
            record_every=RECORD_EVERY,
            progress=False,
        )
        for r in range(REPLICAS)
    ]
    tau = np.asarray(runs[0].tau)
    zeta = np.asarray(runs[0].zeta)
    replicas = np.stack([np.asarray(run.fractions) for run in runs])  # (R, n, 3, N)
    mean = replicas.mean(axis=0)
    x = tuple(float(v) for v in mean[0].mean(axis=1))  # as placed (exact counts)
    shocks = {c: exact.ternary_shocks(x, closure=c, k=K) for c in ("automaton", "mean_field")}
    levels = shocks["automaton"]
    pooled = shock_heights(zeta, mean[1:], levels) * HEIGHT  # (times, 4)
    each = np.stack([shock_heights(zeta, rep[1:], levels) for rep in replicas]) * HEIGHT
    se = each.std(axis=0, ddof=1) / np.sqrt(REPLICAS)
    closed, solved = {}, {}
    for c, sh in shocks.items():
        closed[c] = np.moveaxis(sh.positions(tau[1:]), 0, -1) * HEIGHT
        sol = continuum.solve(fractions=x, k=K, cells=HEIGHT, tau=tau, closure=c)
        solved[c] = shock_heights(np.asarray(sol.zeta), np.asarray(sol.fractions)[1:], sh) * HEIGHT
    return tau[1:], pooled, se, closed, solved


@pytest.fixture(scope="module")
def measured():
    return measure()


def test_the_records_are_before_the_first_interaction(measured):
    tau = measured[0]
    np.testing.assert_allclose(tau, [0.14, 0.28, 0.42], rtol=0, atol=1e-12)
    assert tau[-1] < exact.ternary_shocks(FRACTIONS, closure="automaton", k=K).interaction_tau


def test_the_standard_error_is_well_below_one_row(measured):
    _, _, se, _, _ = measured
    assert se.max() < WITHIN_ROWS / SE_PER_ROW, se


def test_automaton_shocks_are_within_one_row_of_the_exact_current_closed_form(measured):
    """Tolerance: one row, at least 5 standard errors (previous test). Measured (seeds
    8100–8115): 0.004–0.27 rows, with a standard error of 0.02–0.16 rows; the offsets of up
    to 4 SE are the automaton's finite depth: with 80 replicas
    (``benchmarks/mixture_shock_offsets.py``) they reach 0.31 ± 0.06 rows, about a third."""
    _, pooled, se, closed, _ = measured
    off = pooled - closed["automaton"]
    assert np.abs(off).max() < WITHIN_ROWS, f"rows off: {off.round(3)}, SE {se.round(3)}"


def test_automaton_shocks_are_within_one_row_of_the_exact_current_continuum(measured):
    """The continuum with the exact current on one cell per row (measured 0.04–0.29 rows from
    the automaton, 0.002–0.09 rows from its closed form)."""
    _, pooled, se, _, solved = measured
    off = solved["automaton"] - pooled
    assert np.abs(off).max() < WITHIN_ROWS, f"rows off: {off.round(3)}, SE {se.round(3)}"


def test_the_mean_field_continuum_misses_the_automaton_by_many_rows(measured):
    """Mean field's jump speeds (0.3, 0.6, -0.7, -0.4) are slower than the exact current's at
    k = 1/2 (0.41, 0.82, -0.96, -0.55): in the closed forms its shocks lag by 6.2 to 43 rows
    over τ = 0.14–0.42, far past the one-row target, so this measurement tells the two
    closures apart."""
    _, pooled, _, closed, solved = measured
    lag = np.abs(solved["mean_field"] - pooled)
    assert lag.min() > 3.0, lag.round(2)  # measured 6.0 to 43 rows
    # and the mean-field continuum is its own closed form to within one row
    assert np.abs(solved["mean_field"] - closed["mean_field"]).max() < WITHIN_ROWS
