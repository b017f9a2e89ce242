"""The command line: outputs, help, and bad input (one line, exit status 2)."""

import csv
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT

import railtune
from railtune.cli import main

os.environ.setdefault("MPLBACKEND", "Agg")


def _small(problems_dir, tmp_path, name="paper-d595-damped", **replace):
    text = (problems_dir / f"{name}.toml").read_text()
    text = text.replace("count = 1951", "count = 40")
    for old, new in replace.items():
        text = text.replace(old, new)
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def test_receptance_csv_and_plot(problems_dir, tmp_path, capsys):
    problem_file = _small(problems_dir, tmp_path, "paper-d595-over-sleeper")
    out, plot = tmp_path / "r.csv", tmp_path / "r.png"
    assert main(["receptance", str(problem_file), "--out", str(out), "--plot", str(plot)]) == 0
    assert "PPR" in capsys.readouterr().out
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["frequency_hz", "x_m", "receptance_re", "receptance_im", "magnitude_db"]
    assert len(rows) == 1 + 40 * 4
    problem = railtune.load_problem(problem_file)
    expected = railtune.receptance(problem).values
    got = np.array([float(r[2]) + 1j * float(r[3]) for r in rows[1:]]).reshape(40, 4)
    np.testing.assert_allclose(got, expected, rtol=1e-9)
    db = np.array([float(r[4]) for r in rows[1:]]).reshape(40, 4)
    np.testing.assert_allclose(db, 20 * np.log10(np.abs(expected)), atol=1e-5)
    assert plot.stat().st_size > 10_000


def test_decay_rate_csv(problems_dir, tmp_path):
    problem_file = _small(problems_dir, tmp_path, "paper-d595-decay-rate",
                          **{"count = 1500": "count = 200"})
    out, plot = tmp_path / "tdr.csv", tmp_path / "tdr.png"
    assert main(["decay-rate", str(problem_file), "--out", str(out), "--plot", str(plot)]) == 0
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["band_hz", "decay_rate_db_per_m", "iso3095_vertical_limit_db_per_m",
                       "decay_rate_bare_db_per_m"]
    bands = [float(r[0]) for r in rows[1:]]
    assert bands[0] == 100 and bands[-1] == 5000 and len(bands) == 18
    limits = {float(r[0]): r[2] for r in rows[1:]}
    assert limits[200.0] == "" and limits[250.0] == "2.00" and limits[800.0] == "2.19"
    assert plot.exists()


@pytest.mark.parametrize("command", ["receptance", "decay-rate"])
def test_help_explains_every_option(command, capsys):
    with pytest.raises(SystemExit) as info:
        main([command, "--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    for option in ("--out", "--plot"):
        assert option in text
    assert "FILE.toml" in text


def test_bad_value_exits_2_with_one_line_and_no_output(problems_dir, tmp_path, capsys):
    problem_file = _small(problems_dir, tmp_path, **{"pad_stiffness = 120e6":
                                                      "pad_stiffness = -1e6"})
    out = tmp_path / "r.csv"
    assert main(["receptance", str(problem_file), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert "[support] pad_stiffness = -1000000.0" in err and str(problem_file) in err
    assert not out.exists()


def test_track_too_short_for_decay_rate(problems_dir, tmp_path, capsys):
    problem_file = _small(problems_dir, tmp_path, **{"sleepers = 200": "sleepers = 60"})
    out = tmp_path / "tdr.csv"
    assert main(["decay-rate", str(problem_file), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "[support] sleepers = 60" in err and "at least 133 sleepers" in err
    assert not out.exists()


def test_unwritable_output_is_refused_before_computing(problems_dir, tmp_path, capsys):
    problem_file = _small(problems_dir, tmp_path)
    out = tmp_path / "r.csv"
    code = main(["receptance", str(problem_file), "--out", str(out),
                 "--plot", str(tmp_path / "missing" / "r.png")])
    assert code == 2
    assert "does not exist" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(("command", "option", "name", "allowed"), [
    ("receptance", "--out", "r.json", ".csv"), ("noise", "--out", "n.txt", ".csv"),
    ("solve", "--out", "tuned.csv", ".json"), ("calibrate", "--out", "fit.json", ".toml"),
    ("calibrate", "--json", "fit.toml", ".json")])
def test_an_output_whose_suffix_is_not_its_format_is_refused(problems_dir, tmp_path, capsys,
                                                             command, option, name, allowed):
    out = tmp_path / name
    assert main([command, str(problems_dir / "paper-d595-bare.toml"), option, str(out)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert f"{option} {out}:" in line and f"ending in {allowed}" in line
    assert not out.exists()


def test_installed_command_has_no_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[rail]\npreset = "UIC60"\n')
    proc = subprocess.run([sys.executable, "-m", "railtune", "receptance", str(bad)],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.startswith("railtune: error: ") and proc.stderr.count("\n") == 1


def _small_tuning(problems_dir, tmp_path, **replace):
    text = (problems_dir / "tuning" / "tune-d595-band-average.toml").read_text()
    text = text.replace("sleepers = 200", "sleepers = 30").replace("count = 381", "count = 40")
    for old, new in replace.items():
        text = text.replace(old, new)
    path = tmp_path / "tune.toml"
    path.write_text(text)
    return path


def test_solve_json_and_plot(problems_dir, tmp_path, capsys):
    import json

    problem_file = _small_tuning(problems_dir, tmp_path)
    out, plot = tmp_path / "result.json", tmp_path / "tuned.png"
    assert main(["solve", str(problem_file), "--out", str(out), "--plot", str(plot)]) == 0
    text = capsys.readouterr().out
    assert "optimal" in text
    # the damper's own parameters, with the units of the plausibility table
    assert "damper: m1 = 3.65 kg, m2 = 3.514 kg, k1 = " in text and " MN/m, eta1 = 0.35," in text
    data = json.loads(out.read_text())
    assert data["status"] == "optimal" and data["objective"]["kind"] == "band-average"
    assert data["converged"] is True
    assert data["damper"]["model"] == "two-mass" and data["damper"]["mounting"] == "m1-on-rail"
    assert data["start"]["source"] == "relaxation"
    assert data["objective"]["value"] <= data["start"]["objective"] * (1 + 1e-9)
    spec = railtune.load_problem(problem_file).tuning
    tuned = spec.damper({k: data["damper"][k] for k in spec.names})
    assert spec.value(tuned) == pytest.approx(data["objective"]["value"], rel=1e-9)
    assert plot.stat().st_size > 10_000


@pytest.mark.parametrize(("replace", "words"), [
    ({"k1 = { min = 1e6, max = 300e6 }": "k1 = { min = 3e8, max = 1e6 }"}, "[damper] k1.min"),
    ({"band = [100.0, 2000.0]": "band = [3000.0, 4000.0]"}, "[objective] band"),
])
def test_solve_bad_input_exits_2(problems_dir, tmp_path, capsys, replace, words):
    problem_file = _small_tuning(problems_dir, tmp_path, **replace)
    out = tmp_path / "result.json"
    assert main(["solve", str(problem_file), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1 and not out.exists()


def test_solve_refuses_a_problem_without_design_variables(problems_dir, capsys):
    assert main(["solve", str(problems_dir / "paper-d595-damped.toml")]) == 2
    assert "nothing to tune" in capsys.readouterr().err


def test_bloch_csv_and_plot(problems_dir, tmp_path, capsys):
    text = (problems_dir / "paper-d595-infinite.toml").read_text().replace(
        "count = 1951", "count = 40")
    problem_file = tmp_path / "inf.toml"
    problem_file.write_text(text)
    out, plot = tmp_path / "b.csv", tmp_path / "b.png"
    assert main(["bloch", str(problem_file), "--out", str(out), "--plot", str(plot)]) == 0
    assert "decay" in capsys.readouterr().out
    rows = list(csv.reader(out.open()))
    assert rows[0][0] == "frequency_hz" and rows[0][-1] == "decay_db_per_m"
    assert len(rows) == 1 + 2 * 40
    decay = np.array([float(r[-1]) for r in rows[1:]]).reshape(40, 2)
    assert np.all(decay > 0) and np.all(decay[:, 0] <= decay[:, 1])
    assert plot.stat().st_size > 10_000


def test_solve_that_does_not_converge_warns_exits_1_and_still_writes(problems_dir, tmp_path,
                                                                    capsys):
    import json

    problem_file = _small_tuning(problems_dir, tmp_path)
    problem_file.write_text(problem_file.read_text() + '\n[solver]\nmax_iter = 1\n')
    out, plot = tmp_path / "result.json", tmp_path / "tuned.png"
    assert main(["solve", str(problem_file), "--out", str(out), "--plot", str(plot)]) == 1
    captured = capsys.readouterr()
    assert "iteration-limit after 1 IPOPT iterations" in captured.out
    warning = [line for line in captured.err.splitlines() if line.startswith("railtune: ")]
    assert len(warning) == 1 and warning[0].startswith("railtune: warning: tune-d595-band-")
    assert "did not converge (IPOPT status Maximum_Iterations_Exceeded" in warning[0]
    assert warning[0].endswith("the result is IPOPT's last iterate")
    data = json.loads(out.read_text())
    assert data["status"] == "iteration-limit" and data["converged"] is False
    assert data["solver"]["ipopt_status"] == "Maximum_Iterations_Exceeded"
    assert plot.stat().st_size > 10_000


def test_outputs_have_the_permissions_of_any_new_file(problems_dir, tmp_path):
    problem_file = _small(problems_dir, tmp_path)
    out, plot = tmp_path / "r.csv", tmp_path / "r.png"
    old = os.umask(0o022)
    try:
        assert main(["receptance", str(problem_file), "--out", str(out),
                     "--plot", str(plot)]) == 0
    finally:
        os.umask(old)
    assert oct(out.stat().st_mode & 0o777) == oct(0o644)
    assert oct(plot.stat().st_mode & 0o777) == oct(0o644)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "paper-d595-damped.toml", "r.csv", "r.png"]  # no temporary file left behind


def test_plot_commands_select_agg_and_the_library_does_not(problems_dir, tmp_path):
    """The command line selects Agg itself; ``railtune`` alone keeps the caller's backend."""
    problem_file = _small(problems_dir, tmp_path)
    code = (
        "import matplotlib, sys\n"
        "matplotlib.use('svg')\n"
        "import railtune\n"
        "from railtune.cli import main\n"
        f"problem = railtune.load_problem({str(problem_file)!r})\n"
        "railtune.receptance(problem).plot()\n"
        "print(matplotlib.get_backend())\n"
        f"main(['receptance', {str(problem_file)!r}, '--plot', {str(tmp_path / 'r.png')!r}])\n"
        "print(matplotlib.get_backend())\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, env=env, cwd=tmp_path)
    lines = proc.stdout.split()
    assert lines[0] == "svg" and lines[-1].lower() == "agg"
