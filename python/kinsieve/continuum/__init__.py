"""Shock-capturing solvers of the continuum segregation equation (the Rust core does the work).

Without a velocity the equation is the thesis's ``∂φ/∂τ = ∂/∂ζ (g φ(1-φ))`` (``closure=
"mean_field"``, g = f/k) or the automaton's exact hydrodynamic limit ``∂φ/∂τ = ∂/∂ζ
(J(φ; f)/k)`` (``closure="automaton"``, J the sublattice-parallel TASEP current), in the same
τ = k t / (2N) as :func:`kinsieve.simulate`: one full automaton step advances τ by k/N and J is
the current per bond per full step, so a row changes by ΔJ per k/N of τ, i.e. by ∂_ζ(J/k) per
unit τ. The constant-profile triple point sits at τ = 1 in mean field.

With a velocity u(ζ) it is the thesis's "final theory" ``u ∂φ/∂τ = ∂/∂ζ (k u' φ(1-φ))`` with
f = k u'. In the units of τ the k is absorbed (τ_thesis = τ / k), and the equation is solved in
the stream-function coordinate ψ = ∫₀^ζ u dζ', where it reads ``∂φ/∂τ = ∂/∂ψ (u' φ(1-φ))``:
the cells are equal in ψ (narrow in ζ where u is large, wide where u → 0, so u = ζ at the base
is harmless), ``phi`` holds u-weighted cell averages and ∫ u φ dζ = Σ φ Δψ is conserved.

Beyond the thesis, ``solve(fractions=..., sieve=..., remix=q, height=N)`` solves a mixture of
S ≥ 2 sizes (Gray & Ancey 2011) with the remixing diffusion D = q/(kN) of Gray & Chugunov
(2006), both derived from the automaton's rule (see :mod:`kinsieve.exact.mixture` and
:mod:`kinsieve.exact.remix_continuum`). Every solve returns one :class:`Solution`, with a
species axis (small and large for a binary column), the Péclet number of any remixing, and
the :class:`SolveSpec` that reproduces it.
"""

from ..spec import INIT_NAMES
from ..velocity import PROFILE_VELOCITIES
from .grid import DEFAULT_TAU, Velocity
from .results import Solution
from .solve import solve
from .solver import Solver, _solver_from_checkpoint
from .spec import CLOSURES, SCHEMES, SampledVelocity, SolveSpec, default_scheme, default_tau

# Pickles name a result class, and the function that rebuilds a Solver, by module and name:
# give them the public path, so that pickles do not depend on which submodule defines them.
# (The Solver class itself never appears in a pickle, so it keeps its module, and with it
# autodoc's source order of its members.)
for _public in (Solution, SolveSpec, SampledVelocity, _solver_from_checkpoint):
    _public.__module__ = __name__
del _public

# In the order of the documentation: autodoc's "bysource" follows a package's __all__.
__all__ = [  # noqa: RUF022
    "SCHEMES",
    "CLOSURES",
    "PROFILE_VELOCITIES",
    "INIT_NAMES",
    "DEFAULT_TAU",
    "Velocity",
    "SolveSpec",
    "SampledVelocity",
    "default_scheme",
    "default_tau",
    "Solution",
    "solve",
    "Solver",
]
