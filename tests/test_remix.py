"""Diffusive remixing in binary runs (``remix=q``): the exact stationary state, conservation,
checkpoints, and the checks of q."""

import dataclasses
import json
import pickle

import numpy as np
import pytest

import kinsieve as ks
from kinsieve import exact, scenes
from kinsieve.scenes._context import RunContext

#: Columns per independent block: 128 contiguous columns are exactly one column word of each
#: parity class, so every block has random streams of its own.
BLOCK_COLUMNS = 128


def _block_averages(phi_blocks):
    """Mean and standard error over independent blocks (axis 0) of per-block row averages."""
    blocks = phi_blocks.shape[0]
    return phi_blocks.mean(axis=0), phi_blocks.std(axis=0, ddof=1) / np.sqrt(blocks)


def _late_row_fractions(height, profile, q, *, phi0, blocks, burn_in, average_over):
    """Row fractions of a balanced-start remixing run averaged over the records in
    ``(burn_in, burn_in + average_over]`` τ, per block of columns: ``(blocks, height)``."""
    k = 0.5
    t_c = 2 * height / k
    columns = blocks * BLOCK_COLUMNS
    record_every = int(t_c / 8)
    steps = int((burn_in + average_over) * t_c) // record_every * record_every
    automaton = ks.Automaton(
        height=height, columns=columns, phi0=phi0, profile=profile, k=k, remix=q, seed=11
    )
    automaton.advance(int(burn_in * t_c) // record_every * record_every, record_every=record_every)
    sums = np.zeros((blocks, height))
    records = 0
    while automaton.step < steps:
        automaton.advance(record_every, record_every=record_every)
        sites = automaton.lattice.reshape(height, blocks, BLOCK_COLUMNS)
        sums += sites.mean(axis=2).T
        records += 1
    return sums / records, columns


@pytest.mark.parametrize("height", [40, 200])
@pytest.mark.parametrize("profile", ["simple", "bagnold"])
def test_long_time_row_fractions_are_the_exact_canonical_profile(height, profile):
    """Each bond's update satisfies detailed balance, so the long-time row fractions are the
    canonical profile of :func:`kinsieve.exact.remix_stationary`.

    Relaxation (measured with 4096 columns, τ = k t / 2N): from the balanced start the L1
    distance of the row fractions from the canonical profile reaches its noise floor by
    τ = 0.7 (simple) and τ = 1.6 (Bagnold, slowest where f is small), at N = 40 and 200
    alike, falling by e every 0.08 and 0.23 τ at N = 40 (0.03 and 0.14 τ at N = 200) on the
    way. The burn-in of 4 τ is therefore more than 10 e-folding times past the floor, and the
    8 τ averaged after it span more than 35.

    Error: 32 blocks of 128 columns are independent replicas (each block has column words,
    hence random streams, of its own); a row's standard error is the spread of the block
    averages over √32. Every row whose blocks differ must lie within 4 SE of the exact
    fraction; a row every block saw pure (SE 0) must have an exact fraction within 4 / columns
    of that pure value (fewer than 4 expected exceptions among the columns). The rms of the
    deviations in SE must lie in [0.5, 1.5] (measured 1.03 to 1.06), so that the SE is not
    overestimated, which would make the 4 SE bound toothless.
    """
    q, phi0 = 0.2, 0.4
    blocks = 32
    per_block, columns = _late_row_fractions(
        height, profile, q, phi0=phi0, blocks=blocks, burn_in=4.0, average_over=8.0
    )
    mean, se = _block_averages(per_block)
    expected = exact.remix_stationary(height, columns, phi0=phi0, profile=profile, k=0.5, remix=q)
    spread = se > 0
    deviation = np.abs(mean - expected)
    z = deviation[spread] / se[spread]
    assert spread.sum() >= 4, "no row near the interface fluctuates"
    assert z.max() < 4.0, (
        f"max deviation {z.max():.2f} SE at row {np.flatnonzero(spread)[z.argmax()]}"
    )
    assert np.all(deviation[~spread] * columns < 4.0)
    assert 0.5 < np.sqrt(np.mean(z**2)) < 1.5


def test_remixing_conserves_every_column_and_never_sorts():
    spec = ks.RunSpec(30, 500, phi0=0.35, profile="bagnold", k=0.6, remix=0.1, seed=4)
    start = ks.initial_lattice(30, 500, phi0=0.35, seed=4)
    run = ks.simulate(dataclasses.replace(spec, steps=3000), keep_lattice=True)
    assert run.remix == 0.1
    np.testing.assert_array_equal(run.lattice.sum(axis=0), start.sum(axis=0))
    assert not run.stopped_early
    assert not np.array_equal(run.lattice, start)


def test_zero_remix_is_the_thesis_rule():
    plain = ks.simulate(20, 200, profile="linear", k=0.8, seed=2, keep_lattice=True)
    zero = ks.simulate(20, 200, profile="linear", k=0.8, seed=2, remix=0.0, keep_lattice=True)
    assert zero == plain
    assert zero.remix == 0.0
    remixed = ks.simulate(20, 200, profile="linear", k=0.8, seed=2, remix=0.05)
    assert not np.array_equal(remixed.phi, plain.phi)


def test_remixing_checkpoints_resume_bit_for_bit(tmp_path):
    spec = ks.RunSpec(24, 700, phi0=0.5, profile="simple", k=0.5, remix=0.25, seed=8)
    assert ks.RunSpec.from_dict(json.loads(json.dumps(spec.to_dict()))) == spec
    straight = ks.Automaton(spec)
    whole = straight.advance(400, record_every=10)
    first = ks.Automaton(spec)
    head = first.advance(150, record_every=10)
    first.save(tmp_path / "remix.ksc")
    loaded = ks.Automaton.load(tmp_path / "remix.ksc")
    assert loaded.spec.remix == 0.25
    tail = loaded.advance(250, record_every=10)
    np.testing.assert_array_equal(np.concatenate([head.phi, tail.phi]), whole.phi)
    np.testing.assert_array_equal(loaded.lattice, straight.lattice)
    pickled = pickle.loads(pickle.dumps(first))
    pickled.advance(250, record_every=10)
    np.testing.assert_array_equal(pickled.lattice, straight.lattice)


def test_a_checkpoint_whose_spec_has_another_remix_is_refused():
    spec = ks.RunSpec(12, 100, remix=0.2, seed=1)
    automaton = ks.Automaton(spec)
    other = json.dumps(dataclasses.replace(spec, remix=0.1).to_dict())
    with pytest.raises(ValueError, match=r"remix=0\.1.*remix=0\.2"):
        ks.Automaton.from_bytes(automaton._core.to_bytes(other))


@pytest.mark.parametrize(
    ("remix", "error", "words"),
    [
        (-0.1, ValueError, "remix"),
        (1.5, ValueError, "remix"),
        (float("nan"), ValueError, "remix"),
        ("0.1", TypeError, "remix"),
        (True, TypeError, "remix"),
        (0.6, ValueError, r"remix: at bond \d+ .* > 1; lower remix.*profile"),
    ],
)
def test_bad_remix_is_refused_by_name(remix, error, words):
    with pytest.raises(error, match=words):
        ks.RunSpec(20, 10, profile="bagnold", k=0.5, remix=remix)
    with pytest.raises(error, match=words):
        ks.simulate(20, 10, profile="bagnold", k=0.5, remix=remix, steps=5)
    with pytest.raises(error, match=words):
        ks.Automaton(height=20, columns=10, profile="bagnold", k=0.5, remix=remix)


def test_gates_are_refused_with_remixing():
    """A gate counts every swap across its bond as a crossing; with q > 0 particles swap back."""
    automaton = ks.Automaton(height=20, columns=64, remix=0.1, seed=3)
    with pytest.raises(ValueError, match=r"gates: .*remix"):
        automaton.watch_gates([0.5])
    with pytest.raises(ValueError, match=r"gates: .*remix"):
        automaton.advance(10, gates=[0.5])


def test_binary_fractions_are_phi_and_its_complement():
    run = ks.simulate(16, 100, profile="simple", k=0.6, remix=0.1, seed=5, steps=50)
    assert run.fractions.shape == (run.phi.shape[0], 2, 16)
    np.testing.assert_array_equal(run.fractions[:, 0], run.phi)
    np.testing.assert_allclose(run.fractions.sum(axis=1), 1.0, rtol=0, atol=1e-15)
    assert not run.fractions.flags.writeable


SCENE = """
name = "remixing_tiny"
title = "Remixing"
kind = "evolution"
profiles = ["simple", "bagnold"]
phi0 = [0.4]
height = 20
columns = 64
k = 0.5
"""


def test_scenes_that_run_the_automaton_take_remix():
    scene = scenes.loads(SCENE + "remix = 0.2\n")
    assert scene.remix == 0.2
    assert scenes.loads(scenes.dumps(scene)) == scene
    run = RunContext(scene, 1, False).simulate("panel0", "simple", 0.4, 0.5)
    assert run.remix == 0.2
    assert scenes.loads(SCENE).remix == 0.0


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        ("remix = 0.6\n", r"remix: at bond \d+ .* > 1.*profile 'simple', height 20"),
        ("remix = -0.1\n", "remix: must lie in"),
        ('remix = "a"\n', "remix: must be a real number"),
    ],
)
def test_a_scene_with_bad_remix_names_it(extra, words):
    with pytest.raises(scenes.SceneError, match=words):
        scenes.loads(SCENE + extra)


@pytest.mark.parametrize("kind", ["gates"])
def test_kinds_that_cannot_remix_refuse_it(kind):
    """Gates count swaps as one-way crossings (a comparison remixes with the mean-field
    continuum: tests/test_mixture_scene.py)."""
    scene = next(
        scenes.builtin(n) for n in sorted(scenes.BUILTIN) if scenes.builtin(n).kind == kind
    )
    with pytest.raises(scenes.SceneError, match=f"remix: not used by kind '{kind}'"):
        scenes.loads("remix = 0.1\n" + scenes.dumps(scene))
