"""The chute's targets at N = 200 under Gray & Thornton's constant law (S_r = 1, k = ½):

- the automaton's steady shock lines within 2 rows (of equal volume flux) of the closed form
  with the automaton's exact current, for plug flow, basal slip (α = ½), simple shear and
  Bagnold at φ0 = 0.5 and 0.3, over 0 ≤ x ≤ 1.5 (beyond the triple point);
- the small-particle flux through every cross-section equal to the inflow's, exactly;
- the segregation length (degree of segregation 0.9) of the automaton (4 replicas of 4096
  columns, fixed seed 1) against the closed form (1 - √0.1) τ*/S_r, in standard errors, and
  Gray & Thornton's mean-field (1 - √0.1)/S_r beside it.

The rows off are measured in ψ̂ (rows of equal flux), where the maps of all four profiles are
the same automaton run (the constant law's bond probability is k on every row): the four
profiles differ only in the heights z(ψ̂) the rows are drawn at.

    python benchmarks/chute_targets.py [--threads 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import kinsieve as ks
from kinsieve import exact
from kinsieve.chute.result import shock_shares

PROFILES = [("plug", None), ("basal_slip", 0.5), ("simple", None), ("bagnold", None)]
HEIGHT = 200


def check(velocity: str, slip: float | None, phi0: float, threads: int) -> str:
    """One line of the table: rows off (max over x and both lines), counts, lengths."""
    res = ks.chute(
        velocity=velocity,
        slip=slip,
        law="constant",
        phi0=phi0,
        length=1.5,
        height=HEIGHT,
        columns=4096,
        replicas=4,
        seed=1,
        threads=threads,
    )
    spec = res.spec
    closed = np.array(
        exact.homogeneous_shocks(res.x * spec.sr, phi0, closure="automaton", k=spec.k)
    )
    measured = shock_shares(res.phi, phi0)  # of the replicas' mean map
    rows_off = float(np.abs(measured - closed).max() * HEIGHT)
    exact_counts = bool(np.all(res.small_counts == res.small_counts[:, :1]))
    tau_star, _ = exact.triple_point(phi0, closure="automaton", k=spec.k)
    length = res.segregation_length
    # s = 1 - (1 - τ/τ*)² reaches 0.9 at τ = (1 - √0.1) τ*; x = τ/S_r
    reach = 1.0 - np.sqrt(0.1)
    target = reach * tau_star / spec.sr
    in_se = (length.automaton - target) / length.sem
    verdict = "met" if rows_off <= 2.0 and exact_counts else "MISSED"
    return (
        f"{velocity:10s} {phi0:4.1f} {rows_off:9.2f} {exact_counts!s:>7s} "
        f"{length.automaton:8.4f} ± {length.sem:.4f} {target:8.4f} {in_se:+6.1f} SE "
        f"{length.continuum:8.4f} {reach / spec.sr:6.4f}  {verdict}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    began = time.perf_counter()
    print(
        "velocity   phi0  rows off  counts  L90 automaton    closed   offset "
        "  L90 cont.  mean-field"
    )
    for phi0 in (0.5, 0.3):
        for velocity, slip in PROFILES:
            print(check(velocity, slip, phi0, args.threads))
    print(f"({time.perf_counter() - began:.1f} s; target: rows off ≤ 2, counts exact)")


if __name__ == "__main__":
    main()
