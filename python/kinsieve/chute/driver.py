"""The chute's driver: the automaton on rows of equal volume flux, replica by replica, and the
continuum on cells of equal flux, both read back over (x, z)."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from .._arrays import readonly
from .._calling import spec_of
from ..automaton import simulate
from ..continuum import solve
from ..run import Run
from ..timescale import tau_of_steps
from .result import ChuteResult, SegregationLength, segregation_length, shock_shares
from .spec import ChuteSpec


def chute(*args: Any, threads: int | None = None, **fields: Any) -> ChuteResult:
    """A steady chute flow φ(x, z) from the automaton and the continuum.

    ``chute(spec)``, ``chute(spec, k=0.3)`` and ``chute(velocity="bagnold", ...)`` are the
    same call (:mod:`kinsieve._calling`); the fields are those of :class:`ChuteSpec`, whose
    notes give the mapping of the chute onto the column. ``threads`` is the automaton's.

    Returns
    -------
    ChuteResult
        The maps, shock lines, outflow and segregation length; ``result.spec`` has the seed
        filled in and reproduces it.

    Raises
    ------
    ValueError
        A field out of its domain (:class:`kinsieve.ParameterError` naming it where one
        does), e.g. bond probabilities k u′ above 1.

    Examples
    --------
    >>> import kinsieve as ks
    >>> res = ks.chute(velocity="bagnold", law="constant", phi0=0.3, height=40, columns=64,
    ...                replicas=2, cells=80, seed=1)
    >>> res.phi.shape[1], res.continuum.shape[1]
    (40, 80)
    """
    spec = spec_of(ChuteSpec, args, fields).concrete()
    began = time.perf_counter()
    runs = [simulate(spec.run_spec(seed), threads=threads) for seed in spec.replica_seeds()]
    x = spec.distance_per_tau() * tau_of_steps(runs[0].steps, spec.k, spec.height)
    maps = np.stack([run.phi for run in runs])
    continuum = solve(spec.solve_spec(x)).phi
    result = _result(spec, runs, maps, x, np.asarray(continuum), began)
    return result


def _result(
    spec: ChuteSpec,
    runs: list[Run],
    maps: np.ndarray,
    x: np.ndarray,
    continuum: np.ndarray,
    began: float,
) -> ChuteResult:
    """The result of the replicas' maps ``maps`` and the continuum's map at distances ``x``."""
    phi0 = spec.small_fraction()
    profile = spec.profile
    replica_shocks = np.stack([profile.height_of(shock_shares(m, phi0)) for m in maps])
    replica_lengths = np.array([segregation_length(x, m) for m in maps])
    cells = spec.cells
    length = SegregationLength(
        automaton=float(replica_lengths.mean()),
        sem=_sem(replica_lengths),
        continuum=segregation_length(x, continuum),
    )
    return ChuteResult(
        spec=spec,
        phi=readonly(maps.mean(axis=0)),
        phi_sem=readonly(np.asarray(_sem_array(maps))),
        x=readonly(x),
        z=readonly(spec.row_heights()),
        continuum=readonly(continuum),
        continuum_z=readonly(profile.height_of((np.arange(cells) + 0.5) / cells)),
        shocks=readonly(replica_shocks.mean(axis=0)),
        shocks_sem=readonly(np.asarray(_sem_array(replica_shocks))),
        continuum_shocks=readonly(profile.height_of(shock_shares(continuum, phi0))),
        small_counts=readonly(np.stack([_small_counts(run) for run in runs])),
        segregation_length=length,
        elapsed=time.perf_counter() - began,
    )


def _small_counts(run: Run) -> np.ndarray:
    """Small particles in each recorded cross-section of ``run`` (integers: φ of a row is a
    count over ``columns``)."""
    return np.rint(run.phi * run.spec.columns).astype(np.int64).sum(axis=1)


def _sem_array(values: np.ndarray) -> np.ndarray:
    """Standard error of the mean over axis 0 (NaN for a single replica)."""
    if values.shape[0] < 2:
        return np.full(values.shape[1:], np.nan)
    return values.std(axis=0, ddof=1) / np.sqrt(values.shape[0])


def _sem(values: np.ndarray) -> float:
    return float(_sem_array(values[:, None])[0])
