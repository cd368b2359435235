"""The summary figure of a sweep: one curve per grid point, the mean over replicas with its
standard error."""

from __future__ import annotations

import itertools
import json
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import plotting

if TYPE_CHECKING:
    import xarray
    from matplotlib.axes import Axes

#: Most curves that get a legend entry each; beyond that the legend would hide the plot.
MAX_LEGEND = 12
#: Line widths of the first and the last curve: each curve is drawn thinner than the one
#: before, so a curve that coincides with an earlier one shows as a core inside it.
_WIDEST, _THINNEST = 3.2, 1.0


def summary(ds: xarray.Dataset, ax: Axes | None = None) -> Axes:
    """``observe="phi"``: each grid point's final φ(ζ); ``observe="gates"``: its gate times
    τ(d). Each curve is the mean over replicas, in its own colour, with a band of ± one
    standard error of that mean where there are several replicas; the title names the
    profile and N (the base's, or "by point" where they are grid keys). Returns the Axes
    (accepts ``ax=``)."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4), layout="constrained")
    keys = list(ds.attrs["grid_keys"])
    points = list(itertools.product(*(range(ds.sizes[k]) for k in keys)))
    colours = plotting.curve_colours(len(points))
    widths = np.linspace(_WIDEST, _THINNEST, len(points)) if len(points) > 1 else [1.5]
    gates = ds.attrs["observe"] == "gates"
    for index, colour, width in zip(points, colours, widths, strict=True):
        where = dict(zip(keys, index, strict=True))
        label = ", ".join(f"{k} = {ds[k].values[i]}" for k, i in where.items()) or "base"
        x, y, se = _curve(ds, where)
        ax.plot(x, y, marker="o" if gates else None, color=colour, lw=width, label=label)
        if se is not None:
            band = ax.fill_between if gates else ax.fill_betweenx
            low, high = (y - se, y + se) if gates else (x - se, x + se)
            band(x if gates else y, low, high, color=colour, alpha=0.2, lw=0)
    what = "Gate times τ(d)" if gates else "Final profiles"
    ax.set_title(f"{what}, {_base_words(ds, keys)}\n{_averaging(ds)}")
    if gates:
        ax.set(xlabel="gate height d", ylabel="gate time τ")
    else:
        ax.set(xlabel="φ (final record)", ylabel="ζ")
    if 1 < len(points) <= MAX_LEGEND:
        plotting.legend_outside(ax)
    return ax


def _base_words(ds: xarray.Dataset, keys: list[str]) -> str:
    """The profile and N of the sweep: the base spec's, or "by point" for grid keys."""
    base = json.loads(ds.attrs["base"])
    profile = base.get("profile")
    shown_profile = profile if isinstance(profile, str) else "given profile"
    words = {
        "profile": "profile by point" if "profile" in keys else shown_profile,
        "height": "N by point" if "height" in keys else f"N = {base.get('height')}",
    }
    return ", ".join(words.values())


def _averaging(ds: xarray.Dataset) -> str:
    replicas = int(ds.sizes.get("replica", 1))
    if replicas < 2:
        return "one replica"
    return f"mean of {replicas} replicas, band ± one standard error"


def _curve(ds: xarray.Dataset, where: dict[str, int]) -> tuple[Any, Any, Any]:
    """The curve of one grid point: (d, τ) for gates, (φ, ζ) at its last record for φ, with
    the standard error of the mean over replicas (None with one replica)."""
    point = ds.isel(where)
    replicas = int(ds.sizes.get("replica", 1))
    if ds.attrs["observe"] == "gates":
        tau = point["tau"]
        se = tau.std("replica", ddof=1).values / math.sqrt(replicas) if replicas > 1 else None
        return point["gate"].values, tau.mean("replica").values, se
    phi = point["phi"]
    mean = phi.mean("replica").values
    recorded = np.flatnonzero(np.isfinite(mean).any(axis=1))
    last = recorded[-1]
    final = mean[last]
    se = None
    if replicas > 1:
        se = phi.std("replica", ddof=1).values[last] / math.sqrt(replicas)
    return final, np.broadcast_to(point["zeta"].values, final.shape), se
