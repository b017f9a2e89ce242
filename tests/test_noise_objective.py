"""Tuning for rolling noise: the ``noise`` objective, the radiating-length decay rate, metrics.

The objective is held to ``railtune.rolling_noise`` (the analysis computes L_WA on
its own path: its own receptance runs, the decay-rate result's bands), the NLP to
the numpy evaluation, its gradient to finite differences, the surrogate to its
tangency, and the problem file's refusals to their messages.
"""

import copy
import csv
import io
import tomllib

import numpy as np
import pytest

import railtune
from railtune.objectives import BandPower, Noise, objective
from railtune.problemfile.builder import build_problem
from railtune.tuning.nlp import TuningNlp
from railtune.tuning.relaxation.grid import GridDamper
from railtune.tuning.relaxation.linearise import linearise
from railtune.tuning.relaxation.surrogates import SURROGATES
from railtune.tuning.solve import metrics


def noise_data(problems_dir, count=None, sleepers=None, **objective_keys):
    """Return the parsed tune-d595-noise file, optionally coarser, objective keys replaced."""
    data = tomllib.loads((problems_dir / "tuning" / "tune-d595-noise.toml").read_text())
    if count is not None:
        data["frequencies"]["count"] = count
    if sleepers is not None:
        data["support"]["sleepers"] = sleepers
    data["objective"].update(objective_keys)
    return data


@pytest.fixture(scope="module")
def coarse(problems_dir):
    """tune-d595-noise on 150 lines and 140 sleepers (the EN 15461 reach needs 133)."""
    return build_problem(noise_data(problems_dir, count=150, sleepers=140), "coarse.toml")


def test_speeds_are_scenarios_with_their_constants(coarse):
    spec = coarse.tuning
    assert [s.name for s in spec.scenarios] == ["80 km/h", "120 km/h", "160 km/h"]
    assert [s.noise.speed_kmh for s in spec.scenarios] == [80.0, 120.0, 160.0]
    assert isinstance(spec.objective, Noise) and spec.objective.band == (125.0, 5000.0)
    case = spec.scenarios[0].case
    np.testing.assert_array_equal(spec.objective.lines(case.frequency),
                                  spec.scenarios[0].noise.line_index)


def test_objective_equals_the_rolling_noise_analysis(problems_dir, coarse):
    spec = coarse.tuning
    damper = spec.damper({"k1": 80e6, "k2": 12e6})
    paper = copy.deepcopy(noise_data(problems_dir, count=150, sleepers=140))
    for section in ("objective",):
        paper.pop(section)
    paper["damper"].update(k1=80e6, k2=12e6)
    analysed = railtune.rolling_noise(build_problem(paper, "analysis.toml"))
    values = [spec.scenario_value(s, damper) for s in spec.scenarios]
    np.testing.assert_allclose(values, analysed.level_a, rtol=1e-12)
    assert spec.value(damper) == pytest.approx(max(analysed.level_a), rel=1e-12)
    assert spec.value(damper, aggregate="mean") == pytest.approx(np.mean(analysed.level_a),
                                                                 rel=1e-12)


def test_nlp_equals_numpy_and_its_gradient_finite_differences(coarse):
    spec = coarse.tuning
    reference = spec.damper({"k1": 40e6, "k2": 9e6})
    nlp = TuningNlp(spec, reference)
    z = spec.scaled(spec.damper({"k1": 60e6, "k2": 20e6}))
    values = nlp.values(z)
    expected = [spec.scenario_value(s, spec.damper_from_scaled(z)) for s in spec.scenarios]
    np.testing.assert_allclose(values, expected, rtol=1e-10)
    x = nlp.initial_x(z)
    grad = np.array(nlp.f_and_grad(x)[1]).ravel()
    step = 1e-6
    for i in range(nlp.n):
        up, down = x.copy(), x.copy()
        up[i] += step
        down[i] -= step
        fd = (float(nlp.f_and_grad(up)[0]) - float(nlp.f_and_grad(down)[0])) / (2 * step)
        assert grad[i] == pytest.approx(fd, rel=1e-5, abs=1e-9)


def test_surrogate_is_the_level_at_the_linearisation_point(coarse):
    import cvxpy as cp

    spec = coarse.tuning
    grid_hz = np.geomspace(150.0, 3000.0, 12)
    weights = np.full(grid_hz.size, 7.164 / grid_hz.size)
    grid = GridDamper(grid_hz=grid_hz, weights=weights, eta=0.3)
    for scenario in spec.scenarios:
        lin = linearise(spec, scenario, grid, scale=1e-9)
        level = spec.objective.value(BandPower.of(lin.frequency, lin.alpha, lin.spacing,
                                                  lin.noise))
        w = cp.Variable(grid_hz.size)
        value, constraints = SURROGATES["noise"].model(spec.objective, lin, w, lin.scale, 0.0)
        assert constraints == []
        w.value = weights
        assert float(value.value) == pytest.approx(level, abs=1e-9)
        assert value.is_convex()  # a DCP-convex model, as the relaxation needs


def test_tuning_for_noise_beats_the_paper_damper_and_reports_it(problems_dir, coarse):
    result = railtune.solve(coarse)
    assert result.converged
    paper = coarse.tuning.damper({"k1": 50.63e6, "k2": 5.617e6})
    assert result.objective.value < coarse.tuning.value(paper) - 0.1  # dB(A)
    assert result.metrics["noise"].value == pytest.approx(result.objective.value, rel=1e-12)
    change = result.metrics["noise-change"].value
    assert change is not None and change < 0  # quieter than the bare track at every speed
    assert result.metrics["noise"].units == "dB(A) re 1 pW"


def test_problems_with_noise_report_it_whatever_the_objective(problems_dir):
    data = noise_data(problems_dir, count=150, sleepers=140)
    data["objective"] = {"kind": "band-level", "band": [125.0, 2000.0]}
    problem = build_problem(data, "band-level.toml")
    spec = problem.tuning
    assert len(spec.scenarios) == 1  # the speeds only multiply a noise objective
    damper = spec.damper({"k1": 80e6, "k2": 12e6})
    record = metrics(spec, damper)
    analysed = railtune.rolling_noise(problem.case.with_damper(damper), problem.noise)
    assert record["noise"].value == pytest.approx(max(analysed.level_a), rel=1e-12)
    assert record["noise-change"].value == pytest.approx(max(analysed.delta_a), rel=1e-12)


def test_batch_summary_has_the_noise_columns():
    import dataclasses

    from test_batch import _run_record

    from railtune.batch import SUMMARY_COLUMNS, summary_row
    from railtune.tuning.comparison import MetricRecord

    record = _run_record()
    metrics = {"noise": MetricRecord(value=107.5, units="dB(A)"),
               "noise-change": MetricRecord(value=-2.25, units="dB(A)")}
    row = summary_row(dataclasses.replace(
        record, result=dataclasses.replace(record.result, metrics=metrics)))
    assert {"noise_dba", "noise_change_dba"} <= set(SUMMARY_COLUMNS)
    assert row["noise_dba"] == "107.5" and row["noise_change_dba"] == "-2.25"
    assert summary_row(dataclasses.replace(record, result=None))["noise_dba"] == ""
    text = io.StringIO()
    csv.DictWriter(text, fieldnames=SUMMARY_COLUMNS).writerow(row)
    assert "107.5" in text.getvalue()


@pytest.mark.parametrize(("edit", "words"), [
    (lambda d: d.pop("noise"), ["kind = \"noise\" needs a [noise] section"]),
    (lambda d: d["objective"].update(band=[125.0, 2000.0]),
     ["[objective] band", "[noise] band", "remove [objective] band"]),
    (lambda d: d["objective"].update(kind="band-level", band_mean="radiating-length"),
     ["band_mean", "only kind = \"decay-rate\""]),
    (lambda d: d["objective"].update(band_mean="harmonic", kind="decay-rate"),
     ["band_mean", "harmonic", "radiating-length"]),
])
def test_problem_file_refusals_name_the_key(problems_dir, edit, words):
    data = noise_data(problems_dir, count=150, sleepers=140)
    edit(data)
    with pytest.raises(railtune.RailtuneError) as info:
        build_problem(data, "bad.toml")
    message = str(info.value)
    assert message.startswith("bad.toml")
    for word in words:
        assert word in message


def test_radiating_length_is_the_harmonic_mean_of_the_band_decay_rates(problems_dir):
    data = tomllib.loads((problems_dir / "tuning" / "tune-d595-decay-rate.toml").read_text())
    data["support"]["sleepers"] = 140
    data["frequencies"]["count"] = 120
    data["objective"]["band_mean"] = "radiating-length"
    data["objective"]["band"] = [440.0, 2240.0]  # the whole grid: every line of each band
    problem = build_problem(data, "harmonic.toml")
    spec = problem.tuning
    assert spec.objective.band_mean == "radiating-length"
    assert spec.objective.to_dict()["band_mean"] == "radiating-length"
    damper = spec.damper({"k1": 60e6, "k2": 10e6})
    rates = railtune.decay_rate(problem.case.with_damper(damper))
    lo, hi = spec.objective.band
    inside = [r for b, r in zip(rates.band, rates.decay_rate, strict=True) if lo <= b <= hi]
    harmonic = len(inside) / sum(1 / r for r in inside)
    assert spec.value(damper) == pytest.approx(harmonic, rel=1e-12)
    arithmetic = objective("decay-rate", spec.objective.band)
    assert spec.value(damper, "decay-rate") == pytest.approx(harmonic, rel=1e-12)
    other = railtune.tuning.spec.TuningSpec(  # the same spec with the arithmetic mean
        spec.variables, arithmetic, spec.aggregate, spec.scenarios, spec.constraints,
        spec.solver)
    assert other.value(damper) == pytest.approx(np.mean(inside), rel=1e-12)
    assert other.value(damper) > spec.value(damper)  # a harmonic mean is the smaller
    result = railtune.solve(problem)
    assert result.converged and result.objective.value >= spec.value(damper) - 1e-9
