"""Run a scene and render it: a PNG, the numbers (``.npz``) and a JSON sidecar.

Each figure kind has one renderer. Renderers compute only what their figure shows (profiles at
the plot's resolution, gate runs that stop when the gates are passed) and return the key numbers
for the report with the points where the result differs from the thesis.
"""

from __future__ import annotations

import math
import time
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core, automaton, compare, continuum, exact, gates, plotting
from .._io import save_figure, save_json, save_npz
from ..profiles import shape_values
from . import observe
from .loading import to_dict
from .model import ContinuumSpec, Scene

#: Stated tolerance of the mirror test in the report, in standard errors.
MIRROR_SE = 4.0
DIFF_CMAP = "cividis"


@dataclass(frozen=True)
class Rendered:
    """What rendering a scene produced.

    Attributes
    ----------
    scene : Scene
        The scene as run (quick sizes applied).
    png, npz, json : Path
        The figure, its numbers, and the sidecar (parameters, seeds, version, key numbers).
    numbers : dict
        Key numbers for the report (JSON-ready; NaN written as null).
    differences : tuple of str
        Where the result differs from the thesis.
    elapsed : float
        Wall-clock seconds.
    """

    scene: Scene
    png: Path
    npz: Path
    json: Path
    numbers: dict[str, Any]
    differences: tuple[str, ...]
    elapsed: float


class _Context:
    """Seeds, sizes and progress shared by one scene's runs."""

    def __init__(self, scene: Scene, base_seed: int, progress: bool | None) -> None:
        self.scene = scene
        self.base_seed = base_seed
        self.progress = progress
        self.seeds: dict[str, int] = {}
        self._salt = zlib.crc32(scene.name.encode())

    def seed(self, label: str) -> int:
        """A seed for the run ``label``, independent of every other run of every scene."""
        sequence = np.random.SeedSequence(
            self.base_seed, spawn_key=(self._salt, zlib.crc32(label.encode()))
        )
        value = int(sequence.generate_state(1, np.uint64)[0])
        self.seeds[label] = value
        return value

    def tau_max(self, profile: str) -> float:
        s = self.scene
        if s.tau_max is not None:
            return s.tau_max
        return automaton.default_steps(profile, s.k, s.height) * s.k / (2.0 * s.height)

    def steps_for(self, tau: float) -> int:
        return max(1, round(tau * 2 * self.scene.height / self.scene.k))

    def simulate(
        self, label: str, profile: str, phi0: float, tau: float, init: Any = "balanced"
    ) -> automaton.Run:
        s = self.scene
        steps = self.steps_for(tau)
        return automaton.simulate(
            s.height,
            s.columns,
            phi0=phi0,
            profile=profile,
            k=s.k,
            steps=steps,
            init=init,
            seed=self.seed(label),
            record_every=max(1, steps // s.records),
            progress=self.progress,
        )


def render(
    scene: Scene,
    out: str | Path,
    *,
    quick: bool = False,
    seed: int = 1,
    progress: bool | None = None,
) -> Rendered:
    """Run ``scene`` and write ``<name>.png``, ``<name>.npz`` and ``<name>.json`` into ``out``.

    Parameters
    ----------
    scene
        What to run.
    out
        Output folder (created if needed). Every file is written to a temporary name and
        renamed, so an interrupted run leaves no half-written file.
    quick
        Use the scene's ``quick`` sizes.
    seed
        Base seed, used when the scene sets none; each run derives its own from it.
    progress
        Progress bars (None: when standard error is a terminal).

    Returns
    -------
    Rendered
    """
    import matplotlib.pyplot as plt

    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a Scene, got {type(scene).__name__}")
    began = time.perf_counter()
    sized = scene.sized(quick)
    base = scene.seed if scene.seed is not None else seed
    context = _Context(sized, base, progress)
    renderer = _RENDERERS[sized.kind]
    figure, arrays, numbers, differences = renderer(context)
    out = Path(out)
    try:
        png = save_figure(figure, out / f"{sized.name}.png")
    finally:
        plt.close(figure)
    npz = save_npz(arrays, out / f"{sized.name}.npz")
    elapsed = time.perf_counter() - began
    numbers = _json_safe(numbers)
    sidecar = {
        "scene": to_dict(sized),
        "quick": quick,
        "seed": base,
        "run_seeds": context.seeds,
        "version": _core.__version__,
        "build": _core.BUILD_PROFILE,
        "elapsed_seconds": round(elapsed, 3),
        "png": png.name,
        "npz": npz.name,
        "arrays": {k: {"shape": list(v.shape), "dtype": str(v.dtype)} for k, v in arrays.items()},
        "numbers": numbers,
        "differences_from_thesis": list(differences),
    }
    js = save_json(sidecar, out / f"{sized.name}.json")
    return Rendered(sized, png, npz, js, numbers, tuple(differences), elapsed)


def _json_safe(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return None if not math.isfinite(value) else round(value, 6)
    return value


def _colorbar(figure: Any, axes: Any, *, label: str = plotting.PHI_LABEL, **kw: Any) -> None:
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    vmin, vmax = kw.get("vmin", 0.0), kw.get("vmax", 1.0)
    mappable = ScalarMappable(Normalize(vmin, vmax), cmap=kw.get("cmap", plotting.CMAP))
    figure.colorbar(mappable, ax=axes, label=label, shrink=0.9)


def _label(profile: str, phi0: float) -> str:
    return f"{profile}, φ0 = {phi0:.0%}"


# --- evolution -----------------------------------------------------------------------------


def _velocity(profile: str, zeta: np.ndarray) -> np.ndarray:
    """Downslope velocity u(ζ) with f = k u' (the final theory), scaled to u(1) = 1."""
    g = shape_values(profile, zeta)
    u = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(zeta))])
    return u / u[-1] if u[-1] > 0 else np.ones_like(zeta)


def _evolution(context: _Context):
    s = context.scene
    panels = s.panels
    runs = [
        context.simulate(f"panel{i}", p, phi0, context.tau_max(p))
        for i, (p, phi0) in enumerate(panels)
    ]
    extra_left = 2 if s.show_frequency else 0
    extra_right = int(bool(s.slices_at)) + int(bool(s.profiles_at))
    ncols = extra_left + len(runs) + extra_right
    rows = 2 if s.surfaces else 1
    figure = _figure(ncols, rows, wide=[0.6] * extra_left + [1.0] * (ncols - extra_left))
    grid = figure.add_gridspec(
        rows, ncols, width_ratios=[0.6] * extra_left + [1.0] * (ncols - extra_left)
    )
    figure.suptitle(s.title)
    if s.show_frequency:
        z = np.linspace(0.0, 1.0, 201)
        profile = panels[0][0]
        ax = figure.add_subplot(grid[0, 0])
        ax.plot(_velocity(profile, z), z)
        ax.set(xlabel="u / u(1)", ylabel=plotting.ZETA_LABEL, title="A: velocity", ylim=(0, 1))
        ax = figure.add_subplot(grid[0, 1])
        ax.plot(s.k * shape_values(profile, z), z)
        ax.set(xlabel="f = k u'", ylabel=plotting.ZETA_LABEL, title="B: frequency", ylim=(0, 1))
        ax.set_xlim(0.0, max(s.k * 1.05, 1e-3))
    contour_axes = []
    for i, (run, (profile, phi0)) in enumerate(zip(runs, panels, strict=True)):
        ax = figure.add_subplot(grid[0, extra_left + i])
        letter = "C: " if s.show_frequency else ""
        plotting.phi_contour(
            run.tau, run.zeta, run.phi, ax=ax, colorbar=False, title=letter + _label(profile, phi0)
        )
        for z in s.slices_at:
            ax.axhline(z, color="white", lw=0.8, ls="--")
        contour_axes.append(ax)
    _colorbar(figure, contour_axes)
    col = extra_left + len(runs)
    if s.slices_at:
        ax = figure.add_subplot(grid[0, col])
        for run, (profile, phi0) in zip(runs, panels, strict=True):
            for z in s.slices_at:
                row = min(int(z * s.height), s.height - 2) // 2 * 2
                values = 0.5 * (run.phi[:, row] + run.phi[:, row + 1])
                ax.plot(run.tau, values, label=f"{_label(profile, phi0)}, ζ = {z:g}")
        ax.set(xlabel=plotting.TAU_LABEL, ylabel="φ", title="slice", ylim=(0, 1))
        ax.legend(fontsize="small")
        col += 1
    if s.profiles_at:
        ax = figure.add_subplot(grid[0, col])
        for run, (profile, phi0) in zip(runs, panels, strict=True):
            for t in s.profiles_at:
                j = int(np.argmin(np.abs(run.tau - t)))
                pairs, zp = observe.pair_average(run.phi[j : j + 1])
                ax.plot(pairs[0], zp, label=f"{_label(profile, phi0)}, τ = {run.tau[j]:.2f}")
        ax.set(xlabel="φ", ylabel=plotting.ZETA_LABEL, title="profiles", xlim=(0, 1), ylim=(0, 1))
        ax.legend(fontsize="small")
    if s.surfaces:
        for i, run in enumerate(runs):
            ax = figure.add_subplot(grid[1, extra_left + i], projection="3d")
            stride = max(1, len(run.tau) // 120)
            plotting.phi_surface(run.tau[::stride], run.zeta, run.phi[::stride], ax=ax)
    arrays: dict[str, np.ndarray] = {"zeta": np.asarray(runs[0].zeta)}
    numbers: dict[str, Any] = {"panels": []}
    differences: list[str] = []
    for i, (run, (profile, phi0)) in enumerate(zip(runs, panels, strict=True)):
        arrays[f"tau_{i}"] = np.asarray(run.tau)
        arrays[f"phi_{i}"] = np.asarray(run.phi, dtype=np.float32)
        entry, diff = _evolution_numbers(run, profile, phi0, s.k)
        numbers["panels"].append(entry)
        differences.extend(diff)
    return figure, arrays, numbers, _unique(differences)


def _evolution_numbers(run: automaton.Run, profile: str, phi0: float, k: float):
    pairs, _ = observe.pair_average(run.phi)
    degree = observe.segregation_degree(pairs)
    frozen_tau = run.k * run.steps_taken / (2.0 * run.height) if run.stopped_early else None
    entry: dict[str, Any] = {
        "profile": profile,
        "phi0": run.phi0_realised,
        "tau_end": float(run.tau[-1]),
        "segregation_at_end": float(degree[-1]),
        "tau_90_segregated": observe.first_time(run.tau, degree, 0.9),
        "tau_fully_segregated": frozen_tau,
    }
    differences = []
    if profile == "simple" and 0 < phi0 < 1:
        tau_meet, _ = observe.triple_point(run.tau, pairs, run.phi0_realised)
        predicted, _ = exact.triple_point(run.phi0_realised, closure="automaton", k=k)
        entry.update(
            triple_point_tau=tau_meet,
            triple_point_tau_mean_field=1.0,
            triple_point_tau_exact_current=predicted,
        )
        differences.append(
            f"Simple shear, φ0 = {phi0:.0%}: the shocks meet at τ = {tau_meet:.3f}, not at "
            f"the thesis's τ = 1 (t = t_c). The automaton's current is that of the "
            f"sublattice-parallel TASEP, which puts the meeting at τ = {predicted:.3f} for "
            f"k = {k:g}; the mean-field flux φ(1 - φ) holds only as k → 0. (The meeting height "
            "is φ0 by conservation.)"
        )
    if profile in ("linear", "bagnold", "shear_band") and frozen_tau is not None:
        differences.append(
            f"{profile}, φ0 = {phi0:.0%}: every column of this {run.height}-row lattice was "
            f"fully segregated, so the run stopped, at τ = {frozen_tau:.2f}. f vanishes only at "
            "a wall, and every bond of a finite column has f > 0, so complete segregation is "
            "reached in finite time; the thesis says it is never reached."
        )
    return entry, differences


def _unique(items: list[str]) -> list[str]:
    seen: dict[str, None] = {}
    for item in items:
        seen.setdefault(item, None)
    return list(seen)


def _figure(ncols: int, nrows: int, *, wide: list[float] | None = None, height: float = 3.6):
    import matplotlib.pyplot as plt

    width = sum(wide) * 3.8 if wide else ncols * 3.8
    return plt.figure(figsize=(max(width, 6.0) + 1.0, height * nrows + 0.6), layout="constrained")


# --- gates ---------------------------------------------------------------------------------


def _symmetric(profile: str) -> bool:
    """Whether f(ζ) = f(1 - ζ) (checked on a grid)."""
    z = np.linspace(0.0, 1.0, 101)
    return bool(np.allclose(shape_values(profile, z), shape_values(profile, 1.0 - z)))


def _flipped(profile: str):
    """The shape g(1 - ζ) of a named profile, as a callable."""

    def flipped(zeta: np.ndarray) -> np.ndarray:
        return shape_values(profile, 1.0 - np.asarray(zeta))

    flipped.__name__ = f"{profile}_flipped"
    return flipped


def _gate_curves(
    context: _Context, profile: Any, species: str, label: str | None = None
) -> dict[str, np.ndarray]:
    s = context.scene
    spec = s.gates
    assert spec is not None
    columns = max(1, s.columns // spec.replicas)
    steps = np.array(
        [
            gates.gate_times(
                spec.heights,
                species=species,
                profile=profile,
                k=s.k,
                height=s.height,
                columns=columns,
                contaminant=spec.contaminant,
                passed=spec.passed,
                seed=context.seed(f"gates/{label or profile}/{species}/{r}"),
                progress=context.progress,
            ).steps
            for r in range(spec.replicas)
        ]
    )
    mean = steps.mean(axis=0)
    se = steps.std(axis=0, ddof=1) / math.sqrt(spec.replicas)
    scale = s.k / (2.0 * s.height)
    return {"steps": steps, "tau": mean * scale, "tau_se": se * scale}


def _continuum_curves(context: _Context, profile: str, species: str, closure: str) -> np.ndarray:
    s = context.scene
    spec = s.gates
    cont = s.continuum or ContinuumSpec()
    assert spec is not None
    return gates.gate_times(
        spec.heights,
        species=species,
        profile=profile,
        k=s.k,
        height=s.height,
        contaminant=spec.contaminant,
        passed=spec.passed,
        method="continuum",
        closure=closure,
        cells=cont.cells,
        scheme=cont.scheme,
        progress=context.progress,
    ).tau


def _mirror_pairs(heights: tuple[float, ...]) -> list[tuple[int, int]]:
    """Index pairs (i, j) with heights[j] = 1 - heights[i]."""
    h = np.asarray(heights)
    pairs = []
    for i, d in enumerate(h):
        j = np.flatnonzero(np.abs(h - (1.0 - d)) < 1e-9)
        if j.size:
            pairs.append((i, int(j[0])))
    return pairs


def _gates(context: _Context):
    s = context.scene
    spec = s.gates
    assert spec is not None
    heights = np.asarray(spec.heights)
    closures = (s.continuum or ContinuumSpec()).closures if spec.continuum else ()
    curves: dict[str, dict[str, dict[str, np.ndarray]]] = {}
    for profile in s.profiles:
        curves[profile] = {}
        for species in gates.SPECIES:
            entry = _gate_curves(context, profile, species)
            for closure in closures:
                entry[f"continuum_{closure}"] = _continuum_curves(
                    context, profile, species, closure
                )
            curves[profile][species] = entry
        if not _symmetric(profile):
            curves[profile]["small_flipped"] = _gate_curves(
                context, _flipped(profile), "small", label=f"{profile}_flipped"
            )
    first = s.profiles[0]
    # Contours of the first profile's two runs, long enough to show every gate being passed.
    evolutions = {}
    for species in gates.SPECIES:
        finite = curves[first][species]["tau"][np.isfinite(curves[first][species]["tau"])]
        tau_end = 1.15 * float(finite.max()) if finite.size else context.tau_max(first)
        start = "large_bottom" if species == "large" else "small_top"
        lattice = _core.initial_lattice(
            s.height, s.columns, start=start, fraction=spec.contaminant, seed=0
        )
        evolutions[species] = context.simulate(
            f"evolution/{species}", first, 0.5, tau_end, init=lattice
        )
    n_race = len(s.profiles)
    figure = _figure(max(2, n_race), 3, height=3.4)
    grid = figure.add_gridspec(3, 2 * max(2, n_race))
    figure.suptitle(s.title)
    half = max(2, n_race)
    top_axes = []
    for col, species in enumerate(gates.SPECIES):
        ax = figure.add_subplot(grid[0, col * half : (col + 1) * half])
        run = evolutions[species]
        verb = "rising" if species == "large" else "sinking"
        plotting.phi_contour(
            run.tau, run.zeta, run.phi, ax=ax, colorbar=False, title=f"{species} {verb}, {first}"
        )
        ax.plot(curves[first][species]["tau"], heights, "w.", ms=6, label="90% gate passed")
        ax.legend(loc="upper right", fontsize="small")
        top_axes.append(ax)
    _colorbar(figure, top_axes)
    ax = figure.add_subplot(grid[1, 1 : 2 * half - 1])
    colours = {"large": "tab:blue", "small": "tab:orange"}
    for species in gates.SPECIES:
        c = curves[first][species]
        ax.errorbar(
            heights,
            c["tau"],
            yerr=c["tau_se"],
            fmt="o-",
            color=colours[species],
            label=f"{species} ({'rising' if species == 'large' else 'sinking'}), automaton",
        )
        for closure in closures:
            style = "-" if closure == "automaton" else ":"
            ax.plot(
                heights,
                c[f"continuum_{closure}"],
                style,
                color=colours[species],
                alpha=0.7,
                label=f"{species}, continuum ({closure})",
            )
    ax.set(
        xlabel="gate height d",
        ylabel=f"τ for {spec.passed:.0%} past d",
        xlim=(0, 1),
        title=f"{spec.passed:.0%} gate times, {first} (thesis layout)",
    )
    ax.legend(fontsize="small", ncol=2)
    numbers: dict[str, Any] = {"heights": heights.tolist(), "profiles": {}}
    differences: list[str] = []
    mirror = _mirror_pairs(spec.heights)
    for col, profile in enumerate(s.profiles):
        ax = figure.add_subplot(grid[2, 2 * col : 2 * col + 2] if n_race > 1 else grid[2, :])
        large, small = curves[profile]["large"], curves[profile]["small"]
        distance_large, distance_small = heights, 1.0 - heights
        ax.errorbar(
            distance_large,
            large["tau"],
            yerr=large["tau_se"],
            fmt="o",
            color=colours["large"],
            label="large rising",
        )
        ax.errorbar(
            distance_small,
            small["tau"],
            yerr=small["tau_se"],
            fmt="s",
            mfc="none",
            color=colours["small"],
            label="small sinking",
        )
        if "continuum_automaton" in large:
            order = np.argsort(distance_small)
            ax.plot(
                distance_large, large["continuum_automaton"], "-", color=colours["large"], alpha=0.6
            )
            ax.plot(
                distance_small[order],
                small["continuum_automaton"][order],
                "--",
                color=colours["small"],
                alpha=0.6,
            )
        if "small_flipped" in curves[profile]:
            fl = curves[profile]["small_flipped"]
            ax.plot(
                distance_small, fl["tau"], "+", color="0.3", ms=9, label="small sinking, f(1 - ζ)"
            )
        ax.set(
            xlabel="distance from the starting wall",
            ylabel="τ",
            title=f"race: {profile}",
            xlim=(0, 1),
        )
        ax.legend(fontsize="small")
        flipped = curves[profile].get("small_flipped")
        entry, diff = _race_numbers(profile, large, small, flipped, mirror, heights)
        numbers["profiles"][profile] = entry
        differences.extend(diff)
    arrays: dict[str, np.ndarray] = {"heights": heights}
    for profile, by_species in curves.items():
        for species, entry in by_species.items():
            for key, value in entry.items():
                arrays[f"{profile}/{species}/{key}"] = np.asarray(value)
    for species, run in evolutions.items():
        arrays[f"evolution/{species}/tau"] = np.asarray(run.tau)
        arrays[f"evolution/{species}/phi"] = np.asarray(run.phi, dtype=np.float32)
    arrays["zeta"] = np.asarray(evolutions["large"].zeta)
    return figure, arrays, numbers, differences


def _mirror_rows(first, second, mirror, heights):
    """Rows comparing ``first`` at d with ``second`` at 1 - d, in standard errors."""
    rows = []
    for i, j in mirror:
        diff = first["tau"][i] - second["tau"][j]
        se = math.hypot(first["tau_se"][i], second["tau_se"][j])
        z = diff / se if se > 0 else (0.0 if diff == 0 else math.copysign(math.inf, diff))
        rows.append(
            {
                "distance": float(heights[i]),
                "large_tau": float(first["tau"][i]),
                "large_se": float(first["tau_se"][i]),
                "small_tau": float(second["tau"][j]),
                "small_se": float(second["tau_se"][j]),
                "difference_in_se": z,
            }
        )
    finite = [
        abs(r["difference_in_se"]) for r in rows if math.isfinite(r["large_tau"] - r["small_tau"])
    ]
    return rows, max(finite, default=math.nan)


def _race_numbers(profile, large, small, flipped, mirror, heights):
    """Mirror test: large at d against small at 1 - d, in standard errors."""
    rows, worst = _mirror_rows(large, small, mirror, heights)
    symmetric = bool(worst <= MIRROR_SE)
    entry: dict[str, Any] = {
        "mirror": rows,
        "max_difference_in_se": worst,
        "mirror_images": symmetric,
        "large_first_at": [r["distance"] for r in rows if r["difference_in_se"] < -MIRROR_SE],
        "small_first_at": [r["distance"] for r in rows if r["difference_in_se"] > MIRROR_SE],
    }
    if flipped is not None:
        _, worst_flipped = _mirror_rows(large, flipped, mirror, heights)
        entry["max_difference_in_se_against_flipped_profile"] = worst_flipped
    differences = []
    if symmetric:
        differences.append(
            f"{profile}: the large-rising and small-sinking gate curves are mirror images "
            f"(large at d against small at 1 - d: at most {worst:.1f} standard errors apart, "
            f"tolerance {MIRROR_SE:g}), so neither species is faster. Swapping the species and "
            "flipping the column is a symmetry of the rule, and this profile is symmetric "
            "about ζ = 1/2."
        )
    else:
        lead = ", ".join(f"{d:g}" for d in entry["large_first_at"]) or "none"
        trail = ", ".join(f"{d:g}" for d in entry["small_first_at"]) or "none"
        text = (
            f"{profile}: the curves are not mirror images (up to {worst:.0f} standard errors "
            f"apart). The large are faster over distances {lead}; the small over {trail}; the "
            "rest are ties."
        )
        if flipped is not None:
            text += (
                " This is the profile, not the species: the small sinking under the flipped "
                f"profile f(1 - ζ) take the large-rising times to within "
                f"{entry['max_difference_in_se_against_flipped_profile']:.1f} standard errors. "
                "The large start where f is "
                f"{'largest' if profile in ('bagnold', 'linear') else 'smallest'}, the small "
                "where it is smallest."
            )
        differences.append(text)
    return entry, differences


# --- continuum ------------------------------------------------------------------------------


def _continuum(context: _Context):

    s = context.scene
    spec = s.continuum
    assert spec is not None
    panels = s.panels
    closures = spec.closures
    figure = _figure(len(panels), len(closures))
    grid = figure.add_gridspec(len(closures), len(panels))
    figure.suptitle(s.title)
    arrays: dict[str, np.ndarray] = {}
    numbers: dict[str, Any] = {"panels": []}
    differences: list[str] = []
    axes = []
    for r, closure in enumerate(closures):
        for c, (profile, phi0) in enumerate(panels):
            tau = np.linspace(0.0, context.tau_max(profile), s.records + 1)
            sol = continuum.solve(
                phi0=phi0,
                profile=profile,
                k=s.k,
                cells=spec.cells,
                tau=tau,
                scheme=spec.scheme,
                closure=closure,
                init="uniform",
            )
            phi = np.asarray(sol.phi)
            ax = figure.add_subplot(grid[r, c])
            plotting.phi_contour(
                np.asarray(sol.tau),
                np.asarray(sol.zeta),
                phi,
                ax=ax,
                colorbar=False,
                title=f"{_label(profile, phi0)}, {closure}",
            )
            axes.append(ax)
            arrays[f"{closure}/phi_{c}"] = phi.astype(np.float32)
            arrays[f"{closure}/tau_{c}"] = np.asarray(sol.tau)
            arrays["zeta"] = np.asarray(sol.zeta)
            entry: dict[str, Any] = {"profile": profile, "phi0": phi0, "closure": closure}
            if profile == "simple" and 0 < phi0 < 1:
                measured = observe.triple_point(np.asarray(sol.tau), phi, phi0)
                predicted = exact.triple_point(phi0, closure=closure, k=s.k)
                _shock_lines(ax, phi0, predicted, float(tau[-1]))
                closed = _closed_form_cells(sol, phi0, closure, s.k)
                l1 = np.abs(phi - closed).mean(axis=1)
                entry.update(
                    triple_point_tau=measured[0],
                    closed_form_tau=predicted[0],
                    relative_error=abs(measured[0] - predicted[0]) / predicted[0],
                    l1_vs_closed_form_mean=float(l1.mean()),
                    l1_vs_closed_form_max=float(l1.max()),
                )
                if closure == "automaton":
                    differences.append(
                        f"φ0 = {phi0:.0%}: with the automaton's exact current at k = {s.k:g} "
                        f"the triple point is at τ = {predicted[0]:.3f}, not 1 as the "
                        "thesis's mean-field flux gives."
                    )
            numbers["panels"].append(entry)
    _colorbar(figure, axes)
    if any(p == "simple" for p, _ in panels) and "mean_field" in closures:
        differences.append(
            "Shocks captured by a finite-volume scheme (no breakdown at the first shock, "
            "unlike the thesis's finite differences); black lines: closed-form shocks."
        )
    return figure, arrays, numbers, differences


def _closed_form_cells(sol: Any, phi0: float, closure: str, k: float) -> np.ndarray:
    """Exact cell averages of the homogeneous constant-f solution at every output time."""
    widths = np.diff(sol.edges)
    return np.stack(
        [
            np.diff(exact.homogeneous_mass(sol.edges, t, phi0, closure=closure, k=k)) / widths
            for t in sol.tau
        ]
    )


def _shock_lines(ax: Any, phi0: float, meeting: tuple[float, float], tau_end: float) -> None:
    """Closed-form constant-f fronts: straight to the triple point, then one stationary shock."""
    t_meet, z_meet = meeting
    ax.plot([0.0, t_meet], [0.0, z_meet], "k-", lw=1.2)
    ax.plot([0.0, t_meet], [1.0, z_meet], "k-", lw=1.2)
    ax.plot([t_meet, max(tau_end, t_meet)], [z_meet, z_meet], "k-", lw=1.2)


# --- comparison -----------------------------------------------------------------------------


def _comparison(context: _Context):

    s = context.scene
    spec = s.continuum
    assert spec is not None
    profile, phi0 = s.panels[0]
    run = context.simulate("automaton", profile, phi0, context.tau_max(profile))
    auto, zeta_pairs = observe.pair_average(run.phi)
    bins = auto.shape[1]
    factor = max(1, math.ceil(spec.cells / bins))
    closures = spec.closures
    figure = _figure(3, len(closures))
    grid = figure.add_gridspec(len(closures), 3)
    figure.suptitle(s.title)
    arrays: dict[str, np.ndarray] = {
        "tau": np.asarray(run.tau),
        "zeta": zeta_pairs,
        "automaton": auto.astype(np.float32),
    }
    numbers: dict[str, Any] = {
        "profile": profile,
        "phi0": run.phi0_realised,
        "closures": {},
        "grid": f"{len(run.tau)} times × {bins} row pairs",
    }
    differences: list[str] = []
    phi_axes, diff_axes = [], []
    limit = 0.0
    diffs = {}
    for closure in closures:
        sol = continuum.solve(
            phi0=run.phi0_realised,
            profile=profile,
            k=s.k,
            cells=bins * factor,
            tau=np.asarray(run.tau),
            scheme=spec.scheme,
            closure=closure,
            init="uniform",
        )
        cont = compare.block_average(np.asarray(sol.phi), factor)
        diffs[closure] = (cont, auto - cont)
        limit = max(limit, float(np.max(np.abs(auto - cont))))
    limit = max(limit, 1e-6)
    for r, closure in enumerate(closures):
        cont, diff = diffs[closure]
        ax = figure.add_subplot(grid[r, 0])
        plotting.phi_contour(
            run.tau,
            zeta_pairs,
            auto,
            ax=ax,
            colorbar=False,
            title=f"automaton ({s.height}×{s.columns}), rows paired",
        )
        phi_axes.append(ax)
        ax = figure.add_subplot(grid[r, 1])
        plotting.phi_contour(
            run.tau,
            zeta_pairs,
            cont,
            ax=ax,
            colorbar=False,
            title=f"continuum, {closure}, {spec.scheme}",
        )
        phi_axes.append(ax)
        ax = figure.add_subplot(grid[r, 2])
        plotting.phi_contour(
            run.tau,
            zeta_pairs,
            diff,
            ax=ax,
            colorbar=False,
            cmap=DIFF_CMAP,
            vmin=-limit,
            vmax=limit,
            title=f"difference ({closure})",
        )
        diff_axes.append(ax)
        l1 = np.abs(diff).mean(axis=1)
        # Binomial scatter of a row-pair mean over 2 × columns sites, for scale.
        noise = np.sqrt(2.0 / np.pi * np.clip(cont * (1.0 - cont), 0.0, None) / (2 * s.columns))
        numbers["closures"][closure] = {
            "noise_floor_l1": float(noise.mean()),
            "l1_mean_over_tau": float(l1.mean()),
            "l1_max_over_tau": float(l1.max()),
            "tau_of_l1_max": float(run.tau[int(np.argmax(l1))]),
            "max_abs_difference": float(np.abs(diff).max()),
        }
        arrays[f"continuum_{closure}"] = cont.astype(np.float32)
        arrays[f"difference_{closure}"] = diff.astype(np.float32)
    _colorbar(figure, phi_axes)
    _colorbar(
        figure,
        diff_axes,
        label="φ automaton − φ continuum",
        cmap=DIFF_CMAP,
        vmin=-limit,
        vmax=limit,
    )
    c = numbers["closures"]
    differences.append(
        "Solved through the shock with a finite-volume scheme; the thesis's finite differences "
        "failed where the discontinuity forms."
    )
    if "automaton" in c and "mean_field" in c:
        a, m = c["automaton"], c["mean_field"]
        closer = "automaton" if a["l1_mean_over_tau"] < m["l1_mean_over_tau"] else "mean_field"
        differences.append(
            f"Mean L1 distance to the automaton: {a['l1_mean_over_tau']:.4f} with the "
            f"automaton's exact current (worst {a['l1_max_over_tau']:.4f} at τ = "
            f"{a['tau_of_l1_max']:.2f}), {m['l1_mean_over_tau']:.4f} with the thesis's "
            f"mean-field flux (worst {m['l1_max_over_tau']:.4f} at τ = "
            f"{m['tau_of_l1_max']:.2f}); sampling noise alone gives about "
            f"{a['noise_floor_l1']:.4f}. The {closer} closure is closer."
        )
    return figure, arrays, numbers, differences


_RENDERERS = {
    "evolution": _evolution,
    "gates": _gates,
    "continuum": _continuum,
    "comparison": _comparison,
}
