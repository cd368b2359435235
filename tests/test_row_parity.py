"""Column-averaged φ does not stagger between even and odd rows (why pairing rows is optional)."""

import numpy as np

import kinsieve as ks


def test_column_averaged_phi_has_no_even_odd_staggering():
    # Half the columns are in each phase at every step, so the sublattice densities ρ ± J/2 of
    # one column average out. Bulk rows of a constant-f run, before the shocks arrive.
    run = ks.simulate(
        200,
        2**16,
        phi0=0.5,
        profile="simple",
        k=0.5,
        steps=100,
        seed=2,
        record_every=50,
        progress=False,
    )
    bulk = run.phi[-1][60:140]
    difference = bulk[0::2] - bulk[1::2]
    se = difference.std(ddof=1) / np.sqrt(difference.size)
    half_current = 0.5 * float(ks.exact.tasep_current(0.5, 0.5))
    assert abs(difference.mean()) < 4 * se  # no staggering, within 4 standard errors
    assert 4 * se < 0.05 * half_current  # ... and the test could see a stagger of ±J/2
