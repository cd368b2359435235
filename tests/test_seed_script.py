"""seed_compat=True evolves a lattice exactly as the seed MATLAB script does.

The script's main loop is translated below line by line (1-based indices kept, so the loop
bounds read as in the original). With k = 1 and constant f every tried swap happens
(`rand(1) < V(y)` is always true for V = 1), so the comparison is bit for bit.
"""

import numpy as np
import pytest

import kinsieve as ks


def seed_script_run(s, V, t_max):
    """The seed's MAIN LOOP: returns A (row means after each step) and the final lattice."""
    s = s.copy()
    ly, lx = s.shape
    A = [s.sum(axis=1) / lx]
    for time in range(1, t_max + 1):
        a = time % 2
        for x in range(1, lx + 1):
            ys = range(2, ly, 2) if (x % 2) + a == 1 else range(3, ly, 2)  # 2:2:ly-1, 3:2:ly-1
            for y in ys:
                # `if rand(1) < V(y)` (always true for V = 1), then `swap`: SWAP WITH BELOW IF SMALL
                if V[y - 1] > 0.5 and s[y - 1, x - 1] > s[y - 2, x - 1]:
                    s[y - 1, x - 1], s[y - 2, x - 1] = s[y - 2, x - 1], s[y - 1, x - 1]
        A.append(s.sum(axis=1) / lx)
    return np.array(A), s


@pytest.mark.parametrize(("ly", "lx"), [(10, 13), (11, 8), (2, 5), (3, 4)])
def test_seed_compat_matches_the_seed_script_bit_for_bit(ly, lx):
    rng = np.random.default_rng(ly * 100 + lx)
    start = (rng.random((ly, lx)) < 0.45).astype(np.uint8)
    t_max = 3 * ly
    A, final = seed_script_run(start, np.ones(ly), t_max)
    run = ks.simulate(
        ly,
        lx,
        profile="simple",
        k=1.0,
        steps=t_max,
        init=start,
        seed=0,
        seed_compat=True,
        keep_lattice=True,
    )
    np.testing.assert_array_equal(run.lattice, final)
    np.testing.assert_array_equal(run.phi, A)


def test_the_default_rule_differs_from_the_seed_script():
    # The default tries the top bond and uses the other column/step parity.
    rng = np.random.default_rng(7)
    start = (rng.random((10, 13)) < 0.45).astype(np.uint8)
    _, final = seed_script_run(start, np.ones(10), 4)
    run = ks.simulate(
        10, 13, profile="simple", k=1.0, steps=4, init=start, seed=0, keep_lattice=True
    )
    assert not np.array_equal(run.lattice, final)


def test_seed_compat_never_tries_the_top_bond():
    start = np.zeros((6, 4), dtype=np.uint8)
    start[5] = 1  # small in the top row only, large below
    run = ks.simulate(
        6, 4, k=1.0, steps=50, init=start, seed=0, seed_compat=True, keep_lattice=True
    )
    np.testing.assert_array_equal(run.lattice, start)
    assert run.probabilities[-1] == 0.0
