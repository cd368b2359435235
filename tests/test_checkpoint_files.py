"""Checkpoint files: what a save may replace, what its messages say, what it costs in memory,
and that loading one too large for memory is a MemoryError, never an abort or a "corrupt".

The memory cases run in a child process: the peak resident size is reset (``clear_refs``)
once the object is built, so that the peak the save adds is measured alone; the loads run
under an address-space limit (``RLIMIT_AS``) just above what the child uses.
"""

import os
import pickle
import stat
import subprocess
import sys
import textwrap

import pytest

import kinsieve as ks
from kinsieve import continuum

linux_only = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="reads and limits memory through /proc"
)


def _small_automaton():
    automaton = ks.Automaton(height=10, columns=64, seed=1)
    automaton.advance(3)
    return automaton


SAVERS = {
    "automaton": _small_automaton,
    "continuum": lambda: continuum.Solver(cells=20),
}


@pytest.fixture(params=sorted(SAVERS))
def saveable(request):
    return SAVERS[request.param]()


def test_save_refuses_to_replace_a_symlink(tmp_path, saveable):
    target = tmp_path / "target.ksv"
    target.write_bytes(b"the file the link points to")
    link = tmp_path / "link.ksv"
    link.symlink_to(target)
    with pytest.raises(OSError, match="is a symbolic link; save to the file it points to"):
        saveable.save(link)
    assert link.is_symlink()
    assert target.read_bytes() == b"the file the link points to"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.ksv", "target.ksv"]


def test_save_refuses_to_replace_a_fifo(tmp_path, saveable):
    fifo = tmp_path / "pipe.ksv"
    os.mkfifo(fifo)
    with pytest.raises(OSError, match=r"is a FIFO \(named pipe\)"):
        saveable.save(fifo)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert [p.name for p in tmp_path.iterdir()] == ["pipe.ksv"]  # no temporary file left


def test_save_refuses_to_replace_a_folder(tmp_path, saveable):
    folder = tmp_path / "folder.ksv"
    folder.mkdir()
    with pytest.raises(OSError, match="is a folder"):
        saveable.save(folder)
    assert folder.is_dir()


def test_save_replaces_a_regular_file(tmp_path, saveable):
    path = tmp_path / "old.ksv"
    path.write_bytes(b"an older checkpoint")
    saveable.save(path)
    assert path.read_bytes().startswith(b"KINSIEVE")


def test_save_to_an_empty_path_says_the_path_is_empty(saveable):
    with pytest.raises(ValueError, match="the path is empty"):
        saveable.save("")


def test_save_under_a_file_says_the_parent_is_a_file(tmp_path, saveable):
    (tmp_path / "notes.txt").write_text("a file, not a folder")
    with pytest.raises(OSError, match=r"notes.txt is a file, not a folder"):
        saveable.save(tmp_path / "notes.txt" / "deeper" / "run.ksv")


def test_pickles_of_checkpointed_objects_still_round_trip():
    automaton = _small_automaton()
    copy = pickle.loads(pickle.dumps(automaton))
    assert (copy.step, copy.spec) == (automaton.step, automaton.spec)
    solver = continuum.Solver(cells=20)
    solver.advance_to(0.1)
    assert pickle.loads(pickle.dumps(solver)).tau == 0.1


PEAK_CHILD = textwrap.dedent(
    """
    import pickle, sys, time
    import kinsieve as ks
    from kinsieve import continuum

    def status(field):
        with open("/proc/self/status") as lines:
            line = next(l for l in lines if l.startswith(field))
        return int(line.split()[1]) * 1024

    kind, size, how, path = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
    if kind == "automaton":
        thing = ks.Automaton(height=1000, columns=size, init="layered", seed=1)
        state = 1000 * size // 8
    else:
        thing = continuum.Solver(cells=size)
        state = 5 * 8 * size  # f, φ and the grid's centres, edges and weights
    with open("/proc/self/clear_refs", "w") as clear:
        clear.write("5")  # reset the peak resident size to the present one
    before = status("VmRSS:")
    began = time.perf_counter()
    if how == "save":
        thing.save(path)
    elif how == "dumps":
        data = pickle.dumps(thing)
    else:
        with open(path, "wb") as handle:
            pickle.dump(thing, handle)
    elapsed = time.perf_counter() - began
    print((status("VmHWM:") - before) / state, elapsed)
    """
)


def peak_over_state(kind: str, size: int, how: str, path) -> tuple[float, float]:
    """The peak memory a save (``how``) adds, as a multiple of the state's size, and its time."""
    child = subprocess.run(
        [sys.executable, "-c", PEAK_CHILD, kind, str(size), how, str(path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert child.returncode == 0, child.stderr[-800:]
    ratio, elapsed = child.stdout.split()
    return float(ratio), float(elapsed)


@linux_only
@pytest.mark.parametrize(
    ("kind", "size", "how", "bound"),
    [
        # 1000 × 1,048,576 sites: a 131 MB lattice
        ("automaton", 1 << 20, "save", 1.3),
        ("automaton", 1 << 20, "dump", 1.3),
        ("automaton", 1 << 20, "dumps", 2.3),
        # 2,000,000 cells: 80 MB of arrays
        ("continuum", 2_000_000, "save", 1.3),
    ],
)
def test_a_save_peaks_within_twice_the_state(tmp_path, kind, size, how, bound):
    ratio, _ = peak_over_state(kind, size, how, tmp_path / "big.ksv")
    # the checkpoint's bytes are about the state's size; nothing else of that size is made
    # (pickle.dumps adds its own copy of them)
    assert ratio <= bound, f"the save added {ratio:.2f} × the state"


LOAD_CHILD = textwrap.dedent(
    """
    import resource, sys
    import kinsieve as ks
    from kinsieve import continuum

    def vm_size():
        with open("/proc/self/status") as status:
            line = next(l for l in status if l.startswith("VmSize:"))
        return int(line.split()[1]) * 1024

    kind, path, headroom = sys.argv[1], sys.argv[2], int(sys.argv[3])
    with open(path, "rb") as handle:
        data = handle.read()
    limit = vm_size() + headroom
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    loader = ks.Automaton.from_bytes if kind == "automaton" else continuum.Solver.load
    try:
        loader(data if kind == "automaton" else path)
    except MemoryError as err:
        print("MemoryError:", err)
    except ValueError as err:
        print("ValueError:", err)
    else:
        print("loaded")
    """
)


@linux_only
@pytest.mark.parametrize(
    ("kind", "build", "headroom"),
    [
        # a 64 MB lattice, its bytes in memory already: no room for the lattice beside them
        ("automaton", lambda: ks.Automaton(height=1000, columns=1 << 19, init="layered"), 32),
        # 1.6 million cells, 64 MB of arrays: room to read the file, not for the solver
        ("continuum", lambda: continuum.Solver(cells=1_600_000), 100),
    ],
)
def test_loading_a_checkpoint_too_large_for_memory_is_a_memory_error(
    tmp_path, kind, build, headroom
):
    path = build().save(tmp_path / "large.ksv")
    child = subprocess.run(
        [sys.executable, "-c", LOAD_CHILD, kind, str(path), str(headroom << 20)],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "RUST_BACKTRACE": "0"},
    )
    assert child.returncode == 0, f"the load aborted ({child.returncode}): {child.stderr[-500:]}"
    out = child.stdout.strip()
    assert out.startswith("MemoryError: loading the checkpoint would need"), out
    assert out.endswith("reduce the memory in use, or load it where more is free"), out
