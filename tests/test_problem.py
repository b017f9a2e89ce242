"""Problem files: every shipped file loads, every kind of bad input is refused clearly."""

import copy
import tomllib

import numpy as np
import pytest

import railtune
from railtune.problemfile.builder import build_problem


def _paper(problems_dir, name="paper-d595-damped"):
    return tomllib.loads((problems_dir / f"{name}.toml").read_text())


def test_every_shipped_problem_loads(problems_dir):
    files = sorted(problems_dir.glob("*.toml"))
    assert len(files) >= 8
    for path in files:
        problem = railtune.load_problem(path)
        assert problem.name == path.stem
        assert problem.frequency.size >= 2


def test_paper_problem_values(problems_dir):
    problem = railtune.load_problem(problems_dir / "paper-d595-damped.toml")
    track = problem.track
    assert track.rail.mass_per_length == 49.3
    assert track.rail.second_moment_of_area == 1.816e-5
    assert track.sleepers == 200 and track.spacing == 0.595
    assert track.damper.k1 == 50.63e6 and track.damper.mounting.value == "m1-on-rail"
    assert problem.force_x == pytest.approx(99.5 * 0.595)
    assert problem.response_x == (problem.force_x,)
    np.testing.assert_allclose(problem.frequency, np.arange(50.0, 2001.0))


def test_preset_fills_rail_keys(problems_dir):
    problem = railtune.load_problem(problems_dir / "uic60-d600-damped.toml")
    assert problem.track.rail.mass_per_length == railtune.RAIL_PRESETS["UIC60"]["mass_per_length"]
    assert problem.track.rail.second_moment_of_area == pytest.approx(3038.3e-8)


def test_positions_and_log_grid(problems_dir):
    data = _paper(problems_dir)
    data["excitation"] = {"force_at": 10.0, "response_at": ["force", "sleeper", 12.25]}
    data["frequencies"] = {"min": 100.0, "max": 1000.0, "count": 3, "scale": "log"}
    problem = build_problem(data)
    assert problem.force_x == 10.0
    assert problem.response_x == (10.0, 100 * 0.595, 12.25)
    np.testing.assert_allclose(problem.frequency, [100.0, np.sqrt(1e5), 1000.0])


def _mutate(data, section, key, value):
    data = copy.deepcopy(data)
    if section is None:
        data[key] = value
    elif value is _DELETE:
        del data[section][key]
    else:
        data[section][key] = value
    return data


_DELETE = object()

BAD = [
    # (section, key, value, words the message must contain)
    ("support", "pad_stiffness", -1e6, ["[support] pad_stiffness", "-1000000.0", "> 0 N/m"]),
    ("support", "pad_stiffness", 0.0, ["[support] pad_stiffness", "> 0 N/m"]),
    ("support", "spacing", float("nan"), ["[support] spacing", "finite"]),
    ("support", "sleeper_mass", float("inf"), ["[support] sleeper_mass", "finite"]),
    ("support", "sleepers", 0, ["[support] sleepers", ">= 2"]),
    ("support", "sleepers", 200.5, ["[support] sleepers", "whole number"]),
    ("support", "sleepers", "200", ["[support] sleepers", "whole number"]),
    ("support", "pad_stiffness", 120.0, ["[support] pad_stiffness", "plausible", "units"]),
    ("rail", "mass_per_length", 4e147, ["[rail] mass_per_length", "between 1 and 1000 kg/m"]),
    ("support", "pad_loss_factor", -0.1, ["[support] pad_loss_factor", ">= 0"]),
    ("support", "pad_stifness", 1e8, ["unknown key", "did you mean 'pad_stiffness'"]),
    ("support", "ballast_stiffness", _DELETE, ["[support] ballast_stiffness is missing"]),
    ("damper", "m1", 0, ["[damper] m1", "> 0 kg"]),
    ("damper", "k2", True, ["[damper] k2", "must be a number"]),
    ("damper", "model", "four-mass", ["[damper] model", '"three-mass" or "parallel"']),
    ("damper", "mounting", "upside-down", ["[damper] mounting", "m1-on-rail"]),
    ("rail", "theory", "bernoulli", ["[rail] theory", "euler-bernoulli"]),
    ("rail", "preset", "UIC61", ["[rail] preset", "UIC60"]),
    ("rail", "loss_factor", -1.0, ["[rail] loss_factor", ">= 0"]),
    ("rail", "area", "big", ["[rail] area", "must be a number in m^2"]),
    ("excitation", "force_at", 500.0, ["[excitation] force_at", "off the modelled rail"]),
    ("excitation", "force_at", -0.1, ["[excitation] force_at", "off the modelled rail"]),
    ("excitation", "force_at", "middle", ["[excitation] force_at", '"mid-bay"']),
    ("excitation", "response_at", [1.0, 1e4], ["[excitation] response_at[1]", "off the"]),
    ("excitation", "response_at", [], ["[excitation] response_at", "at least one"]),
    ("frequencies", "min", 3000.0, ["[frequencies] min", "below max"]),
    ("support", "sleepers", "many", ["[support] sleepers", '"infinite"']),
    ("frequencies", "max", 50.0, ["[frequencies] min", "below max"]),
    ("frequencies", "count", 1, ["[frequencies] count", ">= 2"]),
    ("frequencies", "count", 10**9, ["[frequencies] count", "<= 1000000"]),
    ("support", "sleepers", 10**7, ["[support] sleepers", "<= 100000"]),
    ("frequencies", "scale", "octave", ["[frequencies] scale", '"linear" or "log"']),
    (None, "objectve", {"kind": "peak"}, ["objectve", "unknown key", "did you mean 'objective'"]),
    (None, "objective", {"kind": "peak"}, ["[objective] needs something to tune"]),
    (None, "name", 3, ["name", "must be a string"]),
]


@pytest.mark.parametrize(("section", "key", "value", "words"), BAD)
def test_bad_values_are_refused_with_a_clear_message(problems_dir, section, key, value, words):
    data = _mutate(_paper(problems_dir), section, key, value)
    with pytest.raises(railtune.ProblemFileError) as info:
        build_problem(data, "case.toml")
    message = str(info.value)
    assert message.startswith("case.toml: ")
    assert "\n" not in message
    for word in words:
        assert word in message


def test_infinite_track_positions(problems_dir):
    data = _paper(problems_dir)
    data["support"]["sleepers"] = "infinite"
    data["excitation"] = {"force_at": -3.1, "response_at": ["force", "mid-bay", 40.0]}
    problem = build_problem(data, "case.toml")
    assert problem.track.infinite and problem.response_x == (-3.1, 0.2975, 40.0)
    data["excitation"]["response_at"] = [1e6]
    with pytest.raises(railtune.ProblemFileError, match=r"response_at\[0\] = 1000000.0.*1000 m"):
        build_problem(data, "case.toml")


def test_one_mass_damper_refuses_second_mass(problems_dir):
    data = _paper(problems_dir)
    data["damper"] = {"model": "one-mass", "m1": 5.0, "k1": 1e8, "eta1": 0.2, "m2": 1.0}
    with pytest.raises(railtune.ProblemFileError, match=r"\[damper\] m2 .*unknown key"):
        build_problem(data, "case.toml")


def test_missing_section_and_unreadable_files(problems_dir, tmp_path):
    data = _paper(problems_dir)
    del data["support"]
    with pytest.raises(railtune.ProblemFileError, match=r"section \[support\] is missing"):
        build_problem(data, "case.toml")
    with pytest.raises(railtune.ProblemFileError, match="cannot read"):
        railtune.load_problem(tmp_path / "absent.toml")
    broken = tmp_path / "broken.toml"
    broken.write_text("name = \n")
    with pytest.raises(railtune.ProblemFileError, match=r"broken\.toml: not valid TOML"):
        railtune.load_problem(broken)


def test_the_problem_is_immutable(problems_dir):
    problem = railtune.load_problem(problems_dir / "paper-d595-bare.toml")
    with pytest.raises(ValueError, match="read-only"):
        problem.frequency[0] = 1.0
