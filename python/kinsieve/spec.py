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
from typing import Any, cast

import numpy as np

from . import _core, _spec, _validate
from ._arrays import readonly
from .profiles import DEFAULT_K, PROFILE_NAMES, bond_probabilities
from .timescale import steps_of_tau

#: Names of the generated starts (any other start is a given lattice).
INIT_NAMES = ("balanced", "layered")
#: Run length, in units of t_c = 2N/k, of a profile the seed script does not know.
CUSTOM_RUN_LENGTH = 3.0


@dataclass(frozen=True)
class InitLattice:
    """A given starting lattice, frozen and hashable.

    For a run of small and large (``n_species`` None) the ``height × columns`` sites
    (1 = small) are packed eight to a byte (row-major, as :func:`numpy.packbits` packs them);
    for a mixture run of ``n_species`` sizes ``bits`` holds one species index (0 = smallest)
    per site, row-major.

    Use :meth:`from_array` to make one and :meth:`array` to get the sites back.
    """

    height: int
    columns: int
    bits: bytes
    #: Number of species of a mixture lattice; None for small and large.
    n_species: int | None = None

    def __post_init__(self) -> None:
        sites = self.height * self.columns
        expected = math.ceil(sites / 8) if self.n_species is None else sites
        if len(self.bits) != expected:
            raise ValueError(
                f"init: {len(self.bits)} stored bytes do not hold {self.height} × "
                f"{self.columns} sites"
            )

    @classmethod
    def from_array(
        cls, array: object, height: int, columns: int, n_species: int | None = None
    ) -> InitLattice:
        """The lattice of a ``(height, columns)`` array: of 0 (large) and 1 (small) when
        ``n_species`` is None, else of species indices 0 (smallest) to ``n_species - 1``."""
        if n_species is None:
            sites = _validate.binary_lattice(array, height, columns)
        else:
            sites = _validate.species_lattice(array, height, columns)
        # The core owns the site check (it names a bad site); packbits would read every
        # non-zero site as small.
        _core.check_sites(sites, species=2 if n_species is None else n_species)
        if n_species is None:
            return cls(height, columns, np.packbits(sites, axis=None).tobytes())
        return cls(height, columns, np.ascontiguousarray(sites).tobytes(), n_species)

    def array(self) -> np.ndarray:
        """The sites as a read-only ``(height, columns)`` uint8 array (1 = small, or species
        indices for a mixture)."""
        packed = np.frombuffer(self.bits, dtype=np.uint8)
        if self.n_species is not None:
            return readonly(packed.reshape(self.height, self.columns))
        sites = np.unpackbits(packed, count=self.height * self.columns)
        return readonly(sites.reshape(self.height, self.columns))

    def __repr__(self) -> str:
        n_species = "" if self.n_species is None else f", n_species={self.n_species}"
        return f"InitLattice(height={self.height}, columns={self.columns}{n_species})"


@dataclass(frozen=True)
class RunSpec:
    """Every input of an automaton run (see :func:`kinsieve.simulate` for their meaning).

    Validated and normalised when made (``dataclasses.replace`` validates too): a callable
    ``profile`` becomes its ``height - 1`` bond probabilities, an array ``profile`` a tuple of
    floats, an array ``init`` an :class:`InitLattice`. Making it also makes the core's spec
    (``kinsieve._core.RunSpec``), which checks every field against the others once; the
    engines take that as it is, so a run checks nothing again. It is no field: equality,
    hashing, the repr and pickling leave it out (unpickling makes it again from the fields).

    Attributes
    ----------
    height, columns : int
        Lattice size (height ≥ 2, columns ≥ 1).
    phi0 : float or None
        Fraction of small particles of a generated start of small and large; None (the
        default) is "not given", which is 0.5. A mixture run's ``fractions`` replace it:
        giving both is a ValueError, whatever their values. :meth:`small_fraction` is the
        share a start holds, ``phi0`` or 0.5, or for a mixture run the share of species 0,
        the smallest, ``fractions[0]``; ``run.phi0`` holds it.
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
        The seed script's rule (the explanation page "The model and its conventions" lists where it
        differs).
    remix : float
        Remixing probability q in [0, 1]: on a tried bond a large particle above a small one
        swaps with probability q, a small one above a large one with f + q (f + q ≤ 1 on every
        bond). 0 is the thesis's rule, bit for bit. In a mixture run: a larger species above
        a smaller swaps with probability q, a smaller u above a larger l with
        f · sieve[u][l] + q (at most 1 on every bond).
    fractions : tuple of float or None
        A mixture run of ``len(fractions)`` = S sizes (2 to ``kinsieve._core.MAX_SPECIES``),
        species 0 the smallest: the share of each, each in [0, 1], summing to 1 within 1e-12.
        Replaces ``phi0`` (giving both is a ValueError, whatever their values);
        ``(a, 1 - a)`` is the run of ``phi0=a`` bit for bit. Lattices of a mixture run hold
        species indices.
        For an array ``init`` only the number of fractions counts.
    sieve : tuple of tuple of float or None
        S × S: entry [u][l] with u < l (in [0, 1]) scales the swap probability of species u
        above the larger l; other entries are ignored (finite). None is all ones. Needs
        ``fractions``.
    """

    height: int
    columns: int
    phi0: float | None = None
    profile: str | tuple[float, ...] = "simple"
    k: float = DEFAULT_K
    init: str | InitLattice = "balanced"
    seed: int | None = None
    steps: int | None = None
    record_every: int = 1
    seed_compat: bool = False
    remix: float = 0.0
    fractions: tuple[float, ...] | None = None
    sieve: tuple[tuple[float, ...], ...] | None = None

    def __post_init__(self) -> None:
        height = _validate.size("height", self.height)
        columns = _validate.size("columns", self.columns)
        k = _validate.fraction("k", self.k)
        seed_compat = _validate.flag("seed_compat", self.seed_compat)
        # the core spec made below checks the shares' and the sieve's values (once)
        fractions, sieve = mixture_fields(
            self.fractions, self.sieve, self.phi0, values_checked_by_core=True
        )
        n_species = None if fractions is None else len(fractions)
        profile, probabilities = _profile(self.profile, k, height, seed_compat)
        normal = {
            "height": height,
            "columns": columns,
            "phi0": _phi0(self.phi0),
            "profile": profile,
            "k": k,
            "init": _init(self.init, height, columns, n_species),
            "seed": None if self.seed is None else _validate.seed(self.seed),
            "steps": None if self.steps is None else _validate.steps(self.steps),
            "record_every": _validate.integer(
                "record_every", self.record_every, minimum=1, maximum=_validate.UINT64_MAX
            ),
            "seed_compat": seed_compat,
            "remix": _validate.real("remix", self.remix),
            "fractions": fractions,
            "sieve": sieve,
        }
        for name, value in normal.items():
            object.__setattr__(self, name, value)
        # The core checks the shape, the bonds, the rule (q, the sieve, f · sieve + q ≤ 1 at
        # every bond) and the start against each other, once; the engines take its spec as is.
        self.__dict__["_core_spec"] = self._make_core_spec(probabilities)

    @property
    def core_spec(self) -> _core.RunSpec:
        """The core's spec of this one (``kinsieve._core.RunSpec``), made and checked once
        when this spec was made: what the engines take."""
        return cast(_core.RunSpec, self.__dict__["_core_spec"])

    def _make_core_spec(self, probabilities: np.ndarray) -> _core.RunSpec:
        """The core's spec of these (normalised) fields with bond probabilities
        ``probabilities``."""
        return _core.RunSpec(
            self.height,
            self.columns,
            np.ascontiguousarray(probabilities, dtype=np.float64),
            init=self._init_argument(),
            phi0=None if self.fractions is not None else self.small_fraction(),
            fractions=None if self.fractions is None else list(self.fractions),
            sieve=self.sieve_argument(),
            remix=self.remix,
            seed=self.seed,
            seed_compat=self.seed_compat,
        )

    def _init_argument(self) -> str | bytes | np.ndarray:
        """The start as the core takes it: a name, a binary lattice packed as it is stored,
        or the species indices of a mixture lattice."""
        if not isinstance(self.init, InitLattice):
            return self.init
        return self.init.bits if self.init.n_species is None else self.init.array()

    def __reduce__(self) -> tuple[Any, ...]:
        # the core's spec is made again from the fields
        return (RunSpec, tuple(getattr(self, f.name) for f in dataclasses.fields(self)))

    @property
    def n_species(self) -> int:
        """Number of species: ``len(fractions)`` for a mixture run, else 2."""
        return 2 if self.fractions is None else len(self.fractions)

    def sieve_argument(self) -> np.ndarray | None:
        """The sieve as the core takes it: ``(S, S)`` float64, or None for all ones."""
        return None if self.sieve is None else np.array(self.sieve, dtype=np.float64)

    def profile_argument(self) -> str | np.ndarray:
        """The profile as ``profile=`` takes it: the name, or the bond probabilities array."""
        if isinstance(self.profile, str):
            return self.profile
        return np.array(self.profile, dtype=np.float64)

    def probabilities(self) -> np.ndarray:
        """The swap probability of each bond, ``(height - 1,)`` float64."""
        return self.core_spec.probabilities()

    def start_name(self) -> str:
        """The start as the core names it: ``"balanced"``, ``"layered"`` or ``"array"``."""
        return "array" if isinstance(self.init, InitLattice) else self.init

    def small_fraction(self) -> float:
        """Share of the small particles (of species 0, the smallest, in a mixture run) a
        generated start holds: ``phi0`` (0.5 when not given), or ``fractions[0]``."""
        return small_fraction(self.phi0, self.fractions)

    def run_steps(self) -> int:
        """Steps of the run: ``steps``, or the seed script's run length for the profile."""
        if self.steps is not None:
            return self.steps
        return default_steps(self.profile_argument(), self.k, self.height)

    def concrete(self) -> RunSpec:
        """This spec with the seed drawn (if None) and the run length filled in (if None)."""
        return self.filled(seed=_validate.seed(self.seed), steps=self.run_steps())

    def filled(self, *, seed: int, steps: int | None) -> RunSpec:
        """This spec with ``seed`` (checked) and ``steps`` (a checked run length) set, its
        other fields not checked again: they are the same."""
        if (seed, steps) == (self.seed, self.steps):
            return self
        spec = object.__new__(RunSpec)
        spec.__dict__.update(self.__dict__)
        object.__setattr__(spec, "seed", seed)
        object.__setattr__(spec, "steps", steps)
        if seed != self.seed:
            spec.__dict__["_core_spec"] = self.core_spec.with_seed(seed)
        return spec

    def to_dict(self) -> dict[str, Any]:
        """The spec as JSON-able data (:meth:`from_dict` is its exact inverse)."""
        data = _spec.to_dict(self)
        if isinstance(self.init, InitLattice):
            data["init"] = {
                "height": self.init.height,
                "columns": self.init.columns,
                "bits": base64.b64encode(self.init.bits).decode("ascii"),
            }
            if self.init.n_species is not None:
                data["init"]["n_species"] = self.init.n_species
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunSpec:
        """The spec :meth:`to_dict` gave ``data``; unknown or missing keys are a ValueError.
        Also reads the specs of checkpoints written before phi0 could be None, which keep a
        mixture run's phi0 at the then default 0.5, and stored lattices that name their
        number of species ``species`` (as written before it was ``n_species``)."""
        fields = _spec.checked_fields(cls, data)
        if fields.get("fractions") is not None and fields.get("phi0") == _OLD_PHI0_DEFAULT:
            fields["phi0"] = None
        if isinstance(fields.get("init"), dict):
            init = fields["init"]
            try:
                fields["init"] = InitLattice(
                    init["height"],
                    init["columns"],
                    base64.b64decode(init["bits"]),
                    _stored_n_species(init),
                )
            except (KeyError, TypeError, ValueError) as err:
                raise ValueError(f"RunSpec: init is not a stored lattice: {err}") from None
        return cls(**fields)


#: phi0's default before it could be None: stored mixture specs of then hold it.
_OLD_PHI0_DEFAULT = 0.5
#: phi0 of a start of small and large when it is not given.
PHI0_DEFAULT = 0.5


def small_fraction(phi0: float | None, fractions: tuple[float, ...] | None) -> float:
    """Share of species 0 (the small, or the smallest) of a start: ``fractions[0]`` of a
    mixture, else ``phi0``, :data:`PHI0_DEFAULT` when not given (every spec's one rule)."""
    if fractions is not None:
        return fractions[0]
    return PHI0_DEFAULT if phi0 is None else phi0


def _phi0(phi0: object) -> float | None:
    """phi0 as the spec keeps it: None when not given, else the given share as a number (the
    core spec checks that it lies in [0, 1])."""
    return None if phi0 is None else _validate.real("phi0", phi0)


def _profile(
    profile: object, k: float, height: int, seed_compat: bool
) -> tuple[str | tuple[float, ...], np.ndarray]:
    """The profile as a spec keeps it (a checked name, or bond probabilities as a tuple: a
    callable is sampled once) and the bond probabilities it gives, computed once."""
    if isinstance(profile, str):
        name = _validate.choice("profile", profile, PROFILE_NAMES)
        return name, bond_probabilities(name, k, height, seed_compat)
    probabilities = bond_probabilities(profile, k, height, seed_compat)  # type: ignore[arg-type]
    if callable(profile):
        return tuple(probabilities.tolist()), probabilities
    return tuple(_validate.finite_array("profile", profile, ndim=1).tolist()), probabilities


def mixture_fields(
    fractions: object, sieve: object, phi0: object, *, values_checked_by_core: bool = False
) -> tuple[tuple[float, ...] | None, tuple[tuple[float, ...], ...] | None]:
    """``fractions`` and ``sieve`` as tuples (None where not given), checked: fractions
    replace ``phi0``, which must not be given (None) with them, and a sieve needs fractions.
    (How many species a mixture may have is the core's check.)

    ``values_checked_by_core``: only convert the values (finite numbers of the right
    dimension), for a spec whose core spec checks their domain (shares in [0, 1] summing to
    1, sieve entries in [0, 1]) right after, so that each check runs once."""
    if fractions is None:
        if sieve is not None:
            raise ValueError("sieve needs a mixture run: pass fractions= too")
        return None, None
    if phi0 is not None:
        raise ValueError(
            f"fractions replace phi0 in a mixture run; give one of them (phi0={phi0!r}, "
            f"fractions={fractions!r}); the share of the smallest species is fractions[0]"
        )
    if values_checked_by_core:
        x = _validate.finite_array("fractions", fractions, ndim=1)
    else:
        x = _validate.fractions(fractions)
    checked = tuple(x.tolist())
    if sieve is None:
        return checked, None
    if values_checked_by_core:
        rows = _validate.finite_array("sieve", sieve, ndim=2)
    else:
        rows = _validate.sieve(sieve, len(checked))
    return checked, tuple(tuple(row) for row in rows.tolist())


def _stored_n_species(init: dict[str, Any]) -> int | None:
    """A stored lattice's number of species: ``n_species``, or ``species`` as written before
    (None: small and large)."""
    if "n_species" in init and "species" in init:
        raise ValueError("a stored lattice names both n_species and species")
    return init.get("n_species", init.get("species"))


def _init(init: object, height: int, columns: int, n_species: int | None) -> str | InitLattice:
    """The start: a name (checked), or a given lattice of ``n_species`` sizes (None: small
    and large)."""
    if isinstance(init, str):
        return _validate.choice("init", init, INIT_NAMES)
    if isinstance(init, InitLattice):
        if (init.height, init.columns) != (height, columns):
            raise ValueError(
                f"init lattice is {init.height} × {init.columns}, expected height × columns "
                f"= {height} × {columns}"
            )
        if init.n_species != n_species:
            held = "small and large" if init.n_species is None else f"{init.n_species} species"
            wanted = "small and large" if n_species is None else f"{n_species} species"
            raise ValueError(f"init lattice holds {held}, the run {wanted}")
        return init
    if init is None:
        raise TypeError("init must be 'balanced', 'layered' or a (height, columns) array")
    return InitLattice.from_array(init, height, columns, n_species)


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
    steps = steps_of_tau(length, k, height)
    if not steps < _core.MAX_STEPS:
        raise ValueError(
            f"k = {k:g} makes the default run of {length:g} t_c {steps:.3g} steps long, more "
            f"than a run can take (2**63 - 1); raise k or pass steps= explicitly"
        )
    return round(steps)
