"""Whole-run speed of kinsieve's automaton against the plain numpy implementation of the rule.

Both run in this process on the same lattice and profile; the ratio is what to compare across
machines. A second table times the balanced initialiser and whole runs that include it, the
cost a user sees for a large lattice. Usage:  python benchmarks/automaton_vs_numpy.py
[--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import time

from _machine import machine_line

import kinsieve as ks
from kinsieve.bench.baselines import numpy_automaton
from kinsieve.profiles import bond_probabilities

CASES = [("simple", 200, 8192, 600), ("bagnold", 200, 8192, 600)]

# The large lattice of the whole-run table: height, columns, steps.
WHOLE_RUN = (200, 262144, 600)


def best_of(repeats: int, run, *, warm_up: bool = True) -> float:
    """Median wall time of ``repeats`` calls, after one untimed call when ``warm_up`` (it
    builds the thread pool and warms the caches, as the kernel benchmark's warm-up does)."""
    if warm_up:
        run()
    times = []
    for _ in range(repeats):
        began = time.perf_counter()
        run()
        times.append(time.perf_counter() - began)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    if ks.BUILD_PROFILE != "release":
        raise SystemExit("refusing to time a debug build; install with pip install .")
    print(f"kinsieve {ks.__version__}, {machine_line()}, median of {args.repeats}")
    print(
        "| profile | height × columns × steps | kernel | kinsieve s | updates/s | numpy s | ratio |"
    )
    print("|---|---|---|---|---|---|---|")
    for profile, height, columns, steps in CASES:
        start = ks.initial_lattice(height, columns, phi0=0.5, seed=1)
        p = bond_probabilities(profile, 0.5, height, False)

        def ours(profile=profile, height=height, columns=columns, steps=steps, start=start):
            return ks.simulate(
                height,
                columns,
                profile=profile,
                k=0.5,
                steps=steps,
                init=start,
                seed=2,
                record_every=steps,
                progress=False,
            )

        def numpy_peer(start=start, p=p, steps=steps):
            numpy_automaton(start, p, steps, seed=2, record_every=steps)

        t_ours = best_of(args.repeats, ours)
        kernel = ours().kernel
        t_numpy = best_of(1, numpy_peer, warm_up=False)
        updates = height * columns * steps
        print(
            f"| {profile} | {height} × {columns} × {steps} | {kernel} | {t_ours:.3f} | "
            f"{updates / t_ours:.2e} | {t_numpy:.2f} | {t_numpy / t_ours:.0f}× |"
        )
    whole_runs(args.repeats)


def whole_runs(repeats: int) -> None:
    """The balanced initialiser alone, and whole runs from a seed (initialiser included), on
    the large lattice."""
    height, columns, steps = WHOLE_RUN
    cells = height * columns
    t_init = best_of(repeats, lambda: ks.initial_lattice(height, columns, phi0=0.5, seed=1))
    print()
    print(
        f"balanced initialiser, {height} × {columns}: {t_init:.3f} s, {cells / t_init:.2e} cells/s"
    )
    print("| whole run | kernel | seconds | of which initialiser |")
    print("|---|---|---|---|")
    for profile in ("simple", "bagnold"):

        def whole(profile=profile):
            return ks.simulate(
                height, columns, phi0=0.5, profile=profile, steps=steps, progress=False
            )

        t_whole = best_of(repeats, whole, warm_up=False)
        print(
            f"| `ks.simulate({height}, {columns}, phi0=0.5, profile={profile!r}, "
            f"steps={steps})` | {whole().kernel} | {t_whole:.3f} | {t_init / t_whole:.0%} |"
        )


if __name__ == "__main__":
    main()
