"""From a tuned result back to the analysis commands: the tuned problem, in Python and as a file."""

import json
import os
import re
import tomllib

import numpy as np
import pytest

import railtune
from railtune.cli import main

os.environ.setdefault("MPLBACKEND", "Agg")

NOISE = "tuning/tune-d595-noise.toml"


@pytest.fixture(scope="module")
def tuned_noise(problems_dir, tmp_path_factory):
    """Return the noise tuning, its solve and the file ``solve --out-problem`` wrote."""
    folder = tmp_path_factory.mktemp("tuned")
    source = problems_dir / NOISE
    out = folder / "tuned.toml"
    assert main(["solve", str(source), "--out-problem", str(out)]) == 0
    problem = railtune.load_problem(source)
    return problem, railtune.solve(problem), out


def test_the_tuned_file_has_the_tuned_damper_and_no_tuning_sections(tuned_noise):
    problem, result, out = tuned_noise
    text = out.read_text()
    tables = tomllib.loads(text)
    assert not {"objective", "solver", "constraints", "scenarios",
                "reference_damper"} & set(tables)
    assert all(not isinstance(v, dict) for v in tables["damper"].values())  # no range left
    assert tables["damper"]["k1"] == result.damper.k1
    assert tables["damper"]["k2"] == result.damper.k2
    head = text.split("\n\n")[0]
    assert head.startswith(f"# Tuned by railtune solve from {problem.source} on ")
    assert re.search(r"\d{4}-\d\d-\d\d \d\d:\d\d UTC", head)
    assert "objective noise over 125-5000 Hz" in head and "status optimal" in head
    assert problem.tuning is not None  # the solve left the problem alone


@pytest.mark.parametrize("command", ["receptance", "decay-rate", "noise", "bloch"])
def test_every_analysis_command_runs_on_the_tuned_file(tuned_noise, command, capsys):
    _, result, out = tuned_noise
    assert main([command, str(out)]) == 0
    printed = capsys.readouterr().out
    assert "a tuning file" not in printed  # nothing is a range any more
    if command == "receptance":
        assert f"k2 = {result.damper.k2 / 1e6:.1f} MN/m" in printed


def test_noise_on_the_tuned_file_gives_the_tuned_dba(tuned_noise):
    _, result, out = tuned_noise
    noise = railtune.rolling_noise(railtune.load_problem(out))
    # the objective is the worst speed's L_WA of the tuned damper
    assert result.objective.kind == "noise" and result.objective.aggregate == "worst"
    np.testing.assert_allclose(noise.level_a.max(), result.objective.value, rtol=0, atol=1e-9)
    assert noise.delta_a is not None
    np.testing.assert_allclose(noise.delta_a.max(), result.metrics["noise-change"].value,
                               rtol=0, atol=1e-9)


def test_tuned_problem_in_python_is_the_tuned_file(tuned_noise):
    problem, result, out = tuned_noise
    tuned = railtune.tuned_problem(problem, result.damper)
    assert tuned.tuning is None and tuned.noise is problem.noise
    assert tuned.track.damper == result.damper
    read = railtune.load_problem(out)
    np.testing.assert_array_equal(railtune.receptance(tuned).values,
                                  railtune.receptance(read).values)


# -- an analysis of a file with ranges says which value it takes for each ----------------------


def _with_initial(problems_dir, tmp_path):
    """Return the noise tuning, coarse, with an ``initial`` for k2 only."""
    text = (problems_dir / NOISE).read_text()
    text = text.replace("count = 600", "count = 200").replace(
        "k2 = { min = 1e6, max = 300e6 }", "k2 = { min = 1e6, max = 300e6, initial = 9e6 }")
    path = tmp_path / "ranged.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("command", ["receptance", "decay-rate", "noise", "bloch"])
def test_every_analysis_command_says_which_value_each_range_takes(problems_dir, tmp_path,
                                                                  command, capsys):
    path = _with_initial(problems_dir, tmp_path)
    assert main([command, str(path)]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if "ranges" in line]
    assert lines == ["ranges analysed --at start: k1 = 17.32 MN/m (geometric midpoint of 1 ... "
                     "300 MN/m, no initial), k2 = 9 MN/m (initial); railtune solve tunes the "
                     "damper"]
    assert main([command, str(path), "--at", "midpoint"]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if "ranges" in line]
    assert lines == ["ranges analysed --at midpoint: k1 = 17.32 MN/m (geometric midpoint of 1 "
                     "... 300 MN/m), k2 = 17.32 MN/m (geometric midpoint of 1 ... 300 MN/m); "
                     "railtune solve tunes the damper"]


def test_at_chooses_the_damper_analysed(problems_dir, tmp_path):
    from railtune.cli.common import at_ranges

    problem = railtune.load_problem(_with_initial(problems_dir, tmp_path))
    start, _ = at_ranges(problem, "start")
    assert start is problem  # the loaded problem holds the initial values already
    midpoint, _ = at_ranges(problem, "midpoint")
    assert midpoint.track.damper == problem.tuning.midpoint()
    assert midpoint.track.damper.k2 == pytest.approx(np.sqrt(1e6 * 300e6), rel=1e-12)
    noise = railtune.rolling_noise(midpoint)
    at_start = railtune.rolling_noise(problem)
    assert not np.allclose(noise.level_a, at_start.level_a)  # k2 = 17.3 MN/m, not 9 MN/m


def test_at_on_a_calibration_file_sets_the_support_ranges(problems_dir, capsys):
    path = problems_dir / "calibration" / "site-a.toml"
    assert main(["receptance", str(path), "--at", "midpoint"]) == 0
    (line,) = [line for line in capsys.readouterr().out.splitlines() if "ranges" in line]
    assert "pad_loss_factor = 0.325 (midpoint of 0.05 ... 0.6)" in line  # linear: arithmetic
    assert "pad_stiffness = 316.2 MN/m (geometric midpoint of 50 ... 2000 MN/m)" in line
    assert line.endswith("railtune calibrate fits the support, then railtune solve tunes the "
                         "damper")


@pytest.mark.parametrize("command", ["receptance", "decay-rate", "noise", "bloch"])
def test_the_help_of_an_analysis_command_says_what_at_chooses(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--at {start,midpoint}" in text
    assert "geometric (sqrt(min*max)) for stiffnesses and masses" in text
    assert "--out-problem" in text


# -- every metric per scenario, and the objective's improvement -------------------------------


def test_the_solve_record_has_every_noise_metric_per_speed(tuned_noise):
    _, result, out = tuned_noise
    noise = railtune.rolling_noise(railtune.load_problem(out))
    per = result.to_dict()["metrics"]
    assert per["noise"]["scenarios"] == dict(zip(["80 km/h", "120 km/h", "160 km/h"],
                                                 noise.level_a.tolist(), strict=True))
    assert per["noise-change"]["scenarios"] == dict(zip(["80 km/h", "120 km/h", "160 km/h"],
                                                        noise.delta_a.tolist(), strict=True))
    for kind in ("peak", "band-level", "decay-rate"):
        assert per[kind]["value"] == max(per[kind]["scenarios"].values())  # one track
    read = type(result).from_dict(result.to_dict())
    assert read.metrics["noise"].scenarios == result.metrics["noise"].scenarios
    assert read.summary() == result.summary()


def test_the_summary_prints_the_metrics_per_speed_and_the_improvement(tuned_noise):
    _, result, out = tuned_noise
    noise = railtune.rolling_noise(railtune.load_problem(out))
    bare = float(noise.level_a_bare.max())
    assert result.objective.improvement == {"bare": pytest.approx(bare - result.objective.value,
                                                                  abs=1e-9)}
    assert result.objective.improvement_units == "dB(A)"
    lines = result.summary().splitlines()
    gain = bare - result.objective.value
    assert f"improvement of the objective over the bare track: {gain:.1f} dB(A)" in lines
    table = lines[lines.index("tuned design per scenario:") + 1:]
    assert table[0].split() == ["metric", "80", "km/h", "120", "km/h", "160", "km/h"]
    row = next(r for r in table if r.startswith("L_WA"))
    assert row.split()[-3:] == [f"{v:.1f}" for v in noise.level_a]


def test_scenarios_by_name_and_the_improvement_over_a_reference(problems_dir):
    import dataclasses

    problem = railtune.load_problem(problems_dir / "tuning" / "tune-robust-spacing.toml")
    reference = problem.tuning.midpoint()
    problem = dataclasses.replace(problem, tuning=dataclasses.replace(problem.tuning,
                                                                      reference=reference))
    result = railtune.solve(problem)
    spec = problem.tuning
    assert list(result.metrics["band-level"].scenarios) == [s.name for s in spec.scenarios]
    for scenario in spec.scenarios:
        alone = dataclasses.replace(spec, scenarios=(scenario,))
        assert result.metrics["decay-rate"].scenarios[scenario.name] == pytest.approx(
            alone.value(result.damper, "decay-rate"), rel=1e-12)
    value = result.objective.value
    assert result.objective.improvement == pytest.approx(
        {"bare": spec.value(None) - value, "reference": spec.value(reference) - value},
        abs=1e-9)
    assert result.objective.improvement["reference"] > 0  # the tuned beats the box's midpoint
    assert any(line.startswith("improvement of the objective over the bare track: ")
               and "; over the reference damper: " in line and line.endswith(" dB")
               for line in result.summary().splitlines())


def test_out_problem_is_checked_before_the_solve(problems_dir, tmp_path, capsys):
    same = str(tmp_path / "same.toml")
    assert main(["solve", str(problems_dir / NOISE), "--out", same, "--out-problem", same]) == 2
    assert "--out and --out-problem are the same file" in capsys.readouterr().err
    missing = str(tmp_path / "no" / "tuned.toml")
    assert main(["solve", str(problems_dir / NOISE), "--out-problem", missing]) == 2
    assert f"--out-problem {missing}: folder" in capsys.readouterr().err


# -- the figure and the band table of a noise solve show what it optimised ---------------------


def _energy_sum(levels):
    return 10 * np.log10(np.sum(10 ** (np.array(levels) / 10)))


def test_a_noise_solve_keeps_the_a_weighted_spectra_it_optimised(tuned_noise):
    _, result, out = tuned_noise
    bands = result.comparison.bands
    assert set(bands.sound_power_a_db) == {"bare", "start", "tuned"}
    assert bands.noise_speed_kmh == 160.0  # the loudest speed of the tuned design
    noise = railtune.rolling_noise(railtune.load_problem(out))
    np.testing.assert_allclose(_energy_sum(bands.sound_power_a_db["tuned"]),
                               result.objective.value, rtol=0, atol=1e-9)
    np.testing.assert_allclose(_energy_sum(bands.sound_power_a_db["bare"]),
                               noise.level_a_bare[-1], rtol=0, atol=1e-9)
    read = type(result).from_dict(json.loads(result.to_json()))
    assert read.comparison.bands.sound_power_a_db == bands.sound_power_a_db
    lines = result.summary().splitlines()
    header = next(line for line in lines if line.startswith("band (Hz)"))
    assert header.endswith("L_W+A bare track (dB(A))  L_W+A start (dB(A))  L_W+A tuned (dB(A))")
    assert ("L_W+A: the A-weighted sound power the noise objective sums, at 160 km/h (the tuned "
            "design's loudest speed)") in lines


def test_the_figure_of_a_noise_solve_draws_the_spectra_first(tuned_noise):
    import matplotlib.pyplot as plt

    _, result, _ = tuned_noise
    figure = result.plot()
    try:
        assert len(figure.axes) == 4
        spectra = figure.axes[0]
        assert spectra.get_ylabel() == "L_W + A (dB(A) re 1 pW)"
        labels = [t.get_text() for t in spectra.get_legend().get_texts()]
        assert labels[-1] == f"tuned: {result.objective.value:.1f} dB(A)"
        tuned = spectra.get_lines()[-1]
        np.testing.assert_allclose(tuned.get_ydata(),
                                   result.comparison.bands.sound_power_a_db["tuned"])
    finally:
        plt.close(figure)


def test_a_receptance_objective_has_no_noise_spectra(problems_dir):
    problem = railtune.load_problem(problems_dir / "tuning" / "tune-robust-spacing.toml")
    result = railtune.solve(problem)
    assert result.comparison.bands.sound_power_a_db is None
    assert "sound_power_a_db" not in result.to_dict()["comparison"]["bands"]
    import matplotlib.pyplot as plt

    figure = result.plot()
    assert len(figure.axes) == 3
    plt.close(figure)
