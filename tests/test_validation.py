"""Bad input gets a clear ValueError/TypeError/MemoryError, never a crash."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import kinsieve as ks
from kinsieve import _validate

GOOD = {"height": 10, "columns": 20, "steps": 2, "seed": 1}


def run(**changes):
    kwargs = {**GOOD, **changes}
    return ks.simulate(kwargs.pop("height"), kwargs.pop("columns"), **kwargs)


@pytest.mark.parametrize(
    ("changes", "error", "message"),
    [
        ({"phi0": -0.1}, ValueError, "phi0"),
        ({"phi0": 1.5}, ValueError, "phi0"),
        ({"phi0": float("nan")}, ValueError, "phi0"),
        ({"k": 1.01}, ValueError, "k must"),
        ({"k": float("inf")}, ValueError, "k must"),
        ({"k": "0.5"}, TypeError, "k must"),
        ({"height": 1}, ValueError, "height"),
        ({"height": 2.5}, TypeError, "height"),
        ({"columns": 0}, ValueError, "columns"),
        ({"steps": -1}, ValueError, "steps"),
        ({"record_every": 0}, ValueError, "record_every"),
        ({"profile": "bagnlod"}, ValueError, "profile"),
        ({"profile": 3}, TypeError, "profile"),
        ({"profile": np.full(5, 0.5)}, ValueError, "height - 1 = 9"),
        ({"profile": np.full(9, 1.5)}, ValueError, "bond 0"),
        ({"profile": np.r_[np.full(8, 0.5), np.nan]}, ValueError, "NaN"),
        ({"profile": lambda z: 3 * z}, ValueError, r"k \* g"),
        ({"profile": lambda z: np.full_like(z, np.nan)}, ValueError, "NaN"),
        ({"init": "random"}, ValueError, "init"),
        ({"init": np.zeros((9, 20))}, ValueError, "shape"),
        ({"init": np.full((10, 20), 2)}, ValueError, "only 0"),
        ({"init": np.full((10, 20), 0.5)}, ValueError, "only 0"),
        # a uint8 start goes to the core as it is; the core names the first bad site
        (
            {"init": np.eye(10, 20, k=3, dtype=np.uint8) * 2},
            ValueError,
            r"site \(row 0, column 3\)",
        ),
        ({"init": np.full((10, 20), "a")}, TypeError, "dtype"),
        ({"threads": 0}, ValueError, "threads"),
        ({"seed": -1}, ValueError, "seed"),
        ({"seed": 1.5}, TypeError, "seed"),
        ({"seed": 2**64}, ValueError, "seed"),
        ({"k": 0.0, "steps": None}, ValueError, "k = 0"),
    ],
)
def test_bad_input_is_refused_with_a_clear_message(changes, error, message):
    with pytest.raises(error, match=message):
        run(**changes)


@pytest.mark.parametrize(
    "start",
    [
        lambda init: run(init=init),
        lambda init: ks.Automaton(ks.RunSpec(**GOOD, init=init)),
        lambda init: ks.continuum.Solver(cells=10, init=init[:, 0] / 2),
        lambda init: run(fractions=[0.5, 0.25, 0.25], init=init),
    ],
    ids=["simulate", "automaton", "continuum", "mixture"],
)
def test_complex_init_is_refused_by_name(start):
    # casting would only warn (ComplexWarning) and drop the imaginary part
    init = np.ones((GOOD["height"], GOOD["columns"]), dtype=np.complex128)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(TypeError, match=r"init .*complex128"):
            start(init)


def test_impossible_lattice_is_a_memory_error_before_allocation():
    with pytest.raises(MemoryError, match="GiB"):
        ks.simulate(1_000_000, 10_000_000, steps=1, seed=1)
    with pytest.raises(MemoryError, match="GiB"):
        ks.initial_lattice(2**40, 2**40, seed=1)


def test_too_many_records_is_a_memory_error():
    with pytest.raises(MemoryError, match="record_every"):
        ks.simulate(10_000, 10, steps=10**12, seed=1)


def test_numpy_integers_are_accepted():
    r = ks.simulate(np.int64(10), np.int32(20), steps=np.int64(2), seed=np.uint64(3))
    assert r.height == 10


@settings(max_examples=60, deadline=None)
@given(
    height=st.integers(-3, 12),
    columns=st.integers(-3, 80),
    phi0=st.floats(allow_nan=True, allow_infinity=True),
    k=st.floats(-1, 2),
    steps=st.integers(-2, 20),
)
def test_any_scalar_input_either_runs_or_raises_cleanly(height, columns, phi0, k, steps):
    try:
        result = ks.simulate(height, columns, phi0=phi0, k=k, steps=steps, seed=0)
    except (ValueError, TypeError):
        return
    assert result.phi.shape == (steps + 1, height)
    assert np.all((result.phi >= 0) & (result.phi <= 1))


@pytest.mark.parametrize(
    ("value", "options", "message"),
    [
        (0.0, {"open_low": True}, r"x must lie in \(0, 1\], got 0\.0"),
        (1.0, {"open_high": True}, r"x must lie in \[0, 1\), got 1\.0"),
        (1.5, {}, r"x must lie in \[0, 1\], got 1\.5"),
    ],
)
def test_fraction_refuses_the_ends_it_is_told_to(value, options, message):
    with pytest.raises(ValueError, match=message):
        _validate.fraction("x", value, **options)
    assert _validate.fraction("x", 0.5, **options) == 0.5


def test_positive_is_strict_unless_told_otherwise():
    with pytest.raises(ValueError, match=r"tau must be > 0, got 0\.0"):
        _validate.positive("tau", 0.0)
    assert _validate.positive("tau", 0.0, strict=False) == 0.0
    with pytest.raises(ValueError, match=r"tau must be >= 0, got -1\.0"):
        _validate.positive("tau", -1.0, strict=False)
    with pytest.raises(ValueError, match="tau must be finite"):
        _validate.positive("tau", float("inf"))


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: ks.gate_times(0.5, contaminant=0.0), r"contaminant must lie in \(0, 1\), got 0"),
        (lambda: ks.gate_times(0.5, contaminant=1.0), r"contaminant must lie in \(0, 1\), got 1"),
        (lambda: ks.gate_times(0.5, passed=0.0), r"passed must lie in \(0, 1\], got 0"),
        (lambda: ks.gate_times(0.5, height=1), "height: need at least 2 rows, got 1"),
        (
            lambda: ks.gate_times(0.5, columns=0, method="continuum"),
            "columns: need at least 1 column, got 0",
        ),
        (lambda: ks.RunSpec(-3, 10), "height must not be negative, got -3"),
        (lambda: ks.continuum.Solver(k=0.0), "k must be > 0, got 0"),
        (lambda: ks.continuum.solve(k=-1.0, tau=[1.0]), "k must be > 0, got -1"),
    ],
)
def test_each_check_speaks_from_its_owner(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_numbers_in_core_messages_are_short():
    solver = ks.continuum.Solver(cells=8)
    with pytest.raises(ValueError, match="cannot advance") as info:
        solver.advance_to(-1e-300)
    message = str(info.value)
    assert "to τ = -1e-300;" in message, message
    assert len(message) < 150, message
    with pytest.raises(ValueError, match=r"cfl = -1e-300;"):
        ks.continuum.Solver(cells=8, cfl=-1e-300)
    with pytest.raises(ValueError, match=r"passed must lie in \(0, 1\], got -1e-300$"):
        ks.gate_times([0.5], passed=-1e-300, height=10, columns=64, seed=1)


@pytest.mark.parametrize(
    ("zeta", "shown"),
    [
        ([1.5, -1.0], r"zeta\[0\] = 1.5"),
        ([0.5, -1.0], r"zeta\[1\] = -1;"),
        ([np.nan], r"zeta\[0\] = NaN"),
    ],
)
def test_shape_values_refuse_heights_outside_the_column(zeta, shown):
    with pytest.raises(ValueError, match=rf"zeta: {shown}.*must lie in \[0, 1\]"):
        ks.profiles.shape_values("bagnold", zeta)


def test_shape_values_keep_round_off_at_the_walls():
    eps = np.finfo(float).eps
    values = ks.profiles.shape_values("bagnold", [-eps, 1.0 + 2 * eps, 0.75])
    np.testing.assert_array_equal(values, [1.0, 0.0, 0.5])
