"""The scene schema: one declared study, its keys and each kind's rules, checked when it is
built (no renderer: those are paired with the kinds in :mod:`kinsieve.scenes.render`).

A scene names what to model (profiles, φ0 values, sizes, run length) and, through its kind and
kind-specific keys, what to measure (profiles at chosen τ, slices at chosen ζ, gate curves, a
continuum comparison). There is no separate list of observables: each kind records exactly what
its figure draws, at the plot's resolution, in runs that stop when the answer is known.

Every key is a dataclass field below, whose metadata give its TOML type, its meaning and how
to show its default; which kinds accept and require it, and every rule that depends on the kind,
are the kind's entry in :data:`KIND_SCHEMAS`, below. The loader, the key reference
(``kinsieve scene reference``, and the documentation's scene key page) and
``kinsieve scene template`` are all generated from the two. Each key's value is checked by
the :mod:`kinsieve._validate` check of the API parameter it becomes.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import MISSING, Field, dataclass, field, fields
from typing import Any

import numpy as np

from .. import _core, _validate, automaton, continuum, exact
from ..chute import LAWS, ChuteSpec
from ..continuum import CLOSURES, SCHEMES
from ..profiles import PROFILE_NAMES
from ..spec import RunSpec
from ..velocity import VELOCITY_NAMES
from . import _checks as check
from ._checks import SceneError, fail

__all__ = [
    "KINDS",
    "KIND_SCHEMAS",
    "ContinuumTable",
    "GatesTable",
    "KindSchema",
    "QuickTable",
    "Scene",
    "SceneError",
    "key",
    "key_default",
    "kind_schema",
    "scene_keys",
]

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
_NAME = re.compile(r"^[a-z0-9][a-z0-9_]*$")
#: Keys that hold a table (a GatesTable, ContinuumTable or QuickTable).
TABLE_KEYS = ("gates", "continuum", "quick")


def key(
    doc: str,
    toml_type: str,
    *,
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
        "default_text": default_text,
        "example": example,
    }
    if default_factory is not MISSING:
        return field(default_factory=default_factory, metadata=metadata)
    return field(default=default, metadata=metadata)


def scene_keys(spec: type, kind: str | None = None) -> tuple[Field, ...]:
    """The key entries (fields) of ``spec``; for :class:`Scene` and a ``kind``, those that kind
    accepts (:attr:`KindSchema.keys`), in field order."""
    entries = fields(spec)
    if kind is None:
        return entries
    accepted = kind_schema(kind).keys
    return tuple(f for f in entries if f.name in accepted)


def scene_kind_checked(name: object) -> KindSchema:
    """The schema of the ``kind`` key's value, or a SceneError naming the kinds."""
    return check.checked("kind", lambda _, v: kind_schema(v), name)


def key_default(entry: Field) -> Any:
    """The default value of a key entry."""
    if entry.default_factory is not MISSING:
        return entry.default_factory()
    return entry.default


@dataclass(frozen=True)
class GatesTable:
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
        heights = check.listed("gates.heights", self.heights)
        if not heights:
            raise fail("gates.heights", "needs at least one gate height")
        checked = tuple(check.fraction(f"gates.heights[{i}]", d) for i, d in enumerate(heights))
        object.__setattr__(self, "heights", checked)
        check.fraction("gates.contaminant", self.contaminant, open_low=True, open_high=True)
        check.fraction("gates.passed", self.passed, open_low=True)
        check.integer("gates.replicas", self.replicas, 2)
        check.flag("gates.continuum", self.continuum)


@dataclass(frozen=True)
class ContinuumTable:
    """The continuum solutions a scene needs (the ``[continuum]`` table; keys in the metadata)."""

    cells: int | None = key(
        f"Finite-volume cells. Unset: {MAP_CELLS} for continuum maps, and gate races converge "
        "the grid of each gate time (kinsieve.gate_times' default) instead of fixing it.",
        "integer ≥ 4",
        default=None,
        default_text=f"unset ({MAP_CELLS} for maps, converged for gates)",
        example=MAP_CELLS,
    )
    scheme: str | None = key(
        f"Finite-volume scheme: {', '.join(map(repr, SCHEMES))}. Unset: the continuum's own "
        "default (kinsieve.continuum.default_scheme), as for kinsieve.continuum.solve.",
        "string",
        default=None,
        default_text="unset (the continuum's default)",
        example="weno5",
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
            check.size("continuum.cells", self.cells, 4)
        if self.scheme is not None:
            check.choice("continuum.scheme", self.scheme, SCHEMES)
        closures = check.listed("continuum.closures", self.closures)
        if not closures:
            raise fail("continuum.closures", f"needs at least one of {CLOSURES}")
        for i, c in enumerate(closures):
            check.choice(f"continuum.closures[{i}]", c, CLOSURES)
        if len(set(closures)) != len(closures):
            raise fail("continuum.closures", f"lists a closure twice: {closures}")
        object.__setattr__(self, "closures", closures)


@dataclass(frozen=True)
class QuickTable:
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
        check.rows("quick.height", self.height)
        check.size("quick.columns", self.columns, 1)
        check.size("quick.cells", self.cells, 4)


# The scene kinds: what each declares (its keys) and the rules its scenes obey.

#: Rows a comparison needs: two row pairs at least, so its maps are two-dimensional.
MIN_COMPARISON_HEIGHT = 4

#: Keys of every kind: what is drawn, from which profiles, at which k, for how long.
_COMMON = ("name", "title", "kind", "profiles", "k", "tau_max", "records", "seed", "thesis")
#: Keys of the kinds that draw one panel per (profile, φ0).
_PANELS = ("phi0", "combine")
#: Keys of the kinds that run the automaton.
_AUTOMATON = ("height", "columns")
_REQUIRED = ("name", "title", "kind", "profiles")
#: Independent automaton runs a mixture ensemble is split into; the spread of their shock
#: heights gives the standard error of the ensemble's. Each runs ``columns // MIXTURE_REPLICAS``
#: columns.
MIXTURE_REPLICAS = 8


@dataclass(frozen=True)
class KindSchema:
    """What a scene of one kind declares and must satisfy (its renderer and report section are
    paired with it in :data:`kinsieve.scenes.render.REGISTRY`).

    Attributes
    ----------
    name : str
        The ``kind`` value.
    shows : str
        What its figure shows (for the meaning of the ``kind`` key).
    keys : tuple of str
        Top-level keys it accepts (fields of :class:`Scene`); every other key must be left at
        its default.
    required : tuple of str
        Those of ``keys`` that a scene must give.
    checks : tuple of callables
        Its own rules, each ``check(scene)`` raising a :class:`SceneError`, run after every key
        has passed its own check.
    """

    name: str
    shows: str
    keys: tuple[str, ...]
    required: tuple[str, ...]
    checks: tuple[Callable[[Scene], None], ...]

    @property
    def runs_automaton(self) -> bool:
        """Whether its scenes run the automaton (and so have a height and columns)."""
        return "height" in self.keys

    @property
    def has_panels(self) -> bool:
        """Whether it draws one panel per (profile, φ0)."""
        return "phi0" in self.keys


def _check_run_length(scene: Scene) -> None:
    """Every profile's run fits in the steps a run can take (the bound and the τ-to-steps
    rule are :func:`kinsieve.automaton.steps_for_length`'s)."""
    for profile in scene.profiles:
        try:
            automaton.steps_for_length(scene.run_length(profile), scene.k, scene.height)
        except ValueError:
            raise fail(
                "k",
                f"k = {scene.k:g} makes a run of more than 2**63 - 1 steps for {profile!r} "
                "(τ · 2 height / k), more than a run can take; raise k or lower tau_max",
            ) from None


def _check_remix(scene: Scene) -> None:
    """``remix`` is what :class:`kinsieve.RunSpec` accepts for every profile at the full and
    the quick height (q in [0, 1], f + q ≤ 1 at every bond; the core's check)."""
    _check_remix_value(scene, "remix", scene.remix)


def _check_remixes(scene: Scene) -> None:
    """Each of ``remixes`` passes the check of ``remix``."""
    for i, q in enumerate(scene.remixes):
        _check_remix_value(scene, f"remixes[{i}]", q)


def _check_remix_value(scene: Scene, name: str, q: float) -> None:
    for height in sorted({scene.height, min(scene.height, scene.quick.height)}):
        for profile in scene.profiles:
            try:
                RunSpec(height, 1, profile=profile, k=scene.k, remix=q)
            except (TypeError, ValueError) as err:
                reason = str(err).removeprefix("remix").lstrip(": ")
                raise fail(name, f"{reason} (profile {profile!r}, height {height})") from None


def _check_constant_f(scene: Scene) -> None:
    """Gray & Chugunov's closed form is that of a constant f: simple shear only."""
    if scene.profiles != ("simple",):
        raise fail(
            "profiles",
            f"kind {scene.kind!r} draws the constant-f closed form and needs "
            f"profiles = ['simple'], got {list(scene.profiles)}",
        )


def _check_pairs(scene: Scene) -> None:
    """``combine = "pairs"`` needs one φ0 per profile."""
    if scene.combine == "pairs" and len(scene.profiles) != len(scene.phi0):
        raise fail(
            "phi0",
            f"has {len(scene.phi0)} entries for {len(scene.profiles)} profiles; combine = "
            "'pairs' needs one per profile (or use combine = 'grid' for every combination)",
        )


def _check_one_panel(scene: Scene) -> None:
    if len(scene.panels) != 1:
        raise fail(
            "phi0",
            f"kind {scene.kind!r} draws one profile at one φ0; got {len(scene.panels)} "
            "panels (give one profile and one phi0)",
        )


def _check_row_pairs(scene: Scene) -> None:
    """A comparison averages row pairs: at least two of them, at full and quick sizes."""
    for name, height in (("height", scene.height), ("quick.height", scene.quick.height)):
        if height < MIN_COMPARISON_HEIGHT:
            raise fail(
                name,
                f"kind 'comparison' averages row pairs and needs at least "
                f"{MIN_COMPARISON_HEIGHT} rows, got {height}",
            )


def _check_replicas(scene: Scene) -> None:
    """Each gate replica runs columns // replicas columns, at full and quick sizes."""
    assert scene.gates is not None
    replicas = scene.gates.replicas
    for name, columns in (("columns", scene.columns), ("quick.columns", scene.quick.columns)):
        if min(columns, scene.columns) < replicas:
            raise fail(
                name,
                f"must be at least gates.replicas = {replicas} (each replica runs "
                f"columns // replicas columns), got {min(columns, scene.columns)}",
            )


def _check_mixture_run(scene: Scene) -> None:
    """``fractions``, ``sieve`` and ``remix`` are what :class:`kinsieve.RunSpec` accepts for
    a mixture run at the full and the quick height (f · sieve + q ≤ 1 at every bond, and the
    number of species: the core's checks)."""
    for height in sorted({scene.height, min(scene.height, scene.quick.height)}):
        for profile in scene.profiles:
            try:
                RunSpec(
                    height,
                    1,
                    profile=profile,
                    k=scene.k,
                    remix=scene.remix,
                    fractions=scene.fractions,
                    sieve=scene.sieve,
                )
            except (TypeError, ValueError) as err:
                reason = str(err)
                name = next(
                    (key for key in ("remix", "sieve") if reason.startswith(key)), "fractions"
                )
                reason = reason.removeprefix(name).lstrip(": ")
                raise fail(name, f"{reason} (profile {profile!r}, height {height})") from None


def _check_three_sizes(scene: Scene) -> None:
    """The ternary closed form is that of three sizes."""
    if len(scene.fractions) != 3:
        raise fail(
            "fractions",
            f"kind {scene.kind!r} draws the ternary closed form and needs three fractions "
            f"(smallest first), got {len(scene.fractions)}",
        )


def _check_closed_form(scene: Scene) -> None:
    """Each closure's closed form exists for these fractions and this sieve (the checks of
    :func:`kinsieve.exact.ternary_shocks`: the sieve all ones for the exact current, layers
    that stay ordered, admissible shocks, a hyperbolic equation)."""
    sieve = None if scene.sieve is None else np.array(scene.sieve)
    for i, closure in enumerate(scene.continuum_spec.closures):
        try:
            exact.ternary_shocks(np.array(scene.fractions), sieve=sieve, closure=closure, k=scene.k)
        except ValueError as err:
            reason = str(err)
            name = "sieve" if reason.startswith("sieve") else f"continuum.closures[{i}]"
            raise fail(name, reason.removeprefix("sieve: ")) from None


def _check_continuum_takes(scene: Scene) -> None:
    """The continuum takes the scene's mixture (or φ0) and remixing with each closure and
    scheme, at the full and the quick height (:func:`kinsieve.continuum.solve`'s own checks,
    at τ = 0: the automaton's closure with remixing only where f + q ≤ 1, a sieve other than
    all ones only with ``"godunov"``)."""
    spec = scene.continuum_spec
    if scene.fractions:
        sieve = None if scene.sieve is None else np.array(scene.sieve)
        given: dict[str, Any] = {"fractions": scene.fractions, "sieve": sieve}
    elif scene.remix > 0.0:
        given = {"phi0": scene.phi0[0]}
    else:
        return  # a binary column without remixing: nothing the continuum could refuse here
    for height in sorted({scene.height, min(scene.height, scene.quick.height)}):
        for i, closure in enumerate(spec.closures):
            try:
                continuum.solve(
                    **given,
                    remix=scene.remix,
                    height=height if scene.remix > 0.0 else None,
                    profile=scene.profiles[0],
                    k=scene.k,
                    cells=4,
                    tau=0.0,
                    scheme=spec.scheme,
                    closure=closure,
                )
            except ValueError as err:
                reason = str(err).removeprefix("closure: ")
                raise fail(
                    f"continuum.closures[{i}]",
                    f"{reason} (scheme {spec.scheme!r}, height {height})",
                ) from None


def _check_mixture_replicas(scene: Scene) -> None:
    """A mixture ensemble is split into replicas of columns // replicas columns, at full and
    quick sizes."""
    for name, columns in (("columns", scene.columns), ("quick.columns", scene.quick.columns)):
        if min(columns, scene.columns) < MIXTURE_REPLICAS:
            raise fail(
                name,
                f"kind {scene.kind!r} splits the ensemble into {MIXTURE_REPLICAS} replicas (their "
                f"spread gives the standard errors) and needs at least {MIXTURE_REPLICAS} columns, "
                f"got {min(columns, scene.columns)}",
            )


def _check_chute(scene: Scene) -> None:
    """Every panel is a :class:`kinsieve.ChuteSpec` at the full and the quick height (its
    own checks: the law's fields, the slip, bond probabilities at most 1)."""
    for height in sorted({scene.height, min(scene.height, scene.quick.height)}):
        for profile, phi0 in scene.panels:
            try:
                ChuteSpec(**chute_fields(scene, profile, phi0), height=height, columns=1)
            except (TypeError, ValueError) as err:
                name = _chute_key(err)
                raise fail(name, f"{err} (velocity {profile!r}, height {height})") from None


def _chute_key(err: Exception) -> str:
    """The scene key a :class:`kinsieve.ChuteSpec` error is about: the parameter it names,
    as the scene spells it (a chute's velocities are its ``profiles``)."""
    named = getattr(err, "parameter", None)
    if named is None:
        text = str(err)
        named = "slip" if "slip" in text else "sr" if "sr " in text or "S_r" in text else None
    if named is None or named == "velocity":
        return "profiles"
    return str(named)


def chute_fields(scene: Scene, profile: str, phi0: float) -> dict[str, Any]:
    """The :class:`kinsieve.ChuteSpec` fields a chute scene's panel (``profile``, ``phi0``)
    sets (its size, seed and continuum added by the renderer)."""
    return {
        "velocity": profile,
        "law": scene.law,
        "k": scene.k,
        "sr": scene.sr,
        "phi0": phi0,
        "length": scene.length,
        "slip": scene.slip if profile == "basal_slip" else None,
    }


#: What each scene kind declares and must satisfy, by name, in the order of the reference.
KIND_SCHEMAS: dict[str, KindSchema] = {
    kind.name: kind
    for kind in (
        KindSchema(
            name="evolution",
            shows="automaton φ(τ, ζ) panels",
            keys=(
                *_COMMON,
                *_PANELS,
                *_AUTOMATON,
                "remix",
                "surfaces",
                "slices_at",
                "profiles_at",
                "show_frequency",
                "quick",
            ),
            required=(*_REQUIRED, "phi0"),
            checks=(_check_pairs, _check_run_length, _check_remix),
        ),
        KindSchema(
            name="gates",
            shows="gate race",
            keys=(*_COMMON, *_AUTOMATON, "gates", "continuum", "quick"),
            required=(*_REQUIRED, "gates"),
            checks=(_check_replicas, _check_run_length),
        ),
        KindSchema(
            name="continuum",
            shows="continuum solutions with the closed-form shocks",
            keys=(*_COMMON, *_PANELS, "continuum", "quick"),
            required=(*_REQUIRED, "phi0", "continuum"),
            checks=(_check_pairs,),
        ),
        KindSchema(
            name="comparison",
            shows="automaton against continuum, and their difference",
            keys=(*_COMMON, *_PANELS, "remix", *_AUTOMATON, "continuum", "quick"),
            required=(*_REQUIRED, "phi0", "continuum"),
            checks=(
                _check_pairs,
                _check_one_panel,
                _check_row_pairs,
                _check_run_length,
                _check_remix,
                _check_continuum_takes,
            ),
        ),
        KindSchema(
            name="remixing",
            shows="steady remixing profiles against the exact stationary state and Gray–Chugunov",
            keys=(*_COMMON, *_PANELS, "remixes", *_AUTOMATON, "quick"),
            required=(*_REQUIRED, "phi0", "remixes"),
            checks=(_check_constant_f, _check_one_panel, _check_run_length, _check_remixes),
        ),
        KindSchema(
            name="mixture",
            shows="three sizes under constant f: each fraction over (τ, ζ) with the ternary "
            "closed-form shocks, and the final layering against the continuum",
            keys=(*_COMMON, "fractions", "sieve", "remix", *_AUTOMATON, "continuum", "quick"),
            required=(*_REQUIRED, "fractions"),
            checks=(
                _check_constant_f,
                _check_three_sizes,
                _check_mixture_replicas,
                _check_run_length,
                _check_mixture_run,
                _check_closed_form,
                _check_continuum_takes,
            ),
        ),
        KindSchema(
            name="chute",
            shows="steady chute maps φ(x, z) of the automaton on rows of equal flux and of the "
            "continuum, with Gray & Thornton's closed-form shocks",
            keys=(
                *(key for key in _COMMON if key != "tau_max"),
                *_PANELS,
                *_AUTOMATON,
                "law",
                "sr",
                "slip",
                "length",
                "continuum",
                "quick",
            ),
            required=(*_REQUIRED, "phi0", "length"),
            checks=(_check_pairs, _check_chute),
        ),
    )
}

#: The kind names.
KINDS = tuple(KIND_SCHEMAS)


def kind_schema(name: str) -> KindSchema:
    """The schema of kind ``name`` (a ValueError naming the kinds when unknown)."""
    try:
        return KIND_SCHEMAS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"kind must be one of {', '.join(map(repr, KINDS))}; got {name!r}"
        ) from None


def _kinds_meaning() -> str:
    """The meaning of the ``kind`` key: every registered kind and what its figure shows."""
    named = [f"{kind.name!r} ({kind.shows})" for kind in KIND_SCHEMAS.values()]
    return f"What the figure shows: {', '.join(named[:-1])} or {named[-1]}."


@dataclass(frozen=True)
class Scene:
    """One declared study and the figure that shows it.

    Each field is a top-level scene key; its meaning, TOML type and default are the field's
    metadata, and the kinds that accept and require it are in
    :data:`KIND_SCHEMAS` (:func:`kinsieve.scenes.reference` prints them all,
    as does the documentation's scene key page). ``gates``, ``continuum`` and ``quick`` hold a
    :class:`GatesTable`, :class:`ContinuumTable` and :class:`QuickTable`.
    """

    name: str = key(
        f"File stem of the outputs: lower-case letters, digits and '_', at most "
        f"{MAX_NAME_LENGTH} characters; unique within one run.",
        "string",
        example="my_scene",
    )
    title: str = key("Figure title.", "string", example="My scene")
    kind: str = key(
        _kinds_meaning(),
        "string",
    )
    profiles: tuple[str, ...] = key(
        f"Shear profiles, from {', '.join(map(repr, PROFILE_NAMES))}.",
        "list of string",
        example=["simple"],
    )
    phi0: tuple[float, ...] = key(
        "Initial fractions of small particles, each in [0, 1]; with profiles they form the "
        "panels (see combine).",
        "list of float",
        default=(),
        example=[0.5],
    )
    combine: str = key(
        "How profiles and phi0 form the panels: 'grid' (every profile with every φ0, "
        "profiles outermost) or 'pairs' (the i-th profile with the i-th φ0; equal lengths).",
        "string",
        default="grid",
    )
    k: float = key("Frequency scale in (0, 1]: f = k g(ζ).", "float", default=0.5)
    remix: float = key(
        "Diffusive remixing q in [0, 1] (kinsieve.simulate's remix): a large particle above "
        "a small one swaps with probability q, a small one above a large one with f + q "
        "(f + q ≤ 1 on every bond); 0 is the thesis's rule. A 'comparison', 'evolution', "
        "'remixing' or 'mixture' "
        "scene solves its continuum with remixing: the rule's exact current and its own "
        "diffusion for the 'automaton' closure, D = q/(kN) for 'mean_field'.",
        "float",
        default=0.0,
    )
    remixes: tuple[float, ...] = key(
        "Remixing q of each steady profile of a 'remixing' scene (one panel per q), each in "
        "(0, 1] with f + q ≤ 1 on every bond.",
        "list of float",
        default=(),
        example=[0.1, 0.4],
    )
    fractions: tuple[float, ...] = key(
        "Fractions (x_0, …, x_{S-1}) of a mixture of S ≥ 2 sizes, smallest first, each in "
        "[0, 1] and summing to 1 (to 1e-12) (kinsieve.simulate's fractions); they replace "
        "phi0. A 'mixture' scene takes three.",
        "list of float",
        default=(),
        example=[0.3, 0.3, 0.4],
    )
    sieve: tuple[tuple[float, ...], ...] | None = key(
        "S × S sieve of the mixture (kinsieve.simulate's sieve): entry [u][l], u < l, in "
        "[0, 1] scales the swap of the smaller u above the larger l; other entries are "
        "ignored (finite). Needs fractions.",
        "list of list of float",
        default=None,
        default_text="all ones",
        example=[[1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]],
    )
    height: int = key(
        f"Automaton rows (even; at least {MIN_COMPARISON_HEIGHT} for 'comparison', which "
        "averages row pairs).",
        "integer ≥ 2",
        default=200,
    )
    columns: int = key("Automaton columns (the ensemble).", "integer ≥ 1", default=4000)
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
        default=False,
    )
    slices_at: tuple[float, ...] = key(
        "Heights ζ in [0, 1] at which φ(τ) is drawn beside the φ maps (Fig. 4.11).",
        "list of float",
        default=(),
    )
    profiles_at: tuple[float, ...] = key(
        "Times τ ≥ 0 at which φ(ζ) is drawn beside the φ maps.",
        "list of float",
        default=(),
    )
    show_frequency: bool = key(
        "Add the velocity u(ζ) and frequency f(ζ) panels of the first profile (Fig. 4.5 A, B).",
        "boolean",
        default=False,
    )
    law: str = key(
        "A 'chute' scene's percolation law (kinsieve.ChuteSpec's law): 'shear' (the thesis's "
        "S = k u′) or 'constant' (Gray & Thornton's S_r). A chute's profiles are velocity "
        f"names, from {', '.join(map(repr, VELOCITY_NAMES))}.",
        "string",
        default="shear",
    )
    sr: float | None = key(
        "Gray & Thornton's segregation number S_r > 0 of a 'chute' scene under the constant law.",
        "float > 0",
        default=None,
        default_text="unset (1 under the constant law)",
        example=1.0,
    )
    slip: float | None = key(
        "Basal slip α in [0, 1] of the velocity 'basal_slip' in a 'chute' scene.",
        "float",
        default=None,
        default_text="unset (needed with 'basal_slip')",
        example=0.5,
    )
    length: float | None = key(
        "Chute length in x, > 0 (kinsieve.ChuteSpec's length; the inlet at x = 0).",
        "float > 0",
        default=None,
        default_text="unset (a 'chute' scene needs it)",
        example=1.5,
    )
    gates: GatesTable | None = key(  # noqa: RUF009 (key is dataclasses.field)
        "Gate curves: a [gates] table (keys below).",
        "table",
        default=None,
    )
    continuum: ContinuumTable | None = key(  # noqa: RUF009 (key is dataclasses.field)
        "Continuum solutions: a [continuum] table (keys below); optional for 'gates', where "
        "it sets the continuum gate curves.",
        "table",
        default=None,
        default_text="none (for 'gates': the [continuum] defaults)",
    )
    quick: QuickTable = key(  # noqa: RUF009 (key is dataclasses.field)
        "Sizes for --quick runs: a [quick] table (keys below).",
        "table",
        default_factory=QuickTable,
        default_text="the [quick] defaults",
    )

    def __post_init__(self) -> None:
        kind = scene_kind_checked(self.kind)
        self._check_what()
        self._check_panels()
        self._check_mixture()
        self._check_run()
        self._check_drawing()
        self._check_tables()
        self._check_keys_of(kind)
        for rule in kind.checks:
            rule(self)

    def _set(self, name: str, value: object) -> None:
        """Store a checked value (a list as a tuple, an int as a float) in the frozen scene."""
        object.__setattr__(self, name, value)

    def _check_what(self) -> None:
        """What the scene is: its name, titles and profiles."""
        self._check_name()
        check.text("title", self.title)
        check.text("thesis", self.thesis)
        profiles = check.listed("profiles", self.profiles)
        # a chute's profiles are its velocities (kinsieve.velocity), shear profiles' flows and more
        names = VELOCITY_NAMES if self.kind == "chute" else PROFILE_NAMES
        if not profiles:
            raise fail("profiles", f"needs at least one of {', '.join(names)}")
        for i, p in enumerate(profiles):
            check.choice(f"profiles[{i}]", p, names)
        self._set("profiles", profiles)

    def _check_panels(self) -> None:
        phi0 = tuple(check.fraction(f"phi0[{i}]", v) for i, v in enumerate(self._list("phi0")))
        self._set("phi0", phi0)
        check.choice("combine", self.combine, COMBINES)
        remixes = self._list("remixes")
        self._set(
            "remixes",
            tuple(check.fraction(f"remixes[{i}]", q, open_low=True) for i, q in enumerate(remixes)),
        )

    def _check_mixture(self) -> None:
        """The mixture's fractions and sieve (:func:`kinsieve._validate.fractions` and
        :func:`kinsieve._validate.sieve`, the checks of the API parameters)."""
        given = self._list("fractions")
        if not given:
            self._set("fractions", ())
            if self.sieve is not None:
                raise fail("sieve", "needs fractions: give the mixture it acts on")
            return
        x = check.checked("fractions", lambda _, v: _validate.fractions(v), given)
        self._set("fractions", tuple(float(v) for v in x))
        if self.sieve is not None:
            rows = check.listed("sieve", self.sieve)
            s = check.checked("sieve", lambda _, v: _validate.sieve(v, x.size), rows)
            self._set("sieve", tuple(tuple(float(v) for v in row) for row in s))

    def _check_run(self) -> None:
        """The sizes, length and seed of the runs."""
        self._set("k", check.fraction("k", self.k, open_low=True))
        check.rows("height", self.height)
        check.size("columns", self.columns, 1)
        if self.tau_max is not None:
            self._set("tau_max", check.positive("tau_max", self.tau_max))
        check.integer("records", self.records, 2)
        if self.seed is not None:
            check.seed("seed", self.seed)
        check.choice("law", self.law, LAWS)
        for name in ("sr", "length"):
            if getattr(self, name) is not None:
                self._set(name, check.positive(name, getattr(self, name)))
        if self.slip is not None:
            self._set("slip", check.fraction("slip", self.slip))

    def _check_drawing(self) -> None:
        """The extra panels of an evolution figure."""
        check.flag("surfaces", self.surfaces)
        check.flag("show_frequency", self.show_frequency)
        slices = self._list("slices_at")
        self._set(
            "slices_at", tuple(check.fraction(f"slices_at[{i}]", v) for i, v in enumerate(slices))
        )
        times = self._list("profiles_at")
        self._set(
            "profiles_at",
            tuple(
                check.positive(f"profiles_at[{i}]", v, strict=False) for i, v in enumerate(times)
            ),
        )

    def _check_name(self) -> None:
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise fail(
                "name",
                f"must be lower-case letters, digits and '_' (a file stem), got {self.name!r}",
            )
        if len(self.name) > MAX_NAME_LENGTH:
            raise fail(
                "name",
                f"must be at most {MAX_NAME_LENGTH} characters (a file stem), got "
                f"{len(self.name)}: {self.name[:20]}...",
            )

    def _list(self, name: str) -> tuple:
        return check.listed(name, getattr(self, name))

    def _check_tables(self) -> None:
        for name, spec in (("gates", GatesTable), ("continuum", ContinuumTable)):
            value = getattr(self, name)
            if value is not None and not isinstance(value, spec):
                raise fail(name, f"must be a {spec.__name__}")
        if not isinstance(self.quick, QuickTable):
            raise fail("quick", "must be a QuickTable")

    def _check_keys_of(self, kind: KindSchema) -> None:
        """The keys ``kind`` does not accept are at their defaults; those it requires are set."""
        for entry in fields(self):
            value = getattr(self, entry.name)
            if entry.name not in kind.keys:
                if value != key_default(entry):
                    raise fail(entry.name, f"not used by kind {kind.name!r}")
            elif entry.name in kind.required and value in (None, ()):
                needs = f"a [{entry.name}] table" if entry.name in TABLE_KEYS else "a value"
                raise fail(entry.name, f"kind {kind.name!r} needs {needs}")

    def run_length(self, profile: str) -> float:
        """τ (in units of t_c) of this scene's run with ``profile``: ``tau_max``, or without it
        the seed script's run length for the profile."""
        return self.tau_max if self.tau_max is not None else _core.seed_run_length(profile)

    @property
    def panels(self) -> tuple[tuple[str, float], ...]:
        """The (profile, φ0) pairs, one per panel, as ``combine`` says (empty for ``"gates"``)."""
        if self.combine == "pairs":
            return tuple(zip(self.profiles, self.phi0, strict=True))
        return tuple((p, phi0) for p in self.profiles for phi0 in self.phi0)

    @property
    def continuum_spec(self) -> ContinuumTable:
        """The ``[continuum]`` table, or its defaults where the scene has none (optional for
        kind ``"gates"``)."""
        return self.continuum if self.continuum is not None else ContinuumTable()

    def sized(self, quick: bool) -> Scene:
        """This scene at ``--quick`` sizes (itself when ``quick`` is False)."""
        if not quick:
            return self
        continuum = self.continuum
        if continuum is not None:
            continuum = ContinuumTable(
                cells=min(continuum.map_cells, self.quick.cells),
                scheme=continuum.scheme,
                closures=continuum.closures,
            )
        changes = {f.name: getattr(self, f.name) for f in fields(self)}
        changes.update(continuum=continuum)
        if kind_schema(self.kind).runs_automaton:
            changes.update(
                height=min(self.height, self.quick.height),
                columns=min(self.columns, self.quick.columns),
            )
        return Scene(**changes)
