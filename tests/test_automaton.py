"""The stateful Automaton: advancing in parts, across save/load, pickling and Ctrl-C, equals one
straight run bit for bit; broken checkpoints are ValueErrors that say what is wrong."""

import dataclasses
import json
import pickle
import re
import signal
import zlib

import numpy as np
import pytest

import kinsieve as ks

RECORD_EVERY = 5


def joined(*runs):
    """Steps and φ of consecutive advances, end to end."""
    return np.concatenate([r.steps for r in runs]), np.concatenate([r.phi for r in runs])


@pytest.mark.parametrize("profile", ks.PROFILE_NAMES)
@pytest.mark.parametrize("seed_compat", [False, True])
@pytest.mark.parametrize("threads", [1, 2])
def test_save_load_advance_equals_a_straight_run(tmp_path, profile, seed_compat, threads):
    spec = ks.RunSpec(16, 300, phi0=0.4, profile=profile, k=0.7, seed=3, seed_compat=seed_compat)
    straight = ks.Automaton(spec, threads=threads)
    whole = straight.advance(60, record_every=RECORD_EVERY)
    first = ks.Automaton(spec, threads=threads)
    head = first.advance(25, record_every=RECORD_EVERY)
    assert first.step == 25
    first.save(tmp_path / "run.ksv")
    later = ks.Automaton.load(tmp_path / "run.ksv", threads=3 - threads)
    tail = later.advance(35, record_every=RECORD_EVERY)
    steps, phi = joined(head, tail)
    np.testing.assert_array_equal(steps, whole.steps)
    np.testing.assert_array_equal(phi, whole.phi)
    np.testing.assert_array_equal(later.lattice, straight.lattice)
    # the whole state (step, parity, every stream, frozen words) is the same
    assert later.to_bytes() == straight.to_bytes()
    # and a straight advance from step 0 is the one-shot run
    assert ks.simulate(whole.spec) == whole
    assert whole.spec.steps == 60


def test_records_count_steps_from_the_start():
    auto = ks.Automaton(height=10, columns=64, seed=1)
    first = auto.advance(7, record_every=3)
    np.testing.assert_array_equal(first.steps, [0, 3, 6, 7])
    second = auto.advance(5, record_every=3)
    np.testing.assert_array_equal(second.steps, [9, 12])
    np.testing.assert_array_equal(second.tau, 0.5 * second.steps / 20)
    assert auto.advance(0).steps.size == 0
    np.testing.assert_array_equal(auto.phi, second.phi[-1])
    assert auto.spec.seed == 1
    # fields given with a spec replace its fields
    assert ks.Automaton(auto.spec, height=10).spec == dataclasses.replace(auto.spec, height=10)


def test_a_frozen_automaton_lands_on_the_end_step():
    auto = ks.Automaton(height=12, columns=200, k=1.0, seed=2)
    run = auto.advance(5000, record_every=1000)
    assert run.stopped_early
    assert auto.step == 5000
    np.testing.assert_array_equal(run.steps, [0, 1000, 2000, 3000, 4000, 5000])
    np.testing.assert_array_equal(auto.phi, np.r_[np.ones(6), np.zeros(6)])


def test_pickled_automaton_continues_the_same():
    auto = ks.Automaton(height=12, columns=300, profile="bagnold", seed=4)
    auto.advance(13)
    copy = pickle.loads(pickle.dumps(auto))
    assert copy.spec == auto.spec
    assert copy.step == 13
    a, b = auto.advance(20), copy.advance(20)
    np.testing.assert_array_equal(a.phi, b.phi)
    assert auto.to_bytes() == copy.to_bytes()


def test_broken_checkpoints_say_what_is_wrong(tmp_path):
    auto = ks.Automaton(height=10, columns=100, seed=5)
    auto.advance(10)
    data = auto.to_bytes()
    path = tmp_path / "run.ksv"
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match=r"checkpoint: .*truncated"):
        ks.Automaton.load(path)
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 4
    with pytest.raises(ValueError, match="checksum"):
        ks.Automaton.from_bytes(bytes(flipped))
    with pytest.raises(ValueError, match="not a kinsieve checkpoint"):
        ks.Automaton.from_bytes(b"\x89PNG\r\n\x1a\n not a checkpoint")
    with pytest.raises(ValueError, match="truncated"):
        ks.Automaton.from_bytes(data[:10])


def test_saving_is_atomic(tmp_path, monkeypatch):
    path = tmp_path / "run.ksv"
    auto = ks.Automaton(height=10, columns=100, seed=6)
    auto.save(path)
    before = path.read_bytes()
    auto.advance(3)

    def fail(self):
        raise KeyboardInterrupt

    monkeypatch.setattr(ks.Automaton, "to_bytes", fail)
    with pytest.raises(KeyboardInterrupt):
        auto.save(path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["run.ksv"]


@pytest.fixture
def interrupt_after():
    """Raise KeyboardInterrupt from a signal handler once a timer of ``seconds`` runs out."""
    if not hasattr(signal, "setitimer"):
        pytest.skip("needs POSIX interval timers")

    def handler(number, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, handler)

    def start(seconds):
        signal.setitimer(signal.ITIMER_REAL, seconds)

    yield start
    signal.setitimer(signal.ITIMER_REAL, 0)
    signal.signal(signal.SIGALRM, previous)


#: 500 rows of a shear band at k = 0.05 are far from frozen after 32 768 steps; a chunk is
#: at most 4096 steps, so the run spans at least eight chunks.
LONG = ks.RunSpec(500, 128, profile="shear_band", k=0.05, seed=8, steps=32_768, record_every=512)


def test_interrupt_and_continue_equals_a_straight_run(interrupt_after):
    straight = ks.Automaton(LONG)
    whole = straight.advance(LONG.steps, record_every=LONG.record_every)
    auto = ks.Automaton(LONG)
    interrupt_after(0.02)
    with pytest.raises(KeyboardInterrupt) as caught:
        auto.advance(LONG.steps, record_every=LONG.record_every)
    stopped = auto.step
    assert 0 < stopped < LONG.steps
    partial = caught.value.partial
    assert partial.steps[-1] <= stopped
    rest = auto.advance(LONG.steps - stopped, record_every=LONG.record_every)
    steps, phi = joined(partial, rest)
    np.testing.assert_array_equal(steps, whole.steps)
    np.testing.assert_array_equal(phi, whole.phi)
    assert auto.to_bytes() == straight.to_bytes()


def test_simulate_attaches_the_records_so_far(interrupt_after):
    interrupt_after(0.02)
    with pytest.raises(KeyboardInterrupt) as caught:
        ks.simulate(LONG, progress=False)
    partial = caught.value.partial
    assert isinstance(partial, ks.Run)
    assert 0 < partial.steps[-1] < LONG.steps
    full = ks.simulate(dataclasses.replace(LONG, steps=int(partial.steps[-1])))
    np.testing.assert_array_equal(partial.phi, full.phi)


@pytest.mark.parametrize("record_every", [512, 3000])
def test_a_partial_run_s_spec_reproduces_it(interrupt_after, record_every):
    spec = dataclasses.replace(LONG, record_every=record_every)
    interrupt_after(0.02)
    with pytest.raises(KeyboardInterrupt) as caught:
        ks.simulate(spec, progress=False, keep_lattice=True)
    partial = caught.value.partial
    assert partial.spec.steps == partial.steps[-1] < spec.steps
    assert partial.steps_planned == spec.steps
    # The lattice is kept only when the run stopped on its last record (a chunk's end may lie
    # past it: chunks end on multiples of 4096 steps under the wide kernels, never on one of
    # 3000 below 32 768).
    on_record = partial.steps_taken == partial.steps[-1]
    assert (partial.lattice is not None) == on_record
    assert ks.simulate(partial.spec, keep_lattice=on_record) == partial


def large_at_the_bottom(height, columns, rows):
    lattice = np.ones((height, columns), dtype=np.uint8)
    lattice[:rows] = 0
    return lattice


@pytest.mark.parametrize("profile", ["simple", "bagnold"])
def test_gate_times_go_on_across_save_and_load(tmp_path, profile):
    gates = [0.2, 0.5, 0.9]
    spec = ks.RunSpec(100, 300, profile=profile, init=large_at_the_bottom(100, 300, 10), seed=4)
    straight = ks.Automaton(spec)
    straight.watch_gates(gates, species="large")
    straight.advance(20_000)
    first = ks.Automaton(spec, threads=1)
    first.watch_gates(gates, species="large")
    first.advance(256)  # a gated chunk is 256 steps: both runs settle on the same chunk
    assert np.isnan(first.gate_steps[-1])
    first.save(tmp_path / "gates.ksv")
    later = pickle.loads(pickle.dumps(ks.Automaton.load(tmp_path / "gates.ksv", threads=2)))
    later.advance(20_000 - 256)
    assert np.all(np.isfinite(straight.gate_steps))
    np.testing.assert_array_equal(later.gate_steps, straight.gate_steps)
    assert later.step == straight.step < 20_000
    # the same streams as the one-shot gate race of the same seed
    race = ks.gate_times(gates, species="large", profile=profile, height=100, columns=300, seed=4)
    np.testing.assert_array_equal(straight.gate_steps, race.steps)
    # settled gates keep their times and no longer stop an advance
    later.advance(10)
    assert later.step == straight.step + 10
    np.testing.assert_array_equal(later.gate_steps, straight.gate_steps)
    later.watch_gates(None)
    assert later.gate_steps is None
    with pytest.raises(ValueError, match="gate heights"):
        later.watch_gates([1.5])


def test_advance_with_gates_is_the_short_form_of_watch_gates(tmp_path):
    gates = [0.2, 0.5, 0.9]
    spec = ks.RunSpec(100, 300, init=large_at_the_bottom(100, 300, 10), seed=4)
    watched = ks.Automaton(spec)
    watched.watch_gates(gates, species="large")
    whole = watched.advance(20_000)
    short = ks.Automaton(spec)
    first = short.advance(256, gates=gates)
    assert np.isnan(first.gate_steps[-1])
    np.testing.assert_array_equal(first.gates, gates)
    short.save(tmp_path / "short.ksv")
    later = ks.Automaton.load(tmp_path / "short.ksv")
    rest = later.advance(20_000 - 256, gates=gates)  # the same gates: timing goes on
    np.testing.assert_array_equal(rest.gate_steps, watched.gate_steps)
    np.testing.assert_array_equal(whole.gate_steps, watched.gate_steps)
    np.testing.assert_array_equal(rest.gate_tau, spec.k * rest.gate_steps / (2 * spec.height))
    assert np.all(np.isfinite(rest.gate_steps))
    with pytest.raises(ValueError, match=r"differ from the gates being watched.*watch_gates"):
        later.advance(10, gates=[0.3])
    with pytest.raises(ValueError, match="differ"):
        later.advance(10, gates=gates, passed=0.5)
    assert ks.Automaton(spec).advance(5).gate_steps is None


def with_spec_text(checkpoint, edit):
    """``checkpoint`` with its spec JSON changed by ``edit`` and the checksum recomputed, by
    the container layout (magic, version, kind, spec, state, CRC-32 of all before it)."""
    at = 8 + 4
    kind_length = int.from_bytes(checkpoint[at : at + 4], "little")
    at += 4 + kind_length
    spec_length = int.from_bytes(checkpoint[at : at + 8], "little")
    spec = json.loads(checkpoint[at + 8 : at + 8 + spec_length])
    edit(spec)
    text = json.dumps(spec).encode()
    rest = checkpoint[at + 8 + spec_length : -4]
    body = checkpoint[:at] + len(text).to_bytes(8, "little") + text + rest
    return body + zlib.crc32(body).to_bytes(4, "little")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda s: s.update(height=41, init="balanced"), "the spec is 41 × 64, the lattice 40"),
        (lambda s: s.update(columns=65), "the spec is 40 × 65"),
        (lambda s: s.update(k=0.25), "bond probabilities"),
        (lambda s: s.update(profile="bagnold"), "bond probabilities"),
        (lambda s: s.update(seed_compat=True), "seed_compat=True"),
        (lambda s: s.update(seed=None), "no seed"),
    ],
)
def test_a_checkpoint_whose_spec_disagrees_with_its_state_is_refused(edit, message):
    auto = ks.Automaton(height=40, columns=64, profile="linear", k=0.5, seed=3)
    auto.advance(7, gates=[0.3, 0.6], species="small")
    good = auto.to_bytes()
    assert ks.Automaton.from_bytes(with_spec_text(good, lambda s: None)).step == 7
    with pytest.raises(ValueError, match=f"spec and its state disagree: .*{re.escape(message)}"):
        ks.Automaton.from_bytes(with_spec_text(good, edit))


@pytest.mark.parametrize(
    ("steps", "edit", "message"),
    [
        (7, lambda s: s.update(phi0=0.25), "the spec's start gives"),
        (7, lambda s: s.update(init="layered", phi0=0.3), "the spec's start gives"),
        (0, lambda s: s.update(seed=4), "not those of seed 4"),
        (
            7,
            lambda s: s.update(watching={"gates": [0.5], "species": "large", "passed": 0.9}),
            "not a RunSpec",
        ),
    ],
)
def test_a_checkpoint_whose_start_or_seed_was_edited_is_refused(steps, edit, message):
    auto = ks.Automaton(height=40, columns=64, profile="linear", k=0.5, seed=3)
    auto.advance(steps, gates=[0.3, 0.6], species="small")
    good = auto.to_bytes()
    assert ks.Automaton.from_bytes(with_spec_text(good, lambda s: None)).step == steps
    with pytest.raises(ValueError, match=f"checkpoint: .*{re.escape(message)}"):
        ks.Automaton.from_bytes(with_spec_text(good, edit))


def test_a_mixture_checkpoint_whose_fractions_were_edited_is_refused():
    auto = ks.Automaton(height=30, columns=90, fractions=[0.2, 0.3, 0.5], seed=5)
    auto.advance(5)
    good = auto.to_bytes()
    assert ks.Automaton.from_bytes(good).step == 5
    edited = with_spec_text(good, lambda s: s.update(fractions=[0.3, 0.2, 0.5]))
    with pytest.raises(ValueError, match="the spec's start gives"):
        ks.Automaton.from_bytes(edited)


def test_the_watched_gates_are_stored_once_in_the_state():
    auto = ks.Automaton(height=40, columns=64, profile="linear", k=0.5, seed=3)
    auto.advance(7, gates=[0.3, 0.6], species="small", passed=0.8)
    described = json.loads(_spec_text(auto.to_bytes()))
    assert "watching" not in described
    loaded = ks.Automaton.from_bytes(auto.to_bytes())
    assert loaded._watching == auto._watching
    np.testing.assert_array_equal(loaded.gate_steps, auto.gate_steps)


def _spec_text(checkpoint):
    """The spec JSON of ``checkpoint`` (container layout: magic, version, kind, spec, …)."""
    at = 8 + 4
    at += 4 + int.from_bytes(checkpoint[at : at + 4], "little")
    spec_length = int.from_bytes(checkpoint[at : at + 8], "little")
    return checkpoint[at + 8 : at + 8 + spec_length]


@pytest.mark.parametrize("fractions", [None, [0.3, 0.3, 0.4]])
def test_an_array_start_checkpoint_loads_and_refuses_another_array(fractions):
    rng = np.random.default_rng(8)
    species = 2 if fractions is None else 3
    sites = rng.integers(0, species, size=(12, 70), dtype=np.uint8)
    spec = ks.RunSpec(12, 70, init=sites, fractions=fractions, seed=2)
    auto = ks.Automaton(spec)
    auto.advance(9)
    good = auto.to_bytes()
    assert ks.Automaton.from_bytes(good).step == 9
    other = np.where(sites == 0, 1, sites).astype(np.uint8)  # fewer of the smallest species
    other_init = dataclasses.replace(spec, init=other).to_dict()["init"]
    edited = with_spec_text(good, lambda s: s.update(init=other_init))
    with pytest.raises(ValueError, match="the spec's start gives"):
        ks.Automaton.from_bytes(edited)


@pytest.mark.parametrize(
    ("spec", "first", "second"),
    [
        # freezes at step 88, during the first advance: the second starts frozen
        (ks.RunSpec(height=20, columns=64, seed=1, steps=1), 100, 100),
        # still mixing after both advances
        (ks.RunSpec(height=20, columns=4096, seed=1, steps=1, profile="bagnold"), 63, 100),
    ],
)
def test_steps_taken_after_advances_is_the_straight_runs(spec, first, second):
    automaton = ks.Automaton(spec)
    automaton.advance(first, record_every=7)
    run = automaton.advance(second, record_every=7)
    straight = ks.simulate(run.spec)
    assert run.steps_taken <= run.steps_planned == first + second
    assert (run.steps_planned, run.steps_taken, run.stopped_early) == (
        straight.steps_planned,
        straight.steps_taken,
        straight.stopped_early,
    )
