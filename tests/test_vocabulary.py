"""One vocabulary: ``species`` names the species axis. As an argument or a field it selects
one species along that axis (by label or by index, as ``sel``/``isel`` do on the ``species``
dimension of the ``to_xarray()`` datasets); every count of species is ``n_species``. Stored
specs, checkpoints and sweep stores written when the count was called ``species`` still
load."""

from __future__ import annotations

import dataclasses
import inspect
import json
import types

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import continuum, exact, gates, plotting, profiles, velocity

TERNARY = (0.2, 0.3, 0.5)
PUBLIC_MODULES = (ks, continuum, gates, exact, velocity, profiles, plotting, ks.compare)


def _public_objects():
    """Every public class and function the package's public modules export, with a name."""
    seen = set()
    for module in PUBLIC_MODULES:
        names = getattr(module, "__all__", None) or [n for n in dir(module) if n[0] != "_"]
        for name in names:
            value = getattr(module, name)
            if isinstance(value, types.ModuleType) or id(value) in seen:
                continue
            if inspect.isclass(value) or inspect.isfunction(value):
                seen.add(id(value))
                yield f"{module.__name__}.{name}", value


def _callables(name, value):
    """``value`` itself (a function) or the public methods of a class, its constructor too."""
    if inspect.isfunction(value):
        yield name, value
        return
    for attr, member in inspect.getmembers(value):
        public = attr == "__init__" or attr[0] != "_"
        if public and (inspect.isfunction(member) or inspect.ismethod(member)):
            yield f"{name}.{attr}", member


def _species_parameters():
    for name, value in _public_objects():
        for where, function in _callables(name, value):
            try:
                parameters = inspect.signature(function).parameters
            except (TypeError, ValueError):
                continue
            if "species" in parameters:
                yield where, parameters["species"]


def test_the_public_api_was_walked():
    walked = {id(value) for _, value in _public_objects()}
    for value in (
        ks.RunSpec, ks.InitLattice, ks.GateSpec, ks.GateResult, ks.Automaton, ks.gate_times,
        continuum.SolveSpec, continuum.Solution, continuum.default_scheme,
    ):  # fmt: skip
        assert id(value) in walked, value
    selectors = {where for where, _ in _species_parameters()}
    assert {"kinsieve.continuum.Solution.plot", "kinsieve.Automaton.watch_gates"} <= selectors


def test_a_species_argument_selects_one_species_and_never_counts():
    for where, parameter in _species_parameters():
        annotation = str(parameter.annotation)
        assert "str" in annotation, f"{where}: species is {annotation}, a count (n_species)?"


def test_no_public_class_has_a_count_named_species():
    for name, value in _public_objects():
        if not inspect.isclass(value):
            continue
        member = inspect.getattr_static(value, "species", None)
        assert not isinstance(member, property), f"{name}.species is a property (a count?)"
        if dataclasses.is_dataclass(value):
            for f in dataclasses.fields(value):
                if f.name == "species":
                    assert "str" in str(f.type), f"{name}.species is {f.type}"


def test_counts_are_n_species():
    binary, mixture = ks.RunSpec(8, 16), ks.RunSpec(8, 16, fractions=TERNARY)
    assert (binary.n_species, mixture.n_species) == (2, 3)
    assert continuum.SolveSpec().n_species == 2
    assert continuum.SolveSpec(fractions=(0.25, 0.25, 0.5)).n_species == 3
    sol = continuum.solve(fractions=TERNARY, cells=20, tau=0.1)
    assert sol.n_species == 3 == len(sol.species_labels)
    assert continuum.solve(cells=20, tau=0.1).species_labels == ("small", "large")
    for owner in (ks.RunSpec, continuum.SolveSpec, continuum.Solution, ks.InitLattice):
        assert not hasattr(owner, "species")
    assert "species" not in inspect.signature(continuum.default_scheme).parameters
    assert continuum.default_scheme(n_species=3) == continuum.default_scheme(3) == "muscl"
    assert "n_species" in inspect.signature(ks.InitLattice.from_array).parameters
    assert [f.name for f in dataclasses.fields(ks.InitLattice)][-1] == "n_species"


def _mixture_lattice(height=8, columns=16):
    return (np.arange(height * columns, dtype=np.uint8) % 3).reshape(height, columns)


def test_init_lattice_counts_its_species_as_n_species():
    sites = _mixture_lattice()
    lattice = ks.InitLattice.from_array(sites, 8, 16, n_species=3)
    assert lattice.n_species == 3
    assert repr(lattice) == "InitLattice(height=8, columns=16, n_species=3)"
    np.testing.assert_array_equal(lattice.array(), sites)
    assert ks.InitLattice.from_array(sites % 2, 8, 16).n_species is None
    spec = ks.RunSpec(8, 16, fractions=TERNARY, init=sites)
    assert spec.init == lattice
    assert spec.to_dict()["init"]["n_species"] == 3
    assert "species" not in spec.to_dict()["init"]
    assert "n_species" not in ks.RunSpec(8, 16, init=sites % 2).to_dict()["init"]


def _old_dict(spec: ks.RunSpec) -> dict:
    """``spec.to_dict()`` as written when a stored lattice's count was called ``species``."""
    data = spec.to_dict()
    init = data["init"]
    init["species"] = init.pop("n_species")
    return data


def test_stored_specs_naming_the_count_species_still_load():
    spec = ks.RunSpec(8, 16, fractions=TERNARY, init=_mixture_lattice(), seed=3)
    old = json.loads(json.dumps(_old_dict(spec)))
    assert "n_species" not in old["init"]
    assert old["init"]["species"] == 3
    assert ks.RunSpec.from_dict(old) == spec
    assert ks.RunSpec.from_dict(old).to_dict() == spec.to_dict()
    both = spec.to_dict()
    both["init"]["species"] = 3
    with pytest.raises(ValueError, match="both n_species and species"):
        ks.RunSpec.from_dict(both)


def test_checkpoints_naming_the_count_species_still_resume_bit_for_bit():
    spec = ks.RunSpec(12, 100, fractions=TERNARY, init=_mixture_lattice(12, 100), seed=1)
    straight = ks.Automaton(spec)
    whole = straight.advance(60, record_every=10)
    first = ks.Automaton(spec)
    head = first.advance(20, record_every=10)
    old = first._core.to_bytes(json.dumps(_old_dict(spec)))
    loaded = ks.Automaton.from_bytes(old)
    assert loaded.spec == spec
    tail = loaded.advance(40, record_every=10)
    np.testing.assert_array_equal(np.concatenate([head.fractions, tail.fractions]), whole.fractions)
    np.testing.assert_array_equal(loaded.lattice, straight.lattice)


def test_sweep_stores_naming_the_count_species_still_resume(tmp_path):
    pytest.importorskip("xarray")
    zarr = pytest.importorskip("zarr")
    base = ks.RunSpec(8, 16, fractions=TERNARY, init=_mixture_lattice(), steps=20)
    store = tmp_path / "sweep.zarr"
    first = ks.sweep({"k": [0.5, 1.0]}, base=base, seed=4, store=store)
    group = zarr.open_group(store, mode="r+")
    description = dict(group.attrs["kinsieve_sweep"])
    description["base"] = _old_dict(base)
    group.attrs["kinsieve_sweep"] = description
    assert zarr.open_group(store, mode="r").attrs["kinsieve_sweep"]["base"]["init"]["species"] == 3
    again = ks.sweep({"k": [0.5, 1.0]}, base=base, seed=4, store=store)
    np.testing.assert_array_equal(again.phi.values, first.phi.values)
    np.testing.assert_array_equal(ks.open_sweep(store).phi.values, first.phi.values)


def test_solution_plot_selects_a_species_by_label_or_index():
    plt = pytest.importorskip("matplotlib.pyplot")
    binary = continuum.solve(cells=20, tau=(0.1, 0.2))
    mixture = continuum.solve(fractions=TERNARY, cells=20, tau=(0.1, 0.2))
    figure, axes = plt.subplots()
    try:
        assert binary.plot(axes, species="large") is axes
        assert "species 1 (large)" in axes.get_title()
        by_index = axes.collections[-1].get_array()
        assert binary.plot(axes, species=1) is axes
        np.testing.assert_array_equal(axes.collections[-1].get_array(), by_index)
        assert binary.plot(axes, species="small") is axes
        assert "species" not in axes.get_title()
        assert mixture.plot(axes, species="x2") is axes
        assert "species 2 (x2)" in axes.get_title()
        with pytest.raises(ValueError, match="species"):
            binary.plot(axes, species="x1")
        with pytest.raises(ValueError, match="species"):
            mixture.plot(axes, species=3)
        selected = binary.to_xarray().concentration.sel(species=1)
        np.testing.assert_array_equal(selected.values, binary.concentrations[1])
    finally:
        plt.close(figure)


@pytest.mark.parametrize("species", gates.SPECIES)
def test_gate_times_select_a_species_by_label(species):
    g = ks.gate_times([0.3, 0.5], species=species, height=20, columns=128, seed=1)
    assert g.species == species == g.spec.species
    with pytest.raises(ValueError, match="species"):
        ks.gate_times([0.3], species="medium", height=20, columns=128, seed=1)
