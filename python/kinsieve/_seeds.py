"""The package's one seed scheme: every derived seed is a numpy ``SeedSequence`` word.

A run seeded ``seed`` that needs further independent streams (the replicas of a gate study,
the tasks of a sweep, the runs of a scene, the measurements of a benchmark) takes stream
``key`` (a tuple of non-negative integers) as

    ``int(np.random.SeedSequence(seed, spawn_key=key).generate_state(1, np.uint64)[0])``

which is what ``SeedSequence(seed).spawn(n)[i]`` (``key = (i,)``) and its children
(``key = (i, j)``) give: a derived seed depends only on ``seed`` and its key, never on how many
others are drawn or in what order, and ``SeedSequence`` hashes both so that nearby seeds and
keys give unrelated streams (``seed + i`` would not).
"""

from __future__ import annotations

import numpy as np


def derived_seed(seed: int, *key: int) -> int:
    """The 64-bit seed of stream ``key`` under ``seed`` (see the module docstring)."""
    sequence = np.random.SeedSequence(seed, spawn_key=key)
    return int(sequence.generate_state(1, dtype=np.uint64)[0])
