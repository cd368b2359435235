"""Errors a program can catch by kind: a bad parameter is a ParameterError naming it, from the
Python checks and from the core alike; an unreadable checkpoint is a CheckpointError, from the
core's container and state checks and from the Python checks of its spec alike. Both are
ValueErrors with the messages a plain ValueError carried."""

import json
import pickle
import struct
import zlib

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import _core, continuum, errors
from kinsieve.continuum.solver import _solver_from_checkpoint
from kinsieve.sweeps import gridfile


def _automaton():
    automaton = ks.Automaton(height=10, columns=64, seed=1)
    automaton.advance(3)
    return automaton


#: Per kind: a saveable object, and its loads from bytes and from a path.
LOADERS = {
    "automaton": (_automaton, ks.Automaton.from_bytes, ks.Automaton.load),
    "continuum": (
        lambda: continuum.Solver(cells=20),
        _solver_from_checkpoint,
        continuum.Solver.load,
    ),
}


@pytest.fixture(params=sorted(LOADERS))
def checkpoint(request, tmp_path):
    """``(good bytes, load from bytes, load from a path)`` of one kind of checkpoint."""
    make, from_bytes, load = LOADERS[request.param]
    path = make().save(tmp_path / "good.ksv")
    return path.read_bytes(), from_bytes, load


def _parts(data: bytes) -> tuple[bytes, bytes, bytes]:
    """The kind, spec and state of a checkpoint, read in the container's documented layout."""
    at = 12
    (kind_len,) = struct.unpack_from("<I", data, at)
    kind = data[at + 4 : at + 4 + kind_len]
    at += 4 + kind_len
    (spec_len,) = struct.unpack_from("<Q", data, at)
    spec = data[at + 8 : at + 8 + spec_len]
    at += 8 + spec_len
    (state_len,) = struct.unpack_from("<Q", data, at)
    return kind, spec, data[at + 8 : at + 8 + state_len]


def _checkpoint(kind: bytes, spec: bytes, state: bytes, version: int = 2) -> bytes:
    """A checkpoint in the container's documented layout (CRC-32 over everything before it)."""
    body = b"KINSIEVE" + struct.pack("<I", version) + struct.pack("<I", len(kind)) + kind
    body += struct.pack("<Q", len(spec)) + spec + struct.pack("<Q", len(state)) + state
    return body + struct.pack("<I", zlib.crc32(body))


# --- where the classes live -----------------------------------------------------------------


def test_one_class_of_each_kind_is_exported_from_every_home():
    for name in ("CheckpointError", "ParameterError"):
        assert getattr(ks, name) is getattr(errors, name) is getattr(_core, name)
        assert issubclass(getattr(ks, name), ValueError)
        assert name in ks.__all__
        assert name in errors.__all__
    assert ks.CheckpointError.__module__ == "kinsieve.errors"
    assert not issubclass(ks.CheckpointError, ks.ParameterError)
    assert not issubclass(ks.ParameterError, ks.CheckpointError)


def test_a_damaged_sweep_store_is_not_a_checkpoint_error():
    # a store is a folder of results, not a checkpoint; what to do about it differs
    assert issubclass(ks.DamagedStoreError, ValueError)
    assert not issubclass(ks.DamagedStoreError, ks.CheckpointError)


def test_the_helper_names_the_parameter_on_the_instance():
    err = errors.parameter_error("k", "k must be > 0, got -1.0")
    assert isinstance(err, ks.ParameterError)
    assert (err.parameter, str(err)) == ("k", "k must be > 0, got -1.0")


# --- bad parameters -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "parameter", "message"),
    [
        (lambda: ks.continuum.Solver(phi0=1.5), "phi0", "phi0 must lie in [0, 1], got 1.5"),
        (lambda: continuum.Solver(cells=0), "cells", "cells must be at least 1, got 0"),
        (lambda: continuum.Solver(k=-1), "k", "k must be > 0, got -1.0"),
        (
            lambda: ks.Automaton(height=10, columns=64, seed=1, init="nope"),
            "init",
            "init must be one of 'balanced', 'layered'; got 'nope'",
        ),
    ],
)
def test_a_bad_parameter_from_the_python_checks_names_it(call, parameter, message):
    with pytest.raises(ks.ParameterError) as caught:
        call()
    assert caught.value.parameter == parameter
    assert str(caught.value) == message


@pytest.mark.parametrize(
    ("call", "parameter", "message"),
    [
        (
            lambda: ks.Automaton(height=1, columns=64, seed=1),
            "height",
            "height: need at least 2 rows, got 1",
        ),
        (
            lambda: _core.check_sites(np.array([[0, 2]], dtype=np.uint8)),
            "init",
            "init: site (row 0, column 1) holds 2; sites must be 0 (large) or 1 (small)",
        ),
        # an automaton run's shares are checked once, by its core spec
        (
            lambda: ks.simulate(10, 64, phi0=1.5, seed=1),
            "phi0",
            "phi0: must be a number in [0, 1], got 1.5",
        ),
        (
            lambda: ks.simulate(10, 64, fractions=[0.5, 0.6], seed=1),
            "fractions",
            "fractions: must sum to 1 (to 1e-12), got sum 1.10000000000000009",
        ),
        # the continuum's shares follow the same rule, from the same owner
        (
            lambda: ks.continuum.solve(fractions=[0.5, 0.6], cells=10),
            "fractions",
            "fractions: must sum to 1 (to 1e-12), got sum 1.10000000000000009",
        ),
    ],
)
def test_a_bad_parameter_from_the_core_names_it(call, parameter, message):
    with pytest.raises(ks.ParameterError) as caught:
        call()
    assert caught.value.parameter == parameter
    assert str(caught.value) == message


def test_a_parameter_error_is_still_caught_as_a_value_error():
    with pytest.raises(ValueError, match=r"phi0: must be a number in \[0, 1\]"):
        ks.simulate(10, 64, phi0=-0.5, seed=1)


# --- unreadable checkpoints -----------------------------------------------------------------


def test_a_truncated_checkpoint_is_a_checkpoint_error(checkpoint, tmp_path):
    data, from_bytes, load = checkpoint
    for n in (0, 5, 10, len(data) // 2, len(data) - 1):
        with pytest.raises(ks.CheckpointError, match=r"^checkpoint: "):
            from_bytes(data[:n])
    path = tmp_path / "cut.ksv"
    path.write_bytes(data[:10])
    with pytest.raises(ks.CheckpointError) as caught:
        load(path)
    assert str(caught.value) == "checkpoint: the file is truncated"


def test_a_bit_flipped_checkpoint_is_a_checkpoint_error(checkpoint, tmp_path):
    data, from_bytes, load = checkpoint
    for i in range(0, len(data), 13):
        flipped = data[:i] + bytes([data[i] ^ 0x10]) + data[i + 1 :]
        with pytest.raises(ks.CheckpointError, match=r"^checkpoint: "):
            from_bytes(flipped)
    path = tmp_path / "flipped.ksv"
    middle = len(data) // 2
    path.write_bytes(data[:middle] + bytes([data[middle] ^ 4]) + data[middle + 1 :])
    with pytest.raises(ks.CheckpointError, match="the checksum does not match"):
        load(path)


def test_a_checkpoint_of_another_version_or_kind_is_a_checkpoint_error(checkpoint, tmp_path):
    data, from_bytes, load = checkpoint
    kind, spec, state = _parts(data)
    path = tmp_path / "other.ksv"
    path.write_bytes(_checkpoint(kind, spec, state, version=3))
    with pytest.raises(ks.CheckpointError) as caught:
        load(path)
    assert str(caught.value) == (
        "checkpoint: the file has format version 3; this kinsieve reads version 2 only "
        "(load it with the kinsieve that wrote it)"
    )
    other = b"continuum" if kind == b"automaton" else b"automaton"
    with pytest.raises(ks.CheckpointError, match=f"holds a {other.decode()} state, not a"):
        from_bytes(_checkpoint(other, spec, state))
    with pytest.raises(ks.CheckpointError, match="not a kinsieve checkpoint"):
        from_bytes(b"\x89PNG\r\n\x1a\n not a checkpoint")


def test_a_checkpoint_whose_spec_is_refused_by_python_is_a_checkpoint_error(checkpoint):
    data, from_bytes, _ = checkpoint
    kind, _, state = _parts(data)
    with pytest.raises(ks.CheckpointError, match=r"^checkpoint: .*spec"):
        from_bytes(_checkpoint(kind, b"{}", state))


def test_a_start_the_state_cannot_have_come_from_is_a_checkpoint_error():
    # refused by the core's start check: at step 0 the streams must be the seed's
    fresh = ks.Automaton(height=10, columns=64, seed=1)
    kind, spec, state = _parts(fresh.to_bytes())
    other_seed = json.dumps({**json.loads(spec), "seed": 2}).encode()
    with pytest.raises(ks.CheckpointError, match=r"^checkpoint: "):
        ks.Automaton.from_bytes(_checkpoint(kind, other_seed, state))


def test_a_checkpoint_error_is_still_caught_as_a_value_error():
    with pytest.raises(ValueError, match="not a kinsieve checkpoint"):
        ks.Automaton.from_bytes(b"not a checkpoint")


# --- pickling -------------------------------------------------------------------------------


def test_errors_round_trip_through_pickle():
    with pytest.raises(ks.ParameterError) as caught:
        ks.Automaton(height=1, columns=64, seed=1)
    again = pickle.loads(pickle.dumps(caught.value))
    assert type(again) is ks.ParameterError
    assert (again.parameter, str(again)) == ("height", "height: need at least 2 rows, got 1")
    with pytest.raises(ks.CheckpointError) as caught_file:
        ks.Automaton.from_bytes(b"KINSIEVE")
    again_file = pickle.loads(pickle.dumps(caught_file.value))
    assert type(again_file) is ks.CheckpointError
    assert str(again_file) == str(caught_file.value)


def test_a_grid_file_keeps_the_parameter_its_base_names():
    text = "[base]\nheight = 10\ncolumns = 64\nphi0 = 1.5\n[grid]\nk = [0.5]\n"
    with pytest.raises(ks.ParameterError) as caught:
        gridfile.loads(text, source="grid.toml")
    assert caught.value.parameter == "phi0"
    assert str(caught.value) == "grid.toml: [base] phi0: must be a number in [0, 1], got 1.5"
