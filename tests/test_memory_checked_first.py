"""Under an address-space limit, the memory a check reports is still there when the work
starts: the worker threads' allocator reservations are counted before the first check, not
found missing when the work hands back its result."""

import os
import re
import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="limits the address space through /proc"
)

CHILD = textwrap.dedent(
    """
    import os, resource
    import kinsieve as ks

    # On one CPU, the eight workers rayon starts for the first check cannot all have run
    # (and reserved their arenas) by the time it reads VmSize, unless the check waits for them.
    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})

    def vm_size():
        with open("/proc/self/status") as status:
            line = next(l for l in status if l.startswith("VmSize:"))
        return int(line.split()[1]) * 1024

    def reported_available():
        try:
            ks.initial_lattice(100, 2 * 10**7, seed=1)  # its lattice fits, not its bytes
        except MemoryError as err:
            return str(err)
        raise AssertionError("a 2 GB start was not refused")

    limit = vm_size() + (768 << 20)  # below a GiB, so messages show whole MiB
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    print(reported_available())
    ks.initial_lattice(100, 400_000, seed=1)  # large enough to run on every worker
    print(reported_available())
    """
)


def _mib(message: str) -> float:
    amount, unit = re.search(r"only ([\d.]+) (MiB|GiB) of memory is available", message).groups()
    return float(amount) * (1024 if unit == "GiB" else 1)


def test_memory_a_check_reports_is_not_taken_by_the_workers_starting():
    child = subprocess.run(
        [sys.executable, "-c", CHILD],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "RAYON_NUM_THREADS": "8", "RUST_BACKTRACE": "0"},
    )
    assert child.returncode == 0, child.stderr[-800:]
    before, after = child.stdout.strip().splitlines()
    # Each worker's first allocation reserves an allocator arena (64 MiB of address space
    # with glibc); counted only once the work ran, the workers took what the first check had
    # promised (64 to 512 MiB).
    assert _mib(before) - _mib(after) < 32, (before, after)


CONTINUUM_CHILD = textwrap.dedent(
    """
    import os, resource
    import kinsieve as ks

    # On one CPU, the eight workers rayon starts for the first check cannot all have run
    # (and reserved their arenas) by the time it reads VmSize, unless the check waits for them.
    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})

    def status(field):
        with open("/proc/self/status") as lines:
            return int(next(l for l in lines if l.startswith(field)).split()[1])

    limit = status("VmSize:") * 1024 + (768 << 20)
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    threads = status("Threads:")
    ks.continuum.Solver(cells=20_000).advance_to(1e-3)  # its state is checked (2.6 MB)
    print(status("Threads:") - threads)
    """
)


def test_a_continuum_check_starts_no_automaton_workers():
    # the arenas are counted for work on the automaton's thread pool only; the continuum
    # runs on the calling thread and must not pay for workers it never uses
    child = subprocess.run(
        [sys.executable, "-c", CONTINUUM_CHILD],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "RAYON_NUM_THREADS": "2", "RUST_BACKTRACE": "0"},
    )
    assert child.returncode == 0, child.stderr[-800:]
    assert child.stdout.strip() == "0"
