"""kinsieve: kinetic-sieving size segregation in granular flows.

A bit-packed, parallel cellular automaton of the segregation rule, an exact balanced
initialiser, and the observables researchers ask of it (φ profiles, 90% gate timings, plots).

>>> import kinsieve as ks
>>> run = ks.simulate(200, 2000, phi0=0.32, profile="bagnold", k=0.5, seed=1)
>>> run.phi.shape[1]
200
"""

from . import compare, continuum, errors, exact, plotting, profiles, scenes, velocity
from ._core import BUILD_PROFILE, __version__
from .automaton import Automaton, initial_lattice, simulate
from .chute import ChuteResult, ChuteSpec, chute
from .continuum import SolveSpec
from .errors import CheckpointError, ParameterError
from .gates import GateResult, GateSpec, gate_times
from .profiles import PROFILE_NAMES
from .run import Run
from .spec import InitLattice, RunSpec
from .sweeps import DamagedStoreError, SweepError, open_sweep, sweep

__all__ = [
    "BUILD_PROFILE",
    "PROFILE_NAMES",
    "Automaton",
    "CheckpointError",
    "ChuteResult",
    "ChuteSpec",
    "DamagedStoreError",
    "GateResult",
    "GateSpec",
    "InitLattice",
    "ParameterError",
    "Run",
    "RunSpec",
    "SolveSpec",
    "SweepError",
    "__version__",
    "chute",
    "compare",
    "continuum",
    "errors",
    "exact",
    "gate_times",
    "initial_lattice",
    "open_sweep",
    "plotting",
    "profiles",
    "scenes",
    "simulate",
    "sweep",
    "velocity",
]
