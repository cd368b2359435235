"""What the benchmark measures: its two scenes, the methods and how far each is pushed (the row
type of ``speed_vs_error.csv`` is :class:`~kinsieve.bench.measurement.Measurement`)."""

from __future__ import annotations

from dataclasses import dataclass, replace

from .. import continuum
from ..continuum import SCHEMES
from ..errors import parameter_error
from ..spec import RunSpec, steps_for_length

# Measurement was defined here: the name stays, so older pickles of rows still load.
from .measurement import Measurement as Measurement
from .peers import pyclaw as pyclaw_peer


@dataclass(frozen=True)
class BenchScene:
    """What every method of one scene solves: a named profile, its parameters and the end time.

    Attributes
    ----------
    profile : str
        A named profile shape (:data:`kinsieve.profiles` names).
    k : float
        Swap probability scale.
    phi0 : float
        Uniform starting concentration of small particles.
    height : int
        Rows of the automaton's column.
    tau : float
        Final dimensionless time.
    remix : float
        Diffusive remixing q of the automaton (:func:`kinsieve.simulate`'s ``remix``); with
        q > 0 every continuum solves the remixing rule at the column's depth (mean field:
        D = q/(kN); closure ``"automaton"``: the rule's exact current and its own
        diffusion). This field's default, 0 (the thesis's rule), is the bench's.
    """

    profile: str
    k: float
    phi0: float
    height: int
    tau: float
    remix: float = 0.0

    @property
    def steps(self) -> int:
        """The automaton's steps to :attr:`tau`."""
        return steps_for_length(self.tau, self.k, self.height)


#: The two scenes: the headline (constant f) and Bagnold shear.
SCENES = {
    "constant": BenchScene(profile="simple", k=0.5, phi0=0.3, height=200, tau=0.5),
    "bagnold": BenchScene(profile="bagnold", k=0.5, phi0=0.3, height=200, tau=0.5),
}


def bench_scene(name: str, remix: float = BenchScene.remix) -> BenchScene:
    """The scene ``name`` of :data:`SCENES` with remixing q = ``remix``, checked.

    Raises
    ------
    kinsieve.ParameterError
        Naming ``remix`` where the automaton refuses q (outside [0, 1], or f + q > 1 at
        some bond) or the continuum's closure ``"automaton"`` does (q = 1), with the scene.
    """
    scene = replace(SCENES[name], remix=remix)
    try:
        RunSpec(scene.height, 1, profile=scene.profile, k=scene.k, remix=remix)
        if remix > 0.0:
            _check_the_continuum_takes(scene)
    except ValueError as err:
        reason = str(err).removeprefix("remix").lstrip(": ")
        raise parameter_error(
            "remix",
            f"remix: {reason} (bench scene {name!r}: profile {scene.profile!r}, k = "
            f"{scene.k:g}, {scene.height} rows)",
        ) from None
    return scene


def check_remix(remix: float) -> float:
    """``remix`` as every scene of :data:`SCENES` takes it (:func:`bench_scene`'s checks)."""
    for name in SCENES:
        bench_scene(name, remix)
    return float(remix)


def _check_the_continuum_takes(scene: BenchScene) -> None:
    """The continuum's own checks of the scene's remixing, at τ = 0 on a few cells."""
    continuum.solve(
        phi0=scene.phi0,
        profile=scene.profile,
        k=scene.k,
        cells=4,
        tau=0.0,
        closure="automaton",
        remix=scene.remix,
        height=scene.height,
    )


#: The methods that cannot solve the remixing rule, and why: with remix > 0 they are not
#: run, and ``bench.md`` says so with this reason.
WITHOUT_REMIXING = {
    "continuum_finite_depth": "with remixing the height sets the diffusion only (the "
    "finite-depth corrections are not added), so it would repeat continuum_automaton",
    **{
        method: "PyClaw's traffic_vc Riemann solver has no diffusion term: it solves the "
        "remix-free equation only"
        for method in pyclaw_peer.PYCLAW_METHODS
    },
}


def skipped(remix: float) -> dict[str, str]:
    """The methods a bench with remixing q = ``remix`` does not run, each with the reason."""
    return dict(WITHOUT_REMIXING) if remix > 0.0 else {}


BENCH_METHODS = (
    "automaton",
    "numpy_automaton",
    *SCHEMES,
    "finite_difference",
    "continuum_mean_field",
    "continuum_automaton",
    "continuum_finite_depth",
    *pyclaw_peer.PYCLAW_METHODS,
)
#: The price of the closure: (method, closure, at the automaton's finite depth?). Each
#: closure's N → ∞ limit, and the exact current at the scene's own number of rows.
CLOSURE_VARIANTS = (
    ("continuum_mean_field", "mean_field", False),
    ("continuum_automaton", "automaton", False),
    ("continuum_finite_depth", "automaton", True),
)


@dataclass(frozen=True)
class Sizes:
    """How far each method is pushed."""

    columns: tuple[int, ...]
    numpy_columns: tuple[int, ...]
    cells: tuple[int, ...]
    closure_cells: tuple[int, ...]
    fd_cells: tuple[int, ...]
    repeats: int

    def measurements_per_scene(self, remix: float = BenchScene.remix) -> int:
        """How many rows :meth:`SceneBench.measurements` yields with these sizes and
        remixing q = ``remix`` (the methods of :func:`skipped` yield none)."""
        rows = {
            "automaton": len(self.columns),
            "numpy_automaton": len(self.numpy_columns),
            **{scheme: len(self.cells) for scheme in SCHEMES},
            "finite_difference": len(self.fd_cells),
            **{method: len(self.closure_cells) for method, _, _ in CLOSURE_VARIANTS},
        }
        if pyclaw_peer.missing() is None:
            rows.update({method: len(self.cells) for method in pyclaw_peer.PYCLAW_METHODS})
        left_out = skipped(remix)
        return sum(count for method, count in rows.items() if method not in left_out)

    @classmethod
    def for_mode(cls, quick: bool) -> Sizes:
        """The full report, or the quick one (CI: a few minutes on two cores)."""
        if quick:
            return cls(
                columns=(2**8, 2**10, 2**12, 2**14),
                numpy_columns=(2**8, 2**10),
                cells=(100, 200, 400, 800),
                closure_cells=(100, 200, 400),
                fd_cells=(50, 100, 200),
                repeats=3,
            )
        return cls(
            columns=tuple(2**e for e in range(8, 19, 2)),
            numpy_columns=(2**8, 2**10, 2**12),
            cells=(100, 200, 400, 800, 1600, 3200),
            closure_cells=(100, 200, 400, 800, 1600),
            fd_cells=(50, 100, 200, 400, 800),
            repeats=3,
        )
