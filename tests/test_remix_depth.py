"""The remixing continuum's shock wandering (:mod:`kinsieve.continuum.finite_depth.remixing`)
against the automaton and against the q = 0 finite-depth model.

From a balanced start ``continuum.solve(..., closure="automaton", remix=q, height=N)``
averages each shock over the spread of its position that the start's hypergeometric count
between the feet of the swallowed characteristics gives; from a deterministic start (φ0 in
every cell) the same continuum has no such noise and its shocks do not wander.
"""

from __future__ import annotations

import numpy as np

import kinsieve as ks
from kinsieve import compare, continuum

K, PHI0 = 0.1, 0.3


def _continua(height: int, remix: float, tau: float | list[float]) -> tuple[np.ndarray, ...]:
    """The remixing continuum on 4 cells per row from the balanced start (its shocks
    wandering) and from φ0 in every cell (not wandering)."""
    cells = 4 * height
    fields = dict(phi0=PHI0, k=K, cells=cells, closure="automaton", remix=remix, height=height)
    wandering = continuum.solve(tau=tau, **fields)
    fixed = continuum.solve(tau=tau, init=np.full(cells, PHI0), **fields)
    return np.asarray(wandering.phi), np.asarray(fixed.phi)


def _l1_gain(profiles: list[np.ndarray], wandering: np.ndarray, fixed: np.ndarray) -> float:
    """How much closer (L1, per row) the wandering shocks are to the mean of ``profiles``."""
    mean = np.mean(profiles, axis=0)
    return float(np.mean(np.abs(fixed - mean)) - np.mean(np.abs(wandering - mean)))


def test_wandering_shocks_match_the_automaton_within_standard_errors():
    """Binary, φ0 = 0.3, simple shear, k = 0.1, q = 0.2, N = 200, τ = 0.5, 8 replicas of 2048
    columns with fixed seeds: averaging the shocks over their wandering brings the continuum
    closer to the automaton's mean by more than four standard errors of that gain (jackknife
    over the replicas; measured 0.0031 ± 0.0004), to L1 ≤ 0.004 (measured 0.0028; without
    the wandering 0.0060)."""
    height, remix, tau, replicas = 200, 0.2, 0.5, 8
    steps = ks.automaton.steps_for_length(tau, K, height)
    profiles = [
        np.asarray(
            ks.simulate(
                height,
                2048,
                phi0=PHI0,
                profile="simple",
                k=K,
                remix=remix,
                steps=steps,
                record_every=steps,
                seed=500 + replica,
            ).phi
        )[-1]
        for replica in range(replicas)
    ]
    wandering, fixed = (compare.block_average(phi, 4)[-1] for phi in _continua(height, remix, tau))
    gain = _l1_gain(profiles, wandering, fixed)
    leave_one_out = np.array(
        [_l1_gain(profiles[:i] + profiles[i + 1 :], wandering, fixed) for i in range(replicas)]
    )
    error = np.sqrt((replicas - 1) / replicas * np.sum((leave_one_out - leave_one_out.mean()) ** 2))
    assert gain > 4.0 * error, (gain, error)
    assert np.mean(np.abs(wandering - np.mean(profiles, axis=0))) <= 0.004


def test_small_remixing_tends_to_the_finite_depth_model():
    """q → 0 (N = 100, k = 0.1, τ = 0.25 and 0.5): the wandering shocks come within L1 0.006
    of the q = 0 finite-depth model, which averages the same shocks over the same spread
    (measured 0.0052–0.0057; what remains includes that model's excess current of the
    carried noise, which the remixing continuum leaves out), at least three times closer
    than the same continuum without the wandering (0.021–0.029)."""
    height, times = 100, [0.25, 0.5]
    depth = np.asarray(
        continuum.solve(
            phi0=PHI0, k=K, cells=4 * height, closure="automaton", height=height, tau=times
        ).phi
    )
    wandering, fixed = _continua(height, 1e-4, times)
    near = np.mean(np.abs(wandering - depth), axis=1)
    far = np.mean(np.abs(fixed - depth), axis=1)
    assert np.all(near <= 0.006), near
    assert np.all(3.0 * near <= far), (near, far)


def test_a_segregated_column_does_not_wander():
    """Once the column is one shock from pure small to pure large the feet of its sides are
    the two walls, the start's count between them is fixed, and the wandering adds nothing
    (beyond 1e-9: the transported feet reach the walls to round-off, not exactly)."""
    wandering, fixed = _continua(40, 0.2, 12.0)
    np.testing.assert_allclose(wandering, fixed, rtol=0, atol=1e-9)


def test_wandering_keeps_the_mass_and_the_bounds():
    """Averaging the shocks moves no mass and keeps 0 ≤ φ ≤ 1, in a mixture's partial sums
    too (every species stays within [0, 1] and the fractions sum to 1)."""
    wandering, fixed = _continua(60, 0.3, [0.2, 0.5, 1.0])
    np.testing.assert_allclose(wandering.mean(axis=1), fixed.mean(axis=1), rtol=0, atol=1e-12)
    assert wandering.min() >= 0.0
    assert wandering.max() <= 1.0
    mixture = continuum.solve(
        fractions=(0.3, 0.3, 0.4),
        k=K,
        cells=120,
        closure="automaton",
        remix=0.3,
        height=30,
        tau=[0.3, 0.8],
    )
    x = np.asarray(mixture.concentrations)
    assert x.min() >= -1e-12
    assert x.max() <= 1.0 + 1e-12
    np.testing.assert_allclose(x.sum(axis=0), 1.0, rtol=0, atol=1e-12)
