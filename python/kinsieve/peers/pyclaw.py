"""The PyClaw peer under its former path; the code now lives in
:mod:`kinsieve.bench.peers.pyclaw`."""

from ..bench.peers.pyclaw import INSTALL, PYCLAW_METHODS, final_profile, missing, rows

__all__ = ["INSTALL", "PYCLAW_METHODS", "final_profile", "missing", "rows"]
