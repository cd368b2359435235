"""kinsieve.continuum.solve: contract, physics against the closed forms, validation."""

import dataclasses

import numpy as np
import pytest

from kinsieve import continuum, exact

SCHEMES = continuum.SCHEMES


def _l1_homogeneous(sol, row, tau, phi0, **kw):
    exact_avg = np.diff(exact.homogeneous_mass(sol.edges, tau, phi0, **kw)) / np.diff(sol.edges)
    return float(np.abs(sol.phi[row] - exact_avg) @ np.diff(sol.edges))


def test_solution_fields_and_zero_copy():
    sol = continuum.solve(phi0=0.3, profile="bagnold", k=0.5, cells=50, tau=[0.0, 0.5, 1.0])
    assert sol.phi.shape == (3, 50)
    assert sol.phi.dtype == np.float64
    assert sol.phi.base is not None  # moved from Rust without a copy
    np.testing.assert_array_equal(sol.tau, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(sol.zeta, (np.arange(50) + 0.5) / 50)
    np.testing.assert_allclose(sol.edges, np.linspace(0, 1, 51))
    np.testing.assert_allclose(sol.frequencies, 0.5 * np.sqrt(1 - np.arange(1, 50) / 50))
    np.testing.assert_array_equal(sol.phi[0], 0.3)
    assert (sol.profile, sol.scheme, sol.closure, sol.init, sol.velocity) == (
        "bagnold",
        "weno5",
        "mean_field",
        "balanced",
        None,
    )
    with pytest.raises(dataclasses.FrozenInstanceError):
        sol.k = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        sol.tau[0] = 1.0


def test_default_times_follow_the_seed_run_length():
    sol = continuum.solve(profile="bagnold", cells=20)
    assert sol.tau[0] == 0.0
    assert sol.tau[-1] == pytest.approx(3.0)
    assert len(sol.tau) == 61


@pytest.mark.parametrize("scheme", SCHEMES)
def test_l1_error_against_the_homogeneous_closed_form_halves_with_the_cells(scheme):
    # τ = 0.5, φ0 = 0.3, constant f: first order through the two shocks. The order is taken
    # over the whole range: a scheme with shocks one or two cells wide has an error that also
    # depends on where each shock sits in its cell (MUSCL: orders 1.47 and 0.76 per doubling).
    errors = [
        _l1_homogeneous(continuum.solve(phi0=0.3, cells=n, tau=[0.5], scheme=scheme), 0, 0.5, 0.3)
        for n in (100, 200, 400)
    ]
    order = np.log2(errors[0] / errors[-1]) / 2
    assert 0.85 < order < 1.2, errors
    assert errors[-1] < 0.35 / 400


@pytest.mark.parametrize("scheme", SCHEMES)
def test_automaton_closure_moves_its_shocks_at_the_tasep_speeds(scheme):
    sol = continuum.solve(phi0=0.5, cells=400, tau=[0.4], scheme=scheme, closure="automaton")
    err = _l1_homogeneous(sol, 0, 0.4, 0.5, closure="automaton", k=0.5)
    assert err < 1e-3
    mean_field = _l1_homogeneous(sol, 0, 0.4, 0.5)
    assert mean_field > 20 * err  # the mean-field shocks are elsewhere


def test_layered_start_follows_the_fan_and_higher_order_wins():
    errors = {}
    for scheme in SCHEMES:
        sol = continuum.solve(phi0=0.3, cells=200, tau=[0.8], scheme=scheme, init="layered")
        ref = np.diff(exact.layered_mass(sol.edges, 0.8, 0.3)) * 200
        errors[scheme] = float(np.abs(sol.phi[0] - ref).mean())
    assert errors["godunov"] < 8e-3
    assert errors["muscl"] < 0.35 * errors["godunov"]
    assert errors["weno5"] < 0.35 * errors["godunov"]


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("closure", continuum.CLOSURES)
@pytest.mark.parametrize("profile", ["simple", "linear", "bagnold", "shear_band"])
def test_bounded_and_conservative(scheme, closure, profile):
    sol = continuum.solve(
        phi0=0.37,
        profile=profile,
        cells=64,
        tau=np.linspace(0, 3, 7),
        scheme=scheme,
        closure=closure,
        k=0.9,
    )
    assert np.all((sol.phi >= 0.0) & (sol.phi <= 1.0))
    np.testing.assert_allclose(sol.mass, 0.37, rtol=1e-13)


def test_segregated_start_is_stationary():
    start = np.r_[np.ones(30), 0.4, np.zeros(33)]
    for scheme in SCHEMES:
        sol = continuum.solve(
            profile="bagnold",
            cells=64,
            tau=[0, 1, 10],
            init=start,
            scheme=scheme,
            closure="automaton",
            k=1.0,
        )
        np.testing.assert_array_equal(sol.phi, np.tile(start, (3, 1)))


def test_flip_symmetry_maps_the_profile_onto_its_mirror():
    n = 120
    g = lambda z: 0.2 + z**2  # noqa: E731
    sinking = continuum.solve(
        phi0=0.2, profile=g, cells=n, tau=[0.5, 1.5], init="layered", scheme="muscl"
    )
    # Flipped start: a pure-large layer of thickness 0.2 at the bottom.
    start = 1.0 - continuum.solve(phi0=0.2, cells=n, tau=[0.0], init="layered").phi[0][::-1]
    rising = continuum.solve(
        profile=lambda z: g(1 - z), cells=n, tau=[0.0, 0.5, 1.5], init=start, scheme="muscl"
    )
    np.testing.assert_allclose(sinking.phi, 1.0 - rising.phi[1:, ::-1], atol=1e-12)


def test_velocity_simple_shear_is_the_homogeneous_solution_in_the_stream_function():
    # u = ζ: ψ = ζ²/2, so φ(ζ, τ) is the homogeneous solution at ψ̂ = ζ², time 2τ.
    sol = continuum.solve(
        phi0=0.5, velocity="simple", cells=400, tau=[0.0, 0.2, 0.4], scheme="weno5"
    )
    np.testing.assert_allclose(sol.weights, 0.5 / 400)
    np.testing.assert_allclose(sol.mass, 0.25, rtol=1e-13)  # ∫ u φ dζ
    psi_hat = sol.edges**2
    ref = np.diff(exact.homogeneous_mass(psi_hat, 0.8, 0.5)) * 400
    assert np.abs(sol.phi[2] - ref).mean() < 2e-3
    # The bottom shock sits at ψ̂ = 0.5 · 2τ = 0.4, i.e. ζ = √0.4.
    first_mixed = sol.zeta[np.argmax(sol.phi[2] < 0.75)]
    assert first_mixed == pytest.approx(np.sqrt(0.4), abs=3 / 400 / np.sqrt(0.4))
    # Cells are wide in ζ where u → 0: the first is √(1/400) thick.
    assert sol.edges[1] == pytest.approx(np.sqrt(1 / 400))


def test_callable_velocity_matches_the_named_one():
    named = continuum.solve(velocity="bagnold", cells=100, tau=[0.0, 0.7], k=0.5)
    called = continuum.solve(
        velocity=lambda z: 2 / 3 * (1 - (1 - z) ** 1.5), cells=100, tau=[0.0, 0.7], k=0.5
    )
    np.testing.assert_allclose(called.edges, named.edges, atol=1e-8)
    np.testing.assert_allclose(called.frequencies, named.frequencies, atol=1e-6)
    np.testing.assert_allclose(called.phi, named.phi, atol=1e-5)


def test_velocity_scale_does_not_matter_in_mean_field():
    a = continuum.solve(velocity=lambda z: z, cells=80, tau=[0.3])
    b = continuum.solve(velocity=lambda z: 7 * z, cells=80, tau=[0.3])
    np.testing.assert_allclose(a.phi, b.phi, atol=1e-6)


@pytest.mark.parametrize("phi0", [0.0, 1e-6, 1 - 1e-6, 1.0])
@pytest.mark.parametrize("scheme", SCHEMES)
def test_extreme_concentrations(phi0, scheme):
    sol = continuum.solve(
        phi0=phi0,
        profile="bagnold",
        cells=50,
        tau=[0, 1, 5],
        scheme=scheme,
        closure="automaton",
        k=1.0,
    )
    assert np.all(np.isfinite(sol.phi))
    assert np.all((sol.phi >= 0) & (sol.phi <= 1))
    np.testing.assert_allclose(sol.mass, phi0, rtol=1e-13, atol=1e-17)


def test_long_run_and_many_cells():
    sol = continuum.solve(phi0=0.3, cells=100, tau=[50.0], scheme="godunov")
    ref = np.diff(exact.homogeneous_mass(sol.edges, 50.0, 0.3)) * 100
    np.testing.assert_allclose(sol.phi[0], ref, atol=1e-12)
    big = continuum.solve(phi0=0.3, cells=100_000, tau=[0.005], scheme="godunov")
    np.testing.assert_allclose(big.mass, 0.3, rtol=1e-13)


def test_array_profile_is_per_interface_frequency():
    f = np.full(39, 0.25)
    a = continuum.solve(profile=f, k=0.5, cells=40, tau=[0.4])
    b = continuum.solve(profile="simple", k=0.5, cells=40, tau=[0.2])
    # f = 0.25 with k = 0.5 is g = ½: the state of g = 1 at half the time.
    np.testing.assert_allclose(a.phi, b.phi, atol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"cells": -3}, "cells"),
        ({"cells": 0}, "cells"),
        ({"tau": [0.5, 0.2]}, "increasing"),
        ({"tau": [0.5, 0.5]}, "increasing"),
        ({"tau": [-0.1, 0.2]}, ">= 0"),
        ({"tau": [0.1, np.nan]}, "NaN"),
        ({"tau": []}, "non-empty"),
        ({"scheme": "weno3"}, "scheme"),
        ({"closure": "exact"}, "closure"),
        ({"velocity": "bagnlod"}, "velocity"),
        ({"velocity": 3.0}, "velocity"),
        ({"velocity": lambda z: 1 - z}, "non-decreasing"),
        ({"velocity": lambda z: z * np.nan}, "NaN"),
        ({"velocity": "simple", "profile": "simple"}, "either profile or velocity"),
        ({"phi0": np.nan}, "finite"),
        ({"phi0": 1.5}, "phi0"),
        ({"k": np.nan}, "finite"),
        ({"k": 0.0}, "k"),
        ({"profile": "bagnlod"}, "profile"),
        ({"profile": lambda z: z * np.nan}, "NaN"),
        ({"profile": np.full(9, np.nan), "cells": 10}, "NaN"),
        ({"profile": np.full(5, 0.1), "cells": 10}, "cells - 1"),
        ({"profile": np.full(9, -0.1), "cells": 10}, ">= 0"),
        ({"profile": np.full(9, 1.5), "cells": 10, "closure": "automaton"}, "probability"),
        ({"init": "random"}, "init"),
        ({"init": np.full(10, np.nan), "cells": 10}, "NaN"),
        ({"init": np.full(10, 2.0), "cells": 10}, r"\[0, 1\]"),
        ({"cfl": 2.0}, "cfl"),
    ],
)
def test_bad_input_is_a_clear_value_error(kwargs, match):
    kwargs = {"tau": [0.1], "cells": 20, **kwargs}
    with pytest.raises(ValueError, match=match):
        continuum.solve(**kwargs)


def test_plot_returns_labelled_axes():
    sol = continuum.solve(profile="shear_band", cells=40, tau=np.linspace(0, 1, 11))
    ax = sol.plot()
    assert ax.get_xlabel().startswith("τ")
    assert ax.get_ylabel().startswith("ζ")
    assert ax.get_title().startswith("continuum: shear band, ")  # the display name
    assert ax.figure.axes[-1].get_ylabel().startswith("φ")  # the colour bar


@pytest.mark.parametrize(
    ("profile", "end"),
    [("simple", 1.5), ("linear", 2.5), ("shear_band", 2.5), ("bagnold", 3.0), ("plug", 3.0)],
)
def test_default_output_times_are_those_the_docstring_gives(profile, end):
    sol = continuum.solve(profile=profile, cells=20)
    np.testing.assert_array_equal(sol.tau, np.linspace(0.0, end, 61))
