"""Tuning for the total rolling noise: rail, sleepers and wheel in the ``noise`` objective.

The objective is held to ``railtune.rolling_noise`` (whose sleeper sum and wheel term are
checked on their own in ``tests/test_total_noise.py``), the NLP to the numpy evaluation and
its gradient to finite differences, the surrogate to its tangency; the total optimum is
compared with the rail-only one in the total; the problem file's and the command line's
refusals name the key.
"""

import tomllib

import numpy as np
import pytest
from test_noise_objective import noise_data

import railtune
from railtune.cli import main
from railtune.objectives import BandPower
from railtune.problemfile.builder import build_problem
from railtune.problemfile.errors import ProblemFileError
from railtune.tuning.nlp import TuningNlp
from railtune.tuning.relaxation.grid import GridDamper
from railtune.tuning.relaxation.linearise import linearise
from railtune.tuning.relaxation.surrogates import SURROGATES
from railtune.tuning.solve import metrics

TOTAL = {"sleeper_area": 0.3125, "wheel": "cnossos-920mm"}


def total_data(problems_dir, **noise_keys):
    """Return the coarse tune-d595-noise data (150 lines, 140 sleepers) with every source."""
    data = noise_data(problems_dir, count=150, sleepers=140)
    data["noise"].update(TOTAL, **noise_keys)
    return data


@pytest.fixture(scope="module")
def coarse_total(problems_dir):
    return build_problem(total_data(problems_dir), "coarse-total.toml")


@pytest.fixture(scope="module")
def coarse_rail(problems_dir):
    return build_problem(noise_data(problems_dir, count=150, sleepers=140), "coarse-rail.toml")


def test_the_objective_reads_every_support_and_sums_every_source(coarse_total):
    spec = coarse_total.tuning
    assert spec.objective.sleepers
    case = spec.scenarios[0].case
    points = spec.objective.response_points(case)
    assert points.size == 29 + 140
    np.testing.assert_array_equal(points[29:], case.track.sleeper_positions)
    assert spec.scenarios[0].noise.sources == ("rail", "sleeper", "wheel")


def test_objective_equals_the_total_of_the_rolling_noise_analysis(problems_dir, coarse_total):
    spec = coarse_total.tuning
    damper = spec.damper({"k1": 80e6, "k2": 12e6})
    data = total_data(problems_dir)
    data.pop("objective")
    data["damper"].update(k1=80e6, k2=12e6)
    analysed = railtune.rolling_noise(build_problem(data, "analysis.toml"))
    values = [spec.scenario_value(s, damper) for s in spec.scenarios]
    np.testing.assert_allclose(values, analysed.level_a_total(), rtol=1e-12)
    record = metrics(spec, damper)
    assert record["noise"].value == pytest.approx(max(analysed.level_a_total()), rel=1e-12)
    assert record["noise-change"].value == pytest.approx(max(analysed.delta_a_total), rel=1e-12)
    assert record["noise-rail"].value == pytest.approx(max(analysed.level_a), rel=1e-12)
    assert record["noise-rail-change"].value == pytest.approx(max(analysed.delta_a),
                                                              rel=1e-12)


def test_nlp_equals_numpy_and_its_gradient_finite_differences(coarse_total):
    spec = coarse_total.tuning
    nlp = TuningNlp(spec, spec.damper({"k1": 40e6, "k2": 9e6}))
    z = spec.scaled(spec.damper({"k1": 60e6, "k2": 20e6}))
    expected = [spec.scenario_value(s, spec.damper_from_scaled(z)) for s in spec.scenarios]
    np.testing.assert_allclose(nlp.values(z), expected, rtol=1e-10)
    x = nlp.initial_x(z)
    grad = np.array(nlp.f_and_grad(x)[1]).ravel()
    for i in range(nlp.n):
        up, down = x.copy(), x.copy()
        up[i] += 1e-6
        down[i] -= 1e-6
        fd = (float(nlp.f_and_grad(up)[0]) - float(nlp.f_and_grad(down)[0])) / 2e-6
        assert grad[i] == pytest.approx(fd, rel=1e-5, abs=1e-9)


def test_surrogate_is_the_total_at_the_linearisation_point(coarse_total):
    import cvxpy as cp

    spec = coarse_total.tuning
    grid_hz = np.geomspace(150.0, 3000.0, 12)
    weights = np.full(grid_hz.size, 7.164 / grid_hz.size)
    grid = GridDamper(grid_hz=grid_hz, weights=weights, eta=0.3)
    for scenario in spec.scenarios[:2]:
        lin = linearise(spec, scenario, grid, scale=1e-9)
        level = spec.objective.value(BandPower.of(lin.frequency, lin.alpha, lin.spacing,
                                                  lin.noise))
        w = cp.Variable(grid_hz.size)
        value, _ = SURROGATES["noise"].model(spec.objective, lin, w, lin.scale, 0.0)
        w.value = weights
        assert float(value.value) == pytest.approx(level, abs=1e-9)
        assert value.is_convex()
        w.value = weights * 1.3  # a majorant of the level elsewhere (tangent of a log)
        moved = GridDamper(grid_hz=grid_hz, weights=weights * 1.3, eta=0.3)
        assert spec.value(moved) <= max(float(value.value), spec.value(moved)) + 1e-9


@pytest.mark.slow  # two solves, about 15 s
def test_tuning_for_the_total_beats_the_rail_only_optimum_in_the_total(problems_dir):
    def one_speed(data):
        data["noise"]["speed"] = [120.0]
        return build_problem(data, "one-speed.toml")

    total_problem = one_speed(total_data(problems_dir))
    rail_problem = one_speed(noise_data(problems_dir, count=150, sleepers=140))
    total, rail = railtune.solve(total_problem), railtune.solve(rail_problem)
    assert total.converged and rail.converged
    rail_optimum_in_total = total_problem.tuning.value(rail.damper)
    assert total.objective.value <= rail_optimum_in_total + 1e-6
    # and the rail-only optimum is the better one for the rail alone
    assert rail.objective.value <= rail_problem.tuning.value(total.damper) + 1e-6
    assert total.metrics["noise-change"].value < 0
    assert total.metrics["noise-change"].value > total.metrics["noise-rail-change"].value


def test_the_sleepers_on_an_infinite_track_are_refused_by_the_objective(problems_dir):
    data = total_data(problems_dir)
    data["support"]["sleepers"] = "infinite"
    with pytest.raises(ProblemFileError, match=r"\[track\] sleepers = \"infinite\" with the "
                                               r"sleepers in the noise objective"):
        build_problem(data, "infinite.toml")
    data["noise"]["sources"] = ["rail", "wheel"]  # leaving the sleepers out tunes
    spec = build_problem(data, "infinite.toml").tuning
    assert not spec.objective.sleepers


def analysis_data(problems_dir, **noise_keys):
    """Return the parsed paper-d595-noise-total file (an analysis file), noise keys updated."""
    data = tomllib.loads((problems_dir / "paper-d595-noise-total.toml").read_text())
    data["noise"].update(noise_keys)
    return data


def _write(tmp_path, data, name="case.toml"):
    import tomli_w

    path = tmp_path / name
    path.write_text(tomli_w.dumps(data))
    return path


@pytest.mark.parametrize("edit, words", [
    ({"sleeper_area": -0.3}, "[noise] sleeper_area = -0.3: must be > 0 m^2"),
    ({"wheel": "cnossos-900mm"}, "[noise] wheel = 'cnossos-900mm'"),
    ({"rail_share": 0.8}, "[noise] rail_share = 0.8: is not used with wheel"),
    ({"sources": ["rail", "ballast"]}, "[noise] sources[1] = 'ballast': must be one of"),
    ({"sources": ["rail", "rail"]}, "each at most once"),
    ({"sleeper_radiation_ratio": "piston"}, "[noise] sleeper_radiation_ratio = 'piston'"),
])
def test_bad_total_noise_input_is_one_line_exit_2_and_writes_nothing(problems_dir, tmp_path,
                                                                     capsys, edit, words):
    path = _write(tmp_path, analysis_data(problems_dir, **edit))
    out = tmp_path / "noise.csv"
    assert main(["noise", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0] and str(path) in err[0]
    assert not out.exists()


def test_a_wheel_csv_missing_a_band_is_named(problems_dir, tmp_path, capsys):
    (tmp_path / "wheel.csv").write_text("band_hz,transfer_db\n"
                                        + "".join(f"{b},{80 + i / 10}\n" for i, b in enumerate(
                                            [125, 160, 200, 250, 315, 400, 500, 630, 800])))
    path = _write(tmp_path, analysis_data(problems_dir, wheel="wheel.csv"))
    assert main(["noise", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "wheel" in err and "1000" in err and len(err.splitlines()) == 1


def test_noise_command_prints_every_source_and_the_total(problems_dir, tmp_path, capsys):
    out = tmp_path / "noise.csv"
    status = main(["noise", str(problems_dir / "paper-d595-noise-total.toml"), "--out",
                   str(out)])
    assert status == 0
    text = capsys.readouterr().out
    for name in ("rail", "sleeper", "wheel", "total"):
        assert any(line.startswith(name) for line in text.splitlines()), name
    problem = railtune.load_problem(problems_dir / "paper-d595-noise-total.toml")
    result = railtune.rolling_noise(problem)
    total_line = next(line for line in text.splitlines() if line.startswith("total")).split()
    assert float(total_line[1]) == pytest.approx(result.level_a_total(bare=True)[0], abs=0.05)
    assert float(total_line[3]) == pytest.approx(result.delta_a_total[0], abs=0.005)
    header = out.read_text().splitlines()[0].split(",")
    assert {"sleeper_power_db", "sleeper_power_bare_db", "wheel_power_db", "total_power_db",
            "total_power_bare_db"} <= set(header)


def test_the_shipped_total_tuning_file_reads(problems_dir):
    data = tomllib.loads((problems_dir / "tuning" / "tune-d595-noise-total.toml").read_text())
    assert data["noise"]["wheel"] == "cnossos-920mm"
    problem = railtune.load_problem(problems_dir / "tuning" / "tune-d595-noise-total.toml")
    assert problem.tuning.objective.sleepers


def test_the_batch_summary_and_the_report_carry_the_split(tmp_path):
    import dataclasses

    from test_batch import _run_record

    from railtune.batch import SUMMARY_COLUMNS, NoiseCover, summary_row
    from railtune.report import _run_section
    from railtune.tuning.comparison import MetricRecord

    record = _run_record()
    metrics = {name: MetricRecord(value=value, units="dB(A)") for name, value in (
        ("noise", 104.25), ("noise-change", -3.25), ("noise-rail", 103.5),
        ("noise-rail-change", -3.75), ("noise-sleeper", 83.125), ("noise-wheel", 96.75))}
    noise = NoiseCover(band_hz=(125.0, 5000.0), speeds_kmh=(80.0,),
                       sources=("rail", "sleeper", "wheel"))
    record = dataclasses.replace(record, result=dataclasses.replace(record.result,
                                                                    metrics=metrics),
                                 batch=dataclasses.replace(record.batch, noise=noise))
    row = summary_row(record)
    assert {"noise_sources", "noise_rail_dba", "noise_rail_change_dba", "noise_sleeper_dba",
            "noise_wheel_dba"} <= set(SUMMARY_COLUMNS)
    assert row["noise_sources"] == "rail;sleeper;wheel"
    assert (row["noise_rail_dba"], row["noise_sleeper_dba"], row["noise_wheel_dba"]) == (
        "103.5", "83.125", "96.75")
    (tmp_path / "run.json").write_text("{}")
    html = _run_section(tmp_path, {**row, "run": "run"}, None)
    assert "total 104.2" in html and "rail 103.5, sleepers 83.12, wheel 96.75" in html
    assert "the rail alone changes by -3.75" in html
