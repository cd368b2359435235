"""The ``kinsieve`` command.

``kinsieve figures --out DIR [--quick] [--seed N] [--format png,pdf,svg] [--dpi N]``
    Regenerate every thesis figure of chapter 4, and the built-in scenes beyond the thesis
    (remixing, mixtures of three sizes): the figure, the numbers (``.npz``) and a JSON sidecar
    per figure, and ``report.md``.
``kinsieve run SCENE.toml [...] --out DIR``
    Run scene files.
``kinsieve scene template KIND`` / ``kinsieve scene reference``
    A commented scene file of one kind; the reference of every scene key.
``kinsieve gates --profile NAME ...``
    A one-off 90% gate study.
``kinsieve sweep GRID.toml --out DIR [--workers N | --scheduler ADDRESS]``
    A parameter sweep, stored in ``DIR/sweep.zarr`` as it runs (rerun to resume), with a
    summary figure.
``kinsieve bench --out DIR [--quick] [--seed N] [--remix Q]``
    Speed against error of every method, with peers (:mod:`kinsieve.bench`).

Bad input never shows a traceback: :func:`main` turns the errors of bad input (ValueError,
TypeError, MemoryError, OSError, OverflowError) into one line and exit status 2, naming
command-line flags instead of the API's parameter names; any other exception is a bug and
surfaces. ``--out`` is created and proven writable before anything is computed. Every file is
written to a temporary name and renamed (a figure with its numbers as one group), so Ctrl-C
(exit status 130) leaves no half-written file.

The package has one module per subcommand (:mod:`~kinsieve.cli.figures`,
:mod:`~kinsieve.cli.run`, :mod:`~kinsieve.cli.scene`, :mod:`~kinsieve.cli.gates`,
:mod:`~kinsieve.cli.sweep`, :mod:`~kinsieve.cli.bench`), the argument types they share
(:mod:`~kinsieve.cli.arguments`), what ``figures`` and ``run`` share
(:mod:`~kinsieve.cli.rendering`), the boundary between the command line and the API
(:mod:`~kinsieve.cli.boundary`) and the command that gathers them
(:mod:`~kinsieve.cli.command`). To add a subcommand, write a module whose
``add_<name>(subparsers)`` registers it and sets ``handler=`` with
:meth:`argparse.ArgumentParser.set_defaults`, then list it in :data:`SUBCOMMANDS`.
"""

from .bench import add_bench
from .boundary import BAD_INPUT, EXIT_INTERRUPTED, EXIT_USAGE, cli_names
from .command import SUBCOMMANDS, main, parser
from .figures import add_figures
from .gates import add_gates
from .run import add_run
from .scene import add_scene
from .sweep import add_sweep

__all__ = [
    "BAD_INPUT",
    "EXIT_INTERRUPTED",
    "EXIT_USAGE",
    "SUBCOMMANDS",
    "add_bench",
    "add_figures",
    "add_gates",
    "add_run",
    "add_scene",
    "add_sweep",
    "cli_names",
    "main",
    "parser",
]
