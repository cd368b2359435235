"""90% gate timings (thesis Fig. 4.12): how fast a contaminant layer gets past a height d.

A contaminant layer starts pure at one wall: ``species="large"`` puts a fraction ``contaminant``
of the rows at the bottom as pure large under pure small, ``species="small"`` puts pure small on
top of pure large. A large particle is past gate d when its row centre is above d, a small one
when it is below d. The gate time is the first step at which a fraction ``passed`` of the
contaminant is past the gate, counted over all columns.

The automaton counts crossings from the swap flux inside the Rust run (no stored history) and
stops as soon as every gate that can be passed has been, or when nothing can move any more.
The continuum gives the same observable from the integrated profiles, interpolated in τ.

Swapping the species and flipping the column (φ → 1 - φ, ζ → 1 - ζ) maps a profile f(ζ) to
f(1 - ζ), so for a profile symmetric about ζ = 1/2 (constant f, the shear band) the large-rising
time at d equals the small-sinking time at 1 - d. For Bagnold and linear shear it does not: the
large start where f is largest, the small where it is smallest.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _core, _validate
from ._arrays import readonly
from ._progress import progress_bar
from ._repr import summary
from .automaton import steps_for_length
from .profiles import Profile, bond_probabilities, describe

if TYPE_CHECKING:
    from matplotlib.axes import Axes

SPECIES = ("large", "small")
METHODS = ("automaton", "continuum")
#: Default cap on a gate run, in units of t_c = 2N/k (the seed's longest run is 3 t_c).
GATE_RUN_LENGTH = 40.0
#: τ samples per continuum chunk, and per refinement of a bracketed crossing.
_CHUNK_SAMPLES = 200
_REFINE_SAMPLES = 64
#: First continuum chunk length in τ; later chunks double.
_FIRST_CHUNK = 1.0
#: Coarsest and finest grids of the converged continuum gate times.
_FIRST_CELLS = 400
_MAX_CELLS = 12_800

_START = {"large": "large_bottom", "small": "small_top"}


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


def max_past(species: str, gates: np.ndarray, contaminant: float) -> np.ndarray:
    """Largest fraction of a continuous contaminant layer that can ever be past each gate.

    A fully segregated column holds the large in the top ``contaminant`` of the height (or the
    small in the bottom), so at most ``min(1, (1 - d) / contaminant)`` of the large can be above
    d and ``min(1, d / contaminant)`` of the small below it.
    """
    room = 1.0 - gates if species == "large" else gates
    if contaminant == 0.0:
        return np.zeros_like(gates)
    return np.minimum(1.0, room / contaminant)


def gate_times(
    gates: Any,
    *,
    species: str = "large",
    profile: Profile = "simple",
    k: float = 0.5,
    height: int = 100,
    columns: int = 10000,
    contaminant: float = 0.1,
    passed: float = 0.9,
    steps: int | None = None,
    seed: int | None = None,
    threads: int | None = None,
    seed_compat: bool = False,
    method: str = "automaton",
    closure: str = "mean_field",
    cells: int | None = None,
    scheme: str = "godunov",
    rtol: float = 5e-4,
    progress: bool | None = None,
    finite_height: bool = False,
) -> GateResult:
    """Time for a fraction ``passed`` of a contaminant layer to get past each gate height.

    Parameters
    ----------
    gates
        Gate heights d in [0, 1] (a number or a 1-D sequence, at least one).
    species
        ``"large"``: pure large layer at the bottom, rising; ``"small"``: pure small layer on
        top, sinking.
    profile
        Shear profile, as for :func:`kinsieve.simulate` (name, callable shape g(ζ), or an array
        of per-bond probabilities for the automaton / per-interface values for the continuum).
    k
        Frequency scale in [0, 1]; τ = k t / (2 height).
    height, columns
        Lattice size of the automaton. The continuum uses ``height`` only to express τ in steps.
    contaminant
        Layer thickness as a fraction of the column, in (0, 1); the automaton uses
        ``round(contaminant * height)`` rows.
    passed
        Fraction of the contaminant that must be past a gate, in (0, 1].
    steps
        Largest number of steps to run (the run stops earlier once every reachable gate is
        passed, or when nothing can move). None allows 40 t_c = 80 height / k, far longer than
        any gate needs under the built-in profiles.
    seed
        Automaton seed (drawn when None, recorded in the result).
    threads
        Automaton worker threads, 1 to ``kinsieve._core.MAX_THREADS`` = 1024 (None = all
        cores); results do not depend on it.
    seed_compat
        Use the seed script's variant of the rule (automaton).
    method
        ``"automaton"`` or ``"continuum"`` (:func:`kinsieve.continuum.solve`).
    closure, cells, scheme
        Continuum flux closure (``"mean_field"`` or ``"automaton"``), cells and scheme. With
        ``cells=None`` the resolution is converged (see ``rtol``); an integer fixes it.
    rtol
        Relative accuracy of the continuum gate times when ``cells`` is None: the grid is
        doubled from 400 cells, each pair of grids Richardson-extrapolated (the error is first
        order in the cell width), until two successive extrapolations agree within ``rtol``
        at every gate, or the grid reaches 12,800 cells (``GateResult.cells`` then says so).
        Measured, the default 5e-4 puts the times within 0.05% of the closed form (constant
        f) and of a 3200/6400-cell extrapolation (Bagnold).
    progress
        Progress bar for runs longer than a second (None: when standard error is a terminal).
    finite_height
        Continuum with ``closure="automaton"`` only: predict the automaton of ``height`` rows
        (:mod:`kinsieve.finite_depth`) instead of the N → ∞ limit.

    Returns
    -------
    GateResult
        ``steps`` and ``tau`` are NaN where a gate was not passed; ``notes`` says why.

    Examples
    --------
    >>> g = gate_times([0.3, 0.5], species="small", height=50, columns=512, seed=1)
    >>> bool(g.tau[0] < g.tau[1])
    True
    """
    gates_arr = _gate_heights(gates)
    species = _validate.choice("species", species, SPECIES)
    method = _validate.choice("method", method, METHODS)
    k = _validate.fraction("k", k)
    height = _validate.size("height", height, minimum=2)
    columns = _validate.size("columns", columns, minimum=1)
    contaminant = _validate.fraction("contaminant", contaminant)
    if not 0.0 < contaminant < 1.0:
        raise ValueError(f"contaminant must lie strictly between 0 and 1, got {contaminant}")
    passed = _validate.fraction("passed", passed)
    if passed == 0.0:
        raise ValueError("passed must lie in (0, 1], got 0.0")
    seed_compat = _validate.flag("seed_compat", seed_compat)
    progress = _validate.optional_flag("progress", progress)
    finite_height = _validate.flag("finite_height", finite_height)
    if finite_height and (method != "continuum" or closure != "automaton"):
        raise ValueError(
            'finite_height=True needs method="continuum" and closure="automaton" (the '
            "finite-depth model corrects the automaton's own current; the automaton itself "
            f'has {height} rows already); got method="{method}", closure="{closure}"'
        )
    n_threads = _validate.threads(threads)
    if steps is None:
        steps_limit = steps_for_length(GATE_RUN_LENGTH, k, height)
    else:
        steps_limit = _validate.steps(steps)
    if method == "automaton":
        return _automaton(
            gates_arr,
            species=species,
            profile=profile,
            k=k,
            height=height,
            columns=columns,
            contaminant=contaminant,
            passed=passed,
            steps_limit=steps_limit,
            seed=_validate.seed(seed),
            threads=n_threads,
            seed_compat=seed_compat,
            progress=progress,
        )
    if k == 0.0:
        raise ValueError("the continuum needs k > 0 (τ = k t / 2N sets its time)")
    if cells is not None:
        cells = _validate.integer("cells", cells, minimum=2)
    rtol = _validate.real("rtol", rtol)
    if not 0.0 < rtol < 1.0:
        raise ValueError(f"rtol must lie strictly between 0 and 1, got {rtol}")
    return _continuum(
        gates_arr,
        species=species,
        profile=profile,
        k=k,
        height=height,
        columns=columns,
        contaminant=contaminant,
        passed=passed,
        steps_limit=steps_limit,
        closure=closure,
        cells=cells,
        scheme=scheme,
        rtol=rtol,
        progress=progress,
        model_height=height if finite_height else None,
    )


def _gate_heights(gates: Any) -> np.ndarray:
    array = _validate.finite_array("gates", np.atleast_1d(gates))
    if array.ndim != 1 or array.size == 0:
        raise ValueError(f"gates must be a number or a non-empty 1-D sequence, got {array.shape}")
    bad = np.flatnonzero((array < 0.0) | (array > 1.0))
    if bad.size:
        raise ValueError(f"gate heights must lie in [0, 1]; gates[{bad[0]}] = {array[bad[0]]:g}")
    return array


def _automaton(
    gates: np.ndarray,
    *,
    species: str,
    profile: Profile,
    k: float,
    height: int,
    columns: int,
    contaminant: float,
    passed: float,
    steps_limit: int,
    seed: int,
    threads: int | None,
    seed_compat: bool,
    progress: bool | None,
) -> GateResult:
    _core.check_shape(height, columns)
    _core.check_run_memory(
        height,
        columns,
        steps=steps_limit,
        record_every=max(steps_limit, 1),
        gates=gates.size,
        threads=threads,
    )
    probabilities = bond_probabilities(profile, k, height, seed_compat)
    began = time.perf_counter()
    with progress_bar(steps_limit, f"gates ({species})", progress) as callback:
        out = _core.simulate(
            height,
            columns,
            np.ascontiguousarray(probabilities),
            start=_START[species],
            fraction=contaminant,
            seed=seed,
            steps=steps_limit,
            record_every=max(steps_limit, 1),
            parity_offset=1 if seed_compat else 0,
            threads=threads,
            gate_heights=np.ascontiguousarray(gates),
            gate_passed=passed,
            progress=callback,
        )
    elapsed = time.perf_counter() - began
    reached = np.asarray(out.gate_steps)
    reachable = np.asarray(out.gate_reachable, dtype=bool)
    step_times = np.where(reached >= 0, reached.astype(np.float64), np.nan)
    layer_rows = int(np.round(contaminant * height))
    return _result(
        gates,
        step_times,
        k * step_times / (2.0 * height),
        reachable,
        stop=out.stop,
        limit_text=f"{steps_limit} steps (τ = {k * steps_limit / (2 * height):.3g})",
        layer_text=f"a layer of {layer_rows} of {height} rows",
        species=species,
        profile=describe(profile),
        k=k,
        height=height,
        columns=columns,
        contaminant=contaminant,
        passed=passed,
        method="automaton",
        closure=None,
        scheme=None,
        cells=None,
        seed=seed,
        seed_compat=seed_compat,
        steps_limit=steps_limit,
        steps_taken=float(out.steps_taken),
        elapsed=elapsed,
        threads=threads,
        kernel=out.kernel,
    )


def _notes(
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
    notes = []
    unreachable = gates[~reachable]
    if unreachable.size:
        notes.append(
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
        notes.append(f"gate(s) d = {_list(missing)}: {why}")
    return tuple(notes)


def _list(values: np.ndarray) -> str:
    return ", ".join(f"{v:g}" for v in values)


# --- continuum -----------------------------------------------------------------------------


def layer_profile(species: str, contaminant: float, cells: int) -> np.ndarray:
    """Cell averages of φ for a contaminant layer on ``cells`` equal cells of [0, 1].

    ``species="large"``: φ = 0 below ``contaminant``, 1 above; ``"small"``: φ = 1 above
    ``1 - contaminant``, 0 below. A cell cut by the interface holds its exact fraction.
    """
    edges = np.linspace(0.0, 1.0, cells + 1)
    if species == "large":
        large = np.clip(np.minimum(edges[1:], contaminant) - edges[:-1], 0.0, None) * cells
        return 1.0 - np.clip(large, 0.0, 1.0)
    level = 1.0 - contaminant
    small = np.clip(edges[1:] - np.maximum(edges[:-1], level), 0.0, None) * cells
    return np.clip(small, 0.0, 1.0)


def fraction_past(phi: np.ndarray, gates: np.ndarray, species: str) -> np.ndarray:
    """Fraction of the contaminant past each gate, from cell averages on equal cells.

    Parameters
    ----------
    phi : (n_times, cells) array
        Cell averages of the small-particle fraction on equal cells of [0, 1].
    gates : (n_gates,) array
        Gate heights.
    species
        ``"large"``: the large (1 - φ) above d; ``"small"``: the small (φ) below d.

    Returns
    -------
    (n_times, n_gates) array
        Past amount divided by the total amount of that species (piecewise-constant cells,
        the cell containing d split exactly).
    """
    phi = np.atleast_2d(np.asarray(phi, dtype=np.float64))
    cells = phi.shape[1]
    amount = phi if species == "small" else 1.0 - phi
    below = np.concatenate(
        [np.zeros((amount.shape[0], 1)), np.cumsum(amount, axis=1) / cells], axis=1
    )
    position = np.asarray(gates) * cells
    index = np.minimum(np.floor(position).astype(int), cells - 1)
    partial = (position - index) / cells
    under = below[:, index] + amount[:, index] * partial
    total = below[:, -1:]
    past = under if species == "small" else total - under
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, past / total, 0.0)


def first_crossing(tau: np.ndarray, values: np.ndarray, level: float) -> float:
    """First τ at which ``values`` reaches ``level``, linear between samples; NaN if never."""
    hit = np.flatnonzero(values >= level)
    if hit.size == 0:
        return float("nan")
    i = int(hit[0])
    if i == 0:
        return float(tau[0])
    v0, v1 = values[i - 1], values[i]
    weight = (level - v0) / (v1 - v0) if v1 > v0 else 1.0
    return float(tau[i - 1] + weight * (tau[i] - tau[i - 1]))


def _continuum(gates: np.ndarray, *, cells: int | None, rtol: float, **options: Any) -> GateResult:
    """Continuum gate times on ``cells`` cells, or converged to ``rtol`` when it is None.

    The gate time's error is first order in the cell width (measured: it halves with every
    doubling of the grid), so ``2 t(2n) - t(n)`` removes it; the grid doubles until two
    successive extrapolations agree within ``rtol`` everywhere (NaN gates must agree too).
    """
    if cells is not None:
        return _continuum_on(gates, cells=cells, **options)
    began = time.perf_counter()
    coarse = _continuum_on(gates, cells=_FIRST_CELLS, **options)
    previous = None
    n = _FIRST_CELLS
    while True:
        n *= 2
        fine = _continuum_on(gates, cells=n, **options)
        estimate = 2.0 * fine.tau - coarse.tau
        if previous is not None and (_agree(estimate, previous, rtol) or n >= _MAX_CELLS):
            break
        previous, coarse = estimate, fine
    tau = np.maximum(estimate, 0.0)
    return dataclasses.replace(
        fine,
        tau=readonly(tau),
        steps=readonly(tau * 2.0 * fine.height / fine.k),
        elapsed=time.perf_counter() - began,
    )


def _agree(a: np.ndarray, b: np.ndarray, rtol: float) -> bool:
    """True when the two estimates agree within ``rtol`` at every gate, NaN with NaN."""
    same_nan = np.array_equal(np.isnan(a), np.isnan(b))
    ok = np.isfinite(a)
    return same_nan and bool(np.all(np.abs(a[ok] - b[ok]) <= rtol * np.abs(a[ok])))


def _continuum_on(
    gates: np.ndarray,
    *,
    species: str,
    profile: Profile,
    k: float,
    height: int,
    columns: int,
    contaminant: float,
    passed: float,
    steps_limit: int,
    closure: str,
    cells: int,
    scheme: str,
    progress: bool | None,
    model_height: int | None,
) -> GateResult:
    from . import continuum

    def solve(phi: np.ndarray, taus: np.ndarray) -> np.ndarray:
        # The solver starts from ``init`` at τ = 0: ask for times relative to the chunk start.
        if model_height is not None:
            # A finite-depth mean is not a state to restart from: solve from the layer itself.
            return _finite_depth_from_start(taus)
        sol = continuum.solve(
            phi0=contaminant,
            profile=profile,
            k=k,
            cells=cells,
            tau=taus - taus[0],
            scheme=scheme,
            closure=closure,
            init=phi,
        )
        return np.asarray(sol.phi)

    def _finite_depth_from_start(taus: np.ndarray) -> np.ndarray:
        times = taus if taus[0] == 0.0 else np.concatenate([[0.0], taus])
        sol = continuum.solve(
            phi0=contaminant,
            profile=profile,
            k=k,
            cells=cells,
            tau=times,
            scheme=scheme,
            closure=closure,
            init=layer_profile(species, contaminant, cells),
            height=model_height,
        )
        return np.asarray(sol.phi)[times.size - taus.size :]

    began = time.perf_counter()
    tau_limit = k * steps_limit / (2.0 * height)
    reachable = max_past(species, gates, contaminant) >= passed * (1.0 - 1e-12)
    tau_hit = np.full(gates.shape, np.nan)
    state = layer_profile(species, contaminant, cells)
    start_past = fraction_past(state, gates, species)[0]
    tau_hit[reachable & (start_past >= passed)] = 0.0
    now, chunk = 0.0, _FIRST_CHUNK
    frozen = False
    with progress_bar(steps_limit, f"continuum gates ({species})", progress) as callback:
        while np.any(reachable & np.isnan(tau_hit)) and now < tau_limit and not frozen:
            end = min(now + chunk, tau_limit)
            taus = np.linspace(now, end, _CHUNK_SAMPLES + 1)
            phi = solve(state, taus)
            # The solver returns a settled column bit for bit: nothing will cross any more.
            frozen = bool(np.all(phi == phi[0]))
            past = fraction_past(phi, gates, species)
            for g in np.flatnonzero(reachable & np.isnan(tau_hit)):
                tau_hit[g] = _refined_crossing(
                    taus, phi, past[:, g], gates[g], species, passed, solve
                )
            state = phi[-1]
            now, chunk = end, 2.0 * chunk
            if callback is not None:
                callback(min(steps_limit, round(now * 2 * height / k)), steps_limit)
    elapsed = time.perf_counter() - began
    step_times = tau_hit * 2.0 * height / k
    if not np.any(reachable & np.isnan(tau_hit)):
        stop = "gates_settled"
    else:
        stop = "frozen" if frozen else "completed"
    return _result(
        gates,
        step_times,
        tau_hit,
        reachable,
        stop=stop,
        limit_text=f"τ = {tau_limit:.3g} ({steps_limit} steps)",
        layer_text=f"a layer of thickness {contaminant:g}",
        species=species,
        profile=describe(profile),
        k=k,
        height=height,
        columns=columns,
        contaminant=contaminant,
        passed=passed,
        method="continuum",
        closure=closure,
        scheme=scheme,
        cells=cells,
        seed=None,
        seed_compat=False,
        steps_limit=steps_limit,
        steps_taken=now * 2.0 * height / k,
        elapsed=elapsed,
        threads=None,
        kernel=None,
    )


def _result(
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


def _refined_crossing(
    taus: np.ndarray,
    phi: np.ndarray,
    past: np.ndarray,
    gate: float,
    species: str,
    passed: float,
    solve: Callable[[np.ndarray, np.ndarray], np.ndarray],
) -> float:
    """Crossing time, bracketed on the coarse samples then resolved on a finer grid."""
    hit = np.flatnonzero(past >= passed)
    if hit.size == 0:
        return float("nan")
    i = int(hit[0])
    if i == 0:
        return float(taus[0])
    fine = np.linspace(taus[i - 1], taus[i], _REFINE_SAMPLES + 1)
    fine_phi = solve(phi[i - 1], fine)
    values = fraction_past(fine_phi, np.array([gate]), species)[:, 0]
    return first_crossing(fine, values, passed)


__all__ = ["GateResult", "fraction_past", "gate_times", "layer_profile", "max_past"]
