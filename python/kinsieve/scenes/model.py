"""The scene model: one declared study, validated when it is built.

A scene names what to model (profiles, φ0 values, sizes, run length) and the observables it
needs (profiles at chosen τ, slices at chosen ζ, gate curves, a continuum comparison). The
renderer runs only that: profiles recorded at the plot's resolution, runs that stop when the
answer is known.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, fields

from ..profiles import PROFILE_NAMES

#: Figure kinds, each with its own renderer and layout.
KINDS = ("evolution", "gates", "continuum", "comparison")
SCHEMES = ("godunov", "muscl", "weno5")
CLOSURES = ("mean_field", "automaton")
#: Records kept per run: enough for a smooth contour, far fewer than the steps.
DEFAULT_RECORDS = 300
_NAME = re.compile(r"^[a-z0-9][a-z0-9_]*$")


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
    """Gate curves of a scene (thesis Fig. 4.12).

    Attributes
    ----------
    heights : tuple of float
        Gate heights d in [0, 1].
    contaminant : float
        Thickness of the contaminant layer, in (0, 1).
    passed : float
        Fraction of the contaminant that must be past a gate, in (0, 1].
    replicas : int
        Independent automaton runs per curve (their spread gives the standard error); each
        uses ``columns // replicas`` columns.
    continuum : bool
        Also draw the continuum's gate curves (closures from the scene's ``continuum``).
    """

    heights: tuple[float, ...] = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
    contaminant: float = 0.1
    passed: float = 0.9
    replicas: int = 8
    continuum: bool = True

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
    """The continuum solutions a scene needs.

    Attributes
    ----------
    cells : int
        Finite-volume cells.
    scheme : str
        ``"godunov"``, ``"muscl"`` or ``"weno5"``.
    closures : tuple of str
        Flux closures to solve with, each drawn in its own row: ``"mean_field"`` (the thesis's
        φ(1-φ)) and/or ``"automaton"`` (the automaton's exact current).
    """

    cells: int = 400
    scheme: str = "godunov"
    closures: tuple[str, ...] = ("automaton", "mean_field")

    def __post_init__(self) -> None:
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

    height: int = 100
    columns: int = 2000
    cells: int = 200

    def __post_init__(self) -> None:
        _check_int("quick.height", self.height, 2)
        _check_int("quick.columns", self.columns, 1)
        _check_int("quick.cells", self.cells, 4)
        if self.height % 2:
            raise _fail("quick.height", f"must be even (rows are paired), got {self.height}")


@dataclass(frozen=True)
class Scene:
    """One declared study and the figure that shows it.

    Attributes
    ----------
    name : str
        File stem of the outputs: lower-case letters, digits and ``_``.
    title : str
        Figure title.
    kind : str
        ``"evolution"`` (automaton φ(τ, ζ) panels), ``"gates"`` (gate race),
        ``"continuum"`` (continuum solutions with the closed-form shocks) or
        ``"comparison"`` (automaton against continuum, and their difference).
    profiles : tuple of str
        Shear profiles (built-in names). With ``phi0`` they form the panels: equal lengths are
        paired, a single entry of either is repeated.
    phi0 : tuple of float
        Initial fractions of small particles (not used by ``"gates"``).
    k : float
        Frequency scale in (0, 1].
    height, columns : int
        Automaton lattice (height even). Not used by ``"continuum"``.
    tau_max : float or None
        Run length in τ; None uses the seed script's run length for each profile.
    records : int
        Profiles kept per run (the plot's resolution).
    seed : int or None
        Base seed; None takes the command's ``--seed``.
    thesis : str
        What the thesis says about this figure (quoted in the report).
    surfaces : bool
        Add a row of 3-D surfaces (Fig. 4.10).
    slices_at : tuple of float
        Heights ζ at which φ(τ) is drawn beside the contours (Fig. 4.11).
    profiles_at : tuple of float
        Times τ at which φ(ζ) is drawn beside the contours.
    show_frequency : bool
        Add the velocity u(ζ) and frequency f(ζ) panels of the first profile (Fig. 4.5 A, B).
    gates : GateSpec or None
        Gate curves (required by ``"gates"``, not allowed elsewhere).
    continuum : ContinuumSpec or None
        Continuum solutions (required by ``"continuum"`` and ``"comparison"``; optional for
        ``"gates"``; not allowed for ``"evolution"``).
    quick : QuickSpec
        Sizes for ``--quick``.
    """

    name: str
    title: str
    kind: str
    profiles: tuple[str, ...]
    phi0: tuple[float, ...] = ()
    k: float = 0.5
    height: int = 200
    columns: int = 4000
    tau_max: float | None = None
    records: int = DEFAULT_RECORDS
    seed: int | None = None
    thesis: str = ""
    surfaces: bool = False
    slices_at: tuple[float, ...] = ()
    profiles_at: tuple[float, ...] = ()
    show_frequency: bool = False
    gates: GateSpec | None = None
    continuum: ContinuumSpec | None = None
    quick: QuickSpec = field(default_factory=QuickSpec)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise _fail(
                "name",
                f"must be lower-case letters, digits and '_' (a file stem), got {self.name!r}",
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
        phi0 = tuple(
            _check_fraction(f"phi0[{i}]", v) for i, v in enumerate(_check_tuple("phi0", self.phi0))
        )
        object.__setattr__(self, "phi0", phi0)
        if self.kind == "gates":
            if phi0:
                raise _fail("phi0", "is not used by kind 'gates' (set gates.contaminant)")
        else:
            if not phi0:
                raise _fail("phi0", f"kind {self.kind!r} needs at least one initial fraction")
            if len(profiles) > 1 and len(phi0) > 1 and len(profiles) != len(phi0):
                raise _fail(
                    "phi0",
                    f"has {len(phi0)} entries for {len(profiles)} profiles; give one, or one "
                    "per profile",
                )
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
            if self.seed >= 2**64:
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
        """The (profile, φ0) pairs, one per panel (empty for ``"gates"``)."""
        if not self.phi0:
            return ()
        n = max(len(self.profiles), len(self.phi0))
        profiles = self.profiles * n if len(self.profiles) == 1 else self.profiles
        phi0 = self.phi0 * n if len(self.phi0) == 1 else self.phi0
        return tuple(zip(profiles, phi0, strict=True))

    def sized(self, quick: bool) -> Scene:
        """This scene at ``--quick`` sizes (itself when ``quick`` is False)."""
        if not quick:
            return self
        continuum = self.continuum
        if continuum is not None:
            continuum = ContinuumSpec(
                cells=min(continuum.cells, self.quick.cells),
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
