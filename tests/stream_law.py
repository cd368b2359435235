"""The law of the automaton and of its balanced start, as ensemble statistics.

A release's random stream fixes which random bits decide which swap and which trade; a seed
gives the same run within a release only. What must not change across releases is the law
those bits sample. This module measures it: fixed ensembles (lattice sizes, profiles, starts,
steps; :data:`ENSEMBLES`) are run in independent replicas, and each statistic is the mean over
the replicas, kept with its standard error and replica count.

The statistics, one value per replica:

* ``profile`` ensembles (balanced binary starts; constant f at k = 0.3, 0.5, 0.7, Bagnold, and
  one with remixing): the small-particle fraction of three row bands (bottom, middle, top
  quarter) at three record steps, and for constant f the triple point
  (:func:`kinsieve.scenes.observe.measured_triple_point`) and the time at which the degree of
  segregation reaches :data:`kinsieve.compare.SEGREGATED` (90%);
* ``mixture`` (three sizes, Bagnold): the same bands of the smallest species and of the two
  smaller ones together;
* ``gates``: the step at which 90% of a contaminant layer (large rising, small sinking) is past
  each gate (:func:`kinsieve.gate_times`);
* ``lanes``: how far the columns of one 64-column block (the lanes of one word) vary
  together: the excess variance of the block sums of each band's per-column counts after a
  run, ``Var(block sum) / (64 Var(column)) - 1``, 0 for independent columns (and about
  ``-63 / (L - 1)`` from the balanced start's fixed row sums); a scheme whose lanes share
  random bits moves it, whatever it does to the means;
* ``start``: whole-lattice statistics of large balanced starts (the spread of the overlap of
  neighbouring rows and of neighbouring columns, the density of 2 × 2 checkerboards and of
  small neighbours along a row), of small and large, and of a three-size mixture (its
  smallest species, and its two smaller ones together, against the rest).

Three measurements of each: kinsieve (:func:`measure`), the independent numpy automaton
(:func:`measure_numpy`, :func:`kinsieve.bench.baselines.numpy_automaton` run from starts the
package's initialiser draws, as it has no initialiser of its own; it returns no lattice, so
it measures the kinds in :data:`NUMPY_KINDS` only) and the fixture :data:`FIXTURE`, kinsieve
under random stream version 1 with other seeds. :func:`z_scores` compares two.

Write the fixture (with the release before random stream version 2), or print the tests'
comparisons with their z-scores::

    PYTHONPATH=python python tests/stream_law.py
    PYTHONPATH=python python tests/stream_law.py --compare
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import math
import subprocess
import sys
import time
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import kinsieve as ks
from kinsieve import _core, compare
from kinsieve.bench.baselines import numpy_automaton
from kinsieve.gates import first_crossing, replica_seeds
from kinsieve.gates.automaton import core_spec
from kinsieve.scenes.observe import measured_triple_point
from kinsieve.timescale import tau_of_steps

FIXTURE = Path(__file__).resolve().parent / "data" / "stream1_ensemble_law.json"
#: The random stream the fixture was drawn with: version 1, the stream of kinsieve 0.1.
STREAM_VERSION = 1
#: Command that writes the fixture, recorded in it.
COMMAND = "PYTHONPATH=python python tests/stream_law.py"

HEIGHT = 64
COLUMNS = 1024
#: Row bands of the profile statistics: the bottom, middle and top quarter of the column (read
#: while all three are still mixing, so that no band's value sits at 0 or 1, where its replicas
#: would be few rare events rather than a spread that a standard error describes).
BANDS = ((0, HEIGHT // 4), (3 * HEIGHT // 8, 5 * HEIGHT // 8), (3 * HEIGHT // 4, HEIGHT))
#: Replicas of each ensemble in the fixture.
FIXTURE_REPLICAS = 256


@dataclass(frozen=True)
class Ensemble:
    """One ensemble: what runs (``spec``, a RunSpec or a GateSpec without seed) and the steps
    at which its band statistics are read."""

    name: str
    kind: str
    spec: Any
    at: tuple[int, ...] = ()

    def seeded(self, seed: int) -> Any:
        """The spec of one replica."""
        return dataclasses.replace(self.spec, seed=seed)


def _run(
    profile: str, k: float, steps: int, record_every: int, columns: int = COLUMNS, **fields: Any
) -> ks.RunSpec:
    fields.setdefault("phi0", 0.3)
    return ks.RunSpec(
        HEIGHT,
        columns,
        profile=profile,
        k=k,
        steps=steps,
        record_every=record_every,
        **fields,
    )


def _gates(
    species: str, profile: str, k: float, steps: int, gates: tuple[float, ...] = (0.25, 0.5, 0.75)
) -> ks.GateSpec:
    # gates at row boundaries (16, 32, 48 of 64 rows): no row centre is near them
    return ks.GateSpec(
        gates=gates,
        species=species,
        profile=profile,
        k=k,
        height=HEIGHT,
        columns=COLUMNS,
        steps=steps,
    )


#: The ensembles. Constant f at k = 0.7 and 0.3 and Bagnold draw with swap probabilities that
#: are no short binary fraction; k = 1/2 is the exact half. Constant-f runs read their bands at
#: about 0.2, 0.4 and 0.6 of the triple point τ* (0.60, 0.73 and 0.84 with the exact current)
#: and run to 0.8 τ*, past the records its estimator fits. Gate runs stop at their last gate;
#: ``steps`` only bounds the numpy automaton's run (about 1.3 times the slowest gate).
ENSEMBLES = (
    Ensemble("simple k=0.7", "profile", _run("simple", 0.7, 90, 3, phi0=0.5), (21, 42, 63)),
    Ensemble("simple k=0.5", "profile", _run("simple", 0.5, 150, 5), (35, 75, 110)),
    Ensemble("simple k=0.3", "profile", _run("simple", 0.3, 290, 10), (70, 140, 220)),
    Ensemble("bagnold k=0.5", "profile", _run("bagnold", 0.5, 120, 40), (40, 80, 120)),
    Ensemble(
        "simple k=0.3 remix=0.15",
        "profile",
        _run("simple", 0.3, 150, 50, remix=0.15),
        (50, 100, 150),
    ),
    Ensemble(
        "mixture bagnold k=0.5",
        "mixture",
        _run("bagnold", 0.5, 120, 40, phi0=None, fractions=(0.3, 0.3, 0.4)),
        (40, 80, 120),
    ),
    Ensemble("gates large bagnold k=0.5", "gates", _gates("large", "bagnold", 0.5, 450)),
    Ensemble(
        "gates small bagnold k=0.5", "gates", _gates("small", "bagnold", 0.5, 540, (0.5, 0.75))
    ),
    Ensemble("gates large simple k=0.3", "gates", _gates("large", "simple", 0.3, 540)),
    Ensemble("gates small simple k=0.7", "gates", _gates("small", "simple", 0.7, 180)),
    # 8192 columns: 128 blocks per replica estimate each block variance to 13%
    Ensemble("lanes simple k=0.7", "lanes", _run("simple", 0.7, 42, 42, 8192, phi0=0.5), (42,)),
    Ensemble("lanes bagnold k=0.5", "lanes", _run("bagnold", 0.5, 80, 80, 8192), (80,)),
    Ensemble("balanced start 200x8192", "start", ks.RunSpec(200, 8192, phi0=0.3, steps=0)),
    Ensemble(
        "mixture start 64x2048",
        "start",
        ks.RunSpec(64, 2048, fractions=(0.25, 0.25, 0.5), phi0=None, steps=0),
    ),
)
#: The kinds the numpy automaton measures too.
NUMPY_KINDS = ("profile", "mixture", "gates")
#: Columns of one word of the bit-packed lattice: the lanes that one random word decides.
LANES = 64

#: Names of the statistics of a start, in the order :func:`start_statistics` gives them.
START_STATISTICS = (
    "row overlap variance",
    "column overlap variance",
    "checkerboards per site",
    "row neighbours per site",
)


def statistic_names(ensemble: Ensemble) -> list[str]:
    """The names of an ensemble's statistics, in the order of its values."""
    if ensemble.kind == "gates":
        return [f"steps to d={d:g}" for d in ensemble.spec.gates]
    if ensemble.kind == "start" and ensemble.spec.fractions is not None:
        return [f"species {s} {name}" for s in ("0", "0+1") for name in START_STATISTICS]
    if ensemble.kind == "start":
        return list(START_STATISTICS)
    if ensemble.kind == "lanes":
        return [f"block excess variance rows {lo}-{hi - 1}" for lo, hi in BANDS]
    bands = [f"phi rows {lo}-{hi - 1} at step {t}" for t in ensemble.at for lo, hi in BANDS]
    if ensemble.kind == "mixture":
        return [f"species 0 {b}" for b in bands] + [f"species 0+1 {b}" for b in bands]
    triple = ["triple point tau", "tau at 90% segregated"]
    return bands + (triple if _has_triple_point(ensemble.spec) else [])


def _has_triple_point(spec: ks.RunSpec) -> bool:
    """Whether the run has a triple point: constant f without remixing."""
    return spec.profile == "simple" and spec.remix == 0.0


def _band_values(steps: np.ndarray, phi: np.ndarray, at: tuple[int, ...]) -> list[float]:
    """The mean of each band of ``phi`` (``(records, height)``) at the record steps ``at``."""
    rows = [int(np.flatnonzero(steps == t)[0]) for t in at]
    return [float(phi[r, lo:hi].mean()) for r in rows for lo, hi in BANDS]


def _profile_values(
    ensemble: Ensemble, steps: np.ndarray, phi: np.ndarray, species_phi: np.ndarray | None
) -> list[float]:
    """One replica's statistics from its record steps and φ records (the smallest species),
    and for a mixture the records of the two smaller species together."""
    values = _band_values(steps, phi, ensemble.at)
    if species_phi is not None:
        return values + _band_values(steps, species_phi, ensemble.at)
    spec = ensemble.spec
    if _has_triple_point(spec):
        tau = tau_of_steps(steps, spec.k, spec.height)
        values.append(measured_triple_point(tau, phi, float(phi[0].mean())))
        values.append(first_crossing(tau, compare.segregation_degree(phi), compare.SEGREGATED))
    return values


def start_statistics(lattice: np.ndarray) -> list[float]:
    """Whole-lattice statistics of a 0/1 start (:data:`START_STATISTICS`): the variance over
    neighbouring row pairs of the number of columns where both hold a small particle, the
    same over neighbouring column pairs, the density of 2 × 2 checkerboards (the blocks a
    Curveball trade can flip) and of small pairs side by side in a row.

    Under the uniform law on lattices with equal margins every pair of columns is alike, so
    a row of r small among L columns holds on average exactly ``r (r - 1) / L`` such pairs;
    the other three have no closed form and are compared between samplers.
    """
    sites = np.asarray(lattice, dtype=bool)
    side_by_side = sites[:, 1:] & sites[:, :-1]
    rows = np.count_nonzero(sites[1:] & sites[:-1], axis=1)
    columns = np.count_nonzero(side_by_side, axis=0)
    upper_left, upper_right = sites[1:, :-1], sites[1:, 1:]
    lower_left, lower_right = sites[:-1, :-1], sites[:-1, 1:]
    checkerboards = np.count_nonzero(
        (upper_left & lower_right & ~(upper_right | lower_left))
        | (upper_right & lower_left & ~(upper_left | lower_right))
    )
    return [
        float(rows.var()),
        float(columns.var()),
        float(checkerboards / sites.size),
        float(np.count_nonzero(side_by_side) / sites.size),
    ]


def lane_statistics(lattice: np.ndarray) -> list[float]:
    """The excess variance of the :data:`LANES`-column block sums of each band's per-column
    small counts (:data:`BANDS`): ``Var(block sum) / (LANES Var(column)) - 1``."""
    out = []
    for lo, hi in BANDS:
        counts = np.asarray(lattice[lo:hi], dtype=np.int64).sum(axis=0)
        blocks = counts.reshape(-1, LANES).sum(axis=1)
        out.append(float(blocks.var(ddof=1) / (LANES * counts.var(ddof=1)) - 1.0))
    return out


def _kinsieve_replica(ensemble: Ensemble, seed: int) -> list[float]:
    spec = ensemble.seeded(seed)
    if ensemble.kind == "start" and spec.fractions is not None:
        start = ks.initial_lattice(spec)  # species indices, 0 the smallest
        return start_statistics(start == 0) + start_statistics(start <= 1)
    if ensemble.kind == "start":
        return start_statistics(ks.initial_lattice(spec))
    if ensemble.kind == "lanes":
        return lane_statistics(ks.simulate(spec, keep_lattice=True).lattice)
    run = ks.simulate(spec)
    mixture = None
    if ensemble.kind == "mixture":
        mixture = run.fractions[:, 0] + run.fractions[:, 1]
    return _profile_values(ensemble, run.steps, run.phi, mixture)


def measure(ensemble: Ensemble, seed: int, replicas: int) -> np.ndarray:
    """kinsieve's statistics of ``replicas`` replicas, ``(replicas, n_statistics)``, replica
    r seeded with ``kinsieve.gates.replica_seeds(seed, replicas)[r]``."""
    if ensemble.kind == "gates":
        gates = ks.gate_times(ensemble.spec, seed=seed, replicas=replicas)
        return np.asarray(gates.replica_steps, dtype=np.float64)
    return np.array([_kinsieve_replica(ensemble, s) for s in replica_seeds(seed, replicas)])


def _numpy_gate_steps(spec: ks.GateSpec, seed: int) -> list[float]:
    """Gate steps of one numpy replica from its φ after every step: a large particle is past
    d when its row centre is above d, a small one when below; NaN where never passed."""
    start = _core.initial_lattice(core_spec(spec))
    probabilities = ks.profiles.bond_probabilities(
        spec.profile_argument(), spec.k, spec.height, spec.seed_compat
    )
    steps, phi = numpy_automaton(start, probabilities, spec.steps, seed=seed, record_every=1)
    centres = (np.arange(spec.height) + 0.5) / spec.height
    amount = (1.0 - phi if spec.species == "large" else phi) * spec.columns
    total = amount[0].sum()
    out = []
    for d in spec.gates:
        past_rows = centres > d if spec.species == "large" else centres < d
        reached = np.flatnonzero(amount[:, past_rows].sum(axis=1) >= spec.passed * total)
        out.append(float(steps[reached[0]]) if reached.size else math.nan)
    return out


def _numpy_replica(ensemble: Ensemble, start_seed: int, seed: int) -> list[float]:
    spec = ensemble.spec
    if ensemble.kind == "gates":
        return _numpy_gate_steps(ensemble.seeded(start_seed), seed)
    start = ks.initial_lattice(ensemble.seeded(start_seed))
    probabilities = spec.probabilities()

    def run(small: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return numpy_automaton(
            small, probabilities, spec.steps, seed, spec.record_every, remix=spec.remix
        )

    if ensemble.kind == "mixture":
        # With an all-ones sieve the smallest species alone, and the two smaller together,
        # evolve exactly as small particles among large: a particle swaps down past every
        # larger one with f, whatever their sizes. One numpy stream drives both projections;
        # each is a run of the binary rule.
        steps, phi = run(start == 0)
        _, smaller_two = run(start <= 1)
        return _profile_values(ensemble, steps, phi, smaller_two)
    steps, phi = run(start)
    return _profile_values(ensemble, steps, phi, None)


def measure_numpy(ensemble: Ensemble, seed: int, replicas: int) -> np.ndarray:
    """The numpy automaton's statistics of ``replicas`` replicas, ``(replicas,
    n_statistics)``: replica r starts from the lattice kinsieve draws with seed
    ``replica_seeds(seed, 2 * replicas)[2 r]`` and runs on the numpy stream seeded with the
    next one."""
    seeds = replica_seeds(seed, 2 * replicas)
    return np.array(
        [_numpy_replica(ensemble, seeds[2 * r], seeds[2 * r + 1]) for r in range(replicas)]
    )


@dataclass(frozen=True)
class Summary:
    """Ensemble means of statistics, their standard errors and the replica count."""

    mean: np.ndarray
    se: np.ndarray
    replicas: int

    @classmethod
    def of(cls, values: np.ndarray) -> Summary:
        """The summary of ``(replicas, n_statistics)`` per-replica values."""
        replicas = values.shape[0]
        se = values.std(axis=0, ddof=1) / math.sqrt(replicas)
        return cls(values.mean(axis=0), se, replicas)

    def to_dict(self) -> dict[str, Any]:
        return {"mean": self.mean.tolist(), "se": self.se.tolist(), "replicas": self.replicas}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Summary:
        return cls(np.array(data["mean"]), np.array(data["se"]), int(data["replicas"]))


def z_scores(a: Summary, b: Summary) -> np.ndarray:
    """The pooled two-sample z of each statistic: the difference of the means over its
    standard error, from the variance of one replica pooled over both ensembles (equal under
    the hypothesis tested, that both sample one law).

    Pooling gives the SE ``a.replicas + b.replicas - 2`` degrees of freedom, so the tails of
    the z are close to normal even for the smaller ensemble. A statistic both ensembles hold
    at one value has z 0 where the values agree and infinite where they differ.
    """
    na, nb = a.replicas, b.replicas
    pooled = ((na - 1) * na * a.se**2 + (nb - 1) * nb * b.se**2) / (na + nb - 2)
    se = np.sqrt(pooled * (1.0 / na + 1.0 / nb))
    difference = a.mean - b.mean
    with np.errstate(divide="ignore", invalid="ignore"):
        z = difference / se
    return np.where(se > 0, z, np.where(difference == 0, 0.0, np.inf))


#: Largest |z| a statistic may show, in standard errors. A law that moved shows in many
#: statistics at once (a 2% change of p moves the gate times and triple points by about 2%,
#: tens of SEs), while about 170 statistics are compared: at 4.5 SE a correct stream fails one
#: of them with probability under 3e-3 (the pooled SE has 78 degrees of freedom against the
#: numpy automaton, 302 against the fixture: 80 × 2.3e-5 + 90 × 9.7e-6; with normal tails it
#: would be 170 × 6.8e-6 = 1.2e-3). A χ² over the set would need the statistics independent,
#: and they are not (bands of one run share its columns, gate times of one replica its history).
TOLERANCE = 4.5

#: Replicas the tests run of each ensemble: kinsieve's (fast), the numpy automaton's (slow).
TEST_REPLICAS = 48
NUMPY_REPLICAS = 32


#: Who draws with a seed: the fixture, the tests' kinsieve runs, the tests' numpy runs.
SEED_ROLES = ("fixture", "current", "numpy")


def seed_of(ensemble: Ensemble, role: str) -> int:
    """The seed of one role's replicas of ``ensemble``, from its name (so that adding an
    ensemble changes no other's seeds) and the role (so that no two roles share a seed)."""
    return zlib.crc32(ensemble.name.encode()) * len(SEED_ROLES) + SEED_ROLES.index(role)


def table(ensemble: Ensemble, a: Summary, b: Summary, labels: tuple[str, str]) -> str:
    """The statistics of two measurements of ``ensemble`` side by side with their z."""
    lines = [f"{ensemble.name}: {labels[0]} against {labels[1]}"]
    for name, ma, sa, mb, sb, z in zip(
        statistic_names(ensemble), a.mean, a.se, b.mean, b.se, z_scores(a, b), strict=True
    ):
        lines.append(f"  {name:34} {ma:11.6g} ± {sa:8.2g}   {mb:11.6g} ± {sb:8.2g}   z {z:+6.2f}")
    return "\n".join(lines)


def compare_all() -> None:
    """Print every comparison the tests make, with the run time of each measurement."""
    fixture = load_fixture()
    for ensemble in ENSEMBLES:
        began = time.perf_counter()
        now = Summary.of(measure(ensemble, seed_of(ensemble, "current"), TEST_REPLICAS))
        middle = time.perf_counter()
        print(table(ensemble, now, Summary.from_dict(fixture[ensemble.name]), ("now", "stream 1")))
        if ensemble.kind in NUMPY_KINDS:
            peer = Summary.of(measure_numpy(ensemble, seed_of(ensemble, "numpy"), NUMPY_REPLICAS))
            print(table(ensemble, now, peer, ("now", "numpy")))
        print(f"  (kinsieve {middle - began:.1f} s, numpy {time.perf_counter() - middle:.1f} s)")


def _git_commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True
        )
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return out.stdout.strip()


def stream_fingerprint() -> str:
    """SHA-256 of a short seeded run's records and of a seeded balanced start: it changes
    with the random stream (of the automaton or of the initialiser), not with the law."""
    run = ks.simulate(16, 192, phi0=0.3, profile="bagnold", k=0.7, steps=12, seed=5)
    start = ks.initial_lattice(12, 130, phi0=0.3, seed=5)
    return hashlib.sha256(run.phi.tobytes() + start.tobytes()).hexdigest()


def write_fixture(path: Path, replicas: int) -> None:
    """Measure every ensemble with ``replicas`` replicas and write the fixture to ``path``."""
    ensembles = []
    for ensemble in ENSEMBLES:
        began = time.perf_counter()
        summary = Summary.of(measure(ensemble, seed_of(ensemble, "fixture"), replicas))
        print(f"{ensemble.name}: {time.perf_counter() - began:.1f} s", file=sys.stderr)
        ensembles.append(
            {
                "name": ensemble.name,
                "kind": ensemble.kind,
                "spec": ensemble.spec.to_dict(),
                "at": list(ensemble.at),
                "seed": seed_of(ensemble, "fixture"),
                "statistics": statistic_names(ensemble),
                **summary.to_dict(),
            }
        )
    document = {
        "what": "ensemble means, standard errors and replica counts of the law statistics "
        "of tests/stream_law.py",
        "kinsieve_version": ks.__version__,
        "stream_version": STREAM_VERSION,
        "git_commit": _git_commit(),
        "kernel": _core.available_kernels()[0],
        "stream_fingerprint": stream_fingerprint(),
        "command": COMMAND,
        "ensembles": ensembles,
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")


def load_fixture() -> dict[str, dict[str, Any]]:
    """The fixture's ensembles by name."""
    document = json.loads(FIXTURE.read_text(encoding="utf-8"))
    return {e["name"]: e for e in document["ensembles"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replicas", type=int, default=FIXTURE_REPLICAS)
    parser.add_argument("--out", type=Path, default=FIXTURE)
    parser.add_argument(
        "--compare", action="store_true", help="print the tests' comparisons instead of writing"
    )
    args = parser.parse_args()
    if ks.BUILD_PROFILE != "release":
        raise SystemExit("build the release extension first: the ensembles take minutes in debug")
    if args.compare:
        compare_all()
        return
    if args.out.resolve() == FIXTURE and _fixture_stream() not in (None, stream_fingerprint()):
        raise SystemExit(
            "this build draws another random stream than the fixture's (stream version "
            f"{STREAM_VERSION}); the fixture keeps that stream's law: write elsewhere (--out)"
        )
    write_fixture(args.out, args.replicas)


def _fixture_stream() -> str | None:
    """The stream fingerprint the committed fixture was drawn with (None: no fixture yet)."""
    if not FIXTURE.exists():
        return None
    return json.loads(FIXTURE.read_text(encoding="utf-8")).get("stream_fingerprint")


if __name__ == "__main__":
    main()
