"""Whole-run speed of kinsieve's automaton against the plain numpy implementation of the rule.

Both run in this process on the same lattice and profile, in turns (the ratio is the median of
the turns'); the ratio is what to compare across machines. The core's count of random words per
candidate word follows. A second table times the balanced initialiser and whole runs that
include it, the cost a user sees for a large lattice; with ``--peer DIR`` (a directory holding
another build's ``kinsieve`` package, e.g. a release unpacked beside this one) each is timed
with that build too, its runs alternating with ours, and the ratio printed.
Usage:  python benchmarks/automaton_vs_numpy.py [--repeats 3] [--peer DIR]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

from _machine import machine_line

import kinsieve as ks
from kinsieve.bench import timed_in_turns
from kinsieve.bench.baselines import numpy_automaton
from kinsieve.profiles import bond_probabilities

CASES = [("simple", 200, 8192, 600), ("bagnold", 200, 8192, 600)]

# Turns of ours and the numpy automaton per case; the table gives the median of each side and
# of the turns' ratios.
NUMPY_TURNS = 3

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
    parser.add_argument(
        "--peer",
        metavar="DIR",
        help="a directory holding another build's kinsieve package, timed beside this one",
    )
    args = parser.parse_args()
    if args.peer and not os.path.isdir(os.path.join(args.peer, "kinsieve")):
        raise SystemExit(f"--peer {args.peer}: no kinsieve package in that directory")
    if ks.BUILD_PROFILE != "release":
        raise SystemExit("refusing to time a debug build; install with pip install .")
    print(f"kinsieve {ks.__version__}, {machine_line()}, median of {args.repeats}")
    print(
        "| profile | height × columns × steps | kernel | kinsieve s | updates/s | numpy s | ratio |"
    )
    print("|---|---|---|---|---|---|---|")
    counts = []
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

        # Turns of a short warm spell of ours (median of `repeats`) and one numpy run: a slow
        # spell of the shared machine then falls on both sides of a turn's ratio.
        turns = [
            (best_of(args.repeats, ours), best_of(1, numpy_peer, warm_up=False))
            for _ in range(NUMPY_TURNS)
        ]
        t_ours, t_numpy = (statistics.median(side) for side in zip(*turns, strict=True))
        ratio = statistics.median(theirs / mine for mine, theirs in turns)
        kernel = ours().kernel
        updates = height * columns * steps
        print(
            f"| {profile} | {height} × {columns} × {steps} | {kernel} | {t_ours:.3f} | "
            f"{updates / t_ours:.2e} | {t_numpy:.2f} | {ratio:.0f}× |"
        )
        counts.append(draws_per_candidate(profile, height, columns, steps, start))
    print()
    print("\n".join(counts))
    whole_runs(args.repeats, args.peer)


def draws_per_candidate(profile: str, height: int, columns: int, steps: int, start: object) -> str:
    """The core's count of random words per candidate word over one case, from its start."""
    automaton = ks.Automaton(height, columns, profile=profile, k=0.5, init=start, seed=2)
    words = automaton.random_words_per_candidate_word(steps)
    return f"random words per candidate word, {profile} {height} × {columns} × {steps}: {words:.2f}"


# The whole-run commands, timed in this process and, with --peer, in a process of the peer.
INIT_CALL = "ks.initial_lattice({height}, {columns}, phi0=0.5, seed=1)"
WHOLE_CALL = (
    "ks.simulate({height}, {columns}, phi0=0.5, profile={profile!r}, steps={steps}, progress=False)"
)


class PeerProcess:
    """A process importing the kinsieve of another build (``peer``, a directory) that runs
    ``call`` each time :meth:`run` asks, so that its runs can take turns with ours: on a shared
    machine the load then falls on both builds alike, and the ratio of the medians holds even
    when the medians themselves drift."""

    CODE = (
        "import sys\n"
        "import kinsieve as ks\n"
        "call = sys.stdin.readline()\n"
        "for _ in sys.stdin:\n"
        "    exec(call)\n"
        "    print('done', flush=True)\n"
    )

    def __init__(self, peer: str, call: str) -> None:
        env = {**os.environ, "PYTHONPATH": peer}
        self._process = subprocess.Popen(
            [sys.executable, "-c", self.CODE],
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        self._send(call)

    def _send(self, line: str) -> None:
        assert self._process.stdin is not None
        self._process.stdin.write(line + "\n")
        self._process.stdin.flush()

    def run(self) -> None:
        """One run of the call in the peer, returning when it is done."""
        self._send("run")
        assert self._process.stdout is not None
        if self._process.stdout.readline() != "done\n":
            raise SystemExit(f"the peer build stopped (exit code {self._process.wait()})")

    def close(self) -> None:
        assert self._process.stdin is not None
        self._process.stdin.close()
        self._process.wait()


def whole_runs(repeats: int, peer: str | None) -> None:
    """The balanced initialiser alone, and whole runs from a seed (initialiser included), on
    the large lattice; each beside the peer build when there is one."""
    height, columns, steps = WHOLE_RUN
    cells = height * columns
    calls = [
        (
            "balanced initialiser",
            INIT_CALL.format(height=height, columns=columns),
            lambda: ks.initial_lattice(height, columns, phi0=0.5, seed=1),
        )
    ]
    for profile in ("simple", "bagnold"):
        call = WHOLE_CALL.format(height=height, columns=columns, profile=profile, steps=steps)
        calls.append(
            (
                f"`{call}`",
                call,
                lambda profile=profile: ks.simulate(
                    height, columns, phi0=0.5, profile=profile, steps=steps, progress=False
                ),
            )
        )
    print()
    print(f"{height} × {columns}, {steps} steps, kernel {ks.simulate(20, 64, steps=1).kernel}")
    header = "| command | seconds | cells/s or initialiser share |"
    print(header + (" peer s | speed-up |" if peer else ""))
    print("|---|---|---|" + ("---|---|" if peer else ""))
    t_init = None
    for name, call, run in calls:
        if peer:
            # one untimed run of each first, as best_of warms up; the peer's time is taken
            # here, around its answer (the pipe adds microseconds to a run of a second)
            process = PeerProcess(peer, call)
            run()
            process.run()
            both = timed_in_turns(repeats, {"ours": run, "peer": process.run})
            process.close()
            seconds, theirs = both["ours"][0], both["peer"][0]
        else:
            seconds = best_of(repeats, run)
        if t_init is None:
            t_init, share = seconds, f"{cells / seconds:.2e} cells/s"
        else:
            share = f"{t_init / seconds:.0%} initialiser"
        row = f"| {name} | {seconds:.3f} | {share} |"
        if peer:
            row += f" {theirs:.3f} | {theirs / seconds:.2f}× |"
        print(row)


if __name__ == "__main__":
    main()
