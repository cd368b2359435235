"""The automaton's current for any sieve, measured on periodic rings and tabulated.

With a sieve other than all ones no closed form of the automaton's current is known, so the
core measures it: rings of ``length`` sites at fixed composition, the automaton's own rule
(any sieve, any ``remix``), ``burn_in`` full steps, then ``steps`` measured ones
(:func:`kinsieve._core.ring_current`; 64 rings per column word, the words are independent
blocks whose spread gives the standard error). A :class:`CurrentTable` holds that current of
every partial sum ``x_0 + … + x_i`` at every composition of a grid of the simplex (shares in
steps of ``1/grid``; for three species a triangular grid) for one bond probability ``f``.

Tables are computed once and cached in a user cache folder (:func:`cache_folder`), one file
per :class:`TableSpec`, keyed by the spec: a sieve is any point of a continuous family, so no
finite set of tables shipped with the package could serve it, while one level for a given
sieve costs about a minute. ``solve(..., closure="automaton")`` with a sieve other than all
ones takes the levels of :data:`LEVELS` around its frequencies (:func:`levels_for`) and the
core interpolates them (piecewise linear in the partial sums, linear in f; see
``kinsieve-core``'s ``continuum::measured``).

``python -m kinsieve.continuum.current_table build --sieve 0.5,1,0.7 --f 0.5`` builds (or
loads) a ternary table and prints it with its spec.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core, _spec, _validate
from .._arrays import readonly

#: The bond probabilities f at which tables are measured; a solve interpolates linearly
#: between the two around each interface's f (below the lowest: its current over f).
LEVELS: tuple[float, ...] = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)

#: Attempted swaps per bond the burn-in and the measurement each last by default: the
#: default ``burn_in`` and ``steps`` are this over f, in full steps.
TRIES_PER_BOND = 100

#: The shortest default burn-in, in full steps: near f = 1 the rule is almost deterministic
#: and a random start relaxes slowly (binary rings of 200 sites at f = 0.9 and density 0.2
#: still carry 3 standard errors too little current after 112 full steps, none after 300).
MIN_BURN_IN = 300

#: The fewest default measured full steps: near f = 1 short measurements scatter more than
#: their words' spread says (ternary rings with the sieve all ones at f = 0.9: the spread of
#: the standardised errors against the exact current is 1.56 over 112 steps, 1.03 over 1000).
MIN_STEPS = 500


@dataclass(frozen=True)
class TableSpec:
    """Every input of a measured current table; it reproduces the table bit for bit.

    Attributes
    ----------
    sieve : tuple of tuple of float
        The ``(S, S)`` sieve (entries [u, l], u < l, in [0, 1]), as for
        :class:`kinsieve.RunSpec`.
    f : float
        Bond probability of every bond of the rings, in (0, 1].
    remix : float
        Remixing q of the rule, in [0, 1].
    grid : int
        Shares in steps of ``1/grid``; ``length`` must be a multiple of it.
    length : int
        Sites per ring (even): a ring at fixed counts carries the infinite system's current
        up to O(1/length).
    words : int
        Column words of 64 rings per composition (≥ 2), the independent blocks of the
        standard error.
    burn_in, steps : int or None
        Unmeasured and measured full steps; None is ``ceil(TRIES_PER_BOND / f)``.
    seed : int
        Master seed of the rings' streams (one per composition and word).
    """

    sieve: tuple[tuple[float, ...], ...]
    f: float
    remix: float = 0.0
    grid: int = 20
    length: int = 1000
    words: int = 6
    burn_in: int | None = None
    steps: int | None = None
    seed: int = 1

    def __post_init__(self) -> None:
        s = np.array(self.sieve, dtype=np.float64)
        n_species = s.shape[0] if s.ndim == 2 else 0
        sieve = _validate.sieve(s, n_species)
        f = _validate.fraction("f", self.f, open_low=True)
        tries = math.ceil(TRIES_PER_BOND / f)
        normal = {
            "sieve": tuple(tuple(float(v) for v in row) for row in sieve),
            "f": f,
            "remix": _validate.fraction("remix", self.remix),
            "grid": _validate.size("grid", self.grid, minimum=1),
            "length": _validate.size("length", self.length, minimum=4),
            "words": _validate.size("words", self.words, minimum=2),
            "burn_in": (
                max(tries, MIN_BURN_IN) if self.burn_in is None else _validate.steps(self.burn_in)
            ),
            "steps": (
                max(tries, MIN_STEPS)
                if self.steps is None
                else _validate.size("steps", self.steps, minimum=1)
            ),
            "seed": _validate.seed(self.seed),
        }
        for name, value in normal.items():
            object.__setattr__(self, name, value)

    def plan(self) -> tuple[int, int]:
        """``(burn_in, steps)`` as run (None is filled in when the spec is made)."""
        # both are set by __post_init__
        assert self.burn_in is not None
        assert self.steps is not None
        return self.burn_in, self.steps

    @property
    def n_species(self) -> int:
        """Number of species."""
        return len(self.sieve)

    def to_dict(self) -> dict[str, Any]:
        """The spec as JSON-able data (:meth:`from_dict` is its exact inverse)."""
        return _spec.to_dict(self)

    @classmethod
    def from_dict(cls, data: object) -> TableSpec:
        """The spec :meth:`to_dict` gave ``data``."""
        return _spec.from_dict(cls, data)

    def key(self) -> str:
        """A name for the table's cache file: a hash of the spec's JSON."""
        text = json.dumps(self.to_dict(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:20]


@dataclass(frozen=True)
class CurrentTable:
    """The measured current of every partial sum at every composition of a grid.

    Attributes
    ----------
    spec : TableSpec
        What was measured; ``build(table.spec)`` gives this table again.
    fractions : numpy.ndarray
        ``(nodes, S)`` shares of every composition, each row summing to 1.
    current : numpy.ndarray
        ``(nodes, S - 1)`` current of the partial sum ``x_0 + … + x_i`` downwards, per bond per
        full step (a fraction of a site).
    stderr : numpy.ndarray
        ``(nodes, S - 1)`` standard error of ``current``.
    elapsed : float
        Seconds the measurement took (as stored, for a table loaded from the cache).
    """

    spec: TableSpec
    fractions: np.ndarray
    current: np.ndarray
    stderr: np.ndarray
    elapsed: float

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, CurrentTable):
            return NotImplemented
        return self.spec == other.spec and all(
            np.array_equal(getattr(self, name), getattr(other, name))
            for name in ("fractions", "current", "stderr")
        )

    __hash__ = None  # type: ignore[assignment]


def build(spec: TableSpec, progress: Callable[[int, int], object] | None = None) -> CurrentTable:
    """Measure the table of ``spec`` in the core (``progress(done, nodes)`` between nodes).

    Parameters
    ----------
    spec
        The table's inputs.
    progress
        Optional callback after every few compositions.

    Returns
    -------
    CurrentTable
        The measured currents with their standard errors.

    Raises
    ------
    ValueError
        A ring length that is odd or not a multiple of ``grid``, or f · sieve + remix > 1.
    """
    burn_in, steps = spec.plan()
    began = time.perf_counter()
    fractions, current, stderr = _core.current_table(
        np.ascontiguousarray(spec.sieve, dtype=np.float64),
        remix=spec.remix,
        f=spec.f,
        grid=spec.grid,
        length=spec.length,
        words=spec.words,
        burn_in=burn_in,
        steps=steps,
        seed=spec.seed,
        progress=progress,
    )
    elapsed = time.perf_counter() - began
    return CurrentTable(spec, readonly(fractions), readonly(current), readonly(stderr), elapsed)


def measure(spec: TableSpec, fractions: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """The current of every partial sum at one composition, with the rings of ``spec``.

    Parameters
    ----------
    spec
        The plan (sieve, f, remix, length, words, steps, seed; ``grid`` is not used).
    fractions
        The shares ``(x_0, …, x_{S-1})``; each ``x_i · length`` must be a whole number.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The ``S - 1`` currents per bond per full step and their standard errors.

    Raises
    ------
    ValueError
        Shares that do not fill a ring of ``length`` sites with whole counts.
    """
    x = _validate.fractions(fractions, spec.n_species)
    counts = np.rint(x * spec.length)
    if not np.allclose(counts, x * spec.length, rtol=0, atol=1e-9):
        raise ValueError(
            f"fractions: {x.tolist()} of a ring of {spec.length} sites are not whole counts; "
            f"give shares in steps of 1/{spec.length}"
        )
    burn_in, steps = spec.plan()
    mean, stderr = _core.ring_current(
        [int(c) for c in counts],
        np.ascontiguousarray(spec.sieve, dtype=np.float64),
        remix=spec.remix,
        f=spec.f,
        length=spec.length,
        words=spec.words,
        burn_in=burn_in,
        steps=steps,
        seed=spec.seed,
    )
    return readonly(mean), readonly(stderr)


def cache_folder() -> Path:
    """Where tables are cached: ``$KINSIEVE_CACHE_DIR``, else ``$XDG_CACHE_HOME/kinsieve``,
    else ``~/.cache/kinsieve``."""
    chosen = os.environ.get("KINSIEVE_CACHE_DIR")
    if chosen:
        return Path(chosen)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "kinsieve"


def cached(spec: TableSpec) -> CurrentTable:
    """The table of ``spec`` from the cache, measured and stored there first if missing.

    A file whose stored spec differs from ``spec`` (a hash collision, or an older layout) is
    measured again and replaced.
    """
    path = cache_folder() / "current_tables" / f"{spec.key()}.npz"
    if path.exists():
        with np.load(path) as data:
            stored = TableSpec.from_dict(json.loads(str(data["spec"])))
            if stored == spec:
                return CurrentTable(
                    spec,
                    readonly(data["fractions"]),
                    readonly(data["current"]),
                    readonly(data["stderr"]),
                    float(data["elapsed"]),
                )
    table = build(spec)
    _store(path, table)
    return table


def _store(path: Path, table: CurrentTable) -> None:
    """Write ``table`` to ``path`` through a temporary file, so a reader never sees half."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, suffix=".npz")
    with os.fdopen(handle, "wb") as out:
        np.savez(
            out,
            spec=json.dumps(table.spec.to_dict()),
            fractions=table.fractions,
            current=table.current,
            stderr=table.stderr,
            elapsed=table.elapsed,
        )
    os.replace(temporary, path)


def levels_for(frequencies: Sequence[float] | np.ndarray) -> tuple[float, ...]:
    """The levels of :data:`LEVELS` a solve with these interface frequencies needs: those
    from the one at or below the smallest f > 0 (the lowest level for smaller f) to the one
    at or above the largest."""
    f = np.asarray(frequencies, dtype=np.float64)
    positive = f[f > 0.0]
    if positive.size == 0:
        return (LEVELS[0],)
    low, high = float(positive.min()), float(positive.max())
    first = max([i for i, level in enumerate(LEVELS) if level <= low], default=0)
    last = min(i for i, level in enumerate(LEVELS) if level >= high)
    return LEVELS[first : last + 1]


def tables_for(
    sieve: np.ndarray, frequencies: np.ndarray, remix: float = 0.0
) -> list[CurrentTable]:
    """The cached tables of ``sieve`` at :func:`levels_for` ``frequencies`` (default plans)."""
    rows = tuple(tuple(float(v) for v in row) for row in np.asarray(sieve))
    return [cached(TableSpec(rows, f, remix)) for f in levels_for(frequencies)]


def _parse_sieve(text: str) -> tuple[tuple[float, ...], ...]:
    """``"s01,s02,s12"`` (three species) as the full ``(3, 3)`` sieve."""
    values = [float(v) for v in text.split(",")]
    if len(values) != 3:
        raise ValueError("sieve: give s01,s02,s12 (three species)")
    s01, s02, s12 = values
    return ((0.0, s01, s02), (0.0, 0.0, s12), (0.0, 0.0, 0.0))


def _print(table: CurrentTable) -> None:
    """The table, one composition a line, with its spec."""
    print(json.dumps(table.spec.to_dict()))
    print(f"# {len(table.fractions)} compositions, {table.elapsed:.1f} s")
    sums = table.current.shape[1]
    head = [f"x{i}" for i in range(table.fractions.shape[1])]
    head += [f"K{i}" for i in range(sums)] + [f"se{i}" for i in range(sums)]
    print(" ".join(f"{h:>9}" for h in head))
    for x, k, se in zip(table.fractions, table.current, table.stderr, strict=True):
        print(" ".join(f"{v:9.4f}" for v in x), " ".join(f"{v:9.6f}" for v in k), end=" ")
        print(" ".join(f"{v:9.2e}" for v in se))


def _main(argv: Sequence[str] | None = None) -> None:
    """``build``: measure (or load from the cache) and print a ternary table."""
    parser = argparse.ArgumentParser(prog="python -m kinsieve.continuum.current_table")
    commands = parser.add_subparsers(dest="command", required=True)
    make = commands.add_parser("build", help="measure or load a table and print it")
    make.add_argument("--sieve", required=True, help="s01,s02,s12")
    make.add_argument("--f", type=float, nargs="+", default=[0.5])
    make.add_argument("--remix", type=float, default=0.0)
    make.add_argument("--seed", type=int, default=TableSpec.__dataclass_fields__["seed"].default)
    args = parser.parse_args(argv)
    sieve = _parse_sieve(args.sieve)
    for f in args.f:
        _print(cached(TableSpec(sieve, f, args.remix, seed=args.seed)))


if __name__ == "__main__":
    _main()
