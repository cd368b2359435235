"""Bounded fuzz of the public API: any argument gives a result or a clear error, never a crash.

Hypothesis draws arguments of ``simulate``, ``initial_lattice``, ``gate_times`` and
``continuum.solve`` of every kind a caller might pass by mistake (wrong types, huge integers,
NaN, strings, bad callables) around small valid sizes. Every outcome must be a result or a
ValueError/TypeError/MemoryError with a non-empty message. Each call is time-boxed by an alarm
that the core sees between chunks, so a hang fails the test instead of stalling it. The
examples are derandomised, so a run is reproducible.
"""

import math
import signal
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import kinsieve as ks

pytestmark = pytest.mark.skipif(not hasattr(signal, "setitimer"), reason="needs setitimer")

#: Seconds any single call may take before it counts as a hang.
TIME_BOX = 20.0
CLEAN_ERRORS = (ValueError, TypeError, MemoryError)
FUZZ = settings(
    max_examples=80,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)


class Hang(Exception):
    """A call ran past its time box."""


@contextmanager
def time_box(seconds: float) -> Iterator[None]:
    def expire(_signum: int, _frame: object) -> None:
        raise Hang(f"call ran longer than {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def outcome(call: Callable[[], object]) -> object:
    """The call's result, or None after a clean error with a message; anything else fails."""
    try:
        with time_box(TIME_BOX):
            result = call()
    except CLEAN_ERRORS as err:
        message, kind = str(err).strip(), type(err).__name__
    else:
        event("result")
        return result
    assert message, f"{kind} without a message"
    event(kind)
    return None


# Values that are wrong for any parameter.
WRONG = st.sampled_from([None, True, "1", "0.5", 1j, [1], object(), float("nan")])
HUGE = st.sampled_from([2**63, 2**64, 2**70, -(2**64)])
BAD_REALS = st.sampled_from([-0.5, 1.5, math.inf, -math.inf, 5e-324, 1e-300])


def wrong_int(lo: int, hi: int) -> st.SearchStrategy[object]:
    return st.one_of(st.integers(lo - 3, lo - 1), HUGE, WRONG, st.floats(lo, hi))


def wrong_real() -> st.SearchStrategy[object]:
    return st.one_of(BAD_REALS, WRONG)


SHAPES_OK: list[Callable[[np.ndarray], object]] = [lambda z: z, lambda z: 1.0, np.sqrt]
SHAPES_WRONG: list[Callable[[np.ndarray], object]] = [
    lambda z: None,
    lambda z: z * 1j,
    lambda z: z[:1],
    lambda z: np.full_like(z, np.nan),
    lambda z: np.full_like(z, 3.0),
    lambda z: "g",
    lambda z: np.ones((2, z.size)),
]
PROFILE_OK = st.one_of(st.sampled_from(ks.profiles.PROFILE_NAMES), st.sampled_from(SHAPES_OK))
PROFILE_WRONG = st.one_of(
    st.sampled_from(["bogus", ""]),
    st.sampled_from(SHAPES_WRONG),
    st.lists(st.floats(-0.5, 1.5), min_size=0, max_size=13).map(np.array),
    st.lists(st.text(max_size=3), min_size=1, max_size=12),
    WRONG,
)
FLAG = (st.sampled_from([True, False, np.True_]), st.sampled_from(["false", 0, 1, None, 1.0]))
THREADS = (st.one_of(st.none(), st.integers(1, 3)), st.sampled_from([0, -1, 1025, 2**64, 1.0, "2"]))
SEED = (
    st.one_of(st.none(), st.integers(0, 2**64 - 1)),
    st.sampled_from([-1, 2**64, 1.5, "1", True]),
)
PROGRESS = (st.sampled_from([None, False]), st.sampled_from(["no", 1, 0.0]))


def arguments(data: st.DataObject, spec: dict[str, tuple[object, object]]) -> dict[str, object]:
    """Draw every argument from its valid strategy except up to two, drawn from their wrong
    one: most examples then reach deep into the call, and some run through."""
    names = sorted(spec)
    spoiled = data.draw(st.sets(st.sampled_from(names), max_size=2), "spoiled")
    return {
        name: data.draw(spec[name][1] if name in spoiled else spec[name][0], name) for name in names
    }


def size(lo: int, hi: int) -> tuple[object, object]:
    return st.integers(lo, hi), wrong_int(lo, hi)


def fraction(lo: float = 0.0, hi: float = 1.0) -> tuple[object, object]:
    return st.floats(lo, hi), wrong_real()


#: The arguments that describe a starting lattice, shared by simulate and initial_lattice.
LATTICE = {
    "height": size(2, 12),
    "columns": size(1, 70),
    "phi0": fraction(),
    "seed": SEED,
}


def _small_shape(height: object, columns: object) -> bool:
    """Whether an explicit start of this shape is small enough to build for a test."""
    return all(isinstance(n, int) and 0 <= n <= 100 for n in (height, columns))


@FUZZ
@given(data=st.data())
def test_simulate_gives_a_result_or_a_clean_error(data):
    kwargs = arguments(
        data,
        {
            **LATTICE,
            "profile": (PROFILE_OK, PROFILE_WRONG),
            # with steps=None a run lasts a few t_c = 2 height / k: k = 0.05 is 1440 steps
            "k": fraction(0.05),
            "steps": (st.one_of(st.integers(0, 40), st.none()), st.one_of(HUGE, WRONG)),
            "init": (st.sampled_from(["balanced", "layered"]), st.sampled_from(["random", 3])),
            "record_every": size(1, 5),
            "threads": THREADS,
            "seed_compat": FLAG,
            "keep_lattice": FLAG,
            "progress": PROGRESS,
        },
    )
    height, columns = kwargs.pop("height"), kwargs.pop("columns")
    if _small_shape(height, columns) and data.draw(st.booleans(), "array"):
        shape = (height, columns)
        kwargs["init"] = data.draw(
            st.sampled_from(
                [
                    np.zeros(shape, dtype=np.uint8),
                    np.ones(shape, dtype=bool),
                    np.full(shape, 2),
                    np.full(shape, "a"),
                    np.zeros((height + 1, columns)),
                ]
            ),
            "init array",
        )
    run = outcome(lambda: ks.simulate(height, columns, **kwargs))
    if run is not None:
        assert run.phi.shape[1] == height
        assert np.all((run.phi >= 0) & (run.phi <= 1))


@FUZZ
@given(data=st.data())
def test_initial_lattice_gives_a_result_or_a_clean_error(data):
    kwargs = arguments(
        data,
        {
            **LATTICE,
            "init": (st.sampled_from(["balanced", "layered"]), st.sampled_from(["array", None, 1])),
        },
    )
    height, columns = kwargs.pop("height"), kwargs.pop("columns")
    lattice = outcome(lambda: ks.initial_lattice(height, columns, **kwargs))
    if lattice is not None:
        assert lattice.shape == (height, columns)
        assert set(np.unique(lattice)) <= {0, 1}


GATES = (
    st.one_of(st.floats(0, 1), st.lists(st.floats(0, 1), min_size=1, max_size=6)),
    st.one_of(
        st.floats(-0.5, 1.5).filter(lambda d: not 0 <= d <= 1),
        st.just([]),
        st.lists(st.one_of(st.floats(0, 1), WRONG), min_size=1, max_size=3),
        WRONG,
    ),
)


@FUZZ
@given(data=st.data())
def test_gate_times_give_a_result_or_a_clean_error(data):
    method = data.draw(st.sampled_from(["automaton", "automaton", "continuum", "neither"]))
    kwargs = arguments(
        data,
        {
            "gates": GATES,
            "species": (st.sampled_from(["large", "small"]), st.sampled_from(["medium", None])),
            # the continuum's run to a gate in an f = 0 band has a budget of its own elsewhere
            "profile": (
                st.sampled_from(["simple", "bagnold", "shear_band"])
                if method == "continuum"
                else PROFILE_OK,
                st.just("bogus") if method == "continuum" else PROFILE_WRONG,
            ),
            "k": fraction(0.05),
            "height": size(2, 12),
            "columns": size(1, 70),
            "contaminant": fraction(0.05, 0.95),
            "passed": fraction(0.05, 1.0),
            "steps": (st.one_of(st.integers(0, 60), st.none()), st.one_of(HUGE, WRONG)),
            "seed": SEED,
            "threads": THREADS,
            "seed_compat": FLAG,
            "cells": size(2, 24),
            "progress": PROGRESS,
        },
    )
    gates = kwargs.pop("gates")
    result = outcome(lambda: ks.gate_times(gates, method=method, **kwargs))
    if result is not None:
        assert result.steps.shape == result.gates.shape
        assert np.all(np.isnan(result.steps) | (result.steps >= 0))


@FUZZ
@given(data=st.data())
def test_continuum_solve_gives_a_result_or_a_clean_error(data):
    kwargs = arguments(
        data,
        {
            "phi0": fraction(),
            "profile": (
                st.sampled_from(["simple", "bagnold", "shear_band", *SHAPES_OK[:2]]),
                st.one_of(st.just("bogus"), st.sampled_from(SHAPES_WRONG)),
            ),
            "k": fraction(0.05),
            "cells": size(1, 24),
            "tau": (
                st.one_of(st.none(), st.floats(0, 2), st.just([0.0, 0.5, 1.0])),
                st.one_of(st.just([1.0, 0.5]), st.lists(st.text(max_size=2), min_size=1), WRONG),
            ),
            "scheme": (st.sampled_from(["godunov", "muscl", "weno5"]), st.just("spectral")),
            "closure": (st.sampled_from(["mean_field", "automaton"]), st.just("exact")),
            "init": (
                st.sampled_from(["balanced", "layered"]),
                st.sampled_from(["random", "uniform"]),
            ),
            "cfl": (
                st.one_of(st.none(), st.floats(0.1, 1)),
                st.sampled_from([0.0, 2.0, "0.5", True]),
            ),
        },
    )
    solution = outcome(lambda: ks.continuum.solve(**kwargs))
    if solution is not None:
        assert solution.phi.shape == (solution.tau.size, kwargs["cells"])
        assert np.all(np.isfinite(solution.phi))


def test_time_box_stops_a_long_run():
    # Tiny swap rates never freeze the lattice, so this run would take its 10**12 steps; the
    # alarm reaches it through the core's signal checks between chunks.
    never_done = np.full(63, 1e-9)
    with pytest.raises(Hang), time_box(0.2):
        ks.simulate(64, 64, profile=never_done, steps=10**12, record_every=10**12, seed=1)
