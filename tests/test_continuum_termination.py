"""Every continuum request ends quickly: settled columns jump to late output times, impossible
requests are refused with the parameters to change named, gate runs stop when nothing moves.

Each case ran for tens of minutes before; the time bounds below are generous guards against a
hang on a loaded machine (the work itself is well under a second)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from kinsieve import continuum, gates

#: Seconds any of these cases may take; the old behaviour took tens of minutes.
HANG_GUARD = 60.0


def _segregated(cells: int, phi0: float) -> np.ndarray:
    full = round(phi0 * cells)
    return np.where(np.arange(cells) < full, 1.0, 0.0)


@pytest.mark.parametrize("late", [1e6, 1e300])
def test_late_output_times_return_the_settled_state(late):
    began = time.perf_counter()
    sol = continuum.solve(phi0=0.3, tau=[late])  # default: 400 cells, WENO5
    assert time.perf_counter() - began < HANG_GUARD
    np.testing.assert_allclose(sol.phi[0], _segregated(400, 0.3), atol=1e-12)
    np.testing.assert_allclose(sol.mass, 0.3, rtol=1e-13)


def test_huge_profile_values_settle():
    began = time.perf_counter()
    sol = continuum.solve(phi0=0.5, profile=np.full(399, 1e300), tau=[0.0, 1.0, 3.0])
    assert time.perf_counter() - began < HANG_GUARD
    np.testing.assert_allclose(sol.phi[1], _segregated(400, 0.5), atol=1e-12)
    np.testing.assert_array_equal(sol.phi[1], sol.phi[2])


def test_profile_values_overflowing_over_k_are_refused():
    with pytest.raises(ValueError, match=r"profile.*overflows"):
        continuum.solve(profile=np.full(19, 1e308), k=0.5, cells=20, tau=[1.0])


def test_tiny_cfl_is_refused_quickly():
    began = time.perf_counter()
    with pytest.raises(ValueError, match=r"tau.*budget.*cfl") as err:
        continuum.solve(phi0=0.3, tau=[3.0], cfl=1e-12, scheme="godunov")
    assert time.perf_counter() - began < HANG_GUARD
    assert "cells" in str(err.value)
    assert "earlier tau" in str(err.value)


def _dead_band(zeta):
    return np.where(np.abs(np.asarray(zeta) - 0.5) < 0.1, 0.0, 1.0)


def test_continuum_gates_stop_when_the_column_freezes():
    # f = 0 on (0.4, 0.6): the large never get above 0.6, and with a step limit of ~1e9 τ the
    # run must still end as soon as the column stands still.
    began = time.perf_counter()
    g = gates.gate_times(
        [0.3, 0.7], method="continuum", profile=_dead_band, steps=10**12, cells=200
    )
    assert time.perf_counter() - began < HANG_GUARD
    assert np.isfinite(g.tau[0])
    assert np.isnan(g.tau[1])
    assert g.stop == "frozen"
    assert "stopped changing" in g.notes[0]
