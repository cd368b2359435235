"""Every figure of kinsieve. Functions take ``ax=None`` and return what they drew on."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

#: Colour map of concentration plots (perceptually uniform).
CMAP = "viridis"
#: Colour map of signed differences (diverging, neutral at 0 with :func:`difference_norm`).
DIFF_CMAP = "RdBu_r"
PHI_LABEL = "φ (fraction of small particles)"
TAU_LABEL = "τ = k t / 2N"
ZETA_LABEL = "ζ (height)"


def _axes(ax: Axes | None) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    return ax


def phi_norm(vmin: float = 0.0, vmax: float = 1.0) -> Normalize:
    """The fixed linear colour scale of every φ map: [0, 1] unless told otherwise.

    A continuous norm, not levels: φ = 0 and φ = 1e-26 differ in colour only as much as the
    colour map resolves them, and no value sits on a level boundary.
    """
    from matplotlib.colors import Normalize

    return Normalize(vmin=vmin, vmax=vmax)


def difference_norm(values: np.ndarray, *, floor: float = 1e-6) -> Normalize:
    """A colour scale for a signed difference: symmetric about 0, so 0 is the neutral colour of
    :data:`DIFF_CMAP` and equal excesses of either sign look equally strong."""
    finite = np.abs(np.asarray(values, dtype=float))
    finite = finite[np.isfinite(finite)]
    limit = max(float(finite.max()) if finite.size else 0.0, floor)
    return phi_norm(-limit, limit)


def phi_map(
    tau: np.ndarray,
    zeta: np.ndarray,
    phi: np.ndarray,
    *,
    ax: Axes | None = None,
    title: str | None = None,
    cmap: str = CMAP,
    norm: Normalize | None = None,
    colorbar: bool = True,
    label: str = PHI_LABEL,
) -> Axes:
    """φ over (τ, ζ) as it is: one cell per record and per row, τ across, ζ up.

    The values are drawn unsmoothed (``pcolormesh``, each cell centred on its record time and
    row height) on a fixed, continuous colour scale, so the picture shows no structure the data
    do not have (no contour levels, no staircases, no false slivers at level boundaries).

    Parameters
    ----------
    tau : (n,) array
        Record times, increasing.
    zeta : (m,) array
        Row (or cell) centre heights, increasing.
    phi : (n, m) array
        φ at each time (rows) and height (columns).
    ax
        Axes to draw on; a new figure when None.
    title
        Axes title.
    cmap
        Colour map (perceptually uniform :data:`CMAP` by default; :data:`DIFF_CMAP` for
        differences).
    norm
        Colour scale; :func:`phi_norm` ([0, 1]) by default, :func:`difference_norm` for a
        signed difference.
    colorbar
        Draw a colour bar labelled ``label`` next to the Axes.
    label
        Colour-bar label.

    Returns
    -------
    matplotlib.axes.Axes
        The Axes; the drawn mesh is the last of ``ax.collections`` (its array is ``phi.T``).
    """
    ax = _axes(ax)
    phi = np.asarray(phi, dtype=float)
    tau = np.asarray(tau, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    if phi.shape != (len(tau), len(zeta)):
        raise ValueError(f"phi must have shape (len(tau), len(zeta)), got {phi.shape}")
    if len(tau) < 2:
        raise ValueError("a φ map needs at least two times (record_every too large?)")
    mesh = ax.pcolormesh(
        tau, zeta, phi.T, shading="nearest", cmap=cmap, norm=norm or phi_norm(), rasterized=True
    )
    ax.set_xlabel(TAU_LABEL)
    ax.set_ylabel(ZETA_LABEL)
    ax.set_xlim(float(tau[0]), float(tau[-1]))
    ax.set_ylim(0.0, 1.0)
    if title:
        ax.set_title(title)
    if colorbar:
        ax.figure.colorbar(mesh, ax=ax, label=label)
    return ax


#: The former name of :func:`phi_map` (filled contours were replaced by the data as they are).
phi_contour = phi_map


def profile_lines(
    zeta: np.ndarray,
    curves: dict[str, np.ndarray],
    *,
    ax: Axes | None = None,
    title: str | None = None,
    **style: Any,
) -> Axes:
    """φ(ζ) curves on one Axes, φ across and ζ up, one line per entry of ``curves``."""
    ax = _axes(ax)
    for name, phi in curves.items():
        ax.plot(phi, zeta, label=name, **style)
    ax.set_xlabel(PHI_LABEL)
    ax.set_ylabel(ZETA_LABEL)
    ax.set_xlim(-0.02, 1.02)
    ax.set_ylim(0.0, 1.0)
    if title:
        ax.set_title(title)
    ax.legend()
    return ax


def new_figure(nrows: int = 1, ncols: int = 1, **kwargs: Any) -> tuple[Figure, Any]:
    """A figure with a grid of Axes, constrained layout."""
    import matplotlib.pyplot as plt

    kwargs.setdefault("layout", "constrained")
    return plt.subplots(nrows, ncols, **kwargs)
