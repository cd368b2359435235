"""The summary figure of a sweep: one curve per grid point, the mean over replicas."""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import xarray
    from matplotlib.axes import Axes

#: Most curves that get a legend entry each; beyond that the legend would hide the plot.
MAX_LEGEND = 12


def summary(ds: xarray.Dataset, ax: Axes | None = None) -> Axes:
    """``observe="phi"``: each grid point's final φ(ζ); ``observe="gates"``: its gate times
    τ(d). Replicas are averaged; returns the Axes (accepts ``ax=``)."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4), layout="constrained")
    keys = list(ds.attrs["grid_keys"])
    points = list(itertools.product(*(range(ds.sizes[k]) for k in keys)))
    for index in points:
        where = dict(zip(keys, index, strict=True))
        label = ", ".join(f"{k} = {ds[k].values[i]}" for k, i in where.items()) or "base"
        x, y = _curve(ds, where)
        ax.plot(x, y, marker="o" if ds.attrs["observe"] == "gates" else None, label=label)
    if ds.attrs["observe"] == "gates":
        ax.set(xlabel="gate height d", ylabel="gate time τ", title="Gate times (replica mean)")
    else:
        ax.set(xlabel="φ (final record)", ylabel="ζ", title="Final profiles (replica mean)")
    if 1 < len(points) <= MAX_LEGEND:
        ax.legend(fontsize="small")
    return ax


def _curve(ds: xarray.Dataset, where: dict[str, int]) -> tuple[Any, Any]:
    """The curve of one grid point: (d, τ) for gates, (φ, ζ) at its last record for φ."""
    point = ds.isel(where)
    if ds.attrs["observe"] == "gates":
        return point["gate"].values, point["tau"].mean("replica").values
    phi = point["phi"].mean("replica").values
    recorded = np.flatnonzero(np.isfinite(phi).any(axis=1))
    final = phi[recorded[-1]]
    return final, np.broadcast_to(point["zeta"].values, final.shape)
