"""The steady chute: rows of equal volume flux, checked against the column automaton it is,
Gray & Thornton's closed forms and the conservation of the small-particle flux."""

import dataclasses
import json
import pickle

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import exact
from kinsieve.chute.result import shock_shares
from kinsieve.compare import SEGREGATED, segregation_degree
from kinsieve.velocity import TabulatedVelocity, VelocityProfile

#: Gray & Thornton's four profiles of Fig. 2.8 (velocity, slip).
GT_PROFILES = [("plug", None), ("basal_slip", 0.5), ("simple", None), ("bagnold", None)]


def _small(**fields):
    base = dict(height=40, columns=128, replicas=2, cells=80, seed=7)
    base.update(fields)
    return ks.chute(**base)


# --- the spec --------------------------------------------------------------------------------


def test_spec_round_trips_through_json_and_pickle():
    spec = ks.ChuteSpec(velocity="basal_slip", slip=0.25, law="constant", sr=2.0, seed=3)
    assert ks.ChuteSpec.from_dict(json.loads(json.dumps(spec.to_dict()))) == spec
    assert pickle.loads(pickle.dumps(spec)) == spec
    tabulated = ks.ChuteSpec(velocity=lambda z: 1.0 + z, height=10)
    assert len(tabulated.velocity) == 1025
    assert ks.ChuteSpec.from_dict(tabulated.to_dict()) == tabulated


def test_the_constant_law_fills_in_its_segregation_number():
    assert ks.ChuteSpec(law="constant").sr == 1.0
    assert ks.ChuteSpec(law="shear").sr is None


@pytest.mark.parametrize(
    ("fields", "words"),
    [
        (dict(law="shear", sr=1.0), "drop sr"),
        (dict(velocity="simple", slip=0.5), "slip applies only"),
        (dict(velocity="basal_slip"), "needs slip"),
        (dict(law="steady"), "law"),
        (dict(length=0.0), "length"),
        (dict(k=0.0), "k"),
        (dict(velocity=lambda z: 1.0 - z), "must not decrease"),
        (dict(velocity=lambda z: 0.0 * z), "positive somewhere"),
    ],
)
def test_bad_fields_are_value_errors_that_say_what_to_change(fields, words):
    with pytest.raises(ValueError, match=words):
        ks.ChuteSpec(**fields)


def test_bond_probabilities_above_one_name_k():
    # basal slip α = 0 under the shear law: p = k u′ = 2k (depth mean 1)
    with pytest.raises(ks.ParameterError, match="lower k") as err:
        ks.ChuteSpec(velocity="basal_slip", slip=0.0, k=0.6)
    assert err.value.parameter == "k"


def test_chute_takes_the_calling_convention():
    spec = ks.ChuteSpec(height=20, columns=32, replicas=1, cells=40, seed=1, length=0.3)
    assert ks.chute(spec).spec == ks.chute(spec, seed=1).spec
    with pytest.raises(TypeError, match="unknown ChuteSpec field"):
        ks.chute(spec, tau=1.0)


# --- the mapping onto the column -------------------------------------------------------------


@pytest.mark.parametrize(("velocity", "slip"), GT_PROFILES)
def test_constant_bond_probability_is_the_constant_f_automaton_with_its_rows_moved(velocity, slip):
    res = _small(velocity=velocity, slip=slip, law="constant", phi0=0.3, replicas=1)
    spec = res.spec
    run = ks.simulate(
        spec.height,
        spec.columns,
        phi0=0.3,
        profile="simple",
        k=spec.k,
        seed=spec.seed,
        steps=spec.steps(),
        record_every=spec.record_interval(),
    )
    assert np.array_equal(res.phi, run.phi)
    shares = (np.arange(spec.height) + 0.5) / spec.height
    assert np.array_equal(
        res.z, VelocityProfile(velocity, normalisation="depth_mean", slip=slip).height_of(shares)
    )
    # one half-step is the slice Δx = k/(2 N S_r)
    np.testing.assert_allclose(res.x, run.steps * spec.k / (2 * spec.height * spec.sr), rtol=1e-15)


def test_simple_shear_under_the_shear_law_is_the_constant_f_automaton_at_root_psi():
    res = _small(velocity="simple", law="shear", replicas=1)
    spec = res.spec
    run = ks.simulate(
        spec.height,
        spec.columns,
        profile="simple",
        k=spec.k,
        seed=spec.seed,
        steps=spec.steps(),
        record_every=spec.record_interval(),
    )
    assert np.array_equal(res.phi, run.phi)
    shares = (np.arange(spec.height) + 0.5) / spec.height
    np.testing.assert_allclose(res.z, np.sqrt(shares), rtol=0, atol=1e-14)


def test_plug_flow_under_the_shear_law_stays_exactly_at_phi0():
    res = _small(velocity="plug", law="shear", phi0=0.25, columns=128)  # 32 small per row
    assert np.all(res.phi == 0.25)
    assert np.all(res.continuum == 0.25)
    assert np.isnan(res.segregation_length.automaton)
    assert np.isnan(res.segregation_length.continuum)


@pytest.mark.parametrize("init", ["balanced", "layered"])
@pytest.mark.parametrize("velocity", ["bagnold", "shear_band", "plug"])
def test_the_small_particle_flux_through_every_cross_section_is_the_inflows(init, velocity):
    res = _small(velocity=velocity, law="constant" if velocity == "plug" else "shear", init=init)
    counts = res.small_counts
    assert np.array_equal(counts, np.broadcast_to(counts[:, :1], counts.shape))
    # and the continuum's u-weighted small flux (rows of equal flux: the plain mean)
    np.testing.assert_allclose(res.continuum.mean(axis=1), res.continuum[0].mean(), rtol=1e-12)


# --- Gray & Thornton's closed forms ----------------------------------------------------------


@pytest.mark.parametrize("phi0", [0.5, 0.3])
@pytest.mark.parametrize(("velocity", "slip"), GT_PROFILES)
def test_shock_lines_follow_the_closed_form_with_the_exact_current(velocity, slip, phi0):
    # N = 80 here (the benchmark checks N = 200); within 2 rows of the closed form.
    res = _small(velocity=velocity, slip=slip, law="constant", phi0=phi0, height=80, columns=256)
    spec = res.spec
    bottom, top = exact.gray_thornton_shocks(
        res.x, phi0, velocity=velocity, slip=slip, sr=spec.sr, closure="automaton", k=spec.k
    )
    for line, closed in zip(res.shocks, (bottom, top), strict=True):
        rows_off = _rows_between(spec.profile, line, closed, spec.height)
        assert rows_off.max() <= 2.0, rows_off.max()


def _rows_between(profile, z_a, z_b, height):
    """How many rows of equal flux lie between heights z_a and z_b."""
    total = profile.depth_mean
    return np.abs(profile.stream_function(z_a) - profile.stream_function(z_b)) / total * height


def _segregated_at(tau_star, sr):
    """x of 90% segregation of the homogeneous closed form: s = 1 - (1 - τ/τ*)² = 0.9."""
    return (1.0 - np.sqrt(1.0 - SEGREGATED)) * tau_star / sr


def test_plug_flow_under_the_constant_law_has_the_mean_field_closed_form_in_the_continuum():
    res = _small(velocity="plug", law="constant", phi0=0.4, closure="mean_field", cells=400)
    bottom, top = exact.gray_thornton_shocks(res.x, 0.4, velocity="plug")
    # WENO5 smears a shock over about 2 cells: allow 3 cells of 1/400
    np.testing.assert_allclose(res.continuum_shocks[0], bottom, atol=3 / 400)
    np.testing.assert_allclose(res.continuum_shocks[1], top, atol=3 / 400)
    # 90% segregated at S_r x = 1 - √0.1 in mean field (τ* = 1); a cell's worth of distance
    assert res.segregation_length.continuum == pytest.approx(_segregated_at(1.0, 1.0), abs=0.01)


def test_the_segregation_length_of_the_automaton_is_the_closed_forms():
    # Allowed: 4 standard errors of 8 replicas plus one row's worth of distance (the bottom
    # shock crosses a row, 1/N of the flux, in x = (1 - φ0)/(N F S_r)).
    phi0, sr, height = 0.3, 2.0, 64
    res = _small(velocity="bagnold", law="constant", phi0=phi0, sr=sr, height=height, replicas=8)
    tau_star, _ = exact.triple_point(phi0, closure="automaton", k=res.spec.k)
    closed = _segregated_at(tau_star, sr)
    flux = float(exact.flux(phi0, closure="automaton", k=res.spec.k))
    one_row = (1 - phi0) / (height * flux * sr)
    length = res.segregation_length
    assert abs(length.automaton - closed) <= 4 * length.sem + one_row
    assert length.continuum == pytest.approx(closed, abs=one_row)


def test_the_closed_form_degree_of_segregation_is_the_measured_one_of_its_cells():
    # exact cell averages of the homogeneous solution, measured as every map is measured
    cells, phi0, k = 2000, 0.3, 0.5
    edges = np.linspace(0.0, 1.0, cells + 1)
    tau = np.linspace(0.0, 1.2, 13)
    averages = np.stack(
        [
            np.diff(exact.homogeneous_mass(edges, t, phi0, closure="automaton", k=k)) * cells
            for t in tau
        ]
    )
    measured = segregation_degree(averages)
    np.testing.assert_allclose(
        measured, exact.homogeneous_segregation(tau, phi0, closure="automaton", k=k), atol=1e-5
    )


def test_gray_thornton_segregates_fully_at_the_triple_point_of_its_closure():
    for closure in ("mean_field", "automaton"):
        tau_star, _ = exact.triple_point(0.3, closure=closure, k=0.5)
        bottom, top = exact.gray_thornton_shocks(
            tau_star / 2.0, 0.3, velocity="bagnold", sr=2.0, closure=closure, k=0.5
        )
        assert bottom == pytest.approx(top, abs=1e-12)
    assert float(exact.triple_point(0.3)[0]) == 1.0


def test_the_shock_lines_are_the_fronts_of_the_rows_of_equal_flux():
    phi0, rows = 0.25, 8
    sorted_ = (np.arange(rows) < phi0 * rows).astype(float)
    np.testing.assert_allclose(shock_shares(sorted_[None], phi0)[:, 0], [0.25, 0.25], atol=1 / rows)


# --- velocities ------------------------------------------------------------------------------


def test_a_tabulated_velocity_integrates_and_inverts_its_table_exactly():
    bagnold = VelocityProfile("bagnold", normalisation="shear_rate")
    table = TabulatedVelocity.of(bagnold.u, 4097)
    z = np.linspace(0.0, 1.0, 101)
    np.testing.assert_allclose(table.stream_function(z), bagnold.stream_function(z), atol=1e-7)
    np.testing.assert_allclose(
        table.height_of(table.stream_function(z) / table.depth_mean), z, atol=1e-12
    )
    # linear u is tabulated exactly: u = 1 + z has u′ = 1 and ψ(1) = 3/2
    line = TabulatedVelocity([1.0, 1.5, 2.0])
    assert line.depth_mean == 1.5
    np.testing.assert_allclose(line.shear_rate(z), 1.0)


def test_the_shear_laws_map_does_not_depend_on_the_factor_of_u():
    # u φ_x = ∂_z(k u′ φ(1 − φ)) is unchanged by u → a u: in mean field a callable
    # 1 - (1 - z)^{3/2} (3/2 of the named Bagnold flow) segregates where the named one does,
    # to the table's and the grid's resolution (2 cells of 1/80 in ψ̂ at the shock speed).
    fields = dict(law="shear", closure="mean_field", length=2.0, phi0=0.4)
    named = _small(velocity="bagnold", **fields).segregation_length.continuum
    given = _small(velocity=lambda z: 1.0 - (1.0 - z) ** 1.5, **fields)
    assert given.segregation_length.continuum == pytest.approx(named, rel=0.02)
    # Under the constant law a given u is divided by its depth mean: the same rows in ψ̂ as the
    # named flow (bit for bit), drawn at the table's heights.
    constant = dict(law="constant", length=0.5, replicas=1)
    given = _small(velocity=lambda z: 1.0 - (1.0 - z) ** 1.5, **constant)
    named = _small(velocity="bagnold", **constant)
    assert np.array_equal(given.phi, named.phi)
    np.testing.assert_allclose(given.z, named.z, atol=1e-5)


# --- the result ------------------------------------------------------------------------------


def test_the_result_carries_its_spec_into_xarray_and_draws_over_x_and_z():
    res = _small(velocity="bagnold", law="shear", length=0.5)
    ds = res.to_xarray()
    assert ks.ChuteSpec.from_dict(json.loads(ds.attrs["spec"])) == res.spec
    assert ds["phi"].dims == ("x", "z")
    assert "ChuteResult" in res._repr_html_()
    ax = res.plot()
    assert ax.get_xlabel().startswith("x")
    res.plot(source="continuum")
    assert res.outflow.shape == (res.spec.height,)
    again = ks.chute(res.spec)
    assert np.array_equal(again.phi, res.phi)
    with pytest.raises(ValueError, match="source"):
        res.plot(source="exact")
    assert dataclasses.replace(res.spec, k=0.25).k == 0.25
