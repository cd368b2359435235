"""The automaton's calling convention and its one spec: a spec or its fields make the same
call, every check runs once per call, and a mixture run's phi0 means one thing."""

import dataclasses
import json
import pickle

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import _core

FIELDS = {"phi0": 0.3, "profile": "bagnold", "seed": 4, "steps": 12}


def same_run(a, b):
    """Two runs with the same records and spec (their timings differ)."""
    assert a.spec == b.spec
    np.testing.assert_array_equal(a.phi, b.phi)


def test_simulate_takes_a_spec_or_its_fields_positionally_or_by_keyword():
    spec = ks.RunSpec(20, 64, **FIELDS)
    by_spec = ks.simulate(spec)
    same_run(ks.simulate(20, 64, **FIELDS), by_spec)
    same_run(ks.simulate(height=20, columns=64, **FIELDS), by_spec)
    same_run(ks.simulate(20, 64, 0.3, "bagnold", seed=4, steps=12), by_spec)
    shorter = ks.simulate(spec, steps=5)
    same_run(shorter, ks.simulate(dataclasses.replace(spec, steps=5)))
    assert shorter.spec.steps == 5


def test_the_automaton_takes_a_spec_or_its_fields_positionally_or_by_keyword():
    spec = ks.RunSpec(20, 64, **FIELDS)
    lattices = [
        ks.Automaton(spec).lattice,
        ks.Automaton(20, 64, **FIELDS).lattice,
        ks.Automaton(height=20, columns=64, **FIELDS).lattice,
        ks.Automaton(20, 64, 0.3, "bagnold", seed=4).lattice,
    ]
    for lattice in lattices[1:]:
        np.testing.assert_array_equal(lattice, lattices[0])
    assert ks.Automaton(spec, seed=5).spec == dataclasses.replace(spec, seed=5)
    assert ks.Automaton(20, 64).spec.seed is not None


def test_initial_lattice_takes_a_spec_or_its_fields_and_builds_its_start():
    spec = ks.RunSpec(20, 64, phi0=0.3, init="layered", seed=4)
    start = ks.initial_lattice(spec)
    np.testing.assert_array_equal(ks.initial_lattice(20, 64, 0.3, init="layered", seed=4), start)
    np.testing.assert_array_equal(
        ks.initial_lattice(height=20, columns=64, phi0=0.3, init="layered", seed=4), start
    )
    np.testing.assert_array_equal(ks.initial_lattice(spec, init="balanced"), ks.Automaton(
        dataclasses.replace(spec, init="balanced")
    ).lattice)  # fmt: skip
    mixture = ks.RunSpec(20, 64, fractions=(0.2, 0.3, 0.5), seed=2)
    np.testing.assert_array_equal(ks.initial_lattice(mixture), ks.Automaton(mixture).lattice)


@pytest.mark.parametrize(
    "call",
    [
        lambda *spec, **fields: ks.simulate(*spec, **fields),
        lambda *spec, **fields: ks.Automaton(*spec, **fields),
        lambda *spec, **fields: ks.initial_lattice(*spec, **fields),
    ],
)
def test_fields_given_with_a_spec_are_checked_again(call):
    spec = ks.RunSpec(20, 64, seed=1, steps=3)
    with pytest.raises(ValueError, match="phi0"):
        call(spec, phi0=1.5)
    with pytest.raises(ValueError, match="remix"):
        call(spec, remix=0.7)  # f + q = 1.2 on every bond
    with pytest.raises(TypeError, match="colour"):
        call(spec, colour="red")
    with pytest.raises(TypeError, match="by keyword"):
        call(spec, 0.4)


def test_options_stay_keywords_of_the_engine():
    spec = ks.RunSpec(10, 64, seed=1, steps=3)
    with pytest.raises(TypeError, match="threads"):
        ks.RunSpec(10, 64, threads=1)
    run = ks.simulate(spec, threads=1, keep_lattice=True, progress=False)
    assert run.lattice is not None
    with pytest.raises(TypeError, match=r"unknown RunSpec field.*keep_lattice"):
        ks.Automaton(spec, keep_lattice=True)


def counting_checks(monkeypatch):
    """Count the calls of every check of the core Python can reach, and of the bond
    probabilities and the core's spec, as they are made during a call."""
    counts = {}

    def counted(name, function):
        def wrapper(*args, **kwargs):
            counts[name] = counts.get(name, 0) + 1
            return function(*args, **kwargs)

        return wrapper

    names = [n for n in dir(_core) if n.startswith("check_") and n != "check_run_memory"]
    for name in [*names, "bond_probabilities", "RunSpec"]:
        monkeypatch.setattr(_core, name, counted(name, getattr(_core, name)))
    return counts


@pytest.mark.parametrize(
    "fields",
    [
        {"remix": 0.1},
        {"fractions": (0.2, 0.3, 0.5), "sieve": np.full((3, 3), 0.5), "remix": 0.1},
        {"profile": "linear", "seed_compat": True},
    ],
)
def test_every_check_runs_once_per_call(monkeypatch, fields):
    counts = counting_checks(monkeypatch)
    ks.simulate(20, 64, steps=10, **fields)
    assert counts.pop("RunSpec") == 1  # the spec is made, and checked, once
    assert all(n <= 1 for n in counts.values()), counts
    counts.clear()
    ks.Automaton(20, 64, **fields)
    assert counts.pop("RunSpec") == 1
    assert all(n <= 1 for n in counts.values()), counts


def test_a_spec_keeps_its_core_spec_out_of_eq_hash_repr_and_pickle():
    spec = ks.RunSpec(10, 64, remix=0.1, seed=3, steps=4)
    assert isinstance(spec.core_spec, _core.RunSpec)
    assert "core" not in repr(spec)
    again = pickle.loads(pickle.dumps(spec))
    assert again == spec
    assert hash(again) == hash(spec)
    assert again.core_spec is not spec.core_spec  # made again from the fields
    np.testing.assert_array_equal(again.probabilities(), spec.probabilities())
    same_run(ks.simulate(again), ks.simulate(spec))
    assert "_core_spec" not in json.dumps(spec.to_dict())


def test_phi0_and_fractions_are_one_or_the_other():
    for phi0 in (0.5, 0.2, 0.4):
        with pytest.raises(ValueError, match="fractions replace phi0"):
            ks.RunSpec(10, 64, phi0=phi0, fractions=(0.2, 0.8))
    # phi0 not given is None, the start's share 0.5; a binary spec takes fractions so
    binary = ks.RunSpec(10, 64, seed=1, steps=3)
    assert binary.phi0 is None
    assert binary.small_fraction() == 0.5
    np.testing.assert_array_equal(ks.initial_lattice(binary), ks.initial_lattice(binary, phi0=0.5))
    assert dataclasses.replace(binary, fractions=(0.2, 0.8)).small_fraction() == 0.2


def test_a_mixture_runs_phi0_is_the_share_of_its_smallest_species():
    spec = ks.RunSpec(20, 64, fractions=(0.2, 0.3, 0.5), seed=1, steps=4)
    assert spec.phi0 is None
    assert spec.small_fraction() == 0.2
    run = ks.simulate(spec)
    assert run.phi0 == 0.2
    # replacing the fractions of a mixture spec, or dropping them, needs no phi0
    other = dataclasses.replace(spec, fractions=(0.6, 0.4))
    assert ks.simulate(other).phi0 == 0.6
    assert dataclasses.replace(spec, fractions=None).small_fraction() == 0.5


def test_a_checkpoint_written_before_phi0_could_be_none_still_loads():
    automaton = ks.Automaton(20, 64, fractions=(0.2, 0.3, 0.5), seed=1)
    automaton.advance(5)
    old = automaton.spec.to_dict()
    old["phi0"] = 0.5  # what a mixture spec held as its default then
    loaded = ks.Automaton.from_bytes(automaton._core.to_bytes(json.dumps(old)))
    assert loaded.spec == automaton.spec
    np.testing.assert_array_equal(loaded.lattice, automaton.lattice)
    assert ks.RunSpec.from_dict(old) == automaton.spec


def test_the_binding_takes_the_core_spec_as_it_is():
    spec = ks.RunSpec(10, 64, seed=7)
    core = _core.Automaton(spec.core_spec)
    np.testing.assert_array_equal(core.lattice(), ks.Automaton(spec).lattice)
    with pytest.raises(ValueError, match="seed"):
        _core.Automaton(ks.RunSpec(10, 64).core_spec)  # its seed is still to be drawn
    with pytest.raises(TypeError):
        _core.Automaton(spec)


def test_the_shares_and_the_sieve_of_a_run_are_checked_by_its_core_spec_alone(monkeypatch):
    """The value checks the core spec makes (phi0 in [0, 1], shares summing to 1, sieve
    entries in [0, 1]) are not made again in Python first."""
    from kinsieve import _validate

    calls = []
    for name in ("fraction", "fractions", "sieve"):
        original = getattr(_validate, name)

        def spy(*args, _original=original, _name=name, **kwargs):
            calls.append((_name, args[0] if args else None))
            return _original(*args, **kwargs)

        monkeypatch.setattr(_validate, name, spy)
    ks.simulate(20, 64, steps=4, phi0=0.3, seed=1)
    ks.simulate(20, 64, steps=4, fractions=(0.3, 0.3, 0.4), sieve=np.ones((3, 3)), seed=1)
    assert [call for call in calls if call[0] != "fraction" or call[1] == "phi0"] == []
