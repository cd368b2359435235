"""The command line under bad input: exit status 2, one line naming the problem, no traceback;
output folders checked before computing; output groups replaced together."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from kinsieve import PROFILE_NAMES, _io, cli, continuum, scenes

TINY = """
name = "tiny"
title = "Tiny"
kind = "continuum"
profiles = ["simple"]
phi0 = [0.4]
records = 20
[continuum]
cells = 16
"""


def _one_line_error(capsys, *needles: str) -> str:
    captured = capsys.readouterr()
    err = captured.err
    assert err.count("\n") == 1, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in err, err
    return err


def _scene_file(tmp_path: Path, text: str, name: str = "scene.toml") -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


@pytest.fixture
def no_rendering(monkeypatch):
    """Fail the test if anything is computed."""

    def render(*args, **kwargs):
        raise AssertionError("computed before the input was checked")

    monkeypatch.setattr(scenes, "render", render)


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        (('kind = "continuum"', 'kind = ["continuum"]'), "kind: must be one of"),
        (('kind = "continuum"', "[kind]\na = 1\n"), "kind: must be one of"),
        (('name = "tiny"', f'name = "{"a" * 300}"'), "name: must be at most 80 characters"),
        (("records = 20", "records = 20\ncolumns = 1e11"), "columns: must be an integer"),
    ],
    ids=["kind_list", "kind_table", "long_name", "float_columns"],
)
def test_bad_scene_file_exits_2_with_one_line(edit, needle, tmp_path, capsys, no_rendering):
    text = TINY.replace(*edit)
    if "columns" in needle:
        text = text.replace('kind = "continuum"', 'kind = "evolution"').split("[continuum]")[0]
    status = cli.main(["run", _scene_file(tmp_path, text), "--out", str(tmp_path / "out")])
    assert status == 2
    _one_line_error(capsys, "kinsieve run: scene.toml: ", needle)


def test_comparison_with_height_2_exits_2(tmp_path, capsys, no_rendering):
    text = scenes.template("comparison").replace("height = 200", "height = 2")
    assert cli.main(["run", _scene_file(tmp_path, text), "--out", str(tmp_path)]) == 2
    _one_line_error(capsys, "height: kind 'comparison' averages row pairs")


def test_tiny_k_exits_2_saying_the_run_is_too_long(tmp_path, capsys, no_rendering):
    text = scenes.template("evolution").replace("k = 0.5", "k = 1e-300")
    assert cli.main(["run", _scene_file(tmp_path, text), "--out", str(tmp_path)]) == 2
    _one_line_error(capsys, "k: k = 1e-300 makes a run of")


@pytest.mark.parametrize("content", [bytes(range(256)), b"name = '\xff\xfe'\n"])
def test_binary_or_non_utf8_scene_file_exits_2(content, tmp_path, capsys, no_rendering):
    path = tmp_path / "data.bin"
    path.write_bytes(content)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    _one_line_error(capsys, "kinsieve run: data.bin: not a scene file")


def test_missing_scene_file_exits_2(tmp_path, capsys):
    assert cli.main(["run", str(tmp_path / "absent.toml"), "--out", str(tmp_path)]) == 2
    _one_line_error(capsys, "absent.toml: No such file or directory")


def test_out_that_is_an_existing_file_exits_2_before_computing(tmp_path, capsys, no_rendering):
    target = tmp_path / "taken"
    target.write_text("keep me", encoding="utf-8")
    assert cli.main(["figures", "--only", "fig4_14", "--out", str(target)]) == 2
    _one_line_error(capsys, f"--out {target}: exists and is not a folder")
    assert target.read_text(encoding="utf-8") == "keep me"


def test_out_under_dev_null_exits_2_before_computing(capsys, no_rendering):
    assert cli.main(["figures", "--only", "fig4_14", "--out", "/dev/null/x"]) == 2
    _one_line_error(capsys, "--out /dev/null/x: a parent of it is not a folder")


@pytest.mark.parametrize("command", ["figures", "run", "gates", "sweep", "bench"])
def test_empty_out_is_refused(command, tmp_path, capsys, monkeypatch, no_rendering):
    # an empty path is the current folder to pathlib; nothing may be written there
    monkeypatch.chdir(tmp_path)
    extra = {"run": ["scene.toml"], "sweep": ["grid.toml"]}.get(command, [])
    assert cli.main([command, *extra, "--out", ""]) == 2
    _one_line_error(capsys, f"kinsieve {command}: --out is empty; give a folder")
    assert list(tmp_path.iterdir()) == []


def test_unwritable_out_exits_2_before_computing(tmp_path, capsys, monkeypatch, no_rendering):
    def refused(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    # the probe file is the first thing written; refuse it as a read-only folder would
    monkeypatch.setattr(_io.tempfile, "mkstemp", refused)
    assert cli.main(["figures", "--only", "fig4_14", "--out", str(tmp_path)]) == 2
    _one_line_error(capsys, f"--out {tmp_path}: cannot write there (Permission denied)")


@pytest.mark.skipif(
    not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root may write anywhere"
)
def test_read_only_out_exits_2_before_computing(tmp_path, capsys, no_rendering):
    folder = tmp_path / "read_only"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        assert cli.main(["figures", "--only", "fig4_14", "--out", str(folder)]) == 2
    finally:
        folder.chmod(0o755)
    _one_line_error(capsys, "cannot write there")


def test_gates_out_is_checked_before_computing(tmp_path, capsys, monkeypatch):
    from kinsieve import gates

    def computed(*args, **kwargs):
        raise AssertionError("computed before --out was checked")

    monkeypatch.setattr(gates, "gate_times", computed)
    target = tmp_path / "file"
    target.write_text("", encoding="utf-8")
    assert cli.main(["gates", "--out", str(target)]) == 2
    _one_line_error(capsys, "exists and is not a folder")


@pytest.mark.parametrize("command", ["figures", "run", "bench"])
def test_negative_seed_exits_2(command, tmp_path, capsys):
    extra = {"run": [_scene_file(tmp_path, TINY)], "bench": ["--quick"]}.get(command, [])
    with pytest.raises(SystemExit) as info:
        cli.main([command, *extra, "--seed", "-1", "--out", str(tmp_path)])
    assert info.value.code == 2
    _one_line_error(capsys, "argument --seed: seed must be at least 0, got -1")


@pytest.mark.parametrize("columns", ["1e20", str(10**20)])
def test_huge_gate_columns_exit_2(columns, capsys):
    try:
        status = cli.main(["gates", "--columns", columns, "--no-progress"])
    except SystemExit as info:  # refused by the parser
        status = info.code
    assert status == 2
    _one_line_error(capsys, "kinsieve gates: ", "columns")


@pytest.mark.parametrize("error", [ValueError, TypeError, MemoryError, OSError, OverflowError])
def test_bad_input_errors_from_the_api_are_one_line(error, tmp_path, capsys, monkeypatch):
    def render(*args, **kwargs):
        raise error("columns must be at least 1\nsecond line")

    monkeypatch.setattr(scenes, "render", render)
    assert cli.main(["run", _scene_file(tmp_path, TINY), "--out", str(tmp_path)]) == 2
    _one_line_error(capsys, "kinsieve run: columns must be at least 1 second line")


def test_a_bug_keeps_its_traceback(tmp_path, monkeypatch):
    def render(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(scenes, "render", render)
    with pytest.raises(ZeroDivisionError):
        cli.main(["run", _scene_file(tmp_path, TINY), "--out", str(tmp_path)])


def test_usage_errors_are_one_line(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["gates", "--profile", "bagnol"])
    assert info.value.code == 2
    _one_line_error(capsys, "argument --profile: invalid choice: 'bagnol'", "--help")


def test_api_parameter_names_become_cli_flags(capsys):
    assert cli.main(["gates", "--k", "0", "--no-progress"]) == 2
    _one_line_error(capsys, "pass --steps explicitly")
    args = ["gates", "--height", "20", "--columns", "64", "--steps", "4", "--seed", "1"]
    assert cli.main([*args, "--species", "large", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "pass a larger --steps" in out
    assert "steps=" not in out


def test_gates_help_documents_every_option_and_its_choices():
    gates = cli.parser()._subparsers._group_actions[0].choices["gates"]  # type: ignore[union-attr]
    text = gates.format_help()
    for action in gates._actions:
        assert action.help, action.dest
    for name in (*PROFILE_NAMES, *continuum.SCHEMES, *continuum.CLOSURES, "large", "small"):
        assert name in text, name


def test_two_scenes_with_one_name_are_an_error(tmp_path, capsys, no_rendering):
    first = _scene_file(tmp_path, TINY, "a.toml")
    second = _scene_file(tmp_path, TINY.replace("Tiny", "Other"), "b.toml")
    out = tmp_path / "out"
    assert cli.main(["run", first, second, "--out", str(out)]) == 2
    _one_line_error(capsys, "2 scenes are named 'tiny'", "a.toml", "b.toml")
    assert cli.main(["figures", "--only", "fig4_14", "fig4_14", "--out", str(out)]) == 2
    _one_line_error(capsys, "2 scenes are named 'fig4_14'")
    assert list(out.iterdir()) == []


def test_interrupt_while_writing_a_group_leaves_the_old_group(tmp_path, monkeypatch):
    scene = scenes.loads(TINY)
    scenes.render(scene, tmp_path, seed=1, progress=False, dpi=40)
    old = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert set(old) == {"tiny.png", "tiny.npz", "tiny.json"}

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    # the PNG is written first; the interrupt comes while writing the numbers
    monkeypatch.setattr(np, "savez_compressed", interrupted)
    changed = scenes.loads(TINY.replace("phi0 = [0.4]", "phi0 = [0.7]"))
    with pytest.raises(KeyboardInterrupt):
        scenes.render(changed, tmp_path, seed=1, progress=False, dpi=40)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == old


def test_group_write_replaces_every_file_or_none(tmp_path):
    first, second = tmp_path / "a.txt", tmp_path / "b.txt"
    _io.write_group({first: lambda h: h.write(b"1"), second: lambda h: h.write(b"1")})

    def failing(handle):
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError, match="No space"):
        _io.write_group({first: lambda h: h.write(b"2"), second: failing})
    assert (first.read_bytes(), second.read_bytes()) == (b"1", b"1")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt"]


def test_figures_in_vector_formats_and_chosen_dpi(tmp_path, capsys):
    scene = _scene_file(tmp_path, TINY)
    out = tmp_path / "out"
    args = ["run", scene, "--out", str(out), "--no-progress", "--format", "png,pdf,svg"]
    assert cli.main([*args, "--dpi", "50"]) == 0
    assert (out / "tiny.pdf").read_bytes().startswith(b"%PDF")
    assert b"<svg" in (out / "tiny.svg").read_bytes()[:2000]
    small = _png_size(out / "tiny.png")
    assert cli.main(["run", scene, "--out", str(out), "--no-progress"]) == 0
    default = _png_size(out / "tiny.png")
    assert _io.DEFAULT_DPI >= 200
    assert default[0] == pytest.approx(small[0] * _io.DEFAULT_DPI / 50, rel=0.02)
    assert "tiny.png" in (out / "report.md").read_text(encoding="utf-8")
    capsys.readouterr()


def _png_size(path: Path) -> tuple[int, int]:
    header = path.read_bytes()[:24]
    assert header[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(header[16:20], "big"), int.from_bytes(header[20:24], "big")


@pytest.mark.parametrize(
    ("flags", "needle"), [(["--format", "png,gif"], "'gif'"), (["--dpi", "0"], "dpi")]
)
def test_bad_format_or_dpi_exits_2(flags, needle, tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["figures", "--out", str(tmp_path), *flags])
    assert info.value.code == 2
    _one_line_error(capsys, needle)


def test_ctrl_c_during_the_renames_of_a_group_is_delivered_after_them(tmp_path, monkeypatch):
    import signal

    first, second = tmp_path / "a.txt", tmp_path / "b.txt"
    _io.write_group({first: lambda h: h.write(b"old"), second: lambda h: h.write(b"old")})
    replace = os.replace
    calls = []

    def replace_then_interrupt(source, target):
        replace(source, target)
        calls.append(target)
        if len(calls) == 1:
            signal.raise_signal(signal.SIGINT)  # Ctrl-C between the two renames

    monkeypatch.setattr(_io.os, "replace", replace_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        _io.write_group({first: lambda h: h.write(b"new"), second: lambda h: h.write(b"new")})
    assert (first.read_bytes(), second.read_bytes()) == (b"new", b"new")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt"]
