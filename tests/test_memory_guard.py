"""Huge inputs under an address-space limit: a MemoryError naming what to reduce, never an abort.

Each case runs in a child process whose address space is limited (``RLIMIT_AS``) to what it
already uses plus 1 GiB, so that an allocation the guard let through would abort the child
instead of succeeding on a large machine.
"""

import os
import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="limits the address space through /proc"
)

CHILD = textwrap.dedent(
    """
    import resource, sys
    import numpy as np
    import kinsieve as ks

    def vm_size():
        with open("/proc/self/status") as status:
            line = next(l for l in status if l.startswith("VmSize:"))
        return int(line.split()[1]) * 1024

    limit = vm_size() + (1 << 30)
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    try:
        eval(sys.argv[1])
    except MemoryError as err:
        print("MemoryError:", err)
    else:
        print("ran")
    """
)


def run_limited(call: str) -> str:
    """Run ``call`` in a child under the limit; return its one line of output."""
    child = subprocess.run(
        [sys.executable, "-c", CHILD, call],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "RUST_BACKTRACE": "0"},
    )
    assert child.returncode == 0, f"{call} aborted ({child.returncode}): {child.stderr[-500:]}"
    return child.stdout.strip()


@pytest.mark.parametrize(
    ("call", "reduce"),
    [
        ("ks.simulate(2, 400_000_000, steps=2, seed=1)", "columns"),
        ("ks.simulate(1000, 64, steps=1_000_000, seed=1)", "record_every"),
        ("ks.initial_lattice(2, 400_000_000, init='layered', seed=1)", "columns"),
        ("ks.simulate(200, 8_000_000, steps=2, init='layered', keep_lattice=True)", "columns"),
        ("ks.continuum.solve(cells=100_000, tau=np.linspace(0, 1, 3000))", "len(tau) or cells"),
        ("ks.continuum.Solver(cells=10**8)", "cells"),
        ("ks.continuum.Solver(cells=2**62)", "cells"),
        ("ks.continuum.solve(cells=10**8)", "cells"),
        ("ks.continuum.solve(cells=10**8, height=100, closure='automaton')", "cells"),
        ("ks.continuum.solve(cells=10**8, fractions=(0.3, 0.3, 0.4))", "cells"),
        ("ks.profiles.shape_values('bagnold', np.zeros(100_000_000))", "the number of heights"),
        (
            "ks.gate_times(np.linspace(0, 1, 10**7), height=100, columns=64, steps=100)",
            "the number of gates",
        ),
    ],
)
def test_huge_requests_under_a_memory_limit_are_memory_errors_naming_what_to_reduce(call, reduce):
    out = run_limited(call)
    assert out.startswith("MemoryError:"), out
    assert "memory is available" in out, out
    assert out.endswith(f"reduce {reduce}"), out


def test_many_gates_need_no_more_memory_than_their_bonds():
    # 100 000 gates on 100 rows sit on at most 99 bonds, so the flux of a chunk of 256 steps
    # is 200 kB per worker, not 200 MB.
    call = "ks.gate_times(np.linspace(0, 1, 100_000), height=100, columns=1000, steps=600)"
    assert run_limited(call) == "ran"


def test_a_large_balanced_start_runs_or_is_refused_but_never_aborts():
    out = run_limited("ks.simulate(2, 20_000_000, steps=2, seed=1)")
    assert out == "ran" or out.startswith("MemoryError:"), out
