"""The triple-point estimator: exact on the exact and finite-volume solutions, unbiased on
noisy profiles, and its standard error calibrated (chi-square over groups of replicas)."""

from __future__ import annotations

import numpy as np
import pytest

from kinsieve import continuum, exact
from kinsieve.scenes import observe

TAU = np.linspace(0.0, 1.2, 121)


def _exact_profiles(phi0: float, cells: int, closure: str = "automaton") -> np.ndarray:
    edges = np.linspace(0.0, 1.0, cells + 1)
    return np.stack(
        [
            np.diff(exact.homogeneous_mass(edges, t, phi0, closure=closure, k=0.5)) * cells
            for t in TAU
        ]
    )


def test_mass_below_splits_the_cell_containing_the_height():
    phi = np.array([[1.0, 0.5, 0.25, 0.0]])
    np.testing.assert_allclose(observe.mass_below(phi, 0.5), [0.375])
    np.testing.assert_allclose(observe.mass_below(phi, 0.625), [(1.5 + 0.5 * 0.25) / 4])
    np.testing.assert_allclose(observe.mass_below(phi, 1.0), [1.75 / 4])
    np.testing.assert_allclose(observe.mass_below(phi, 0.0), [0.0])


@pytest.mark.parametrize("scheme", ["godunov", "weno5"])
@pytest.mark.parametrize(("phi0", "cells"), [(0.5, 400), (0.3, 400), (0.3, 333)])
def test_triple_point_is_exact_on_the_continuum_with_the_exact_current(scheme, phi0, cells):
    # τ* = k φ0 (1 - φ0) / J(φ0; k): the flux through ζ = φ0 is exactly F(φ0) until the
    # shocks get there, also when φ0 falls inside a cell (333 cells).
    sol = continuum.solve(
        phi0=phi0, cells=cells, tau=TAU, scheme=scheme, closure="automaton", k=0.5
    )
    expected = 0.5 * phi0 * (1 - phi0) / float(exact.tasep_current(phi0, 0.5))
    assert expected == pytest.approx(exact.triple_point(phi0, closure="automaton")[0])
    measured = observe.measured_triple_point(sol.tau, sol.phi, phi0)
    assert measured == pytest.approx(expected, rel=1e-9)


def test_triple_point_is_unbiased_on_noisy_profiles_and_its_se_is_calibrated():
    # 200 replicas of the exact profile plus white noise (σ = 0.03 per row and record), in 10
    # groups of 20: the pooled estimate of each group against the truth, in its own SE.
    phi0, cells = 0.4, 200
    truth = exact.triple_point(phi0, closure="automaton")[0]
    clean = _exact_profiles(phi0, cells)
    rng = np.random.default_rng(8)
    replicas = clean + rng.normal(0.0, 0.03, size=(200, *clean.shape))
    z = []
    for group in replicas.reshape(10, 20, *clean.shape):
        estimate = observe.measured_triple_point(TAU, group.mean(axis=0), phi0)
        z.append((estimate - truth) / observe.measured_triple_point_se(TAU, group, phi0))
    chi2 = float(np.sum(np.square(z)))
    # 10 degrees of freedom: two-sided p = 2e-3 bounds 1.48 and 29.6.
    assert 1.48 < chi2 < 29.6, chi2
    all_se = observe.measured_triple_point_se(TAU, replicas, phi0)
    pooled = observe.measured_triple_point(TAU, replicas.mean(axis=0), phi0)
    assert abs(pooled - truth) < 4 * all_se
    assert all_se < 2e-3  # the estimator is precise, not merely unbiased


def test_triple_point_se_needs_two_replicas():
    with pytest.raises(ValueError, match="replicas"):
        observe.measured_triple_point_se(TAU, _exact_profiles(0.4, 20)[None], 0.4)
