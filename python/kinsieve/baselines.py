"""The benchmark's plain reference implementations under their former path; the code now lives
in :mod:`kinsieve.bench.baselines`."""

from .bench.baselines import finite_difference, numpy_automaton

__all__ = ["finite_difference", "numpy_automaton"]
