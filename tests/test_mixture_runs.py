"""Mixture runs of S species from Python: two species are the binary run bit for bit, every
column keeps its species, a run without remixing sorts by size, the smallest species (and
all but the largest) evolve as binary runs, checkpoints resume exactly, bad inputs are
refused by name."""

import dataclasses
import json
import pickle

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import _core

TERNARY = (0.3, 0.3, 0.4)


def species_per_column(lattice, species):
    """``(species, columns)``: how many sites of each species every column holds."""
    return np.stack([(lattice == s).sum(axis=0) for s in range(species)])


@pytest.mark.parametrize("init", ["balanced", "layered"])
@pytest.mark.parametrize("remix", [0.0, 0.1])
def test_two_fractions_are_the_binary_run_bit_for_bit(init, remix):
    fields = dict(profile="bagnold", k=0.7, init=init, seed=5, steps=300, record_every=20)
    fields["remix"] = remix
    binary = ks.simulate(24, 700, phi0=0.35, keep_lattice=True, **fields)
    mixture = ks.simulate(24, 700, fractions=(0.35, 0.65), keep_lattice=True, **fields)
    np.testing.assert_array_equal(mixture.phi, binary.phi)
    np.testing.assert_array_equal(mixture.fractions, binary.fractions)
    np.testing.assert_array_equal(mixture.steps, binary.steps)
    np.testing.assert_array_equal(mixture.tau, binary.tau)
    # species indices: 0 is small, the binary lattice's 1
    np.testing.assert_array_equal(mixture.lattice, 1 - binary.lattice)
    assert (mixture.phi0, mixture.phi0_realised) == (binary.phi0, binary.phi0_realised)
    assert (mixture.steps_taken, mixture.stopped_early) == (
        binary.steps_taken,
        binary.stopped_early,
    )
    assert mixture.spec.fractions == (0.35, 0.65)
    assert ks.simulate(mixture.spec, keep_lattice=True) == mixture


def test_two_fractions_with_a_sieve_below_one_differ_from_the_binary_run():
    fields = dict(profile="simple", k=0.8, seed=2, steps=60, record_every=20)
    binary = ks.simulate(16, 300, phi0=0.4, **fields)
    sieved = ks.simulate(16, 300, fractions=(0.4, 0.6), sieve=((1, 0.5), (1, 1)), **fields)
    np.testing.assert_array_equal(sieved.phi[0], binary.phi[0])
    assert not np.array_equal(sieved.phi, binary.phi)

    # half the swap rate: the small particles sink more slowly
    def mean_height(run):
        return (run.phi @ run.zeta) / run.phi.sum(axis=1)

    assert np.all(mean_height(sieved)[1:] > mean_height(binary)[1:])


def test_a_ternary_run_records_every_species_and_keeps_every_column():
    spec = ks.RunSpec(30, 500, fractions=TERNARY, profile="bagnold", k=0.6, remix=0.02, seed=4)
    start = ks.initial_lattice(30, 500, fractions=TERNARY, seed=4)
    run = ks.simulate(dataclasses.replace(spec, steps=2000, record_every=100), keep_lattice=True)
    assert run.fractions.shape == (21, 3, 30)
    assert run.fractions.dtype == np.float64
    np.testing.assert_array_equal(run.phi, run.fractions[:, 0])
    np.testing.assert_allclose(run.fractions.sum(axis=1), 1.0, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(run.fractions[0], species_per_column(start.T, 3) / 500)
    assert run.lattice.dtype == np.uint8
    assert run.lattice.max() == 2
    np.testing.assert_array_equal(species_per_column(run.lattice, 3), species_per_column(start, 3))
    assert not np.array_equal(run.lattice, start)
    assert run.tau[-1] == pytest.approx(0.6 * 2000 / 60)
    np.testing.assert_array_equal(run.zeta, (np.arange(30) + 0.5) / 30)
    assert run.phi0 == 0.3


def test_initial_lattice_is_the_start_simulate_builds():
    for init in ("balanced", "layered"):
        start = ks.initial_lattice(20, 130, fractions=(0.2, 0.5, 0.3), init=init, seed=9)
        run = ks.simulate(20, 130, fractions=(0.2, 0.5, 0.3), init=init, seed=9, steps=0)
        automaton = ks.Automaton(
            height=20, columns=130, fractions=(0.2, 0.5, 0.3), init=init, seed=9
        )
        np.testing.assert_array_equal(automaton.lattice, start)
        np.testing.assert_array_equal(run.fractions[0], automaton.fractions)
        np.testing.assert_array_equal(run.fractions[0], species_per_column(start.T, 3) / 130)


def test_without_remixing_a_long_run_ends_sorted_by_size_in_every_column():
    fractions = (0.25, 0.35, 0.15, 0.25)
    start = ks.initial_lattice(12, 400, fractions=fractions, seed=3)
    run = ks.simulate(
        12, 400, fractions=fractions, profile="simple", k=1.0, seed=3, steps=20_000,
        record_every=1000, keep_lattice=True,
    )  # fmt: skip
    assert run.stopped_early
    # row 0 at the bottom: species indices never fall going up
    assert np.all(np.diff(run.lattice.astype(int), axis=0) >= 0)
    np.testing.assert_array_equal(species_per_column(run.lattice, 4), species_per_column(start, 4))


def test_an_array_start_holds_species_indices():
    rng = np.random.default_rng(1)
    sites = rng.integers(0, 3, size=(10, 40))
    run = ks.simulate(10, 40, fractions=TERNARY, init=sites, seed=1, steps=50, keep_lattice=True)
    np.testing.assert_array_equal(run.spec.init.array(), sites)
    np.testing.assert_array_equal(species_per_column(run.lattice, 3), species_per_column(sites, 3))
    np.testing.assert_array_equal(run.fractions[0], species_per_column(sites.T, 3) / 40)
    spec = ks.RunSpec.from_dict(json.loads(json.dumps(run.spec.to_dict())))
    assert spec == run.spec
    assert ks.simulate(spec, keep_lattice=True) == run


def test_a_two_species_array_start_is_the_binary_one_with_indices():
    sites = np.random.default_rng(2).integers(0, 2, size=(12, 90))
    fields = dict(profile="linear", k=0.9, seed=3, steps=120, record_every=30, keep_lattice=True)
    mixture = ks.simulate(12, 90, fractions=(0.5, 0.5), init=sites, **fields)
    binary = ks.simulate(12, 90, init=1 - sites, **fields)
    np.testing.assert_array_equal(mixture.phi, binary.phi)
    np.testing.assert_array_equal(mixture.lattice, 1 - binary.lattice)


def _mean_heights(height, columns, seeds, **fields):
    """Per seed: the mean height ζ of the smallest species and of all but the largest, at
    each record, ``(seeds, 2, records)``."""
    zeta = (np.arange(height) + 0.5) / height
    out = []
    for seed in seeds:
        run = ks.simulate(height, columns, seed=seed, **fields)
        if run.fractions.shape[1] == 2:
            small, all_but_largest = run.fractions[:, 0], run.fractions[:, 0]
        else:
            small = run.fractions[:, 0]
            all_but_largest = 1.0 - run.fractions[:, -1]
        out.append([(f @ zeta) / f.sum(axis=1) for f in (small, all_but_largest)])
    return np.array(out)


def test_with_sieve_one_the_smallest_and_all_but_the_largest_evolve_as_binary_runs():
    """Species 0 sees species 1 and 2 alike, so its indicator is a binary run at φ0 = x_0;
    species 2 sees 0 and 1 alike, so "all but the largest" is a binary run at 1 − x_2.
    Compared at five records (up to t_c) by the mean height of each, over 16 independent runs of 300
    columns each (different seeds); the standard error of a difference comes from the
    run-to-run variance of both ensembles, tolerance 4 SE."""
    height, columns, seeds = 40, 300, range(16)
    # t_c = 2 height / k = 100 steps: records at 0.2, 0.4, … 1 t_c, while they segregate
    fields = dict(profile="bagnold", k=0.8, steps=100, record_every=20)
    mixture = _mean_heights(height, columns, seeds, fractions=(0.25, 0.35, 0.4), **fields)
    small = _mean_heights(height, columns, range(100, 116), phi0=0.25, **fields)
    not_largest = _mean_heights(height, columns, range(200, 216), phi0=0.6, **fields)
    for k, binary in ((0, small), (1, not_largest)):
        a, b = mixture[:, k], binary[:, 0]
        delta = a.mean(axis=0) - b.mean(axis=0)
        se = np.sqrt(a.var(axis=0, ddof=1) / len(a) + b.var(axis=0, ddof=1) / len(b))
        # the start is balanced: both begin at the mean height 1/2 exactly
        assert np.all(se[1:] > 0)
        assert np.all(np.abs(delta[1:]) <= 4 * se[1:]), (k, delta, se)
        # and the runs do segregate over the records compared
        assert abs(a.mean(axis=0)[-1] - 0.5) > 10 * se[-1]


def test_a_ternary_automaton_resumes_bit_for_bit_across_checkpoints_and_pickles(tmp_path):
    spec = ks.RunSpec(
        18, 600, fractions=(0.2, 0.3, 0.5), sieve=((1, 0.7, 1), (0, 1, 0.4), (0, 0, 1)),
        profile="linear", k=0.6, remix=0.03, seed=8,
    )  # fmt: skip
    assert ks.RunSpec.from_dict(json.loads(json.dumps(spec.to_dict()))) == spec
    straight = ks.Automaton(spec)
    whole = straight.advance(400, record_every=10)
    first = ks.Automaton(spec)
    head = first.advance(150, record_every=10)
    first.save(tmp_path / "ternary.ksc")
    loaded = ks.Automaton.load(tmp_path / "ternary.ksc")
    assert loaded.spec == spec
    tail = loaded.advance(250, record_every=10)
    np.testing.assert_array_equal(np.concatenate([head.fractions, tail.fractions]), whole.fractions)
    np.testing.assert_array_equal(loaded.lattice, straight.lattice)
    assert loaded.lattice.max() == 2
    pickled = pickle.loads(pickle.dumps(first))
    pickled.advance(250, record_every=10)
    np.testing.assert_array_equal(pickled.lattice, straight.lattice)


def test_corrupted_or_inconsistent_ternary_checkpoints_are_refused():
    spec = ks.RunSpec(12, 100, fractions=TERNARY, seed=1)
    automaton = ks.Automaton(spec)
    data = bytearray(automaton.to_bytes())
    data[len(data) // 2] ^= 0xFF
    with pytest.raises(ValueError, match="checkpoint"):
        ks.Automaton.from_bytes(bytes(data))
    four = dataclasses.replace(spec, fractions=(0.25, 0.25, 0.25, 0.25))
    with pytest.raises(ValueError, match="4 species, the state's lattice 3"):
        ks.Automaton.from_bytes(automaton._core.to_bytes(json.dumps(four.to_dict())))
    sieved = dataclasses.replace(spec, sieve=((1, 0.5, 1), (1, 1, 1), (1, 1, 1)))
    with pytest.raises(ValueError, match="sieve differs"):
        ks.Automaton.from_bytes(automaton._core.to_bytes(json.dumps(sieved.to_dict())))
    binary = ks.RunSpec(12, 100, seed=1)
    with pytest.raises(ValueError, match="2 species, the state's lattice 3"):
        ks.Automaton.from_bytes(automaton._core.to_bytes(json.dumps(binary.to_dict())))


def test_gates_are_refused_with_more_than_two_species():
    automaton = ks.Automaton(height=20, columns=64, fractions=TERNARY, seed=3)
    with pytest.raises(ValueError, match=r"gates time small and large.*3 species"):
        automaton.watch_gates([0.5])
    with pytest.raises(ValueError, match="gates time small and large"):
        automaton.advance(10, gates=[0.5])


@pytest.mark.parametrize(
    ("fields", "error", "words"),
    [
        ({"fractions": (0.3, 0.3, 0.3)}, ValueError, "fractions: must sum to 1"),
        (
            {"fractions": (1.2, -0.2)},
            ValueError,
            r"fractions: fraction 0 is 1.2; each must lie in \[0, 1\]",
        ),
        ({"fractions": (1.0,)}, ValueError, "fractions: a mixture needs at least 2 species"),
        ({"fractions": (0.1,) * 10}, ValueError, "fractions: a mixture needs 2 to 8"),
        ({"fractions": (0.5, float("nan"), 0.5)}, ValueError, "fractions must not contain NaN"),
        ({"fractions": ("a", "b")}, TypeError, "fractions"),
        ({"fractions": TERNARY, "phi0": 0.3}, ValueError, "fractions replace phi0"),
        ({"sieve": ((1, 1), (1, 1))}, ValueError, "sieve needs a mixture run"),
        ({"fractions": TERNARY, "sieve": ((1, 1), (1, 1))}, ValueError, r"sieve: must be 3 × 3"),
        ({"fractions": TERNARY, "sieve": np.full((3, 3), np.nan)}, ValueError, "sieve must not"),
        (
            {"fractions": TERNARY, "sieve": np.full((3, 3), 1.5)},
            ValueError,
            r"sieve: entry \[0, 1\] is 1.5",
        ),
        ({"fractions": TERNARY, "remix": 0.6, "k": 0.5}, ValueError, r"remix: at bond \d+.*> 1"),
        ({"fractions": TERNARY, "remix": -0.1}, ValueError, "remix"),
        (
            {"fractions": TERNARY, "init": np.full((20, 10), 3)},
            ValueError,
            r"init: site .* holds 3",
        ),
        ({"fractions": TERNARY, "init": np.full((20, 10), -1)}, ValueError, "init array"),
        ({"fractions": TERNARY, "init": np.full((20, 10), 0.5)}, ValueError, "init array"),
    ],
)
def test_bad_mixture_inputs_are_refused_by_name(fields, error, words):
    fields = {"profile": "simple", **fields}
    with pytest.raises(error, match=words):
        ks.RunSpec(20, 10, **fields)
    with pytest.raises(error, match=words):
        ks.simulate(20, 10, steps=5, **fields)
    with pytest.raises(error, match=words):
        ks.Automaton(height=20, columns=10, **fields)


def test_the_core_refuses_a_sieve_that_lifts_a_swap_above_one():
    p = np.full(9, 0.9)
    sieve = np.full((3, 3), 0.5)
    sieve[0, 2] = 1.0  # only species 0 above 2: 0.9 · 1 + 0.2 > 1

    def core_spec(fractions, sieve):
        return _core.RunSpec(
            10, 16, p, init="balanced", phi0=None, fractions=fractions, sieve=sieve,
            remix=0.2, seed=1, seed_compat=False,
        )  # fmt: skip

    with pytest.raises(ValueError, match=r"remix: at bond 0 species 0 above 2 .* = 1\.1 > 1"):
        core_spec([0.3, 0.3, 0.4], sieve)
    sieve[0, 2] = 0.5
    core_spec([0.3, 0.3, 0.4], sieve)  # 0.9 · 0.5 + 0.2 ≤ 1
    with pytest.raises(ValueError, match="fractions"):
        core_spec([0.1] * (_core.MAX_SPECIES + 1), None)


def test_initial_lattice_refuses_bad_fractions_by_name():
    with pytest.raises(ValueError, match="fractions: must sum to 1"):
        ks.initial_lattice(10, 10, fractions=(0.5, 0.6))
    with pytest.raises(ValueError, match="fractions replace phi0"):
        ks.initial_lattice(10, 10, fractions=(0.5, 0.5), phi0=0.2)
    # the one check of the spec, as simulate and Automaton make it
    with pytest.raises(ValueError, match="fractions: a mixture needs 2 to 8"):
        ks.initial_lattice(10, 10, fractions=(0.1,) * 10)
