"""The balanced initialiser reports its Curveball rounds and stops on Ctrl-C."""

import os
import signal
import threading
import time

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import _core

# Row rounds and column rounds: 2 per trade per line in each direction, at the core's trades
# per line for a binary start and for three species.
ROUNDS = 2 * 2 * _core.TRADES_PER_LINE
MIXTURE_ROUNDS = 2 * 2 * _core.MIXTURE_TRADES_PER_LINE

# A start of 8e8 cells, many seconds of work (about 20 ns per cell of CPU time); only an
# interrupt ends it within the bound below.
LONG = (400, 1 << 21)

# From the signal to the KeyboardInterrupt: the band construction and a Curveball round of
# LONG, with room for a busy machine.
BOUND_S = 2.0

# A mixture start of 4e8 cells whose rounds each run for seconds (100 trades of lines of 2^21
# sites, then a million of 200): the initialiser must ask about Ctrl-C while they run.
MIXTURE_LONG = (200, 1 << 21)
MIXTURE = (0.3, 0.3, 0.4)

# From the signal to the KeyboardInterrupt in a mixture start: a fraction of a second, with
# room for a busy machine.
MIXTURE_BOUND_S = 1.0


def test_initial_lattice_reports_every_round():
    seen = []
    lattice = _core.initial_lattice(
        ks.RunSpec(30, 200, phi0=0.3, seed=2).core_spec,
        progress=lambda done, total: seen.append((done, total)),
    )
    assert seen == [(i, ROUNDS) for i in range(ROUNDS + 1)]
    np.testing.assert_array_equal(lattice, ks.initial_lattice(30, 200, phi0=0.3, seed=2))


def test_the_mixture_initialiser_reports_every_round():
    seen = []
    lattice = _core.initial_lattice(
        ks.RunSpec(30, 200, fractions=MIXTURE, seed=2).core_spec,
        progress=lambda done, total: seen.append((done, total)),
    )
    assert seen == [(i, MIXTURE_ROUNDS) for i in range(MIXTURE_ROUNDS + 1)]
    np.testing.assert_array_equal(lattice, ks.initial_lattice(30, 200, fractions=MIXTURE, seed=2))


def test_a_progress_bar_changes_nothing():
    shown = ks.initial_lattice(20, 100, phi0=0.4, seed=3, progress=True)
    np.testing.assert_array_equal(shown, ks.initial_lattice(20, 100, phi0=0.4, seed=3))


def test_an_exception_in_the_init_callback_stops_the_simulation():
    def stop(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _core.Automaton(ks.RunSpec(10, 64, seed=1).core_spec, progress=stop)


def interrupted_after(delay_s, call):
    """Send SIGINT after ``delay_s`` and return how long after it ``call`` raised
    KeyboardInterrupt."""
    timer = threading.Timer(delay_s, os.kill, (os.getpid(), signal.SIGINT))
    began = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
    finally:
        timer.cancel()
    return time.perf_counter() - began - delay_s


@pytest.mark.skipif(not hasattr(signal, "SIGINT"), reason="needs POSIX signals")
def test_ctrl_c_interrupts_the_balanced_initialiser():
    # Straight to the extension: the Python wrapper would first reserve room for the
    # (never built) uint8 array of 8e8 bytes.
    late = interrupted_after(
        0.3, lambda: _core.initial_lattice(ks.RunSpec(*LONG, phi0=0.3, seed=1).core_spec)
    )
    assert late < BOUND_S, f"KeyboardInterrupt {late:.2f} s after the signal"


@pytest.mark.skipif(not hasattr(signal, "SIGINT"), reason="needs POSIX signals")
def test_ctrl_c_interrupts_the_start_of_a_simulation():
    late = interrupted_after(
        0.3, lambda: ks.simulate(*LONG, phi0=0.3, steps=1, seed=1, progress=False)
    )
    assert late < BOUND_S, f"KeyboardInterrupt {late:.2f} s after the signal"


@pytest.mark.skipif(not hasattr(signal, "SIGINT"), reason="needs POSIX signals")
def test_ctrl_c_interrupts_the_mixture_initialiser_within_a_round():
    # after the band (under a second), in the first round of trades
    late = interrupted_after(
        1.5,
        lambda: _core.initial_lattice(
            ks.RunSpec(*MIXTURE_LONG, fractions=MIXTURE, seed=1).core_spec
        ),
    )
    assert late < MIXTURE_BOUND_S, f"KeyboardInterrupt {late:.2f} s after the signal"
