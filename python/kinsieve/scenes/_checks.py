"""The scene's error type, and the API's argument checks applied to scene keys.

A scene key is checked by the same function of :mod:`kinsieve._validate` that checks the API
parameter it becomes, so a scene and a call accept exactly the same values. Its error is
re-raised as a :class:`SceneError` that names the key (``gates.replicas: must be at least 2,
got 1``); the loader adds the file name in front.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

from .. import _validate

T = TypeVar("T")


class SceneError(ValueError):
    """A scene that cannot be run; the message names the key and what it accepts."""


def fail(key: str, message: str) -> SceneError:
    """The error of ``key``: ``"key: message"``."""
    return SceneError(f"{key}: {message}")


def checked(key: str, check: Callable[..., T], value: object, **options: object) -> T:
    """``check(key, value, **options)`` (a :mod:`kinsieve._validate` check), with its error as
    a :class:`SceneError` naming ``key``."""
    try:
        return check(key, value, **options)
    except (TypeError, ValueError) as err:
        # the package's messages start "key ...", the core's "key: ..."
        raise fail(key, str(err).removeprefix(f"{key}: ").removeprefix(f"{key} ")) from None


def integer(key: str, value: object, minimum: int) -> int:
    """An integer key of at least ``minimum`` (:func:`kinsieve._validate.integer`)."""
    return checked(key, _validate.integer, value, minimum=minimum)


def size(key: str, value: object, minimum: int) -> int:
    """A size key (rows, columns, cells) the core can address (:func:`kinsieve._validate.size`)."""
    return checked(key, _validate.size, value, minimum=minimum)


def rows(key: str, value: object) -> int:
    """Automaton rows: a size of at least 2, and even, since rows are averaged in pairs."""
    height = size(key, value, 2)
    if height % 2:
        raise fail(key, f"must be even (rows are paired), got {height}")
    return height


def fraction(key: str, value: object, *, open_low: bool = False, open_high: bool = False) -> float:
    """A number in [0, 1], either end open (:func:`kinsieve._validate.fraction`)."""
    return checked(key, _validate.fraction, value, open_low=open_low, open_high=open_high)


def choice(key: str, value: object, allowed: tuple[str, ...]) -> str:
    """One of ``allowed`` (:func:`kinsieve._validate.choice`)."""
    return checked(key, _validate.choice, value, allowed=allowed)


def flag(key: str, value: object) -> bool:
    """A real boolean (:func:`kinsieve._validate.flag`)."""
    return checked(key, _validate.flag, value)


def positive(key: str, value: object, *, strict: bool = True) -> float:
    """A finite number above 0 (or at least 0) (:func:`kinsieve._validate.positive`)."""
    return checked(key, _validate.positive, value, strict=strict)


def seed(key: str, value: object) -> int:
    """A seed in [0, 2**64) (:func:`kinsieve._validate.seed`; None is left to the caller)."""
    return checked(key, lambda _, v: _validate.seed(v), value)


def listed(key: str, value: object) -> tuple:
    """A list (or tuple) key as a tuple; a string is not a list of its letters."""
    if isinstance(value, str) or not isinstance(value, list | tuple):
        raise fail(key, f"must be a list, got {value!r}")
    return tuple(value)


def text(key: str, value: object) -> str:
    """A string key."""
    if not isinstance(value, str):
        raise fail(key, f"must be a string, got {value!r}")
    return value
