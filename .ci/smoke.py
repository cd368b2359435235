"""Smoke test of an installed kinsieve wheel: run from outside the source tree."""

import pathlib

import numpy as np

import kinsieve as ks

location = pathlib.Path(ks.__file__).resolve()
assert "site-packages" in location.parts, f"kinsieve imported from {location}, not the wheel"
assert ks.BUILD_PROFILE == "release", ks.BUILD_PROFILE

run = ks.simulate(20, 128, phi0=0.3, profile="bagnold", k=0.5, steps=40, seed=1, progress=False)
assert run.phi.shape == (run.steps.size, 20), run.phi.shape
assert np.all((run.phi >= 0) & (run.phi <= 1))
assert np.allclose(run.phi.mean(axis=1), run.phi0_realised)  # particles are conserved

sol = ks.continuum.solve(phi0=0.5, profile="simple", cells=50, tau=np.array([0.0, 0.5]))
assert abs(sol.mass[-1] - sol.mass[0]) < 1e-12

gates = ks.gate_times([0.5], species="large", height=10, columns=64, seed=1, progress=False)
assert np.isfinite(gates.tau).all(), gates
print("kinsieve", ks.__version__, "wheel smoke test passed:", run)
