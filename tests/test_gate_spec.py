"""The GateSpec of a gate study: one value of every input, the calling forms it makes equal,
replicas with standard errors, re-running a result from its spec, and its xarray export."""

from __future__ import annotations

import dataclasses
import json
import pickle

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import gates
from kinsieve._xarray import spec_from_attrs
from kinsieve.cli import gates as cli_gates
from kinsieve.cli.command import parser

#: Tolerance of the statistical comparisons, in standard errors (fixed seeds). With 8
#: replicas the mean over its standard error is Student-t with 7 degrees of freedom, which
#: exceeds 5 in magnitude with probability 0.16%.
N_SE = 5.0
HEIGHTS = (0.3, 0.5, 0.7)


def _bagnold(zeta):
    return ks.profiles.shape_values("bagnold", zeta)


def test_spec_is_normalised_hashable_and_exact_through_json_and_pickle():
    spec = ks.GateSpec(gates=np.array([0.3, 0.6]), height=40, replicas=3, seed=2**64 - 1)
    assert spec.gates == (0.3, 0.6)
    assert all(type(d) is float for d in spec.gates)
    same = ks.GateSpec.from_dict(json.loads(json.dumps(spec.to_dict())))
    assert same == spec
    assert hash(same) == hash(spec)
    assert pickle.loads(pickle.dumps(spec)) == spec
    assert ks.GateSpec(0.5).gates == (0.5,)
    assert len({spec, same, dataclasses.replace(spec, replicas=4)}) == 2


def test_a_callable_profile_is_sampled_into_the_numbers_of_the_method():
    automaton = ks.GateSpec(gates=(0.5,), profile=_bagnold, height=40)
    np.testing.assert_array_equal(
        automaton.profile, ks.profiles.bond_probabilities(_bagnold, 0.5, 40, False)
    )
    assert ks.GateSpec.from_dict(json.loads(json.dumps(automaton.to_dict()))) == automaton
    fixed = ks.GateSpec(gates=(0.5,), profile=_bagnold, method="continuum", cells=200)
    assert len(fixed.profile) == 199
    converged = ks.GateSpec(gates=(0.5,), profile=_bagnold, method="continuum")
    assert len(converged.profile) == gates.spec.MAX_CELLS - 1
    again = ks.GateSpec.from_dict(json.loads(json.dumps(converged.to_dict())))
    assert again == converged


@pytest.mark.parametrize("cells", [None, 200])
def test_a_sampled_callable_gives_the_continuum_times_of_its_name(cells):
    # the shape function of "bagnold" gives the named profile's values at every interface of
    # every grid (the converged study's grids included), so the times agree bit for bit
    common = {"species": "small", "method": "continuum", "cells": cells}
    named = ks.gate_times(HEIGHTS, profile="bagnold", **common)
    sampled = ks.gate_times(HEIGHTS, profile=_bagnold, **common)
    np.testing.assert_array_equal(sampled.tau, named.tau)
    assert sampled.cells == named.cells


def test_bad_spec_fields_say_what_to_change():
    with pytest.raises(ValueError, match="replicas must be at least 1"):
        ks.GateSpec(gates=(0.5,), replicas=0)
    with pytest.raises(ValueError, match=r'no replicas: pass replicas=1 with method="continuum"'):
        ks.GateSpec(gates=(0.5,), method="continuum", replicas=2)
    with pytest.raises(ValueError, match="12800 cells: 12799 values, got 3"):
        ks.GateSpec(gates=(0.5,), method="continuum", profile=(0.5, 0.5, 0.5))
    with pytest.raises(ValueError, match="finite_height=True takes a profile name"):
        ks.GateSpec(
            gates=(0.5,),
            method="continuum",
            closure="automaton",
            finite_height=True,
            profile=_bagnold,
        )
    with pytest.raises(ValueError, match="closure"):
        ks.GateSpec(gates=(0.5,), closure="exact")
    with pytest.raises(TypeError, match="unknown GateSpec field replica;"):
        ks.gate_times([0.5], replica=2)


def test_the_calling_forms_are_one_study():
    spec = ks.GateSpec(gates=[0.3, 0.6], height=40, columns=64, replicas=3, seed=2)
    from_spec = ks.gate_times(spec, progress=False)
    assert from_spec == ks.gate_times([0.3, 0.6], height=40, columns=64, replicas=3, seed=2)
    assert from_spec == ks.gate_times(
        ks.GateSpec(gates=[0.3, 0.6], height=40, columns=64, seed=2), replicas=3
    )
    assert from_spec.spec == spec
    assert from_spec != ks.gate_times(spec, seed=3)


@pytest.mark.parametrize("method", ["automaton", "continuum"])
def test_a_result_runs_again_from_its_spec(method):
    gate = ks.gate_times([0.3, 0.6], height=40, columns=64, method=method, cells=100)
    if method == "automaton":
        assert gate.spec.seed is not None  # drawn, and recorded
    again = ks.gate_times(gate.spec)
    assert again == gate
    assert again.replica_steps.shape == (1, 2)
    # equality ignores the wall time, and compares the times bit for bit
    assert dataclasses.replace(gate, elapsed=gate.elapsed + 1.0) == gate
    nudged = np.nextafter(gate.tau, np.inf)
    assert dataclasses.replace(gate, tau=nudged) != gate


def _large_at_the_bottom(height, columns, rows):
    lattice = np.ones((height, columns), dtype=np.uint8)
    lattice[:rows] = 0
    return lattice


def test_one_replica_is_the_single_run_of_the_seed():
    # the same streams as an Automaton of that seed watching the same gates
    height, columns, seed = 100, 300, 4
    run = ks.RunSpec(height, columns, init=_large_at_the_bottom(height, columns, 10), seed=seed)
    automaton = ks.Automaton(run)
    automaton.watch_gates(list(HEIGHTS), species="large")
    automaton.advance(20_000)
    one = ks.gate_times(HEIGHTS, height=height, columns=columns, seed=seed)
    np.testing.assert_array_equal(one.steps, automaton.gate_steps)
    np.testing.assert_array_equal(one.replica_steps, [automaton.gate_steps])
    assert np.isnan(one.steps_sem).all()
    assert np.isnan(one.tau_sem).all()
    # replica 0 of a larger study is that run; more replicas keep the first ones
    eight = ks.gate_times(HEIGHTS, height=height, columns=columns, seed=seed, replicas=8)
    np.testing.assert_array_equal(eight.replica_steps[0], one.steps)
    four = ks.gate_times(eight.spec, replicas=4)
    np.testing.assert_array_equal(eight.replica_steps[:4], four.replica_steps)


def test_replica_seeds_follow_the_seed_sequence():
    seeds = gates.replica_seeds(7, 4)
    children = np.random.SeedSequence(7).spawn(4)
    assert seeds[0] == 7
    assert seeds[1:] == tuple(int(c.generate_state(1, dtype=np.uint64)[0]) for c in children[1:])
    assert len(set(seeds)) == 4
    study = ks.gate_times(HEIGHTS, height=40, columns=32, seed=7, replicas=4)
    for r, seed in enumerate(seeds):
        single = ks.gate_times(HEIGHTS, height=40, columns=32, seed=seed)
        np.testing.assert_array_equal(study.replica_steps[r], single.steps)


def test_the_standard_error_matches_the_spread_of_independent_studies():
    # 20 studies of 8 replicas (16 columns, so the times spread over several steps): the
    # standard deviation of their means estimates the standard error to about 16%
    # (1/sqrt(2 * 19)); measured ratio 0.89 to 1.13 at the three gates.
    studies = [
        ks.gate_times(HEIGHTS, height=100, columns=16, replicas=8, seed=100 + s) for s in range(20)
    ]
    for study in studies:
        spread = study.replica_steps.std(axis=0, ddof=1) / np.sqrt(8)
        np.testing.assert_array_equal(study.steps_sem, spread)
        np.testing.assert_array_equal(study.steps, study.replica_steps.mean(axis=0))
    means = np.array([s.steps for s in studies])
    sems = np.array([s.steps_sem for s in studies])
    ratio = means.std(axis=0, ddof=1) / sems.mean(axis=0)
    assert np.all((ratio > 1 / 1.6) & (ratio < 1.6)), ratio


def test_the_mean_of_replicas_lies_within_a_few_standard_errors_of_a_long_run():
    study = ks.gate_times(HEIGHTS, height=100, columns=16, replicas=8, seed=11)
    long = ks.gate_times(HEIGHTS, height=100, columns=40_000, seed=5)
    assert np.all(study.steps_sem >= 1.0)  # the times spread over steps: no resolution note
    assert not study.notes
    z = (study.steps - long.steps) / study.steps_sem
    assert np.all(np.abs(z) < N_SE), z
    np.testing.assert_allclose(study.tau_sem, study.steps_sem * study.k / (2 * study.height))


def test_a_standard_error_below_the_half_step_has_a_note():
    # 20,000 columns of 20 rows: every replica passes each gate on the same step
    agree = ks.gate_times([0.3, 0.6], height=20, columns=20_000, replicas=4, seed=1)
    np.testing.assert_array_equal(agree.steps_sem, [0.0, 0.0])
    assert len(agree.notes) == 1
    assert "the 4 replicas agree to the half-step, so the standard error is 0" in agree.notes[0]
    close = ks.gate_times(HEIGHTS, height=100, columns=500, replicas=8, seed=2)
    assert np.all(close.steps_sem < 1.0)
    assert np.all(close.steps_sem > 0.0)
    assert "is below the half-step resolution" in close.notes[-1]
    assert "d = 0.3, 0.5, 0.7" in close.notes[-1]


def test_a_note_of_some_replicas_names_them():
    timed = ks.gate_times([0.5], height=100, columns=16, replicas=8, seed=11)
    # a step limit inside the spread of the times: some replicas pass the gate, some do not
    limit = int(np.median(timed.replica_steps))
    cut = ks.gate_times(timed.spec, steps=limit)
    missing = np.flatnonzero(np.isnan(cut.replica_steps[:, 0]))
    assert 0 < missing.size < 8
    passed = np.isfinite(cut.replica_steps[:, 0])
    np.testing.assert_array_equal(cut.replica_steps[passed], timed.replica_steps[passed])
    assert np.isnan(cut.steps[0])
    assert np.isnan(cut.steps_sem[0])
    assert cut.stop == "completed"
    assert len(cut.notes) == 1
    assert "steps=" in cut.notes[0]
    assert cut.notes[0].endswith(f"(replicas {', '.join(map(str, missing))} of 8)")
    # a note every replica has is given once, as it is
    none = ks.gate_times(timed.spec, steps=50)
    assert none.notes == ks.gate_times(timed.spec, steps=50, replicas=1).notes


def test_to_xarray_carries_the_times_and_the_spec():
    study = ks.gate_times(HEIGHTS, height=40, columns=64, replicas=3, seed=9)
    ds = study.to_xarray()
    assert ds["time"].dims == ("replica", "gate")
    assert ds["mean"].dims == ds["sem"].dims == ("gate",)
    np.testing.assert_array_equal(ds["gate"], HEIGHTS)
    np.testing.assert_array_equal(ds["time"], study.replica_tau)
    np.testing.assert_array_equal(ds["steps"], study.replica_steps)
    np.testing.assert_array_equal(ds["sem_steps"], study.steps_sem)
    assert [int(s) for s in ds["seed"].values] == list(study.spec.replica_seeds())
    assert ds.attrs["spec_kind"] == "GateSpec"
    assert spec_from_attrs(ks.GateSpec, ds) == study.spec
    assert ks.gate_times(spec_from_attrs(ks.GateSpec, ds)) == study
    continuum = ks.gate_times(HEIGHTS, method="continuum", cells=100).to_xarray()
    assert continuum.sizes == {"replica": 1, "gate": 3}
    assert "seed" not in continuum.coords


def test_a_study_round_trips_through_netcdf(tmp_path):
    import xarray as xr

    study = ks.gate_times(HEIGHTS, height=40, columns=64, replicas=3, seed=9)
    path = tmp_path / "study.nc"
    study.to_xarray().to_netcdf(path)
    with xr.open_dataset(path) as back:
        assert spec_from_attrs(ks.GateSpec, back) == study.spec
        np.testing.assert_array_equal(back["time"], study.replica_tau)
        assert [int(s) for s in back["seed"].values] == list(study.spec.replica_seeds())


def test_plot_draws_error_bars_and_html_summarises():
    import matplotlib.pyplot as plt

    study = ks.gate_times(HEIGHTS, height=100, columns=16, replicas=4, seed=3)
    ax = study.plot()
    np.testing.assert_array_equal(ax.lines[0].get_xdata(), study.tau)
    assert len(ax.collections) == 1  # the horizontal error bars
    plt.close(ax.figure)
    ax = study.plot(n_se=0)
    assert not ax.collections
    plt.close(ax.figure)
    html = study._repr_html_()
    assert "<strong>GateResult</strong>" in html
    assert "replicas" in html
    assert "replicas=4" in repr(study)


def test_the_command_line_defaults_are_the_specs():
    # a default the command restated differently from GateSpec's would fail here
    args = parser().parse_args(["gates"])
    defaults = {f.name: f.default for f in dataclasses.fields(ks.GateSpec)}
    for name in cli_gates.SPEC_OPTIONS:
        assert getattr(args, name) == defaults[name], name
    # the command sets gates and species itself and keeps these at the spec's defaults
    own = {"gates", "species", *cli_gates.SPEC_OPTIONS}
    assert set(defaults) - own == {"seed_compat", "rtol", "finite_height"}


def test_the_command_runs_replicas(tmp_path, capsys):
    from kinsieve import cli

    argv = ["gates", "--gates", "0.3,0.5", "--height", "40", "--columns", "16"]
    argv += ["--seed", "3", "--replicas", "4", "--species", "large", "--no-progress"]
    assert cli.main([*argv, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "mean of 4 replicas" in out
    assert "± se" in out
    data = json.loads((tmp_path / "gates_simple_automaton.json").read_text(encoding="utf-8"))
    study = ks.gate_times([0.3, 0.5], height=40, columns=16, seed=3, replicas=4)
    assert data["results"][0]["tau_sem"] == study.tau_sem.tolist()
    assert data["results"][0]["replicas"] == 4
    assert cli.main(["gates", "--replicas", "0", "--no-progress"]) == 2


def test_an_unset_scheme_is_the_continuums_default_in_every_engine():
    from kinsieve.scenes import ContinuumTable

    assert ks.GateSpec([0.5]).scheme is None
    assert ks.SolveSpec().scheme is None
    assert ContinuumTable().scheme is None
    assert ks.GateSpec([0.5]).chosen_scheme() == ks.SolveSpec().chosen_scheme()
    study = ks.gate_times([0.5], method="continuum", cells=50)
    assert study.scheme == ks.continuum.default_scheme()
