"""Errors of the layers below the problem file: a field path in domain words, told in a file's.

The Python API raises :class:`RailtuneError` with the field and value it refuses and a
message without problem-file syntax; :mod:`railtune.problemfile.errors` names the file,
section and key (the command line prints that).
"""

import dataclasses
from pathlib import Path

import pytest

import railtune
from railtune.core.errors import RailtuneError, TrackTooShortError
from railtune.problemfile.errors import ProblemFileError, in_file, in_section, located

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"


def _short(sleepers=60):
    problem = railtune.load_problem(PROBLEMS / "paper-d595-bare.toml")
    track = dataclasses.replace(problem.track, sleepers=sleepers)
    x = track.centre_mid_bay
    case = dataclasses.replace(problem.case, track=track, force_x=x, response_x=(x,))
    return dataclasses.replace(problem, case=case)


def test_decay_rate_of_a_short_track_names_the_field_not_the_file():
    problem = _short()
    with pytest.raises(TrackTooShortError, match="use at least 133 sleepers") as caught:
        railtune.decay_rate(problem)
    error = caught.value
    assert (error.field, error.value) == ("support.sleepers", 60)
    assert problem.source not in str(error) and "[" not in str(error)
    with pytest.raises(ProblemFileError) as told, in_file("track.toml"):
        railtune.decay_rate(problem)
    assert str(told.value).startswith("track.toml: [support] sleepers = 60: the EN 15461 ")


def test_the_case_alone_carries_the_field_too():
    with pytest.raises(TrackTooShortError) as caught:
        railtune.decay_rate(_short().case)
    assert caught.value.field == "support.sleepers"


def test_a_field_without_a_value_is_told_as_a_missing_key():
    error = RailtuneError("the rail's sound power needs its perimeter", field="rail.perimeter")
    assert str(located(error, "p.toml")) == ("p.toml: [rail] perimeter is missing: the rail's "
                                             "sound power needs its perimeter")


def test_in_section_tells_an_error_without_a_field_by_its_section():
    with pytest.raises(ProblemFileError, match=r"^p.toml: \[noise\]: bad speed$"), \
            in_section("p.toml", "noise"):
        raise RailtuneError("bad speed")
    with pytest.raises(ProblemFileError, match=r"^p.toml: bad$"), in_section("p.toml"):
        raise RailtuneError("bad")
    with pytest.raises(ProblemFileError, match=r"^p.toml: \[noise\] speed = 0.0: "), \
            in_section("p.toml", "noise"):
        raise RailtuneError("must be > 0 km/h", field="noise.speed", value=0.0)
