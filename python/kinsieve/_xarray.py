"""What every ``to_xarray()`` shares: the spec in the attributes, and xarray imported late.

A result's dataset holds the spec that reproduces it as JSON text in ``attrs["spec"]`` (and
its class name in ``attrs["spec_kind"]``), so a dataset written with ``to_netcdf`` and read
back still says how to make it again: :func:`spec_from_attrs`. Text attributes are what
NetCDF and Zarr keep exactly; nested lists, None and booleans are not.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any, TypeVar

if TYPE_CHECKING:
    import xarray

SpecT = TypeVar("SpecT")


def xarray_module(needed_by: str = "to_xarray()") -> Any:
    """The xarray module (a dependency of kinsieve; imported only when a result is converted
    or a sweep assembled, since importing it costs more than importing kinsieve). Where it is
    missing, a ModuleNotFoundError names ``needed_by`` and says what to install."""
    try:
        import xarray
    except ImportError as err:
        raise ModuleNotFoundError(
            f"{needed_by} returns an xarray.Dataset and needs xarray, a dependency of "
            "kinsieve missing here: pip install xarray",
            name=err.name,
        ) from None
    return xarray


def spec_attrs(spec: Any, **extra: str | int | float) -> dict[str, str | int | float]:
    """Dataset attributes that carry ``spec`` (and the package version) exactly."""
    from ._core import __version__

    attrs: dict[str, str | int | float] = {
        "spec_kind": type(spec).__name__,
        "spec": json.dumps(spec.to_dict(), sort_keys=True),
        "kinsieve_version": __version__,
    }
    attrs.update(extra)
    return attrs


def spec_from_attrs(kind: type[SpecT], dataset: xarray.Dataset | xarray.DataArray) -> SpecT:
    """The ``kind`` spec a dataset's attributes carry (a ValueError if they carry none, or
    another engine's)."""
    held = dataset.attrs.get("spec_kind")
    if held != kind.__name__ or "spec" not in dataset.attrs:
        raise ValueError(
            f"the dataset carries no {kind.__name__} (its spec_kind attribute is {held!r})"
        )
    return kind.from_dict(json.loads(dataset.attrs["spec"]))  # type: ignore[attr-defined, no-any-return]
