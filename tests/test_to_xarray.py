"""Runs and comparisons as labelled Datasets that carry what made them, through NetCDF too."""

from dataclasses import replace

import numpy as np
import pytest
import xarray as xr

import kinsieve as ks
from kinsieve import compare
from kinsieve._xarray import spec_from_attrs

#: The NetCDF engine of the round trips: scipy's NetCDF3 writer, a dependency of kinsieve so
#: that ``to_netcdf`` works in a plain install.
NETCDF_ENGINE = "scipy"


@pytest.fixture(scope="module")
def run():
    spec = ks.RunSpec(
        height=12, columns=96, phi0=0.4, profile="bagnold", steps=30, record_every=5, seed=3
    )
    return ks.simulate(spec, keep_lattice=True, progress=False)


@pytest.fixture(scope="module")
def mixture():
    spec = ks.RunSpec(
        height=10, columns=64, steps=20, record_every=4, seed=5, fractions=(0.2, 0.3, 0.5)
    )
    return ks.simulate(spec, progress=False)


@pytest.fixture(scope="module")
def comparison(run):
    return compare.compare(run, compare.continuum_for(run, closure="automaton"))


def test_phi_is_labelled_by_time_and_row_centre(run):
    ds = run.to_xarray()
    assert ds.phi.dims == ("tau", "zeta")
    np.testing.assert_array_equal(ds.phi.values, run.phi)
    np.testing.assert_array_equal(ds.tau.values, run.tau)
    np.testing.assert_array_equal(ds.step.values, run.steps)
    assert ds.step.dims == ("tau",)
    np.testing.assert_array_equal(ds.zeta.values, (np.arange(12) + 0.5) / 12)
    # row 0 is the bottom: selecting by height picks the row at that height
    np.testing.assert_array_equal(ds.phi.sel(zeta=ds.zeta[0]).values, run.phi[:, 0])
    np.testing.assert_array_equal(ds.phi.isel(tau=-1).values, run.phi[-1])


def test_bond_probabilities_sit_at_their_heights(run):
    ds = run.to_xarray()
    assert ds.probabilities.dims == ("bond",)
    np.testing.assert_array_equal(ds.probabilities.values, run.probabilities)
    np.testing.assert_allclose(ds.zeta_bond.values, np.arange(1, 12) / 12)


def test_the_kept_lattice_is_a_variable_over_rows_and_columns(run):
    ds = run.to_xarray()
    assert ds.lattice.dims == ("zeta", "column")
    np.testing.assert_array_equal(ds.lattice.values, run.lattice)
    # a binary run's dataset has no species dimension: its fractions are phi and 1 - phi
    assert "fractions" not in ds
    assert "species" not in ds.dims


def test_the_dataset_carries_the_spec_and_the_run_summary(run):
    ds = run.to_xarray()
    assert spec_from_attrs(ks.RunSpec, ds) == run.spec
    assert ks.simulate(spec_from_attrs(ks.RunSpec, ds), progress=False).phi[-1].tolist() == (
        run.phi[-1].tolist()
    )
    assert ds.attrs["phi0_realised"] == run.phi0_realised
    assert ds.attrs["steps_taken"] == run.steps_taken
    assert ds.attrs["stopped_early"] == int(run.stopped_early)
    assert ds.attrs["kernel"] == run.kernel


def test_a_mixture_run_has_its_fractions_over_species(mixture):
    ds = mixture.to_xarray()
    assert ds.fractions.dims == ("tau", "species", "zeta")
    np.testing.assert_array_equal(ds.species.values, [0, 1, 2])
    np.testing.assert_array_equal(ds.fractions.values, mixture.fractions)
    np.testing.assert_array_equal(ds.fractions.sel(species=0).values, ds.phi.values)
    assert spec_from_attrs(ks.RunSpec, ds) == mixture.spec
    assert "lattice" not in ds  # not kept


def test_watched_gates_are_on_a_gate_dimension():
    spec = ks.RunSpec(height=16, columns=128, init="layered", phi0=0.5, seed=2)
    advanced = ks.Automaton(spec).advance(200, gates=[0.25, 0.75])
    ds = advanced.to_xarray()
    np.testing.assert_array_equal(ds.gate.values, [0.25, 0.75])
    np.testing.assert_array_equal(ds.gate_steps.values, advanced.gate_steps)
    np.testing.assert_array_equal(ds.gate_tau.values, advanced.gate_tau)
    assert ds.gate_steps.dims == ("gate",)
    assert "gate" not in ks.simulate(replace(spec, steps=2), progress=False).to_xarray().dims


@pytest.mark.parametrize("which", ["run", "mixture"])
def test_a_netcdf_round_trip_keeps_the_spec_and_the_data_bit_for_bit(which, request, tmp_path):
    result = request.getfixturevalue(which)
    path = tmp_path / "run.nc"
    result.to_xarray().to_netcdf(path, engine=NETCDF_ENGINE)
    with xr.open_dataset(path, engine=NETCDF_ENGINE) as back:
        assert spec_from_attrs(ks.RunSpec, back) == result.spec
        for name, values in (("phi", result.phi), ("tau", result.tau), ("zeta", result.zeta)):
            assert back[name].dtype == np.float64
            assert back[name].values.tobytes() == np.ascontiguousarray(values).tobytes(), name
        # NetCDF3 has no int64 or uint8: xarray writes int32 and int8, value for value
        np.testing.assert_array_equal(back.step.values, result.steps)
        if result.lattice is not None:
            np.testing.assert_array_equal(back.lattice.values, result.lattice)
        if result.spec.fractions is not None:
            assert back.fractions.values.tobytes() == result.fractions.tobytes()


def test_repr_html_is_a_table_of_the_summary(run, comparison):
    html = run._repr_html_()
    assert html.startswith("<div><strong>Run</strong><table>")
    assert "<th style='text-align:left'>profile</th>" in html
    assert "&#x27;bagnold&#x27;" in html  # escaped, as repr shows it
    assert f"{run.tau.size} times" in html
    assert "array([" not in html
    table = comparison._repr_html_()
    assert table.startswith("<div><strong>Comparison</strong>")
    assert f"{comparison.mean_l1:.6g}" in table


def test_a_comparison_dataset_puts_both_profiles_and_the_errors_on_one_grid(comparison, run):
    ds = comparison.to_xarray()
    for name in ("automaton", "continuum"):
        assert ds[name].dims == ("tau", "zeta")
        np.testing.assert_array_equal(ds[name].values, getattr(comparison, name))
    np.testing.assert_array_equal(ds.tau.values, run.tau)
    np.testing.assert_array_equal(ds.zeta.values, compare.pair_centres(12))
    np.testing.assert_array_equal(ds.l1.values, comparison.l1)
    assert ds.front_gap_rows.dims == ("tau", "front")
    assert ds.front.values.tolist() == ["bottom", "top"]
    np.testing.assert_array_equal(
        ds.fronts_automaton.sel(front="top"), comparison.fronts_automaton[:, 1]
    )
    np.testing.assert_array_equal(ds.front_gap_rows.values, comparison.front_gap_rows)
    assert ds.attrs["mean_l1"] == comparison.mean_l1
    assert spec_from_attrs(ks.RunSpec, ds) == run.spec


def test_a_comparison_carries_the_specs_that_make_it_again(comparison):
    assert comparison.solve_spec.closure == "automaton"
    assert comparison.solve_spec.cells == 12
    again = compare.compare(
        ks.simulate(comparison.run_spec), ks.continuum.solve(comparison.solve_spec)
    )
    _assert_same_comparison(again, comparison)


def _assert_same_comparison(back, comparison):
    for name in ("tau", "zeta", "automaton", "continuum", "l1"):
        assert getattr(back, name).tobytes() == getattr(comparison, name).tobytes(), name
    for name in ("fronts_automaton", "fronts_continuum"):
        assert getattr(back, name).tobytes() == getattr(comparison, name).tobytes(), name
    assert (back.mean_l1, back.phi0, back.height) == (
        comparison.mean_l1,
        comparison.phi0,
        comparison.height,
    )
    assert back.run_spec == comparison.run_spec
    assert back.solve_spec == comparison.solve_spec


def test_a_comparison_dataset_gives_the_comparison_back(comparison):
    _assert_same_comparison(compare.Comparison.from_xarray(comparison.to_xarray()), comparison)


def test_a_comparison_without_a_run_spec_has_no_spec_attributes(comparison):
    bare = replace(comparison, run_spec=None)
    ds = bare.to_xarray()
    assert "spec" not in ds.attrs
    assert compare.Comparison.from_xarray(ds).run_spec is None


def test_a_dataset_of_another_engine_is_not_a_comparison(comparison):
    ds = comparison.to_xarray()
    ds.attrs["spec_kind"] = "GateSpec"
    with pytest.raises(ValueError, match="carries no RunSpec"):
        compare.Comparison.from_xarray(ds)


def test_a_comparison_survives_netcdf(comparison, tmp_path):
    path = tmp_path / "comparison.nc"
    comparison.to_xarray().to_netcdf(path, engine=NETCDF_ENGINE)
    with xr.open_dataset(path, engine=NETCDF_ENGINE) as back:
        _assert_same_comparison(compare.Comparison.from_xarray(back.load()), comparison)
