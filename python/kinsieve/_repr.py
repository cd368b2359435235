"""Short printed summaries of result objects: key parameters and array shapes, not arrays."""

from __future__ import annotations

from html import escape
from typing import Any

import numpy as np


def _value(value: Any) -> str:
    if isinstance(value, np.ndarray):
        return f"<{value.dtype} array {value.shape}>"
    if isinstance(value, float | np.floating):
        return f"{float(value):.6g}"
    if isinstance(value, tuple) and all(isinstance(v, str) for v in value):
        return f"<{len(value)} notes>" if value else "()"
    return repr(value)


def _span(times: np.ndarray) -> str:
    """``0 … 1.5 (11 times)`` for a time axis."""
    if times.size == 0:
        return "(no times)"
    return f"{float(times[0]):.4g} … {float(times[-1]):.4g} ({times.size} times)"


def summary(obj: Any, names: tuple[str, ...], *, times: str | None = "tau") -> str:
    """``Class(name=value, ...)`` for the attributes ``names`` of ``obj``: scalars as they are,
    arrays as dtype and shape, the time axis ``times`` (if any) as its span."""
    parts = [f"{name}={_value(getattr(obj, name))}" for name in names]
    if times is not None:
        parts.append(f"{times}={_span(np.asarray(getattr(obj, times)))}")
    return f"{type(obj).__name__}({', '.join(parts)})"


def html_summary(obj: Any, names: tuple[str, ...], *, times: str | None = "tau") -> str:
    """The notebook form of :func:`summary`: the class name over a two-column table of the
    same attributes (``_repr_html_`` of every result)."""
    rows = [(name, _value(getattr(obj, name))) for name in names]
    if times is not None:
        rows.append((times, _span(np.asarray(getattr(obj, times)))))
    cells = "".join(
        f"<tr><th style='text-align:left'>{escape(name)}</th>"
        f"<td style='text-align:left'><code>{escape(text)}</code></td></tr>"
        for name, text in rows
    )
    return f"<div><strong>{escape(type(obj).__name__)}</strong><table>{cells}</table></div>"
