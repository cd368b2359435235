"""The automaton's four ternary shocks against the exact-current closed form, in rows, with
standard errors fine enough to resolve the offsets (``tests/test_mixture_shocks.py``'s scene:
x = (0.3, 0.3, 0.4), constant f, k = ½, N = 400, τ = 0.14, 0.28, 0.42; that test's 16 replicas
of 2048 columns give standard errors of up to 0.16 rows, too coarse for offsets of a few tenths).

The replicas are the test's (seeds 8100, 8101, …), so its 16 are the first of these.

    python benchmarks/mixture_shock_offsets.py [--replicas 80]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import test_mixture_shocks as scene


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replicas", type=int, default=80, help="replicas of 2048 columns")
    args = parser.parse_args()
    began = time.perf_counter()
    scene.REPLICAS = args.replicas
    tau, pooled, se, closed, _ = scene.measure()
    offset = pooled - closed["automaton"]
    print(
        f"{args.replicas} replicas of {scene.COLUMNS} columns; offsets (automaton - closed "
        "form, rows) of the four shocks, ± standard error:"
    )
    for t, row, err in zip(tau, offset, se, strict=True):
        cells = ", ".join(f"{o:+.2f} ± {e:.2f}" for o, e in zip(row, err, strict=True))
        print(f"  τ = {t:.2f}: {cells}")
    worst = np.unravel_index(np.argmax(np.abs(offset)), offset.shape)
    print(
        f"largest |offset| {abs(offset[worst]):.2f} ± {se[worst]:.2f} rows "
        f"({abs(offset[worst]) / se[worst]:.1f} standard errors); "
        f"{time.perf_counter() - began:.0f} s"
    )


if __name__ == "__main__":
    main()
