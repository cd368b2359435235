"""Runs in worker processes and threads return, and give what they give in the parent.

A process forked after a run inherits the parent's worker pools without their threads; each
forked case runs in a child interpreter with a time limit, so a deadlock fails the test
instead of hanging the suite.
"""

from __future__ import annotations

import concurrent.futures
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import kinsieve as ks

SPEC = ks.RunSpec(height=10, columns=64, steps=40, seed=1)
#: Large enough that the balanced initialiser and the kernel take their parallel paths.
WIDE = ks.RunSpec(height=64, columns=1 << 14, steps=40, seed=2, profile="bagnold")

#: Each call, run once in the parent and then again in a worker of the start method given.
CALLS = {
    "simulate": "ks.simulate(SPEC, threads=1)",
    "simulate_all_cores": "ks.simulate(WIDE)",
    "advance": "advanced(ks.Automaton(WIDE, threads=2))",
    "gate_times": "ks.gate_times([0.3, 0.6], height=20, columns=256, seed=3, threads=1).steps",
    "initial_lattice": "ks.initial_lattice(64, 1 << 14, phi0=0.4, seed=4)",
    "mixture_start": "ks.initial_lattice(32, 1 << 13, fractions=(0.3, 0.3, 0.4), seed=5)",
}

CHILD = textwrap.dedent(
    """
    import concurrent.futures, multiprocessing, sys
    import numpy as np
    import kinsieve as ks

    SPEC = ks.RunSpec(height=10, columns=64, steps=40, seed=1)
    WIDE = ks.RunSpec(height=64, columns=1 << 14, steps=40, seed=2, profile="bagnold")

    def advanced(automaton):
        return automaton.advance(40, record_every=40).phi

    def call(expression):
        return eval(expression)

    def same(a, b):
        if isinstance(a, np.ndarray):
            return np.array_equal(a, b)
        return a == b

    if __name__ == "__main__":
        method, expression = sys.argv[1], sys.argv[2]
        here = call(expression)
        context = multiprocessing.get_context(method)
        with concurrent.futures.ProcessPoolExecutor(1, mp_context=context) as pool:
            there = pool.submit(call, expression).result()
        print("same" if same(here, there) else "different")
    """
)


def run_in_child(method: str, expression: str, tmp_path) -> str:
    """The child's verdict on ``expression`` run in the parent and in a ``method`` worker."""
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    try:
        child = subprocess.run(
            [sys.executable, str(script), method, expression],
            capture_output=True,
            text=True,
            timeout=120,
            env={**os.environ, "RUST_BACKTRACE": "0"},
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"{expression} in a {method} worker did not return")
    assert child.returncode == 0, child.stderr[-2000:]
    return child.stdout.strip()


@pytest.mark.skipif(sys.platform != "linux", reason="fork is the default start method on Linux")
@pytest.mark.parametrize("call", list(CALLS))
def test_a_forked_worker_returns_after_a_run_in_the_parent(call, tmp_path):
    assert run_in_child("fork", CALLS[call], tmp_path) == "same"


@pytest.mark.parametrize("call", ["simulate", "advance", "mixture_start"])
def test_a_spawned_worker_returns_the_parents_result(call, tmp_path):
    assert run_in_child("spawn", CALLS[call], tmp_path) == "same"


def test_runs_in_a_thread_pool_return_the_serial_results():
    specs = [ks.RunSpec(height=32, columns=4096, steps=200, seed=s) for s in range(4)]
    serial = [ks.simulate(spec, threads=1) for spec in specs]
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        threaded = list(pool.map(lambda spec: ks.simulate(spec, threads=1), specs))
    assert threaded == serial
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        starts = list(pool.map(lambda s: ks.initial_lattice(64, 1 << 14, seed=s), range(2)))
    for seed, start in enumerate(starts):
        np.testing.assert_array_equal(start, ks.initial_lattice(64, 1 << 14, seed=seed))
