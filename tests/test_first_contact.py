"""First contact: outputs refused before any computing, permissions, implausible dampers."""

import os
import stat
import tomllib

import pytest
from test_solve_report import toml_text

import railtune
from railtune.cli import main
from railtune.core.checks import blocked_natural_frequencies
from railtune.problemfile import builder
from railtune.problemfile.builder import build_problem
from railtune.problemfile.plausibility import warning_lines

os.environ.setdefault("MPLBACKEND", "Agg")

COMMANDS = {  # a coarse problem file each command accepts
    "receptance": "paper-d595-damped.toml",
    "decay-rate": "paper-d595-decay-rate.toml",
    "noise": "paper-d595-noise.toml",
    "bloch": "paper-d595-infinite.toml",
    "solve": "tuning/tune-d595-band-average.toml",
}


@pytest.fixture
def no_computing(monkeypatch):
    """Make loading a problem (the first step of every computation) a test failure."""
    def fail(*_args, **_kwargs):
        raise AssertionError("the problem was loaded before the output was refused")
    monkeypatch.setattr(builder, "load_problem", fail)


def _refused(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("railtune: error: ") and err.count("\n") == 1
    assert ".tmp" not in err
    return err


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("option", ["--out", "--plot"])
def test_an_output_that_is_a_folder_is_refused_before_computing(problems_dir, tmp_path, capsys,
                                                                no_computing, command, option):
    folder = tmp_path / "results"
    folder.mkdir()
    err = _refused(capsys, [command, str(problems_dir / COMMANDS[command]), option, str(folder)])
    assert f"{option} {folder}: is a folder; give a file name, e.g. {folder}/" in err
    assert list(folder.iterdir()) == []


@pytest.mark.parametrize("command", COMMANDS)
def test_an_output_in_a_missing_or_unwritable_place_is_refused_before_computing(
        problems_dir, tmp_path, capsys, no_computing, command):
    problem = str(problems_dir / COMMANDS[command])
    missing = tmp_path / "no-such-folder" / "out.csv"
    err = _refused(capsys, [command, problem, "--out", str(missing)])
    assert f"--out {missing}: folder {missing.parent} does not exist" in err
    a_file = tmp_path / "notes.txt"
    a_file.write_text("")
    under_a_file = a_file / "plot.png"
    err = _refused(capsys, [command, problem, "--plot", str(under_a_file)])
    assert f"--plot {under_a_file}: folder {a_file} does not exist" in err


def test_an_unwritable_folder_is_refused(problems_dir, tmp_path, capsys, no_computing,
                                         monkeypatch):
    # root may write anywhere, so the test stands in for the access check itself
    real = os.access
    locked = tmp_path / "locked"
    locked.mkdir()
    monkeypatch.setattr(os, "access", lambda p, mode: False if os.fspath(p) == os.fspath(
        locked) else real(p, mode))
    err = _refused(capsys, ["receptance", str(problems_dir / COMMANDS["receptance"]), "--out",
                            str(locked / "r.csv")])
    assert f"--out {locked / 'r.csv'}: folder {locked} is not writable" in err


def test_out_and_plot_must_differ(problems_dir, tmp_path, capsys, no_computing):
    path = str(tmp_path / "r.png")
    err = _refused(capsys, ["receptance", str(problems_dir / COMMANDS["receptance"]),
                            "--out", path, "--plot", path])
    assert "--out and --plot are the same file" in err


def test_a_failed_write_names_the_users_path_not_the_temporary_file(tmp_path, monkeypatch):
    from railtune.core import files

    def refuse(path, flags, mode):
        raise PermissionError(13, "Permission denied", os.fspath(path))
    monkeypatch.setattr(files.os, "open", refuse)
    target = tmp_path / "r.csv"
    with pytest.raises(PermissionError) as info:
        files.write_text_atomic(target, "x\n")
    assert info.value.filename == str(target)


@pytest.mark.parametrize(("umask", "mode"), [(0o022, 0o644), (0o002, 0o664)])
def test_solve_outputs_have_the_permissions_of_any_new_file(problems_dir, tmp_path, umask, mode):
    text = (problems_dir / COMMANDS["solve"]).read_text()
    problem = tmp_path / "tune.toml"
    problem.write_text(text.replace("sleepers = 200", "sleepers = 30")
                       .replace("count = 381", "count = 40"))
    out, plot = tmp_path / "tuned.json", tmp_path / "tuned.png"
    old = os.umask(umask)
    try:
        assert main(["solve", str(problem), "--out", str(out), "--plot", str(plot)]) == 0
    finally:
        os.umask(old)
    for path in (out, plot):
        assert stat.S_IMODE(path.stat().st_mode) == mode
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tune.toml", "tuned.json",
                                                          "tuned.png"]


def _damped(problems_dir, **damper):
    data = tomllib.loads((problems_dir / "paper-d595-damped.toml").read_text())
    data["frequencies"]["count"] = 40
    data["damper"].update(damper)
    return data


def test_numpy_natural_frequencies_equal_the_dampers_own(problems_dir):
    for name in ("paper-d595-damped.toml", "uic60-d600-one-mass.toml"):
        damper = railtune.load_problem(problems_dir / name).track.damper
        assert blocked_natural_frequencies(damper) == pytest.approx(damper.natural_frequencies(),
                                                            rel=1e-12)
    three = railtune.load_problem(problems_dir / "tuning" / "tune-three-mass.toml").track.damper
    assert blocked_natural_frequencies(three) == pytest.approx(three.natural_frequencies(),
                                                               rel=1e-12)


def test_a_stiffness_meant_in_mn_per_m_warns_and_still_runs(problems_dir, tmp_path, capsys):
    data = _damped(problems_dir, k1=120.0, k2=120.0)  # MN/m written as N/m
    path = tmp_path / "units.toml"
    path.write_text(toml_text(data))
    assert main(["receptance", str(path)]) == 0
    captured = capsys.readouterr()
    warning = [line for line in captured.err.splitlines() if line.startswith("railtune: ")]
    assert len(warning) == 1 and warning[0].startswith(f"railtune: warning: {path}: [damper]: "
                                                       f"natural frequencies 0.572 Hz, 1.48 Hz")
    assert "a rail damper is tuned within the rolling-noise bands" in warning[0]
    assert "check the units (stiffnesses in N/m: 120 MN/m is 120e6)" in warning[0]
    assert "max " in captured.out  # the computation ran


def test_a_heavy_damper_warns(problems_dir):
    problem = build_problem(_damped(problems_dir, m1=36.5, m2=35.14), "heavy.toml")
    (warning,) = warning_lines(problem)
    assert warning == ("heavy.toml: [damper]: total mass 71.64 kg per bay is implausible for a "
                       "rail damper (more than 50 kg); check the units (masses in kg)")


def test_a_plausible_damper_and_the_bare_track_do_not_warn(problems_dir):
    assert warning_lines(build_problem(_damped(problems_dir), "paper.toml")) == []
    assert warning_lines(railtune.load_problem(problems_dir / "paper-d595-bare.toml")) == []


def test_a_tuning_file_checks_its_start_and_its_reference(problems_dir):
    data = tomllib.loads((problems_dir / COMMANDS["solve"]).read_text())
    data["damper"]["k1"] = {"min": 100.0, "max": 300.0}  # MN/m written as N/m
    data["damper"]["k2"] = {"min": 100.0, "max": 300.0}
    data["reference_damper"] = {"model": "one-mass", "m1": 80.0, "k1": 50e6, "eta1": 0.3}
    warnings = warning_lines(build_problem(data, "tune.toml"))
    assert len(warnings) == 2
    assert warnings[0].startswith("tune.toml: [damper] (free parameters at their initial values "
                                  "or midpoints): natural frequencies")
    assert warnings[1].startswith("tune.toml: [reference_damper]: total mass 80 kg per bay")
