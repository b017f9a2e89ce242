"""The periodic tail (star powers, O(log N)) against sweeping every spring."""

import dataclasses

import numpy as np
import pytest

import railtune
from railtune.engine.wave import wave_receptance


@pytest.mark.parametrize("name", ["paper-d595-damped", "paper-d595-bare", "uic60-d600-one-mass"])
@pytest.mark.parametrize("sleepers", [9, 60, 601])
def test_tail_composition_equals_full_sweep(problems_dir, name, sleepers):
    track = dataclasses.replace(railtune.load_problem(problems_dir / f"{name}.toml").track,
                                sleepers=sleepers)
    f = np.geomspace(20.0, 6500.0, 60)
    x0 = track.centre_mid_bay
    response = np.array([x0, track.centre_sleeper, x0 + 2.1, 0.7 * x0])
    fast = track.receptance(f, x0, response)
    waves = track.rail.free_waves(f)
    x, kind, stiffness = track.springs(f)
    slow = np.stack(wave_receptance(waves, x, kind, stiffness, x0, response), axis=-1)
    scale = np.max(np.abs(slow), axis=1, keepdims=True)
    assert np.all(np.abs(fast - slow) <= 1e-9 * np.abs(slow) + 1e-12 * scale)


def test_long_track_against_dense(problems_dir):
    """N = 600: the O(log N) tail agrees with the paper's dense solve."""
    track = dataclasses.replace(
        railtune.load_problem(problems_dir / "paper-d595-damped.toml").track, sleepers=600)
    f = np.array([150.0, 982.0, 1700.0])
    x0 = track.centre_mid_bay
    fast = track.receptance(f, x0, [x0, x0 + 1.0])
    dense = track.receptance(f, x0, [x0, x0 + 1.0], method="dense")
    np.testing.assert_allclose(fast, dense, rtol=1e-10)
