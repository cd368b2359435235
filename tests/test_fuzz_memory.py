"""Fuzz under an address-space limit: continuum grids, gate sets and checkpoint loads of drawn
sizes give a result or a MemoryError/ValueError, never an abort.

One child process sets ``RLIMIT_AS`` to what it uses plus a margin and runs every drawn case
in turn, printing one line per case; an allocation that escaped the memory guard kills the
child, and the test names the case it was on. Sizes are drawn log-uniformly across the limit
(far below it to far above), from a fixed seed, so a run is reproducible.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import kinsieve as ks

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="limits the address space through /proc"
)

#: Address space the child may add to what it uses once everything is imported: a grid or
#: gate set of this size is large, and the largest checkpoints here are larger than their
#: margin.
MARGIN = 512 << 20
CHECKPOINT_MARGIN = 64 << 20
CASES_PER_KIND = 12

CHILD = textwrap.dedent(
    """
    import json, resource, sys
    import numpy as np
    import kinsieve as ks

    def vm_size():
        with open("/proc/self/status") as status:
            line = next(l for l in status if l.startswith("VmSize:"))
        return int(line.split()[1]) * 1024

    cases = json.loads(sys.stdin.read())
    ks.simulate(ks.RunSpec(height=8, columns=64, steps=2, seed=1))  # the pools, before the limit
    limit = vm_size() + int(sys.argv[1])
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    for case in cases:
        print("case", case, flush=True)
        try:
            eval(case)
        except MemoryError as err:
            assert str(err), "MemoryError without a message"
            print("MemoryError", flush=True)
        except ValueError as err:
            assert str(err), "ValueError without a message"
            print("ValueError", flush=True)
        else:
            print("ran", flush=True)
    print("done")
    """
)


def log_uniform(rng: np.random.Generator, low: float, high: float) -> int:
    return int(np.exp(rng.uniform(np.log(low), np.log(high))))


def continuum_cases(rng: np.random.Generator) -> list[str]:
    cases = []
    for _ in range(CASES_PER_KIND):
        cells = log_uniform(rng, 1e3, 1e12)
        form = rng.integers(4)
        # a tiny τ: the grid is built and stepped once or twice, whatever its size
        cases.append(
            [
                f"ks.continuum.Solver(cells={cells})",
                f"ks.continuum.solve(cells={cells}, tau=[0.0, 1e-9])",
                f"ks.continuum.solve(cells={cells}, tau=[0.0, 1e-9], fractions=(0.3, 0.3, 0.4))",
                f"ks.continuum.solve(cells={cells}, tau=np.linspace(0, 1e-9, 50))",
            ][form]
        )
    return cases


def gate_cases(rng: np.random.Generator) -> list[str]:
    cases = []
    for _ in range(CASES_PER_KIND):
        gates = log_uniform(rng, 1, 1e9)
        columns = log_uniform(rng, 64, 1e8)
        cases.append(
            f"ks.gate_times(np.linspace(0, 1, {gates}), height=50, columns={columns}, "
            "steps=20, seed=1, threads=1)"
        )
    return cases


def checkpoint_cases(rng: np.random.Generator, tmp_path) -> list[str]:
    """Loads of checkpoints larger and smaller than the margin, whole and damaged."""
    files = []
    for height, columns in [(64, 1 << 16), (256, 1 << 18), (512, 1 << 20)]:
        path = tmp_path / f"automaton-{height}x{columns}.kscp"
        ks.Automaton(ks.RunSpec(height=height, columns=columns, init="layered", seed=1)).save(path)
        files.append(("ks.Automaton.load", path))
    for cells in [10**4, 10**6, 4 * 10**6]:
        path = tmp_path / f"continuum-{cells}.kscp"
        ks.continuum.Solver(cells=cells).save(path)
        files.append(("ks.continuum.Solver.load", path))
    cases = [f"{load}({str(path)!r})" for load, path in files]
    for _ in range(CASES_PER_KIND):
        load, path = files[rng.integers(len(files))]
        data = bytearray(path.read_bytes())
        damaged = tmp_path / f"damaged-{len(cases)}.kscp"
        if rng.integers(2):
            data = data[: rng.integers(len(data))]
        else:
            data[rng.integers(len(data))] ^= 1 << int(rng.integers(8))
        damaged.write_bytes(bytes(data))
        cases.append(f"{load}({str(damaged)!r})")
    return cases


def run_cases(cases: list[str], margin: int = MARGIN) -> list[str]:
    child = subprocess.run(
        [sys.executable, "-c", CHILD, str(margin)],
        input=json.dumps(cases),
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "RUST_BACKTRACE": "0"},
    )
    lines = child.stdout.splitlines()
    last = next((line for line in reversed(lines) if line.startswith("case ")), "before any")
    assert child.returncode == 0, f"aborted ({child.returncode}) on {last}: {child.stderr[-800:]}"
    assert lines[-1] == "done", lines[-3:]
    return [line for line in lines if not line.startswith(("case ", "done"))]


@pytest.mark.slow
def test_continuum_grids_of_any_size_never_abort_under_a_memory_limit():
    outcomes = run_cases(continuum_cases(np.random.default_rng(1)))
    # the draws reach both sides of the limit
    assert {"ran", "MemoryError"} <= set(outcomes), outcomes


@pytest.mark.slow
def test_gate_sets_of_any_size_never_abort_under_a_memory_limit():
    outcomes = run_cases(gate_cases(np.random.default_rng(2)))
    assert {"ran", "MemoryError"} <= set(outcomes), outcomes


@pytest.mark.slow
def test_checkpoint_loads_never_abort_under_a_memory_limit(tmp_path):
    outcomes = run_cases(checkpoint_cases(np.random.default_rng(3), tmp_path), CHECKPOINT_MARGIN)
    assert {"ran", "MemoryError", "ValueError"} <= set(outcomes), outcomes
