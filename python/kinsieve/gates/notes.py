"""The sentences that explain every gate a study did not time."""

from __future__ import annotations

import numpy as np


def notes(
    gates: np.ndarray,
    step_times: np.ndarray,
    reachable: np.ndarray,
    *,
    species: str,
    passed: float,
    stop: str,
    limit_text: str,
    layer_text: str,
) -> tuple[str, ...]:
    """One sentence per group of NaN gates: unreachable, frozen, or out of time."""
    side = "above" if species == "large" else "below"
    out = []
    unreachable = gates[~reachable]
    if unreachable.size:
        out.append(
            f"gate(s) d = {_list(unreachable)}: unreachable, since even fully segregated, "
            f"{layer_text} cannot put {passed:.0%} of the {species} particles {side} d"
        )
    missing = gates[reachable & np.isnan(step_times)]
    if missing.size:
        if stop == "frozen":
            why = (
                "the lattice stopped changing first (no bond can swap: f = 0 where the "
                "particles are)"
            )
        else:
            why = f"not passed within the limit of {limit_text}; pass a larger steps="
        out.append(f"gate(s) d = {_list(missing)}: {why}")
    return tuple(out)


def _list(values: np.ndarray) -> str:
    return ", ".join(f"{v:g}" for v in values)
