"""The scene kinds: one registry entry per kind, read by every part of the scene machinery.

A :class:`SceneKind` holds everything that differs between kinds: what its figure shows, the
top-level keys it accepts and requires, its own checks, its renderer and its report section.
The loader, :class:`~kinsieve.scenes.Scene`'s checks, :func:`~kinsieve.scenes.render`,
:func:`~kinsieve.scenes.write_report`, ``kinsieve scene template|reference`` and
``docs/scenes.md`` all read :data:`REGISTRY`, so a new kind is one new entry (with its renderer
and report function, and any new key as a :class:`~kinsieve.scenes.Scene` field).

The meaning, TOML type and default of each key are the :class:`~kinsieve.scenes.Scene` field's
(:mod:`kinsieve.scenes.model`); this module says which kinds use it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import automaton, continuum, exact
from ..spec import RunSpec
from ._checks import fail
from .comparison import render_comparison
from .continuum_shocks import render_continuum
from .evolution import render_evolution
from .gate_race import render_gate_race
from .mixture import REPLICAS, render_mixture
from .remixing import render_remixing
from .tables import comparison_table, gate_tables, mixture_table, panel_table, remixing_table

if TYPE_CHECKING:
    from ._context import RunContext
    from .model import Scene

#: Rows a comparison needs: two row pairs at least, so its maps are two-dimensional.
MIN_COMPARISON_HEIGHT = 4

#: Keys of every kind: what is drawn, from which profiles, at which k, for how long.
_COMMON = ("name", "title", "kind", "profiles", "k", "tau_max", "records", "seed", "thesis")
#: Keys of the kinds that draw one panel per (profile, φ0).
_PANELS = ("phi0", "combine")
#: Keys of the kinds that run the automaton.
_AUTOMATON = ("height", "columns")
_REQUIRED = ("name", "title", "kind", "profiles")


@dataclass(frozen=True)
class SceneKind:
    """One scene kind.

    Attributes
    ----------
    name : str
        The ``kind`` value.
    shows : str
        What its figure shows (for the meaning of the ``kind`` key).
    keys : tuple of str
        Top-level keys it accepts (fields of :class:`~kinsieve.scenes.Scene`); every other
        key must be left at its default.
    required : tuple of str
        Those of ``keys`` that a scene must give.
    checks : tuple of callables
        Its own rules, each ``check(scene)`` raising a :class:`~kinsieve.scenes.SceneError`,
        run after every key has passed its own check.
    render : callable
        ``render(context)`` -> (figure, arrays, numbers, differences).
    report : callable
        ``report(numbers, defined)`` -> the Markdown lines of its section of ``report.md``
        (``defined``: the table columns already defined in the report, extended).
    """

    name: str
    shows: str
    keys: tuple[str, ...]
    required: tuple[str, ...]
    checks: tuple[Callable[[Scene], None], ...]
    render: Callable[[RunContext], Any]
    report: Callable[[dict[str, Any], set[str]], list[str]]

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
    at τ = 0: remixing only with the mean-field closure, a sieve other than all ones only with
    ``"godunov"``)."""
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
        if min(columns, scene.columns) < REPLICAS:
            raise fail(
                name,
                f"kind {scene.kind!r} splits the ensemble into {REPLICAS} replicas (their "
                f"spread gives the standard errors) and needs at least {REPLICAS} columns, "
                f"got {min(columns, scene.columns)}",
            )


#: Every scene kind, by name, in the order of the reference.
REGISTRY: dict[str, SceneKind] = {
    kind.name: kind
    for kind in (
        SceneKind(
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
            render=render_evolution,
            report=panel_table,
        ),
        SceneKind(
            name="gates",
            shows="gate race",
            keys=(*_COMMON, *_AUTOMATON, "gates", "continuum", "quick"),
            required=(*_REQUIRED, "gates"),
            checks=(_check_replicas, _check_run_length),
            render=render_gate_race,
            report=gate_tables,
        ),
        SceneKind(
            name="continuum",
            shows="continuum solutions with the closed-form shocks",
            keys=(*_COMMON, *_PANELS, "continuum", "quick"),
            required=(*_REQUIRED, "phi0", "continuum"),
            checks=(_check_pairs,),
            render=render_continuum,
            report=panel_table,
        ),
        SceneKind(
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
            render=render_comparison,
            report=comparison_table,
        ),
        SceneKind(
            name="remixing",
            shows="steady remixing profiles against the exact stationary state and Gray–Chugunov",
            keys=(*_COMMON, *_PANELS, "remixes", *_AUTOMATON, "quick"),
            required=(*_REQUIRED, "phi0", "remixes"),
            checks=(_check_constant_f, _check_one_panel, _check_run_length, _check_remixes),
            render=render_remixing,
            report=remixing_table,
        ),
        SceneKind(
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
            render=render_mixture,
            report=mixture_table,
        ),
    )
}

#: The kind names.
KINDS = tuple(REGISTRY)


def scene_kind(name: str) -> SceneKind:
    """The registry entry of kind ``name`` (a ValueError naming the kinds when unknown)."""
    try:
        return REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"kind must be one of {', '.join(map(repr, KINDS))}; got {name!r}"
        ) from None
