"""Regression tests of the API's robustness: each guards one defect that hostile input found."""

import re
import sys
import time

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import _core

SMALL = {"height": 10, "columns": 20, "steps": 2, "seed": 1}


def run(**changes):
    kwargs = {**SMALL, **changes}
    return ks.simulate(kwargs.pop("height"), kwargs.pop("columns"), **kwargs)


# --- gates on one bond -------------------------------------------------------------------


def test_gates_sharing_a_bond_each_get_their_own_time():
    together = ks.gate_times([0.5, 0.52], height=20, columns=1024, seed=3)
    alone = [ks.gate_times([d], height=20, columns=1024, seed=3).steps[0] for d in (0.5, 0.52)]
    np.testing.assert_array_equal(together.steps, alone)
    assert together.notes == ()


def test_many_gates_on_a_short_column_are_each_answered_like_alone():
    # 17 gates on 10 rows: several gates share each bond.
    gates = np.linspace(0.1, 0.9, 17)
    common = {"height": 10, "columns": 256, "seed": 5}
    together = ks.gate_times(gates, **common)
    alone = [ks.gate_times([d], **common).steps[0] for d in gates]
    np.testing.assert_array_equal(together.steps, alone)
    assert np.all(np.isfinite(together.steps) | ~together.reachable)


# --- threads -----------------------------------------------------------------------------


@pytest.mark.parametrize("threads", [_core.MAX_THREADS + 1, 10**6, 2**64])
def test_thread_counts_above_the_limit_are_refused(threads):
    with pytest.raises(ValueError, match=f"threads must be at most {_core.MAX_THREADS}"):
        run(threads=threads)
    with pytest.raises(ValueError, match="threads"):
        ks.gate_times([0.5], height=10, columns=20, threads=threads)


def _os_threads():
    with open("/proc/self/status") as status:
        return next(int(line.split()[1]) for line in status if line.startswith("Threads:"))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
def test_thread_pools_are_reused_across_calls_and_change_no_result():
    first = run(threads=6, steps=50)
    time.sleep(0.2)
    alive = _os_threads()
    # the pool of 6 workers outlives the call (a pool per call would be gone by now) ...
    assert alive >= 6 + 1
    again = [run(threads=6, steps=50) for _ in range(3)]
    # ... and later calls with the same count start no new threads
    assert _os_threads() == alive
    one = run(threads=1, steps=50)
    for r in [*again, one]:
        np.testing.assert_array_equal(r.phi, first.phi)


# --- flags ---------------------------------------------------------------------------------


@pytest.mark.parametrize("flag", ["seed_compat", "keep_lattice"])
@pytest.mark.parametrize("value", ["false", "True", 0, 1, None, 0.0, [True]])
def test_flags_accept_only_real_booleans(flag, value):
    with pytest.raises(TypeError, match=f"{flag} must be True or False"):
        run(**{flag: value})


def test_progress_accepts_only_a_boolean_or_none():
    with pytest.raises(TypeError, match="progress must be True or False"):
        run(progress="no")
    with pytest.raises(TypeError, match="seed_compat must be True or False"):
        ks.gate_times([0.5], height=10, columns=20, seed_compat="false")
    with pytest.raises(TypeError, match="progress"):
        ks.gate_times([0.5], height=10, columns=20, progress=1)
    with pytest.raises(TypeError, match="progress must be True or False"):
        ks.initial_lattice(10, 20, seed=1, progress="no")


def test_numpy_booleans_are_flags():
    r = run(seed_compat=np.True_, keep_lattice=np.bool_(True), progress=np.False_)
    assert r.seed_compat is True
    assert r.lattice is not None


# --- integers too big, tiny k ----------------------------------------------------------


@pytest.mark.parametrize(
    ("changes", "error", "name"),
    [
        ({"columns": 2**64}, ValueError, "columns"),
        ({"columns": 2**63}, MemoryError, "columns"),
        ({"height": 2**70}, ValueError, "height"),
        ({"steps": 2**64}, ValueError, "steps"),
        ({"steps": 2**63}, ValueError, "steps"),
        ({"record_every": 2**64}, ValueError, "record_every"),
        ({"threads": 2**64}, ValueError, "threads"),
    ],
)
def test_integers_too_big_name_the_parameter(changes, error, name):
    with pytest.raises(error, match=name):
        run(**changes)


@pytest.mark.parametrize("k", [5e-324, 1e-300])
def test_a_tiny_k_says_the_default_run_is_too_long(k):
    for call in (
        lambda: run(k=k, steps=None),
        lambda: ks.gate_times([0.5], k=k, height=10, columns=20),
    ):
        with pytest.raises(ValueError, match=r"k = .*steps.*raise k or pass steps="):
            call()


def test_gate_times_refuse_integers_too_big():
    with pytest.raises(ValueError, match="columns"):
        ks.gate_times([0.5], height=10, columns=2**64)
    with pytest.raises(ValueError, match="steps"):
        ks.gate_times([0.5], height=10, columns=20, steps=2**64)


# --- silent acceptances ------------------------------------------------------------------


@pytest.mark.parametrize(
    ("changes", "error", "message"),
    [
        ({"profile": np.array(["0.5"] * 9)}, TypeError, "profile must hold real numbers"),
        ({"profile": ["0.5"] * 9}, TypeError, "profile must hold real numbers"),
        ({"profile": np.full(9, 0.5, dtype=object)}, TypeError, "profile must hold real"),
        ({"profile": np.full(9, 0.5 + 0j)}, TypeError, "profile must hold real"),
        ({"profile": lambda z: z * 1j}, TypeError, "shape function's result must hold real"),
        ({"profile": lambda z: None}, TypeError, "shape function returned None"),
        ({"profile": lambda z: z[:3]}, ValueError, "one value per height"),
        ({"profile": lambda z: np.ones((2, z.size))}, ValueError, "one value per height"),
        ({"profile": lambda z: "1"}, TypeError, "shape function's result"),
        ({"profile": lambda z: [[1], [1, 2]]}, ValueError, "result is not an array"),
        ({"phi0": True}, TypeError, "phi0"),
        ({"k": np.True_}, TypeError, "k must"),
        ({"k": None}, TypeError, "k must"),
        ({"height": True}, TypeError, "height"),
        ({"columns": None}, TypeError, "columns"),
        ({"steps": 2.0}, TypeError, "steps"),
        ({"record_every": False}, TypeError, "record_every"),
    ],
)
def test_silently_accepted_values_are_refused(changes, error, message):
    with pytest.raises(error, match=re.escape(message) if "(" in message else message):
        run(**changes)


def test_a_constant_shape_function_is_still_accepted():
    r = run(profile=lambda z: 1.0)
    np.testing.assert_array_equal(r.probabilities, np.full(9, 0.5))


@pytest.mark.parametrize(
    ("gates", "error"),
    [("0.5", TypeError), (["0.5"], TypeError), ([None], TypeError), ([0.5, 1j], TypeError)],
)
def test_gates_must_be_numbers(gates, error):
    with pytest.raises(error, match="gates must hold real numbers"):
        ks.gate_times(gates, height=10, columns=20)


def test_continuum_refuses_string_output_times():
    with pytest.raises(TypeError, match="tau must hold real numbers"):
        ks.continuum.solve(cells=8, tau=["1"])
