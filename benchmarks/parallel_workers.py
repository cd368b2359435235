"""Independent runs side by side: the gain of a pool of workers over the same runs in turn.

Each worker runs one-thread runs (``threads=1``), as a sweep's tasks do. A thread pool gains
only if every run holds its own worker thread and releases the GIL for its whole compute; a
process pool (forked, so it also shows that forked workers run) is the peer measured in the
same run. Usage:  python benchmarks/parallel_workers.py [--workers 2] [--repeats 3]
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import multiprocessing
import statistics
import time
from collections.abc import Callable

from _machine import machine_line

import kinsieve as ks

#: One task: a sweep-sized Bagnold run, about a quarter of a second on one core.
SPEC = ks.RunSpec(height=200, columns=8192, steps=1500, record_every=1500, profile="bagnold")


def task(seed: int) -> float:
    """One run of the spec; its mean φ, so that the result crosses the process boundary."""
    return float(ks.simulate(dataclasses.replace(SPEC, seed=seed), threads=1).phi.mean())


def median_seconds(repeats: int, work: Callable[[], object]) -> float:
    times = []
    for _ in range(repeats):
        began = time.perf_counter()
        work()
        times.append(time.perf_counter() - began)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    if ks.BUILD_PROFILE != "release":
        raise SystemExit("refusing to time a debug build; install with pip install .")
    seeds = list(range(2 * args.workers))
    print(f"kinsieve {ks.__version__}, {machine_line()}")
    print(f"{len(seeds)} runs of {SPEC.height} × {SPEC.columns} × {SPEC.steps} steps, threads=1")
    task(0)  # warm-up: the first pool and the caches
    in_turn = median_seconds(args.repeats, lambda: [task(s) for s in seeds])
    with concurrent.futures.ThreadPoolExecutor(args.workers) as pool:
        threads = median_seconds(args.repeats, lambda: list(pool.map(task, seeds)))
    fork = multiprocessing.get_context("fork")
    with concurrent.futures.ProcessPoolExecutor(args.workers, mp_context=fork) as pool:
        list(pool.map(task, seeds))  # start the workers
        processes = median_seconds(args.repeats, lambda: list(pool.map(task, seeds)))
    print(f"{'executor':<24} {'seconds':>8} {'gain':>6}")
    for name, seconds in [
        ("in turn", in_turn),
        (f"thread pool of {args.workers}", threads),
        (f"process pool of {args.workers}", processes),
    ]:
        print(f"{name:<24} {seconds:8.3f} {in_turn / seconds:6.2f}×")


if __name__ == "__main__":
    main()
