"""The stateful continuum :class:`Solver` and the reading of its checkpoints."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core, _io, _validate
from .._arrays import readonly
from .._calling import spec_of
from .._repr import summary
from ..errors import CheckpointError
from ..profiles import describe
from .grid import _initial, _interface_frequencies, _output_times, _velocity_grid
from .results import Solution
from .spec import CLOSURES, SCHEMES, SampledVelocity, SolveSpec

__all__ = ["CLOSURES", "SCHEMES", "Solver"]


class Solver:
    """A continuum solver that keeps its state: advance it, read it, save it, go on later.

    ``Solver(spec)``, ``Solver(spec, field=value)``, ``Solver(phi0, profile, ...)`` and
    ``Solver(field=value, ...)`` take a :class:`SolveSpec` or its fields, as :func:`solve`
    does (one field order: ``phi0, profile, k, cells, scheme, closure, velocity, init, cfl,
    height, fractions, sieve, remix, tau``). The solver starts at τ = 0 and goes where it is
    told, so it ignores ``tau``; it holds a binary column, so ``fractions`` and ``sieve``
    are a TypeError (mixtures: :func:`solve`), and so is ``height`` without ``remix`` (the
    finite-depth model is a mean over the whole history, not a state to continue from).
    The default scheme is :func:`~kinsieve.continuum.default_scheme`'s, as in :func:`solve`.
    Advancing in any pieces gives the φ of one straight :func:`solve` at the same output
    times, bit for bit, and so does saving, loading and going on; :func:`solve` is this
    solver recording every output, and ``solve(Solver(spec).record(tau).spec)`` is that
    record (see :meth:`record`).

    Parameters
    ----------
    *args, **fields
        A :class:`SolveSpec`, or its fields (as in :func:`solve`); ``remix`` and ``height``
        are the remixing q and the rows N that set its diffusion (no velocity): D = q/(kN)
        in mean field, the remixing rule's own with its exact current for
        ``closure="automaton"`` (whose checkpoint :meth:`save` cannot write yet). From a
        balanced start :func:`solve` then also averages the shocks over their wandering
        (:mod:`kinsieve.continuum.finite_depth.remixing`), a mean over the history that this
        solver does not hold: it continues :func:`solve` bit for bit from an array start.

    Attributes
    ----------
    spec : SolveSpec
        The spec the solver was made from (its ``tau`` ignored).

    Examples
    --------
    >>> s = Solver(phi0=0.5, profile="bagnold", cells=200)
    >>> s.advance_to(0.5)
    >>> s.tau, s.phi.shape
    (0.5, (200,))
    >>> later = s.record([1.0, 2.0])   # a Solution at τ = 1 and 2
    """

    def __init__(self, *args: Any, **fields: Any) -> None:
        spec = spec_of(SolveSpec, args, fields)
        if spec.fractions is not None:
            raise TypeError(
                "Solver() holds a binary column: solve a mixture (fractions, sieve) with "
                "continuum.solve(fractions=...)"
            )
        if spec.finite_depth:
            # As for an unknown keyword: the finite-depth model is not a state to continue.
            raise TypeError(
                "Solver() takes height only with remix > 0 (it sets the remixing diffusion); "
                "the finite-depth model is continuum.solve(height=...)"
            )
        label, velocity_label, psi_edges, edges, f, centres = _grid(spec)
        start, init_label, phi0 = _initial(
            spec.init_argument(), spec.small_fraction(), psi_edges, edges, spec.cells
        )
        diffusion, peclet = _remixing(spec, f, np.ones((2, 2)))
        core = _core.ContinuumSolver(
            np.ascontiguousarray(f),
            np.ascontiguousarray(start),
            scheme=spec.chosen_scheme(),
            closure=spec.closure,
            k=spec.k,
            length=float(psi_edges[-1]),
            cfl=spec.cfl,
            remix=spec.remix,
            height=spec.height,
        )
        labels: dict[str, Any] = {
            "phi0": phi0,
            "profile": label,
            "velocity": velocity_label,
            "init": init_label,
            "zeta": centres,
            "edges": edges,
            "weights": np.diff(psi_edges),
        }
        if spec.remix > 0.0:  # only then, so that files without remixing keep their labels
            labels.update(remix=spec.remix, peclet=peclet)
        self._attach(core, labels, spec)
        self._diffusion = diffusion

    def _attach(self, core: _core.ContinuumSolver, labels: dict[str, Any], spec: SolveSpec) -> None:
        """Hold ``core``, the grid and labels of ``labels`` and the ``spec`` (shared by build
        and load)."""
        self._core = core
        self._labels = labels
        self.spec: SolveSpec = spec
        # A loaded checkpoint is of a constant diffusion (the core's), if any.
        self._diffusion = core.diffusion
        #: (cells,) cell-centre heights, as :attr:`Solution.zeta`.
        self.zeta: np.ndarray = readonly(np.array(labels["zeta"], dtype=np.float64))
        #: (cells + 1,) cell edges in ζ.
        self.edges: np.ndarray = readonly(np.array(labels["edges"], dtype=np.float64))
        #: (cells,) ∫ u dζ over each cell (the cell width without a velocity).
        self.weights: np.ndarray = readonly(np.array(labels["weights"], dtype=np.float64))
        #: (cells - 1,) swap frequency f on each interior interface.
        self.frequencies: np.ndarray = readonly(core.frequencies)

    # --- what the solver is --------------------------------------------------------------

    @property
    def phi0(self) -> float:
        """Initial fraction (the mean of an array start)."""
        return float(self._labels["phi0"])

    @property
    def profile(self) -> str:
        """Profile label (name, callable's name, ``"array"``), or ``"velocity"``."""
        return str(self._labels["profile"])

    @property
    def velocity(self) -> str | None:
        """Velocity label, None without one."""
        return self._labels["velocity"]

    @property
    def init(self) -> str:
        """Kind of start: ``"balanced"``, ``"layered"`` or ``"array"``."""
        return str(self._labels["init"])

    @property
    def cells(self) -> int:
        """Number of cells."""
        return int(self.zeta.size)

    @property
    def k(self) -> float:
        """Frequency scale."""
        return self._core.k

    @property
    def scheme(self) -> str:
        """Spatial scheme and integrator."""
        return self._core.scheme

    @property
    def closure(self) -> str:
        """Flux closure."""
        return self._core.closure

    @property
    def cfl(self) -> float:
        """CFL number in use (the given one or the scheme's default)."""
        return self._core.cfl

    @property
    def remix(self) -> float:
        """Remixing q (0 without)."""
        return float(self._labels.get("remix", 0.0))

    @property
    def diffusion(self) -> float:
        """The remixing diffusion in ζ, τ units (0 without): D = q/(kN) for mean field, the
        rule's collective diffusion at φ = ½ (its largest) for the automaton's closure."""
        return self._diffusion

    @property
    def peclet(self) -> float | None:
        """The Péclet number of the remixing (None without)."""
        return self._labels.get("peclet")

    # --- where it is -----------------------------------------------------------------------

    @property
    def phi(self) -> np.ndarray:
        """(cells,) current cell averages (a read-only copy)."""
        return readonly(self._core.phi)

    @property
    def tau(self) -> float:
        """Current time τ."""
        return self._core.tau

    @property
    def steps(self) -> int:
        """Time steps taken so far (those skipped over a steady state included)."""
        return self._core.steps

    @property
    def steady(self) -> bool:
        """True once the state is final (unchanged to the last bit over a full step)."""
        return self._core.steady

    @property
    def mass(self) -> float:
        """Conserved amount ∫ u φ dζ (∫ φ dζ without a velocity) now."""
        return self._core.mass

    def __repr__(self) -> str:
        return summary(
            self,
            ("profile", "velocity", "closure", "scheme", "cells", "phi0", "k", "init", "tau"),
            times=None,
        )

    # --- moving it -------------------------------------------------------------------------

    def advance_to(self, tau: float) -> None:
        """Advance to exactly ``tau`` (≥ the current τ).

        Runs without the interpreter lock; Ctrl-C is noticed every few million cell updates
        and leaves the solver at a consistent τ between the two (see :attr:`tau`), from which
        advancing again continues exactly.

        Raises
        ------
        ValueError
            ``tau`` before the current τ or not finite; a time beyond the core's budget of
            cell updates when the column does not settle first (see :func:`solve`).
        """
        self._core.advance_to(_validate.real("tau", tau))

    def record(self, tau: np.ndarray | float) -> Solution:
        """Advance through the output times ``tau`` and return φ at each as a Solution.

        Parameters
        ----------
        tau
            Output times: strictly increasing, none before the current τ; a scalar is one.

        Returns
        -------
        Solution
            ``phi`` at each of ``tau``, with this solver's grid and labels; its ``spec`` is
            :attr:`spec` with ``tau`` and the scheme filled in. Every stop changes the last
            time step before it, so ``solve(record.spec) == record`` when the solver went
            from τ = 0 to ``tau`` by this record alone; after other stops (``advance_to``,
            earlier records, a restore) the solve whose ``tau`` holds those stops too gives
            this ``phi`` bit for bit.
        """
        times = _output_times(tau, None)
        began = time.perf_counter()
        phi = self._core.record(np.ascontiguousarray(times))
        elapsed = time.perf_counter() - began
        return Solution(
            spec=self.spec.concrete(times),
            phi=readonly(phi),
            tau=readonly(times),
            zeta=self.zeta,
            edges=self.edges,
            weights=self.weights,
            frequencies=self.frequencies,
            phi0=self.phi0,
            elapsed=elapsed,
            diffusion=self.diffusion,
            peclet=self.peclet,
        )

    def snapshot(self) -> _core.ContinuumState:
        """A copy of the changing state (φ, τ, steps, steadiness), for :meth:`restore`."""
        return self._core.snapshot()

    def restore(self, state: _core.ContinuumState) -> None:
        """Go back to a state taken by :meth:`snapshot`; what follows repeats bit for bit.

        Raises
        ------
        ValueError
            ``state`` was taken by another solver: one of other cells, inputs (scheme,
            closure, k, CFL number, profile, remixing) or start (another amount of small).
        """
        self._core.restore(state)

    # --- keeping it --------------------------------------------------------------------------

    def save(self, path: str | Path) -> Path:
        """Write a checkpoint (kind ``"continuum"``) to ``path``, atomically.

        The file holds the grid and the core's inputs and state as binary arrays, bit for bit,
        and the labels as a short JSON spec; :meth:`load` continues exactly where this solver
        is. Only a regular file is replaced: a folder, a symbolic link (not followed: save to
        its target instead), a FIFO or a device at ``path`` is an OSError naming it, and so is
        a parent that is a file; an empty path is a ValueError.

        Returns
        -------
        pathlib.Path
        """
        target = _io.target_path(path)
        data = self._checkpoint()
        return _io.write_bytes_with(target, lambda handle: handle.write(data))

    @classmethod
    def load(cls, path: str | Path) -> Solver:
        """The solver saved at ``path`` by :meth:`save`.

        Raises
        ------
        kinsieve.CheckpointError
            A ValueError: the file is not a kinsieve checkpoint, holds another kind of state,
            comes from an incompatible version (checkpoints of format version 1, whose grid
            was JSON, are refused naming the version), is truncated or corrupted, or holds
            values no solver has (the message says which).
        MemoryError
            The checkpoint is valid but its solver does not fit in the memory available.
        """
        return _solver_from_checkpoint(_io.read_checkpoint(path))

    def _checkpoint(self) -> bytes:
        labels = {name: self._labels[name] for name in _ALL_SPEC_KEYS if name in self._labels}
        labels["solve_spec"] = self.spec.to_dict()
        return self._core.to_checkpoint(
            json.dumps(labels, allow_nan=False),
            self._labels["zeta"],
            self._labels["edges"],
            self._labels["weights"],
        )

    def __reduce__(self) -> tuple[Callable[[bytes], Solver], tuple[bytes]]:
        return (_solver_from_checkpoint, (self._checkpoint(),))


#: The keys of a continuum checkpoint's spec (its labels and the SolveSpec it was made from;
#: the grid is binary in the state), with the type each value must have.
_SPEC_KEYS: dict[str, tuple[type, ...]] = {
    "phi0": (float, int),
    "profile": (str,),
    "velocity": (str, type(None)),
    "init": (str,),
    "solve_spec": (dict,),
}


#: Keys a continuum checkpoint's spec holds only with remixing.
_ALL_SPEC_KEYS: dict[str, tuple[type, ...]] = {
    **_SPEC_KEYS,
    "remix": (float, int),
    "peclet": (float, int),
}


def _solver_from_checkpoint(data: bytes) -> Solver:
    """Rebuild a :class:`Solver` from checkpoint bytes (also what unpickling calls)."""
    text, core, zeta, edges, weights = _core.ContinuumSolver.from_checkpoint(bytes(data))
    labels = _checked_labels(text, core)
    spec = _checked_solve_spec(labels.pop("solve_spec"), core)
    labels.update(zeta=zeta, edges=edges, weights=weights)
    solver = Solver.__new__(Solver)
    solver._attach(core, labels, spec)
    return solver


def _checked_labels(text: str, core: _core.ContinuumSolver) -> dict[str, Any]:
    """The labels of a checkpoint's spec, refused (:class:`~kinsieve.CheckpointError`) unless
    they are the labels of this solver: the right keys and types, remixing as the solver has
    it, and a phi0 that is a fraction and the mean the solver still holds (the amount of small
    is conserved; a layered start under a velocity excepted, whose phi0 is a share of height)."""
    try:
        labels = json.loads(text)
    except (ValueError, RecursionError):
        raise CheckpointError(
            "checkpoint: the spec is not valid JSON (or nests too deeply)"
        ) from None
    old = isinstance(labels, dict) and set(_SPEC_KEYS) - {"solve_spec"} <= set(labels)
    if old and "solve_spec" not in labels:
        raise CheckpointError(
            "checkpoint: written by a kinsieve before 1.0, which kept no SolveSpec; make the "
            "solver again with continuum.Solver(...)"
        )
    if not isinstance(labels, dict) or not set(_SPEC_KEYS) <= set(labels) <= set(_ALL_SPEC_KEYS):
        raise CheckpointError(
            f"checkpoint: the spec must hold exactly the keys {sorted(_SPEC_KEYS)}"
        )
    if ("remix" in labels) != ("peclet" in labels) or ("remix" in labels) != (core.diffusion > 0.0):
        raise CheckpointError("checkpoint: the spec's remixing does not match the saved solver")
    for name, types in _ALL_SPEC_KEYS.items():
        value = labels.get(name)
        if name in labels and (not isinstance(value, types) or isinstance(value, bool)):
            raise CheckpointError(f"checkpoint: the spec's {name} has the wrong type")
    phi0 = labels["phi0"]
    if not 0.0 <= phi0 <= 1.0:  # also refuses NaN
        raise CheckpointError(f"checkpoint: the spec's phi0 = {phi0} is not a fraction in [0, 1]")
    mean = core.mass / core.length
    # a layered start under a velocity has phi0 of the height, not of the conserved coordinate
    conserved = labels["init"] in ("balanced", "array") or labels["velocity"] is None
    if conserved and not abs(mean - phi0) <= 1e-9:
        raise CheckpointError(
            f"checkpoint: the spec's phi0 = {phi0} is not the solver's mean fraction {mean}"
        )
    return labels


def _checked_solve_spec(data: dict[str, Any], core: _core.ContinuumSolver) -> SolveSpec:
    """The checkpoint's SolveSpec, refused (:class:`~kinsieve.CheckpointError`) unless it is a
    spec and names the saved solver's cells, scheme, closure and k."""
    try:
        spec = SolveSpec.from_dict(data)
    except (TypeError, ValueError) as err:
        raise CheckpointError(
            f"checkpoint: the spec's solve_spec is not a SolveSpec: {err}"
        ) from None
    held = (core.phi.size, core.scheme, core.closure, core.k)
    if (spec.cells, spec.chosen_scheme(), spec.closure, spec.k) != held:
        raise CheckpointError("checkpoint: the spec's solve_spec does not match the saved solver")
    return spec


def _grid(
    spec: SolveSpec,
) -> tuple[str, str | None, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Profile label, velocity label, ψ edges, ζ edges, interface frequencies f and cell
    centres of ``spec`` (ψ = ζ without a velocity)."""
    if spec.velocity is None:
        profile = spec.profile_argument()
        profile = "simple" if profile is None else profile
        edges = np.linspace(0.0, 1.0, spec.cells + 1)
        f = _interface_frequencies(profile, spec.k, spec.cells)
        return describe(profile), None, edges, edges, f, 0.5 * (edges[:-1] + edges[1:])
    if isinstance(spec.velocity, SampledVelocity):
        velocity, psi_edges, edges, f, centres = spec.velocity.grid(spec.k)
    else:
        velocity, psi_edges, edges, f, centres = _velocity_grid(spec.velocity, spec.k, spec.cells)
    return "velocity", velocity, psi_edges, edges, f, centres


def _remixing(spec: SolveSpec, f: np.ndarray, s: np.ndarray) -> tuple[float, float | None]:
    """The diffusion D the solve reports and the Péclet number (0 and None without
    remixing; the spec has checked that remixing comes with a height).

    Mean field: D = q/(kN). The automaton's closure: the rule's collective diffusion at
    φ = ½ (:func:`kinsieve.exact.remix_rule_diffusivity`, its largest value; the solver
    evaluates it at every interface and state), and Pe = max g / D with it.
    """
    from ..exact import remix_continuum

    remix, height, k = spec.remix, spec.height, spec.k
    if remix == 0.0 or height is None:
        return 0.0, None
    if spec.closure == "automaton":
        largest_f = float(np.max(f, initial=0.0))
        rule = remix_continuum.remix_rule_diffusivity(0.5, largest_f, height, k=k, remix=remix)
        return float(rule), (largest_f / k / float(rule) if largest_f > 0.0 else 0.0)
    diffusion = remix_continuum.remix_diffusivity(height, k=k, remix=remix)
    largest_sieve = float(np.max(s[np.triu_indices(s.shape[0], 1)]))
    largest_g = float(np.max(f, initial=0.0)) / k
    if largest_sieve * largest_g == 0.0:
        return diffusion, 0.0
    pe = remix_continuum.peclet(height, k=k, remix=remix, sieve=largest_sieve, scale=largest_g)
    return diffusion, pe
