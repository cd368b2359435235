"""Seeds, sizes and progress shared by the runs of one scene."""

from __future__ import annotations

import zlib
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import automaton
from .._seeds import derived_seed
from ..timescale import tau_of_steps

if TYPE_CHECKING:
    from .model import Scene


class RunContext:
    """Seeds, sizes and progress shared by one scene's runs."""

    def __init__(self, scene: Scene, base_seed: int, progress: bool | None) -> None:
        self.scene = scene
        self.base_seed = base_seed
        self.progress = progress
        self.seeds: dict[str, int] = {}
        self._salt = zlib.crc32(scene.name.encode())

    def seed(self, label: str) -> int:
        """A seed for the run ``label``, independent of every other run of every scene."""
        value = derived_seed(self.base_seed, self._salt, zlib.crc32(label.encode()))
        self.seeds[label] = value
        return value

    def tau_max(self, profile: str) -> float:
        s = self.scene
        if s.tau_max is not None:
            return s.tau_max
        return tau_of_steps(automaton.default_steps(profile, s.k, s.height), s.k, s.height)

    def steps_for(self, tau: float) -> int:
        return max(1, automaton.steps_for_length(tau, self.scene.k, self.scene.height))

    def simulate(
        self,
        label: str,
        profile: str,
        phi0: float,
        tau: float,
        init: Any = "balanced",
        remix: float | None = None,
    ) -> automaton.Run:
        """A run of the scene's sizes; ``remix`` (None: the scene's) overrides its q."""
        s = self.scene
        steps = self.steps_for(tau)
        return automaton.simulate(
            s.height,
            s.columns,
            phi0=phi0,
            profile=profile,
            k=s.k,
            remix=s.remix if remix is None else remix,
            steps=steps,
            init=init,
            seed=self.seed(label),
            record_every=max(1, steps // s.records),
            progress=self.progress,
        )

    def simulate_mixture(self, label: str, profile: str, tau: float, columns: int) -> automaton.Run:
        """A mixture run of the scene's fractions, sieve, remix and height on ``columns``
        columns, from the balanced start."""
        s = self.scene
        steps = self.steps_for(tau)
        return automaton.simulate(
            s.height,
            columns,
            fractions=s.fractions,
            sieve=None if s.sieve is None else np.array(s.sieve),
            profile=profile,
            k=s.k,
            remix=s.remix,
            steps=steps,
            init="balanced",
            seed=self.seed(label),
            record_every=max(1, steps // s.records),
            progress=self.progress,
        )
