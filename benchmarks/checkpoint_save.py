"""Time and peak memory of saving large states: an automaton's checkpoint, its pickles, and a
continuum solver's checkpoint.

Each case runs in a fresh child process whose peak resident size is reset once the state is
built, so the peak it reports is what the save added; it is given as a multiple of the state's
size (the lattice's bits, or the solver's arrays). Linux only (``/proc/self/clear_refs``).
Usage:  python benchmarks/checkpoint_save.py [--columns 5250000] [--cells 4000000]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import textwrap

from _machine import machine_line

CHILD = textwrap.dedent(
    """
    import pickle, sys, time
    import kinsieve as ks

    def status(field):
        with open("/proc/self/status") as lines:
            return int(next(l for l in lines if l.startswith(field)).split()[1]) * 1024

    kind, size, how, path = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
    if kind == "automaton":
        thing = ks.Automaton(height=1024, columns=size, init="layered", seed=1)
        state = 1024 * size // 8
    else:
        thing = ks.continuum.Solver(cells=size)
        state = 5 * 8 * size  # f, φ and the grid's centres, edges and weights
    with open("/proc/self/clear_refs", "w") as clear:
        clear.write("5")  # the peak resident size starts again from the present one
    before = status("VmRSS:")
    began = time.perf_counter()
    if how == "save":
        thing.save(path)
    elif how == "pickle.dumps":
        data = pickle.dumps(thing)
    else:
        with open(path, "wb") as handle:
            pickle.dump(thing, handle)
    elapsed = time.perf_counter() - began
    print(state, (status("VmHWM:") - before) / state, elapsed)
    """
)


def measure(kind: str, size: int, how: str, folder: str) -> tuple[int, float, float]:
    child = subprocess.run(
        [sys.executable, "-c", CHILD, kind, str(size), how, os.path.join(folder, "state.ksv")],
        capture_output=True,
        text=True,
        check=True,
    )
    state, ratio, seconds = child.stdout.split()
    return int(state), float(ratio), float(seconds)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--columns", type=int, default=5_250_000, help="automaton: 1024 rows")
    parser.add_argument("--cells", type=int, default=4_000_000, help="continuum cells")
    args = parser.parse_args()
    print(machine_line())
    print(f"{'state':<34} {'how':<12} {'MB':>6} {'peak added':>11} {'seconds':>8}")
    cases = [("automaton", args.columns, how) for how in ("save", "pickle.dump", "pickle.dumps")]
    cases.append(("continuum", args.cells, "save"))
    with tempfile.TemporaryDirectory() as folder:
        for kind, size, how in cases:
            state, ratio, seconds = measure(kind, size, how, folder)
            label = f"{kind} ({'1024 × ' if kind == 'automaton' else ''}{size:,})"
            print(f"{label:<34} {how:<12} {state / 1e6:6.0f} {ratio:10.2f}× {seconds:8.2f}")


if __name__ == "__main__":
    main()
