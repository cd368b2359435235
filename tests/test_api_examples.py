"""The 1.0 API as its design states it, run as written: one spec per engine, every result
re-made from its spec, every result labelled in xarray, and any spec a sweep's base."""

from __future__ import annotations

import pytest

import kinsieve as ks


@pytest.mark.slow
def test_the_engines_examples_work_as_written():
    run = ks.simulate(ks.RunSpec(height=200, columns=4096, profile="bagnold", seed=1))
    sol = ks.continuum.solve(ks.SolveSpec(profile="bagnold", cells=800, closure="automaton"))
    gate = ks.gate_times(ks.GateSpec(gates=[0.3, 0.6], height=100, replicas=8, seed=2))
    assert ks.simulate(run.spec) == run
    assert ks.continuum.solve(sol.spec) == sol
    assert ks.gate_times(gate.spec) == gate
    for result in (run, sol, gate):
        dataset = result.to_xarray()
        assert dataset.attrs["spec_kind"] == type(result.spec).__name__
    swept = ks.sweep({"k": [0.25, 0.5]}, base=ks.SolveSpec(profile="bagnold", cells=100))
    assert swept["phi"].sizes["k"] == 2


def test_keyword_and_spec_calls_are_the_same_call_in_every_engine():
    run = ks.simulate(height=20, columns=64, steps=30, seed=3)
    assert ks.simulate(ks.RunSpec(20, 64, steps=30, seed=3)) == run
    assert ks.simulate(20, 64, steps=30, seed=3) == run
    assert ks.Automaton(20, 64, seed=3).advance(30).phi.tobytes() == run.phi.tobytes()
    sol = ks.continuum.solve(phi0=0.3, profile="bagnold", cells=50)
    assert ks.continuum.solve(ks.SolveSpec(0.3, "bagnold", cells=50)) == sol
    gate = ks.gate_times(gates=[0.5], height=20, columns=64, seed=4)
    assert ks.gate_times(ks.GateSpec([0.5], height=20, columns=64, seed=4)) == gate
