"""Steady chute flows: maps φ(x, z) down the slope from the automaton and the continuum.

* :mod:`kinsieve.chute.spec`: :class:`ChuteSpec`, and the mapping of the chute onto the
  column (rows of equal volume flux, one half-step per slice of downslope distance).
* :mod:`kinsieve.chute.driver`: :func:`chute`, which runs it.
* :mod:`kinsieve.chute.result`: :class:`ChuteResult`, its shock lines and segregation length.
* :mod:`kinsieve.chute.units`: a chute in physical units and back.
"""

from .driver import chute
from .result import ChuteResult, SegregationLength
from .spec import LAWS, ChuteSpec
from .units import ChuteUnits

__all__ = ["LAWS", "ChuteResult", "ChuteSpec", "ChuteUnits", "SegregationLength", "chute"]
