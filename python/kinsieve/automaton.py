"""The segregation automaton: :func:`simulate`, :func:`initial_lattice` and the :class:`Run`."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _core, _validate, plotting
from ._arrays import readonly
from ._progress import progress_bar
from ._repr import summary
from .profiles import Profile, bond_probabilities, describe, display_name

if TYPE_CHECKING:
    from matplotlib.axes import Axes

INIT_NAMES = ("balanced", "layered")
#: Run length, in units of t_c = 2N/k, of a profile the seed script does not know.
CUSTOM_RUN_LENGTH = 3.0


@dataclass(frozen=True, eq=False)
class Run:
    """The record of one automaton run.

    Attributes
    ----------
    phi : (n_records, height) float64
        Fraction of small particles in each row (row 0 = bottom) at each record.
    steps : (n_records,) int64
        Step (half-step) of each record; 0 is the initial state.
    tau : (n_records,) float64
        ``k * steps / (2 * height)``: the thesis's t / t_c, the continuum's time.
    zeta : (height,) float64
        Row-centre heights ``(i + 0.5) / height``.
    lattice : (height, columns) uint8 or None
        Final state (1 = small), only with ``keep_lattice=True``.
    probabilities : (height - 1,) float64
        Swap probability of each bond (bond i joins rows i and i + 1).
    height, columns : int
        Lattice size.
    phi0 : float
        Requested fraction of small particles.
    phi0_realised : float
        Fraction actually placed (the initialiser keeps margins exact, see the README).
    profile : str
        Profile name, or the callable's name, or ``"array"``.
    k : float
        Frequency scale; sets τ.
    init : str
        ``"balanced"``, ``"layered"`` or ``"array"``.
    seed : int
        Seed used (drawn when ``None`` was passed).
    seed_compat : bool
        Whether the seed script's rule was used.
    record_every : int
        Steps between records.
    steps_planned : int
        Steps the run was asked for.
    steps_taken : int
        Steps actually computed.
    stopped_early : bool
        True when the run stopped because no column could change any more; the remaining
        records then repeat the final state, which is exact.
    elapsed : float
        Wall-clock seconds of the run (initialiser included).
    threads : int or None
        Worker threads (None = all cores).
    kernel : str
        The automaton kernel that ran (``"scalar"``, ``"avx2"`` or ``"avx512"``); every kernel
        gives the same result. The environment variable ``KINSIEVE_KERNEL`` forces one.
    """

    phi: np.ndarray
    steps: np.ndarray
    tau: np.ndarray
    zeta: np.ndarray
    lattice: np.ndarray | None
    probabilities: np.ndarray
    height: int
    columns: int
    phi0: float
    phi0_realised: float
    profile: str
    k: float
    init: str
    seed: int
    seed_compat: bool
    record_every: int
    steps_planned: int
    steps_taken: int
    stopped_early: bool
    elapsed: float
    threads: int | None
    kernel: str

    def __repr__(self) -> str:
        return summary(
            self,
            (
                "profile",
                "height",
                "columns",
                "phi0_realised",
                "k",
                "init",
                "seed",
                "steps_taken",
                "stopped_early",
                "phi",
            ),
        )

    def plot(self, ax: Axes | None = None, **kwargs: Any) -> Axes:
        """φ over (τ, ζ) as recorded (:func:`kinsieve.plotting.phi_map`), thesis style; returns the
        Axes (accepts ``ax=``)."""
        title = f"{display_name(self.profile)}, φ0 = {self.phi0_realised:.2f}, k = {self.k:g}"
        kwargs.setdefault("title", title)
        return plotting.phi_map(self.tau, self.zeta, self.phi, ax=ax, **kwargs)


def default_steps(profile: Profile, k: float, height: int) -> int:
    """The seed script's run length for ``profile``: 1.5, 3, 2.5, 2.5 t_c for simple, Bagnold,
    linear, shear band (one t_c for plug, three for custom profiles), with t_c = 2 height / k."""
    length = _core.seed_run_length(profile) if isinstance(profile, str) else CUSTOM_RUN_LENGTH
    return steps_for_length(length, k, height)


def steps_for_length(length: float, k: float, height: int) -> int:
    """Steps of a run ``length`` t_c long (t_c = 2 height / k), refused with a ValueError that
    names ``k`` and ``steps`` when that is beyond the 2**63 - 1 steps a run can take."""
    if k == 0.0:
        raise ValueError("k = 0 sets no time scale; pass steps= explicitly")
    steps = length * 2 * height / k
    if not steps < _core.MAX_STEPS:
        raise ValueError(
            f"k = {k:g} makes the default run of {length:g} t_c {steps:.3g} steps long, more "
            f"than a run can take (2**63 - 1); raise k or pass steps= explicitly"
        )
    return round(steps)


def _start(init: object, height: int, columns: int) -> tuple[str, np.ndarray | None]:
    """Name the start for the core; an array start is checked and converted."""
    if isinstance(init, str):
        return _validate.choice("init", init, INIT_NAMES), None
    if init is None:
        raise TypeError("init must be 'balanced', 'layered' or a (height, columns) array")
    return "array", _validate.binary_lattice(init, height, columns)


def initial_lattice(
    height: int,
    columns: int,
    *,
    phi0: float = 0.5,
    init: str = "balanced",
    seed: int | None = None,
    progress: bool | None = None,
) -> np.ndarray:
    """The starting lattice as a ``(height, columns)`` uint8 array (row 0 = bottom, 1 = small).

    Ctrl-C stops a long balanced initialiser (KeyboardInterrupt).

    Parameters
    ----------
    height, columns
        Lattice size (height ≥ 2, columns ≥ 1).
    phi0
        Fraction of small particles, in [0, 1].
    init
        ``"balanced"``: every row holds exactly ``round(phi0 * columns)`` small particles and
        every column ``round(phi0 * height)`` (when these totals agree; otherwise the nearest
        margins with equal totals: rows and columns differ by at most one), otherwise uniformly
        random (Curveball trades). ``"layered"``: pure small in the top ``round(phi0 * height)``
        rows, pure large below.
    seed
        Seed of the balanced initialiser (drawn when None).
    progress
        Show a progress bar of the Curveball rounds when they take longer than a second
        (None: when stderr is a terminal).
    """
    height = _validate.size("height", height, minimum=2)
    columns = _validate.size("columns", columns, minimum=1)
    phi0 = _validate.fraction("phi0", phi0)
    kind = _validate.choice("init", init, INIT_NAMES)
    progress = _validate.optional_flag("progress", progress)
    _core.check_shape(height, columns)
    _core.check_run_memory(height, columns, steps=0, record_every=1, keep_lattice=True)
    with progress_bar(None, "initial lattice", progress, unit="round") as callback:
        return _core.initial_lattice(
            height,
            columns,
            start=kind,
            fraction=phi0,
            seed=_validate.seed(seed),
            progress=callback,
        )


def simulate(
    height: int,
    columns: int,
    *,
    phi0: float = 0.5,
    profile: Profile = "simple",
    k: float = 0.5,
    steps: int | None = None,
    init: str | np.ndarray = "balanced",
    seed: int | None = None,
    record_every: int = 1,
    threads: int | None = None,
    seed_compat: bool = False,
    keep_lattice: bool = False,
    progress: bool | None = None,
) -> Run:
    """Run the half-step checkerboard segregation automaton.

    Every column is an independent 1-D system. At step t, column x tries the row pairs
    (2i, 2i+1) when x + t is even and (2i+1, 2i+2) otherwise; a small particle above a large
    one swaps with it with the bond's probability f(ζ) = k g(ζ).

    Parameters
    ----------
    height, columns
        Rows per column (≥ 2) and number of columns (≥ 1, the ensemble size).
    phi0
        Fraction of small particles in [0, 1] (ignored for an array ``init``).
    profile
        ``"plug"``, ``"simple"``, ``"linear"``, ``"bagnold"``, ``"shear_band"``, a vectorised
        shape ``g(zeta)`` (f = k g), or an array of ``height - 1`` bond probabilities.
    k
        Frequency scale in [0, 1]; τ = k t / (2 height).
    steps
        Steps (half-steps) to run; None uses the seed script's run length for the profile.
    init
        ``"balanced"``, ``"layered"`` (small on top) or a ``(height, columns)`` array of 0/1.
    seed
        Non-negative integer below 2**64; None draws one (recorded in the result).
        The result does not depend on ``threads``.
    record_every
        Record φ every this many steps (and at the first and last step).
    threads
        Worker threads, 1 to ``kinsieve._core.MAX_THREADS`` = 1024 (None = all cores). A
        pool is started once per thread count and reused by later calls.
    seed_compat
        Reproduce the seed script's rule: f on ``linspace(0, 1, height)`` at the upper row of
        each pair, the top bond never tried, the seed's column/step parity.
    keep_lattice
        Return the final lattice in ``Run.lattice``.
    progress
        Show a progress bar for runs longer than a second, and one for the Curveball rounds of
        a balanced start that take longer (None: when stderr is a terminal).

    Returns
    -------
    Run
    """
    height = _validate.size("height", height, minimum=2)
    columns = _validate.size("columns", columns, minimum=1)
    phi0 = _validate.fraction("phi0", phi0)
    k = _validate.fraction("k", k)
    seed_compat = _validate.flag("seed_compat", seed_compat)
    keep_lattice = _validate.flag("keep_lattice", keep_lattice)
    progress = _validate.optional_flag("progress", progress)
    _core.check_shape(height, columns)
    probabilities = bond_probabilities(profile, k, height, seed_compat)
    steps = default_steps(profile, k, height) if steps is None else _validate.steps(steps)
    record_every = _validate.integer(
        "record_every", record_every, minimum=1, maximum=_validate.UINT64_MAX
    )
    n_threads = _validate.threads(threads)
    seed = _validate.seed(seed)
    kind, array = _start(init, height, columns)
    _core.check_run_memory(
        height,
        columns,
        steps=steps,
        record_every=record_every,
        keep_lattice=keep_lattice,
        threads=n_threads,
    )
    began = time.perf_counter()
    with (
        progress_bar(None, "initial lattice", progress, unit="round") as init_callback,
        progress_bar(steps, "automaton", progress) as callback,
    ):
        out = _core.simulate(
            height,
            columns,
            np.ascontiguousarray(probabilities),
            start=kind,
            fraction=phi0,
            seed=seed,
            steps=steps,
            record_every=record_every,
            parity_offset=1 if seed_compat else 0,
            threads=n_threads,
            lattice=array,
            keep_lattice=keep_lattice,
            progress=callback,
            init_progress=init_callback,
        )
    elapsed = time.perf_counter() - began
    counts = out["row_counts"]
    record_steps = out["steps"]
    return Run(
        phi=readonly(counts / columns),
        steps=readonly(record_steps),
        tau=readonly(k * record_steps / (2.0 * height)),
        zeta=readonly((np.arange(height) + 0.5) / height),
        lattice=readonly(out["lattice"]) if keep_lattice else None,
        probabilities=readonly(probabilities),
        height=height,
        columns=columns,
        phi0=phi0,
        phi0_realised=float(counts[0].sum()) / (height * columns),
        profile=describe(profile),
        k=k,
        init=kind,
        seed=seed,
        seed_compat=seed_compat,
        record_every=record_every,
        steps_planned=steps,
        steps_taken=int(out["steps_taken"]),
        stopped_early=out["stop"] == "frozen",
        elapsed=elapsed,
        threads=n_threads,
        kernel=str(out["kernel"]),
    )
