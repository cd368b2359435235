"""The balanced start is uniform over the lattices with its margins, through the public call.

The core's tests enumerate small classes (4 × 4, 6 × 6, ...), whose lines fit in one word.
Here the start comes from :func:`kinsieve.initial_lattice` as a user gets it, and the classes
include lines of several words and of several 512-bit vectors, where a vectorised trade could
go wrong: a lattice of H rows whose columns each hold one small particle is a uniform
arrangement of the row labels, so the labels on a few chosen columns (either side of word
boundaries) have an exact multivariate hypergeometric law, and the same holds for the columns
of the transposed lattice. Each class gets a χ² test of the observed patterns against that law
at significance 1e-4 (the core's uniformity tests use the same), with at least 30 expected
samples per pattern.
"""

from __future__ import annotations

import math
from collections import Counter
from itertools import product

import numpy as np
import pytest
from scipy.stats import chi2

import kinsieve as ks

#: Significance of each uniformity test: a uniform sampler fails one in 10^4.
ALPHA = 1e-4


def _chi_square_p(observed: Counter, law: dict[tuple[int, ...], float], samples: int) -> float:
    assert set(observed) <= set(law), "a sample outside the class"
    statistic = sum((observed[s] - samples * p) ** 2 / (samples * p) for s, p in law.items())
    return float(chi2.sf(statistic, len(law) - 1))


def _falling(n: int, m: int) -> int:
    return math.prod(range(n - m + 1, n + 1))


def _label_law(lines: int, length: int, chosen: int) -> dict[tuple[int, ...], float]:
    """Law of the labels of ``chosen`` positions of a uniform arrangement of ``length`` labels,
    ``length / lines`` of each of ``lines`` labels: prod_h (r)_{m_h} / (length)_{chosen}."""
    per_label = length // lines
    law = {}
    for labels in product(range(lines), repeat=chosen):
        counts = np.bincount(labels, minlength=lines)
        ways = math.prod(_falling(per_label, int(m)) for m in counts)
        law[labels] = ways / _falling(length, chosen)
    return law


def _positions(length: int, chosen: int) -> list[int]:
    """``chosen`` positions either side of the first word boundary, the 512-bit boundary when
    the line reaches it, and at the end."""
    near = [0, 63, 64, 511, 512] if length > 512 else [0, 63, 64, 65, 127]
    return [*near[: chosen - 1], length - 1]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("height", "columns"),
    [(2, 130), (2, 1030), (3, 192), (130, 2), (1030, 2), (192, 3)],
)
def test_one_small_per_short_line_is_a_uniform_arrangement_across_words(height, columns):
    tall = height > columns
    lines, length = (columns, height) if tall else (height, columns)
    chosen = 6 if lines == 2 else 4
    positions = _positions(length, chosen)
    law = _label_law(lines, length, len(positions))
    samples = 30 * len(law)
    observed: Counter = Counter()
    for seed in range(samples):
        lattice = ks.initial_lattice(height, columns, phi0=1 / lines, seed=seed, threads=1)
        along = lattice if tall else lattice.T  # one row per position along the long lines
        assert np.all(along.sum(axis=1) == 1)
        assert np.all(along.sum(axis=0) == length // lines)
        observed[tuple(int(i) for i in along[positions].argmax(axis=1))] += 1
    p = _chi_square_p(observed, law, samples)
    assert p > ALPHA, (p, positions)


def _key(lattice: np.ndarray) -> tuple[int, ...]:
    return tuple(int(v) for v in lattice.ravel())


@pytest.mark.slow
def test_four_by_four_with_sums_two_is_uniform_over_its_90_lattices_through_the_api():
    rows = [r for r in product((0, 1), repeat=4) if sum(r) == 2]
    states = [
        _key(np.array(lattice))
        for lattice in product(rows, repeat=4)
        if np.all(np.sum(lattice, axis=0) == 2)
    ]
    assert len(states) == 90
    law = dict.fromkeys(states, 1 / 90)
    samples = 90 * 40
    observed = Counter(
        _key(ks.initial_lattice(4, 4, phi0=0.5, seed=seed, threads=1)) for seed in range(samples)
    )
    assert _chi_square_p(observed, law, samples) > ALPHA


def test_the_label_law_is_a_distribution_and_the_test_rejects_a_biased_sampler():
    assert sum(_label_law(3, 192, 4).values()) == pytest.approx(1.0, abs=1e-12)
    # On 12 positions, labels drawn independently (margins not kept) repeat a label far more
    # often than an arrangement of four of each can.
    law = _label_law(3, 12, 4)
    samples = 30 * len(law)
    rng = np.random.default_rng(0)
    biased = Counter(tuple(int(v) for v in rng.integers(0, 3, 4)) for _ in range(samples))
    assert _chi_square_p(biased, law, samples) < ALPHA
    fair = Counter(
        tuple(int(v) for v in rng.permutation(np.repeat([0, 1, 2], 4))[:4]) for _ in range(samples)
    )
    assert _chi_square_p(fair, law, samples) > ALPHA
