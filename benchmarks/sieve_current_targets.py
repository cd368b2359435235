"""The measured current of a general sieve against the automaton (issue 21's sieve target).

Scene: three sizes, x = (0.3, 0.3, 0.4), sieve[0][1] = 0.5, sieve[0][2] = 1, sieve[1][2] = 0.7,
q = 0, simple shear, k = ½, N = 200. The automaton's mean over two runs of ``--columns``
columns (seeds 1, 2) is compared at every record with τ in [0.1, 0.8] with the continuum
started from the automaton's realised shares, solved on 4 cells per row and averaged onto row
pairs: ``closure="automaton"`` (the current measured on rings,
:mod:`kinsieve.continuum.current_table`) and the mean field beside it. L1 per species is
∫ |x_i − x_i^automaton| dζ; the target is ≤ 0.03 for every species at every record.

The automaton's sampling noise is half the L1 between the two runs' means (the noise of their
mean). The table's own error is propagated by solving with the measured current ± one standard
error at every node.

    python benchmarks/sieve_current_targets.py [--threads 2] [--columns 20000]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

import kinsieve as ks
from kinsieve import _core, compare
from kinsieve.continuum import current_table

FRACTIONS = (0.3, 0.3, 0.4)
SIEVE = ((0.0, 0.5, 1.0), (0.0, 0.0, 0.7), (0.0, 0.0, 0.0))
HEIGHT, K, TAU_END, CELLS_PER_ROW = 200, 0.5, 0.8, 4
WINDOW = (0.1, 0.8)


def automaton(columns: int, threads: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Record times and each run's row-pair fractions, ``(runs, records, 3, pairs)``."""
    runs = [
        ks.simulate(
            HEIGHT,
            columns,
            fractions=FRACTIONS,
            sieve=SIEVE,
            profile="simple",
            k=K,
            seed=seed,
            steps=round(TAU_END * 2 * HEIGHT / K),
            record_every=16,
            threads=threads,
        )
        for seed in (1, 2)
    ]
    each = np.stack(
        [np.stack([compare.pair_rows(r.fractions[:, i]) for i in range(3)], axis=1) for r in runs]
    )
    start = np.stack([np.asarray(r.fractions[0]) for r in runs]).mean(axis=0)
    return np.asarray(runs[0].tau), each, start


def onto_pairs(fractions: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """``(records, 3, cells)`` continuum fractions averaged onto the row pairs."""
    out = []
    for i in range(3):
        sol = _Profiles(fractions[:, i], edges)
        out.append(compare.onto_pairs(sol, HEIGHT))  # type: ignore[arg-type]
    return np.stack(out, axis=1)


class _Profiles:
    """What :func:`kinsieve.compare.onto_pairs` reads of a solution: ``phi`` and ``edges``."""

    def __init__(self, phi: np.ndarray, edges: np.ndarray) -> None:
        self.phi, self.edges = phi, edges


def l1_per_species(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(records, 3)`` ∫ |a_i − b_i| dζ on the row pairs."""
    return np.abs(a - b).mean(axis=-1)


def solve(start_x: np.ndarray, tau: np.ndarray, closure: str) -> tuple[np.ndarray, float]:
    """The continuum's fractions on the row pairs and the seconds it took."""
    began = time.perf_counter()
    sol = ks.continuum.solve(
        fractions=tuple(start_x),
        sieve=SIEVE,
        profile="simple",
        k=K,
        cells=CELLS_PER_ROW * HEIGHT,
        tau=tau,
        closure=closure,
    )
    return onto_pairs(np.asarray(sol.fractions), np.asarray(sol.edges)), time.perf_counter() - began


def solve_shifted(start_x: np.ndarray, tau: np.ndarray, sign: float) -> np.ndarray:
    """The measured-current solve with every node's current moved by ``sign`` standard errors."""
    cells = CELLS_PER_ROW * HEIGHT
    f = np.full(cells - 1, K)
    (table,) = current_table.tables_for(np.array(SIEVE), f)
    shifted = table.current + sign * table.stderr
    start = np.ascontiguousarray(np.repeat(start_x[:, None], cells, axis=1))
    out = _core.solve_mixture_measured(
        f,
        start,
        np.ascontiguousarray(SIEVE, dtype=np.float64),
        np.ascontiguousarray(tau),
        grid=table.spec.grid,
        levels=[table.spec.f],
        current=np.ascontiguousarray(shifted[None]),
        k=K,
    )
    return onto_pairs(np.asarray(out), np.linspace(0.0, 1.0, cells + 1))


def held_out_error(table: current_table.CurrentTable) -> tuple[float, float, int]:
    """Largest |interpolated − measured| species flux over f at compositions between the
    nodes (shares in steps of half the table's, every seventh of those off the grid),
    measured by rings with the table's plan and their own streams; also in standard errors."""
    spec = table.spec
    fine = 2 * spec.grid
    points = [(a, b) for a in range(fine + 1) for b in range(fine + 1 - a) if a % 2 or b % 2][::7]
    worst, worst_se = 0.0, 0.0
    x = np.array([[a / fine, b / fine, 1.0 - (a + b) / fine] for a, b in points]).T
    interpolated = _core.measured_flux(
        np.ascontiguousarray(x),
        np.ascontiguousarray(SIEVE, dtype=np.float64),
        grid=spec.grid,
        levels=[spec.f],
        current=np.ascontiguousarray(table.current[None]),
        f=spec.f,
    )
    for p, (a, b) in enumerate(points):
        held_out = dataclasses.replace(spec, seed=spec.seed + 1000 + p)
        mean, err = current_table.measure(held_out, (a / fine, b / fine, 1.0 - (a + b) / fine))
        k = np.concatenate([[0.0], mean, [0.0]]) / spec.f
        se = (np.concatenate([err, [0.0]]) + np.concatenate([[0.0], err])) / spec.f
        gap = np.abs(interpolated[:, p] - (k[1:] - k[:-1]))
        worst = max(worst, float(gap.max()))
        worst_se = max(worst_se, float((gap / np.maximum(se, 1e-300))[se > 0].max(initial=0.0)))
    return worst, worst_se, len(points)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--columns", type=int, default=20000)
    args = parser.parse_args()
    began = time.perf_counter()
    (table,) = current_table.tables_for(np.array(SIEVE), np.array([K]))
    print(
        f"table: f = {table.spec.f}, {len(table.fractions)} compositions "
        f"(grid 1/{table.spec.grid}), rings of {table.spec.length} sites, "
        f"{64 * table.spec.words} rings, "
        f"{table.spec.burn_in} + {table.spec.steps} full steps, seed {table.spec.seed}; "
        f"largest standard error {table.stderr.max():.2e}; built in {table.elapsed:.1f} s "
        f"(ready in {time.perf_counter() - began:.1f} s now)"
    )
    error, error_se, held = held_out_error(table)
    print(
        f"interpolation on {held} held-out compositions: largest |error| of a species flux "
        f"over f {error:.2e} ({error_se:.1f} standard errors of the measurement there)"
    )
    tau, each, start = automaton(args.columns, args.threads)
    mean = each.mean(axis=0)
    x = start.mean(axis=1)
    noise = 0.5 * l1_per_species(each[0], each[1])
    window = (tau >= WINDOW[0] - 1e-12) & (tau <= WINDOW[1] + 1e-12)
    print(f"automaton: N = {HEIGHT}, 2 × {args.columns} columns, realised shares {np.round(x, 4)}")
    results = {}
    for closure in ("automaton", "mean_field"):
        model, seconds = solve(x, tau, closure)
        results[closure] = l1_per_species(model, mean)
        worst = results[closure][window].max(axis=1)
        print(
            f"  {closure:>10}: L1 per species over τ = 0.1–0.8: {worst.min():.4f}–{worst.max():.4f}"
            f" (per species max {np.round(results[closure][window].max(axis=0), 4)}; "
            f"solve {seconds:.2f} s)"
        )
    print(
        f"  sampling noise of the automaton's mean: {noise[window].min():.4f}–"
        f"{noise[window].max():.4f}"
    )
    for sign in (-1.0, 1.0):
        model = solve_shifted(x, tau, sign)
        shifted = l1_per_species(model, mean)[window]
        moved = np.abs(shifted - results["automaton"][window]).max()
        print(
            f"  table {sign:+.0f} SE at every node: L1 {shifted.max(axis=1).min():.4f}–"
            f"{shifted.max(axis=1).max():.4f} (largest change {moved:.1e})"
        )
    met = bool(results["automaton"][window].max() <= 0.03)
    print(
        f"target L1 ≤ 0.03 at every record and species: {'met' if met else 'missed'} "
        f"(worst {results['automaton'][window].max():.4f})"
    )
    print("\n tau   measured(0,1,2)          mean field(0,1,2)        noise(0,1,2)")
    for t, a, m, n in zip(
        tau[window],
        results["automaton"][window],
        results["mean_field"][window],
        noise[window],
        strict=True,
    ):
        print(f"{t:5.2f}  {np.round(a, 4)}  {np.round(m, 4)}  {np.round(n, 4)}")


if __name__ == "__main__":
    main()
