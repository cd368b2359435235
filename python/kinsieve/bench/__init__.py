"""Speed against error: the reproducible benchmark report behind ``kinsieve bench``.

Every method solves the same scene (a profile, φ0, k, a 200-row column, up to τ = 0.5) in the
same process, so its seconds can be set against its error and against its peers':

* ``automaton``: kinsieve's automaton at growing ensembles (columns 2^8 … 2^18); error = L1
  distance of its pair-averaged profile from a reference run 4× larger than the largest
  (so the 1/√columns law and the reference's own noise floor both show);
* ``numpy_automaton``: the peer, the same rule in plain numpy, measured the same way. Both
  start from the same balanced lattice, built outside the timing (the initialiser has its own
  criterion bench), so their ratio is the ratio of the two implementations of the rule;
* ``godunov``, ``muscl``, ``weno5``: the continuum solvers (mean-field closure) at growing
  cells; error against the closed form (constant f) or a 4× finer WENO5 solution (Bagnold);
* ``finite_difference``: the thesis's method, centred differences without shock capturing,
  against the same reference; it is reported with how it fails;
* ``continuum_mean_field`` and ``continuum_automaton``: the continuum (WENO5) against the
  automaton reference. Mean field leaves an error floor no resolution removes; the automaton's
  exact current removes most of it;
* ``continuum_finite_depth``: the exact-current continuum at the scene's 200 rows
  (``height=``, :mod:`kinsieve.continuum.finite_depth`), which predicts what is left: the
  finite-depth smearing of the automaton's ensemble mean.
* ``pyclaw_classic1``, ``pyclaw_classic2_mc``, ``pyclaw_sharpclaw``: the optional peer,
  Clawpack's PyClaw on the same mean-field problem at the same cells, against the same
  reference (:mod:`kinsieve.bench.peers.pyclaw`); skipped, with a note in ``bench.md``, when
  clawpack is not installed.

With ``remix`` q > 0 (``kinsieve bench --remix q``) the automaton, its reference and the
numpy peer run the remixing rule and every continuum solves it at the column's depth: the
schemes and ``continuum_mean_field`` in mean field (D = q/(kN)), ``continuum_automaton`` with
the rule's exact current and its own diffusion; the report states q, each closure and its D.
``finite_difference`` adds the mean field's diffusion, centred like its current. The methods
that cannot solve the remixing rule (``continuum_finite_depth``, PyClaw:
:data:`~kinsieve.bench.scene.WITHOUT_REMIXING`) are not run, and ``bench.md`` says why.

Each time is the median of several repeats; the continuum solvers and PyClaw take turns at
each grid, so their ratios are measured under the same load. Figures are comparable only
within one run.

The package keeps the jobs apart: :mod:`~kinsieve.bench.measurement` (the row type, and what
makes rows of continuum solvers), :mod:`~kinsieve.bench.scene` (the two scenes, the methods,
how far each is pushed), :mod:`~kinsieve.bench.baselines` (the plain numpy automaton and the
thesis's finite differences), :mod:`~kinsieve.bench.peers` (other people's solvers: PyClaw),
:mod:`~kinsieve.bench.measure` (timing and errors of every method) and
:mod:`~kinsieve.bench.outputs` (``speed_vs_error.csv``, ``pareto.png``, ``bench.md``); every
public name is importable from ``kinsieve.bench``. The ``kinsieve bench`` subcommand is
:mod:`kinsieve.cli.bench`, above this package: nothing here imports the command line.
"""

from .measure import (
    SceneBench,
    l1,
    random_words_per_candidate_word,
    remixing_entries,
    remixing_entry,
    run_bench,
    timed,
    timed_in_turns,
)
from .measurement import Measurement, SolverBench
from .outputs import (
    COLOURS,
    DIVERGED_L1,
    method_colour,
    pareto_figure,
    report_markdown,
    to_csv,
    write_bench,
)
from .scene import (
    BENCH_METHODS,
    CLOSURE_VARIANTS,
    SCENES,
    SCHEMES,
    WITHOUT_REMIXING,
    BenchScene,
    Sizes,
    bench_scene,
    check_remix,
    skipped,
)

__all__ = [
    "BENCH_METHODS",
    "CLOSURE_VARIANTS",
    "COLOURS",
    "DIVERGED_L1",
    "SCENES",
    "SCHEMES",
    "WITHOUT_REMIXING",
    "BenchScene",
    "Measurement",
    "SceneBench",
    "Sizes",
    "SolverBench",
    "bench_scene",
    "check_remix",
    "l1",
    "method_colour",
    "pareto_figure",
    "random_words_per_candidate_word",
    "remixing_entries",
    "remixing_entry",
    "report_markdown",
    "run_bench",
    "skipped",
    "timed",
    "timed_in_turns",
    "to_csv",
    "write_bench",
]
