"""The result of a gate study, whichever method computed it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .._arrays import readonly
from .._repr import summary
from .notes import notes as _notes

if TYPE_CHECKING:
    from matplotlib.axes import Axes


@dataclass(frozen=True, eq=False)
class GateResult:
    """Gate times of one contaminant layer.

    Attributes
    ----------
    gates : (n,) float64
        Gate heights d in [0, 1], as requested.
    steps : (n,) float64
        Step (half-step) at which a fraction ``passed`` of the contaminant was first past each
        gate; NaN where it was not (see ``notes``). For the continuum, the equivalent number of
        automaton steps ``tau * 2 * height / k`` (not an integer).
    tau : (n,) float64
        The same times as τ = k t / (2 height); NaN where not passed.
    reachable : (n,) bool
        False where even a fully segregated state cannot put ``passed`` of the contaminant past
        the gate.
    notes : tuple of str
        One sentence per gate (or group of gates) explaining each NaN.
    species : str
        ``"large"`` (rising from a bottom layer) or ``"small"`` (sinking from a top layer).
    profile : str
        Profile label.
    k : float
        Frequency scale.
    height, columns : int
        Lattice size (the continuum uses ``height`` only to convert τ to steps).
    contaminant : float
        Thickness of the starting layer, as a fraction of the column.
    passed : float
        Fraction of the contaminant that must be past a gate.
    method : str
        ``"automaton"`` or ``"continuum"``.
    closure, scheme : str or None
        Continuum flux closure and scheme (None for the automaton).
    cells : int or None
        Continuum cells (None for the automaton); with converged times (``cells=None``), the
        finest grid of the extrapolation.
    seed : int or None
        Seed used by the automaton (None for the continuum).
    seed_compat : bool
        Whether the seed script's rule was used (automaton).
    steps_limit : int
        Largest number of steps the run was allowed.
    steps_taken : float
        Steps computed (the continuum reports the τ reached, converted to steps).
    stop : str
        Why the run ended: ``"gates_settled"``, ``"frozen"`` (nothing could move any more),
        ``"completed"`` (the step limit); the same for the continuum, whose column is frozen
        once the solver returns it unchanged over a whole chunk of τ.
    elapsed : float
        Wall-clock seconds.
    threads : int or None
        Worker threads of the automaton (None = all cores).
    kernel : str or None
        The automaton kernel that ran (``"scalar"``, ``"avx2"``, ``"avx512"``; see
        ``Run.kernel``); None for the continuum.
    """

    gates: np.ndarray
    steps: np.ndarray
    tau: np.ndarray
    reachable: np.ndarray
    notes: tuple[str, ...]
    species: str
    profile: str
    k: float
    height: int
    columns: int
    contaminant: float
    passed: float
    method: str
    closure: str | None
    scheme: str | None
    cells: int | None
    seed: int | None
    seed_compat: bool
    steps_limit: int
    steps_taken: float
    stop: str
    elapsed: float
    threads: int | None
    kernel: str | None

    def __repr__(self) -> str:
        return summary(
            self,
            (
                "species",
                "profile",
                "method",
                "k",
                "height",
                "columns",
                "contaminant",
                "passed",
                "gates",
                "stop",
                "notes",
            ),
            times=None,
        )

    def plot(self, ax: Axes | None = None, **style: Any) -> Axes:
        """Gate curve: τ at which each gate is passed (across) against the gate height d (up).

        Thesis-style axes (τ across, height up), so the curve can be drawn over a φ map.
        Gates never passed are left out. Returns the Axes (accepts ``ax=``).
        """
        if ax is None:
            import matplotlib.pyplot as plt

            _, ax = plt.subplots(figsize=(6, 4), layout="constrained")
        style.setdefault("marker", "o")
        style.setdefault(
            "label", f"{self.species} {'rising' if self.species == 'large' else 'sinking'}"
        )
        ok = np.isfinite(self.tau)
        ax.plot(self.tau[ok], self.gates[ok], **style)
        ax.set_xlabel("τ = k t / 2N at which the gate is passed")
        ax.set_ylabel("gate height d")
        ax.set_ylim(0.0, 1.0)
        ax.set_title(f"{self.passed:.0%} gate times, {self.profile}, k = {self.k:g}")
        ax.legend()
        return ax


def build_result(
    gates: np.ndarray,
    step_times: np.ndarray,
    tau: np.ndarray,
    reachable: np.ndarray,
    *,
    stop: str,
    limit_text: str,
    layer_text: str,
    **fields: Any,
) -> GateResult:
    """The result of either method: frozen arrays, the notes on every NaN, the other fields."""
    notes = _notes(
        gates,
        step_times,
        reachable,
        species=fields["species"],
        passed=fields["passed"],
        stop=stop,
        limit_text=limit_text,
        layer_text=layer_text,
    )
    return GateResult(
        gates=readonly(gates.copy()),
        steps=readonly(step_times),
        tau=readonly(tau),
        reachable=readonly(reachable),
        notes=notes,
        stop=stop,
        **fields,
    )
