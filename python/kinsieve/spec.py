"""The :class:`RunSpec`: every input of an automaton run, in one frozen, hashable value.

A spec reproduces its run: a callable profile is sampled into its bond probabilities when the
spec is made, an array start is kept (as an :class:`InitLattice`), and the run's spec
(``run.spec``) has its seed and run length filled in. ``to_dict``/``from_dict`` turn a spec into
JSON-able data and back exactly (checkpoints and sweep stores keep specs that way).
"""

from __future__ import annotations

import base64
import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core, _validate
from ._arrays import readonly
from .profiles import PROFILE_NAMES, bond_probabilities

#: Names of the generated starts (any other start is a given lattice).
INIT_NAMES = ("balanced", "layered")
#: Run length, in units of t_c = 2N/k, of a profile the seed script does not know.
CUSTOM_RUN_LENGTH = 3.0


@dataclass(frozen=True)
class InitLattice:
    """A given starting lattice, frozen and hashable: ``height × columns`` sites packed eight
    to a byte (row-major, as :func:`numpy.packbits` packs them).

    Use :meth:`from_array` to make one and :meth:`array` to get the sites back.
    """

    height: int
    columns: int
    bits: bytes

    def __post_init__(self) -> None:
        if len(self.bits) != math.ceil(self.height * self.columns / 8):
            raise ValueError(
                f"init: {len(self.bits)} packed bytes do not hold {self.height} × "
                f"{self.columns} sites"
            )

    @classmethod
    def from_array(cls, array: object, height: int, columns: int) -> InitLattice:
        """The lattice of a ``(height, columns)`` array of 0 (large) and 1 (small)."""
        sites = _validate.binary_lattice(array, height, columns)
        # packbits reads every non-zero site as small: let the core, the owner of the site
        # check, build the lattice first (it names a bad site).
        sites = _core.initial_lattice(
            height, columns, start="array", fraction=0.0, seed=0, lattice=sites
        )
        return cls(height, columns, np.packbits(sites, axis=None).tobytes())

    def array(self) -> np.ndarray:
        """The sites as a read-only ``(height, columns)`` uint8 array (1 = small)."""
        packed = np.frombuffer(self.bits, dtype=np.uint8)
        sites = np.unpackbits(packed, count=self.height * self.columns)
        return readonly(sites.reshape(self.height, self.columns))

    def __repr__(self) -> str:
        return f"InitLattice(height={self.height}, columns={self.columns})"


@dataclass(frozen=True)
class RunSpec:
    """Every input of an automaton run (see :func:`kinsieve.simulate` for their meaning).

    Validated and normalised when made (``dataclasses.replace`` validates too): a callable
    ``profile`` becomes its ``height - 1`` bond probabilities, an array ``profile`` a tuple of
    floats, an array ``init`` an :class:`InitLattice`.

    Attributes
    ----------
    height, columns : int
        Lattice size (height ≥ 2, columns ≥ 1).
    phi0 : float
        Fraction of small particles of a generated start.
    profile : str or tuple of float
        A profile name, or the bond probabilities (bond i joins rows i and i + 1).
    k : float
        Frequency scale in [0, 1]; sets τ and the default run length.
    init : str or InitLattice
        ``"balanced"``, ``"layered"`` or a given lattice.
    seed : int or None
        Seed; None draws one when the run starts (``run.spec`` records it).
    steps : int or None
        Steps to run; None is the seed script's run length for the profile, filled in when
        the run starts.
    record_every : int
        Steps between records.
    seed_compat : bool
        The seed script's rule (see the README).
    remix : float
        Remixing probability q in [0, 1]: on a tried bond a large particle above a small one
        swaps with probability q, a small one above a large one with f + q (f + q ≤ 1 on every
        bond). 0 is the thesis's rule, bit for bit.
    """

    height: int
    columns: int
    phi0: float = 0.5
    profile: str | tuple[float, ...] = "simple"
    k: float = 0.5
    init: str | InitLattice = "balanced"
    seed: int | None = None
    steps: int | None = None
    record_every: int = 1
    seed_compat: bool = False
    remix: float = 0.0

    def __post_init__(self) -> None:
        height = _validate.size("height", self.height)
        columns = _validate.size("columns", self.columns)
        _core.check_shape(height, columns)
        k = _validate.fraction("k", self.k)
        seed_compat = _validate.flag("seed_compat", self.seed_compat)
        normal = {
            "height": height,
            "columns": columns,
            "phi0": _validate.fraction("phi0", self.phi0),
            "profile": _profile(self.profile, k, height, seed_compat),
            "k": k,
            "init": _init(self.init, height, columns),
            "seed": None if self.seed is None else _validate.seed(self.seed),
            "steps": None if self.steps is None else _validate.steps(self.steps),
            "record_every": _validate.integer(
                "record_every", self.record_every, minimum=1, maximum=_validate.UINT64_MAX
            ),
            "seed_compat": seed_compat,
            "remix": _validate.real("remix", self.remix),
        }
        for name, value in normal.items():
            object.__setattr__(self, name, value)
        if self.remix != 0.0:
            # the rule's owner checks q and f + q ≤ 1 at every bond
            _core.check_remix(np.ascontiguousarray(self.probabilities()), self.remix)

    def profile_argument(self) -> str | np.ndarray:
        """The profile as ``profile=`` takes it: the name, or the bond probabilities array."""
        if isinstance(self.profile, str):
            return self.profile
        return np.array(self.profile, dtype=np.float64)

    def probabilities(self) -> np.ndarray:
        """The swap probability of each bond, ``(height - 1,)`` float64."""
        return bond_probabilities(self.profile_argument(), self.k, self.height, self.seed_compat)

    def start_name(self) -> str:
        """The start as the core names it: ``"balanced"``, ``"layered"`` or ``"array"``."""
        return "array" if isinstance(self.init, InitLattice) else self.init

    def start_arguments(self) -> dict[str, Any]:
        """The core's ``start``, ``fraction`` and ``lattice`` arguments for this start."""
        lattice = self.init.array() if isinstance(self.init, InitLattice) else None
        return {"start": self.start_name(), "fraction": self.phi0, "lattice": lattice}

    def run_steps(self) -> int:
        """Steps of the run: ``steps``, or the seed script's run length for the profile."""
        if self.steps is not None:
            return self.steps
        return default_steps(self.profile_argument(), self.k, self.height)

    def concrete(self) -> RunSpec:
        """This spec with the seed drawn (if None) and the run length filled in (if None)."""
        return dataclasses.replace(self, seed=_validate.seed(self.seed), steps=self.run_steps())

    def to_dict(self) -> dict[str, Any]:
        """The spec as JSON-able data (:meth:`from_dict` is its exact inverse)."""
        data = {field.name: getattr(self, field.name) for field in dataclasses.fields(self)}
        if isinstance(self.profile, tuple):
            data["profile"] = list(self.profile)
        if isinstance(self.init, InitLattice):
            data["init"] = {
                "height": self.init.height,
                "columns": self.init.columns,
                "bits": base64.b64encode(self.init.bits).decode("ascii"),
            }
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunSpec:
        """The spec :meth:`to_dict` gave ``data``; unknown or missing keys are a ValueError."""
        names = {field.name for field in dataclasses.fields(cls)}
        if not isinstance(data, dict):
            raise TypeError(f"a RunSpec dict must be a dict, got {type(data).__name__}")
        unknown = sorted(set(data) - names)
        if unknown:
            raise ValueError(f"RunSpec: unknown keys {unknown}; known are {sorted(names)}")
        fields = dict(data)
        if isinstance(fields.get("profile"), list):
            fields["profile"] = tuple(fields["profile"])
        if isinstance(fields.get("init"), dict):
            init = fields["init"]
            try:
                fields["init"] = InitLattice(
                    init["height"], init["columns"], base64.b64decode(init["bits"])
                )
            except (KeyError, TypeError, ValueError) as err:
                raise ValueError(f"RunSpec: init is not a stored lattice: {err}") from None
        try:
            return cls(**fields)
        except TypeError as err:
            if "required positional argument" in str(err):
                raise ValueError(f"RunSpec: {err}") from None
            raise


def _profile(profile: object, k: float, height: int, seed_compat: bool) -> str | tuple[float, ...]:
    """A name (checked), or bond probabilities as a tuple: a callable is sampled once."""
    if isinstance(profile, str):
        return _validate.choice("profile", profile, PROFILE_NAMES)
    if callable(profile):
        return tuple(bond_probabilities(profile, k, height, seed_compat).tolist())
    bond_probabilities(profile, k, height, seed_compat)  # type: ignore[arg-type]  # checks it
    return tuple(_validate.finite_array("profile", profile, ndim=1).tolist())


def _init(init: object, height: int, columns: int) -> str | InitLattice:
    if isinstance(init, str):
        return _validate.choice("init", init, INIT_NAMES)
    if isinstance(init, InitLattice):
        if (init.height, init.columns) != (height, columns):
            raise ValueError(
                f"init lattice is {init.height} × {init.columns}, expected height × columns "
                f"= {height} × {columns}"
            )
        return init
    if init is None:
        raise TypeError("init must be 'balanced', 'layered' or a (height, columns) array")
    return InitLattice.from_array(init, height, columns)


def default_steps(profile: str | object, k: float, height: int) -> int:
    """The seed script's run length for ``profile``: 1.5, 3, 2.5, 2.5 t_c for simple, Bagnold,
    linear, shear band (one t_c for plug, three for custom profiles), with t_c = 2 height / k."""
    length = _core.seed_run_length(profile) if isinstance(profile, str) else CUSTOM_RUN_LENGTH
    return steps_for_length(length, k, height)


def steps_for_length(length: float, k: float, height: int) -> int:
    """Steps of a run ``length`` t_c long (t_c = 2 height / k), refused with a ValueError that
    names ``k`` and ``steps`` when that is beyond the 2**63 - 1 steps a run can take."""
    if k == 0.0:
        raise ValueError("k = 0 sets no time scale; pass steps= explicitly")
    steps = length * 2 * height / k
    if not steps < _core.MAX_STEPS:
        raise ValueError(
            f"k = {k:g} makes the default run of {length:g} t_c {steps:.3g} steps long, more "
            f"than a run can take (2**63 - 1); raise k or pass steps= explicitly"
        )
    return round(steps)
