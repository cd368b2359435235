"""The grids of the continuum: output times, interface frequencies, velocity grids, starts."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .. import _core, _validate
from .._search import bisect_increasing
from ..profiles import PROFILE_NAMES, Profile, describe, frequencies
from ..spec import INIT_NAMES

# Named velocities are those named after a shear profile, normalised so that u' is the
# same-named shape g (f = k u' = k g; see kinsieve.velocity).
from ..velocity import PROFILE_VELOCITIES, VelocityProfile

#: Output times when none are given.
DEFAULT_TAU = np.linspace(0.0, 3.0, 61)
#: Points of the table from which ψ(ζ) of a callable velocity is integrated and inverted.
_VELOCITY_TABLE = 1 << 16
#: Step of the centred difference that gives u' of a callable velocity.
_DERIVATIVE_STEP = 1e-6

Velocity = str | Callable[[np.ndarray], np.ndarray]


def _output_times(tau: object, profile: object) -> np.ndarray:
    """Validated output times (a fresh float64 array)."""
    if tau is None:
        if isinstance(profile, str) and profile in PROFILE_NAMES and profile != "plug":
            end = float(_core.seed_run_length(profile))
            return np.linspace(0.0, end, 61)
        return DEFAULT_TAU.copy()
    times = np.atleast_1d(_validate.finite_array("tau", tau)).astype(np.float64)
    if times.ndim != 1 or times.size == 0:
        raise ValueError(f"tau must be a scalar or a non-empty 1-D array, got shape {times.shape}")
    if np.any(times < 0.0):
        raise ValueError(f"tau must be >= 0, got {times.min()}")
    if np.any(np.diff(times) <= 0.0):
        raise ValueError("tau must be strictly increasing")
    return times


def _interface_frequencies(profile: Profile, k: float, cells: int) -> np.ndarray:
    """f on the interior interfaces ζ = j/cells, j = 1..cells-1."""
    zeta = np.arange(1, cells, dtype=np.float64) / cells
    f = frequencies(profile, k, zeta, per="interior interface", count="cells - 1")
    if np.any(f < 0.0):
        bad = int(np.flatnonzero(f < 0.0)[0])
        raise ValueError(f"profile: f must be >= 0; interface {bad} has {f[bad]:.6g}")
    return f


def _named_velocity(name: str) -> VelocityProfile:
    """A named velocity in the continuum's normalisation, u' = g."""
    if name == "basal_slip":
        raise ValueError(
            "velocity 'basal_slip' has a slip and no shear-profile normalisation, so it is not "
            "named here: pass its u as a callable, velocity=kinsieve.velocity.VelocityProfile("
            "'basal_slip', normalisation='depth_mean', slip=α).u"
        )
    _validate.choice("velocity", name, PROFILE_VELOCITIES)
    return VelocityProfile(name, normalisation="shear_rate")


def _velocity_grid(
    velocity: Velocity, k: float, cells: int
) -> tuple[str, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Label, ψ edges (equal cells), ζ edges, interface frequencies f = k u', cell centres."""
    if isinstance(velocity, str):
        named = _named_velocity(velocity)
        du, psi = named.shear_rate, named.stream_function
        total = named.depth_mean
        psi_edges = np.linspace(0.0, total, cells + 1)
        edges = bisect_increasing(psi, psi_edges)
        edges[0], edges[-1] = 0.0, 1.0
        centres = bisect_increasing(psi, 0.5 * (psi_edges[:-1] + psi_edges[1:]))
        f = k * du(edges[1:-1])
        return velocity, psi_edges, edges, np.clip(f, 0.0, None), centres
    if not callable(velocity):
        raise ValueError(
            f"velocity must be None, one of {PROFILE_VELOCITIES} or a callable u(zeta); "
            f"got {type(velocity).__name__} {velocity!r}"
        )
    table = np.linspace(0.0, 1.0, _VELOCITY_TABLE + 1)
    u = _evaluate_velocity(velocity, table)
    if np.any(np.diff(u) < -1e-12 * max(1.0, float(np.abs(u).max()))):
        raise ValueError("velocity: u must be non-decreasing (f = k u' is a frequency)")
    psi_table = np.concatenate([[0.0], np.cumsum(0.5 * (u[1:] + u[:-1]) * np.diff(table))])
    total = float(psi_table[-1])
    if not total > 0.0:
        raise ValueError("velocity: u must be positive somewhere in (0, 1]")
    psi_edges = np.linspace(0.0, total, cells + 1)
    edges = np.interp(psi_edges, psi_table, table)
    edges[0], edges[-1] = 0.0, 1.0
    inner = edges[1:-1]
    lo = np.clip(inner - _DERIVATIVE_STEP, 0.0, 1.0)
    hi = np.clip(inner + _DERIVATIVE_STEP, 0.0, 1.0)
    du = (_evaluate_velocity(velocity, hi) - _evaluate_velocity(velocity, lo)) / (hi - lo)
    f = k * np.clip(du, 0.0, None)
    centres = np.interp(0.5 * (psi_edges[:-1] + psi_edges[1:]), psi_table, table)
    return describe(velocity), psi_edges, edges, f, centres


def _evaluate_velocity(velocity: Callable, zeta: np.ndarray) -> np.ndarray:
    values = np.broadcast_to(np.asarray(velocity(zeta), dtype=np.float64), zeta.shape)
    if not np.all(np.isfinite(values)):
        raise ValueError("velocity: u(zeta) returned NaN or infinity")
    if np.any(values < 0.0):
        raise ValueError("velocity: u(zeta) must be >= 0")
    return np.array(values)


def _initial(
    init: object, phi0: float, psi_edges: np.ndarray, edges: np.ndarray, cells: int
) -> tuple[np.ndarray, str, float]:
    """Initial cell averages, the init label and the initial mean fraction."""
    if isinstance(init, str):
        _validate.choice("init", init, INIT_NAMES)
        if init == "balanced":
            return np.full(cells, phi0), init, phi0
        # Pure small above ζ = 1 - phi0: the fraction of each cell's ψ range above it.
        cut = float(np.interp(1.0 - phi0, edges, psi_edges))
        width = np.diff(psi_edges)
        above = np.clip(psi_edges[1:] - np.maximum(psi_edges[:-1], cut), 0.0, None)
        return np.clip(above / width, 0.0, 1.0), init, phi0
    start = _validate.finite_array("init", init, ndim=1).astype(np.float64)
    if start.shape != (cells,):
        raise ValueError(f"init array must have one value per cell ({cells}), got {start.shape}")
    if np.any((start < 0.0) | (start > 1.0)):
        raise ValueError("init array values must lie in [0, 1]")
    mean = float(start @ np.diff(psi_edges) / psi_edges[-1])
    return start, "array", mean
