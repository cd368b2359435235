"""The balanced start of a mixture from Python: exact species counts in every row and, where
the margins allow, every column; within one of even otherwise; fixed by the seed on any
number of threads; two species are the binary start."""

import hashlib
import os
import subprocess
import sys

import numpy as np
import pytest

import kinsieve as ks


def counts(lattice, species, axis):
    """``(species, lines)``: sites of each species per row (axis=1) or column (axis=0)."""
    return np.stack([(lattice == s).sum(axis=axis) for s in range(species)])


@pytest.mark.parametrize(
    ("height", "columns", "fractions", "per_row", "per_column"),
    [
        (30, 90, (0.2, 0.3, 0.5), (18, 27, 45), (6, 9, 15)),
        (12, 9, (1 / 3, 1 / 3, 1 / 3), (3, 3, 3), (4, 4, 4)),
        (40, 200, (0.1, 0.2, 0.3, 0.4), (20, 40, 60, 80), (4, 8, 12, 16)),
    ],
)
def test_divisible_margins_are_exact_in_every_row_and_column(
    height, columns, fractions, per_row, per_column
):
    lattice = ks.initial_lattice(height, columns, fractions=fractions, seed=3)
    assert lattice.shape == (height, columns)
    assert lattice.dtype == np.uint8
    species = len(fractions)
    np.testing.assert_array_equal(counts(lattice, species, 1), np.repeat([per_row], height, 0).T)
    np.testing.assert_array_equal(
        counts(lattice, species, 0), np.repeat([per_column], columns, 0).T
    )


@pytest.mark.parametrize(
    ("height", "columns", "fractions"),
    [
        (17, 50, (0.25, 0.35, 0.4)),
        (7, 300, (0.3, 0.3, 0.4)),
        (101, 33, (0.5, 0.25, 0.25)),
        (9, 5, (0.2,) * 5),
    ],
)
def test_other_shapes_have_exact_rows_and_columns_within_one_of_even(height, columns, fractions):
    """Rows hold exactly n_j = R_j − R_{j−1} with R_j the cumulative share rounded over the
    columns; columns hold floor or ceil of height · n_j / columns of species j."""
    lattice = ks.initial_lattice(height, columns, fractions=fractions, seed=1)
    species = len(fractions)
    # halves round up (these shares are exact halves or clear of them)
    cumulative = np.floor(np.cumsum(fractions) * columns + 0.5 + 1e-9).astype(int)
    cumulative[-1] = columns
    n = np.diff(cumulative, prepend=0)
    np.testing.assert_array_equal(counts(lattice, species, 1), np.repeat([n], height, 0).T)
    per_column = counts(lattice, species, 0)
    ideal = height * n[:, None] / columns
    assert np.all((per_column == np.floor(ideal)) | (per_column == np.ceil(ideal)))
    np.testing.assert_array_equal(per_column.sum(axis=1), height * n)


def test_a_seed_fixes_the_start_and_other_seeds_differ():
    first = ks.initial_lattice(20, 300, fractions=(0.2, 0.5, 0.3), seed=11)
    np.testing.assert_array_equal(
        first, ks.initial_lattice(20, 300, fractions=(0.2, 0.5, 0.3), seed=11)
    )
    assert not np.array_equal(
        first, ks.initial_lattice(20, 300, fractions=(0.2, 0.5, 0.3), seed=12)
    )


def _start_digest(threads):
    """The digest of a start big enough to be traded in parallel, built on ``threads``
    threads in a fresh interpreter."""
    code = (
        "import hashlib, kinsieve as ks; "
        "L = ks.initial_lattice(130, 1100, fractions=(0.2, 0.5, 0.3), seed=5); "
        "print(hashlib.sha256(L.tobytes()).hexdigest())"
    )
    env = {**os.environ, "RAYON_NUM_THREADS": str(threads)}
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    return done.stdout.strip()


def test_the_start_is_the_same_on_one_and_two_threads():
    here = ks.initial_lattice(130, 1100, fractions=(0.2, 0.5, 0.3), seed=5)
    digest = hashlib.sha256(here.tobytes()).hexdigest()
    assert _start_digest(1) == digest
    assert _start_digest(2) == digest


@pytest.mark.parametrize("init", ["balanced", "layered"])
def test_two_species_are_the_binary_start_with_species_indices(init):
    for seed in (0, 4):
        mixture = ks.initial_lattice(17, 50, fractions=(0.37, 0.63), init=init, seed=seed)
        binary = ks.initial_lattice(17, 50, phi0=0.37, init=init, seed=seed)
        np.testing.assert_array_equal(mixture, 1 - binary)


def test_the_layered_start_is_sorted_with_the_smallest_on_top():
    lattice = ks.initial_lattice(10, 7, fractions=(0.2, 0.3, 0.5), init="layered")
    # row 0 is the bottom: 5 rows of species 2, 3 of species 1, 2 of species 0 on top
    np.testing.assert_array_equal(lattice[:, 0], [2, 2, 2, 2, 2, 1, 1, 1, 0, 0])
    assert np.all(lattice == lattice[:, :1])
