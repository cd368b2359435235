"""The rule's stationary quantities, out of which the finite-depth corrections are built.

At hop probability p: the number variance χ(ρ, p) of the sublattice-parallel TASEP's pair
measure, a lone particle's diffusivity D(p), the curvature J'' of the exact current, the
current gain of a column with a fixed count and the KPZ constant Γ (items 1 to 3 of
:mod:`kinsieve.continuum.finite_depth`).
"""

from __future__ import annotations

import numpy as np

from ... import _core
from ...exact import current_law, tasep_current


def pair_compressibility(rho: np.ndarray | float, p: np.ndarray | float) -> np.ndarray:
    """Number variance per site χ(ρ, p) of the sublattice-parallel TASEP's stationary state.

    The state before a half-step is a product over pairs with weights (by number of particles
    n = 0, 1, 2) √(1-p)/z, 1 + (1-p), √(1-p) z; z is fixed by the mean 2ρ per pair and
    χ = Var(n)/2. χ = ρ(1-ρ) at p = 0; χ(½, p) = √(1-p)/(2√(1-p) + 2 - p).

    Parameters
    ----------
    rho
        Density in [0, 1].
    p
        Hopping probability in [0, 1).

    Returns
    -------
    numpy.ndarray
    """
    rho = np.asarray(rho, dtype=np.float64)
    s = np.sqrt(1.0 - np.asarray(p, dtype=np.float64))
    c = 1.0 + s * s
    with np.errstate(divide="ignore", invalid="ignore"):
        z = (
            (2.0 * rho - 1.0) * c
            + np.sqrt(((2.0 * rho - 1.0) * c) ** 2 + 16.0 * s * s * rho * (1.0 - rho))
        ) / (4.0 * s * (1.0 - rho))
        weight = s / z + c + s * z
        mean = (c + 2.0 * s * z) / weight
        square = (c + 4.0 * s * z) / weight
        chi = 0.5 * (square - mean * mean)
    return np.where((rho <= 0.0) | (rho >= 1.0), 0.0, chi)


def lone_particle_diffusivity(p: np.ndarray | float) -> np.ndarray:
    """Diffusivity D(p) = 4p(1-p)/(2-p)³ (sites² per full step) of a lone particle of the rule.

    Under the brick-wall update a lone particle waits 1 + 2G half-steps for each hop, G
    geometric (P(G = g) = p(1-p)^g): mean (2-p)/p, variance 4(1-p)/p². The renewal theorem
    gives velocity 2p/(2-p) sites and Var X_t / t → 8p(1-p)/(2-p)³ sites² per full step, i.e.
    D = Var/(2t); D → p/2 as p → 0 (a Poisson walk of rate p).
    """
    p = np.asarray(p, dtype=np.float64)
    return 4.0 * p * (1.0 - p) / (2.0 - p) ** 3


def current_curvature(rho: np.ndarray | float, p: np.ndarray | float) -> np.ndarray:
    """∂²J/∂ρ² of the exact current (J depends on ρ through s = ρ(1-ρ))."""
    return current_law(_core.tasep_current_curvature, rho, p)


def canonical_current_gain(rho: np.ndarray | float, p: np.ndarray | float) -> np.ndarray:
    """Relative current gain ε of a column with a fixed particle count: J_N = J (1 + ε/N).

    ``ε = χ |J''| / (2J)`` (Lebowitz–Percus–Verlet); exactly 1 at ρ = ½ for every p.
    """
    return pair_compressibility(rho, p) * -current_curvature(rho, p) / (2.0 * tasep_current(rho, p))


def kpz_gamma(rho: np.ndarray | float, p: np.ndarray | float) -> np.ndarray:
    """KPZ scaling constant ``Γ = ½ |J''| χ²`` (particles³ per full step) of the rule."""
    return 0.5 * np.abs(current_curvature(rho, p)) * pair_compressibility(rho, p) ** 2
