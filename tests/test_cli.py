"""The ``kinsieve`` command end to end: every built-in scene renders in quick mode."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from kinsieve import _io, cli, scenes

SCENE = """
name = "small_run"
title = "A small run"
kind = "evolution"
profiles = ["simple", "bagnold"]
phi0 = [0.4]
height = 20
columns = 128
records = 40
profiles_at = [0.2, 0.6]
"""


def _not_blank(png: Path) -> None:
    from matplotlib.image import imread

    pixels = imread(png)
    assert pixels.ndim == 3
    assert pixels.shape[0] > 200
    assert pixels.shape[1] > 200
    assert float(pixels[..., :3].std()) > 0.05, f"{png.name} looks blank"


def _round_trip(folder: Path, name: str) -> dict:
    sidecar = json.loads((folder / f"{name}.json").read_text(encoding="utf-8"))
    with np.load(folder / f"{name}.npz") as data:
        assert set(data.files) == set(sidecar["arrays"])
        for key, meta in sidecar["arrays"].items():
            assert list(data[key].shape) == meta["shape"]
            assert str(data[key].dtype) == meta["dtype"]
            assert np.all(np.isfinite(data[key]) | np.isnan(data[key]))
    assert sidecar["png"] == f"{name}.png"
    assert sidecar["version"]
    assert isinstance(sidecar["seed"], int)
    if sidecar["scene"]["kind"] != "continuum":
        assert sidecar["run_seeds"]
    return sidecar


@pytest.fixture(scope="module")
def quick_figures(tmp_path_factory):
    out = tmp_path_factory.mktemp("figures")
    status = cli.main(["figures", "--quick", "--out", str(out), "--seed", "5", "--no-progress"])
    return status, out


@pytest.mark.slow
def test_figures_quick_renders_every_scene(quick_figures):
    status, out = quick_figures
    assert status == 0
    report = (out / "report.md").read_text(encoding="utf-8")
    for name, scene in scenes.BUILTIN.items():
        _not_blank(out / f"{name}.png")
        sidecar = _round_trip(out, name)
        assert sidecar["quick"] is True
        assert sidecar["seed"] == 5
        assert scenes.from_dict(sidecar["scene"]) == scene.sized(True)
        assert f"({name}.png)" in report
    assert not list(out.glob(".*.part"))


@pytest.mark.slow
def test_report_states_the_gate_symmetry(quick_figures):
    _, out = quick_figures
    numbers = json.loads((out / "fig4_12.json").read_text(encoding="utf-8"))["numbers"]
    race = numbers["profiles"]
    assert race["simple"]["mirror_images"] is True
    assert race["shear_band"]["mirror_images"] is True
    assert race["bagnold"]["mirror_images"] is False
    assert race["linear"]["mirror_images"] is False
    assert race["bagnold"]["max_difference_in_se_against_flipped_profile"] < 4
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "mirror images" in report
    assert "Where this differs from the thesis" in report


def test_run_a_scene_file(tmp_path, capsys):
    path = tmp_path / "small.toml"
    path.write_text(SCENE, encoding="utf-8")
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--no-progress"]) == 0
    _not_blank(out / "small_run.png")
    sidecar = _round_trip(out, "small_run")
    assert sidecar["scene"]["columns"] == 128
    assert "small_run.png" in (out / "report.md").read_text(encoding="utf-8")
    assert "report.md" in capsys.readouterr().out
    # the same seed gives the same numbers
    again = tmp_path / "again"
    assert cli.main(["run", str(path), "--out", str(again), "--no-progress"]) == 0
    with np.load(out / "small_run.npz") as a, np.load(again / "small_run.npz") as b:
        np.testing.assert_array_equal(a["phi_1"], b["phi_1"])


def test_bad_scene_file_is_a_usage_error(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(SCENE + "colour = 1\n", encoding="utf-8")
    assert cli.main(["run", str(path), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "bad.toml: colour: unknown key of kind 'evolution'; allowed keys:" in err
    assert not list(tmp_path.glob("*.png"))
    assert cli.main(["figures", "--out", str(tmp_path), "--only", "fig9"]) == 2


def test_gates_command(tmp_path, capsys):
    args = [
        "gates",
        "--profile",
        "simple",
        "--gates",
        "0.2,0.5,0.95",
        "--columns",
        "128",
        "--height",
        "40",
        "--seed",
        "3",
        "--out",
        str(tmp_path),
        "--no-progress",
    ]
    assert cli.main(args) == 0
    text = capsys.readouterr().out
    assert "unreachable" in text
    data = json.loads((tmp_path / "gates_simple_automaton.json").read_text(encoding="utf-8"))
    assert [r["species"] for r in data["results"]] == ["large", "small"]
    assert data["results"][0]["tau"][2] is None
    _not_blank(tmp_path / "gates_simple_automaton.png")
    assert cli.main(["gates", "--species", "large", "--k", "2"]) == 2
    with pytest.raises(SystemExit):
        cli.main(["gates", "--gates", "a:b"])


def test_ctrl_c_exits_130_and_leaves_no_partial_file(tmp_path, monkeypatch, capsys):
    target = tmp_path / "figure.png"

    def interrupted(handle):
        handle.write(b"half a file")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _io.write_bytes_with(target, interrupted)
    assert list(tmp_path.iterdir()) == []

    def render(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(scenes, "render", render)
    status = cli.main(["figures", "--out", str(tmp_path), "--only", "fig4_06"])
    assert status == 130
    assert "interrupted" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_an_existing_file_survives_an_interrupted_rewrite(tmp_path):
    target = tmp_path / "report.md"
    _io.save_text("complete\n", target)

    def interrupted(handle):
        handle.write(b"partial")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _io.write_bytes_with(target, interrupted)
    assert target.read_text() == "complete\n"
    assert [p.name for p in tmp_path.iterdir()] == ["report.md"]


def test_subcommands_are_listed():
    parser = cli.parser()
    text = parser.format_help()
    for name in ("figures", "run", "gates"):
        assert name in text
    with pytest.raises(SystemExit) as info:
        cli.main(["--version"])
    assert info.value.code == 0


def test_the_command_runs_as_a_module_too():
    command = [sys.executable, "-m", "kinsieve.cli", "--version"]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    assert done.returncode == 0
    assert done.stdout.startswith("kinsieve ")


def test_written_files_get_ordinary_permissions(tmp_path):
    target = tmp_path / "out.txt"
    _io.save_text("x\n", target)
    mask = os.umask(0o022)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask
