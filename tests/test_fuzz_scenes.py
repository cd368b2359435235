"""A bounded fuzz of the scene loader: every document is a Scene or a SceneError.

Documents are built from the real keys (top level and tables) with values of every TOML type,
right and wrong, plus random text and random bytes. Whatever comes in, the loader returns a
:class:`~kinsieve.scenes.Scene` or raises a :class:`~kinsieve.scenes.SceneError` (a
ValueError) with a one-line, non-empty message; never another exception.
"""

from __future__ import annotations

import datetime as dt
import math
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kinsieve import PROFILE_NAMES, scenes
from kinsieve.scenes import model

FUZZ = settings(
    max_examples=300,
    derandomize=True,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)

_TABLES = {
    "gates": scenes.GatesTable,
    "continuum": scenes.ContinuumTable,
    "quick": scenes.QuickTable,
}
_WORDS = (*model.KINDS, *PROFILE_NAMES, *model.COMBINES, "godunov", "weno5", "automaton", "x")

scalars = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.sampled_from([0, 1, 2, 3, 4, 7, 8, 20, 64, 2**62]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, 0.3, 0.5, 1.0, 1e-300, 5e-324, 1e11, -0.5, 1.5]),
    st.sampled_from(_WORDS),
    st.text(max_size=12),
    st.dates(min_value=dt.date(1, 1, 1)),
)
values = st.one_of(
    scalars,
    st.lists(scalars, max_size=4),
    st.lists(st.lists(scalars, max_size=2), max_size=2),
    st.dictionaries(st.text(max_size=5), scalars, max_size=2),
)


_BASES = {kind: scenes.to_dict(scenes.loads(scenes.template(kind))) for kind in model.KINDS}
_KEYS = [f.name for f in model.scene_keys(scenes.Scene)] + ["observables", "colour"]
_SUBKEYS = sorted({f.name for spec in _TABLES.values() for f in model.scene_keys(spec)})


@st.composite
def documents(draw) -> dict:
    """A valid document of a random kind with keys replaced, removed, added, and table keys
    changed, so that outcomes range from valid scenes to every kind of error."""
    data = {
        k: dict(v) if isinstance(v, dict) else v
        for k, v in draw(st.sampled_from(list(_BASES.values()))).items()
    }
    for key in draw(st.lists(st.sampled_from(_KEYS), max_size=3)):
        data[key] = draw(values)
    for key in draw(st.lists(st.sampled_from(sorted(data)), max_size=1)):
        data.pop(key, None)
    for table in [k for k in _TABLES if isinstance(data.get(k), dict)]:
        own = [f.name for f in model.scene_keys(_TABLES[table])]
        subkeys = st.one_of(st.sampled_from(own), st.sampled_from([*_SUBKEYS, "unknown"]))
        for sub in draw(st.lists(subkeys, max_size=1)):
            data[table][sub] = draw(st.one_of(scalars, st.lists(scalars, max_size=3)))
    return data


def _outcome(load, *args, **kwargs) -> None:
    try:
        result = load(*args, **kwargs)
    except scenes.SceneError as err:
        message = str(err)
        assert message.strip()
        assert "\n" not in message
        return
    assert isinstance(result, scenes.Scene)


@FUZZ
@given(documents())
def test_documents_of_real_keys_are_a_scene_or_a_scene_error(data):
    _outcome(scenes.from_dict, data, source="fuzz.toml")


@FUZZ
@given(documents())
def test_documents_written_as_toml_are_a_scene_or_a_scene_error(data):
    _outcome(scenes.loads, _toml(data), source="fuzz.toml")


@FUZZ
@given(st.text(max_size=200))
def test_random_text_is_a_scene_or_a_scene_error(text):
    _outcome(scenes.loads, text)


@FUZZ
@given(st.binary(max_size=200))
def test_random_bytes_are_a_scene_or_a_scene_error(raw):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzz.toml"
        path.write_bytes(raw)
        _outcome(scenes.load, path)


def test_a_valid_document_survives_the_fuzz_writer():
    text = scenes.dumps(scenes.builtin("fig4_12"))
    assert scenes.loads(text) == scenes.builtin("fig4_12")


def _toml(data: dict) -> str:
    """A TOML document of ``data``: scalars and lists at the top, one level of tables."""
    plain = [f"{_key(k)} = {_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    tables = [
        f"[{_key(k)}]\n" + "".join(f"{_key(sub)} = {_value(x)}\n" for sub, x in v.items())
        for k, v in data.items()
        if isinstance(v, dict)
    ]
    return "\n".join(plain) + "\n" + "\n".join(tables)


def _key(key: str) -> str:
    return _string(key)


def _string(text: str) -> str:
    escaped = "".join(c if c.isprintable() and c not in '"\\' else f"\\u{ord(c):04x}" for c in text)
    return f'"{escaped}"'


def _value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, dt.date):
        return value.isoformat()
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(type(value))
