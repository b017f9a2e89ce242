"""Records: every result written with to_dict reads back with from_dict, the same result.

Each round trip goes through JSON text (what a file holds) and checks that the record read
back writes the same record again, and that its arrays have the same values, dtype and
shape; then that each result's summary() is what the command prints of it.
"""

import enum
import json
import os
from dataclasses import dataclass, field

import numpy as np
import pytest

import railtune
from railtune.cli import main
from railtune.core.errors import RailtuneError
from railtune.core.records import NOT_RECORDED, OMIT_EMPTY, Record, from_data, to_data

os.environ.setdefault("MPLBACKEND", "Agg")


class Colour(enum.Enum):
    """An enum field."""

    RED = "red"


@dataclass(frozen=True, kw_only=True)
class Inner(Record):
    """A nested record."""

    value: float | None
    band: tuple[float, float]


@dataclass(frozen=True, kw_only=True)
class Outer(Record):
    """A record with every kind of field the rules cover."""

    name: str
    colour: Colour
    count: int
    inner: Inner
    table: dict[str, Inner]
    real: np.ndarray
    wave: np.ndarray
    maybe: np.ndarray | None = None
    terms: tuple[str, ...] = field(default=(), metadata=OMIT_EMPTY)
    cache: object = field(default=None, metadata=NOT_RECORDED)


def _through_json(result, cls=None, **extra):
    """Return ``result`` written, dumped as JSON text, loaded and read back."""
    data = json.loads(json.dumps(result.to_dict()))
    return (cls or type(result)).from_dict(data, **extra)


def _same(a, b):
    """Assert two records are equal: their dicts, and every array field value for value."""
    assert json.dumps(a.to_dict()) == json.dumps(b.to_dict())  # NaN too
    for name, value in vars(a).items():
        if isinstance(value, np.ndarray):
            other = getattr(b, name)
            assert other.dtype == value.dtype and other.shape == value.shape, name
            np.testing.assert_array_equal(other, value)


def test_the_record_rules_round_trip_every_kind_of_field():
    outer = Outer(name="a", colour=Colour.RED, count=3,
                  inner=Inner(value=None, band=(100.0, 2000.0)),
                  table={"x": Inner(value=1.5, band=(1.0, 2.0))},
                  real=np.array([[1.0, np.nan], [3.0, 4.0]]),
                  wave=np.array([1 + 2j, -0.5j]), cache="not in the record")
    data = outer.to_dict()
    assert "terms" not in data and "cache" not in data  # empty, and not recorded
    assert data["wave"] == {"real": [1.0, -0.0], "imag": [2.0, -0.5]}
    back = _through_json(outer)
    _same(outer, back)
    assert back.inner.band == (100.0, 2000.0) and isinstance(back.inner.band, tuple)
    assert back.colour is Colour.RED and back.cache is None and back.maybe is None


def test_a_record_that_does_not_fit_is_refused_naming_the_field():
    good = Inner(value=1.0, band=(1.0, 2.0)).to_dict()
    with pytest.raises(RailtuneError, match=r"unknown field.*colour"):
        Inner.from_dict({**good, "colour": "red"})
    with pytest.raises(RailtuneError, match="needs the field 'band'"):
        Inner.from_dict({"value": 1.0})
    with pytest.raises(RailtuneError, match=r"record\.band"):
        Inner.from_dict({**good, "band": [1.0, 2.0, 3.0]})
    with pytest.raises(RailtuneError, match="as Colour"):
        from_data(Colour, "blue")
    with pytest.raises(TypeError, match="cannot write a set"):
        to_data({1, 2})


@pytest.fixture(scope="module")
def damped(problems_dir):
    return railtune.load_problem(problems_dir / "paper-d595-damped.toml")


def test_receptance_and_decay_rate_round_trip(damped, problems_dir):
    receptance = railtune.receptance(damped)
    assert np.iscomplexobj(receptance.values)
    _same(receptance, _through_json(receptance))
    decay = railtune.decay_rate(railtune.load_problem(problems_dir
                                                      / "paper-d595-decay-rate.toml"))
    back = _through_json(decay)
    _same(decay, back)
    assert back.lines.dtype.kind == "i"


def test_bloch_waves_round_trip(damped):
    from railtune.analysis.bloch import bloch_waves

    waves = bloch_waves(damped.track, damped.frequency)
    _same(waves, _through_json(waves))


@pytest.mark.parametrize("name", ["paper-d595-noise.toml", "paper-d595-noise-total.toml"])
def test_noise_results_round_trip(problems_dir, name):
    result = railtune.rolling_noise(railtune.load_problem(problems_dir / name))
    back = _through_json(result)
    _same(result, back)
    assert back.sources == result.sources
    assert back.summary() == result.summary()


def test_a_solve_result_reads_back_from_its_json(problems_dir, tmp_path):
    from test_solve_report import coarse_data

    from railtune.problemfile.builder import build_problem
    from railtune.tuning.solve import SolveResult

    result = railtune.solve(build_problem(coarse_data(problems_dir), "coarse.toml"))
    text = result.to_json()
    back = SolveResult.from_dict(json.loads(text))
    assert back.to_json() == text  # the file it would write is the file it was read from
    assert back.damper == result.damper and back.start.damper == result.start.damper
    assert back.comparison.designs["reference"].damper == result.comparison.designs[
        "reference"].damper
    assert back.summary() == result.summary()
    assert back.bare is None
    with pytest.raises(RailtuneError, match="read from its record"):
        back.plot()


def test_a_calibration_result_reads_back_from_its_json(tmp_path, problems_dir):
    from test_calibration import fitted, synthetic

    from railtune.problemfile.calibration import CalibrationResult

    result = fitted(tmp_path, synthetic(tmp_path, problems_dir, receptance=True, count=120))
    assert result.fit.receptance_fitted is not None
    back = _through_json(result, CalibrationResult, problem=result.problem)
    assert back.to_json() == result.to_json()
    assert back.summary() == result.summary()
    np.testing.assert_array_equal(back.fit.receptance_fitted, result.fit.receptance_fitted)
    assert back.to_csv().splitlines()[0].startswith("parameter,value,units")


def test_the_commands_print_the_results_summaries(damped, problems_dir, capsys):
    from railtune.analysis.bloch import bloch_waves

    path = str(problems_dir / "paper-d595-damped.toml")
    assert main(["bloch", path]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert printed[1:] == bloch_waves(damped.track, damped.frequency).summary().splitlines()
    assert main(["receptance", path]) == 0
    printed = capsys.readouterr().out.splitlines()
    result = railtune.receptance(damped)
    bare = railtune.receptance(damped.track.bare(), frequency=damped.frequency,
                               force_x=damped.force_x, response_x=damped.response_x)
    summary = result.summary(bare=bare, ppr_hz=railtune.ppr_frequency(damped.track))
    assert printed[-len(summary.splitlines()):] == summary.splitlines()
