"""Printing a result shows a short summary (key parameters, array shapes), not its arrays."""

import numpy as np
import pytest

import kinsieve as ks


@pytest.fixture(scope="module")
def results():
    run = ks.simulate(100, 1000, phi0=0.3, profile="bagnold", seed=1, progress=False)
    sol = ks.continuum.solve(phi0=0.5, profile="bagnold", cells=100, tau=np.linspace(0, 1, 5))
    gates = ks.gate_times(
        [0.2, 0.5],
        species="large",
        profile="simple",
        height=20,
        columns=256,
        seed=1,
        progress=False,
    )
    comparison = ks.compare.compare(run, ks.compare.continuum_for(run))
    return {"Run": run, "Solution": sol, "GateResult": gates, "Comparison": comparison}


@pytest.mark.parametrize("name", ["Run", "Solution", "GateResult", "Comparison"])
def test_repr_is_a_short_summary(results, name):
    text = repr(results[name])
    assert text.startswith(f"{name}(")
    assert len(text) < 320, text
    assert "array([" not in text
    assert "\n" not in text


def test_repr_names_the_shapes_and_parameters(results):
    run = repr(results["Run"])
    assert "profile='bagnold'" in run
    assert "height=100" in run
    assert "seed=1" in run
    assert f"<float64 array {results['Run'].phi.shape}>" in run
    assert f"({results['Run'].tau.size} times)" in run
    assert "closure='mean_field'" in repr(results["Solution"])
    assert "species='large'" in repr(results["GateResult"])
    assert f"mean_l1={results['Comparison'].mean_l1:.6g}" in repr(results["Comparison"])
