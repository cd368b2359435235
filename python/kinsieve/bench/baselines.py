"""Plain reference implementations that kinsieve is measured against (peers, not tools).

* :func:`numpy_automaton`: the same half-step rule written directly in numpy (one random float
  per site and step, boolean arrays), the obvious vectorised implementation.
* :func:`finite_difference` (the thesis's method): explicit centred finite differences on
  ∂φ/∂τ = ∂/∂ζ(g φ(1-φ)), which has no shock capturing and breaks at the first shock.
"""

from __future__ import annotations

import numpy as np


def numpy_automaton(
    lattice: np.ndarray,
    probabilities: np.ndarray,
    steps: int,
    seed: int,
    record_every: int = 1,
    remix: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Run the default rule (every bond tried, column x updates bond parity (x + t) % 2).

    With ``remix`` q > 0 a tried bond also swaps a small particle up with probability q,
    and down with f + q (:func:`kinsieve.simulate`'s remixing rule; the caller has checked
    f + q ≤ 1). Returns the record steps and φ per row at each, like
    :func:`kinsieve.simulate`.
    """
    sites = np.array(lattice, dtype=bool)
    height = sites.shape[0]
    p = np.asarray(probabilities, dtype=np.float64)
    forward = p + remix  # a small particle above a large one swaps with f + q
    rng = np.random.default_rng(seed)
    record_steps = [0]
    phi = [sites.mean(axis=1)]
    for t in range(steps):
        for column_class in (0, 1):
            parity = (column_class + t) % 2
            bonds = np.arange(parity, height - 1, 2)
            sub = sites[:, column_class::2]
            down, up = sub[bonds], sub[bonds + 1]
            draws = rng.random(up.shape)
            swap = up & ~down & (draws < forward[bonds, None])
            if remix > 0.0:  # only then: the remix-free peer's time stays what it was
                # one draw decides the bond: the two swaps need opposite pairs, never both
                back = down & ~up & (draws < remix)
                down, up = down & ~back, up | back
            sub[bonds] = down | swap
            sub[bonds + 1] = up & ~swap
        if (t + 1) % record_every == 0 or t + 1 == steps:
            record_steps.append(t + 1)
            phi.append(sites.mean(axis=1))
    return np.array(record_steps), np.array(phi)


def finite_difference(
    phi0: np.ndarray,
    g_interfaces: np.ndarray,
    tau: np.ndarray,
    cfl: float = 0.4,
    diffusion: float = 0.0,
) -> np.ndarray:
    """The thesis's approach: centred differences of ∂φ/∂τ = ∂/∂ζ(g φ(1-φ)), forward Euler.

    ``g_interfaces`` holds g at the ``cells - 1`` interior interfaces; the walls carry no flux.
    Nothing keeps φ in [0, 1] or damps the oscillations a shock excites, which is how the
    method fails. ``diffusion`` D > 0 adds the remixing flux D ∂φ/∂ζ (centred too; the mean
    field's D = q/(kN), :func:`kinsieve.exact.remix_diffusivity`), with the time step kept
    below the explicit limit dz²/(2D). Returns φ at each requested τ (NaN once the solution
    has blown up).
    """
    phi = np.array(phi0, dtype=np.float64)
    cells = phi.size
    dz = 1.0 / cells
    g = np.asarray(g_interfaces, dtype=np.float64)
    dt_max = cfl * dz / max(float(np.max(np.abs(g))), 1e-300)
    if diffusion > 0.0:
        dt_max = min(dt_max, cfl * dz * dz / diffusion)
    out = np.empty((len(tau), cells))
    now = 0.0
    # the method overflows once it has blown up; that is the result, not an accident
    with np.errstate(over="ignore", invalid="ignore"):
        for i, target in enumerate(tau):
            while now < target - 1e-15:
                dt = min(dt_max, target - now)
                # centred flux at each interface from the average of the two cells
                mid = 0.5 * (phi[1:] + phi[:-1])
                flux = np.concatenate(([0.0], g * mid * (1.0 - mid), [0.0]))
                if diffusion > 0.0:  # only then: the remix-free method stays bit for bit
                    flux[1:-1] += diffusion * np.diff(phi) / dz
                phi = phi + dt / dz * (flux[1:] - flux[:-1])
                now += dt
            out[i] = phi if np.all(np.isfinite(phi)) else np.nan
    return out
