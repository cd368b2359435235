"""Scenes as TOML files: strict loading, writing, the key reference and templates.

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
optionally ``"gates"``) take the fields of :class:`GatesTable` and :class:`ContinuumTable`.
Which keys each kind accepts and requires come from its schema in
:data:`kinsieve.scenes.model.KIND_SCHEMAS`, their types, defaults and meanings from the key
fields of :mod:`kinsieve.scenes.model`; :func:`reference` and :func:`template` print both.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import Field, fields
from pathlib import Path
from typing import Any

from .model import (
    KIND_SCHEMAS,
    KINDS,
    TABLE_KEYS,
    ContinuumTable,
    GatesTable,
    QuickTable,
    Scene,
    SceneError,
    key_default,
    kind_schema,
    scene_keys,
)

_TABLES: dict[str, type] = dict(
    zip(TABLE_KEYS, (GatesTable, ContinuumTable, QuickTable), strict=True)
)
#: Top-level keys each kind accepts, in the reference's order (field order).
KIND_KEYS: dict[str, tuple[str, ...]] = {
    kind: tuple(f.name for f in scene_keys(Scene, kind)) for kind in KINDS
}
_ALL_KEYS = tuple(f.name for f in fields(Scene))
#: Keys every scene needs, whatever its kind (the kind decides the rest).
_ALWAYS_REQUIRED = tuple(
    name for name in _ALL_KEYS if all(name in kind.required for kind in KIND_SCHEMAS.values())
)


def _allowed(keys: tuple[str, ...]) -> str:
    return ", ".join(sorted(keys))


def from_dict(data: dict[str, Any], *, source: str = "scene") -> Scene:
    """Build a :class:`Scene` from a parsed TOML document.

    Raises
    ------
    SceneError
        On missing, unknown or ill-typed keys. Every missing and unknown key is named in one
        error, with the allowed keys; then the first bad value is named with what it accepts.
    """
    if not isinstance(data, dict):
        raise SceneError(f"{source}: a scene must be a table of keys, got {type(data).__name__}")
    problems = _key_problems(data)
    if problems:
        raise SceneError(f"{source}: " + "; ".join(problems))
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


def _key_problems(data: dict[str, Any]) -> list[str]:
    """Every missing, unknown or misplaced key of ``data``, each as ``"key: why"``."""
    kind = data.get("kind")
    known = isinstance(kind, str) and kind in KINDS
    problems = []
    if "kind" in data and not known:
        problems.append(f"kind: must be one of {', '.join(map(repr, KINDS))}; got {kind!r}")
    allowed = KIND_KEYS[str(kind)] if known else _ALL_KEYS
    required = (
        [name for name in _ALL_KEYS if name in KIND_SCHEMAS[str(kind)].required] if known else []
    )
    missing = [k for k in (required if known else _ALWAYS_REQUIRED) if k not in data]
    if missing:
        names = ", ".join(f"{k!r} (a [{k}] table)" if k in _TABLES else repr(k) for k in missing)
        problems.append(f"missing required key{'s' if len(missing) > 1 else ''} {names}")
    unknown = f"unknown key of kind {kind!r}" if known else "unknown key"
    misplaced = [
        f"{key}: {f'not used by kind {kind!r}' if key in _ALL_KEYS else unknown}"
        for key in data
        if key not in allowed
    ]
    if misplaced:
        problems += [*misplaced, f"allowed keys: {_allowed(allowed)}"]
    for key, spec in _TABLES.items():
        if key in data and key in allowed:
            problems += _table_problems(key, data[key], spec)
    return problems


def _table_problems(key: str, value: Any, spec: type) -> list[str]:
    names = tuple(f.name for f in fields(spec))
    if not isinstance(value, dict):
        return [f"{key}: must be a table with keys {_allowed(names)}, got {value!r}"]
    unknown = [f"{key}.{sub}: unknown key" for sub in value if sub not in names]
    return [*unknown, f"allowed keys: {_allowed(names)}"] if unknown else []


def _table(key: str, value: dict[str, Any], source: str) -> Any:
    converted = {k: tuple(v) if isinstance(v, list) else v for k, v in value.items()}
    try:
        return _TABLES[key](**converted)
    except SceneError as err:
        raise SceneError(f"{source}: {err}") from None


def loads(text: str, *, source: str = "scene") -> Scene:
    """Parse a scene from TOML text (see :func:`from_dict` for the errors)."""
    if not isinstance(text, str):
        raise SceneError(f"{source}: a scene must be TOML text, got {type(text).__name__}")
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
        A TOML file (UTF-8 text).

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        When the file is not a valid scene, or not UTF-8 text (the message starts with the file
        name).
    OSError
        When the file cannot be read.
    """
    from .._io import read_toml_text

    path = Path(path)
    return loads(read_toml_text(path, "scene", SceneError), source=path.name)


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
            table = {f.name: getattr(value, f.name) for f in fields(value)}
            out[key] = {name: _plain(v) for name, v in table.items() if v is not None}
        else:
            out[key] = _plain(value)
    return out


def _plain(value: Any) -> Any:
    """Tuples (a sieve's rows too) as lists."""
    return [_plain(v) for v in value] if isinstance(value, tuple) else value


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


def _required(entry: Field, kind: str) -> bool:
    """Whether a scene of ``kind`` must give ``entry`` (``kind`` "" for a table's keys)."""
    return kind in KIND_SCHEMAS and entry.name in KIND_SCHEMAS[kind].required


def _default_text(entry: Field, kind: str) -> str:
    if _required(entry, kind):
        return "required"
    if entry.metadata["default_text"]:
        return entry.metadata["default_text"]
    return f"`{_toml_value(_plain(key_default(entry)))}`"


def _reference_rows(entries: tuple[Field, ...], kind: str) -> list[str]:
    rows = ["| key | type | default | meaning |", "|---|---|---|---|"]
    rows += [
        f"| `{f.name}` | {f.metadata['type']} | {_default_text(f, kind)} | {f.metadata['doc']} |"
        for f in entries
    ]
    return rows


def reference() -> str:
    """The key reference of every kind and table, as Markdown (the body of the documentation's
    scene key page).

    Generated from the kinds' schemas and the key fields (:mod:`kinsieve.scenes.model`), so it
    lists exactly the keys the loader accepts.
    """
    lines: list[str] = []
    for kind in KINDS:
        lines += [f'### kind = "{kind}"', "", *_reference_rows(scene_keys(Scene, kind), kind), ""]
    for name, spec in _TABLES.items():
        lines += [f"### [{name}]", "", *_reference_rows(scene_keys(spec), ""), ""]
    return "\n".join(lines)


def template(kind: str) -> str:
    """A commented scene file of ``kind`` listing every key it accepts; it loads as it is.

    Required keys hold an example value, optional ones their default (commented out where the
    default cannot be written in TOML).
    """
    kind_schema(kind)  # an unknown kind is a ValueError naming the kinds
    lines = [
        f"# A kinsieve scene of kind {kind!r}: every key it accepts, with its type and meaning.",
        "# Run it with: kinsieve run FILE --out DIR (every key: kinsieve scene reference).",
    ]
    tables = []
    for entry in scene_keys(Scene, kind):
        if entry.name in _TABLES:
            tables.append(entry)
            continue
        lines += ["", *_comment(entry, kind), _template_line(entry, kind)]
    for entry in tables:
        lines += ["", *_comment(entry, kind), f"[{entry.name}]"]
        for sub in scene_keys(_TABLES[entry.name]):
            lines += [*_comment(sub, ""), _template_line(sub, "")]
    return "\n".join(lines) + "\n"


def _template_line(entry: Field, kind: str) -> str:
    """``key = value``: the kind itself, an example of a required key, else the default
    (an example, commented out, where the default is None)."""
    if entry.name == "kind":
        return f"kind = {_toml_value(kind)}"
    meta = entry.metadata
    if _required(entry, kind):
        return f"{entry.name} = {_toml_value(meta['example'])}"
    if key_default(entry) is None:
        return f"# {entry.name} = {_toml_value(meta['example'])}"
    return f"{entry.name} = {_toml_value(_plain(key_default(entry)))}"


def _comment(entry: Field, kind: str) -> list[str]:
    import textwrap

    meta = entry.metadata
    default = _default_text(entry, kind).strip("`")
    text = (
        f"{meta['doc']} ({meta['type']}; {'' if default == 'required' else 'default: '}{default})"
    )
    return textwrap.wrap(text, 92, initial_indent="# ", subsequent_indent="# ")
