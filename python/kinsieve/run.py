"""The :class:`Run`: what an automaton run recorded, with the spec that reproduces it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from . import _core, plotting
from ._arrays import readonly
from ._repr import html_summary, summary
from ._xarray import spec_attrs, xarray_module
from .profiles import display_name
from .spec import RunSpec

if TYPE_CHECKING:
    import xarray
    from matplotlib.axes import Axes

#: What a printed Run shows (and its notebook table).
_SUMMARY = (
    "profile",
    "height",
    "columns",
    "phi0_realised",
    "k",
    "init",
    "seed",
    "steps_taken",
    "stopped_early",
    "phi",
)


@dataclass(frozen=True, eq=False)
class Run:
    """The record of one automaton run.

    Its size, frequency scale, seed, rule and start (``height``, ``columns``, ``k``,
    ``phi0``, ``init``, ``seed``, ``seed_compat``, ``remix``, ``record_every``) are properties
    that read :attr:`spec`, their one owner.

    Attributes
    ----------
    phi : (n_records, height) float64
        Fraction of small particles (species 0, the smallest, in a mixture run) in each row
        (row 0 = bottom) at each record; ``fractions[:, 0]``.
    fractions : (n_records, S, height) float64
        Fraction of each species in each row at each record, species 0 (the smallest) first:
        S = 2 (small, large: ``phi`` and ``1 - phi``) for a binary run or a mixture of two,
        ``len(spec.fractions)`` for a mixture run.
    steps : (n_records,) int64
        Step (half-step) of each record; 0 is the initial state.
    tau : (n_records,) float64
        ``k * steps / (2 * height)``: the thesis's t / t_c, the continuum's time.
    zeta : (height,) float64
        Row-centre heights ``(i + 0.5) / height``.
    lattice : (height, columns) uint8 or None
        Final state, only with ``keep_lattice=True``: 1 = small, 0 = large for a binary run;
        the species index (0 = smallest) for a mixture run (``spec.fractions`` given).
    probabilities : (height - 1,) float64
        Swap probability of each bond (bond i joins rows i and i + 1).
    phi0_realised : float
        Fraction of small particles (species 0) actually placed (the initialiser keeps
        margins exact, see the explanation page "The model and its conventions").
    profile : str
        Profile name, or the callable's name, or ``"array"``.
    steps_planned : int
        Steps the run was asked to reach, counted from step 0 (a run continued by
        ``Automaton.advance`` counts the steps before it too, as its straight run would).
    steps_taken : int
        The step by which the answer was known, counted from step 0: the end, the step at
        which the lattice froze, or where the gates settled; at most ``steps_planned``.
    stopped_early : bool
        True when the run stopped because no column could change any more; the remaining
        records then repeat the final state, which is exact.
    elapsed : float
        Wall-clock seconds of the run (initialiser included).
    threads : int or None
        Worker threads (None = all cores).
    kernel : str
        The automaton kernel that ran (``"scalar"``, ``"avx2"`` or ``"avx512"``); every kernel
        gives the same result. The environment variable ``KINSIEVE_KERNEL`` forces one.
    spec : RunSpec
        The spec that reproduces this run (seed and steps filled in):
        ``kinsieve.simulate(run.spec) == run``.
    gates : (n_gates,) float64 or None
        Heights of the gates an :class:`~kinsieve.Automaton` watched during this advance
        (``Automaton.advance(..., gates=...)`` or :meth:`~kinsieve.Automaton.watch_gates`);
        None when none were watched.
    gate_steps, gate_tau : (n_gates,) float64 or None
        Step (counted from the automaton's start) and τ at which each watched gate was passed,
        as they stand at the end of this advance; NaN where not passed yet.

    Two runs are equal when their records (steps and φ), final lattices and specs are; the
    timings, thread counts, kernels and gate times do not take part.
    """

    phi: np.ndarray
    steps: np.ndarray
    tau: np.ndarray
    zeta: np.ndarray
    lattice: np.ndarray | None
    probabilities: np.ndarray
    phi0_realised: float
    profile: str
    steps_planned: int
    steps_taken: int
    stopped_early: bool
    elapsed: float
    threads: int | None
    kernel: str
    spec: RunSpec
    gates: np.ndarray | None = None
    gate_steps: np.ndarray | None = None
    gate_tau: np.ndarray | None = None
    #: The recorded fractions of a run of more than two species (read :attr:`fractions`);
    #: None for two, whose fractions are ``phi`` and ``1 - phi``.
    species_fractions: np.ndarray | None = None

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Run):
            return NotImplemented
        return (
            self.spec == other.spec
            and np.array_equal(self.steps, other.steps)
            and np.array_equal(self.phi, other.phi)
            and _same_array(self.species_fractions, other.species_fractions)
            and _same_array(self.lattice, other.lattice)
        )

    __hash__ = None  # type: ignore[assignment]  # holds arrays

    def __repr__(self) -> str:
        return summary(self, _SUMMARY)

    def _repr_html_(self) -> str:
        return html_summary(self, _SUMMARY)

    @property
    def height(self) -> int:
        """Rows per column (``spec.height``)."""
        return self.spec.height

    @property
    def columns(self) -> int:
        """Columns (``spec.columns``)."""
        return self.spec.columns

    @property
    def k(self) -> float:
        """Frequency scale (``spec.k``); sets τ."""
        return self.spec.k

    @property
    def phi0(self) -> float:
        """Requested share of small particles, of species 0 in a mixture run
        (``spec.small_fraction()``)."""
        return self.spec.small_fraction()

    @property
    def init(self) -> str:
        """``"balanced"``, ``"layered"`` or ``"array"`` (``spec.start_name()``)."""
        return self.spec.start_name()

    @property
    def seed(self) -> int:
        """Seed used, drawn when None was passed (``spec.seed``)."""
        return cast(int, self.spec.seed)

    @property
    def seed_compat(self) -> bool:
        """Whether the seed script's rule was used (``spec.seed_compat``)."""
        return self.spec.seed_compat

    @property
    def remix(self) -> float:
        """Remixing probability q of the rule, 0 for the thesis's (``spec.remix``)."""
        return self.spec.remix

    @property
    def record_every(self) -> int:
        """Steps between records (``spec.record_every``)."""
        return self.spec.record_every

    @property
    def fractions(self) -> np.ndarray:
        """``(n_records, S, height)`` float64: the fraction of each species (0 = the smallest)
        in each row at each record; ``fractions[:, 0]`` is :attr:`phi`."""
        if self.species_fractions is not None:
            return self.species_fractions
        return readonly(np.stack([self.phi, 1.0 - self.phi], axis=1))

    def plot(self, ax: Axes | None = None, **kwargs: Any) -> Axes:
        """φ over (τ, ζ) as recorded (:func:`kinsieve.plotting.phi_map`), thesis style.

        Parameters
        ----------
        ax
            Axes to draw on; a new figure when None.
        **kwargs
            Passed to :func:`kinsieve.plotting.phi_map` (``title``, ``cmap``, ...).

        Returns
        -------
        matplotlib.axes.Axes
        """
        title = f"{display_name(self.profile)}, φ0 = {self.phi0_realised:.2f}, k = {self.k:g}"
        kwargs.setdefault("title", title)
        return plotting.phi_map(self.tau, self.zeta, self.phi, ax=ax, **kwargs)

    def to_xarray(self) -> xarray.Dataset:
        """The records as a labelled :class:`xarray.Dataset`, carrying the spec that made them.

        Variables: ``phi`` over (``tau``, ``zeta``); ``probabilities`` over ``bond``; for a
        mixture run (``spec.fractions`` given) ``fractions`` over (``tau``, ``species``,
        ``zeta``); with ``keep_lattice=True`` the final ``lattice`` over (``zeta``,
        ``column``); with watched gates ``gate_steps`` and ``gate_tau`` over ``gate``.
        Coordinates: ``tau`` (the run's τ), ``step`` (the step of each record, on ``tau``),
        ``zeta`` (row centres, row 0 the bottom), ``zeta_bond`` (the height at which each
        bond's probability is evaluated, on ``bond``), and ``species`` and ``gate`` (the gate
        heights) where those dimensions are. The variables share the run's read-only arrays
        (``ds.copy(deep=True)`` to edit them).

        The attributes hold the spec as JSON text (:func:`kinsieve._xarray.spec_attrs`), so
        ``spec_from_attrs(RunSpec, ds) == run.spec``, also after ``ds.to_netcdf(path)`` and
        ``xarray.open_dataset(path)``; and ``phi0_realised``, ``steps_taken``,
        ``stopped_early`` (0 or 1), ``kernel`` and ``elapsed``.

        Returns
        -------
        xarray.Dataset

        Notes
        -----
        Writing NetCDF needs one of its engines (netCDF4, h5netcdf or scipy). NetCDF3 files
        (the scipy engine) have no 64-bit or unsigned integers: xarray writes ``step`` as
        int32 (so only runs of fewer than 2**31 steps) and ``lattice`` as int8, with the same
        values; NetCDF4 keeps int64 and uint8.
        """
        xr = xarray_module()
        attrs = spec_attrs(
            self.spec,
            phi0_realised=self.phi0_realised,
            steps_taken=self.steps_taken,
            stopped_early=int(self.stopped_early),  # NetCDF attributes hold no booleans
            kernel=self.kernel,
            elapsed=self.elapsed,
        )
        dataset = xr.Dataset(self._variables(), coords=self._coords(), attrs=attrs)
        return dataset  # type: ignore[no-any-return]

    def _variables(self) -> dict[str, tuple[Any, ...]]:
        """The data variables of :meth:`to_xarray`: (dims, values[, attrs]) by name."""
        variables: dict[str, tuple[Any, ...]] = {
            "phi": (("tau", "zeta"), self.phi, {"long_name": "fraction of small particles"}),
            "probabilities": ("bond", self.probabilities, {"long_name": "swap probability"}),
        }
        if self.spec.fractions is not None:
            variables["fractions"] = (("tau", "species", "zeta"), self.fractions)
        if self.lattice is not None:
            variables["lattice"] = (("zeta", "column"), self.lattice, _lattice_attrs(self.spec))
        if self.gates is not None:
            variables["gate_steps"] = ("gate", self.gate_steps)
            variables["gate_tau"] = ("gate", self.gate_tau)
        return variables

    def _coords(self) -> dict[str, tuple[Any, ...]]:
        """The coordinates of :meth:`to_xarray`: (dim, values[, attrs]) by name."""
        coords: dict[str, tuple[Any, ...]] = {
            "tau": ("tau", self.tau, {"long_name": plotting.TAU_LABEL}),
            "step": ("tau", self.steps, {"long_name": "step of the record"}),
            "zeta": ("zeta", self.zeta, {"long_name": "row-centre height"}),
            # where each bond's probability was evaluated (the seed script's heights with
            # seed_compat)
            "zeta_bond": ("bond", _core.bond_heights(self.height, self.seed_compat)),
        }
        if self.spec.fractions is not None:
            coords["species"] = ("species", np.arange(self.spec.n_species))
        if self.gates is not None:
            coords["gate"] = ("gate", self.gates, {"long_name": "gate height"})
        return coords


def _lattice_attrs(spec: RunSpec) -> dict[str, str]:
    """What a site of the final lattice holds."""
    if spec.fractions is None:
        return {"long_name": "final lattice", "meaning": "1 = small, 0 = large"}
    return {"long_name": "final lattice", "meaning": "species index, 0 = smallest"}


def _same_array(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    return a is b if a is None or b is None else np.array_equal(a, b)
