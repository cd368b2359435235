"""Every figure of kinsieve. Functions take ``ax=None`` and return what they drew on."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: Colour map of concentration plots (perceptually uniform).
CMAP = "viridis"
PHI_LABEL = "φ (fraction of small particles)"
TAU_LABEL = "τ = k t / 2N"
ZETA_LABEL = "ζ (height)"


def _axes(ax: Axes | None) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    return ax


def phi_contour(
    tau: np.ndarray,
    zeta: np.ndarray,
    phi: np.ndarray,
    *,
    ax: Axes | None = None,
    title: str | None = None,
    cmap: str = CMAP,
    levels: int = 21,
    colorbar: bool = True,
    vmin: float = 0.0,
    vmax: float = 1.0,
    label: str = PHI_LABEL,
) -> Axes:
    """Filled contour of φ over (τ, ζ), thesis style: τ across, ζ up.

    Parameters
    ----------
    tau : (n,) array
    zeta : (m,) array
    phi : (n, m) array
        φ at each τ (rows) and height (columns).
    ax
        Axes to draw on; a new figure when None.
    title, cmap, levels, colorbar, vmin, vmax, label
        Presentation.

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _axes(ax)
    phi = np.asarray(phi, dtype=float)
    if phi.shape != (len(tau), len(zeta)):
        raise ValueError(f"phi must have shape (len(tau), len(zeta)), got {phi.shape}")
    if len(tau) < 2:
        raise ValueError("a contour needs at least two times (record_every too large?)")
    bounds = np.linspace(vmin, vmax, levels)
    filled = ax.contourf(tau, zeta, phi.T, levels=bounds, cmap=cmap, extend="both")
    ax.set_xlabel(TAU_LABEL)
    ax.set_ylabel(ZETA_LABEL)
    ax.set_ylim(0.0, 1.0)
    if title:
        ax.set_title(title)
    if colorbar:
        ax.figure.colorbar(filled, ax=ax, label=label)
    return ax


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


def phi_surface(
    tau: np.ndarray,
    zeta: np.ndarray,
    phi: np.ndarray,
    *,
    ax: Any = None,
    title: str | None = None,
    cmap: str = CMAP,
) -> Any:
    """3-D surface of φ over (τ, ζ) (thesis Fig. 4.10, bottom). ``ax`` must be a 3-D Axes."""
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.figure(figsize=(6, 5)).add_subplot(projection="3d")
    t, z = np.meshgrid(tau, zeta, indexing="ij")
    ax.plot_surface(t, z, np.asarray(phi), cmap=cmap, vmin=0.0, vmax=1.0, linewidth=0)
    ax.set_xlabel(TAU_LABEL)
    ax.set_ylabel(ZETA_LABEL)
    ax.set_zlabel("φ")
    ax.set_zlim(0.0, 1.0)
    if title:
        ax.set_title(title)
    return ax


def new_figure(nrows: int = 1, ncols: int = 1, **kwargs: Any) -> tuple[Figure, Any]:
    """A figure with a grid of Axes, constrained layout."""
    import matplotlib.pyplot as plt

    kwargs.setdefault("layout", "constrained")
    return plt.subplots(nrows, ncols, **kwargs)
