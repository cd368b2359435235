"""kinsieve.continuum.SolveSpec: one spec, one calling convention, one result type."""

import dataclasses
import importlib.util
import json
import pickle

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import continuum
from kinsieve._xarray import spec_from_attrs
from kinsieve.continuum import Solution, SolveSpec

TAU = (0.0, 0.2, 0.6)

#: A binary column, a mixture, one with remixing, one of finite depth, one with a velocity.
CASES = {
    "binary": dict(phi0=0.3, profile="bagnold", cells=40, tau=TAU),
    "mixture": dict(fractions=(0.3, 0.3, 0.4), profile="bagnold", cells=40, tau=TAU),
    "remixing": dict(phi0=0.3, remix=0.2, height=30, cells=40, tau=TAU),
    "finite_depth": dict(phi0=0.3, closure="automaton", height=60, cells=40, tau=TAU),
    "velocity": dict(phi0=0.3, velocity="bagnold", cells=40, tau=TAU),
}


def _ramp(zeta):
    return 0.5 + 0.5 * zeta


def _speed(zeta):
    return zeta + 0.5 * zeta**2


def test_a_spec_round_trips_exactly_through_json_and_pickle_and_hashes():
    spec = SolveSpec(
        phi0=0.1 + 0.2,  # a float whose shortest repr is long
        profile=_ramp,
        cells=30,
        init=np.linspace(0.0, 1.0, 30) / 3.0,
        tau=np.array([0.0, 1.0 / 3.0]),
    )
    data = json.loads(json.dumps(spec.to_dict()))
    assert SolveSpec.from_dict(data) == spec
    assert pickle.loads(pickle.dumps(spec)) == spec
    assert hash(SolveSpec.from_dict(data)) == hash(spec)
    assert isinstance(spec.profile, tuple)
    assert len(spec.profile) == 29
    assert isinstance(spec.init, tuple)
    assert isinstance(spec.tau, tuple)
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.cells = 10  # type: ignore[misc]


def test_a_sampled_velocity_and_a_mixture_start_round_trip_through_json():
    velocity = SolveSpec(velocity=_speed, cells=16)
    mixture = SolveSpec(fractions=(0.2, 0.8), cells=4, init=[[0.2, 0.2, 0.3, 0.1], [0.8] * 4])
    for spec in (velocity, mixture):
        assert SolveSpec.from_dict(json.loads(json.dumps(spec.to_dict()))) == spec
        assert pickle.loads(pickle.dumps(spec)) == spec
        hash(spec)
    assert isinstance(velocity.velocity, continuum.SampledVelocity)
    assert velocity.velocity.label == "_speed"
    with pytest.raises(ValueError, match="unknown keys"):
        SolveSpec.from_dict({**mixture.to_dict(), "gridd": 3})
    cut = velocity.to_dict()
    cut["velocity"]["slopes"] = cut["velocity"]["slopes"][:-1]
    with pytest.raises(ValueError, match="needs 17 edges and 15 slopes"):
        SolveSpec.from_dict(cut)


def test_a_spec_is_exported_at_the_top_level():
    assert ks.SolveSpec is continuum.SolveSpec
    assert "SolveSpec" in ks.__all__
    assert "SolveSpec" in continuum.__all__


def test_the_four_calling_forms_are_one_solve():
    spec = SolveSpec(phi0=0.3, profile="bagnold", cells=40, tau=TAU)
    forms = [
        continuum.solve(spec),
        continuum.solve(phi0=0.3, profile="bagnold", cells=40, tau=TAU),
        continuum.solve(0.3, "bagnold", cells=40, tau=TAU),
        continuum.solve(SolveSpec(cells=200), phi0=0.3, profile="bagnold", cells=40, tau=TAU),
    ]
    assert all(form == forms[0] for form in forms)
    solver = continuum.Solver(spec)
    assert solver.spec == spec
    assert continuum.Solver(0.3, "bagnold", cells=40).record(TAU) == forms[0]


def test_the_docs_example_spec_call_solves():
    sol = continuum.solve(ks.SolveSpec(profile="bagnold", cells=80, closure="automaton"))
    assert sol.phi.shape == (61, 80)


def test_positional_fields_follow_the_spec_order_with_tau_last():
    names = [field.name for field in dataclasses.fields(SolveSpec)]
    assert names[:8] == ["phi0", "profile", "k", "cells", "scheme", "closure", "velocity", "init"]
    assert names[-1] == "tau"
    sol = continuum.solve(0.3, None, 0.5, 40, "godunov", "automaton", tau=TAU)
    assert (sol.scheme, sol.closure) == ("godunov", "automaton")


@pytest.mark.parametrize("case", list(CASES))
def test_the_spec_of_a_solution_solves_to_it_again(case):
    sol = continuum.solve(**CASES[case])
    again = continuum.solve(sol.spec)
    assert again == sol
    assert sol.spec.tau == TAU
    assert sol.spec.scheme == sol.scheme


def test_equality_sees_one_bit():
    sol = continuum.solve(**CASES["binary"])
    phi = np.array(sol.phi)
    phi[1, 3] = np.nextafter(phi[1, 3], 2.0)
    assert dataclasses.replace(sol, phi=phi) != sol
    assert dataclasses.replace(sol, elapsed=sol.elapsed + 1.0) == sol
    assert continuum.solve(**{**CASES["binary"], "cells": 41}) != sol
    assert sol.__hash__ is None


def test_a_solver_record_is_a_solve_of_its_spec_also_with_remixing_and_a_sampled_velocity():
    for fields in (CASES["remixing"], {"phi0": 0.4, "velocity": _speed, "cells": 30}):
        fields = {key: value for key, value in fields.items() if key != "tau"}
        record = continuum.Solver(**fields).record([0.1, 0.3, 0.5])
        assert continuum.solve(record.spec) == record
        # after another stop the record is the solve that stops there too
        solver = continuum.Solver(**fields)
        solver.advance_to(0.1)
        later = solver.record([0.3, 0.5])
        assert later.spec.tau == (0.3, 0.5)
        np.testing.assert_array_equal(later.phi, record.phi[1:])


@pytest.mark.parametrize("case", list(CASES))
def test_every_solve_gives_one_solution_with_a_species_axis(case):
    sol = continuum.solve(**CASES[case])
    assert type(sol) is Solution
    species = 3 if case == "mixture" else 2
    assert sol.n_species == species
    assert sol.concentrations.shape == (species, len(TAU), 40)
    assert sol.fractions.shape == (len(TAU), species, 40)
    np.testing.assert_array_equal(sol.concentrations[0], sol.phi)
    np.testing.assert_allclose(sol.concentrations.sum(axis=0), 1.0, atol=1e-14)
    assert sol.masses.shape == (len(TAU), species)
    assert sol.mass.shape == (len(TAU),)


def test_a_binary_columns_large_fraction_is_one_minus_phi():
    sol = continuum.solve(**CASES["binary"])
    np.testing.assert_array_equal(sol.concentrations[1], 1.0 - sol.phi)
    assert sol.species_labels == ("small", "large")


def test_a_finite_depth_solution_says_its_height_and_prints_it():
    deep = continuum.solve(**{**CASES["finite_depth"], "height": None})
    finite = continuum.solve(**CASES["finite_depth"])
    assert finite.height == 60
    assert deep.height is None
    assert "height=60" in repr(finite)
    assert "height=None" in repr(deep)
    assert repr(finite) != repr(deep)
    assert "height" in finite._repr_html_()
    assert "<table>" in finite._repr_html_()


def test_to_xarray_holds_every_species_the_grid_and_the_spec():
    sol = continuum.solve(**CASES["mixture"])
    ds = sol.to_xarray()
    assert ds["concentration"].dims == ("species", "tau", "zeta")
    np.testing.assert_array_equal(ds["concentration"].values, sol.concentrations)
    np.testing.assert_array_equal(ds["tau"].values, sol.tau)
    np.testing.assert_array_equal(ds["zeta"].values, sol.zeta)
    np.testing.assert_array_equal(ds["species"].values, [0, 1, 2])
    assert list(ds["species_label"].values) == ["x0", "x1", "x2"]
    np.testing.assert_array_equal(ds["edges"].values, sol.edges)
    np.testing.assert_array_equal(ds["weights"].values, sol.weights)
    np.testing.assert_array_equal(ds["frequencies"].values, sol.frequencies)
    assert ds.attrs["spec_kind"] == "SolveSpec"
    assert spec_from_attrs(SolveSpec, ds) == sol.spec
    assert ds.attrs["phi0"] == sol.phi0
    remixed = continuum.solve(**CASES["remixing"]).to_xarray()
    assert remixed.attrs["peclet"] > 0.0
    assert "peclet" not in ds.attrs


def _netcdf_engine():
    for module, engine in (("scipy", "scipy"), ("netCDF4", "netcdf4"), ("h5netcdf", "h5netcdf")):
        if importlib.util.find_spec(module) is not None:
            return engine
    return None


@pytest.mark.skipif(
    _netcdf_engine() is None, reason="no NetCDF engine installed (scipy, netCDF4 or h5netcdf)"
)
def test_to_netcdf_and_back_keeps_the_arrays_and_the_spec(tmp_path):
    xarray = pytest.importorskip("xarray")
    sol = continuum.solve(**CASES["remixing"])
    path = tmp_path / "solution.nc"
    engine = _netcdf_engine()
    sol.to_xarray().to_netcdf(path, engine=engine)
    with xarray.open_dataset(path, engine=engine) as back:
        np.testing.assert_array_equal(back["concentration"].values, sol.concentrations)
        assert spec_from_attrs(SolveSpec, back) == sol.spec
        assert continuum.solve(spec_from_attrs(SolveSpec, back)) == sol


@pytest.mark.parametrize("case", ["binary", "mixture"])
def test_plot_draws_on_the_given_axes_any_species(case):
    plt = pytest.importorskip("matplotlib.pyplot")
    sol = continuum.solve(**CASES[case])
    figure, axes = plt.subplots()
    try:
        assert sol.plot(axes) is axes
        assert sol.plot(axes, species=sol.n_species - 1) is axes
        assert "species" in axes.get_title()
        with pytest.raises(ValueError, match="species"):
            sol.plot(axes, species=sol.n_species)
    finally:
        plt.close(figure)


def test_solve_and_solver_take_one_default_scheme():
    assert dataclasses.fields(SolveSpec)[4].name == "scheme"
    assert SolveSpec().scheme is None
    assert continuum.solve(cells=20, tau=0.1).scheme == continuum.Solver(cells=20).scheme
    assert continuum.Solver(cells=20).scheme == continuum.default_scheme() == "weno5"
    assert continuum.default_scheme(3) == "muscl"
    assert continuum.default_scheme(3, np.full((3, 3), 0.5)) == "godunov"
    mixture = continuum.solve(fractions=(0.3, 0.3, 0.4), cells=20, tau=0.1)
    assert mixture.scheme == continuum.default_scheme(3) == mixture.spec.scheme


def test_the_continuum_takes_the_automatons_start_names():
    assert continuum.INIT_NAMES is ks.spec.INIT_NAMES
    balanced = continuum.solve(phi0=0.3, cells=20, tau=0.0, init="balanced")
    np.testing.assert_array_equal(balanced.phi[0], 0.3)
    assert balanced.init == "balanced"
    with pytest.raises(ValueError, match="use init='balanced'"):
        continuum.solve(phi0=0.3, cells=20, init="uniform")
    with pytest.raises(ValueError, match="use init='balanced'"):
        continuum.Solver(cells=20, init="uniform")
    with pytest.raises(ValueError, match="a mixture starts balanced"):
        continuum.solve(fractions=(0.5, 0.5), cells=20, tau=0.1, init="layered")


@pytest.mark.parametrize(
    ("fields", "end"),
    [
        ({"profile": "simple"}, 1.5),
        ({"profile": "linear"}, 2.5),
        ({"profile": "shear_band"}, 2.5),
        ({"profile": "bagnold"}, 3.0),
        ({"profile": "plug"}, 3.0),
        ({}, 3.0),  # the profile left at None: constant f, but T = 3
        ({"velocity": "simple"}, 3.0),
        ({"velocity": "linear"}, 3.0),
        ({"profile": np.full(19, 0.4)}, 3.0),
    ],
)
def test_default_times_are_the_documented_rule(fields, end):
    sol = continuum.solve(cells=20, **fields)
    np.testing.assert_array_equal(sol.tau, np.linspace(0.0, end, 61))
    assert SolveSpec(cells=20, **fields).tau is None
    np.testing.assert_array_equal(SolveSpec(cells=20, **fields).output_times(), sol.tau)


@pytest.mark.parametrize(
    ("fields", "error", "words"),
    [
        ({"fractions": (0.5, 0.5), "phi0": 0.3}, ValueError, "give one of them"),
        ({"sieve": np.ones((2, 2))}, ValueError, "sieve needs fractions"),
        ({"fractions": (0.5, 0.5), "height": 20}, ValueError, "height sets the remixing"),
        ({"velocity": _speed, "profile": "simple"}, ValueError, "either profile or velocity"),
        ({"init": np.zeros(5)}, ValueError, "one value per cell"),
        ({"fractions": (0.5, 0.5), "init": np.zeros(20)}, ValueError, "init must be 2-dim"),
        ({"fractions": (0.5, 0.5), "init": np.zeros((3, 20))}, ValueError, r"\(species, cells\)"),
        ({"tau": [1.0, 0.5]}, ValueError, "increasing"),
        ({"gridd": 3}, TypeError, "unknown SolveSpec field gridd"),
    ],
)
def test_a_bad_spec_is_refused_when_made(fields, error, words):
    with pytest.raises(error, match=words):
        continuum.solve(cells=20, **fields)


def test_a_sampled_velocity_belongs_to_its_cell_count():
    spec = SolveSpec(velocity=_speed, cells=16)
    with pytest.raises(ValueError, match="sampled velocity has 16 cells"):
        dataclasses.replace(spec, cells=32)


def test_a_solver_refuses_a_mixture_and_the_finite_depth_model_and_ignores_tau():
    with pytest.raises(TypeError, match="binary column"):
        continuum.Solver(fractions=(0.5, 0.5), cells=20)
    with pytest.raises(TypeError, match="height only with remix"):
        continuum.Solver(cells=20, closure="automaton", height=40)
    solver = continuum.Solver(cells=20, tau=(0.5, 1.0))
    assert solver.tau == 0.0
    assert solver.record([0.1]).spec.tau == (0.1,)


def test_a_loaded_solver_keeps_its_spec(tmp_path):
    solver = continuum.Solver(0.4, profile=_ramp, cells=24, init=np.linspace(0.2, 0.6, 24))
    loaded = continuum.Solver.load(solver.save(tmp_path / "solver.ksv"))
    assert loaded.spec == solver.spec
    assert pickle.loads(pickle.dumps(solver)).spec == solver.spec
    later = solver.record([0.2, 0.4])
    assert loaded.record([0.2, 0.4]) == later
    assert continuum.solve(later.spec) == later


@pytest.mark.parametrize("case", ["binary", "mixture", "finite_depth"])
def test_a_solution_pickles_to_an_equal_one(case):
    sol = continuum.solve(**CASES[case])
    assert pickle.loads(pickle.dumps(sol)) == sol


@pytest.mark.parametrize("cells", [2**64, 2**70])
def test_a_cell_count_beyond_any_size_is_a_value_error(cells):
    with pytest.raises(ValueError, match="cells must be at most"):
        continuum.solve(cells=cells)


def test_a_spec_prints_long_tuples_as_their_length():
    spec = SolveSpec(profile=_ramp, cells=30, tau=np.linspace(0, 1, 4), velocity=None)
    assert "profile=<29 values>" in repr(spec)
    assert "tau=(0.0, 0.3333333333333333, 0.6666666666666666, 1.0)" in repr(spec)
    mixture = SolveSpec(fractions=(0.5, 0.5), cells=12, init=np.full((2, 12), 0.5))
    assert "init=<2 × 12 values>" in repr(mixture)
    assert repr(SolveSpec(velocity=_speed, cells=16)).count("SampledVelocity(label='_speed'") == 1
