"""The result of a gate study, whichever method computed it."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import plotting
from .._arrays import readonly
from .._repr import html_summary, summary
from .._xarray import spec_attrs, xarray_module
from .notes import notes as _notes
from .spec import GateSpec

if TYPE_CHECKING:
    import xarray
    from matplotlib.axes import Axes

#: Fields a result's equality ignores: how long it took and on which workers and kernel it ran
#: (none changes a time).
_RUN_ONLY = frozenset({"elapsed", "threads", "kernel"})
#: Fields of the printed summary.
_SUMMARY = (
    "species",
    "profile",
    "method",
    "k",
    "height",
    "columns",
    "contaminant",
    "passed",
    "replicas",
    "gates",
    "stop",
    "notes",
)


@dataclass(frozen=True, eq=False)
class GateResult:
    """Gate times of one contaminant layer.

    Attributes
    ----------
    spec : GateSpec
        The study's inputs, seed filled in: ``kinsieve.gate_times(result.spec) == result``.
    gates : (n,) float64
        Gate heights d in [0, 1], as requested.
    steps : (n,) float64
        Step (half-step) at which a fraction ``passed`` of the contaminant was first past each
        gate, the mean over the replicas; NaN where it was not in some replica (see
        ``notes``). For the continuum, the equivalent number of automaton steps
        ``tau * 2 * height / k`` (not an integer).
    tau : (n,) float64
        The same times as τ = k t / (2 height); NaN where not passed.
    replica_steps, replica_tau : (replicas, n) float64
        Each replica's times (row r seeded with ``spec.replica_seeds()[r]``); one row for the
        continuum. With one replica, its row is ``steps`` (``tau``) itself.
    steps_sem, tau_sem : (n,) float64
        Standard error of the mean time: the sample standard deviation of the replicas over
        √replicas. NaN with one replica (and for the continuum), or where a replica has no
        time. Where it is below the one-step resolution of the times, ``notes`` says so.
    reachable : (n,) bool
        False where even a fully segregated state cannot put ``passed`` of the contaminant past
        the gate.
    notes : tuple of str
        One sentence per gate (or group of gates) explaining each NaN (naming the replicas it
        holds for, when not all), and one on standard errors finer than the times' resolution.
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
        Steps computed (the continuum reports the τ reached, converted to steps); the most of
        any replica.
    stop : str
        Why the run ended: ``"gates_settled"``, ``"frozen"`` (nothing could move any more),
        ``"completed"`` (the step limit); the same for the continuum, whose column is frozen
        once the solver returns it unchanged over a whole chunk of τ. Of replicas that ended
        differently, the first of ``"completed"``, ``"frozen"`` any of them reports.
    elapsed : float
        Wall-clock seconds (of all the replicas).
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
    spec: GateSpec
    replica_steps: np.ndarray
    replica_tau: np.ndarray
    steps_sem: np.ndarray
    tau_sem: np.ndarray

    @property
    def replicas(self) -> int:
        """Number of replicas (1 for the continuum)."""
        return int(self.replica_steps.shape[0])

    def __eq__(self, other: object) -> bool:
        """Same spec and the same times, bit for bit (wall time, threads and kernel aside)."""
        if not isinstance(other, GateResult):
            return NotImplemented
        return all(
            _same(getattr(self, field.name), getattr(other, field.name))
            for field in dataclasses.fields(self)
            if field.name not in _RUN_ONLY
        )

    __hash__ = None  # type: ignore[assignment]  # equal results may differ in wall time

    def __repr__(self) -> str:
        return summary(self, _SUMMARY, times=None)

    def _repr_html_(self) -> str:
        return html_summary(self, _SUMMARY, times=None)

    def to_xarray(self) -> xarray.Dataset:
        """The times as an :class:`xarray.Dataset` over dims ``("replica", "gate")``.

        Variables: ``time`` and ``steps`` (replica, gate), each replica's τ and steps;
        ``mean``, ``sem`` (gate), the mean τ and its standard error; ``mean_steps``,
        ``sem_steps`` the same in steps; ``reachable`` (gate). Coordinates: ``gate`` (the
        heights d), ``replica`` and, for the automaton, each replica's ``seed`` as decimal text
        (seeds reach 2**64 - 1, which NetCDF3 cannot hold as a number; text keeps
        ``to_netcdf`` one call with every engine). The
        attributes carry the spec (:func:`kinsieve._xarray.spec_from_attrs` reads it back),
        ``stop`` and the ``notes`` (one per line).
        """
        xr = xarray_module()
        coords: dict[str, Any] = {"gate": ("gate", self.gates), "replica": np.arange(self.replicas)}
        if self.method == "automaton":
            coords["seed"] = ("replica", np.array([str(s) for s in self.spec.replica_seeds()]))
        pair, gate = ("replica", "gate"), ("gate",)
        data = {
            "time": (pair, self.replica_tau, {"long_name": "τ = k t / 2N at which d is passed"}),
            "steps": (pair, self.replica_steps, {"long_name": "step at which d is passed"}),
            "mean": (gate, self.tau, {"long_name": "mean τ over the replicas"}),
            "sem": (gate, self.tau_sem, {"long_name": "standard error of the mean τ"}),
            "mean_steps": (gate, self.steps, {"long_name": "mean step over the replicas"}),
            "sem_steps": (gate, self.steps_sem, {"long_name": "standard error of mean_steps"}),
            "reachable": (gate, self.reachable, {"long_name": "passable even when segregated"}),
        }
        attrs = spec_attrs(self.spec, stop=self.stop, notes="\n".join(self.notes))
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def plot(self, ax: Axes | None = None, *, n_se: float = 1.0, **style: Any) -> Axes:
        """Gate curve: τ at which each gate is passed (across) against the gate height d (up).

        Thesis-style axes (τ across, height up), so the curve can be drawn over a φ map; the
        gate axis of every gate figure of the package (Fig. 4.12 included) is the same. Gates
        never passed are left out; the legend sits outside the Axes, off the curves. With
        several replicas each time has an error bar of ± ``n_se`` standard errors (0 draws
        none). Returns the Axes (accepts ``ax=``).
        """
        if ax is None:
            import matplotlib.pyplot as plt

            _, ax = plt.subplots(figsize=(6, 4), layout="constrained")
        style.setdefault("marker", "o")
        # Each species in its colour of Fig. 4.12: large first, small second.
        style.setdefault("color", plotting.curve_colours(2)[self.species != "large"])
        style.setdefault(
            "label", f"{self.species} {'rising' if self.species == 'large' else 'sinking'}"
        )
        ok = np.isfinite(self.tau)
        if n_se > 0 and np.any(np.isfinite(self.tau_sem[ok])):
            ax.errorbar(self.tau[ok], self.gates[ok], xerr=n_se * self.tau_sem[ok], **style)
        else:
            ax.plot(self.tau[ok], self.gates[ok], **style)
        ax.set_xlabel("τ = k t / 2N at which the gate is passed")
        ax.set_ylabel("gate height d")
        ax.set_ylim(0.0, 1.0)
        ax.set_title(f"{self.passed:.0%} gate times, {self.profile}, k = {self.k:g}")
        plotting.legend_outside(ax)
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
    spec: GateSpec,
    **fields: Any,
) -> GateResult:
    """The result of one replica of either method (``spec`` its own, of one replica): frozen
    arrays, the notes on every NaN, the other fields."""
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
    nan = np.full(gates.shape, np.nan)
    return GateResult(
        gates=readonly(gates.copy()),
        steps=readonly(step_times),
        tau=readonly(tau),
        reachable=readonly(reachable),
        notes=notes,
        stop=stop,
        spec=spec,
        replica_steps=readonly(step_times[np.newaxis]),
        replica_tau=readonly(tau[np.newaxis]),
        steps_sem=readonly(nan),
        tau_sem=readonly(nan.copy()),
        **fields,
    )


def _same(a: Any, b: Any) -> bool:
    """Equal values; arrays bit for bit (NaN equals NaN)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return bool(a == b)
