"""A new objective kind end to end: one class and one registry entry, nothing else.

The test defines ``band-mean-db``, the band mean of the receptance magnitude in dB,
``20 log10(mean |alpha|)`` over the lines and points, registers it for the test, writes
a tuning problem file with ``kind = "band-mean-db"`` and solves it with
:func:`railtune.solve`.  The kind has no NLP form (the NLP scales its value, the
default) and no convex surrogate (the solve starts from the midpoint and says so).  The
tuned design is checked against a brute-force grid search of the same measure on the
numpy engine, and the measure itself against a direct numpy computation.
"""

import dataclasses
import re
from typing import ClassVar

import numpy as np
import pytest

import railtune
from railtune.core import backend as bk
from railtune.objectives import OBJECTIVES, BandPower, Objective, objective
from railtune.problemfile.schema import SCHEMA
from railtune.tuning.nlp import TuningNlp, form_of
from railtune.tuning.nlp.forms import SCALED
from railtune.tuning.relaxation.surrogates import surrogate_of


@dataclasses.dataclass(frozen=True, kw_only=True)
class BandMeanDb(Objective):
    """The band mean of the receptance magnitude, ``20 log10(mean |alpha|)``, dB re 1 m/N."""

    kind: ClassVar[str] = "band-mean-db"
    units: ClassVar[str] = "dB re 1 m/N"
    batched: ClassVar[bool] = True

    def value(self, sample: BandPower):
        """Return ``20 log10(mean sqrt(|alpha|^2))`` over the lines and points."""
        power = bk.rows(sample.power, self.lines(sample.frequency))
        return 20 * bk.log10(bk.mean(bk.sqrt(power)))


@pytest.fixture
def problem_file(problems_dir, tmp_path):
    """Write a small two-variable tuning problem for the new kind; register it meanwhile."""
    text = (problems_dir / "tuning" / "tune-d595-band-average.toml").read_text()
    text = re.sub(r"^sleepers = \d+", "sleepers = 30", text, flags=re.M)
    text = re.sub(r"^count = \d+", "count = 40", text, flags=re.M)
    text = text.replace('kind = "band-average"', 'kind = "band-mean-db"')
    path = tmp_path / "tune-band-mean-db.toml"
    path.write_text(text + '\n[solver]\nstart = "relaxation"\n')
    with OBJECTIVES.registered(BandMeanDb.kind, BandMeanDb):
        yield path


def measure(alpha):
    """Return the new kind's value written out in numpy: 20 log10(mean |alpha|)."""
    return 20 * np.log10(np.mean(np.abs(alpha)))


def test_a_registered_objective_is_tuned_from_a_problem_file(problem_file):
    problem = railtune.load_problem(problem_file)
    spec = problem.tuning
    assert type(spec.objective) is BandMeanDb
    assert form_of(spec.objective) is SCALED and surrogate_of(spec.objective) is None
    # numpy and CasADi: the same measure, and the one written out above
    damper = spec.damper({"k1": 40e6, "k2": 9e6})
    _, alpha = spec.scenario_receptance(spec.scenarios[0], damper)
    assert spec.value(damper) == pytest.approx(measure(alpha), rel=1e-13)
    nlp = TuningNlp(spec, spec.midpoint())
    assert nlp.values(spec.scaled(damper))[0] == pytest.approx(spec.value(damper), rel=1e-10)

    result = railtune.solve(problem)
    assert result.converged and spec.feasible(result.damper)
    assert result.objective.kind == "band-mean-db" and result.objective.units == "dB re 1 m/N"
    assert result.start.source == "midpoint" and "no convex surrogate" in result.start.note
    assert result.metrics["band-mean-db"].value == pytest.approx(result.objective.value)
    # brute force: a 31 x 31 grid of (log k1, log k2) on the numpy engine
    grid = np.linspace(0.0, 1.0, 31)
    best = np.inf
    for a in grid:
        for b in grid:
            trial = spec.damper_from_scaled(np.array([a, b]))
            best = min(best, measure(spec.scenario_receptance(spec.scenarios[0], trial)[1]))
    _, tuned = spec.scenario_receptance(spec.scenarios[0], result.damper)
    assert result.objective.value == pytest.approx(measure(tuned), rel=1e-12)
    assert measure(tuned) <= best + 1e-3  # dB: the NLP is at least as good as the grid


def test_the_problem_file_takes_the_registered_kind_without_schema_edits(problem_file):
    assert "band-mean-db" in SCHEMA["objective"].lookup("kind").choices
    bad = problem_file.with_name("typo.toml")
    bad.write_text(problem_file.read_text().replace('"band-mean-db"', '"band-mean-dB"'))
    with pytest.raises(railtune.ProblemFileError, match='"band-mean-db"'):
        railtune.load_problem(bad)  # a typo is refused, the choices naming the new kind
    assert objective("band-mean-db", (100.0, 2000.0)) == BandMeanDb(band=(100.0, 2000.0))


def test_the_kind_is_gone_once_unregistered():
    assert "band-mean-db" not in SCHEMA["objective"].lookup("kind").choices
    with pytest.raises(railtune.RailtuneError, match="registered objective kinds"):
        objective("band-mean-db", (100.0, 2000.0))
