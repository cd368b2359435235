"""Scenes as TOML files: strict loading (unknown keys are errors) and writing.

A scene file holds the scene's keys at the top level and up to three tables::

    name = "simple_three"
    title = "Simple shear at three concentrations"
    kind = "evolution"
    profiles = ["simple"]
    phi0 = [0.3, 0.5, 0.8]
    height = 200
    columns = 4000

    [quick]
    height = 100
    columns = 1000

``[gates]`` (kind ``"gates"``) and ``[continuum]`` (kinds ``"continuum"``, ``"comparison"``,
optionally ``"gates"``) take the fields of :class:`GateSpec` and :class:`ContinuumSpec`.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import fields
from pathlib import Path
from typing import Any

from .model import ContinuumSpec, GateSpec, QuickSpec, Scene, SceneError

_TABLES = {"gates": GateSpec, "continuum": ContinuumSpec, "quick": QuickSpec}
_COMMON = ("name", "title", "kind", "profiles", "k", "records", "seed", "thesis", "quick")
_AUTOMATON = ("height", "columns", "tau_max")
#: Top-level keys each kind accepts.
KIND_KEYS: dict[str, tuple[str, ...]] = {
    "evolution": (
        *_COMMON,
        "phi0",
        *_AUTOMATON,
        "surfaces",
        "slices_at",
        "profiles_at",
        "show_frequency",
    ),
    "gates": (*_COMMON, *_AUTOMATON, "gates", "continuum"),
    "continuum": (*_COMMON, "phi0", "tau_max", "continuum"),
    "comparison": (*_COMMON, "phi0", *_AUTOMATON, "continuum"),
}
_REQUIRED = ("name", "title", "kind", "profiles")


def _allowed(keys: tuple[str, ...]) -> str:
    return ", ".join(sorted(keys))


def from_dict(data: dict[str, Any], *, source: str = "scene") -> Scene:
    """Build a :class:`Scene` from a parsed TOML document.

    Raises
    ------
    SceneError
        On a missing, unknown or ill-typed key; the message names the key and the allowed
        keys or values.
    """
    if not isinstance(data, dict):
        raise SceneError(f"{source}: a scene must be a table of keys, got {type(data).__name__}")
    for key in _REQUIRED:
        if key not in data:
            raise SceneError(f"{source}: missing required key {key!r}")
    kind = data["kind"]
    if kind not in KIND_KEYS:
        raise SceneError(
            f"{source}: kind: must be one of {', '.join(map(repr, KIND_KEYS))}; got {kind!r}"
        )
    allowed = KIND_KEYS[kind]
    all_keys = {k for keys in KIND_KEYS.values() for k in keys}
    for key in data:
        if key not in allowed:
            why = f"not used by kind {kind!r}" if key in all_keys else "unknown key"
            raise SceneError(f"{source}: {key}: {why}; allowed keys: {_allowed(allowed)}")
    values: dict[str, Any] = {}
    for key, value in data.items():
        if key in _TABLES:
            values[key] = _table(key, value, source)
        elif isinstance(value, list):
            values[key] = tuple(value)
        else:
            values[key] = value
    try:
        return Scene(**values)
    except SceneError as err:
        raise SceneError(f"{source}: {err}") from None


def _table(key: str, value: Any, source: str) -> Any:
    spec = _TABLES[key]
    names = tuple(f.name for f in fields(spec))
    if not isinstance(value, dict):
        raise SceneError(f"{source}: {key}: must be a table with keys {_allowed(names)}")
    for sub in value:
        if sub not in names:
            raise SceneError(f"{source}: {key}.{sub}: unknown key; allowed keys: {_allowed(names)}")
    converted = {k: tuple(v) if isinstance(v, list) else v for k, v in value.items()}
    try:
        return spec(**converted)
    except SceneError as err:
        raise SceneError(f"{source}: {err}") from None


def loads(text: str, *, source: str = "scene") -> Scene:
    """Parse a scene from TOML text (see :func:`from_dict` for the errors)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SceneError(f"{source}: not valid TOML: {err}") from None
    return from_dict(data, source=source)


def load(path: str | Path) -> Scene:
    """Read a scene file.

    Parameters
    ----------
    path
        A TOML file.

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        When the file is not a valid scene (the message starts with the file name).
    """
    path = Path(path)
    return loads(path.read_text(encoding="utf-8"), source=path.name)


def to_dict(scene: Scene) -> dict[str, Any]:
    """The scene's keys as plain values (lists for tuples, tables as dicts), for TOML/JSON.

    Only the keys its kind accepts are included; ``None`` values are left out.
    """
    out: dict[str, Any] = {}
    for key in KIND_KEYS[scene.kind]:
        value = getattr(scene, key)
        if value is None:
            continue
        if key in _TABLES:
            out[key] = {f.name: _plain(getattr(value, f.name)) for f in fields(value)}
        else:
            out[key] = _plain(value)
    return out


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def dumps(scene: Scene) -> str:
    """The scene as TOML text; ``loads(dumps(scene)) == scene``."""
    data = to_dict(scene)
    lines = [f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for key, table in data.items():
        if isinstance(table, dict):
            lines.append("")
            lines.append(f"[{key}]")
            lines.extend(f"{k} = {_toml_value(v)}" for k, v in table.items())
    return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} {value!r} to TOML")
