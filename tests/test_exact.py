"""kinsieve.exact: the closed forms are self-consistent and agree with the solvers."""

import numpy as np
import pytest

from kinsieve import continuum, exact


def test_tasep_current_limits():
    rho = np.linspace(0, 1, 11)
    np.testing.assert_allclose(exact.tasep_current(rho, 1.0), 2 * np.minimum(rho, 1 - rho))
    np.testing.assert_allclose(exact.tasep_current(rho, 1e-8), 1e-8 * rho * (1 - rho), rtol=1e-7)
    p = 0.5
    direct = ((2 - p) - np.sqrt((2 - p) ** 2 - 4 * p * p * rho * (1 - rho))) / p
    np.testing.assert_allclose(exact.tasep_current(rho, p), direct, atol=1e-15)


def test_homogeneous_triple_point_and_mass():
    assert exact.triple_point(0.3) == pytest.approx((1.0, 0.3))
    t_auto, z_auto = exact.triple_point(0.5, closure="automaton", k=0.5)
    assert z_auto == 0.5
    assert t_auto == pytest.approx(0.25 / (exact.tasep_current(0.5, 0.5) / 0.5))
    assert t_auto < 0.75  # the automaton segregates faster than mean field says
    bottom, top = exact.homogeneous_shocks([0.0, 0.5, 2.0], 0.3)
    np.testing.assert_allclose(bottom, [0.0, 0.15, 0.3])
    np.testing.assert_allclose(top, [1.0, 0.65, 0.3])
    for tau in (0.0, 0.4, 0.99, 3.0):
        assert float(exact.homogeneous_mass(1.0, tau, 0.3)) == pytest.approx(0.3)
    z = np.array([0.1, 0.3, 0.7])
    np.testing.assert_array_equal(exact.homogeneous(z, 0.5, 0.3), [1.0, 0.3, 0.0])


def test_layered_solution_conserves_mass_and_obeys_rankine_hugoniot():
    phi0 = 0.3
    for tau in (0.0, 0.2, 0.5, 0.8, 1.5, 2.0):
        assert float(exact.layered_mass(1.0, tau, phi0)) == pytest.approx(phi0, abs=1e-14)
    # Top shock speed -(1 - φ⁻) with φ⁻ the fan value just below it.
    tau, dt = 0.6, 1e-6
    _, top = exact.layered_shocks([tau - dt, tau + dt], phi0)
    speed = (top[1] - top[0]) / (2 * dt)
    below = float(exact.layered(top.mean() - 1e-9, tau, phi0))
    assert speed == pytest.approx(-(1 - below), rel=1e-5)
    # Bottom shock (pure small below, fan above): speed F(φ⁺)/(1 - φ⁺) = φ⁺.
    tau = 0.9
    bottom, _ = exact.layered_shocks([tau - dt, tau + dt], phi0)
    speed = (bottom[1] - bottom[0]) / (2 * dt)
    above = float(exact.layered(bottom.mean() + 1e-9, tau, phi0))
    assert speed == pytest.approx(above, rel=1e-5)
    done = exact.layered_completion(phi0)
    assert done == pytest.approx(1 + 2 * np.sqrt(0.21))
    b, t = exact.layered_shocks(done, phi0)
    assert float(b) == pytest.approx(phi0)
    assert float(t) == pytest.approx(phi0)


@pytest.mark.parametrize("tau", [0.2, 0.5, 0.8, 1.5])
def test_layered_closed_form_matches_the_solver(tau):
    sol = continuum.solve(phi0=0.3, cells=800, tau=[tau], init="layered", scheme="weno5")
    ref = np.diff(exact.layered_mass(sol.edges, tau, 0.3)) * 800
    assert np.abs(sol.phi[0] - ref).mean() < 5e-4


def test_gate_time_matches_the_solver():
    phi0, gates = 0.1, np.array([0.2, 0.5, 0.8])
    expected = exact.gate_time(gates, phi0)
    assert np.all(np.diff(expected) < 0)  # lower gates take longer
    taus = np.linspace(0.0, 1.6, 321)
    sol = continuum.solve(phi0=phi0, cells=400, tau=taus, init="layered")
    below = np.stack([np.interp(gates, sol.edges, np.r_[0, np.cumsum(r)] / 400) for r in sol.phi])
    for g, t in enumerate(expected):
        crossed = taus[np.argmax(below[:, g] >= 0.9 * phi0)]
        assert crossed == pytest.approx(t, abs=0.02)


def test_gate_time_edges():
    t = exact.gate_time([0.05, 0.09, 0.985, 0.995], 0.1)
    assert np.isnan(t[0])  # below the segregated layer's 90% mark: never
    assert t[1] == pytest.approx(exact.layered_completion(0.1), rel=1e-6)
    assert t[2] > 0.0
    assert t[3] == 0.0  # 90% of the layer already lies below 0.995
    with pytest.raises(ValueError, match="thickness"):
        exact.gate_time(0.5, 0.0)


@pytest.mark.parametrize(
    ("velocity", "slip"),
    [(name, 0.5 if name == "basal_slip" else None) for name in exact.GT_VELOCITIES],
)
def test_gray_thornton_conserves_the_flux_and_segregates_at_x_one(velocity, slip):
    z = (np.arange(20000) + 0.5) / 20000
    psi = exact.stream_function(z, velocity, slip=slip)
    u = np.gradient(psi, z)
    for x in (0.0, 0.3, 0.7, 1.2):
        phi = exact.gray_thornton(x, z, 0.3, velocity=velocity, slip=slip)
        assert np.mean(u * phi) == pytest.approx(0.3, abs=2e-3)
    bottom, top = exact.gray_thornton_shocks([0.5, 1.0, 2.0], 0.3, velocity=velocity, slip=slip)
    assert bottom[0] < top[0]
    assert bottom[1] == pytest.approx(top[1])
    psi_triple = float(exact.stream_function(bottom[1], velocity, slip=slip))
    assert psi_triple == pytest.approx(0.3, abs=1e-9)


def test_gray_thornton_plug_and_simple_shear_by_hand():
    np.testing.assert_array_equal(
        exact.gray_thornton(0.5, [0.1, 0.5, 0.9], 0.5), exact.homogeneous([0.1, 0.5, 0.9], 0.5, 0.5)
    )
    # u = 2z: ψ = z², bottom shock at ψ = φ0 x.
    bottom, _ = exact.gray_thornton_shocks(0.4, 0.5, velocity="simple")
    assert float(bottom) == pytest.approx(np.sqrt(0.2), abs=1e-12)
    # Basal slip α = 1 is plug flow.
    np.testing.assert_allclose(exact.stream_function([0.3], "basal_slip", slip=1.0), [0.3])


@pytest.mark.parametrize(
    "solution",
    [
        lambda z, t: exact.homogeneous(z, t, 0.3),
        lambda z, t: exact.homogeneous(z, t, 0.5, closure="automaton"),
        lambda z, t: exact.homogeneous_mass(z, t, 0.3),
        lambda z, t: exact.layered(z, t, 0.3),
        lambda z, t: exact.layered_mass(z, t, 0.3),
    ],
    ids=["homogeneous", "homogeneous_automaton", "homogeneous_mass", "layered", "layered_mass"],
)
def test_array_tau_is_evaluated_at_every_time(solution):
    zeta = np.linspace(0.0, 1.0, 9)
    tau = np.array([0.0, 0.25, 0.7, 0.7, 1.4, 3.0])
    grid = solution(zeta[None, :], tau[:, None])
    one_at_a_time = np.stack([solution(zeta, float(t)) for t in tau])
    np.testing.assert_array_equal(grid, one_at_a_time)
    np.testing.assert_array_equal(solution(zeta[5], tau), one_at_a_time[:, 5])
    assert solution(0.6, 0.7).shape == ()
    with pytest.raises(ValueError, match=r"zeta and tau must broadcast together"):
        solution(zeta, tau)


@pytest.mark.parametrize(
    "call",
    [
        lambda: exact.ternary([0.2, 0.5], [0.1, 0.2], (0.3, 0.3, 0.4)),
        lambda: exact.gray_chugunov_wave([0.2, 0.5], [0.1, 0.2], 0.8, 0.2, peclet=10.0),
    ],
    ids=["ternary", "gray_chugunov_wave"],
)
def test_solutions_of_one_time_refuse_array_tau_by_name(call):
    with pytest.raises(TypeError, match=r"tau must be one time here .* shape \(2,\)"):
        call()


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: exact.homogeneous(0.5, -1.0, 0.3), ">= 0"),
        (lambda: exact.homogeneous(0.5, 0.1, 1.3), "phi0"),
        (lambda: exact.flux(0.5, closure="exact"), "closure"),
        (lambda: exact.flux(0.5, closure="automaton", k=1.5), "k"),
        (lambda: exact.gray_thornton(0.5, 0.5, 0.3, velocity="bagnlod"), "velocity"),
        (lambda: exact.gray_thornton(np.nan, 0.5, 0.3), "x"),
        (lambda: exact.gray_thornton(0.5, 0.5, 0.3, sr=0.0), "sr"),
        (lambda: exact.layered(0.5, np.nan, 0.3), "NaN"),
    ],
)
def test_bad_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: exact.tasep_current(2.0, 0.5), "rho"),
        (lambda: exact.tasep_current(-0.1, 0.5), "rho"),
        (lambda: exact.tasep_current(0.5, 2.0), "p"),
        (lambda: exact.tasep_current(0.5, np.nan), "p"),
        (lambda: exact.tasep_current([0.2, np.inf], 0.5), "rho"),
        (lambda: exact.tasep_current("0.5", 0.5), "rho"),
        (lambda: exact.flux(1.5), "phi"),
        (lambda: exact.flux(0.5, k=np.nan), "k"),
        (lambda: exact.flux(0.5, k=0.0), "k"),
        (lambda: exact.homogeneous(np.nan, 0.5, 0.3), "zeta"),
        (lambda: exact.homogeneous(1.5, 0.5, 0.3), "zeta"),
        (lambda: exact.homogeneous_mass(-0.5, 0.5, 0.3), "zeta"),
        (lambda: exact.homogeneous_shocks(np.inf, 0.3), "tau"),
        (lambda: exact.layered(np.nan, 0.5, 0.3), "zeta"),
        (lambda: exact.layered(2.0, 0.5, 0.3), "zeta"),
        (lambda: exact.layered_mass(np.nan, 0.5, 0.3), "zeta"),
        (lambda: exact.layered_shocks(0.5, 1.5), "thickness"),
        (lambda: exact.layered_completion(np.nan), "thickness"),
        (lambda: exact.gate_time(0.5, 0.1, passed=1.5), "passed"),
        (lambda: exact.gate_time(np.nan, 0.1), "gate"),
        (lambda: exact.triple_point(-0.2), "phi0"),
        (lambda: exact.triple_point(0.0, closure="automaton", k=5.0), "k"),
        (lambda: exact.stream_function(1.5, "simple"), "z"),
        (lambda: exact.stream_function(np.nan, "bagnold"), "z"),
        (lambda: exact.stream_function(0.5, "basal_slip", slip=2.0), "slip"),
        (lambda: exact.gray_thornton(0.5, np.nan, 0.3), "z"),
        (lambda: exact.gray_thornton_shocks(-1.0, 0.3), "x"),
        (lambda: exact.gray_thornton_shocks(1e308, 0.3, sr=10.0), "overflows"),
    ],
)
def test_exact_functions_refuse_inputs_outside_their_domain(call, match):
    # Each of these used to return a number (tasep_current(2, .5) = -1.12, (.5, 2) = inf,
    # layered(nan) = 0) or failed deep inside numpy.
    with pytest.raises((ValueError, TypeError), match=match):
        call()
