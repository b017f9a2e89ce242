"""``railtune noise``: outputs and totals, and bad input (one line, exit status 2, no file)."""

import csv
import json
import os
import subprocess
import sys

import pytest
from conftest import ROOT

import railtune
from railtune.cli import main

os.environ.setdefault("MPLBACKEND", "Agg")


def _problem(problems_dir, tmp_path, noise=None, drop=(), frequencies=None):
    """Write a small copy of paper-d595-noise.toml with ``[noise]`` keys replaced."""
    lines = (problems_dir / "paper-d595-noise.toml").read_text().splitlines()
    out, section = [], None
    for line in lines:
        if line.startswith("["):
            section = line.split("]")[0].strip("[")
        key = line.split("=")[0].strip()
        if section == "frequencies" and key == "count":
            line = "count = 240"
        if section == "frequencies" and frequencies and key in frequencies:
            line = f"{key} = {frequencies[key]}"
        if section == "noise" and (key in drop or (noise and key in noise)):
            continue
        out.append(line)
        if line == "[noise]" and noise:
            out.extend(f"{k} = {v}" for k, v in noise.items())
    if "noise" in drop:
        out = out[:out.index("[noise]")]
    path = tmp_path / "case.toml"
    path.write_text("\n".join(out) + "\n")
    return path


def test_noise_writes_csv_and_plot_and_prints_the_totals(problems_dir, tmp_path, capsys):
    path = _problem(problems_dir, tmp_path, noise={"speed": "[80.0, 120.0]",
                                                   "rail_share": 0.5})
    out, plot = tmp_path / "noise.csv", tmp_path / "noise.png"
    assert main(["noise", str(path), "--out", str(out), "--plot", str(plot)]) == 0
    text = capsys.readouterr().out.splitlines()
    result = railtune.rolling_noise(railtune.load_problem(path))
    assert text[0].startswith("paper-d595-noise: rolling noise of the rail, bands 125-5000 Hz")
    for s, speed in enumerate((80, 120)):
        assert text[1 + s] == (
            f"{speed} km/h: L_WA bare {result.level_a_bare[s]:.1f} dB(A), with damper "
            f"{result.level_a[s]:.1f} dB(A), change {result.delta_a[s]:+.2f} dB(A); total "
            f"rolling noise (rail share 0.5) {result.total_change[s]:+.2f} dB(A)")
        assert result.delta_a[s] < result.total_change[s] < 0
    assert text[-2:] == [f"wrote {out}", f"wrote {plot}"]
    rows = list(csv.reader(out.open()))
    assert rows[0][:2] == ["speed_kmh", "band_hz"] and rows[0][-1] == "sound_power_bare_db"
    assert len(rows) == 1 + 2 * 17
    assert out.read_text() == result.to_csv()
    assert plot.stat().st_size > 10_000


def test_noise_help_explains_the_options(capsys):
    with pytest.raises(SystemExit) as info:
        main(["noise", "--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    assert "--out" in text and "--plot" in text and "FILE.toml" in text and "L_WA" in text


def _csv(tmp_path, name, text):
    (tmp_path / name).write_text(text)
    return f'"{name}"'


BAD = [
    # (what, [noise] keys to set, keys to drop, words the message must contain)
    ("zero speed", {"speed": 0}, (), ["[noise] speed = 0", "must be > 0 km/h"]),
    ("negative speed in a list", {"speed": "[80.0, -5.0]"}, (),
     ["[noise] speed[1] = -5.0", "must be > 0 km/h"]),
    ("no speed", {"speed": "[]"}, (), ["[noise] speed = []", "at least one number"]),
    ("missing speed", None, ("speed",), ["[noise] speed is missing"]),
    ("missing roughness file", {"roughness": '"none.csv"'}, (),
     ["[noise] roughness = 'none.csv'", "none.csv: not found", "'iso3095-limit'"]),
    ("share above 1", {"rail_share": 1.5}, (), ["[noise] rail_share = 1.5",
                                                "must lie between 0 and 1"]),
    ("negative share", {"rail_share": -0.1}, (), ["[noise] rail_share = -0.1", "must be >= 0"]),
    ("unknown key", {"spead": 80.0}, (), ["[noise] spead = 80.0", "unknown key",
                                          "did you mean 'speed'?"]),
    ("parameter of another filter", {"contact_filter": '"none"'}, (),
     ["[noise] contact_half_length = 0.006", "is a parameter of contact_filter = "
      "'incoherent-patch' or 'coherent-patch', not of 'none'"]),
    ("unknown radiation model", {"radiation_ratio": '"sphere"'}, (),
     ["[noise] radiation_ratio = 'sphere'", 'must be a number or "cylinder"']),
    ("string band", {"band": '"all"'}, (), ["[noise] band = 'all'", "[f_low, f_high] in Hz"]),
    ("speed beyond the spectrum", {"speed": 190.0}, (),
     ["[noise]", "at 190 km/h the 125 Hz band sees 0.4192 m", "0.00315-0.4 m"]),
]


@pytest.mark.parametrize("what, noise, drop, words", BAD, ids=[b[0] for b in BAD])
def test_bad_noise_input_exits_2_with_one_line_and_writes_nothing(problems_dir, tmp_path,
                                                                  capsys, what, noise, drop,
                                                                  words):
    path = _problem(problems_dir, tmp_path, noise=noise, drop=drop)
    _assert_refused(path, tmp_path, capsys, words)


def _assert_refused(path, tmp_path, capsys, words):
    out, plot = tmp_path / "noise.csv", tmp_path / "noise.png"
    assert main(["noise", str(path), "--out", str(out), "--plot", str(plot)]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err and captured.out == ""
    assert err.startswith(f"railtune: error: {path}")
    for word in words:
        assert word in err, (word, err)
    assert not out.exists() and not plot.exists()


@pytest.mark.parametrize("what, text, words", [
    ("unsorted", "wavelength_m,level_db\n0.4,1.0\n0.1,2.0\n0.2,3.0\n0.003,0.0\n",
     ["strictly increasing or decreasing"]),
    ("unreadable", None, ["cannot be read"]),
    ("not covering a band", "wavelength_m,level_db\n0.1,1.0\n0.003,-10.0\n",
     ["covers wavelengths 0.003-0.1 m", "at 80 km/h the 125 Hz band sees 0.1765 m"]),
    ("non-finite", "wavelength_m,level_db\n0.4,1.0\n0.003,nan\n", ["row 3", "finite"]),
])
def test_bad_roughness_file_exits_2(problems_dir, tmp_path, capsys, what, text, words):
    csv_path = tmp_path / "rough.csv"
    if text is None:
        csv_path.write_bytes(b"\xff\xfe\x00\x9c\x81")
    else:
        csv_path.write_text(text)
    path = _problem(problems_dir, tmp_path, noise={"roughness": '"rough.csv"'})
    _assert_refused(path, tmp_path, capsys, [str(csv_path), *words])


def test_roughness_csv_is_read_relative_to_the_problem_file(problems_dir, tmp_path, capsys):
    (tmp_path / "spectra").mkdir()
    (tmp_path / "spectra" / "flat.csv").write_text("wavelength_m,level_db\n1.0,0.0\n0.001,0.0\n")
    path = _problem(problems_dir, tmp_path, noise={"roughness": '"spectra/flat.csv"',
                                                   "band": "[100.0, 5000.0]"})
    os.chdir(problems_dir)  # not the problem file's folder
    try:
        assert main(["noise", str(path)]) == 0
    finally:
        os.chdir(ROOT)
    assert "roughness " + str(tmp_path / "spectra" / "flat.csv") in capsys.readouterr().out


def test_grid_that_misses_a_band_is_refused(problems_dir, tmp_path, capsys):
    path = _problem(problems_dir, tmp_path, frequencies={"min": 120.0})
    _assert_refused(path, tmp_path, capsys, [
        "[frequencies] min = 120.0", "the frequency grid 120-5660 Hz does not cover the "
        "125 Hz band, 111.36-140.31 Hz", "set the grid's min <= 111.36 Hz"])


def test_grid_edge_message_names_band_and_grid(problems_dir, tmp_path, capsys):
    path = _problem(problems_dir, tmp_path, frequencies={"max": 5000.0})
    _assert_refused(path, tmp_path, capsys, [
        "the frequency grid 88-5000 Hz does not cover the 5000 Hz band, 4489.85-5656.85 Hz",
        "max >= 5656.85 Hz"])


def test_problem_without_noise_says_what_to_add(problems_dir, tmp_path, capsys):
    path = _problem(problems_dir, tmp_path, drop=("noise",))
    _assert_refused(path, tmp_path, capsys, [
        "[noise] speed is missing: there is no rolling-noise spec to compute with: give one, "
        "with at least the train speed in km/h (100.0, say; every other parameter has a "
        "default)"])


def test_bad_output_folder_is_refused_before_computing(problems_dir, tmp_path, capsys):
    path = _problem(problems_dir, tmp_path)
    assert main(["noise", str(path), "--out", str(tmp_path / "no" / "n.csv")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_noise_loads_no_solver():
    code = ("import json, sys\nfrom railtune.cli import main\n"
            "status = main(sys.argv[1:])\nprint(json.dumps(sorted(sys.modules)))")
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, "-c", code, "noise",
                           str(ROOT / "problems" / "paper-d595-noise.toml")], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    modules = set(json.loads(proc.stdout.strip().splitlines()[-1]))
    assert not modules & {"casadi", "cvxpy", "clarabel", "matplotlib", "dask"}
