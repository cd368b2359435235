"""The chute's units layer: each conversion and its inverse, and how each scales with units."""

import numpy as np
import pytest

import kinsieve as ks
from kinsieve.chute.units import ChuteUnits

FRAME = dict(depth=0.02, grain=1e-4, surface_velocity=1.2, length=2.5)


def _units(scale_length=1.0, scale_velocity=1.0):
    return ChuteUnits(
        depth=FRAME["depth"] * scale_length,
        grain=FRAME["grain"] * scale_length,
        surface_velocity=FRAME["surface_velocity"] * scale_velocity,
        length=FRAME["length"] * scale_length,
    )


@pytest.mark.parametrize(
    ("velocity", "slip"), [("plug", None), ("basal_slip", 0.4), ("bagnold", None)]
)
def test_segregation_velocity_and_sr_round_trip(velocity, slip):
    units = _units()
    for q in (1e-4, 3e-3, 0.2):
        sr = units.sr(q, velocity, slip=slip)
        assert units.segregation_velocity(sr, velocity, slip=slip) == pytest.approx(q, rel=1e-15)


def test_kappa_and_k_round_trip_and_height_and_grain():
    units = _units()
    for kappa in (0.01, 0.7, 3.0):
        assert units.kappa(units.k(kappa)) == pytest.approx(kappa, rel=1e-15)
    assert units.height == 200
    assert units.grain_of(units.height) == pytest.approx(FRAME["grain"], rel=1e-15)


def test_the_mean_velocity_is_the_profiles_depth_mean_over_its_surface_value():
    units = _units()
    us = FRAME["surface_velocity"]
    assert units.mean_velocity("plug") == us
    assert units.mean_velocity("simple") == pytest.approx(us / 2)
    assert units.mean_velocity("bagnold") == pytest.approx(3 * us / 5)
    assert units.mean_velocity("basal_slip", slip=0.4) == pytest.approx(us / (2 - 0.4))


@pytest.mark.parametrize(("scale_length", "scale_velocity"), [(10.0, 1.0), (1.0, 7.0), (0.1, 0.3)])
def test_dimensionless_numbers_do_not_change_with_the_units(scale_length, scale_velocity):
    # Lengths scaled by λ and velocities by μ: N, S_r and k stay (q scaled by μ), a metre of
    # chute holds 1/λ times as many steps, and q of a given S_r scales by μ.
    base, scaled = _units(), _units(scale_length, scale_velocity)
    q = 2e-3
    assert scaled.height == base.height
    assert scaled.sr(q * scale_velocity, "bagnold") == pytest.approx(
        base.sr(q, "bagnold"), rel=1e-14
    )
    assert scaled.k(0.5) == pytest.approx(base.k(0.5), rel=1e-14)
    spec = base.spec("bagnold", law="constant", segregation_velocity=q, columns=8)
    moved = scaled.spec(
        "bagnold", law="constant", segregation_velocity=q * scale_velocity, columns=8
    )
    assert moved.sr == pytest.approx(spec.sr, rel=1e-14)
    assert scaled.steps_per_metre(moved) * scale_length == pytest.approx(
        base.steps_per_metre(spec), rel=1e-12
    )
    assert scaled.segregation_velocity(1.0, "plug") == pytest.approx(
        base.segregation_velocity(1.0, "plug") * scale_velocity, rel=1e-14
    )


def test_full_segregation_lies_at_the_distance_the_flow_travels_while_grains_cross_the_depth():
    # Constant law, mean field: φ = 0 or 1 everywhere from X′ = X/S_r = ū H/q on.
    units = _units()
    q = 0.01
    spec = units.spec("simple", law="constant", segregation_velocity=q, phi0=0.3, columns=8)
    distance = units.metres(1.0 / spec.sr)
    assert distance == pytest.approx(units.mean_velocity("simple") * units.depth / q, rel=1e-14)
    phi = ks.exact.gray_thornton(
        1.0 / spec.sr, np.linspace(0, 1, 11), 0.3, velocity="simple", sr=spec.sr
    )
    assert set(np.unique(phi)) <= {0.0, 1.0}


def test_bad_frames_and_laws_say_what_to_change():
    with pytest.raises(ks.ParameterError, match="at most half the depth"):
        ChuteUnits(depth=0.01, grain=0.008, surface_velocity=1.0, length=1.0)
    with pytest.raises(ValueError, match="depth"):
        ChuteUnits(depth=-1.0, grain=0.001, surface_velocity=1.0, length=1.0)
    units = _units()
    with pytest.raises(ValueError, match="kappa"):
        units.spec("bagnold", law="shear", segregation_velocity=0.01)
    with pytest.raises(ValueError, match="segregation_velocity"):
        units.spec("bagnold", law="constant", kappa=0.1)
