"""The targets of the finite-depth continuum (``closure="automaton", height=N``) against
automaton ensembles with fixed seeds, in one table:

- gate leads over the N → ∞ continuum, constant f, k = ½, d = 0.1 … 0.9, at N = 100 and 400
  (target: prediction within 1.5 points of the automaton's lead at every gate);
- Fig. 4.16's scene (shear band, k = 1, φ0 = ½, N = 200, to τ = 2.5): mean L1 of the
  prediction to an 8-run automaton mean (target ≤ 0.0015);
- Bagnold, k = ½, φ0 = ½, N = 200, to τ = 3: L1 to a 2-run mean (target: half the N → ∞ one).

Standard errors are those of the automaton: of a gate lead from the spread of its seeds (20000
columns each; they often agree to the half-step, the automaton's resolution, so the error can
be 0), of an L1 from the difference of two half-ensembles (half of it estimates the mean's
own noise).

    python benchmarks/finite_depth_targets.py [--threads 2] [--skip-400]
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
        out[key] = float(np.mean(np.abs(pairs - model).sum(1) * 2 / height))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--skip-400", action="store_true", help="leave out the N = 400 gates")
    args = parser.parse_args()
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
    for name, profile, k, runs, tau_end in (
        ("Fig. 4.16 (shear band, k = 1, N = 200)", "shear_band", 1.0, 8, 2.5),
        ("Bagnold (k = 0.5, N = 200)", "bagnold", 0.5, 2, 3.0),
    ):
        r = profile_l1(profile, k, 200, runs, tau_end, args.threads)
        print(
            f"{name}: mean L1 to the {runs}-run automaton mean: N → ∞ {r['infinite']:.4f}, "
            f"finite N {r['finite']:.4f} (the mean's own noise ≈ {r['noise']:.4f}; "
            f"solve {r['infinite_seconds']:.2f} s / {r['finite_seconds']:.2f} s)"
        )


if __name__ == "__main__":
    main()
