"""Every automaton kernel the CPU supports gives the same runs; ``KINSIEVE_KERNEL`` forces one."""

from __future__ import annotations

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import _core

KERNELS = _core.available_kernels()


def test_scalar_is_always_available_and_auto_is_the_fastest(monkeypatch):
    assert KERNELS[-1] == "scalar"
    monkeypatch.setenv("KINSIEVE_KERNEL", "auto")
    assert ks.simulate(10, 100, steps=5, seed=1, progress=False).kernel == KERNELS[0]
    monkeypatch.delenv("KINSIEVE_KERNEL")
    assert ks.simulate(10, 100, steps=5, seed=1, progress=False).kernel == KERNELS[0]


# 1100 columns: 9 column words per parity class, not a multiple of the vector widths.
@pytest.mark.parametrize("profile", ["simple", "bagnold", "shear_band"])
def test_every_kernel_gives_the_same_run(monkeypatch, profile):
    runs = {}
    for name in KERNELS:
        monkeypatch.setenv("KINSIEVE_KERNEL", name)
        run = ks.simulate(
            30, 1100, profile=profile, steps=80, seed=3, keep_lattice=True, progress=False
        )
        assert run.kernel == name
        runs[name] = run
    scalar = runs["scalar"]
    for name, run in runs.items():
        np.testing.assert_array_equal(run.phi, scalar.phi, err_msg=name)
        np.testing.assert_array_equal(run.lattice, scalar.lattice, err_msg=name)
        assert run.steps_taken == scalar.steps_taken, name


def test_every_kernel_gives_the_same_gate_times(monkeypatch):
    results = {}
    for name in KERNELS:
        monkeypatch.setenv("KINSIEVE_KERNEL", name)
        results[name] = ks.gate_times(
            [0.3, 0.6], profile="bagnold", height=40, columns=1100, seed=2, progress=False
        )
        assert results[name].kernel == name
    for name, result in results.items():
        np.testing.assert_array_equal(result.steps, results["scalar"].steps, err_msg=name)


@pytest.mark.parametrize("name", ["neon", "AVX512", "scalar "])
def test_an_unknown_kernel_is_a_value_error(monkeypatch, name):
    monkeypatch.setenv("KINSIEVE_KERNEL", name)
    with pytest.raises(ValueError, match="KINSIEVE_KERNEL"):
        ks.simulate(10, 100, steps=5, seed=1, progress=False)


def test_a_kernel_this_cpu_lacks_is_a_value_error(monkeypatch):
    missing = [name for name in ("avx2", "avx512") if name not in KERNELS]
    if not missing:
        pytest.skip("this CPU runs every kernel")
    monkeypatch.setenv("KINSIEVE_KERNEL", missing[0])
    with pytest.raises(ValueError, match=f"KINSIEVE_KERNEL.*{missing[0]}"):
        ks.simulate(10, 100, steps=5, seed=1, progress=False)
