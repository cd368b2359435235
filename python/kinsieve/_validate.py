"""Argument checks shared by the public functions: one place for every error message. A value
of the wrong type is a TypeError; one out of its domain a :class:`~kinsieve.ParameterError`
naming the parameter."""

from __future__ import annotations

import math
import numbers
import operator
import secrets

import numpy as np

from . import _core
from .errors import parameter_error

UINT64_MAX = 2**64 - 1
#: Largest size (rows, columns, cells) the core can address.
SIZE_MAX = 2**64 - 1
#: Array element kinds accepted where numbers are expected: signed, unsigned, float.
_NUMBER_KINDS = "iuf"


def integer(
    name: str, value: object, *, minimum: int | None = None, maximum: int | None = None
) -> int:
    """Return ``value`` as an ``int``; reject bools, floats and anything outside
    [``minimum``, ``maximum``]."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral | np.integer):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__} {value!r}")
    result = operator.index(value)
    if minimum is not None and result < minimum:
        raise parameter_error(name, f"{name} must be at least {minimum}, got {result}")
    if maximum is not None and result > maximum:
        raise parameter_error(name, f"{name} must be at most {maximum}, got {result}")
    return result


def size(name: str, value: object, *, minimum: int = 0) -> int:
    """Return a size (rows, columns) as an ``int`` the core can address. A lattice's own
    minimums (2 rows, 1 column) are the core's: its run spec (``_core.RunSpec``) and
    ``_core.check_shape`` name them."""
    result = integer(name, value, maximum=SIZE_MAX)
    if result < 0 <= minimum:
        raise parameter_error(name, f"{name} must not be negative, got {result}")
    if result < minimum:
        raise parameter_error(name, f"{name} must be at least {minimum}, got {result}")
    return result


def steps(value: object) -> int:
    """Return a step count in [0, 2**63 - 1] (record steps are int64)."""
    return integer("steps", value, minimum=0, maximum=_core.MAX_STEPS)


def flag(name: str, value: object) -> bool:
    """Return ``value`` if it is a real boolean (``bool`` or ``numpy.bool_``), so that a
    string such as ``"false"`` is refused instead of being taken as true."""
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be True or False, got {type(value).__name__} {value!r}")
    return bool(value)


def optional_flag(name: str, value: object) -> bool | None:
    """Return ``value`` if it is None or a real boolean (see :func:`flag`)."""
    return None if value is None else flag(name, value)


def fraction(name: str, value: object, *, open_low: bool = False, open_high: bool = False) -> float:
    """Return ``value`` as a float in [0, 1]; ``open_low`` / ``open_high`` exclude 0 / 1."""
    number = real(name, value)
    low_ok = number > 0.0 if open_low else number >= 0.0
    high_ok = number < 1.0 if open_high else number <= 1.0
    if not (low_ok and high_ok):
        interval = f"{'(' if open_low else '['}0, 1{')' if open_high else ']'}"
        raise parameter_error(name, f"{name} must lie in {interval}, got {number}")
    return number


def positive(name: str, value: object, *, strict: bool = True) -> float:
    """Return ``value`` as a finite float above 0 (at least 0 when ``strict`` is False)."""
    number = real(name, value)
    if not (number > 0.0 if strict else number >= 0.0):
        raise parameter_error(name, f"{name} must be {'>' if strict else '>='} 0, got {number}")
    return number


def real(name: str, value: object) -> float:
    """Return ``value`` as a finite float."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real | np.floating | np.integer):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise parameter_error(name, f"{name} must be finite, got {number}")
    return number


def seed(value: object) -> int:
    """Return a seed in [0, 2**64); draw a fresh one when ``value`` is None."""
    if value is None:
        return secrets.randbits(64)
    result = integer("seed", value, minimum=0)
    if result > UINT64_MAX:
        raise parameter_error("seed", f"seed must be below 2**64, got {result}")
    return result


def threads(value: object) -> int | None:
    """Return a thread count in [1, ``kinsieve._core.MAX_THREADS``] (None = all cores)."""
    if value is None:
        return None
    return integer("threads", value, minimum=1, maximum=_core.MAX_THREADS)


def choice(name: str, value: object, allowed: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``allowed``."""
    if not isinstance(value, str) or value not in allowed:
        raise parameter_error(
            name, f"{name} must be one of {', '.join(map(repr, allowed))}; got {value!r}"
        )
    return value


def finite_array(name: str, value: object, *, ndim: int | None = None) -> np.ndarray:
    """Return ``value`` as a float64 array with no NaN or infinity; strings, objects, bools
    and complex numbers are refused rather than converted."""
    try:
        given = np.asarray(value)
    except (TypeError, ValueError) as err:
        raise TypeError(f"{name} must be an array of numbers: {err}") from None
    array = real_values(name, given).astype(np.float64)
    if ndim is not None and array.ndim != ndim:
        raise parameter_error(name, f"{name} must be {ndim}-dimensional, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise parameter_error(name, f"{name} must not contain NaN or infinity")
    return array


def real_values(name: str, array: np.ndarray) -> np.ndarray:
    """Return ``array`` if it holds real numbers (integers or floats), else raise TypeError."""
    if array.dtype.kind not in _NUMBER_KINDS:
        raise TypeError(f"{name} must hold real numbers (int or float), got dtype {array.dtype}")
    return array


def binary_lattice(value: object, height: int, columns: int) -> np.ndarray:
    """Return an explicit start as a C-contiguous uint8 ``(height, columns)`` array.

    Other types must hold only 0 and 1 (checked here, before the conversion can wrap or
    truncate them). A uint8 array (what ``initial_lattice`` returns) is passed on as it is:
    the core's site check (``_core.check_sites``) refuses any site above 1, naming the site,
    so a second pass here would restate it.
    """
    array = np.asarray(value)
    if array.shape != (height, columns):
        raise parameter_error(
            "init",
            f"init array must have shape (height, columns) = ({height}, {columns}), "
            f"got {array.shape}",
        )
    if array.dtype.kind not in "b" + _NUMBER_KINDS:
        # complex values would be cast with a warning, dropping their imaginary part
        raise TypeError(
            f"init array must hold real numbers 0 and 1 (bool, int or float), got dtype "
            f"{array.dtype}"
        )
    if array.dtype != np.uint8 and not np.all((array == 0) | (array == 1)):
        raise parameter_error("init", "init array must hold only 0 (large) and 1 (small)")
    return np.ascontiguousarray(array, dtype=np.uint8)


def species_lattice(value: object, height: int, columns: int) -> np.ndarray:
    """Return an explicit mixture start (species indices, 0 = smallest) as a C-contiguous
    uint8 ``(height, columns)`` array.

    Other types must hold integers in [0, 255] (checked here, before the conversion can wrap
    or truncate them); that each is below the number of species is the core's check, which
    names the site.
    """
    array = np.asarray(value)
    if array.shape != (height, columns):
        raise parameter_error(
            "init",
            f"init array must have shape (height, columns) = ({height}, {columns}), "
            f"got {array.shape}",
        )
    if not np.issubdtype(array.dtype, np.number) or array.dtype.kind == "c":
        raise TypeError(f"init array must hold species indices, got dtype {array.dtype}")
    if array.dtype != np.uint8 and not np.all((array == np.round(array)) & (array >= 0)):
        raise parameter_error("init", "init array must hold species indices 0 (smallest), 1, ...")
    if array.dtype != np.uint8 and array.size and array.max() > 255:
        raise parameter_error("init", f"init array holds species index {array.max()}; at most 255")
    return np.ascontiguousarray(array, dtype=np.uint8)


def fractions(value: object, n_species: int | None = None) -> np.ndarray:
    """Fractions of ``n_species`` sizes (None: any number the core allows): finite numbers
    here, and the core's rule of a mixture's shares (2 to ``MAX_SPECIES`` of them, each in [0, 1],
    summing to 1 within 1e-12; :func:`kinsieve._core.check_fractions`), its one owner."""
    x = finite_array("fractions", value, ndim=1)
    if n_species is not None and x.shape != (n_species,):
        raise parameter_error(
            "fractions", f"fractions must hold {n_species} values, got {x.shape[0]}"
        )
    _core.check_fractions(x.tolist())
    return x


def sieve(value: object, n_species: int) -> np.ndarray:
    """The S × S sieve (None: all ones): finite numbers here, and the core's rule of a sieve
    (``n_species × n_species``, the entries [u, l], u < l, in [0, 1];
    :func:`kinsieve._core.check_sieve`), its one owner."""
    if value is None:
        return np.ones((n_species, n_species))
    s = finite_array("sieve", value, ndim=2)
    _core.check_sieve(np.ascontiguousarray(s), species=n_species)
    return s
