"""The segregation automaton: :func:`simulate` and :func:`initial_lattice`."""

from __future__ import annotations

import dataclasses
import json
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from . import _core, _io, _validate
from ._arrays import readonly
from ._calling import spec_of
from ._io import target_path, write_bytes_with
from ._progress import progress_bar
from .profiles import describe
from .run import Run
from .spec import (
    CUSTOM_RUN_LENGTH,
    INIT_NAMES,
    RunSpec,
    default_steps,
    steps_for_length,
)
from .timescale import tau_of_steps

__all__ = [
    "CUSTOM_RUN_LENGTH",
    "INIT_NAMES",
    "Automaton",
    "Run",
    "RunSpec",
    "default_steps",
    "initial_lattice",
    "simulate",
    "steps_for_length",
]


def initial_lattice(
    *spec: Any,
    threads: int | None = None,
    progress: bool | None = None,
    **fields: Any,
) -> np.ndarray:
    """The starting lattice of a run as a ``(height, columns)`` uint8 array (row 0 = bottom,
    1 = small; for a mixture run, species indices, 0 = smallest): the start :func:`simulate`
    builds for the same spec.

    ``initial_lattice(spec)``, ``initial_lattice(spec, seed=3)``,
    ``initial_lattice(20, 64, phi0=0.3)`` and ``initial_lattice(height=20, columns=64,
    phi0=0.3)`` are the same call (see :mod:`kinsieve._calling`): a
    :class:`~kinsieve.RunSpec`, or its fields. Only the start's fields (``height``,
    ``columns``, ``phi0``, ``init``, ``seed``, ``fractions``) make the lattice; the others are
    checked as every spec's are.

    Ctrl-C stops a long balanced initialiser (KeyboardInterrupt).

    Parameters
    ----------
    spec
        A RunSpec, or its fields positionally (``height, columns, phi0, ...``).
    height, columns
        Lattice size (height ≥ 2, columns ≥ 1).
    phi0
        Fraction of small particles, in [0, 1] (None: 0.5).
    init
        ``"balanced"``: every row holds exactly ``round(phi0 * columns)`` small particles and
        every column ``round(phi0 * height)`` (when these totals agree; otherwise the nearest
        margins with equal totals: rows and columns differ by at most one), otherwise uniformly
        random (Curveball trades). ``"layered"``: pure small in the top ``round(phi0 * height)``
        rows, pure large below. A given lattice is returned as it is.
        With ``fractions`` (a mixture of S sizes, smallest first), ``"balanced"`` puts exactly
        ``n_j`` of species j in every row (``n_j`` from rounding the cumulative shares over the
        columns) and ``floor`` or ``ceil`` of ``height * n_j / columns`` in every column
        (exactly that where it is an integer for every j), otherwise uniformly random among
        what trades of species pairs between rows and between columns reach;
        ``"layered"`` is sorted by size, smallest on top. Two fractions ``(a, 1 - a)`` give
        the start of ``phi0=a`` (with species indices: 0 = small).
    seed
        Seed of the balanced initialiser (drawn when None).
    fractions
        Shares of S species, smallest first, summing to 1 (replaces ``phi0``; see
        :class:`~kinsieve.RunSpec`).
    threads
        Worker threads of the balanced initialiser (None = all cores); the lattice does not
        depend on it.
    progress
        Show a progress bar of the Curveball rounds when they take longer than a second
        (None: when stderr is a terminal).
    """
    run = spec_of(RunSpec, spec, fields)
    threads = _validate.threads(threads)
    progress = _validate.optional_flag("progress", progress)
    run = _seeded(run)
    _core.check_run_memory(
        run.height, run.columns, steps=0, record_every=1, keep_lattice=True, species=run.n_species
    )
    with progress_bar(None, "initial lattice", progress, unit="round") as callback:
        return _core.initial_lattice(run.core_spec, threads=threads, progress=callback)


def _seeded(spec: RunSpec) -> RunSpec:
    """``spec`` with its seed drawn if it has none."""
    return (
        spec if spec.seed is not None else spec.filled(seed=_validate.seed(None), steps=spec.steps)
    )


def simulate(
    *spec: Any,
    threads: int | None = None,
    keep_lattice: bool = False,
    progress: bool | None = None,
    **fields: Any,
) -> Run:
    """Run the half-step checkerboard segregation automaton.

    ``simulate(spec)`` runs a :class:`~kinsieve.RunSpec`; ``simulate(spec, steps=5)`` runs it
    with those fields replaced (checked again); ``simulate(20, 64, **fields)`` and
    ``simulate(height=20, columns=64, **fields)`` make the spec from its fields (positionally
    in the spec's field order, or by keyword: ``phi0``, ``profile``, ``k``, ``init``,
    ``seed``, ``steps``, ``record_every``, ``seed_compat``, ``remix``, ``fractions``,
    ``sieve``) and run it (see :mod:`kinsieve._calling`). ``threads``, ``keep_lattice`` and
    ``progress`` are no part of the spec: they are keywords of ``simulate`` only.

    Every column is an independent 1-D system. At step t, column x tries the row pairs
    (2i, 2i+1) when x + t is even and (2i+1, 2i+2) otherwise; a small particle above a large
    one swaps with it with the bond's probability f(ζ) = k g(ζ).

    Parameters
    ----------
    spec
        A RunSpec, or its fields positionally (``height, columns, phi0, profile, ...``).
    height, columns
        Rows per column (≥ 2) and number of columns (≥ 1, the ensemble size).
    phi0
        Fraction of small particles in [0, 1] (None: 0.5; ignored for an array ``init``; a
        mixture run gives ``fractions`` instead, and giving both is a ValueError).
    profile
        ``"plug"``, ``"simple"``, ``"linear"``, ``"bagnold"``, ``"shear_band"``, a vectorised
        shape ``g(zeta)`` (f = k g), or an array of ``height - 1`` bond probabilities.
    k
        Frequency scale in [0, 1]; τ = k t / (2 height).
    steps
        Steps (half-steps) to run; None uses the seed script's run length for the profile.
    init
        ``"balanced"``, ``"layered"`` (small on top) or a ``(height, columns)`` array of 0/1
        (of species indices 0 to S - 1 for a mixture run).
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
    remix
        Diffusive remixing q in [0, 1] (default 0, the thesis's rule bit for bit): on a tried
        bond a large particle above a small one swaps with probability q and a small one above
        a large one with f + q; f + q > 1 at some bond is a ValueError naming ``remix``. The
        long-time profile is then the exact canonical one of
        :func:`kinsieve.exact.remix_stationary`.
    fractions
        A mixture run of S = ``len(fractions)`` sizes (2 to ``kinsieve._core.MAX_SPECIES``),
        species 0 the smallest: the share of each, summing to 1 (to 1e-12); replaces
        ``phi0``. A smaller species u above a larger l swaps with probability
        f · sieve[u][l] + q, a larger above a smaller with q. ``Run.fractions`` holds each
        species' row fractions, ``Run.lattice`` and an array ``init`` species indices, and
        ``Run.phi0`` is ``fractions[0]``, the share of the smallest species.
        ``fractions=(a, 1 - a)`` gives the φ records of ``phi0=a`` bit for bit. Gates time
        small and large only: with S > 2 they are a ValueError.
    sieve
        ``S × S`` sieve of a mixture run (None: all ones); see :class:`~kinsieve.RunSpec`.
    keep_lattice
        Return the final lattice in ``Run.lattice``.
    progress
        Show a progress bar for runs longer than a second, and one for the Curveball rounds of
        a balanced start that take longer (None: when stderr is a terminal).

    Returns
    -------
    Run
        Its ``spec`` reproduces it: ``simulate(run.spec) == run``.

    Ctrl-C stops the run with KeyboardInterrupt at a chunk boundary; ``exc.partial`` is the Run
    of the records taken so far, its ``spec`` that of the shorter run they are (``steps`` =
    the last step recorded), so ``simulate(exc.partial.spec) == exc.partial``. It holds the
    lattice (``keep_lattice``) only when the run stopped on that record.
    """
    run_spec = spec_of(RunSpec, spec, fields)
    label = _profile_label(run_spec, spec, fields)
    keep_lattice = _validate.flag("keep_lattice", keep_lattice)
    progress = _validate.optional_flag("progress", progress)
    n_threads = _validate.threads(threads)
    run_spec = run_spec.concrete()
    steps = run_spec.run_steps()
    _core.check_run_memory(
        run_spec.height,
        run_spec.columns,
        steps=steps,
        record_every=run_spec.record_every,
        keep_lattice=keep_lattice,
        threads=n_threads,
        species=run_spec.n_species,
    )
    began = time.perf_counter()
    automaton = Automaton._start(run_spec, n_threads, progress)
    return automaton._advance(
        steps, run_spec.record_every, label=label, began=began, keep_lattice=keep_lattice
    )


#: Where ``profile`` is among a RunSpec's positional fields.
_PROFILE_POSITION = [f.name for f in dataclasses.fields(RunSpec)].index("profile")


def _profile_label(spec: RunSpec, args: tuple[Any, ...], fields: dict[str, Any]) -> str:
    """The run's profile label: the name of the profile as the call gave it (a callable's
    name survives, though the spec keeps its bond probabilities)."""
    given = fields.get("profile")
    if given is None and len(args) > _PROFILE_POSITION:
        given = args[_PROFILE_POSITION]
    return describe(spec.profile_argument() if given is None else given)


def _run(
    result: _core.RunResult,
    spec: RunSpec,
    label: str,
    began: float,
    threads: int | None,
    steps: int,
    realised: float,
    lattice: np.ndarray | None,
    probabilities: np.ndarray,
) -> Run:
    """The Run of a core result for ``spec`` (a straight run, or the tail of one)."""
    height, columns, k = spec.height, spec.columns, spec.k
    record_steps = result.steps
    species = result.species_counts
    fractions = None if species is None else readonly(species / columns)
    return Run(
        # a mixture's φ is its smallest species' fraction, as recorded
        phi=readonly(result.row_counts / columns) if fractions is None else fractions[:, 0],
        steps=readonly(record_steps),
        tau=readonly(tau_of_steps(record_steps, k, height)),
        zeta=readonly((np.arange(height) + 0.5) / height),
        lattice=None if lattice is None else readonly(lattice),
        probabilities=readonly(probabilities),
        phi0_realised=realised,
        profile=label,
        steps_planned=steps,
        steps_taken=int(result.steps_taken),
        stopped_early=result.stop == "frozen",
        elapsed=time.perf_counter() - began,
        threads=threads,
        kernel=result.kernel,
        spec=spec,
        species_fractions=fractions,
    )


@contextmanager
def _partial_runs(convert: Callable[[_core.RunResult], Run]) -> Iterator[None]:
    """Turn the core result attached to an interrupt (``exc.partial``) into a :class:`Run`."""
    try:
        yield
    except BaseException as err:
        partial = getattr(err, "partial", None)
        if isinstance(partial, _core.RunResult):
            err.partial = convert(partial)  # type: ignore[attr-defined]
        raise


class Automaton:
    """An automaton that keeps its state: advance it in parts, save it, load it, go on.

    ``Automaton(spec)``, ``Automaton(spec, seed=3)``, ``Automaton(20, 64, **fields)`` and
    ``Automaton(height=20, columns=64, **fields)`` (a :class:`~kinsieve.RunSpec`, or its
    fields; see :mod:`kinsieve._calling`) build the start; a seed of None is drawn now and
    recorded in :attr:`spec`. The spec's ``steps`` and ``record_every`` play no part:
    :meth:`advance` says how far to go. Advancing in parts gives, bit for bit, the lattice and
    records of one straight run (see :meth:`advance`), on any number of threads, across
    :meth:`save` and :meth:`load`, and across pickling.

    Parameters
    ----------
    spec
        The run's spec, or its fields positionally (``height, columns, phi0, ...``).
    threads
        Worker threads for the start and :meth:`advance` (None = all cores); not part of the
        state, since results do not depend on it.
    progress
        Progress bars for the balanced initialiser and for long advances (None: when stderr
        is a terminal).
    """

    def __init__(
        self,
        *spec: Any,
        threads: int | None = None,
        progress: bool | None = None,
        **fields: Any,
    ) -> None:
        run = spec_of(RunSpec, spec, fields)
        threads = _validate.threads(threads)
        progress = _validate.optional_flag("progress", progress)
        run = _seeded(run)
        _core.check_run_memory(
            run.height, run.columns, steps=0, record_every=1, species=run.n_species
        )
        self._build(run, threads, progress)

    @classmethod
    def _start(cls, spec: RunSpec, threads: int | None, progress: bool | None) -> Automaton:
        """The automaton of a checked ``spec`` with its seed drawn (what :func:`simulate`
        runs, its checks done already)."""
        automaton = cls.__new__(cls)
        automaton._build(spec, threads, progress)
        return automaton

    def _build(self, spec: RunSpec, threads: int | None, progress: bool | None) -> None:
        """Build the start of ``spec`` (seeded) in the core."""
        self._spec, self._threads, self._progress = spec, threads, progress
        self._watching: _GateWatch | None = None
        with progress_bar(None, "initial lattice", progress, unit="round") as callback:
            self._core = _core.Automaton(spec.core_spec, threads=threads, progress=callback)

    @property
    def spec(self) -> RunSpec:
        """The spec the automaton was made from, its seed filled in."""
        return self._spec

    @property
    def step(self) -> int:
        """Steps taken since the start (a chunk boundary after an interrupt)."""
        return self._core.step

    @property
    def phi(self) -> np.ndarray:
        """``(height,)`` fraction of small particles in each row now (row 0 = bottom)."""
        return readonly(self._core.row_counts() / self._spec.columns)

    @property
    def fractions(self) -> np.ndarray:
        """``(S, height)`` fraction of each species in each row now, smallest first (S = 2,
        small and large, for a binary run)."""
        return readonly(self._core.species_counts() / self._spec.columns)

    @property
    def lattice(self) -> np.ndarray:
        """A copy of the lattice now, ``(height, columns)`` uint8: 1 = small for a binary run,
        species indices (0 = smallest) for a mixture run."""
        return self._core.lattice(indices=self._spec.fractions is not None)

    def watch_gates(
        self, gates: ArrayLike | None, *, species: str = "large", passed: float = 0.9
    ) -> None:
        """Time gates from the current step on: the first step at which a fraction ``passed``
        of ``species`` (``"large"`` rising or ``"small"`` sinking) is past each height in
        ``gates`` (see :func:`kinsieve.gate_times`). ``None`` stops timing. The short form
        is ``advance(steps, gates=..., species=..., passed=...)``.

        The gates are part of the state: they go on counting across advances, :meth:`save`
        and :meth:`load` and pickling, and read :attr:`gate_steps`. An advance that sees the
        last gate that can be passed passed stops at that chunk's end (:attr:`step` says
        where); once all are settled, advances run their full length again.
        """
        if gates is None:
            self._core.watch_gates(None, species="large")
            self._watching = None
            return
        watch = _gate_watch(gates, species, passed)
        self._core.watch_gates(np.array(watch.gates), species=watch.species, passed=watch.passed)
        self._watching = watch

    @property
    def gate_steps(self) -> np.ndarray | None:
        """Step at which each watched gate was passed (float; NaN where not yet), or None
        when no gates are watched."""
        reached = self._core.gate_steps()
        if reached is None:
            return None
        return readonly(np.where(reached >= 0, reached.astype(np.float64), np.nan))

    def random_words_per_candidate_word(self, steps: int) -> float:
        """Random words the next ``steps`` steps would draw per candidate word: the price of
        the rule's exact Bernoulli masks (a candidate word is a column word at a tried bond
        with a small particle above a large one). 1 where p is dyadic with one digit (p = ½),
        about log2 of the candidate lanes + 1 for a p with no short binary expansion. Counted
        on a copy by the scalar rule, so the automaton does not change; every kernel draws
        the same words. The thesis's rule only (a mixture is refused, naming ``species``).
        """
        steps = _validate.integer("steps", steps, minimum=1)
        return self._core.random_words_per_candidate_word(steps)

    def advance(
        self,
        steps: int,
        *,
        record_every: int = 1,
        gates: ArrayLike | None = None,
        species: str = "large",
        passed: float = 0.9,
    ) -> Run:
        """Take ``steps`` steps from :attr:`step` and return what they recorded.

        Records are on an absolute schedule: the start state only when advancing from step
        0, every multiple of ``record_every`` after :attr:`step`, and the last step. So
        advances that end on multiples of ``record_every`` join into exactly the records of
        one straight run (otherwise the joined records also hold each advance's last step).
        A frozen lattice (no column can change) is moved to the last step at once; with
        gates watched, the advance that passes the last of them stops at the end of that
        chunk.

        ``gates`` (with ``species`` and ``passed``) is the short form of :meth:`watch_gates`:
        it starts timing those gates at the current step when none are watched, and goes on
        timing them when the same gates are watched already (so a loop of advances may pass
        them every time); other gates being watched is a ValueError.

        Ctrl-C stops the advance at a chunk boundary with KeyboardInterrupt; :attr:`step`
        says where, ``exc.partial`` is the Run of the records taken, and advancing again
        continues exactly as if nothing had happened.

        Returns
        -------
        Run
            With ``steps`` counted from the automaton's start; its ``spec`` is that of the
            straight run it is (the tail of): ``steps`` set to the step reached (for
            ``exc.partial``, to the last step recorded, so that it reproduces the records). With
            gates watched, ``gates``, ``gate_steps`` and ``gate_tau`` hold their times.
        """
        steps = _validate.steps(steps)
        record_every = _validate.integer(
            "record_every", record_every, minimum=1, maximum=_validate.UINT64_MAX
        )
        if gates is not None:
            self._watch_for_advance(_gate_watch(gates, species, passed))
        label = describe(self._spec.profile_argument())
        return self._advance(steps, record_every, label=label, began=time.perf_counter())

    def _advance(
        self,
        steps: int,
        record_every: int,
        *,
        label: str,
        began: float,
        keep_lattice: bool = False,
    ) -> Run:
        """:meth:`advance` with checked arguments; the Run is labelled ``label``, timed from
        ``began`` and, with ``keep_lattice``, holds the lattice it ends with."""
        columns = self._spec.columns
        realised = float(self._core.row_counts().sum()) / (self._spec.height * columns)
        probabilities = self._core.probabilities()  # the spec's, as the state holds them
        # The Run is (the tail of) the straight run from step 0: it plans to reach this step.
        planned = self.step + steps

        def run_of(result: _core.RunResult) -> Run:
            reached = _steps_reached(result, self.step)
            spec = self._spec_of(reached, record_every)
            lattice = self.lattice if keep_lattice and reached == self.step else None
            run = _run(
                result, spec, label, began, self._threads, planned, realised, lattice, probabilities
            )
            return self._with_gates(run)

        with (
            progress_bar(steps, "automaton", self._progress) as callback,
            _partial_runs(run_of),
        ):
            result = self._core.advance(
                steps, record_every=record_every, threads=self._threads, progress=callback
            )
        return run_of(result)

    def _spec_of(self, steps: int, record_every: int) -> RunSpec:
        """The spec of the straight run to ``steps`` recording every ``record_every``."""
        if (self._spec.steps, self._spec.record_every) == (steps, record_every):
            return self._spec
        return dataclasses.replace(self._spec, steps=steps, record_every=record_every)

    def _watch_for_advance(self, watch: _GateWatch) -> None:
        """Start timing ``watch`` unless it is timed already; refuse other gates."""
        if self._watching == watch:
            return
        if self._core.gate_steps() is None:
            self.watch_gates(list(watch.gates), species=watch.species, passed=watch.passed)
            return
        raise ValueError(
            f"advance: gates={list(watch.gates)} (species={watch.species!r}, passed="
            f"{watch.passed:g}) differ from the gates being watched ({self._watching_text()}); "
            "call watch_gates(...) to time other gates from now on, or watch_gates(None) to stop"
        )

    def _watching_text(self) -> str:
        w = self._watching
        if w is None:
            return "gates of a checkpoint that does not describe them"
        return f"gates={list(w.gates)}, species={w.species!r}, passed={w.passed:g}"

    def _with_gates(self, run: Run) -> Run:
        """``run`` with the watched gates' times as they stand now."""
        reached = self.gate_steps
        if reached is None:
            return run
        heights = None if self._watching is None else np.array(self._watching.gates)
        tau = tau_of_steps(reached, self._spec.k, self._spec.height)
        return dataclasses.replace(
            run,
            gates=None if heights is None else readonly(heights),
            gate_steps=reached,
            gate_tau=readonly(tau),
        )

    def to_bytes(self) -> bytes:
        """The checkpoint of the whole state (its format: the reference page "The checkpoint
        format"). The watched gates are part of the state, which keeps their heights, species and
        share once."""
        return self._core.to_bytes(json.dumps(self._spec.to_dict()))

    @classmethod
    def from_bytes(cls, data: bytes, *, threads: int | None = None) -> Automaton:
        """The automaton a checkpoint holds; a foreign, truncated, corrupted or incompatible
        checkpoint, or one whose spec disagrees with its state (sizes, bond probabilities,
        seed_compat, remix; the amount of each species its start gives; at step 0 the random
        streams its seed gives), or whose gates disagree with its lattice, is a
        :class:`~kinsieve.CheckpointError` (a ValueError) that says which. A valid checkpoint
        that does not fit in memory is a MemoryError."""
        core, spec_text = _core.Automaton.from_bytes(bytes(data))
        try:
            spec = RunSpec.from_dict(json.loads(spec_text))
        except (AttributeError, TypeError, ValueError, RecursionError) as err:
            raise _core.CheckpointError(f"checkpoint: its spec is not a RunSpec: {err}") from None
        request = core.gate_request()
        watch = None
        if request is not None:
            heights, species, passed = request
            watch = _GateWatch(tuple(heights), species, passed)
        disagreement = _disagreement(spec, core)
        if disagreement:
            raise _core.CheckpointError(
                f"checkpoint: its spec and its state disagree: {disagreement}"
            )
        core.check_start(spec.core_spec)
        automaton = cls.__new__(cls)
        automaton._spec = spec
        automaton._threads = _validate.threads(threads)
        automaton._progress = None
        automaton._core = core
        automaton._watching = watch
        return automaton

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the checkpoint to ``path`` atomically (complete or not at all).

        Only a regular file is replaced: a folder, a symbolic link (not followed: save to its
        target instead), a FIFO or a device at ``path`` is an OSError naming it, and so is a
        parent that is a file; an empty path is a ValueError. The save holds the state and one
        copy of its bytes.
        """
        target = target_path(path)
        data = self.to_bytes()
        return write_bytes_with(target, lambda handle: handle.write(data))

    @classmethod
    def load(cls, path: str | os.PathLike[str], *, threads: int | None = None) -> Automaton:
        """The automaton saved at ``path`` (see :meth:`from_bytes`)."""
        return cls.from_bytes(_io.read_checkpoint(path), threads=threads)

    def __reduce__(self) -> tuple[Any, ...]:
        return (_from_checkpoint, (self.to_bytes(),))

    def __repr__(self) -> str:
        s = self._spec
        return (
            f"Automaton(height={s.height}, columns={s.columns}, profile="
            f"{describe(s.profile_argument())!r}, k={s.k:g}, seed={s.seed}, step={self.step})"
        )


def _disagreement(spec: RunSpec, core: _core.Automaton) -> str:
    """How a checkpoint's spec and its state disagree ("" when they agree). The spec's
    ``steps`` take no part: an automaton may be advanced past them."""
    height, columns = core.shape
    if (height, columns) != (spec.height, spec.columns):
        return f"the spec is {spec.height} × {spec.columns}, the lattice {height} × {columns}"
    if spec.seed is None:
        return "the spec has no seed"
    if core.parity_offset != (1 if spec.seed_compat else 0):
        return f"the spec has seed_compat={spec.seed_compat}, the state the other parity"
    if core.species != spec.n_species:
        return f"the spec has {spec.n_species} species, the state's lattice {core.species}"
    n_species = spec.n_species
    used = np.triu_indices(n_species, 1)
    state_sieve = core.sieve()
    spec_sieve = spec.sieve_argument()
    ones = np.ones((n_species, n_species))
    if not np.array_equal(
        (ones if state_sieve is None else state_sieve)[used],
        (ones if spec_sieve is None else spec_sieve)[used],
    ):
        return "the spec's sieve differs from the state's rule"
    if core.remix != spec.remix:
        return f"the spec has remix={spec.remix:g}, the state's rule remix={core.remix:g}"
    if not np.array_equal(core.probabilities(), spec.probabilities()):
        return "the spec's profile and k give other bond probabilities than the state's"
    return ""


def _steps_reached(result: _core.RunResult, step: int) -> int:
    """The run length whose straight run takes ``result``'s records: the step reached, or for
    an interrupted run the last step recorded (the chunk it stopped in may have gone on)."""
    if result.stop == "interrupted" and result.steps.size:
        return int(result.steps[-1])
    return step


class _GateWatch(NamedTuple):
    """The gates an automaton times, as :meth:`Automaton.watch_gates` was given them."""

    gates: tuple[float, ...]
    species: str
    passed: float


def _gate_watch(gates: ArrayLike, species: str, passed: float) -> _GateWatch:
    """The checked description of a watch (the core checks heights and ``passed`` too)."""
    heights = _validate.finite_array("gates", np.atleast_1d(gates), ndim=1)
    return _GateWatch(
        tuple(heights.tolist()),
        _validate.choice("species", species, ("large", "small")),
        _validate.real("passed", passed),
    )


def _from_checkpoint(data: bytes) -> Automaton:
    """Unpickle an :class:`Automaton`."""
    return Automaton.from_bytes(data)
