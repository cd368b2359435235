"""Figure layout shared by the scene renderers: grids, colour bars, panel labels."""

from __future__ import annotations

from typing import Any

from .. import plotting


def add_colorbar(
    figure: Any,
    axes: Any,
    *,
    label: str = plotting.PHI_LABEL,
    norm: Any = None,
    cmap: str = plotting.CMAP,
) -> None:
    """One labelled colour bar for several panels drawn on the same scale (``norm``, ``cmap``;
    φ's fixed [0, 1] scale by default)."""
    from matplotlib.cm import ScalarMappable

    mappable = ScalarMappable(norm or plotting.phi_norm(), cmap=cmap)
    figure.colorbar(mappable, ax=axes, label=label, shrink=0.9)


def panel_label(profile: str, phi0: float) -> str:
    """A panel title: the profile and φ0."""
    return f"{profile}, φ0 = {phi0:.0%}"


def figure_grid(ncols: int, nrows: int, *, wide: list[float] | None = None, height: float = 3.6):
    """An empty figure sized for ``nrows × ncols`` panels (``wide``: relative column widths)."""
    import matplotlib.pyplot as plt

    width = sum(wide) * 3.8 if wide else ncols * 3.8
    return plt.figure(figsize=(max(width, 6.0) + 1.0, height * nrows + 0.6), layout="constrained")


def unique(items: list[str]) -> list[str]:
    """The items in first-seen order, each once."""
    seen: dict[str, None] = {}
    for item in items:
        seen.setdefault(item, None)
    return list(seen)
