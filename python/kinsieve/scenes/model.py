"""The scene model: one declared study, validated when it is built.

A scene names what to model (profiles, φ0 values, sizes, run length) and, through its kind and
kind-specific keys, what to measure (profiles at chosen τ, slices at chosen ζ, gate curves, a
continuum comparison). There is no separate list of observables: each kind records exactly what
its figure draws, at the plot's resolution, in runs that stop when the answer is known.

Every key lives in one registry: the dataclass fields below, whose metadata give the kinds that
accept the key, whether it is required, its TOML type and its meaning. The loader, the key
reference (``docs/scenes.md``) and ``kinsieve scene template`` are all generated from it.
"""

from __future__ import annotations

import math
import re
from dataclasses import MISSING, Field, dataclass, field, fields
from typing import Any

from .. import _core
from .._validate import UINT64_MAX
from ..continuum import CLOSURES, SCHEMES
from ..profiles import PROFILE_NAMES

#: Figure kinds, each with its own renderer and layout.
KINDS = ("evolution", "gates", "continuum", "comparison")
#: How ``profiles`` and ``phi0`` form the panels.
COMBINES = ("grid", "pairs")
#: Records kept per run: enough to resolve the φ maps in time, far fewer than the steps.
DEFAULT_RECORDS = 300
#: Longest scene name: outputs are ``.<name>.<ext>.<random>.part`` while written, and file
#: names are limited to 255 bytes on common file systems.
MAX_NAME_LENGTH = 80
#: Finite-volume cells of a continuum map (a "continuum" or "comparison" figure) when the
#: ``[continuum]`` table leaves ``cells`` unset.
MAP_CELLS = 400
#: Row pairs the comparison averages over: at least two, so its maps are two-dimensional.
MIN_COMPARISON_HEIGHT = 4
_NAME = re.compile(r"^[a-z0-9][a-z0-9_]*$")
_AUTOMATON_KINDS = ("evolution", "gates", "comparison")
_PANEL_KINDS = ("evolution", "continuum", "comparison")


def key(
    doc: str,
    toml_type: str,
    *,
    kinds: tuple[str, ...] = KINDS,
    required: tuple[str, ...] = (),
    default: Any = MISSING,
    default_factory: Any = MISSING,
    default_text: str | None = None,
    example: Any = None,
) -> Any:
    """A scene key: a dataclass field with its reference entry as metadata.

    Parameters
    ----------
    doc
        What the key means (one sentence or two, for the reference and the template).
    toml_type
        How it is written in TOML (``"integer"``, ``"list of float"``, ``"table"``...).
    kinds
        Scene kinds that accept the key.
    required
        Kinds for which the key must be given.
    default, default_factory
        The dataclass default.
    default_text
        How to describe a default that TOML cannot write (``None``).
    example
        A value for the template when the key has no usable default.
    """
    metadata = {
        "doc": doc,
        "type": toml_type,
        "kinds": kinds,
        "required": required,
        "default_text": default_text,
        "example": example,
    }
    if default_factory is not MISSING:
        return field(default_factory=default_factory, metadata=metadata)
    return field(default=default, metadata=metadata)


def scene_keys(spec: type, kind: str | None = None) -> tuple[Field, ...]:
    """The registry entries (fields) of ``spec`` that ``kind`` accepts (all when None)."""
    return tuple(f for f in fields(spec) if kind is None or kind in f.metadata["kinds"])


class SceneError(ValueError):
    """A scene that cannot be run; the message names the key and what it accepts."""


def _fail(key: str, message: str) -> SceneError:
    return SceneError(f"{key}: {message}")


def _is_real(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _check_fraction(key: str, value: object, *, open_low: bool = False, open_high: bool = False):
    if not _is_real(value) or not math.isfinite(float(value)):  # type: ignore[arg-type]
        raise _fail(key, f"must be a number in [0, 1], got {value!r}")
    number = float(value)  # type: ignore[arg-type]
    low_ok = number > 0.0 if open_low else number >= 0.0
    high_ok = number < 1.0 if open_high else number <= 1.0
    if not (low_ok and high_ok):
        interval = f"{'(' if open_low else '['}0, 1{')' if open_high else ']'}"
        raise _fail(key, f"must lie in {interval}, got {number:g}")
    return number


def _check_int(key: str, value: object, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _fail(key, f"must be an integer ≥ {minimum}, got {value!r}")
    if value < minimum:
        raise _fail(key, f"must be an integer ≥ {minimum}, got {value}")
    return value


def _check_choice(key: str, value: object, allowed: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in allowed:
        raise _fail(key, f"must be one of {', '.join(map(repr, allowed))}; got {value!r}")
    return value


def _check_tuple(key: str, value: object) -> tuple:
    if isinstance(value, str) or not isinstance(value, list | tuple):
        raise _fail(key, f"must be a list, got {value!r}")
    return tuple(value)


@dataclass(frozen=True)
class GateSpec:
    """Gate curves of a scene, thesis Fig. 4.12 (the ``[gates]`` table; keys in the metadata)."""

    heights: tuple[float, ...] = key(
        "Gate heights d in [0, 1].",
        "list of float",
        default=(0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9),
    )
    contaminant: float = key(
        "Thickness of the contaminant layer (large at the bottom, or small on top), in (0, 1).",
        "float",
        default=0.1,
    )
    passed: float = key(
        "Fraction of the contaminant that must be past a gate, in (0, 1].", "float", default=0.9
    )
    replicas: int = key(
        "Independent automaton runs per curve (their spread gives the standard error); each "
        "uses columns // replicas columns, so columns (and quick.columns) must be at least "
        "replicas.",
        "integer ≥ 2",
        default=8,
    )
    continuum: bool = key(
        "Also draw the continuum's gate curves (closures and cells from [continuum]).",
        "boolean",
        default=True,
    )

    def __post_init__(self) -> None:
        heights = _check_tuple("gates.heights", self.heights)
        if not heights:
            raise _fail("gates.heights", "needs at least one gate height")
        checked = tuple(_check_fraction(f"gates.heights[{i}]", d) for i, d in enumerate(heights))
        object.__setattr__(self, "heights", checked)
        _check_fraction("gates.contaminant", self.contaminant, open_low=True, open_high=True)
        _check_fraction("gates.passed", self.passed, open_low=True)
        _check_int("gates.replicas", self.replicas, 2)
        if not isinstance(self.continuum, bool):
            raise _fail("gates.continuum", f"must be true or false, got {self.continuum!r}")


@dataclass(frozen=True)
class ContinuumSpec:
    """The continuum solutions a scene needs (the ``[continuum]`` table; keys in the metadata)."""

    cells: int | None = key(
        f"Finite-volume cells. Unset: {MAP_CELLS} for continuum maps, and gate races converge "
        "the grid of each gate time (kinsieve.gate_times' default) instead of fixing it.",
        "integer ≥ 4",
        default=None,
        default_text=f"unset ({MAP_CELLS} for maps, converged for gates)",
        example=MAP_CELLS,
    )
    scheme: str = key(
        f"Finite-volume scheme: {', '.join(map(repr, SCHEMES))}.", "string", default="godunov"
    )
    closures: tuple[str, ...] = key(
        "Flux closures, each drawn in its own row: 'mean_field' (the thesis's φ(1-φ)) and/or "
        "'automaton' (the automaton's exact current; a 'comparison' draws it also at the "
        "automaton's depth, the finite-depth continuum).",
        "list of string",
        default=("automaton", "mean_field"),
    )

    @property
    def map_cells(self) -> int:
        """The cells of a continuum map: ``cells``, or :data:`MAP_CELLS` when unset."""
        return MAP_CELLS if self.cells is None else self.cells

    def __post_init__(self) -> None:
        if self.cells is not None:
            _check_int("continuum.cells", self.cells, 4)
        _check_choice("continuum.scheme", self.scheme, SCHEMES)
        closures = _check_tuple("continuum.closures", self.closures)
        if not closures:
            raise _fail("continuum.closures", f"needs at least one of {CLOSURES}")
        for i, c in enumerate(closures):
            _check_choice(f"continuum.closures[{i}]", c, CLOSURES)
        if len(set(closures)) != len(closures):
            raise _fail("continuum.closures", f"lists a closure twice: {closures}")
        object.__setattr__(self, "closures", closures)


@dataclass(frozen=True)
class QuickSpec:
    """Smaller sizes for ``--quick`` runs (same physics, a smaller ensemble)."""

    height: int = key(
        "Automaton rows in quick runs (at most the scene's height is used); even.",
        "integer ≥ 2",
        default=100,
    )
    columns: int = key(
        "Automaton columns in quick runs (at most the scene's columns are used).",
        "integer ≥ 1",
        default=2000,
    )
    cells: int = key(
        "Continuum cells in quick runs, gate races included (at most [continuum] cells, or "
        f"{MAP_CELLS} where those are unset, are used).",
        "integer ≥ 4",
        default=200,
    )

    def __post_init__(self) -> None:
        _check_int("quick.height", self.height, 2)
        _check_int("quick.columns", self.columns, 1)
        _check_int("quick.cells", self.cells, 4)
        if self.height % 2:
            raise _fail("quick.height", f"must be even (rows are paired), got {self.height}")


@dataclass(frozen=True)
class Scene:
    """One declared study and the figure that shows it.

    Each field is a top-level scene key; its meaning, TOML type, default and the kinds that
    accept it are the field's metadata (:func:`kinsieve.scenes.reference` prints them all,
    as does ``docs/scenes.md``). ``gates``, ``continuum`` and ``quick`` hold a
    :class:`GateSpec`, :class:`ContinuumSpec` and :class:`QuickSpec`.
    """

    name: str = key(
        f"File stem of the outputs: lower-case letters, digits and '_', at most "
        f"{MAX_NAME_LENGTH} characters; unique within one run.",
        "string",
        required=KINDS,
        example="my_scene",
    )
    title: str = key("Figure title.", "string", required=KINDS, example="My scene")
    kind: str = key(
        "What the figure shows: 'evolution' (automaton φ(τ, ζ) panels), 'gates' (gate race), "
        "'continuum' (continuum solutions with the closed-form shocks) or 'comparison' "
        "(automaton against continuum, and their difference).",
        "string",
        required=KINDS,
    )
    profiles: tuple[str, ...] = key(
        f"Shear profiles, from {', '.join(map(repr, PROFILE_NAMES))}.",
        "list of string",
        required=KINDS,
        example=["simple"],
    )
    phi0: tuple[float, ...] = key(
        "Initial fractions of small particles, each in [0, 1]; with profiles they form the "
        "panels (see combine).",
        "list of float",
        kinds=_PANEL_KINDS,
        required=_PANEL_KINDS,
        default=(),
        example=[0.5],
    )
    combine: str = key(
        "How profiles and phi0 form the panels: 'grid' (every profile with every φ0, "
        "profiles outermost) or 'pairs' (the i-th profile with the i-th φ0; equal lengths).",
        "string",
        kinds=_PANEL_KINDS,
        default="grid",
    )
    k: float = key("Frequency scale in (0, 1]: f = k g(ζ).", "float", default=0.5)
    height: int = key(
        "Automaton rows (even; at least 4 for 'comparison', which averages row pairs).",
        "integer ≥ 2",
        kinds=_AUTOMATON_KINDS,
        default=200,
    )
    columns: int = key(
        "Automaton columns (the ensemble).", "integer ≥ 1", kinds=_AUTOMATON_KINDS, default=4000
    )
    tau_max: float | None = key(
        "Run length in τ = k t / (2 height).",
        "float > 0",
        default=None,
        default_text="the seed script's run length for each profile",
        example=1.5,
    )
    records: int = key(
        "Profiles kept per run (the plot's time resolution).",
        "integer ≥ 2",
        default=DEFAULT_RECORDS,
    )
    seed: int | None = key(
        "Base seed in [0, 2**64); each run derives its own from it.",
        "integer",
        default=None,
        default_text="the command's --seed",
        example=1,
    )
    thesis: str = key(
        "What the thesis says about this figure (quoted in the report).", "string", default=""
    )
    surfaces: bool = key(
        "Add a second row (Fig. 4.10): under each panel, φ(ζ) (rows paired) at a few fixed "
        "times τ on the panels' one τ range, those times marked on the map. (The thesis drew "
        "3-D surfaces here; the key keeps its name.)",
        "boolean",
        kinds=("evolution",),
        default=False,
    )
    slices_at: tuple[float, ...] = key(
        "Heights ζ in [0, 1] at which φ(τ) is drawn beside the φ maps (Fig. 4.11).",
        "list of float",
        kinds=("evolution",),
        default=(),
    )
    profiles_at: tuple[float, ...] = key(
        "Times τ ≥ 0 at which φ(ζ) is drawn beside the φ maps.",
        "list of float",
        kinds=("evolution",),
        default=(),
    )
    show_frequency: bool = key(
        "Add the velocity u(ζ) and frequency f(ζ) panels of the first profile (Fig. 4.5 A, B).",
        "boolean",
        kinds=("evolution",),
        default=False,
    )
    gates: GateSpec | None = key(  # noqa: RUF009 (key is dataclasses.field)
        "Gate curves: a [gates] table (keys below).",
        "table",
        kinds=("gates",),
        required=("gates",),
        default=None,
    )
    continuum: ContinuumSpec | None = key(  # noqa: RUF009 (key is dataclasses.field)
        "Continuum solutions: a [continuum] table (keys below); optional for 'gates', where "
        "it sets the continuum gate curves.",
        "table",
        kinds=("gates", "continuum", "comparison"),
        required=("continuum", "comparison"),
        default=None,
        default_text="none (for 'gates': the [continuum] defaults)",
    )
    quick: QuickSpec = key(  # noqa: RUF009 (key is dataclasses.field)
        "Sizes for --quick runs: a [quick] table (keys below).",
        "table",
        default_factory=QuickSpec,
        default_text="the [quick] defaults",
    )

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise _fail(
                "name",
                f"must be lower-case letters, digits and '_' (a file stem), got {self.name!r}",
            )
        if len(self.name) > MAX_NAME_LENGTH:
            raise _fail(
                "name",
                f"must be at most {MAX_NAME_LENGTH} characters (a file stem), got "
                f"{len(self.name)}: {self.name[:20]}...",
            )
        if not isinstance(self.title, str):
            raise _fail("title", f"must be a string, got {self.title!r}")
        if not isinstance(self.thesis, str):
            raise _fail("thesis", f"must be a string, got {self.thesis!r}")
        _check_choice("kind", self.kind, KINDS)
        profiles = _check_tuple("profiles", self.profiles)
        if not profiles:
            raise _fail("profiles", f"needs at least one of {', '.join(PROFILE_NAMES)}")
        for i, p in enumerate(profiles):
            _check_choice(f"profiles[{i}]", p, PROFILE_NAMES)
        object.__setattr__(self, "profiles", profiles)
        self._check_panels()
        k = _check_fraction("k", self.k, open_low=True)
        object.__setattr__(self, "k", k)
        _check_int("height", self.height, 2)
        if self.height % 2:
            raise _fail("height", f"must be even (rows are paired), got {self.height}")
        _check_int("columns", self.columns, 1)
        if self.tau_max is not None:
            if not _is_real(self.tau_max) or not 0 < self.tau_max < math.inf:
                raise _fail("tau_max", f"must be a positive number, got {self.tau_max!r}")
            object.__setattr__(self, "tau_max", float(self.tau_max))
        _check_int("records", self.records, 2)
        if self.seed is not None:
            _check_int("seed", self.seed, 0)
            if self.seed > UINT64_MAX:
                raise _fail("seed", f"must be below 2**64, got {self.seed}")
        for flag in ("surfaces", "show_frequency"):
            if not isinstance(getattr(self, flag), bool):
                raise _fail(flag, f"must be true or false, got {getattr(self, flag)!r}")
        slices = tuple(
            _check_fraction(f"slices_at[{i}]", v)
            for i, v in enumerate(_check_tuple("slices_at", self.slices_at))
        )
        object.__setattr__(self, "slices_at", slices)
        at = _check_tuple("profiles_at", self.profiles_at)
        for i, v in enumerate(at):
            if not _is_real(v) or not 0 <= v < math.inf:
                raise _fail(f"profiles_at[{i}]", f"must be a time τ ≥ 0, got {v!r}")
        object.__setattr__(self, "profiles_at", tuple(float(v) for v in at))
        self._check_kind()
        self._check_sizes()

    def _check_panels(self) -> None:
        phi0 = tuple(
            _check_fraction(f"phi0[{i}]", v) for i, v in enumerate(_check_tuple("phi0", self.phi0))
        )
        object.__setattr__(self, "phi0", phi0)
        if self.kind == "gates":
            if phi0:
                raise _fail("phi0", "is not used by kind 'gates' (set gates.contaminant)")
            if self.combine != "grid":
                raise _fail("combine", "is not used by kind 'gates'")
            return
        if not phi0:
            raise _fail("phi0", f"kind {self.kind!r} needs at least one initial fraction")
        _check_choice("combine", self.combine, COMBINES)
        if self.combine == "pairs" and len(self.profiles) != len(phi0):
            raise _fail(
                "phi0",
                f"has {len(phi0)} entries for {len(self.profiles)} profiles; combine = 'pairs' "
                "needs one per profile (or use combine = 'grid' for every combination)",
            )
        if self.kind == "comparison" and len(self.panels) != 1:
            raise _fail(
                "phi0",
                f"kind 'comparison' draws one profile at one φ0; got {len(self.panels)} "
                "panels (give one profile and one phi0)",
            )

    def _check_sizes(self) -> None:
        """Sizes that pass the per-key checks but cannot be run, at full and quick sizes."""
        kind = self.kind
        if kind == "comparison":
            for name, height in (("height", self.height), ("quick.height", self.quick.height)):
                if height < MIN_COMPARISON_HEIGHT:
                    raise _fail(
                        name,
                        f"kind 'comparison' averages row pairs and needs at least "
                        f"{MIN_COMPARISON_HEIGHT} rows, got {height}",
                    )
        if kind == "gates" and self.gates is not None:
            replicas = self.gates.replicas
            for name, columns in (("columns", self.columns), ("quick.columns", self.quick.columns)):
                if min(columns, self.columns) < replicas:
                    raise _fail(
                        name,
                        f"must be at least gates.replicas = {replicas} (each replica runs "
                        f"columns // replicas columns), got {min(columns, self.columns)}",
                    )
        if kind in _AUTOMATON_KINDS:
            for profile in self.profiles:
                steps = self.run_steps(profile)
                if not steps < _core.MAX_STEPS:
                    raise _fail(
                        "k",
                        f"k = {self.k:g} makes a run of {steps:.3g} steps for {profile!r} "
                        "(τ · 2 height / k), more than a run can take (2**63 - 1); raise k or "
                        "lower tau_max",
                    )

    def steps_for(self, tau: float) -> float:
        """Automaton half-steps that make ``tau`` at this scene's height and k (unrounded)."""
        return tau * 2 * self.height / self.k

    def run_steps(self, profile: str) -> float:
        """Half-steps of this scene's run with ``profile`` (a float: it may be huge or inf)."""
        # Without tau_max a run lasts the seed script's length, in units of t_c (τ = 1).
        tau = self.tau_max if self.tau_max is not None else _core.seed_run_length(profile)
        return self.steps_for(tau)

    def _check_kind(self) -> None:
        kind = self.kind
        if kind == "gates" and self.gates is None:
            raise _fail("gates", "kind 'gates' needs a [gates] table")
        if kind != "gates" and self.gates is not None:
            raise _fail("gates", f"is only used by kind 'gates', not {kind!r}")
        if kind in ("continuum", "comparison") and self.continuum is None:
            raise _fail("continuum", f"kind {kind!r} needs a [continuum] table")
        if kind == "evolution" and self.continuum is not None:
            raise _fail("continuum", "is not used by kind 'evolution'")
        if self.gates is not None and not isinstance(self.gates, GateSpec):
            raise _fail("gates", "must be a GateSpec")
        if self.continuum is not None and not isinstance(self.continuum, ContinuumSpec):
            raise _fail("continuum", "must be a ContinuumSpec")
        if not isinstance(self.quick, QuickSpec):
            raise _fail("quick", "must be a QuickSpec")
        extras = {
            "surfaces": self.surfaces,
            "slices_at": self.slices_at,
            "profiles_at": self.profiles_at,
            "show_frequency": self.show_frequency,
        }
        if kind != "evolution":
            for key, value in extras.items():
                if value:
                    raise _fail(key, f"is only used by kind 'evolution', not {kind!r}")

    @property
    def panels(self) -> tuple[tuple[str, float], ...]:
        """The (profile, φ0) pairs, one per panel, as ``combine`` says (empty for ``"gates"``)."""
        if self.combine == "pairs":
            return tuple(zip(self.profiles, self.phi0, strict=True))
        return tuple((p, phi0) for p in self.profiles for phi0 in self.phi0)

    def sized(self, quick: bool) -> Scene:
        """This scene at ``--quick`` sizes (itself when ``quick`` is False)."""
        if not quick:
            return self
        continuum = self.continuum
        if continuum is not None:
            continuum = ContinuumSpec(
                cells=min(continuum.map_cells, self.quick.cells),
                scheme=continuum.scheme,
                closures=continuum.closures,
            )
        changes = {f.name: getattr(self, f.name) for f in fields(self)}
        changes.update(continuum=continuum)
        if self.kind != "continuum":
            changes.update(
                height=min(self.height, self.quick.height),
                columns=min(self.columns, self.quick.columns),
            )
        return Scene(**changes)
