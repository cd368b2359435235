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


def resolution_note(gates: np.ndarray, steps_sem: np.ndarray, replicas: int) -> tuple[str, ...]:
    """A sentence on the gates whose standard error is below the times' resolution.

    Automaton gate times are whole steps (half-steps of the rule), so replicas that agree to
    the step have a standard error of 0, and one below a step says more about rounding than
    about the spread of the times: quote such a time to ±0.5 steps instead.
    """
    fine = np.isfinite(steps_sem) & (steps_sem < 1.0)
    if not np.any(fine):
        return ()
    zero = fine & (steps_sem == 0.0)
    what = (
        f"the {replicas} replicas agree to the half-step, so the standard error is 0"
        if np.all(zero[fine])
        else f"the standard error over {replicas} replicas (at most "
        f"{float(np.max(steps_sem[fine])):.3g} steps) is below the half-step"
    )
    return (
        f"gate(s) d = {_list(gates[fine])}: {what} resolution of the times (whole steps); "
        "quote these times to ±0.5 steps, or use more columns or replicas",
    )
