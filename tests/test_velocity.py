"""The named velocities: u, u′ and ψ of one owner, and one meaning in the continuum and exact."""

import numpy as np
import pytest

from kinsieve import continuum, exact, profiles
from kinsieve.velocity import (
    NORMALISATIONS,
    PROFILE_VELOCITIES,
    VELOCITY_NAMES,
    VelocityProfile,
)

#: Every (name, normalisation, slip) the owner defines; basal slip at three slips.
_DEFINED = [
    (name, normalisation, slip)
    for name in VELOCITY_NAMES
    for normalisation in NORMALISATIONS
    for slip in ((0.0, 0.3, 1.0) if name == "basal_slip" else (None,))
    if not (name == "basal_slip" and normalisation == "shear_rate")
]

#: ψ(1), as the module's notes state them.
_FLUX_SHEAR_RATE = dict(plug=1, simple=1 / 2, linear=1 / 3, bagnold=2 / 5, shear_band=1 / 12)
_FLUX_SURFACE = dict(plug=1, simple=1 / 2, linear=2 / 3, bagnold=3 / 5, shear_band=1 / 2)


def _profile(name, normalisation, slip):
    return VelocityProfile(name, normalisation=normalisation, slip=slip)


@pytest.mark.parametrize(("name", "normalisation", "slip"), _DEFINED)
def test_shear_rate_is_the_derivative_of_u(name, normalisation, slip):
    # Centred differences, step 1e-5: truncation h²u‴/6 stays below 1e-8 on [0.01, 0.99]
    # (Bagnold's u‴ ∝ (1 - ζ)^{-3/2} is the largest), round-off about 1e-11.
    v = _profile(name, normalisation, slip)
    z = np.linspace(0.01, 0.99, 981)
    h = 1e-5
    slope = (v.u(z + h) - v.u(z - h)) / (2 * h)
    np.testing.assert_allclose(v.shear_rate(z), slope, rtol=0, atol=1e-7)


@pytest.mark.parametrize(("name", "normalisation", "slip"), _DEFINED)
def test_stream_function_is_the_integral_of_u(name, normalisation, slip):
    # Trapezoids on 2^16 intervals: error below max|u′| h²/12 ≈ 6e-10 for the largest u′.
    v = _profile(name, normalisation, slip)
    z = np.linspace(0.0, 1.0, (1 << 16) + 1)
    u = v.u(z)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (u[1:] + u[:-1]) * np.diff(z))])
    np.testing.assert_allclose(v.stream_function(z), integral, rtol=0, atol=1e-9)
    assert float(v.stream_function(0.0)) == 0.0


@pytest.mark.parametrize("name", PROFILE_VELOCITIES)
def test_shear_rate_normalisation_is_the_profile_shape(name):
    # f = k u′ of the final theory is the automaton's f = k g, to the bit.
    v = VelocityProfile(name, normalisation="shear_rate")
    z = np.linspace(0.0, 1.0, 10001)
    np.testing.assert_array_equal(v.shear_rate(z), profiles.shape_values(name, z))
    assert float(v.u(0.0)) == (1.0 if name == "plug" else 0.0)
    assert v.depth_mean == pytest.approx(_FLUX_SHEAR_RATE[name], rel=1e-15)


#: ψ as the continuum (u′ = g) and Gray & Thornton's chute (depth mean 1) were first written,
#: in the same order of operations: their solutions must keep these bits.
_WRITTEN_STREAM_FUNCTIONS = [
    ("plug", "shear_rate", None, lambda z: z.copy()),
    ("simple", "shear_rate", None, lambda z: 0.5 * z * z),
    ("linear", "shear_rate", None, lambda z: 0.5 * z * z - z**3 / 6.0),
    ("bagnold", "shear_rate", None, lambda z: 2.0 / 3.0 * (z + 0.4 * ((1.0 - z) ** 2.5 - 1.0))),
    ("shear_band", "shear_rate", None, lambda z: z**3 / 6.0 - z**4 / 12.0),
    ("plug", "depth_mean", None, lambda z: z.copy()),
    ("simple", "depth_mean", None, lambda z: z * z),
    ("bagnold", "depth_mean", None, lambda z: 5.0 / 3.0 * (z + 0.4 * ((1.0 - z) ** 2.5 - 1.0))),
    ("basal_slip", "depth_mean", 0.3, lambda z: 0.3 * z + (1.0 - 0.3) * z * z),
]


@pytest.mark.parametrize(("name", "normalisation", "slip", "written"), _WRITTEN_STREAM_FUNCTIONS)
def test_stream_functions_keep_the_bits_of_the_formulas_first_written(
    name, normalisation, slip, written
):
    z = np.random.default_rng(7).random(100_000)
    v = _profile(name, normalisation, slip)
    np.testing.assert_array_equal(v.stream_function(z), written(z))


@pytest.mark.parametrize(("name", "normalisation", "slip"), _DEFINED)
def test_depth_mean_and_surface_normalisations(name, normalisation, slip):
    v = _profile(name, normalisation, slip)
    if normalisation == "depth_mean":
        assert v.depth_mean == pytest.approx(1.0, rel=1e-15)
    elif normalisation == "surface":
        assert float(v.u(1.0)) == pytest.approx(1.0, rel=1e-15)
        flux = 1 / (2 - slip) if name == "basal_slip" else _FLUX_SURFACE[name]
        assert v.depth_mean == pytest.approx(flux, rel=1e-15)


@pytest.mark.parametrize("normalisation", ["depth_mean", "surface"])
def test_basal_slip_ends_are_plug_flow_and_simple_shear_exactly(normalisation):
    z = np.linspace(0.0, 1.0, 1001)
    for slip, same in ((1.0, "plug"), (0.0, "simple")):
        slipping = VelocityProfile("basal_slip", normalisation=normalisation, slip=slip)
        named = VelocityProfile(same, normalisation=normalisation)
        for quantity in ("u", "shear_rate", "stream_function"):
            np.testing.assert_array_equal(
                getattr(slipping, quantity)(z), getattr(named, quantity)(z), err_msg=quantity
            )


@pytest.mark.parametrize("name", continuum.PROFILE_VELOCITIES)
def test_each_name_is_one_flow_in_the_continuum_and_in_exact(name):
    # The continuum's cells are equal in ψ; exact's ψ (depth mean 1) of their edges must then
    # be equally spaced. (Exact's old "linear", u = α + 2(1 - α)z, missed by up to 0.07.)
    cells = 64
    sol = continuum.solve(velocity=name, cells=cells, tau=[0.0], k=0.5)
    psi = exact.stream_function(sol.edges, name)
    np.testing.assert_allclose(psi, np.arange(cells + 1) / cells, rtol=0, atol=1e-13)
    shear_rate = VelocityProfile(name, normalisation="shear_rate").shear_rate(sol.edges[1:-1])
    np.testing.assert_array_equal(sol.frequencies, 0.5 * shear_rate)


def test_the_continuum_takes_basal_slip_as_a_callable():
    # α = 0 is simple shear (u = 2z); the scale of u does not matter in mean field.
    slipping = VelocityProfile("basal_slip", normalisation="depth_mean", slip=0.0)
    called = continuum.solve(velocity=slipping.u, cells=80, tau=[0.3])
    named = continuum.solve(velocity="simple", cells=80, tau=[0.3])
    np.testing.assert_allclose(called.phi, named.phi, atol=1e-6)


def test_unknown_names_list_the_known_ones():
    with pytest.raises(ValueError, match="velocity must be one of") as owner:
        VelocityProfile("bagnlod", normalisation="depth_mean")
    with pytest.raises(ValueError, match="velocity must be one of") as chute:
        exact.stream_function(0.5, "bagnlod")
    with pytest.raises(ValueError, match="velocity must be one of") as solved:
        continuum.solve(velocity="bagnlod", cells=10, tau=[0.0])
    for err, names in (
        (owner, VELOCITY_NAMES),
        (chute, VELOCITY_NAMES),
        (solved, continuum.PROFILE_VELOCITIES),
    ):
        assert all(repr(name) in str(err.value) for name in names)
    with pytest.raises(ValueError, match="normalisation must be one of") as err:
        VelocityProfile("simple", normalisation="mean")
    assert all(repr(name) in str(err.value) for name in NORMALISATIONS)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: exact.stream_function(0.5, "linear", slip=0.5), "'basal_slip'"),
        (lambda: exact.gray_thornton(0.5, 0.5, 0.3, velocity="linear", slip=0.5), "basal slip"),
        (lambda: exact.gray_thornton_shocks(0.5, 0.3, velocity="bagnold", slip=0.2), "has none"),
        (lambda: exact.stream_function(0.5, "basal_slip"), "needs slip"),
        (lambda: exact.stream_function(0.5, "basal_slip", slip=-0.1), "slip must lie in"),
        (
            lambda: VelocityProfile("basal_slip", normalisation="shear_rate", slip=0.5),
            "no 'shear_rate' normalisation",
        ),
        (lambda: continuum.solve(velocity="basal_slip", cells=10), "as a callable"),
    ],
)
def test_a_name_and_a_slip_that_do_not_go_together_are_refused(call, match):
    with pytest.raises(ValueError, match=match):
        call()
