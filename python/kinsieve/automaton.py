"""The segregation automaton: :func:`simulate` and :func:`initial_lattice`."""

from __future__ import annotations

import time
from typing import Any, cast

import numpy as np

from . import _core, _validate
from ._arrays import readonly
from ._progress import progress_bar
from .profiles import describe
from .run import Run
from .spec import (
    CUSTOM_RUN_LENGTH,
    INIT_NAMES,
    InitLattice,
    RunSpec,
    default_steps,
    steps_for_length,
)

__all__ = [
    "CUSTOM_RUN_LENGTH",
    "INIT_NAMES",
    "Run",
    "RunSpec",
    "default_steps",
    "initial_lattice",
    "simulate",
    "steps_for_length",
]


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
    spec: RunSpec | int,
    columns: int | None = None,
    *,
    threads: int | None = None,
    keep_lattice: bool = False,
    progress: bool | None = None,
    **fields: Any,
) -> Run:
    """Run the half-step checkerboard segregation automaton.

    ``simulate(spec)`` runs a :class:`~kinsieve.RunSpec`; ``simulate(height, columns, **fields)``
    makes the spec from the same keywords (``phi0``, ``profile``, ``k``, ``steps``, ``init``,
    ``seed``, ``record_every``, ``seed_compat``) and runs it.

    Every column is an independent 1-D system. At step t, column x tries the row pairs
    (2i, 2i+1) when x + t is even and (2i+1, 2i+2) otherwise; a small particle above a large
    one swaps with it with the bond's probability f(ζ) = k g(ζ).

    Parameters
    ----------
    spec, columns
        A RunSpec, or rows per column (≥ 2) and number of columns (≥ 1, the ensemble size).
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
        Its ``spec`` reproduces it: ``simulate(run.spec) == run``.
    """
    label = describe(fields.get("profile", "simple"))
    if isinstance(spec, RunSpec):
        if columns is not None or fields:
            raise TypeError(
                "simulate(spec) takes no run fields besides threads, keep_lattice and "
                "progress; change the spec with dataclasses.replace(spec, ...)"
            )
        label = describe(spec.profile_argument())
    else:
        spec = RunSpec(spec, columns, **fields)  # type: ignore[arg-type]
    keep_lattice = _validate.flag("keep_lattice", keep_lattice)
    progress = _validate.optional_flag("progress", progress)
    n_threads = _validate.threads(threads)
    spec = spec.concrete()
    seed = cast(int, spec.seed)
    probabilities = spec.probabilities()
    steps = spec.run_steps()
    height, columns = spec.height, spec.columns
    _core.check_run_memory(
        height,
        columns,
        steps=steps,
        record_every=spec.record_every,
        keep_lattice=keep_lattice,
        threads=n_threads,
    )
    init = spec.init
    began = time.perf_counter()
    with (
        progress_bar(None, "initial lattice", progress, unit="round") as init_callback,
        progress_bar(steps, "automaton", progress) as callback,
    ):
        out = _core.simulate(
            height,
            columns,
            np.ascontiguousarray(probabilities),
            start="array" if isinstance(init, InitLattice) else init,
            fraction=spec.phi0,
            seed=seed,
            steps=steps,
            record_every=spec.record_every,
            parity_offset=1 if spec.seed_compat else 0,
            threads=n_threads,
            lattice=init.array() if isinstance(init, InitLattice) else None,
            keep_lattice=keep_lattice,
            progress=callback,
            init_progress=init_callback,
        )
    elapsed = time.perf_counter() - began
    counts = out["row_counts"]
    record_steps = out["steps"]
    k = spec.k
    return Run(
        phi=readonly(counts / columns),
        steps=readonly(record_steps),
        tau=readonly(k * record_steps / (2.0 * height)),
        zeta=readonly((np.arange(height) + 0.5) / height),
        lattice=readonly(out["lattice"]) if keep_lattice else None,
        probabilities=readonly(probabilities),
        height=height,
        columns=columns,
        phi0=spec.phi0,
        phi0_realised=float(counts[0].sum()) / (height * columns),
        profile=label,
        k=k,
        init="array" if isinstance(init, InitLattice) else init,
        seed=seed,
        seed_compat=spec.seed_compat,
        record_every=spec.record_every,
        steps_planned=steps,
        steps_taken=int(out["steps_taken"]),
        stopped_early=out["stop"] == "frozen",
        elapsed=elapsed,
        threads=n_threads,
        kernel=str(out["kernel"]),
        spec=spec,
    )
