"""The CasADi twin against the numpy engine: k_t, k_d and alpha to 1e-10."""

import dataclasses

import numpy as np
import pytest

import railtune
from railtune.derivatives import symbolic
from railtune.model.dampers import Mounting


def _complex(function, p):
    re, im = function(p)
    return np.array(re) + 1j * np.array(im)


def _track(problems_dir, name, sleepers=14):
    track = railtune.load_problem(problems_dir / f"{name}.toml").track
    return dataclasses.replace(track, sleepers=sleepers)


FREQ = np.geomspace(20.0, 6500.0, 9)  # crosses the Timoshenko cut-on (about 6 kHz)


@pytest.mark.parametrize(
    "free", [(), ("pad_stiffness",), ("pad_stiffness", "sleeper_mass", "ballast_loss_factor")]
)
def test_support_stiffness(problems_dir, free):
    support = _track(problems_dir, "paper-d595-bare").support
    fn = symbolic.support_stiffness_function(support, FREQ, free)
    got = _complex(fn, [getattr(support, n) for n in free])[:, 0]
    np.testing.assert_allclose(got, support.dynamic_stiffness(FREQ), rtol=1e-10)


@pytest.mark.parametrize("name", ["paper-d595-damped", "paper-d595-m2-on-rail",
                                  "uic60-d600-one-mass"])
def test_damper_stiffness(problems_dir, name):
    damper = _track(problems_dir, name).damper
    free = damper.parameter_names
    fn = symbolic.damper_stiffness_function(damper, FREQ, free)
    got = _complex(fn, [damper.values()[n] for n in free])[:, 0]
    np.testing.assert_allclose(got, damper.dynamic_stiffness(FREQ), rtol=1e-10)


@pytest.mark.parametrize(
    ("name", "free"),
    [
        ("paper-d595-bare", ("pad_stiffness", "ballast_stiffness")),
        ("paper-d595-damped", ("k1", "k2")),
        ("paper-d595-m2-on-rail", ("m1", "m2", "k1", "k2", "eta1", "eta2")),
        ("uic60-d600-one-mass", ("k1", "eta1", "pad_loss_factor")),
    ],
)
def test_receptance(problems_dir, name, free):
    track = _track(problems_dir, name)
    x0 = track.centre_mid_bay
    response = [x0, track.centre_sleeper, 0.9, track.length]
    values = {**(track.damper.values() if track.damper else {}),
              **track.support.values()}
    fn = symbolic.receptance_function(track, FREQ, x0, response, free)
    got = _complex(fn, [values[n] for n in free])
    np.testing.assert_allclose(got, track.receptance(FREQ, x0, response), rtol=1e-10)


def test_symbolic_parameters_change_the_result(problems_dir):
    """The symbols are live: a different k1 in p gives the numpy result for that k1."""
    track = _track(problems_dir, "paper-d595-damped")
    x0 = track.centre_mid_bay
    fn = symbolic.receptance_function(track, FREQ, x0, [x0], ("k1", "k2"))
    other = dataclasses.replace(track, damper=dataclasses.replace(
        track.damper, k1=120e6, k2=9e6, mounting=Mounting.M1_ON_RAIL))
    np.testing.assert_allclose(_complex(fn, [120e6, 9e6]), other.receptance(FREQ, x0, x0),
                               rtol=1e-10)


def test_unknown_symbolic_parameter_is_refused(problems_dir):
    track = _track(problems_dir, "paper-d595-damped")
    with pytest.raises(railtune.RailtuneError, match="cannot make"):
        symbolic.receptance_function(track, FREQ, 1.0, [1.0], ("k3",))
