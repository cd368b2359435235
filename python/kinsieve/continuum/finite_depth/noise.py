"""The start's noise carried by the flow (item 3 of :mod:`kinsieve.continuum.finite_depth`).

The covariance of a balanced start's fluctuations, carried by linearised fluctuating
hydrodynamics on a coarse grid from the hypergeometric start, and the excess current that its
variance above local equilibrium adds to the mean flux.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ... import _core
from ...exact import current_law
from .sharp import _LABEL_STEP, _Setup
from .stationary import current_curvature, lone_particle_diffusivity, pair_compressibility

#: Largest number of cells of the grid that carries the start's covariance (item 3).
_NOISE_CELLS = 200
#: CFL number (advective and diffusive) of the covariance's time steps.
_NOISE_CFL = 0.4


def _interface_mean(cells: np.ndarray) -> np.ndarray:
    """The average of each two neighbouring cells: the value at the interface between them."""
    return 0.5 * (cells[:-1] + cells[1:])


@dataclass(frozen=True)
class _Tridiagonal:
    """An (m, m) matrix with nonzero entries only next to its diagonal, as its three bands.

    The covariance's linearised flow and its forcing are of this form (a divergence of
    interface fluxes that depend on the two cells beside each interface), so a product with the
    dense covariance costs O(m²) instead of a matrix product's O(m³)."""

    #: Entries (j, j - 1), j = 1 … m - 1.
    lower: np.ndarray
    #: Entries (j, j).
    diagonal: np.ndarray
    #: Entries (j, j + 1), j = 0 … m - 2.
    upper: np.ndarray

    @classmethod
    def flow(cls, slope: np.ndarray, nu: np.ndarray, dz: float) -> _Tridiagonal:
        """A of ``du/dτ = A u`` for cell averages u with interface flux ``slope · ū + ν ∂_ζ u``
        (``slope`` and ``nu`` at the m - 1 interfaces; no flux through the walls): the flux
        through interface i is ``a_i u_i + b_i u_(i+1)`` and cell j gains that of its upper
        interface and loses that of its lower one."""
        a = 0.5 * slope - nu / dz
        b = 0.5 * slope + nu / dz
        diagonal = (np.append(a, 0.0) - np.insert(b, 0, 0.0)) / dz
        return cls(lower=-a / dz, diagonal=diagonal, upper=b / dz)

    @classmethod
    def forcing(cls, strength: np.ndarray, dz: float) -> _Tridiagonal:
        """Q = D S Dᵀ of a noise of ``strength`` (S, at the interfaces) in the flux, with D the
        divergence from interfaces onto cells."""
        diagonal = (np.append(strength, 0.0) + np.insert(strength, 0, 0.0)) / (dz * dz)
        off = -strength / (dz * dz)
        return cls(lower=off, diagonal=diagonal, upper=off)

    def times(self, matrix: np.ndarray) -> np.ndarray:
        """This matrix times ``matrix`` (m rows)."""
        out = self.diagonal[:, None] * matrix
        out[1:] += self.lower[:, None] * matrix[:-1]
        out[:-1] += self.upper[:, None] * matrix[1:]
        return out

    def dense(self) -> np.ndarray:
        """The full (m, m) matrix."""
        return np.diag(self.diagonal) + np.diag(self.lower, -1) + np.diag(self.upper, 1)


class _CarriedNoise:
    """The covariance of the start's noise carried by the linearised flow (item 3), on a grid
    of at most ``_NOISE_CELLS`` cells (at least two rows each), and the excess current it adds.

    ``∂_τ u = ∂_ζ [F_φ u + ν ∂_ζ u + η]`` with ν = D(p)/(kN) (:func:`lone_particle_diffusivity`)
    and the noise η of strength 2νχ/(N-1) that keeps the local equilibrium χ(ρ, p)/(N-1)
    (:func:`pair_compressibility`); the covariance C of the cell averages obeys
    ``dC/dτ = A C + C Aᵀ + Q`` from the hypergeometric start. The excess current is
    ``½ ∂²F/∂φ² · (C_jj - χ/(N Δζ))`` at each interface. Pure layers and the shocks onto them
    (a mask on the solver's cells) carry no noise; the mixed side's excess current passes
    through them to the shock (item 1 places it)."""

    def __init__(self, setup: _Setup, phi0: float, height: int) -> None:
        self.k, self.height = setup.k, height
        self.cells = max(2, min(_NOISE_CELLS, height // 2, setup.cells))
        self.dz = 1.0 / self.cells
        fine = np.arange(1, setup.cells) / setup.cells
        inner = np.arange(1, self.cells) * self.dz
        self.p = np.interp(inner, fine, setup.f) if setup.f.size else np.zeros(inner.size)
        self.p_cells = np.interp((np.arange(self.cells) + 0.5) * self.dz, inner, self.p)
        self.fine_edges = np.arange(setup.cells + 1) / setup.cells
        self.edges = np.arange(self.cells + 1) * self.dz
        self.nu = lone_particle_diffusivity(self.p) / (self.k * height)
        m = self.cells
        # Hypergeometric: χ0/(N-1) (δ/Δζ - 1), the local part of a cell χ/((N-1) Δζ) (the
        # canonical share N/(N-1) of its sites' variance), the rest the fixed count's -χ0/(N-1).
        self.cell_sites = (height - 1) * self.dz
        chi0 = phi0 * (1.0 - phi0)
        self.cov = chi0 / (height - 1) * (np.eye(m) / self.dz - 1.0)
        speed = current_law(_core.tasep_current_slope, np.zeros_like(self.p), self.p) / self.k
        top_nu, top_speed = float(self.nu.max(initial=0.0)), float(np.abs(speed).max(initial=0.0))
        limits = [_LABEL_STEP]
        if top_nu > 0.0:
            limits.append(_NOISE_CFL * self.dz * self.dz / (2.0 * top_nu))
        if top_speed > 0.0:
            limits.append(_NOISE_CFL * self.dz / top_speed)
        self.substep = min(limits)

    def coarse(self, phi: np.ndarray) -> np.ndarray:
        """Cell averages of the solver's φ on the noise grid (mass kept)."""
        mass = np.concatenate([[0.0], np.cumsum(phi)]) / phi.size
        return np.diff(np.interp(self.edges, self.fine_edges, mass)) / self.dz

    def _coarse_mask(self, layers: np.ndarray) -> np.ndarray:
        """The noise grid's cells that overlap a masked cell of the solver."""
        return self.coarse(layers.astype(np.float64)) > 0.0

    def advance(self, phi: np.ndarray, step: float, layers: np.ndarray) -> None:
        """Carry the covariance over ``step`` in τ along the flow of ``phi`` (Heun's method).

        The cells of ``layers`` (pure layers and the shocks onto them) carry no noise: what a
        shock onto a pure layer swallows places that shock instead (item 1)."""
        m = self.coarse(phi)
        quiet = self._coarse_mask(layers)
        self.cov[quiet, :] = 0.0
        self.cov[:, quiet] = 0.0
        at = _interface_mean(m)
        slope = current_law(_core.tasep_current_slope, at, self.p) / self.k
        flow = _Tridiagonal.flow(slope, self.nu, self.dz)
        strength = 2.0 * self.nu * pair_compressibility(at, self.p) / self.cell_sites
        forcing = _Tridiagonal.forcing(strength, self.dz).dense()
        substeps = max(1, math.ceil(step / self.substep - 1e-9))
        dt = step / substeps
        for _ in range(substeps):
            first = flow.times(self.cov)
            trial = self.cov + dt * (first + first.T + forcing)
            second = flow.times(trial)
            self.cov = 0.5 * (self.cov + trial + dt * (second + second.T + forcing))
            self.cov[np.abs(self.cov) < 1e-200] = 0.0  # no subnormal numbers in the products

    def excess(self, phi: np.ndarray) -> np.ndarray:
        """Variance of the cell averages above local equilibrium, at the noise grid's cells."""
        m = self.coarse(phi)
        return np.diag(self.cov) - pair_compressibility(m, self.p_cells) / self.cell_sites

    def divergence(self, phi: np.ndarray, layers: np.ndarray) -> np.ndarray:
        """∂_ζ of the excess current on the solver's cells, zero at the walls.

        Cells of ``layers`` have no excess current of their own: through a shock onto a pure
        layer and the layer the current is the mixed side's (continuous across an interior
        window), so what the mixed side sends in moves the shock (h stays continuous; mass
        pushed past φ = 1 or 0 at a wall goes back up or down, as in item 2)."""
        at = _interface_mean(self.coarse(phi))
        flux = 0.5 * current_curvature(at, self.p) / self.k * _interface_mean(self.excess(phi))
        fine = np.interp(self.fine_edges, self.edges, np.concatenate([[0.0], flux, [0.0]]))
        masked = np.zeros(fine.size, dtype=bool)
        masked[:-1] |= layers
        masked[1:] |= layers
        last = fine.size - 1
        for first, end in _masked_runs(masked):
            if first == 0 and end == last:
                fine[:] = 0.0
            elif first == 0:
                fine[1 : end + 1] = fine[end + 1]
            elif end == last:
                fine[first:last] = fine[first - 1]
            else:
                fine[first : end + 1] = np.linspace(
                    fine[first - 1], fine[end + 1], end - first + 3
                )[1:-1]
        return np.diff(fine) * phi.size


def _masked_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) of every run of True in ``mask``."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2], strict=True)]
