"""The finite-depth continuum: its ingredients against the rule, and its predictions against
automaton ensembles of the same depth (fixed seeds)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import compare
from kinsieve.continuum import finite_depth
from kinsieve.continuum.finite_depth.balanced import _carry
from kinsieve.continuum.finite_depth.noise import _interface_mean, _Tridiagonal
from kinsieve.continuum.finite_depth.sharp import _Setup

GATES = np.linspace(0.1, 0.9, 5)


def _pair_moments_by_enumeration(rho, p):
    """χ of the pair-product measure by enumerating one pair, its fugacity found by bisection."""
    weight = {(0, 0): np.sqrt(1 - p), (1, 1): np.sqrt(1 - p), (1, 0): 1.0, (0, 1): 1.0 - p}

    def moments(z):
        w = {s: v * z ** (sum(s) - 1) for s, v in weight.items()}
        total = sum(w.values())
        mean = sum(sum(s) * v for s, v in w.items()) / total
        square = sum(sum(s) ** 2 * v for s, v in w.items()) / total
        return mean, square

    lo, hi = 1e-12, 1e12
    for _ in range(200):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if moments(mid)[0] < 2 * rho else (lo, mid)
    mean, square = moments(np.sqrt(lo * hi))
    return 0.5 * (square - mean * mean)


@pytest.mark.parametrize(
    ("rho", "p"), list(itertools.product([0.05, 0.3, 0.5, 0.8], [0.1, 0.5, 0.9]))
)
def test_pair_compressibility_matches_the_enumerated_pair_measure(rho, p):
    expected = _pair_moments_by_enumeration(rho, p)
    assert finite_depth.pair_compressibility(rho, p) == pytest.approx(expected, rel=1e-9)


def test_pair_compressibility_limits():
    rho = np.linspace(0.0, 1.0, 11)
    assert np.allclose(finite_depth.pair_compressibility(rho, 0.0), rho * (1 - rho))
    s = np.sqrt(1 - 0.5)
    assert finite_depth.pair_compressibility(0.5, 0.5) == pytest.approx(s / (2 * s + 1.5))


def test_canonical_gain_is_exactly_one_at_half_filling():
    p = np.linspace(0.01, 0.99, 25)
    assert np.allclose(finite_depth.canonical_current_gain(0.5, p), 1.0, rtol=1e-12)
    # and it is close to one (within 10%) at all densities for p <= 1/2
    rho = np.linspace(0.05, 0.95, 19)[:, None]
    gain = finite_depth.canonical_current_gain(rho, np.array([0.05, 0.25, 0.5]))
    assert np.all(np.abs(gain - 1.0) < 0.1)


def test_current_curvature_matches_finite_differences():
    rho, p, h = np.linspace(0.1, 0.9, 9), 0.6, 1e-4
    j = ks.exact.tasep_current
    numeric = (j(rho + h, p) - 2 * j(rho, p) + j(rho - h, p)) / h**2
    assert np.allclose(finite_depth.current_curvature(rho, p), numeric, rtol=1e-5)


def test_shock_spread_vanishes_when_the_column_is_swallowed():
    # No characteristics swallowed, or all of them (the column's count is exact): no spread.
    assert finite_depth.shock_spread(0.0, 0.5, 0.5, 200) == 0.0
    assert finite_depth.shock_spread(1.0, 0.5, 0.5, 200) == 0.0
    # Ferrari-Fontes scaling: variance ∝ 1/(N - 1) and ∝ 1/jump².
    a = finite_depth.shock_spread(0.3, 0.5, 0.5, 101)
    assert finite_depth.shock_spread(0.3, 0.5, 0.5, 401) == pytest.approx(a / 2)
    assert finite_depth.shock_spread(0.3, 1.0, 0.5, 101) == pytest.approx(a / 2)


def _direct_last_passage_mean(bond, half_steps, p, first, samples, rng):
    """Mean and standard error of the count below ``bond`` from last-passage times computed
    directly, G(i, j) = first - 1 + (i + j - 1) + 2 L(i, j), L over i.i.d. geometric weights."""
    size = 60
    weights = rng.geometric(p, size=(samples, size + 1, size + 1)) - 1
    passage = np.zeros((samples, size + 1, size + 1))
    for i in range(1, size + 1):
        for j in range(1, size + 1):
            passage[:, i, j] = np.maximum(passage[:, i - 1, j], passage[:, i, j - 1])
            passage[:, i, j] += weights[:, i, j]
    count = np.full(samples, float(max(-bond, 0)))
    for i in range(1, size + 1):
        j = i + bond
        if 1 <= j <= size:
            count += first - 1 + (i + j - 1) + 2 * passage[:, i, j] <= half_steps
    return count.mean(), count.std(ddof=1) / np.sqrt(samples)


@pytest.mark.parametrize(
    ("bond", "half_steps", "p", "first"),
    [(0, 30, 0.5, 1), (2, 40, 0.5, 2), (-3, 35, 0.2, 1), (5, 60, 0.9, 2)],
)
def test_step_mean_matches_direct_last_passage(bond, half_steps, p, first):
    # The Meixner-ensemble formula against last-passage times summed directly (4000 samples,
    # within 4 standard errors); both counts are far from saturating the 60 x 60 lattice.
    rng = np.random.default_rng(11)
    mean, error = _direct_last_passage_mean(bond, half_steps, p, first, 4000, rng)
    exact = finite_depth.step_mean_crossed(bond, half_steps, p, first)
    assert abs(exact - mean) < 4 * error, (exact, mean, error)


def test_free_step_mean_is_the_exact_law_and_approaches_tracy_widom_from_below():
    # A step (small above, large below) far from the walls: the mean number of small particles
    # that crossed it after t = 40 full steps, over 16 seeds of 1250 columns, agrees with the
    # exact law within 4 standard errors, while its excess over J t is 30 of them.
    height, columns, full_steps, k = 160, 1250, 40, 0.5
    start = np.zeros((height, columns), dtype=np.uint8)
    start[height // 2 :] = 1
    crossed = [
        ks.simulate(
            height,
            columns,
            profile="simple",
            k=k,
            init=start,
            steps=2 * full_steps,
            seed=s,
            record_every=2 * full_steps,
            threads=2,
        )
        .phi[-1, : height // 2]
        .sum()
        for s in range(16)
    ]
    mean, error = np.mean(crossed), np.std(crossed, ddof=1) / 4.0
    exact = finite_depth.step_mean_crossed(0, 2 * full_steps, k)
    assert abs(mean - exact) < 4 * error, (mean, exact, error)
    assert mean - ks.exact.tasep_current(0.5, k) * full_steps > 30 * error
    # The exact excess rises towards the Tracy-Widom mean -E[ξ] (Γ t)^{1/3} without reaching it.
    ratios = [
        finite_depth.step_excess(0.5, k, t)
        / (1.7710868074 * np.cbrt(finite_depth.kpz_gamma(0.5, k) * t))
        for t in (40.0, 200.0, 1000.0)
    ]
    assert 0.75 < ratios[0] < ratios[1] < ratios[2] < 1.0, ratios


def test_closed_column_step_mean_matches_the_automaton():
    # N = 60, a layer of 18 small on top, k = 0.5, after 60 half-steps (the fans have reached
    # both walls): the exact mean profile against 16 seeds of 1250 columns, every row pair
    # that moved within 5 standard errors, and within 2 standard errors per pair on average.
    height, small, half_steps, k = 60, 18, 60, 0.5
    start = np.zeros((height, 1250), dtype=np.uint8)
    start[height - small :] = 1
    runs = np.array(
        [
            compare.pair_rows(
                ks.simulate(
                    height,
                    1250,
                    profile="simple",
                    k=k,
                    init=start,
                    steps=half_steps,
                    seed=s,
                    record_every=half_steps,
                    threads=2,
                ).phi[-1:]
            )[0]
            for s in range(16)
        ]
    )
    below = finite_depth.column_step_mean(height, small, k, np.array([half_steps]))[0]
    exact = np.diff(below[::2]) / 2.0
    error = runs.std(axis=0, ddof=1) / 4.0
    moving = error > 0.0
    z = (runs.mean(axis=0)[moving] - exact[moving]) / error[moving]
    assert moving.sum() > 20
    assert np.all(np.abs(z) < 5.0), z
    assert np.mean(np.abs(z)) < 2.0, z
    # Pairs no run has changed: the exact law leaves them unchanged to within 1e-4.
    assert np.allclose(exact[~moving], runs.mean(axis=0)[~moving], atol=1e-4)
    assert np.allclose(below[[0, -1]], [0.0, small])


def test_mass_and_bounds_are_kept():
    for kwargs in (
        {"profile": "shear_band", "k": 1.0, "phi0": 0.5},
        {"profile": "simple", "k": 0.5, "phi0": 0.3, "init": "layered"},
        {"profile": "bagnold", "k": 0.5, "phi0": 0.3, "init": "layered"},
    ):
        sol = ks.continuum.solve(
            cells=200, tau=np.linspace(0, 2.5, 6), closure="automaton", height=100, **kwargs
        )
        assert np.allclose(sol.mass, sol.mass[0], atol=1e-12)
        assert sol.phi.min() >= 0.0
        assert sol.phi.max() <= 1.0


def test_balanced_start_mean_does_not_change_on_grids_finer_than_the_rows():
    # Constant f, φ0 = 0.3, N = 200, τ = 0.5 (the bench scene). Without the cap of four cells
    # per row, 3200 cells landed 0.007 (L1, on rows) from 800: item 3's correction pushed mass
    # ahead of the top shock into the pure layer. On rows, every grid from 800 cells gives the
    # same mean, with the mass of the column.
    def on_rows(cells):
        sol = ks.continuum.solve(0.3, k=0.5, cells=cells, tau=0.5, closure="automaton", height=200)
        assert abs(float(sol.phi[-1].mean()) - 0.3) < 1e-12
        return sol.phi[-1].reshape(200, -1).mean(axis=1)

    reference = on_rows(800)
    for cells in (1600, 3200):
        assert compare.l1_distance(on_rows(cells), reference) < 1e-12, cells
    # Coarser grids differ from it by the model's discretisation only.
    assert compare.l1_distance(on_rows(400), reference) < 0.002


def test_height_none_is_the_infinite_limit():
    tau = np.linspace(0, 1, 5)
    default = ks.continuum.solve(0.4, "bagnold", 0.5, cells=100, tau=tau, closure="automaton")
    explicit = ks.continuum.solve(
        0.4, "bagnold", 0.5, cells=100, tau=tau, closure="automaton", height=None
    )
    assert np.array_equal(default.phi, explicit.phi)
    finite = ks.continuum.solve(
        0.4, "bagnold", 0.5, cells=100, tau=tau, closure="automaton", height=100
    )
    assert not np.allclose(finite.phi, default.phi)
    assert np.array_equal(finite.tau, tau)


def test_bad_input_names_the_parameter():
    with pytest.raises(ValueError, match="height"):
        ks.continuum.solve(0.5, closure="mean_field", height=100)
    with pytest.raises(ValueError, match="height"):
        ks.continuum.solve(0.5, velocity="simple", closure="automaton", height=100)
    with pytest.raises(ValueError, match="height"):
        ks.continuum.solve(0.5, closure="automaton", height=1)
    with pytest.raises(ValueError, match="height"):
        ks.gate_times(
            [0.5], method="continuum", closure="mean_field", height=100, finite_height=True
        )
    # The automaton has finite depth already: the flag must not be silently ignored.
    with pytest.raises(ValueError, match=r'finite_height.*method="continuum"'):
        ks.gate_times([0.5], method="automaton", height=100, finite_height=True)
    with pytest.raises(TypeError, match="finite_height"):
        ks.gate_times([0.5], method="continuum", closure="automaton", finite_height="yes")


def _automaton_mean_l1(profile, k, height, columns, seeds, tau_end, record):
    runs = [
        ks.simulate(
            height,
            columns,
            phi0=0.5,
            profile=profile,
            k=k,
            seed=s,
            record_every=record,
            steps=round(tau_end * 2 * height / k),
        )
        for s in seeds
    ]
    mean = np.mean([r.phi for r in runs], axis=0)
    pairs = compare.pair_rows(mean)

    def l1(**kwargs):
        sol = ks.continuum.solve(
            0.5, profile, k, cells=2 * height, tau=runs[0].tau, closure="automaton", **kwargs
        )
        return float(np.mean(compare.l1_distance(pairs, compare.onto_pairs(sol, height))))

    return l1(), l1(height=height)


def test_bagnold_mean_is_at_least_twice_closer_than_the_infinite_limit():
    # Bagnold, k = 0.5, φ0 = 0.5, N = 200, to τ = 3, two runs of 20000 columns: the N → ∞
    # continuum is 0.0072 (L1) from the automaton mean, the finite-depth one 0.0021; the mean's
    # own noise is about 0.0004, far below the margin.
    infinite, finite = _automaton_mean_l1("bagnold", 0.5, 200, 20000, (1, 2), 3.0, 40)
    assert finite <= 0.5 * infinite, (finite, infinite)


def _lead(values, reference):
    return 100.0 * (1.0 - values / reference)


def _gate_leads(height, seeds):
    """Automaton leads (per seed) and the prediction's over the N → ∞ continuum, in %."""
    automaton = np.array(
        [
            ks.gate_times(GATES, height=height, columns=20000, k=0.5, seed=s, threads=2).tau
            for s in seeds
        ]
    )
    common = {"height": height, "k": 0.5, "method": "continuum", "closure": "automaton"}
    infinite = ks.gate_times(GATES, **common).tau
    finite = ks.gate_times(GATES, finite_height=True, **common).tau
    # The automaton reports the first half-step at which the passed fraction reaches the level.
    half_step = 0.5 / (2 * height)
    rounded = np.ceil(finite / half_step - 1e-9) * half_step
    step = 100.0 * half_step / infinite
    return _lead(automaton, infinite), _lead(finite, infinite), _lead(rounded, infinite), step


def test_gate_leads_at_n100_within_one_and_a_half_points():
    # Constant f, k = 0.5, N = 100: the automaton (four seeds of 20000 columns) runs
    # 7.7-17.8% ahead of the N → ∞ continuum. The exact step law predicts every lead within
    # 1.5 points (in fact 0.3: the automaton counts whole half-steps), and once rounded up to
    # the automaton's half-steps within one half-step of the seeds' mean.
    measured, predicted, rounded, step = _gate_leads(100, range(1, 5))
    lead = measured.mean(axis=0)
    assert np.all(lead > 7.0)
    assert np.all(np.abs(predicted - lead) < 1.5), (lead, predicted)
    assert np.all(np.abs(rounded - lead) <= step + 1e-9), (lead, rounded, step)


@pytest.mark.slow
def test_gate_leads_at_n400_within_one_and_a_half_points():
    # N = 400: the automaton leads by 3.7-8.5%; the prediction is within 0.2 points.
    measured, predicted, _, _ = _gate_leads(400, range(1, 5))
    lead = measured.mean(axis=0)
    assert np.all(lead > 3.0)
    assert np.all(np.abs(predicted - lead) < 1.5), (lead, predicted)


def test_lone_particle_diffusivity_matches_the_automaton():
    # One small particle at the top of 400 rows of large ones, p = 0.5 on every bond: its
    # variance grows by 2 D per full step, D = 4p(1-p)/(2-p)³ = 0.296 (a Poisson walk of the
    # same velocity would give 0.25, ten standard errors away). The parity of a column's first
    # try shifts its mean by a constant, which the growth between two times does not see.
    height, columns, p = 400, 20000, 0.5

    def variance(full_steps, seed):
        lattice = np.zeros((height, columns), dtype=np.uint8)
        lattice[-1] = 1
        run = ks.simulate(
            height,
            columns,
            profile="simple",
            k=p,
            init=lattice,
            seed=seed,
            steps=2 * full_steps,
            keep_lattice=True,
            threads=2,
        )
        rows = np.argmax(np.asarray(run.lattice) == 1, axis=0)
        return rows.var(ddof=1), rows.var(ddof=1) * np.sqrt(2.0 / (columns - 1))

    (early, e1), (late, e2) = variance(100, 11), variance(300, 12)
    growth, error = (late - early) / 200.0, np.hypot(e1, e2) / 200.0
    expected = 2.0 * float(finite_depth.lone_particle_diffusivity(p))
    assert abs(growth - expected) < 4.0 * error, (growth, expected, error)
    assert abs(growth - 2.0 * p / 2.0) > 6.0 * error


def _carried_noise(profile, k, height, phi0, taus, cells=400):
    """The carried noise of a balanced start (module internals) at each of ``taus``."""
    base = ks.continuum.solve(phi0, profile, k, cells, "weno5", "automaton", tau=0.0)
    setup = _Setup(np.asarray(base.frequencies), k, cells, "weno5", None)
    start = np.array(base.phi[0])
    return [
        (evolution.phi.copy(), noise.cov.copy(), noise.excess(evolution.phi))
        for evolution, noise, _ in _carry(setup, start, np.asarray(taus), phi0, height)
    ]


def test_carried_noise_of_a_uniform_column_is_the_canonical_gain():
    # Constant f = p, φ0 = ½: the flow does not move the uniform bulk (J'(½) = 0), and the
    # hypergeometric covariance is the stationary one of the linearised noise (diffusion and
    # its noise balance at χ(½, p), which equals ¼ to 1e-5 at p = 0.01). What is left above
    # local equilibrium is the fixed count's -χ/(N-1) at every cell, whose excess current
    # ½ J'' E is the Lebowitz–Percus–Verlet gain J ε/(N-1) of item 3, ε = 1 at ρ = ½.
    height, p = 200, 0.01
    ((phi, _, excess),) = _carried_noise("simple", p, height, 0.5, [0.05])
    # Away from the pure layers that start to grow at the walls.
    phi, excess = phi[80:320], excess[20:80]
    assert np.allclose(phi, 0.5, atol=1e-9)
    np.testing.assert_allclose(excess, -0.25 / (height - 1), rtol=2e-3)
    gain = 0.5 * -finite_depth.current_curvature(0.5, p) * -excess.mean()
    current = float(ks.exact.tasep_current(0.5, p))
    relative = float(finite_depth.canonical_current_gain(0.5, p))
    assert relative == pytest.approx(1.0, abs=1e-12)
    assert float(gain) == pytest.approx(current * relative / (height - 1), rel=2e-3)


def test_carried_noise_exceeds_local_equilibrium_where_characteristics_converge():
    # Fig. 4.16's scene (shear band, k = 1, N = 200) at τ = 1.5: the number of small particles
    # in rows 80-99 (just below ζ = ½, where the compression wave forms) has a variance of
    # 5.5 ± 0.06 across 20000 columns of the automaton, more than the pair measure's local
    # equilibrium (4.9): the converging characteristics have squeezed the start's noise. The
    # carried covariance has that excess within a factor of two (it predicts 5.9: its
    # diffusion is a lone particle's, where the rule relaxes faster, superdiffusively).
    height, tau = 200, 1.5
    run = ks.simulate(
        height,
        20000,
        phi0=0.5,
        profile="shear_band",
        k=1.0,
        seed=5,
        steps=round(tau * 2 * height),
        keep_lattice=True,
        threads=2,
    )
    counts = (np.asarray(run.lattice)[80:100] == 1).sum(axis=0).astype(np.float64)
    measured = counts.var(ddof=1)
    error = measured * np.sqrt(2.0 / (counts.size - 1))
    ((phi, cov, _),) = _carried_noise("shear_band", 1.0, height, 0.5, [tau])
    cells = cov.shape[0]
    rows_per_cell = height // cells
    block = slice(80 // rows_per_cell, 100 // rows_per_cell)
    predicted = rows_per_cell**2 * float(cov[block, block].sum())
    zeta = (np.arange(80, 100) + 0.5) / height
    local = float(
        finite_depth.pair_compressibility(
            phi.reshape(height, -1).mean(1)[80:100], zeta * (1 - zeta)
        ).sum()
    )
    excess_measured, excess_predicted = measured - local, predicted - local
    assert excess_measured > 5.0 * error, (measured, local, error)
    assert 0.5 * excess_predicted < excess_measured < 2.0 * excess_predicted, (
        measured,
        predicted,
        local,
    )


def test_fig_4_16_scene_mean_within_target():
    # Fig. 4.16's scene (shear band, k = 1, φ0 = ½, N = 200, to τ = 2.5), eight runs of 20000
    # columns: the N → ∞ continuum is 0.0038 (L1) from their mean, the finite-depth one 0.0009
    # (target 0.0015); the mean's own noise is about 0.0006.
    infinite, finite = _automaton_mean_l1("shear_band", 1.0, 200, 20000, range(1, 9), 2.5, 20)
    assert finite <= 0.0015, (finite, infinite)
    assert finite <= 0.5 * infinite, (finite, infinite)


def test_carried_noise_bands_equal_the_dense_divergence_of_interface_fluxes():
    # The covariance's flow and forcing, kept as three bands, against the dense products of
    # the divergence D (cells from interfaces) and the interface average M they stand for:
    # A = D (slope M - ν Dᵀ) and Q = D S Dᵀ.
    rng = np.random.default_rng(3)
    m, dz = 7, 1.0 / 7
    slope, nu, strength = rng.normal(size=m - 1), rng.random(m - 1), rng.random(m - 1)
    div = np.zeros((m, m - 1))
    div[np.arange(m - 1), np.arange(m - 1)] = 1.0 / dz
    div[np.arange(1, m), np.arange(m - 1)] = -1.0 / dz
    mean = np.zeros((m - 1, m))
    mean[np.arange(m - 1), np.arange(m - 1)] = 0.5
    mean[np.arange(m - 1), np.arange(1, m)] = 0.5
    flow = _Tridiagonal.flow(slope, nu, dz)
    dense_flow = div @ (slope[:, None] * mean - nu[:, None] * div.T)
    np.testing.assert_allclose(flow.dense(), dense_flow, rtol=1e-13, atol=1e-12)
    cov = rng.normal(size=(m, m))
    np.testing.assert_allclose(flow.times(cov), dense_flow @ cov, rtol=1e-13, atol=1e-12)
    forcing = _Tridiagonal.forcing(strength, dz).dense()
    np.testing.assert_allclose(forcing, (div * strength) @ div.T, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(_interface_mean(cov[0]), mean @ cov[0])


def test_a_sampled_profile_solves_on_grids_finer_than_the_row_cap():
    # the model solves a balanced start on 4 cells per row; a callable is sampled on the
    # solve's own 200 cells and interpolated onto those 80 (exact for a constant profile)
    times = [0.0, 0.5]
    given = ks.continuum.solve(
        phi0=0.3,
        profile=lambda z: 1.0 + 0.0 * z,
        cells=200,
        closure="automaton",
        height=20,
        tau=times,
    )
    named = ks.continuum.solve(
        phi0=0.3, profile="simple", cells=200, closure="automaton", height=20, tau=times
    )
    np.testing.assert_array_equal(given.phi, named.phi)
    assert ks.continuum.solve(given.spec) == given


@pytest.mark.parametrize(("profile", "phi0"), [("simple", 0.5), ("bagnold", 0.5), ("bagnold", 0.3)])
def test_balanced_start_ends_in_the_automatons_exact_step(profile, phi0):
    # Once every column has segregated the automaton's mean is the exact step (the round(φ0 N)
    # small in the bottom rows). The model's shocks have then swallowed every characteristic
    # (spread zero) and it must end on that step, not on a smeared one (it used to keep an L1
    # of 0.115/N).
    height, k, tau_end = 50, 0.5, 6.0
    run = ks.simulate(
        height,
        4096,
        phi0=phi0,
        profile=profile,
        k=k,
        seed=3,
        record_every=100,
        steps=round(tau_end * 2 * height / k),
    )
    small = round(phi0 * height)
    step = (np.arange(height) < small).astype(np.float64)
    assert np.array_equal(run.phi[-1], step)  # every column has segregated
    sol = ks.continuum.solve(
        phi0, profile, k, cells=2 * height, tau=run.tau[-1:], closure="automaton", height=height
    )
    rows = compare.block_average(sol.phi[-1], 2)
    assert np.abs(rows - step).mean() <= 1e-6, np.abs(rows - step).mean()


def _mid_gate_lead(profile, height, k, seeds, **model):
    """The automaton's mid-depth (d = ½) large-rising gate lead over the N → ∞ continuum, per
    seed (20000 columns each), and the model's, in %."""
    common = {"height": height, "k": k, "profile": profile}
    infinite = ks.gate_times([0.5], method="continuum", closure="automaton", **common).tau[0]
    runs = np.array(
        [ks.gate_times([0.5], columns=20000, seed=s, threads=2, **common).tau[0] for s in seeds]
    )
    finite = ks.gate_times(
        [0.5], method="continuum", closure="automaton", finite_height=True, **common, **model
    ).tau[0]
    return _lead(runs, infinite), _lead(finite, infinite)


@pytest.mark.parametrize("height", [50, 100])
def test_fan_model_with_shock_wandering_matches_the_exact_step_law(height, monkeypatch):
    # An independent check of the deterministic-start model (items 2 and 1 for a step) at
    # constant f, where the exact step law is known: forced onto the fan model, its mid-depth
    # gate lead (k = ½) is within 0.5 points of the exact law's (measured 0.21 at N = 50 and
    # 0.17 at N = 100; without the shock's wandering it was 3.3 and 1.1 points ahead).
    common = {"height": height, "k": 0.5, "method": "continuum", "closure": "automaton"}
    infinite = ks.gate_times([0.5], **common).tau[0]
    exact = _lead(ks.gate_times([0.5], finite_height=True, **common).tau[0], infinite)
    monkeypatch.setattr(finite_depth.evolution, "_step_small_count", lambda *args: None)
    fan = _lead(ks.gate_times([0.5], finite_height=True, **common).tau[0], infinite)
    assert abs(fan - exact) < 0.5, (fan, exact)


def test_bagnold_mid_gate_lead_at_n50_within_one_point():
    # Bagnold, k = ½, N = 50, large rising past d = ½: the automaton (four seeds of 20000
    # columns) runs 13.40 ± 0.13% ahead of the N → ∞ continuum, the model 14.30%: within the
    # 1-point target plus three standard errors of the seeds' mean (17.7% before the shocks'
    # wandering).
    measured, predicted = _mid_gate_lead("bagnold", 50, 0.5, range(1, 5))
    lead, error = measured.mean(), measured.std(ddof=1) / np.sqrt(measured.size)
    assert lead > 10.0
    assert abs(predicted - lead) <= 1.0 + 3.0 * error, (predicted, lead, error)


def test_bagnold_balanced_start_is_never_worse_than_the_infinite_limit():
    # Bagnold, k = ½, φ0 = ½, N = 100, four runs of 20000 columns to τ = 2: at every record the
    # model is no farther (L1) from the automaton's mean than the N → ∞ continuum, up to three
    # times the mean's own noise there. Around τ = 1.4, where the two shocks onto the pure
    # layers merge, it used to be 0.0147 from it where N → ∞ was 0.0120.
    height, k, seeds = 100, 0.5, range(1, 5)
    runs = [
        ks.simulate(
            height,
            20000,
            phi0=0.5,
            profile="bagnold",
            k=k,
            seed=s,
            record_every=10,
            steps=round(2.0 * 2 * height / k),
        )
        for s in seeds
    ]
    each = np.array([compare.pair_rows(r.phi) for r in runs])
    pairs = each.mean(axis=0)
    noise = np.abs(each[:2].mean(axis=0) - each[2:].mean(axis=0)).sum(1) / height

    def l1(**kwargs):
        sol = ks.continuum.solve(
            0.5, "bagnold", k, cells=2 * height, tau=runs[0].tau, closure="automaton", **kwargs
        )
        return compare.l1_distance(pairs, compare.onto_pairs(sol, height))

    infinite, finite = l1(), l1(height=height)
    assert np.all(finite <= infinite + 3.0 * noise + 1e-9), np.max(finite - infinite)


def test_fan_excess_is_finite_up_to_nearly_deterministic_hops():
    # Bagnold at k = 1 has p → 1 at the base; past t = 200 full steps the excess follows the
    # Tracy–Widom mean, which has no limit at p = 1 (χ = 0), so no node may sit there (a node
    # at p = 1 left Bagnold's N = 400 gate without a time).
    from kinsieve.continuum.finite_depth.fans import _excess_at

    phi = np.linspace(0.05, 0.95, 40)
    p = np.linspace(0.3, 0.9994, 40)
    excess = _excess_at(phi, p, steps=800.0)
    assert np.all(np.isfinite(excess)), excess
    assert np.all(excess > 0.0), excess


def test_a_step_without_hops_stays_as_it_started():
    # Plug flow (f = 0): no bond can swap, so the exact step law is the start at every τ (its
    # cost estimate used to divide by p = 0).
    sol = ks.continuum.solve(
        0.5,
        "plug",
        0.5,
        cells=100,
        tau=[0.0, 1.0],
        closure="automaton",
        height=50,
        init="layered",
    )
    np.testing.assert_array_equal(sol.phi[1], sol.phi[0])
    assert sol.phi[0].sum() == pytest.approx(50.0)
