"""kinsieve.continuum.Solver: advancing in pieces, through checkpoints and pickles, equals one
straight solve bit for bit; damaged files are refused; gate studies walk one solver."""

import json
import pickle
import re
import signal
import struct
import sys
import zlib

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import continuum, gates

TAU = np.array([0.0, 0.07, 0.4, 0.9, 1.6, 40.0])


def _bits(values):
    return np.asarray(values).view(np.uint64)


@pytest.mark.parametrize("scheme", continuum.SCHEMES)
@pytest.mark.parametrize("closure", continuum.CLOSURES)
def test_save_load_advance_equals_one_solve_bit_for_bit(tmp_path, scheme, closure):
    setup = {"phi0": 0.35, "profile": "bagnold", "cells": 48, "scheme": scheme, "closure": closure}
    straight = continuum.solve(tau=TAU, **setup)
    solver = continuum.Solver(**setup)
    path = tmp_path / "solver.ksv"
    for row, t in enumerate(TAU):
        solver.save(path)
        solver = continuum.Solver.load(path)
        solver.advance_to(t)
        np.testing.assert_array_equal(_bits(solver.phi), _bits(straight.phi[row]), err_msg=f"{t}")
    assert solver.tau == TAU[-1]
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left beside it


def test_a_velocity_and_an_array_start_survive_a_pickle_bit_for_bit():
    start = np.linspace(0.1, 0.9, 40)
    setup = {"velocity": "simple", "cells": 40, "init": start, "closure": "mean_field"}
    straight = continuum.solve(tau=TAU[:4], **setup)
    solver = continuum.Solver(**setup)
    solver.advance_to(TAU[1])  # the same output times as the straight solve
    solver.advance_to(TAU[2])
    copy = pickle.loads(pickle.dumps(solver))
    for name in ("zeta", "edges", "weights", "frequencies"):
        np.testing.assert_array_equal(_bits(getattr(copy, name)), _bits(getattr(straight, name)))
    assert (copy.profile, copy.velocity, copy.init, copy.tau) == (
        "velocity",
        "simple",
        "array",
        TAU[2],
    )
    assert copy.phi0 == straight.phi0
    rest = copy.record(TAU[2:4])
    np.testing.assert_array_equal(_bits(rest.phi), _bits(straight.phi[2:4]))
    # The original is untouched by its copy's advance.
    np.testing.assert_array_equal(_bits(solver.phi), _bits(straight.phi[2]))


def test_solve_is_the_solver_recording_every_output():
    sol = continuum.solve(phi0=0.3, profile="linear", cells=30, tau=TAU)
    recorded = continuum.Solver(phi0=0.3, profile="linear", cells=30).record(TAU)
    np.testing.assert_array_equal(_bits(recorded.phi), _bits(sol.phi))
    assert (recorded.profile, recorded.scheme, recorded.cells) == ("linear", "weno5", 30)


def test_snapshot_and_restore_repeat_what_followed():
    solver = continuum.Solver(phi0=0.5, profile="bagnold", cells=40, closure="automaton")
    solver.advance_to(0.3)
    mark = solver.snapshot()
    solver.advance_to(0.8)
    first = solver.phi
    solver.restore(mark)
    assert solver.tau == 0.3
    solver.record(np.linspace(0.3, 0.7, 9))  # a detour through other output times
    solver.restore(mark)
    solver.advance_to(0.8)
    np.testing.assert_array_equal(_bits(solver.phi), _bits(first))
    with pytest.raises(ValueError, match="cells"):
        continuum.Solver(cells=10).restore(mark)


def test_moving_backwards_or_past_the_budget_is_a_clear_error():
    solver = continuum.Solver(cells=20)
    solver.advance_to(0.5)
    with pytest.raises(ValueError, match="tau"):
        solver.advance_to(0.25)
    with pytest.raises(ValueError, match="before the solver's current"):
        solver.record([0.1, 0.6])
    with pytest.raises(TypeError):
        continuum.Solver(cells=20, height=100)  # finite depth is not a state to continue
    stiff = continuum.Solver(profile="shear_band", cells=400, cfl=1e-12)
    stiff.advance_to(1e-12)
    before = stiff.phi
    with pytest.raises(ValueError, match="budget"):
        stiff.advance_to(1e9)
    # Refused: the solver stays where it was and serves the next request.
    assert stiff.tau == 1e-12
    np.testing.assert_array_equal(_bits(stiff.phi), _bits(before))
    stiff.advance_to(2e-12)


def _checkpoint_bytes(kind: bytes, spec: bytes, state: bytes, version: int = 2) -> bytes:
    """A checkpoint in the container's documented layout (CRC-32 over everything before it)."""
    body = b"KINSIEVE" + struct.pack("<I", version) + struct.pack("<I", len(kind)) + kind
    body += struct.pack("<Q", len(spec)) + spec + struct.pack("<Q", len(state)) + state
    return body + struct.pack("<I", zlib.crc32(body))


def test_truncated_corrupted_and_foreign_files_are_value_errors(tmp_path):
    solver = continuum.Solver(phi0=0.4, cells=16)
    solver.advance_to(0.2)
    path = tmp_path / "good.ksv"
    solver.save(path)
    good = path.read_bytes()
    bad = tmp_path / "bad.ksv"
    for n in (0, 5, 8, 20, len(good) // 2, len(good) - 1):
        bad.write_bytes(good[:n])
        with pytest.raises(ValueError, match="checkpoint"):
            continuum.Solver.load(bad)
    for i in range(0, len(good), 11):
        bad.write_bytes(good[:i] + bytes([good[i] ^ 0x04]) + good[i + 1 :])
        with pytest.raises(ValueError, match="checkpoint"):
            continuum.Solver.load(bad)
    bad.write_bytes(b"\x89PNG\r\n\x1a\n not a checkpoint")
    with pytest.raises(ValueError, match="not a kinsieve checkpoint"):
        continuum.Solver.load(bad)
    bad.write_bytes(_checkpoint_bytes(b"automaton", b"{}", b""))
    with pytest.raises(ValueError, match="automaton state, not a continuum state"):
        continuum.Solver.load(bad)
    bad.write_bytes(_checkpoint_bytes(b"continuum", b"{}", b"", version=3))
    with pytest.raises(ValueError, match="format version 3"):
        continuum.Solver.load(bad)
    with pytest.raises(ValueError, match="checkpoint"):
        pickle.loads(pickle.dumps(solver).replace(b"KINSIEVE", b"KINSIEVX"))


def test_a_spec_that_does_not_fit_the_state_is_refused(tmp_path):
    # A well-formed file whose spec (written by the front end) lacks its grid.
    solver = continuum.Solver(cells=8)
    good = solver._checkpoint()
    spec_length = struct.unpack_from("<Q", good, 8 + 4 + 4 + 9)[0]
    spec_at = 8 + 4 + 4 + 9 + 8
    state = good[spec_at + spec_length + 8 : -4]
    path = tmp_path / "spec.ksv"
    path.write_bytes(_checkpoint_bytes(b"continuum", b'{"phi0": 0.5}', state))
    with pytest.raises(ValueError, match="checkpoint: the spec must hold"):
        continuum.Solver.load(path)
    path.write_bytes(_checkpoint_bytes(b"continuum", b"{not json", state))
    with pytest.raises(ValueError, match="not valid JSON"):
        continuum.Solver.load(path)


def test_ctrl_c_leaves_a_solver_that_continues_exactly():
    setup = {"phi0": 0.5, "profile": "bagnold", "cells": 1500, "scheme": "weno5"}
    target = 1.0
    solver = continuum.Solver(**setup)

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, interrupt)
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.02)
        with pytest.raises(KeyboardInterrupt):
            solver.advance_to(target)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)
    assert 0.0 < solver.tau < target  # stopped between two chunks of steps
    solver.advance_to(target)
    straight = continuum.solve(tau=[target], **setup)
    np.testing.assert_array_equal(_bits(solver.phi), _bits(straight.phi[0]))


def _solver_builds(call):
    """How many continuum solvers ``call()`` builds, counted by the interpreter's profiler."""
    code = continuum.Solver.__init__.__code__
    builds = []
    previous = sys.getprofile()
    sys.setprofile(
        lambda frame, event, arg: (
            builds.append(1) if (event == "call" and frame.f_code is code) else None
        )
    )
    try:
        result = call()
    finally:
        sys.setprofile(previous)
    return result, len(builds)


def test_a_continuum_gate_study_walks_one_solver_per_grid():
    study = {"species": "small", "method": "continuum", "k": 0.5, "height": 100}
    fixed, builds = _solver_builds(
        lambda: ks.gate_times(np.linspace(0.1, 0.9, 5), cells=200, **study)
    )
    assert builds == 1
    assert fixed.stop == "gates_settled"
    converged, builds = _solver_builds(lambda: ks.gate_times([0.3, 0.6], **study))
    # One solver for each grid of the refinement 400, 800, ... up to the finest.
    assert builds == int(np.log2(converged.cells // 400)) + 1
    assert builds >= 3


def _gate_times_rebuilding_every_chunk(gate, *, species, cells, passed=0.9, contaminant=0.1):
    """The gate time as computed before the walk: a fresh solve per chunk and per refinement."""
    state = gates.layer_profile(species, contaminant, cells)
    now, chunk = 0.0, 1.0
    while True:
        taus = np.linspace(now, now + chunk, 201)
        phi = continuum.solve(
            phi0=contaminant, cells=cells, tau=taus - now, scheme="godunov", init=state
        ).phi
        past = gates.fraction_past(phi, np.array([gate]), species)[:, 0]
        hit = np.flatnonzero(past >= passed)
        if hit.size:
            i = int(hit[0])
            fine = np.linspace(taus[i - 1], taus[i], 65)
            fine_phi = continuum.solve(
                phi0=contaminant, cells=cells, tau=fine - fine[0], scheme="godunov", init=phi[i - 1]
            ).phi
            values = gates.fraction_past(fine_phi, np.array([gate]), species)[:, 0]
            return gates.first_crossing(fine, values, passed)
        state, now, chunk = phi[-1], now + chunk, 2.0 * chunk


@pytest.mark.parametrize(("species", "gate"), [("small", 0.3), ("large", 0.75)])
def test_the_walk_gives_the_gate_times_of_rebuilding_every_chunk(species, gate):
    walked = ks.gate_times(gate, species=species, method="continuum", cells=200, scheme="godunov")
    rebuilt = _gate_times_rebuilding_every_chunk(gate, species=species, cells=200)
    # Only the rounding of τ differs (absolute against chunk-relative times).
    assert walked.tau[0] == pytest.approx(rebuilt, rel=1e-11)


def test_restore_refuses_a_snapshot_of_another_solver():
    mark_of = continuum.Solver(phi0=0.2, profile="bagnold", cells=40)
    mark_of.advance_to(0.1)
    mark = mark_of.snapshot()
    with pytest.raises(ValueError, match="another start"):
        continuum.Solver(phi0=0.5, profile="bagnold", cells=40).restore(mark)
    with pytest.raises(ValueError, match="other inputs"):
        continuum.Solver(phi0=0.2, profile="linear", cells=40).restore(mark)
    with pytest.raises(ValueError, match="other inputs"):
        continuum.Solver(phi0=0.2, profile="bagnold", k=0.25, cells=40).restore(mark)
    copy = pickle.loads(pickle.dumps(mark_of))
    copy.advance_to(0.5)
    copy.restore(mark)  # a copy of the solver takes its states
    assert copy.tau == 0.1


def _spec_and_state(checkpoint: bytes) -> tuple[dict, bytes]:
    """The spec JSON and the state bytes of a continuum checkpoint (container layout)."""
    spec_at = 8 + 4 + 4 + len(b"continuum")
    (spec_length,) = struct.unpack_from("<Q", checkpoint, spec_at)
    spec = json.loads(checkpoint[spec_at + 8 : spec_at + 8 + spec_length])
    return spec, checkpoint[spec_at + 8 + spec_length + 8 : -4]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda s: s.update(phi0=float("nan")), "not a fraction"),
        (lambda s: s.update(phi0=7.5), "not a fraction"),
        (lambda s: s.update(phi0=0.3), "not the solver's mean fraction"),
        (lambda s: s.update(zeta=[[0.5]]), "exactly the keys"),
        (lambda s: s.update(phi0=True), "wrong type"),
    ],
)
@pytest.mark.parametrize("init", ["balanced", "layered"])
def test_a_tampered_continuum_spec_is_refused(tmp_path, edit, message, init):
    solver = continuum.Solver(phi0=0.4, profile="bagnold", cells=16, init=init)
    solver.advance_to(0.2)
    spec, state = _spec_and_state(solver._checkpoint())
    path = tmp_path / "tampered.ksv"
    path.write_bytes(_checkpoint_bytes(b"continuum", json.dumps(spec).encode(), state))
    assert continuum.Solver.load(path).tau == 0.2  # the mirror writes a good file
    edit(spec)
    path.write_bytes(_checkpoint_bytes(b"continuum", json.dumps(spec).encode(), state))
    with pytest.raises(ValueError, match=f"checkpoint: .*{re.escape(message)}"):
        continuum.Solver.load(path)


def test_a_deeply_nested_continuum_spec_is_a_value_error(tmp_path):
    solver = continuum.Solver(cells=8)
    _, state = _spec_and_state(solver._checkpoint())
    path = tmp_path / "nested.ksv"
    path.write_bytes(_checkpoint_bytes(b"continuum", b"[" * 100_000, state))
    with pytest.raises(ValueError, match="not valid JSON"):
        continuum.Solver.load(path)


def test_continuum_checkpoints_keep_the_grid_binary_and_refuse_version_1(tmp_path):
    solver = continuum.Solver(phi0=0.4, velocity="bagnold", cells=2000)
    data = solver._checkpoint()
    spec, _ = _spec_and_state(data)
    assert set(spec) == {"phi0", "profile", "velocity", "init", "solve_spec"}
    # three grid arrays and φ, f as raw float64: the file is about 5 × 8 bytes per cell
    assert len(data) < 5 * 8 * 2000 + 1000
    loaded = continuum.Solver.load(solver.save(tmp_path / "grid.ksv"))
    for name in ("zeta", "edges", "weights", "frequencies", "phi"):
        np.testing.assert_array_equal(_bits(getattr(loaded, name)), _bits(getattr(solver, name)))
    old = tmp_path / "old.ksv"
    old.write_bytes(_checkpoint_bytes(b"continuum", b"{}", b"", version=1))
    with pytest.raises(ValueError, match="format version 1; this kinsieve reads version 2"):
        continuum.Solver.load(old)


def test_a_checkpoint_without_its_solve_spec_is_refused_naming_the_version(tmp_path):
    solver = continuum.Solver(phi0=0.4, profile="bagnold", cells=16)
    spec, state = _spec_and_state(solver._checkpoint())
    assert continuum.SolveSpec.from_dict(spec["solve_spec"]) == solver.spec
    del spec["solve_spec"]  # what a kinsieve before 1.0 wrote
    path = tmp_path / "old.ksv"
    path.write_bytes(_checkpoint_bytes(b"continuum", json.dumps(spec).encode(), state))
    with pytest.raises(ValueError, match=r"checkpoint: written by a kinsieve before 1\.0"):
        continuum.Solver.load(path)


def test_a_checkpoint_whose_solve_spec_names_another_solver_is_refused(tmp_path):
    solver = continuum.Solver(phi0=0.4, profile="bagnold", cells=16)
    spec, state = _spec_and_state(solver._checkpoint())
    path = tmp_path / "other.ksv"
    for change in ({"cells": 17}, {"scheme": "godunov"}, {"k": 0.25}, {"cells": "16"}):
        edited = {**spec, "solve_spec": {**spec["solve_spec"], **change}}
        path.write_bytes(_checkpoint_bytes(b"continuum", json.dumps(edited).encode(), state))
        with pytest.raises(ValueError, match="checkpoint: the spec's solve_spec"):
            continuum.Solver.load(path)
