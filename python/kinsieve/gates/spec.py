"""The :class:`GateSpec`: every input of a gate study, in one frozen, hashable value.

A spec reproduces its study: a callable profile is sampled into numbers when the spec is made
(see :class:`GateSpec`), and a result's spec (``gate.spec``) has its seed filled in, so
``kinsieve.gate_times(gate.spec) == gate``. ``to_dict``/``from_dict`` turn a spec into JSON-able
data and back exactly.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _core, _spec, _validate
from .._seeds import derived_seed
from ..automaton import steps_for_length
from ..continuum import CLOSURES, SCHEMES, default_scheme
from ..profiles import DEFAULT_K, PROFILE_NAMES, bond_probabilities, frequencies

SPECIES = ("large", "small")
METHODS = ("automaton", "continuum")
#: Default cap on a gate run, in units of t_c = 2N/k (the seed's longest run is 3 t_c).
GATE_RUN_LENGTH = 40.0
#: Coarsest and finest grids of the converged continuum gate times (each doubles the last, so
#: the interfaces of every grid are interfaces of the finest).
FIRST_CELLS = 400
MAX_CELLS = 12_800


@dataclass(frozen=True)
class GateSpec:
    """Every input of a gate study (see :func:`kinsieve.gate_times` for their meaning).

    Validated and normalised when made (``dataclasses.replace`` validates too): ``gates``
    becomes a tuple of floats, an array ``profile`` a tuple of floats, and a callable
    ``profile`` is sampled for the spec's ``method``: into the ``height - 1`` bond
    probabilities of the automaton (as :class:`kinsieve.RunSpec` does), or into f = k g(ζ) on
    the ``cells - 1`` interior interfaces ζ = j / cells of the continuum grid (with
    ``cells=None``, of the finest grid of the converged study, :data:`MAX_CELLS` cells, of
    which every coarser grid uses its own interfaces).

    Attributes
    ----------
    gates : tuple of float
        Gate heights d in [0, 1], at least one.
    species : str
        ``"large"`` (rising from a bottom layer) or ``"small"`` (sinking from a top layer).
    profile : str or tuple of float
        A profile name, or the bond probabilities (automaton) / interface values of f
        (continuum).
    k : float
        Frequency scale in [0, 1]; τ = k t / (2 height).
    height : int
        N, the rows of the automaton modelled (the continuum uses it to express τ in steps,
        and ``finite_height`` to model that automaton).
    columns : int
        Columns of the automaton.
    contaminant : float
        Layer thickness as a fraction of the column, in (0, 1).
    passed : float
        Fraction of the contaminant that must be past a gate, in (0, 1].
    steps : int or None
        Largest number of steps to run; None is 40 t_c (:data:`GATE_RUN_LENGTH`).
    seed : int or None
        Automaton seed of replica 0; None draws one when the study runs (``gate.spec``
        records it).
    seed_compat : bool
        The seed script's rule (automaton).
    method : str
        ``"automaton"`` or ``"continuum"``.
    closure : str
        Continuum flux closure.
    scheme : str or None
        Continuum scheme; None is the continuum's own default
        (:func:`kinsieve.continuum.default_scheme`), as for :func:`kinsieve.continuum.solve`.
    cells : int or None
        Continuum cells; None converges the grid to ``rtol``.
    rtol : float
        Relative accuracy of converged continuum gate times, in (0, 1).
    finite_height : bool
        Continuum with ``closure="automaton"``: model the automaton of ``height`` rows.
    replicas : int
        Independent automaton replicas (at least 1; the continuum is deterministic and takes
        1 only). Replica 0 is seeded with ``seed`` itself, replica r ≥ 1 with the 64-bit word
        of ``numpy.random.SeedSequence(seed).spawn(replicas)[r]`` (:func:`replica_seeds`), so
        ``replicas=1`` is the single run of ``seed`` and more replicas add to the first ones.
    """

    gates: tuple[float, ...]
    species: str = "large"
    profile: str | tuple[float, ...] = "simple"
    k: float = DEFAULT_K
    height: int = 100
    columns: int = 10000
    contaminant: float = 0.1
    passed: float = 0.9
    steps: int | None = None
    seed: int | None = None
    seed_compat: bool = False
    method: str = "automaton"
    closure: str = "mean_field"
    cells: int | None = None
    scheme: str | None = None
    rtol: float = 5e-4
    finite_height: bool = False
    replicas: int = 1

    def __post_init__(self) -> None:
        height = _validate.size("height", self.height)
        columns = _validate.size("columns", self.columns)
        _core.check_shape(height, columns)
        method = _validate.choice("method", self.method, METHODS)
        k = _validate.fraction("k", self.k)
        seed_compat = _validate.flag("seed_compat", self.seed_compat)
        cells = None if self.cells is None else _validate.integer("cells", self.cells, minimum=2)
        finite_height = _validate.flag("finite_height", self.finite_height)
        if finite_height and callable(self.profile):
            raise ValueError(
                "finite_height=True takes a profile name (the finite-depth model evaluates "
                "the profile on grids of its own, which numbers sampled once cannot serve); "
                "got a callable"
            )
        normal = {
            "gates": gate_heights(self.gates),
            "species": _validate.choice("species", self.species, SPECIES),
            "profile": _profile(self.profile, method, k, height, seed_compat, cells),
            "k": k,
            "height": height,
            "columns": columns,
            "contaminant": _validate.fraction(
                "contaminant", self.contaminant, open_low=True, open_high=True
            ),
            "passed": _validate.fraction("passed", self.passed, open_low=True),
            "steps": None if self.steps is None else _validate.steps(self.steps),
            "seed": None if self.seed is None else _validate.seed(self.seed),
            "seed_compat": seed_compat,
            "method": method,
            "closure": _validate.choice("closure", self.closure, CLOSURES),
            "cells": cells,
            "scheme": None
            if self.scheme is None
            else _validate.choice("scheme", self.scheme, SCHEMES),
            "rtol": _validate.fraction("rtol", self.rtol, open_low=True, open_high=True),
            "finite_height": finite_height,
            "replicas": _validate.integer("replicas", self.replicas, minimum=1),
        }
        for name, value in normal.items():
            object.__setattr__(self, name, value)
        self._check_method_options()
        self.steps_limit()  # a default run too long for k is refused now, not when it runs

    def _check_method_options(self) -> None:
        """Refuse the options the method cannot honour, saying what to change."""
        if self.finite_height and (self.method != "continuum" or self.closure != "automaton"):
            raise ValueError(
                'finite_height=True needs method="continuum" and closure="automaton" (the '
                "finite-depth model corrects the automaton's own current; the automaton itself "
                f'has {self.height} rows already); got method="{self.method}", '
                f'closure="{self.closure}"'
            )
        if self.method == "continuum" and self.replicas != 1:
            raise ValueError(
                f"the continuum is deterministic and has no replicas: pass replicas=1 with "
                f'method="continuum" (got replicas={self.replicas})'
            )
        if self.method == "continuum" and self.k == 0.0:
            raise ValueError("the continuum needs k > 0 (τ = k t / 2N sets its time)")

    def chosen_scheme(self) -> str:
        """``scheme``, or the continuum's default scheme of a binary column."""
        return default_scheme() if self.scheme is None else self.scheme

    def steps_limit(self) -> int:
        """Largest number of steps of the study: ``steps``, or 40 t_c = 80 height / k."""
        if self.steps is not None:
            return self.steps
        return steps_for_length(GATE_RUN_LENGTH, self.k, self.height)

    def profile_argument(self) -> str | np.ndarray:
        """The profile as the drivers take it: the name, or its values as an array."""
        if isinstance(self.profile, str):
            return self.profile
        return np.array(self.profile, dtype=np.float64)

    def gates_array(self) -> np.ndarray:
        """The gate heights, ``(n,)`` float64."""
        return np.array(self.gates, dtype=np.float64)

    def replica_seeds(self) -> tuple[int, ...]:
        """The seed of each replica (see :func:`replica_seeds`); needs ``seed`` filled in."""
        if self.seed is None:
            raise ValueError("replica seeds need a seed: fill it in first (concrete())")
        return replica_seeds(self.seed, self.replicas)

    def concrete(self) -> GateSpec:
        """This spec with the automaton's seed drawn (if None); the continuum needs none."""
        if self.method != "automaton" or self.seed is not None:
            return self
        return dataclasses.replace(self, seed=_validate.seed(None))

    def to_dict(self) -> dict[str, Any]:
        """The spec as JSON-able data (:meth:`from_dict` is its exact inverse)."""
        return _spec.to_dict(self)

    @classmethod
    def from_dict(cls, data: object) -> GateSpec:
        """The spec :meth:`to_dict` gave ``data``; unknown or missing keys are a ValueError."""
        return _spec.from_dict(cls, data)


def replica_seeds(seed: int, replicas: int) -> tuple[int, ...]:
    """Seeds of ``replicas`` independent replicas of a study seeded ``seed``.

    Replica 0 takes ``seed`` itself (so one replica is the single run of ``seed``, bit for
    bit); replica r ≥ 1 takes the first 64-bit word of the state of
    ``numpy.random.SeedSequence(seed).spawn(replicas)[r]``. A spawned child depends only on
    ``seed`` and its index r, so a study of more replicas repeats the replicas of a smaller one
    and adds new ones.
    """
    return (seed, *(derived_seed(seed, r) for r in range(1, replicas)))


def gate_heights(gates: object) -> tuple[float, ...]:
    """Gate heights as a tuple of floats: a number or a non-empty 1-D sequence in [0, 1]."""
    array = _validate.finite_array("gates", np.atleast_1d(np.asarray(gates)))
    if array.ndim != 1 or array.size == 0:
        raise ValueError(f"gates must be a number or a non-empty 1-D sequence, got {array.shape}")
    bad = np.flatnonzero((array < 0.0) | (array > 1.0))
    if bad.size:
        raise ValueError(f"gate heights must lie in [0, 1]; gates[{bad[0]}] = {array[bad[0]]:g}")
    return tuple(array.astype(np.float64).tolist())


def _profile(
    profile: object, method: str, k: float, height: int, seed_compat: bool, cells: int | None
) -> str | tuple[float, ...]:
    """A name (checked), or numbers: an array as floats, a callable sampled for ``method``."""
    if isinstance(profile, str):
        return _validate.choice("profile", profile, PROFILE_NAMES)
    if callable(profile):
        if method == "automaton":
            return tuple(bond_probabilities(profile, k, height, seed_compat).tolist())
        return tuple(_interface_values(profile, k, MAX_CELLS if cells is None else cells))
    if method == "automaton":
        bond_probabilities(profile, k, height, seed_compat)  # type: ignore[arg-type]  # checks it
        return tuple(_validate.finite_array("profile", profile, ndim=1).tolist())
    values = _validate.finite_array("profile", profile, ndim=1)
    grid = MAX_CELLS if cells is None else cells
    if values.size != grid - 1:
        which = f"the converged study's finest grid of {MAX_CELLS}" if cells is None else "the"
        raise ValueError(
            f"a continuum profile array gives f on each interior interface of {which} "
            f"{grid} cells: {grid - 1} values, got {values.size} (pass cells={values.size + 1} "
            "to use them on their own grid)"
        )
    return tuple(values.tolist())


def _interface_values(profile: Any, k: float, cells: int) -> list[float]:
    """f = k g(ζ) on the interior interfaces ζ = j / cells, j = 1 .. cells - 1: the heights and
    the product the continuum evaluates a callable at, so the numbers give its result."""
    zeta = np.arange(1, cells, dtype=np.float64) / cells
    return list(frequencies(profile, k, zeta, per="interior interface", count="cells - 1").tolist())


def interface_subset(profile: tuple[float, ...], cells: int) -> np.ndarray:
    """The interface values of a ``cells``-cell grid out of those of the :data:`MAX_CELLS`
    grid (``cells`` divides it: interface j of ``cells`` is interface j · MAX_CELLS / cells)."""
    stride = MAX_CELLS // cells
    return np.array(profile[stride - 1 :: stride], dtype=np.float64)
