"""The targets of the finite-depth continuum (``closure="automaton", height=N``) against
automaton ensembles with fixed seeds, in one table:

- gate leads over the N → ∞ continuum, constant f, k = ½, d = 0.1 … 0.9, at N = 100 and 400
  (target: prediction within 1.5 points of the automaton's lead at every gate);
- Fig. 4.16's scene (shear band, k = 1, φ0 = ½, N = 200, to τ = 2.5): mean L1 of the
  prediction to an 8-run automaton mean (target ≤ 0.0015);
- Bagnold, k = ½, φ0 = ½, N = 200, to τ = 3: L1 to a 2-run mean (target: half the N → ∞ one).

- the end: L1 of the prediction to the exact segregated step once every column has segregated
  (constant f and Bagnold, φ0 = ½, N = 200, τ = 3, 6, 12; target ≤ 1e-6);
- Bagnold, φ0 = ½, N = 100, k = ½, to τ = 2: the largest excess of the prediction's L1 over the
  N → ∞ one at any record, and the automaton mean's noise there (target: no larger than it);
- Bagnold mid-depth (d = ½) gate leads, large rising, N = 50, 100, 200, 400, k = 0.1, ½, 1
  (target: within 1 point of the automaton's);
- a convergence table, N = 50 … 1600: the mid-depth gate leads (constant f and Bagnold, k = ½)
  of the automaton and the prediction, the local exponent of the automaton's lead between
  successive N (-Δ log lead / Δ log N), and Fig. 4.16's mean L1 (N → ∞ and finite N) to
  automaton means with their noise.

Standard errors are those of the automaton: of a gate lead from the spread of its seeds (20000
columns each; they often agree to the half-step, the automaton's resolution, so the error can
be 0), of an L1 from the difference of two half-ensembles (half of it estimates the mean's
own noise).

    python benchmarks/finite_depth_targets.py [--threads 2] [--skip-400] [--largest 1600]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import kinsieve as ks
from kinsieve import compare

GATES = np.linspace(0.1, 0.9, 5)


def gate_leads(height: int, seeds: range, threads: int) -> dict[str, np.ndarray]:
    """Leads (%) over the N → ∞ continuum of the automaton (per seed) and the prediction."""
    common = {"height": height, "k": 0.5, "method": "continuum", "closure": "automaton"}
    infinite = ks.gate_times(GATES, **common).tau
    finite = ks.gate_times(GATES, finite_height=True, **common).tau
    runs = np.array(
        [
            ks.gate_times(GATES, height=height, columns=20000, k=0.5, seed=s, threads=threads).tau
            for s in seeds
        ]
    )
    lead = 100.0 * (1.0 - runs / infinite)
    # The automaton reports the first half-step at which the passed fraction reaches the level.
    half_step = 0.5 / (2 * height)
    rounded = np.ceil(finite / half_step - 1e-9) * half_step
    return {
        "measured": lead.mean(axis=0),
        "error": lead.std(axis=0, ddof=1) / np.sqrt(len(seeds)),
        "predicted": 100.0 * (1.0 - finite / infinite),
        "rounded": 100.0 * (1.0 - rounded / infinite),
        "step": 100.0 * half_step / infinite,
    }


def profile_l1(
    profile: str, k: float, height: int, runs: int, tau_end: float, threads: int
) -> dict[str, float]:
    """Mean (over the records) L1 to an automaton mean of ``runs`` runs of 20000 columns."""
    sims = [
        ks.simulate(
            height,
            20000,
            phi0=0.5,
            profile=profile,
            k=k,
            seed=s,
            record_every=20,
            steps=round(tau_end * 2 * height / k),
            threads=threads,
        )
        for s in range(1, runs + 1)
    ]
    each = np.array([compare.pair_rows(r.phi) for r in sims])
    pairs = each.mean(axis=0)
    half = runs // 2
    split = each[:half].mean(axis=0) - each[half:].mean(axis=0)
    out = {"noise": float(np.mean(np.abs(split).sum(1) * 2 / height)) / 2}
    for key, depth in (("infinite", None), ("finite", height)):
        began = time.perf_counter()
        sol = ks.continuum.solve(
            0.5,
            profile,
            k,
            cells=2 * height,
            tau=sims[0].tau,
            closure="automaton",
            height=depth,
        )
        out[key + "_seconds"] = time.perf_counter() - began
        model = compare.onto_pairs(sol, height)
        out[key] = float(np.mean(compare.l1_distance(pairs, model)))
    return out


#: The parts of the benchmark, in the order they run.
PARTS = ("gates", "l1", "end", "never", "bagnold", "convergence")
#: Depths of the convergence table, and the automaton columns (per seed) used at each.
CONVERGENCE = {50: 20000, 100: 20000, 200: 20000, 400: 20000, 800: 10000, 1600: 5000}
#: Automaton runs of 20000 columns averaged for Fig. 4.16's L1 at each depth (its noise
#: falls with N, so fewer runs keep it below the differences measured).
FIG_4_16_RUNS = {50: 16, 100: 8, 200: 8, 400: 4, 800: 2, 1600: 2}


def mid_gate_lead(
    profile: str, k: float, height: int, columns: int, seeds: range, threads: int
) -> dict[str, float]:
    """The mid-depth (d = ½) large-rising gate lead (%) over the N → ∞ continuum: the
    automaton's mean over ``seeds`` with its standard error, and the prediction's."""
    common = {"height": height, "k": k, "profile": profile}
    continuum = {"method": "continuum", "closure": "automaton"}
    infinite = ks.gate_times([0.5], **common, **continuum).tau[0]
    finite = ks.gate_times([0.5], finite_height=True, **common, **continuum).tau[0]
    runs = np.array(
        [
            ks.gate_times([0.5], columns=columns, seed=s, threads=threads, **common).tau[0]
            for s in seeds
        ]
    )
    lead = 100.0 * (1.0 - runs / infinite)
    return {
        "measured": float(lead.mean()),
        "error": float(lead.std(ddof=1) / np.sqrt(len(seeds))),
        "predicted": float(100.0 * (1.0 - finite / infinite)),
    }


def segregated_end() -> None:
    """Print the L1 of the prediction to the exact segregated step at late times."""
    height = 200
    for profile in ("simple", "bagnold"):
        sol = ks.continuum.solve(
            0.5,
            profile,
            0.5,
            cells=2 * height,
            tau=[3.0, 6.0, 12.0],
            closure="automaton",
            height=height,
        )
        step = (np.arange(2 * height) < height).astype(np.float64)
        l1 = np.abs(np.asarray(sol.phi) - step).mean(axis=1)
        print(
            f"end ({profile}, N = {height}): L1 to the segregated step at τ = 3, 6, 12: "
            f"{', '.join(f'{v:.1e}' for v in l1)} (target ≤ 1e-6)"
        )


def never_worse(threads: int) -> None:
    """Print the largest excess, over the records, of the prediction's L1 over N → ∞'s
    (Bagnold, k = ½, N = 100, four runs of 20000 columns to τ = 2)."""
    height, k = 100, 0.5
    sims = [
        ks.simulate(
            height,
            20000,
            phi0=0.5,
            profile="bagnold",
            k=k,
            seed=s,
            record_every=10,
            steps=round(2.0 * 2 * height / k),
            threads=threads,
        )
        for s in range(1, 5)
    ]
    each = np.array([compare.pair_rows(r.phi) for r in sims])
    pairs = each.mean(axis=0)
    noise = np.abs(each[:2].mean(axis=0) - each[2:].mean(axis=0)).sum(1) / height
    l1 = {}
    for key, depth in (("infinite", None), ("finite", height)):
        sol = ks.continuum.solve(
            0.5,
            "bagnold",
            k,
            cells=2 * height,
            tau=sims[0].tau,
            closure="automaton",
            height=depth,
        )
        l1[key] = compare.l1_distance(pairs, compare.onto_pairs(sol, height))
    excess = l1["finite"] - l1["infinite"]
    worst = int(np.argmax(excess))
    near = int(np.argmin(np.abs(sims[0].tau - 1.4)))
    print(
        f"Bagnold (k = 0.5, N = {height}): largest L1(finite) - L1(N → ∞) over the records "
        f"{excess[worst]:+.4f} at τ = {sims[0].tau[worst]:.3f} (noise there "
        f"{noise[worst]:.4f}; target ≤ 0 within the noise); at τ = {sims[0].tau[near]:.2f}: "
        f"finite {l1['finite'][near]:.4f}, N → ∞ {l1['infinite'][near]:.4f}"
    )


def bagnold_leads(threads: int, scales: tuple[float, ...] = (0.1, 0.5, 1.0)) -> None:
    """Print the Bagnold mid-depth gate leads of the automaton and the prediction."""
    print("Bagnold mid-depth (d = 0.5) gate leads (%), large rising, 4 seeds of 20000 columns:")
    worst = 0.0
    for k in scales:
        for height in (50, 100, 200, 400):
            r = mid_gate_lead("bagnold", k, height, 20000, range(1, 5), threads)
            gap = r["predicted"] - r["measured"]
            # A gate the prediction never passes (NaN) is a miss, not a gap to leave out.
            worst = max(worst, abs(gap)) if np.isfinite(gap) else float("inf")
            print(
                f"  k = {k}, N = {height}: automaton {r['measured']:.2f} ± {r['error']:.2f}, "
                f"predicted {r['predicted']:.2f} ({gap:+.2f})"
            )
    print(f"  largest |predicted - automaton| {worst:.2f} points (target ≤ 1)")


def convergence(largest: int, threads: int) -> None:
    """Print the convergence table in N (see the module notes)."""
    print(
        "convergence (k = 0.5, d = 0.5, 4 seeds; Fig. 4.16: shear band, k = 1, to τ = 2.5):\n"
        "     N | const f: automaton  predicted  exp | Bagnold: automaton  predicted  exp"
        " | Fig. 4.16 L1: N → ∞  finite  noise"
    )
    previous: dict[str, float] = {}
    for height, columns in CONVERGENCE.items():
        if height > largest:
            break
        row = f"  {height:4d} |"
        for profile in ("simple", "bagnold"):
            r = mid_gate_lead(profile, 0.5, height, columns, range(1, 5), threads)
            exponent = (
                -np.log(r["measured"] / previous[profile]) / np.log(2.0)
                if profile in previous
                else float("nan")
            )
            previous[profile] = r["measured"]
            row += (
                f" {r['measured']:6.2f} ± {r['error']:.2f} {r['predicted']:6.2f} {exponent:5.2f} |"
            )
        runs = FIG_4_16_RUNS[height]
        l1 = profile_l1("shear_band", 1.0, height, runs, 2.5, threads)
        row += f" {l1['infinite']:.4f} {l1['finite']:.4f} {l1['noise']:.4f} ({runs} runs)"
        print(row, flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--skip-400", action="store_true", help="leave out the N = 400 gates")
    parser.add_argument(
        "--largest", type=int, default=1600, help="deepest column of the convergence table"
    )
    parser.add_argument(
        "--k", default="0.1,0.5,1", help="comma-separated k of the Bagnold gate leads"
    )
    parser.add_argument(
        "--parts",
        default=",".join(PARTS),
        help=f"comma-separated parts to run, of {', '.join(PARTS)} (default all)",
    )
    args = parser.parse_args()
    parts = set(args.parts.split(","))
    began = time.perf_counter()
    if "gates" in parts:
        constant_f_gates(args)
    if "l1" in parts:
        scene_l1(args.threads)
    if "end" in parts:
        segregated_end()
    if "never" in parts:
        never_worse(args.threads)
    if "bagnold" in parts:
        bagnold_leads(args.threads, tuple(float(k) for k in args.k.split(",")))
    if "convergence" in parts:
        convergence(args.largest, args.threads)
    print(f"total {time.perf_counter() - began:.0f} s")


def constant_f_gates(args: argparse.Namespace) -> None:
    """Print the constant-f gate leads at N = 100 and 400 against the automaton."""
    print("gate leads over the N → ∞ continuum (%), constant f, k = 0.5, d =", GATES)
    for height, seeds in ((100, range(1, 5)), (400, range(1, 5))):
        if height == 400 and args.skip_400:
            continue
        r = gate_leads(height, seeds, args.threads)
        gap = r["predicted"] - r["measured"]
        print(f"  N = {height}: automaton {np.round(r['measured'], 2)} ± {np.round(r['error'], 2)}")
        print(f"           predicted {np.round(r['predicted'], 2)}")
        print(
            f"           predicted - automaton {np.round(gap, 2)} (max |.| {np.abs(gap).max():.2f})"
        )
        print(
            f"           predicted, rounded up to half-steps {np.round(r['rounded'], 2)} "
            f"(one half-step is {np.round(r['step'], 2)})"
        )


def scene_l1(threads: int) -> None:
    """Print the mean L1 of Fig. 4.16's scene and of Bagnold's at N = 200."""
    for name, profile, k, runs, tau_end in (
        ("Fig. 4.16 (shear band, k = 1, N = 200)", "shear_band", 1.0, 8, 2.5),
        ("Bagnold (k = 0.5, N = 200)", "bagnold", 0.5, 2, 3.0),
    ):
        r = profile_l1(profile, k, 200, runs, tau_end, threads)
        print(
            f"{name}: mean L1 to the {runs}-run automaton mean: N → ∞ {r['infinite']:.4f}, "
            f"finite N {r['finite']:.4f} (the mean's own noise ≈ {r['noise']:.4f}; "
            f"solve {r['infinite_seconds']:.2f} s / {r['finite_seconds']:.2f} s)"
        )


if __name__ == "__main__":
    main()
