"""Two runs creating one sweep store at once: the one that renames its store into place second
is told that another run is creating it, and leaves no half-built folder behind."""

from __future__ import annotations

import pytest

import kinsieve as ks
from kinsieve.sweeps import store as store_module

pytest.importorskip("zarr")

BASE = ks.RunSpec(height=8, columns=64, steps=20, record_every=10)


def test_second_run_creating_a_store_is_told_another_run_is_creating_it(tmp_path, monkeypatch):
    path = tmp_path / "sweep.zarr"
    first = ks.sweep({"phi0": [0.3]}, base=BASE, seed=1, store=path)
    # The second run looked before the first one's store was in place, so it builds its own
    # and then finds the first one's where it renames it.
    monkeypatch.setattr(store_module, "_exists", lambda folder: False)
    with pytest.raises(ValueError, match=r"is being created by another run at the same time"):
        ks.sweep({"phi0": [0.3]}, base=BASE, seed=1, store=path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.zarr"]
    monkeypatch.undo()
    again = ks.sweep({"phi0": [0.3]}, base=BASE, seed=1, store=path)
    assert again.identical(first)
