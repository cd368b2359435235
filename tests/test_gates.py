"""90% gate timings: mirror symmetry, its breaking by the profile, the continuum's closed form,
unreachable gates, and bad input."""

from __future__ import annotations

import time

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import gates

#: Tolerance of the statistical comparisons, in standard errors (fixed seeds).
N_SE = 4.0
REPLICAS = 8
D = np.array([0.1, 0.3, 0.5, 0.7, 0.9])


def _ensemble(species, profile, heights, seed0, columns=500, height=100):
    """Mean and standard error of the gate steps over independent replicas."""
    runs = np.array(
        [
            gates.gate_times(
                heights,
                species=species,
                profile=profile,
                height=height,
                columns=columns,
                seed=seed0 + r,
            ).steps
            for r in range(REPLICAS)
        ]
    )
    assert np.all(np.isfinite(runs))
    return runs.mean(axis=0), runs.std(axis=0, ddof=1) / np.sqrt(REPLICAS)


def _flipped(name):
    def shape(zeta):
        return ks.profiles.shape_values(name, 1.0 - np.asarray(zeta))

    return shape


@pytest.mark.parametrize("profile", ["simple", "shear_band"])
def test_symmetric_profiles_give_mirror_image_curves(profile):
    # Swapping species and flipping the column is a symmetry of the rule; these profiles are
    # symmetric about ζ = 1/2, so large rising past d and small sinking past 1 - d have the
    # same law. The mean gate steps must agree within N_SE standard errors.
    large, se_l = _ensemble("large", profile, D, seed0=11)
    small, se_s = _ensemble("small", profile, 1.0 - D, seed0=1011)
    z = (large - small) / np.hypot(se_l, se_s)
    assert np.all(np.abs(z) < N_SE), z
    # and the comparison has power: the curve spans many standard errors
    assert (large[-1] - large[0]) / se_l.max() > 50


@pytest.mark.parametrize("profile", ["bagnold", "linear"])
def test_asymmetric_profiles_break_the_mirror_through_f(profile):
    large, se_l = _ensemble("large", profile, D, seed0=21)
    small, se_s = _ensemble("small", profile, 1.0 - D, seed0=2021)
    z = (large - small) / np.hypot(se_l, se_s)
    # f is largest at the bottom, where the large start: over short distances they win by far
    assert np.all(z[:3] < -20 * 1.0), z
    # ... and the whole difference is the profile's: small sinking under f(1 - ζ) are the
    # mirror image of large rising under f(ζ)
    flipped, se_f = _ensemble("small", _flipped(profile), 1.0 - D, seed0=3021)
    z_flip = (large - flipped) / np.hypot(se_l, se_f)
    assert np.all(np.abs(z_flip) < N_SE), z_flip


def _small_layer_profile(zeta, t, c):
    """Closed-form small layer of thickness c on top, constant f, mean-field flux, τ = t."""
    z0 = 1.0 - c
    phi = np.clip(0.5 + (zeta - z0) / (2.0 * t), 0.0, 1.0)
    if t > c:
        phi = np.where(zeta > 1.0 - (np.sqrt(t) - np.sqrt(c)) ** 2, 0.0, phi)
    if t > 1.0 - c:
        phi = np.where(zeta < (np.sqrt(t) - np.sqrt(1.0 - c)) ** 2, 1.0, phi)
    return phi


def _closed_form_gate(d, c, passed):
    z = np.linspace(0.0, 1.0, 400_001)
    lo, hi = 1e-9, (np.sqrt(c) + np.sqrt(1.0 - c)) ** 2
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        below = np.trapezoid(np.where(z < d, _small_layer_profile(z, mid, c), 0.0), z) / c
        lo, hi = (lo, mid) if below >= passed else (mid, hi)
    return hi


def test_closed_form_oracle_conserves_mass():
    z = np.linspace(0.0, 1.0, 400_001)
    for t in (0.05, 0.3, 0.95, 1.4):
        assert np.trapezoid(_small_layer_profile(z, t, 0.1), z) == pytest.approx(0.1, abs=1e-5)


@pytest.mark.parametrize("contaminant", [0.1, 0.3])
def test_continuum_gate_times_match_the_closed_form(contaminant):
    # between the lowest reachable gate (0.9 c: all the small below d) and the layer's base
    low, high = 0.9 * contaminant, 1.0 - contaminant
    heights = low + (high - low) * np.array([0.1, 0.3, 0.5, 0.7, 0.9, 1.0])
    g = gates.gate_times(
        heights,
        species="small",
        method="continuum",
        closure="mean_field",
        cells=400,
        contaminant=contaminant,
    )
    expected = np.array([_closed_form_gate(d, contaminant, 0.9) for d in heights])
    np.testing.assert_allclose(g.tau, expected, rtol=0.01)
    assert g.method == "continuum"
    assert g.stop == "gates_settled"
    np.testing.assert_allclose(g.steps, g.tau * 2 * g.height / g.k)


def test_continuum_gate_times_match_the_exact_module():
    from kinsieve import exact

    heights = np.linspace(0.1, 0.8, 8)
    g = gates.gate_times(heights, species="small", method="continuum", cells=400)
    expected = exact.gate_time(heights, 0.1, passed=0.9)
    np.testing.assert_allclose(g.tau, expected, rtol=0.01)


def test_continuum_mirror_symmetry():
    # large rising under f(ζ) is small sinking under f(1 - ζ), flipped: deterministic.
    for profile in ("simple", "bagnold"):
        large = gates.gate_times(D, species="large", profile=profile, method="continuum", cells=200)
        small = gates.gate_times(
            1.0 - D, species="small", profile=_flipped(profile), method="continuum", cells=200
        )
        np.testing.assert_allclose(large.tau, small.tau, rtol=2e-3)
    bag_l = gates.gate_times(D, species="large", profile="bagnold", method="continuum", cells=200)
    bag_s = gates.gate_times(
        1 - D, species="small", profile="bagnold", method="continuum", cells=200
    )
    assert np.all(bag_l.tau[:3] < 0.8 * bag_s.tau[:3])


def test_unreachable_gates_are_nan_with_a_note_and_do_not_hang():
    # 10 of 100 rows: at most 9 rows of large can be above 0.91 (rows 91..99), the 90% needed.
    began = time.perf_counter()
    g = gates.gate_times([0.5, 0.91, 0.92, 0.995], species="large", height=100, columns=256, seed=3)
    assert time.perf_counter() - began < 30
    assert np.isfinite(g.steps[:2]).all()
    assert np.isnan(g.steps[2:]).all()
    assert np.isnan(g.tau[2:]).all()
    np.testing.assert_array_equal(g.reachable, [True, True, False, False])
    assert g.stop == "gates_settled"
    assert len(g.notes) == 1
    assert "0.92, 0.995" in g.notes[0]
    assert "unreachable" in g.notes[0]
    # small sinking: the mirror
    g = gates.gate_times([0.08, 0.09, 0.5], species="small", height=100, columns=256, seed=3)
    np.testing.assert_array_equal(g.reachable, [False, True, True])


def test_frozen_and_out_of_time_gates_say_why():
    g = gates.gate_times([0.5], profile="plug", steps=10_000, columns=64, seed=1)
    assert np.isnan(g.steps[0])
    assert g.stop == "frozen"
    assert "stopped changing" in g.notes[0]
    g = gates.gate_times([0.2, 0.9], profile="linear", steps=50, columns=64, seed=1)
    assert np.isnan(g.steps).all()
    assert g.stop == "completed"
    assert "steps=" in g.notes[0]
    g = gates.gate_times([0.5, 0.95], method="continuum", cells=100, steps=400)
    assert np.isfinite(g.tau[0])
    assert np.isnan(g.tau[1])
    assert not g.reachable[1]


def test_result_is_frozen_and_reproducible():
    a = gates.gate_times([0.2, 0.4], columns=128, seed=7, threads=1)
    b = gates.gate_times([0.2, 0.4], columns=128, seed=7, threads=2)
    np.testing.assert_array_equal(a.steps, b.steps)
    assert a.seed == 7
    assert (a.species, a.method) == ("large", "automaton")
    np.testing.assert_allclose(a.tau, a.k * a.steps / (2 * a.height))
    with pytest.raises(ValueError, match="read-only"):
        a.steps[0] = 1.0
    with pytest.raises(AttributeError):
        a.seed = 3  # type: ignore[misc]
    assert gates.gate_times(0.3, columns=64).gates.shape == (1,)


def test_plot_returns_axes():
    import matplotlib.pyplot as plt

    g = gates.gate_times([0.2, 0.4, 0.99], columns=64, seed=2)
    ax = g.plot()
    assert ax.get_ylabel() == "gate height d"
    assert len(ax.lines[0].get_xdata()) == 2
    plt.close(ax.figure)


def test_fraction_past_of_a_layer():
    phi = gates.layer_profile("large", 0.25, 8)
    np.testing.assert_array_equal(phi, [0, 0, 1, 1, 1, 1, 1, 1])
    np.testing.assert_allclose(
        gates.fraction_past(phi, np.array([0.0, 0.125, 0.25]), "large")[0], [1.0, 0.5, 0.0]
    )
    phi = gates.layer_profile("small", 0.3, 10)
    np.testing.assert_allclose(phi.sum() / 10, 0.3)
    np.testing.assert_allclose(
        gates.fraction_past(phi, np.array([1.0, 0.85, 0.7]), "small")[0],
        [1.0, 0.5, 0.0],
        atol=1e-12,
    )


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"gates": [1.2]}, ValueError, r"gates\[0\]"),
        ({"gates": []}, ValueError, "non-empty"),
        ({"gates": [np.nan]}, ValueError, "NaN"),
        ({"gates": ["a"]}, TypeError, "gates"),
        ({"species": "medium"}, ValueError, "'large', 'small'"),
        ({"method": "exact"}, ValueError, "'automaton', 'continuum'"),
        ({"contaminant": 0.0}, ValueError, "contaminant"),
        ({"contaminant": 1.0}, ValueError, "contaminant"),
        ({"passed": 0.0}, ValueError, "passed"),
        ({"passed": 1.5}, ValueError, "passed"),
        ({"k": -0.1}, ValueError, "k"),
        ({"k": 0.0}, ValueError, "steps="),
        ({"height": 1}, ValueError, "height"),
        ({"columns": 2.5}, TypeError, "columns"),
        ({"steps": -1}, ValueError, "steps"),
        ({"seed": -1}, ValueError, "seed"),
        ({"profile": "wavy"}, ValueError, "profile"),
        ({"method": "continuum", "cells": 1}, ValueError, "cells"),
    ],
)
def test_bad_input(kwargs, error, match):
    kwargs = {"gates": [0.5], "columns": 16, **kwargs}
    heights = kwargs.pop("gates")
    with pytest.raises(error, match=match):
        gates.gate_times(heights, **kwargs)


def test_default_continuum_gate_times_are_within_0_05_percent_of_the_closed_form():
    # Constant f, mean field, small sinking: the closed form is exact. 400 cells alone are
    # 0.35-0.45% early; the converged default must be within 5e-4.
    from kinsieve import exact

    heights = np.linspace(0.1, 0.8, 8)
    g = gates.gate_times(heights, species="small", method="continuum")
    expected = exact.gate_time(heights, 0.1, passed=0.9)
    np.testing.assert_allclose(g.tau, expected, rtol=5e-4)
    assert g.cells > 400


def test_default_continuum_gate_times_for_bagnold_match_a_much_finer_grid():
    # Reference: 3200 and 6400 cells, Richardson-extrapolated (their own gap is < 0.02%).
    heights = np.linspace(0.1, 0.8, 8)
    fixed = {
        n: gates.gate_times(
            heights, species="small", profile="bagnold", method="continuum", cells=n
        )
        for n in (3200, 6400)
    }
    reference = 2.0 * fixed[6400].tau - fixed[3200].tau
    g = gates.gate_times(heights, species="small", profile="bagnold", method="continuum")
    np.testing.assert_allclose(g.tau, reference, rtol=5e-4)
    with pytest.raises(ValueError, match="rtol"):
        gates.gate_times(heights, method="continuum", rtol=0.0)
