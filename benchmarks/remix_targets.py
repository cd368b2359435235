"""The targets of the remixing continuum (``closure="automaton", remix=q, height=N``) against
automaton ensembles with fixed seeds, in one table.

Scene: binary, φ0 = 0.3, simple shear, k = 0.1, 16384 columns (8 replicas of 2048 with their
own seeds), N = 100 and 400, q = 0.2, 0.5 and 0.8, compared at τ = 0.5 on the automaton's row
pairs. For each continuum ("automaton": the exact current with the rule's own diffusion and
its shocks averaged over their wandering from the balanced start's noise,
:mod:`kinsieve.continuum.finite_depth.remixing`; "no wander": the same from a deterministic
start of φ0 in every cell, without that wandering; "mean_field": D = q/(kN)) the table gives

- L1 at τ = 0.5, unshifted (targets for the exact current: ≤ 0.006 at N = 100, ≤ 0.004 at
  N = 400);
- the continuum τ that best matches the automaton at τ = 0.5 (target: within 3% of 0.5), and
  the L1 there; "flat" where L1 varies by less than the noise from τ = 0.5 on (the column
  is steady by then and no best τ is defined);
- the sampling noise of the automaton mean: ∫ √(2/π) σ(ζ) dζ, σ the standard error of the
  mean row-pair profile from the spread of the 8 replicas (the L1 a perfect continuum would
  show on average).

    python benchmarks/remix_targets.py [--threads 2] [--skip-400]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _machine import machine_line

import kinsieve as ks
from kinsieve import compare

TAU = 0.5
K = 0.1
PHI0 = 0.3
REPLICAS = 8
COLUMNS = 16384
#: The continuum times searched for the best match, around τ = 0.5.
SEARCH = np.round(np.arange(0.30, 1.70 + 1e-9, 0.0025), 6)


def automaton_pairs(
    height: int, remix: float, threads: int
) -> tuple[np.ndarray, np.ndarray, float]:
    """The automaton's mean row-pair profile at τ = 0.5, its standard error (from the
    replicas) and the realised φ0."""
    steps = ks.automaton.steps_for_length(TAU, K, height)
    profiles, phi0s = [], []
    for replica in range(REPLICAS):
        run = ks.simulate(
            height,
            COLUMNS // REPLICAS,
            phi0=PHI0,
            profile="simple",
            k=K,
            remix=remix,
            steps=steps,
            record_every=steps,
            seed=1000 * height + 10 * replica + round(100 * remix),
            threads=threads,
        )
        profiles.append(compare.pair_rows(np.asarray(run.phi)[-1:])[0])
        phi0s.append(run.phi0_realised)
    stack = np.array(profiles)
    return stack.mean(axis=0), stack.std(axis=0, ddof=1) / np.sqrt(REPLICAS), float(np.mean(phi0s))


def best_tau(l1: np.ndarray) -> float:
    """The minimum of L1 over :data:`SEARCH`, refined by the parabola through its neighbours."""
    i = int(np.argmin(l1))
    if i == 0 or i == len(l1) - 1:
        return float(SEARCH[i])
    a, b, c = l1[i - 1], l1[i], l1[i + 1]
    curvature = a - 2.0 * b + c
    shift = 0.5 * (a - c) / curvature if curvature > 0.0 else 0.0
    return float(SEARCH[i] + shift * (SEARCH[1] - SEARCH[0]))


#: The continua compared: (label, closure, whether the start is the balanced (random) one).
#: The exact current from a deterministic start of φ0 in every cell is the same continuum
#: without the shocks' wandering from the start's noise.
VARIANTS = (
    ("automaton", "automaton", True),
    ("no wander", "automaton", False),
    ("mean_field", "mean_field", True),
)


def continuum_row(
    closure: str, balanced: bool, height: int, remix: float, auto: np.ndarray, phi0: float
) -> dict[str, float]:
    """L1 at τ = 0.5, the best-matching τ and the L1 there, and the reported D."""
    times = np.union1d(SEARCH, [TAU])
    cells = 4 * height
    sol = ks.continuum.solve(
        phi0=phi0,
        k=K,
        cells=cells,
        closure=closure,
        init="balanced" if balanced else np.full(cells, phi0),
        remix=remix,
        height=height,
        tau=times,
    )
    pairs = compare.onto_pairs(sol, height)
    l1 = compare.l1_distance(pairs, auto[None, :])
    at = float(l1[int(np.searchsorted(times, TAU))])
    in_search = np.isin(times, SEARCH)
    found = best_tau(l1[in_search])
    later = l1[in_search][SEARCH >= TAU]
    return {
        "l1": at,
        "best_tau": found,
        "l1_best": float(l1[in_search].min()),
        "rise": float(later.max() - later.min()),
        "D": sol.diffusion,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--skip-400", action="store_true", help="only N = 100")
    args = parser.parse_args()
    heights = (100,) if args.skip_400 else (100, 400)
    print(machine_line())
    print(
        f"binary, phi0 = {PHI0}, simple shear, k = {K}, {COLUMNS} columns "
        f"({REPLICAS} replicas), tau = {TAU}, row pairs"
    )
    header = (
        f"{'N':>4} {'q':>4} {'continuum':>10} {'D(1/2)':>9} {'L1 @0.5':>8} {'target':>7} "
        f"{'best tau':>8} {'dev %':>6} {'3%':>6} {'L1 best':>8} {'noise':>7} {'secs':>5}"
    )
    print(header)
    for height in heights:
        target = 0.006 if height == 100 else 0.004
        for remix in (0.2, 0.5, 0.8):
            began = time.perf_counter()
            auto, error, phi0 = automaton_pairs(height, remix, args.threads)
            noise = float(np.mean(np.sqrt(2.0 / np.pi) * error))
            for label, closure, balanced in VARIANTS:
                row = continuum_row(closure, balanced, height, remix, auto, phi0)
                deviation = 100.0 * (row["best_tau"] / TAU - 1.0)
                # L1 flat (rising by less than the noise) from τ = 0.5 on: the column is
                # steady by then, no clock is left to match and the best τ is not defined
                clock = (
                    "flat" if row["rise"] < noise else ("met" if abs(deviation) <= 3 else "MISSED")
                )
                l1_mark = "met" if row["l1"] <= target else "MISSED"
                if label != "automaton":
                    clock = l1_mark = "-"
                print(
                    f"{height:>4} {remix:>4} {label:>10} {row['D']:>9.5f} {row['l1']:>8.4f} "
                    f"{l1_mark:>7} {row['best_tau']:>8.4f} {deviation:>6.1f} {clock:>6} "
                    f"{row['l1_best']:>8.4f} {noise:>7.4f} {time.perf_counter() - began:>5.1f}"
                )


if __name__ == "__main__":
    main()
