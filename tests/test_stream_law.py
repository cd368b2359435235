"""The law of the automaton and of its balanced start does not depend on the random stream.

Every ensemble of :mod:`stream_law` is run by the current build with seeds of its own, and each
statistic (band fractions, triple points, 90% segregation times, gate times, the variation of
64-column blocks, whole-lattice statistics of balanced starts) is compared, as a pooled
two-sample z, with the fixture of random stream version 1 and, for the kinds the numpy
automaton can measure, with the same ensemble run by it. No |z| may exceed
:data:`stream_law.TOLERANCE` (4.5 standard errors; its module says why). A new stream changes
every seeded value but must pass these unchanged.
"""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest

from kinsieve.gates import replica_seeds
from stream_law import (
    ENSEMBLES,
    FIXTURE,
    NUMPY_KINDS,
    NUMPY_REPLICAS,
    STREAM_VERSION,
    TEST_REPLICAS,
    TOLERANCE,
    Ensemble,
    Summary,
    lane_statistics,
    load_fixture,
    measure,
    measure_numpy,
    seed_of,
    statistic_names,
    table,
    z_scores,
)

BY_NAME = {e.name: e for e in ENSEMBLES}
DYNAMICS = [e.name for e in ENSEMBLES if e.kind in NUMPY_KINDS]


@functools.cache
def _now(name: str) -> Summary:
    ensemble = BY_NAME[name]
    return Summary.of(measure(ensemble, seed_of(ensemble, "current"), TEST_REPLICAS))


@functools.cache
def _numpy(name: str) -> Summary:
    ensemble = BY_NAME[name]
    return Summary.of(measure_numpy(ensemble, seed_of(ensemble, "numpy"), NUMPY_REPLICAS))


@functools.cache
def _stream_1() -> dict[str, dict]:
    return load_fixture()


def _assert_same_law(ensemble: Ensemble, a: Summary, b: Summary, labels: tuple[str, str]):
    # NaN (a gate never passed) fails too
    assert np.all(np.abs(z_scores(a, b)) <= TOLERANCE), table(ensemble, a, b, labels)


def test_the_fixture_holds_every_ensemble_as_defined_and_other_seeds():
    document = _stream_1()
    assert [e["name"] for e in document.values()] == [e.name for e in ENSEMBLES]
    drawn: set[int] = set()
    for ensemble in ENSEMBLES:
        stored = document[ensemble.name]
        assert stored["spec"] == ensemble.spec.to_dict(), ensemble.name
        assert stored["statistics"] == statistic_names(ensemble), ensemble.name
        assert stored["seed"] == seed_of(ensemble, "fixture")
        assert len(stored["mean"]) == len(stored["se"]) == len(stored["statistics"])
        # no replica seed is used twice, within an ensemble's roles or across ensembles
        for role, replicas in (
            ("fixture", stored["replicas"]),
            ("current", TEST_REPLICAS),
            ("numpy", 2 * NUMPY_REPLICAS),
        ):
            seeds = set(replica_seeds(seed_of(ensemble, role), replicas))
            assert len(seeds) == replicas
            assert not drawn & seeds, (ensemble.name, role)
            drawn |= seeds


def test_the_fixture_says_what_drew_it():
    document = json.loads(FIXTURE.read_text(encoding="utf-8"))
    assert document["stream_version"] == STREAM_VERSION == 1
    assert document["kinsieve_version"] == "0.1.0"
    assert document["command"].endswith("tests/stream_law.py")


def test_the_pooled_z_finds_a_shift_and_passes_a_sample_of_the_same_law():
    rng = np.random.default_rng(4)
    same = Summary.of(rng.normal(0.0, 1.0, (400, 3)))
    other = Summary.of(rng.normal(0.0, 1.0, (100, 3)))
    shifted = Summary.of(rng.normal([0.0, 0.0, 0.7], 1.0, (100, 3)))
    assert np.max(np.abs(z_scores(same, other))) < 3.0
    z = z_scores(same, shifted)
    assert abs(z[2]) > 5.0 > np.max(np.abs(z[:2]))
    # a statistic held at one value: equal is no difference, unequal is an infinite one
    fixed = Summary(np.array([1.0, 1.0]), np.zeros(2), 10)
    moved = Summary(np.array([1.0, 0.5]), np.zeros(2), 10)
    assert z_scores(fixed, moved).tolist() == [0.0, math.inf]


def test_the_lane_statistic_sees_columns_that_vary_together():
    # independent columns: no excess; each column copied to its neighbour: about 1 (the
    # block sum of pairs has twice the variance of independent columns)
    rng = np.random.default_rng(1)
    sites = rng.random((64, 8192)) < 0.3
    assert np.max(np.abs(lane_statistics(sites))) < 0.5
    sites[:, 1::2] = sites[:, ::2]
    assert np.min(lane_statistics(sites)) > 0.5


@pytest.mark.slow
@pytest.mark.parametrize("name", DYNAMICS)
def test_the_automaton_samples_the_numpy_automaton_s_law(name):
    ensemble = BY_NAME[name]
    _assert_same_law(ensemble, _now(name), _numpy(name), ("now", "numpy"))


@pytest.mark.slow
@pytest.mark.parametrize("name", [e.name for e in ENSEMBLES])
def test_the_automaton_and_its_start_sample_the_law_of_stream_1(name):
    ensemble = BY_NAME[name]
    stream_1 = Summary.from_dict(_stream_1()[name])
    _assert_same_law(ensemble, _now(name), stream_1, ("now", "stream 1"))


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "species", "share"),
    [
        ("balanced start 200x8192", "", 0.3),
        ("mixture start 64x2048", "species 0 ", 0.25),
        ("mixture start 64x2048", "species 0+1 ", 0.5),
    ],
)
def test_balanced_starts_hold_the_exact_mean_of_small_neighbours_in_a_row(name, species, share):
    # With equal margins every pair of columns is alike under the uniform law: a row of r
    # small among L columns holds r (r - 1) / L side-by-side small pairs on average, exactly.
    ensemble = BY_NAME[name]
    columns = ensemble.spec.columns
    r = round(share * columns)
    exact = r * (r - 1) / columns**2
    now = _now(name)
    statistic = statistic_names(ensemble).index(f"{species}row neighbours per site")
    z = (now.mean[statistic] - exact) / now.se[statistic]
    assert abs(z) <= TOLERANCE, (now.mean[statistic], exact, z)


def test_the_ensembles_read_bands_at_recorded_steps():
    for ensemble in ENSEMBLES:
        if ensemble.kind in ("profile", "mixture"):
            spec = ensemble.spec
            assert all(t % spec.record_every == 0 or t == spec.steps for t in ensemble.at)
            assert max(ensemble.at) <= spec.steps
