"""The PyClaw peer under its former path; the code now lives in
:mod:`kinsieve.bench.peers.pyclaw`."""

from ..bench.peers.pyclaw import INSTALL, METHODS, final_profile, missing, rows

__all__ = ["INSTALL", "METHODS", "final_profile", "missing", "rows"]
