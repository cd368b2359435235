"""RunSpec: validated, normalised, hashable, picklable, JSON round trip, and it reproduces runs."""

import dataclasses
import json
import pickle

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import _core
from kinsieve.profiles import bond_probabilities


def shear(zeta):
    return 1.0 - zeta**2


def specs():
    start = ks.initial_lattice(6, 40, phi0=0.4, seed=3)
    return [
        ks.RunSpec(10, 64, phi0=0.3, profile="bagnold", seed=2, steps=30, record_every=7),
        ks.RunSpec(10, 64, profile=np.linspace(0.1, 0.9, 9), k=0.4, seed_compat=True),
        ks.RunSpec(10, 64, profile=shear, seed=5),
        ks.RunSpec(6, 40, init=start, seed=1, steps=12),
    ]


def test_a_callable_profile_is_sampled_into_bond_probabilities():
    spec = ks.RunSpec(10, 64, profile=shear, k=0.5, seed_compat=True)
    expected = bond_probabilities(shear, 0.5, 10, True)
    assert spec.profile == tuple(expected.tolist())
    np.testing.assert_array_equal(spec.probabilities(), expected)


def test_arrays_become_hashable_values():
    spec = specs()[3]
    assert isinstance(spec.init, ks.InitLattice)
    np.testing.assert_array_equal(spec.init.array(), ks.initial_lattice(6, 40, phi0=0.4, seed=3))
    assert isinstance(specs()[1].profile, tuple)
    assert len({*specs(), *specs()}) == 4


@pytest.mark.parametrize("index", range(4))
def test_pickle_and_json_round_trip_exactly(index):
    spec = specs()[index]
    assert pickle.loads(pickle.dumps(spec)) == spec
    data = json.loads(json.dumps(spec.to_dict()))
    again = ks.RunSpec.from_dict(data)
    assert again == spec
    assert hash(again) == hash(spec)


def test_replace_validates():
    spec = specs()[0]
    assert dataclasses.replace(spec, phi0=0.25).phi0 == 0.25
    with pytest.raises(ValueError, match="phi0"):
        dataclasses.replace(spec, phi0=1.5)
    with pytest.raises(ValueError, match="profile"):
        dataclasses.replace(spec, profile="bagnlod")
    with pytest.raises(TypeError, match="seed_compat"):
        dataclasses.replace(spec, seed_compat="no")
    with pytest.raises(ValueError, match="init"):
        dataclasses.replace(specs()[3], columns=41)
    with pytest.raises(ValueError, match="one value per bond"):
        dataclasses.replace(specs()[1], height=11)
    with pytest.raises(ValueError, match="bond"):
        ks.RunSpec(10, 64, profile=np.full(9, 1.5))
    with pytest.raises(ValueError, match=r"site \(row 0, column 0\)"):
        ks.RunSpec(4, 4, init=np.full((4, 4), 2, dtype=np.uint8))


def test_from_dict_names_what_is_wrong():
    with pytest.raises(ValueError, match=r"unknown keys.*'colour'"):
        ks.RunSpec.from_dict({"height": 4, "columns": 4, "colour": "red"})
    with pytest.raises(ValueError, match="columns"):
        ks.RunSpec.from_dict({"height": 4})
    bad = specs()[3].to_dict()
    bad["init"]["bits"] = "AAAA"
    with pytest.raises(ValueError, match="init"):
        ks.RunSpec.from_dict(bad)


@pytest.mark.parametrize("index", range(4))
@pytest.mark.parametrize("keep_lattice", [False, True])
def test_a_runs_spec_reproduces_it(index, keep_lattice):
    run = ks.simulate(specs()[index], keep_lattice=keep_lattice, threads=1)
    assert run.spec.seed is not None
    assert run.spec.steps == run.steps_planned
    again = ks.simulate(run.spec, keep_lattice=keep_lattice, threads=2)
    assert again == run
    other = ks.simulate(dataclasses.replace(run.spec, seed=run.spec.seed + 1))
    assert other != run


def test_the_keyword_form_makes_the_same_spec():
    run = ks.simulate(10, 64, phi0=0.3, profile=shear, k=0.5, steps=20, seed=4)
    assert run.spec == ks.RunSpec(10, 64, phi0=0.3, profile=shear, k=0.5, steps=20, seed=4)
    assert run.profile == "shear"
    assert ks.simulate(run.spec) == run
    # fields given with a spec replace its fields
    assert ks.simulate(run.spec, phi0=0.4) == ks.simulate(dataclasses.replace(run.spec, phi0=0.4))


@pytest.mark.parametrize("shape", [(3, 5), (7, 129), (203, 1301)])
def test_a_given_start_reaches_the_core_packed_site_for_site(shape):
    """The spec hands a binary start to the core packed (numpy's packbits layout), also for
    ragged rows and above the size where the core converts in parallel."""
    height, columns = shape
    rng = np.random.default_rng(7)
    sites = (rng.random(shape) < 0.4).astype(np.uint8)
    spec = ks.RunSpec(height, columns, init=sites, seed=1, steps=0)
    assert np.array_equal(ks.Automaton(spec).lattice, sites)
    p = np.ascontiguousarray(spec.probabilities())
    packed = spec.init.bits

    def core_spec(init, fractions=None):
        return _core.RunSpec(
            height, columns, p, init=init, phi0=None, fractions=fractions, sieve=None,
            remix=0.0, seed=1, seed_compat=False,
        )  # fmt: skip

    with pytest.raises(ValueError, match="packed bytes do not hold"):
        core_spec(packed[:-1])
    if (height * columns) % 8:
        padded = packed[:-1] + bytes([packed[-1] | 1])  # bit 0 of the last byte is padding
        with pytest.raises(ValueError, match="past the last site"):
            core_spec(padded)
    with pytest.raises(ValueError, match="2 species but the rule has 3"):
        core_spec(packed, fractions=[0.2, 0.3, 0.5])
