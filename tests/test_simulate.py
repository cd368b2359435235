"""The public contract of simulate(), initial_lattice() and Run."""

import dataclasses
import os
import signal
import threading

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import _core


def test_run_fields_have_the_documented_shapes():
    run = ks.simulate(20, 300, phi0=0.32, profile="bagnold", k=0.5, steps=50, seed=1)
    assert run.phi.shape == (51, 20)
    assert run.phi.dtype == np.float64
    assert run.steps.dtype == np.int64
    np.testing.assert_array_equal(run.steps, np.arange(51))
    np.testing.assert_allclose(run.tau, 0.5 * run.steps / 40)
    np.testing.assert_allclose(run.zeta, (np.arange(20) + 0.5) / 20)
    assert run.lattice is None
    assert run.probabilities.shape == (19,)
    assert (run.height, run.columns, run.profile, run.k, run.seed) == (20, 300, "bagnold", 0.5, 1)
    assert run.init == "balanced"
    assert run.elapsed > 0
    assert run.steps_taken == run.steps_planned == 50


def test_phi_is_the_fraction_of_small_particles_per_row():
    run = ks.simulate(10, 64, phi0=0.5, steps=30, seed=2, keep_lattice=True)
    assert run.lattice.shape == (10, 64)
    assert run.lattice.dtype == np.uint8
    np.testing.assert_array_equal(run.phi[-1], run.lattice.mean(axis=1))
    # particles are conserved in every record
    np.testing.assert_allclose(run.phi.sum(axis=1), run.phi[0].sum())


def test_run_is_frozen_and_read_only():
    run = ks.simulate(8, 10, steps=3, seed=1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        run.k = 0.1
    with pytest.raises(ValueError, match="read-only"):
        run.phi[0, 0] = 1.0


def test_balanced_start_has_exact_margins():
    start = ks.initial_lattice(200, 2000, phi0=0.32, seed=3)
    assert start.shape == (200, 2000)
    np.testing.assert_array_equal(start.sum(axis=1), 640)
    np.testing.assert_array_equal(start.sum(axis=0), 64)


def test_float_artefacts_do_not_break_the_initialiser():
    phi0 = 0.1 * 3  # 0.30000000000000004, the seed script's loop value
    start = ks.initial_lattice(10, 2000, phi0=phi0, seed=4)
    np.testing.assert_array_equal(start.sum(axis=1), 600)
    np.testing.assert_array_equal(start.sum(axis=0), 3)
    assert ks.simulate(10, 2000, phi0=phi0, steps=0, seed=4).phi0_realised == 0.3


def test_incompatible_margins_give_the_nearest_exact_ones():
    run = ks.simulate(7, 9, phi0=0.5, steps=0, seed=5, keep_lattice=True)
    rows, cols = run.lattice.sum(axis=1), run.lattice.sum(axis=0)
    assert rows.max() - rows.min() <= 1
    assert cols.max() - cols.min() <= 1
    assert run.phi0_realised == rows.sum() / 63


def test_layered_start_puts_small_on_top():
    start = ks.initial_lattice(10, 5, phi0=0.3, init="layered")
    np.testing.assert_array_equal(start[7:], 1)
    np.testing.assert_array_equal(start[:7], 0)


def test_array_start_is_used_as_given():
    rng = np.random.default_rng(0)
    start = (rng.random((12, 70)) < 0.4).astype(np.int32)
    run = ks.simulate(12, 70, init=np.asfortranarray(start), steps=0, seed=1, keep_lattice=True)
    np.testing.assert_array_equal(run.lattice, start)
    assert run.init == "array"


def test_profile_forms_agree():
    height = 30
    zeta = (np.arange(1, height)) / height
    named = ks.simulate(height, 100, profile="linear", k=0.4, steps=20, seed=9)
    shaped = ks.simulate(height, 100, profile=lambda z: 1 - z, k=0.4, steps=20, seed=9)
    direct = ks.simulate(height, 100, profile=0.4 * (1 - zeta), k=0.4, steps=20, seed=9)
    np.testing.assert_allclose(named.probabilities, 0.4 * (1 - zeta))
    np.testing.assert_array_equal(named.phi, shaped.phi)
    np.testing.assert_array_equal(named.phi, direct.phi)
    assert shaped.profile == "<lambda>"
    assert direct.profile == "array"


def test_default_run_lengths_follow_the_seed_script():
    for name, length in [("simple", 1.5), ("bagnold", 3.0), ("linear", 2.5), ("shear_band", 2.5)]:
        assert ks.automaton.default_steps(name, 0.5, 100) == round(length * 400)


def test_same_seed_same_run_on_any_thread_count():
    kwargs = {"phi0": 0.4, "profile": "bagnold", "k": 0.7, "steps": 80, "seed": 123}
    one = ks.simulate(50, 1000, threads=1, keep_lattice=True, **kwargs)
    two = ks.simulate(50, 1000, threads=2, keep_lattice=True, **kwargs)
    np.testing.assert_array_equal(one.phi, two.phi)
    np.testing.assert_array_equal(one.lattice, two.lattice)
    other = ks.simulate(50, 1000, threads=1, **{**kwargs, "seed": 124})
    assert not np.array_equal(one.phi, other.phi)


def test_a_drawn_seed_is_recorded_and_reproduces_the_run():
    first = ks.simulate(16, 200, steps=40, seed=None)
    again = ks.simulate(16, 200, steps=40, seed=first.seed)
    np.testing.assert_array_equal(first.phi, again.phi)


def test_records_every_n_steps_and_at_the_end():
    run = ks.simulate(10, 20, steps=25, record_every=10, seed=1)
    np.testing.assert_array_equal(run.steps, [0, 10, 20, 25])


def test_plug_flow_stops_early_and_changes_nothing():
    run = ks.simulate(40, 500, profile="plug", k=0.5, seed=1)
    assert run.stopped_early
    assert run.steps_taken < 10
    assert run.steps[-1] == run.steps_planned == 160
    np.testing.assert_array_equal(run.phi, np.broadcast_to(run.phi[0], run.phi.shape))


def test_segregated_run_stops_early_with_exact_records():
    early = ks.simulate(12, 64, k=1.0, steps=4000, record_every=100, seed=1)
    assert early.stopped_early
    assert early.steps_taken < 4000
    final = np.r_[np.ones(6), np.zeros(6)]
    np.testing.assert_array_equal(early.phi[-1], final)


def core_run(steps=5, record_every=1, **options):
    """A small run straight through the extension, with ``options`` for the advance."""
    automaton = _core.Automaton(ks.RunSpec(10, 64, profile=np.full(9, 0.5), seed=1).core_spec)
    return automaton.advance(steps, record_every=record_every, **options)


def test_results_come_back_without_copies():
    out = core_run()
    for name in ("steps", "row_counts"):
        assert getattr(out, name).base is not None, name
    run = ks.simulate(10, 64, steps=5, seed=1, keep_lattice=True)
    assert run.steps.base is not None
    assert run.lattice.base is not None


def test_progress_callback_sees_the_run():
    seen = []
    core_run(steps=300, record_every=300, progress=lambda done, total: seen.append((done, total)))
    assert seen
    assert seen[-1] == (300, 300)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)


def test_an_exception_in_the_callback_stops_the_run():
    def stop(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        core_run(steps=10_000, record_every=10_000, progress=stop)


@pytest.mark.skipif(not hasattr(signal, "SIGINT"), reason="needs POSIX signals")
def test_ctrl_c_interrupts_a_long_run():
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            # about a minute of work: only the interrupt can end it this soon
            ks.simulate(
                400,
                65536,
                profile="bagnold",
                k=0.5,
                steps=20_000,
                record_every=20_000,
                seed=1,
                progress=False,
            )
    finally:
        timer.cancel()


def test_plot_returns_axes_and_accepts_one():
    import matplotlib.pyplot as plt

    run = ks.simulate(20, 100, profile="shear_band", steps=40, seed=1)
    ax = run.plot()
    assert ax.get_xlabel().startswith("τ")
    assert ax.get_title().startswith("shear band, φ0 = 0.50")  # the display name
    _, given = plt.subplots()
    assert run.plot(ax=given) is given
    plt.close("all")


def test_version_and_build_profile_are_exposed():
    assert ks.__version__ == _core.__version__
    assert ks.BUILD_PROFILE in ("debug", "release")
