"""The continuum of diffusive remixing: its coefficients and Gray & Chugunov's closed forms.

With remixing (``q = remix``, see :mod:`kinsieve.exact.remix` for the rule) the continuum gains
a diffusion. :func:`remix_diffusivity` and :func:`peclet` give its diffusion coefficient
D = q/(kN) and Péclet number Pe = s k N / q derived from the rule; :func:`gray_chugunov` is
Gray & Chugunov's (2006) steady profile and :func:`gray_chugunov_wave` their travelling wave
(a shock smoothed over a width ∝ 1/Pe).

Units are kinsieve's throughout: τ = k t / (2N) with t in half-steps, ζ in [0, 1], and the
constant profile has g = 1 (f = k).

References
----------
Gray, J.M.N.T. & Chugunov, V.A. (2006). Particle-size segregation and diffusive remixing in
shallow granular avalanches. J. Fluid Mech. 569, 365-398.
"""

from __future__ import annotations

import numpy as np

from .. import _core, _validate
from ._checks import frequency_scale, one_time, positive, unit_interval
from .binary import flux


def remix_diffusivity(height: int, *, k: float, remix: float) -> float:
    r"""Diffusion coefficient D = q/(kN) of the remixing continuum in ζ, τ units.

    **Derivation.** Across bond h one full step (two half-steps, each bond tried once)
    carries small particles down at the mean rate
    ``(f s + q) φ_{h+1}(1 - φ_h) - q φ_h(1 - φ_{h+1}) = f s φ_{h+1}(1 - φ_h)
    + q (φ_{h+1} - φ_h)`` (mean field: the pair's sites independent). With
    φ_{h+1} - φ_h ≈ ∂_ζ φ / N, a full step being Δτ = k/N, and the row change being the
    difference of the fluxes of its two bonds, ≈ ∂_ζ J / N,

    .. math:: \partial_\tau \phi = \partial_\zeta\left[g s\,\phi(1-\phi)
              + \frac{q}{kN}\,\partial_\zeta \phi\right], \qquad f = k g .

    Every species of a mixture diffuses with the same D: the q-part of the rule exchanges
    any two different neighbours symmetrically, and Σ_{j≠i} q (x_i⁺x_j - x_j⁺x_i) =
    q (x_i⁺ - x_i) since the fractions sum to one. The zero-flux profile of this equation is
    the large-N limit of :func:`kinsieve.exact.remix_stationary` at fixed Pe = f s N / q (the
    canonical measure's logit falls by log(1 + f s/q) per row, the continuum's by f s/q; they
    agree when f s/q = Pe/N → 0, with an error O(1/N)).

    The lattice adds a diffusion of its own that this D leaves out: at the bond's midpoint
    φ̄, ``φ_{h+1}(1 - φ_h) = φ̄(1 - φ̄) + ½ ∂_h φ``, so the mean-field flux carries
    ``(q + f s/2) ∂_h φ``. Its share is f s/(2q) = Pe/(2N), negligible in the continuum
    limit; with it the zero-flux logit slope N f s/(q + f s/2) matches the exact
    N log(1 + f s/q) to second order in f s/q. At fixed k and q (Pe ∝ N) the steady
    interface is about 1/log(1 + f s/q) rows thick, so no continuum resolves it row by row.

    Parameters
    ----------
    height
        Rows N ≥ 2.
    k
        Frequency scale in (0, 1] (sets τ).
    remix
        q in (0, 1].

    The core computes it, and :func:`kinsieve.continuum.solve` diffuses with the same value
    in mean field. It is not the rule's collective diffusion: the stirring part alone
    (f = 0) diffuses with q/(1 - q) rows² per full step, and ``closure="automaton"`` uses
    :func:`remix_rule_diffusivity`.

    Returns
    -------
    float
    """
    height = _validate.size("height", height, minimum=2)
    k = frequency_scale(k)
    q = _positive_remix(remix)
    return _core.remix_diffusivity(height, k=k, remix=q)


def remix_current(rho: np.ndarray | float, f: np.ndarray | float, *, remix: float) -> np.ndarray:
    """Exact stationary current of the remixing rule per bond per full step.

    A tried bond swaps a small particle down with probability p = f + q and up with q: a
    sublattice-parallel ASEP. Its stationary state is a product over the pairs of a
    half-step with weights w(10) = 1, w(01) = r = (1 - p)/(1 - q), w(00)·w(11) = r; the pair
    probability c = P(10) is the smaller root of (h² - r)c² - hc + ρ(1 - ρ) = 0, h = (1 + r)/2,
    and J = c(p - qr). Since 1 - r = p - qr = f/(1 - q), J is
    :func:`kinsieve.exact.tasep_current` at the drift f/(1 - q) (the core's one formula; at
    q = 0 it is that current bit for bit). The continuum's ``closure="automaton"`` with
    ``remix`` uses it.

    Parameters
    ----------
    rho
        Density of small particles, in [0, 1].
    f
        Swap frequency, in [0, 1 - q].
    remix
        q in [0, 1).

    Returns
    -------
    numpy.ndarray
        J, broadcast over ``rho`` and ``f``.
    """
    rho, f = _broadcast(unit_interval("rho", rho), unit_interval("f", f))
    return _core.remix_current(rho, f, remix=_validate.real("remix", remix))


def remix_rule_diffusivity(
    phi: np.ndarray | float, f: np.ndarray | float, height: int, *, k: float, remix: float
) -> np.ndarray:
    r"""The remixing rule's own collective diffusion in ζ, τ units at concentration ``phi``.

    ``D(φ) = J(φ; f, q) / (φ(1-φ) ln(1 + f/q) k N)`` with J of :func:`remix_current`: the one
    diffusion with which the continuum's zero-flux state is the exact stationary state of a
    column (its logit falls by ln(1 + f/q) per row, :func:`kinsieve.exact.remix_stationary`).
    At f → 0 it tends to q/((1 - q) kN), the exact diffusion of the rule's stirring part (a
    persistent walk on the brick-wall lattice), which :func:`remix_diffusivity`'s mean field
    q/(kN) underestimates by 1/(1 - q). The core owns it (the solver of
    ``closure="automaton"`` evaluates it at every interface). Derived, not measured: the
    benchmark ``benchmarks/remix_targets.py`` compares the resulting continuum with the
    automaton.

    Parameters
    ----------
    phi
        Concentration in [0, 1].
    f
        Swap frequency, in [0, 1 - q].
    height
        Rows N ≥ 2.
    k
        Frequency scale in (0, 1] (sets τ).
    remix
        q in (0, 1).

    Returns
    -------
    numpy.ndarray
        D, broadcast over ``phi`` and ``f``.
    """
    height = _validate.size("height", height, minimum=2)
    k = frequency_scale(k)
    q = _positive_remix(remix)
    phi, f = _broadcast(unit_interval("phi", phi), unit_interval("f", f))
    return _core.remix_diffusion(phi, f, remix=q) / (k * height)


def _broadcast(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a, b = np.broadcast_arrays(a, b)
    return np.array(a, order="C"), np.array(b, order="C")


def peclet(height: int, *, k: float, remix: float, sieve: float = 1.0, scale: float = 1.0) -> float:
    """Péclet number Pe = s·k·ĝ·N/q of the remixing continuum.

    The ratio of the segregation flux scale s g (g = ĝ·shape) to the diffusion D of
    :func:`remix_diffusivity`: with f = k g, ``Pe = s f N / q`` is the number of rows over
    which the segregation drift f s outruns the remixing q, and the steady interface is
    ~1/Pe thick in ζ (:func:`gray_chugunov`). It is exact for the continuum; the automaton's
    own sharpness is N·log(1 + f s/q), the same as Pe/N → 0.

    Parameters
    ----------
    height
        Rows N ≥ 2.
    k
        Frequency scale in (0, 1].
    remix
        q in (0, 1].
    sieve
        s in [0, 1].
    scale
        ĝ > 0, the profile's scale (1 for the constant profile, where Pe = s k N / q).

    Returns
    -------
    float
    """
    sieve = _validate.fraction("sieve", sieve)
    scale = positive("scale", scale)
    return sieve * scale / remix_diffusivity(height, k=k, remix=remix)


def _positive_remix(remix: float) -> float:
    q = _validate.fraction("remix", remix)
    if q == 0.0:
        raise ValueError("remix must be > 0 for diffusion (remix=0 is pure segregation)")
    return q


def gray_chugunov(zeta: np.ndarray | float, phi0: float, *, peclet: float) -> np.ndarray:
    r"""Gray & Chugunov's steady profile of a constant-f column with remixing.

    The zero-flux state of ``∂_τφ = ∂_ζ[s φ(1-φ) + D ∂_ζφ]`` (:func:`remix_diffusivity`)
    solves ``φ' = -Pe φ(1-φ)``, a logistic; the constant fixing ∫₀¹ φ dζ = φ0 gives

    .. math:: \phi(\zeta) = \frac{1 - e^{-Pe\,\phi_0}}{1 - e^{-Pe\,\phi_0}
              + e^{Pe(\zeta - \phi_0)}\,(1 - e^{-Pe(1-\phi_0)})},

    evaluated here as the logistic of
    ``Pe(φ0 - ζ) + log(1 - e^{-Pe φ0}) - log(1 - e^{-Pe(1-φ0)})`` (finite for any Pe).
    As Pe → ∞ it tends to the segregated state (1 below φ0, 0 above).

    Parameters
    ----------
    zeta
        Heights in [0, 1].
    phi0
        Small fraction in [0, 1].
    peclet
        Pe > 0 (:func:`peclet`).

    Returns
    -------
    numpy.ndarray
        φ, shaped like ``zeta``.
    """
    zeta = unit_interval("zeta", zeta)
    phi0, pe = _gc_parameters(phi0, peclet)
    if phi0 in (0.0, 1.0):
        return np.full(zeta.shape, phi0)
    return _expit(_gc_logit0(phi0, pe) - pe * zeta)


def gray_chugunov_mass(zeta: np.ndarray | float, phi0: float, *, peclet: float) -> np.ndarray:
    """∫₀^ζ φ dζ' of :func:`gray_chugunov`, exact (difference it for row averages).

    ``(softplus(L) - softplus(L - Pe ζ))/Pe`` with L the profile's logit at ζ = 0.

    Returns
    -------
    numpy.ndarray
        Shaped like ``zeta``; φ0 at ζ = 1.
    """
    zeta = unit_interval("zeta", zeta)
    phi0, pe = _gc_parameters(phi0, peclet)
    if phi0 in (0.0, 1.0):
        return phi0 * zeta
    logit0 = _gc_logit0(phi0, pe)
    return (np.logaddexp(0.0, logit0) - np.logaddexp(0.0, logit0 - pe * zeta)) / pe


def gray_chugunov_wave_speed(below: float, above: float, *, sieve: float = 1.0) -> float:
    """Speed dζ/dτ of the shock (sharp or smoothed) between two constant-f states.

    The jump condition of ``∂_τφ = ∂_ζ(s F(φ))`` with the mean-field F = φ(1-φ):
    ``-s [F(above) - F(below)]/(above - below) = -s (1 - above - below)``. Diffusion does
    not change it (its flux vanishes in both constant states).

    Parameters
    ----------
    below, above
        φ below and above the shock, in [0, 1], ``below > above``.
    sieve
        s in [0, 1].

    Returns
    -------
    float
    """
    below, above, s = _wave_states(below, above, sieve)
    jump = float(flux(above) - flux(below))
    return -s * jump / (above - below)


def gray_chugunov_wave(
    zeta: np.ndarray | float,
    tau: float,
    below: float,
    above: float,
    *,
    peclet: float,
    sieve: float = 1.0,
    position: float = 0.5,
) -> np.ndarray:
    r"""Gray & Chugunov's travelling wave: a constant-f shock smoothed by remixing.

    With φ = Φ(ξ), ξ = ζ - ζ0 - cτ, integrating ``-cΦ' = [sΦ(1-Φ) + DΦ']'`` once and fixing
    the constant by the two end states gives the jump condition for c
    (:func:`gray_chugunov_wave_speed`) and ``D Φ' = s (Φ - φ⁻)(Φ - φ⁺)``, solved by

    .. math:: \Phi(\xi) = \phi^+ + \frac{\phi^- - \phi^+}
              {1 + \exp\left(Pe\,(\phi^- - \phi^+)\,\xi\right)}, \qquad Pe = s/D,

    a front of width ~1/(Pe Δφ) centred on the sharp shock's position ζ0 + cτ (the smoothing
    is antisymmetric about it, so it moves no mass). It exists only for φ⁻ > φ⁺ (more small
    below: the compressive order; the other order spreads as a fan). An exact solution on the
    whole line; in a column of finite depth it holds while the front is many widths from the
    walls.

    Parameters
    ----------
    zeta
        Heights (any finite values: the wave lives on the line).
    tau
        Time ≥ 0.
    below, above
        φ⁻ > φ⁺ far below and far above, in [0, 1].
    peclet
        Pe > 0 (:func:`peclet`, with the same ``sieve``).
    sieve
        s in [0, 1] (sets the speed).
    position
        ζ0, the front's centre at τ = 0.

    Returns
    -------
    numpy.ndarray
        φ, shaped like ``zeta``.
    """
    zeta = _validate.finite_array("zeta", zeta)
    tau = one_time(tau)
    pe = positive("peclet", peclet)
    centre = _validate.real("position", position)
    speed = gray_chugunov_wave_speed(below, above, sieve=sieve)
    drop = below - above
    return above + drop * _expit(-pe * drop * (zeta - centre - speed * tau))


def _gc_parameters(phi0: float, peclet: float) -> tuple[float, float]:
    return _validate.fraction("phi0", phi0), positive("peclet", peclet)


def _gc_logit0(phi0: float, pe: float) -> float:
    """logit φ(0) of the steady profile, without overflow at large Pe."""
    return pe * phi0 + np.log(-np.expm1(-pe * phi0)) - np.log(-np.expm1(-pe * (1.0 - phi0)))


def _wave_states(below: float, above: float, sieve: float) -> tuple[float, float, float]:
    below = _validate.fraction("below", below)
    above = _validate.fraction("above", above)
    if not below > above:
        raise ValueError(
            f"below must exceed above (more small below the front), got below={below}, "
            f"above={above}; the other order spreads as a fan, not a travelling wave"
        )
    return below, above, _validate.fraction("sieve", sieve)


def _expit(x: np.ndarray | float) -> np.ndarray:
    """1/(1 + e^{-x}) without overflow."""
    x = np.asarray(x, dtype=np.float64)
    e = np.exp(-np.abs(x))
    return np.where(x >= 0.0, 1.0 / (1.0 + e), e / (1.0 + e))
