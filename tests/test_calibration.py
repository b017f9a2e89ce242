"""Calibration: fitting the track to measurements it generated, and everything a user meets.

Synthetic measurements come from railtune itself with known support parameters (the
round trip): exact data must be fitted back to 0.1 %, data with 0.3 dB of deterministic
pseudo-random error to 5 % on the pad, with 95 % intervals that cover the truth; a decay
rate without the low bands must be reported as unable to pin the ballast down.
"""

import json
import os
import subprocess
import sys
import tomllib

import numpy as np
import pytest
from conftest import ROOT

import railtune
from railtune.calibration.measurements import read_decay_rate, read_receptance
from railtune.problemfile.builder import build_problem

TRUE = {"pad_stiffness": 400e6, "pad_loss_factor": 0.2, "ballast_stiffness": 90e6,
        "ballast_loss_factor": 1.0}
RANGES = {"pad_stiffness": {"min": 50e6, "max": 2e9}, "pad_loss_factor": {"min": 0.05, "max": 0.6},
          "ballast_stiffness": {"min": 20e6, "max": 300e6},
          "ballast_loss_factor": {"min": 0.2, "max": 2.0}}


def site(problems_dir, count=300):
    """Return the site-a tables on a coarser grid (fewer lines, 140 sleepers)."""
    data = tomllib.loads((problems_dir / "calibration" / "site-a.toml").read_text())
    data["frequencies"]["count"] = count
    data["support"]["sleepers"] = 140  # the EN 15461 positions need 133
    return data


def synthetic(tmp_path, problems_dir, noise_db=0.0, low_band=100.0, receptance=False,
              count=300):
    """Write measurements of the true track to ``tmp_path``; return the calibration tables."""
    data = site(problems_dir, count)
    true = {k: v for k, v in data.items() if k not in ("measurement", "objective", "noise",
                                                       "damper")}
    true["support"] = {**data["support"], **TRUE}
    problem = build_problem(true, str(tmp_path / "true.toml"))
    rng = np.random.default_rng(11)
    tdr = railtune.decay_rate(problem)
    rows = ["band_hz,decay_rate_db_per_m"]
    for band, rate in zip(tdr.band, tdr.decay_rate, strict=True):
        if low_band <= band <= 5000:
            rows.append(f"{band:g},{rate * 10 ** (noise_db * rng.standard_normal() / 10):.12g}")
    (tmp_path / "tdr.csv").write_text("\n".join(rows) + "\n")
    data["measurement"] = {"decay_rate": "tdr.csv"}
    if receptance:
        f = np.geomspace(100.0, 2000.0, 120)
        alpha = problem.track.receptance(f, problem.force_x, np.array([problem.force_x]))[:, 0]
        alpha = alpha * 10 ** (noise_db * rng.standard_normal(f.size) / 20) * np.exp(
            1j * noise_db / 8.686 * rng.standard_normal(f.size))
        (tmp_path / "hammer.csv").write_text(
            "frequency_hz,receptance_re,receptance_im\n"
            + "".join(f"{x:.17g},{a.real:.17g},{a.imag:.17g}\n"
                      for x, a in zip(f, alpha, strict=True)))
        data["measurement"]["receptance"] = "hammer.csv"
    data["support"].update(RANGES)
    return data


def fitted(tmp_path, data):
    return railtune.calibrate(build_problem(data, str(tmp_path / "cal.toml")))


def test_exact_data_are_fitted_back_to_a_thousandth(tmp_path, problems_dir):
    result = fitted(tmp_path, synthetic(tmp_path, problems_dir, receptance=True))
    assert result.converged
    for name, value in TRUE.items():
        assert result.fit.values[name] == pytest.approx(value, rel=1e-3), name
    assert max(result.fit.rms_db.values()) < 1e-3  # dB
    support = result.problem.track.support
    assert support.pad_stiffness == pytest.approx(TRUE["pad_stiffness"], rel=1e-3)
    assert result.problem.calibration is None


@pytest.mark.parametrize("receptance", [False, True], ids=["decay-rate", "with-receptance"])
def test_noisy_data_fit_the_pad_to_5_percent_and_the_intervals_cover_the_truth(
        tmp_path, problems_dir, receptance):
    result = fitted(tmp_path, synthetic(tmp_path, problems_dir, 0.3, receptance=receptance))
    fit = result.fit
    for name in ("pad_stiffness", "pad_loss_factor"):
        assert fit.values[name] == pytest.approx(TRUE[name], rel=0.05), name
    for name, value in TRUE.items():
        lo, hi = fit.interval[name]
        assert lo <= value <= hi, (name, lo, value, hi)
    assert 0.1 < fit.rms_db["decay_rate"] < 0.5  # the 0.3 dB put in, less what the fit absorbs
    assert fit.not_identifiable == {}


def test_a_decay_rate_without_the_low_bands_cannot_pin_the_ballast_down(tmp_path,
                                                                       problems_dir):
    result = fitted(tmp_path, synthetic(tmp_path, problems_dir, 0.3, low_band=400.0))
    reasons = result.fit.not_identifiable
    assert set(reasons) >= {"ballast_stiffness", "ballast_loss_factor"}
    assert "pad_stiffness" not in reasons
    assert all("range" in why or "correlated" in why for why in reasons.values())
    record = result.to_dict()["parameters"]
    assert record["ballast_stiffness"]["identifiable"] is False
    assert record["pad_stiffness"]["identifiable"] is True


def test_the_fitted_file_is_a_problem_file_that_solve_tunes(tmp_path, problems_dir):
    data = synthetic(tmp_path, problems_dir)
    result = fitted(tmp_path, data)
    out = tmp_path / "elsewhere" / "fitted.toml"
    out.parent.mkdir()
    text = result.fitted_toml(out)
    assert text.startswith("# Fitted by railtune calibrate")
    reloaded = railtune.load_problem(out)
    assert reloaded.calibration is None
    assert reloaded.track.support == result.problem.track.support
    assert reloaded.tuning is not None and len(reloaded.tuning.scenarios) == 3  # the speeds
    written = tomllib.loads(out.read_text())
    assert "measurement" not in written and written["support"]["sleeper_mass"] == 150.0
    with pytest.raises(railtune.RailtuneError, match="calibrate first"):
        railtune.solve(build_problem(data, str(tmp_path / "cal.toml")))


def test_uff_58_accelerance_is_read_as_receptance(tmp_path):
    import pyuff

    f = np.linspace(50.0, 500.0, 10)
    receptance = 1e-9 / (1 + 1j * f / 200)
    accelerance = -(2 * np.pi * f) ** 2 * receptance
    path = tmp_path / "hammer.uff"
    dataset = pyuff.prepare_58(func_type=4, rsp_node=1, rsp_dir=3, ref_node=1, ref_dir=3,
                               ordinate_spec_data_type=12, orddenom_spec_data_type=13,
                               abscissa_spec_data_type=18, data=accelerance, x=f,
                               id1="hammer test", binary=0)
    pyuff.UFF(str(path)).write_sets([dataset], mode="overwrite")
    measured = read_receptance(path)
    np.testing.assert_allclose(measured.values, receptance, rtol=1e-6)
    np.testing.assert_allclose(measured.frequency, f)
    wrong = tmp_path / "wrong.uff"
    other = pyuff.prepare_58(func_type=1, rsp_node=1, rsp_dir=3, ref_node=1, ref_dir=3,
                             ordinate_spec_data_type=12, orddenom_spec_data_type=13,
                             abscissa_spec_data_type=17, data=accelerance.real, x=f, binary=0)
    pyuff.UFF(str(wrong)).write_sets([other], mode="overwrite")
    with pytest.raises(railtune.RailtuneError, match="no dataset 58 frequency response"):
        read_receptance(wrong)


@pytest.mark.parametrize(("name", "text", "words"), [
    ("tdr.csv", "band,rate\n100,5\n", ["header band_hz,decay_rate_db_per_m"]),
    ("tdr.csv", "band_hz,decay_rate_db_per_m\n100,5\n125,\n", ["125 Hz band has no value"]),
    ("tdr.csv", "band_hz,decay_rate_db_per_m\n100,5\n125,-1\n", ["125 Hz", "> 0"]),
    ("tdr.csv", "band_hz,decay_rate_db_per_m\n100,5\n100,6\n", ["given twice"]),
    ("tdr.csv", "band_hz,decay_rate_db_per_m\n50,5\n", ["no EN 15461 band"]),
    ("hammer.csv", "f,re,im\n100,1,2\n", ["header frequency_hz,receptance_re"]),
    ("hammer.csv", "frequency_hz,magnitude_db\n200,-170\n100,-171\n", ["strictly increasing"]),
])
def test_bad_measurement_files_are_one_line_naming_the_file(tmp_path, name, text, words):
    path = tmp_path / name
    path.write_text(text)
    read = read_decay_rate if name.startswith("tdr") else read_receptance
    with pytest.raises(railtune.RailtuneError) as info:
        read(path)
    message = str(info.value)
    assert str(path) in message and "\n" not in message
    for word in words:
        assert word in message


def test_decay_rows_of_other_bands_are_ignored_with_a_note(tmp_path):
    path = tmp_path / "tdr.csv"
    path.write_text("band_hz,decay_rate_db_per_m\n63,9\n100,5\n6300,1\n")
    measured = read_decay_rate(path)
    assert measured.band.tolist() == [100.0]
    assert len(measured.notes) == 2 and "63 Hz is not an EN 15461 band" in measured.notes[0]


@pytest.mark.parametrize(("edit", "words"), [
    (lambda d: d["measurement"].update(decay_rate="missing.csv"),
     ["[measurement] decay_rate", "missing.csv", "not found"]),
    (lambda d: d["rail"].update(loss_factor={"min": 0.01, "max": 0.1}),
     ["[rail] loss_factor", "only [damper] parameters", "[support] parameters"]),
    (lambda d: d.pop("measurement"), ["[support] pad_stiffness", "a range", "[measurement]"]),
    (lambda d: d["support"].update(pad_stiffness=4e8, pad_loss_factor=0.2,
                                   ballast_stiffness=9e7, ballast_loss_factor=1.0),
     ["[measurement]", "need something to fit"]),
    (lambda d: d["measurement"].update(weights={"tdr": 1.0}), ["weights.tdr", "unknown kind"]),
    (lambda d: d["measurement"].update(weights={"decay_rate": -1.0}), [">= 0"]),
    (lambda d: d["measurement"].update(track="damped"), ["[measurement] track", "bare"]),
])
def test_bad_calibration_files_name_the_key(tmp_path, problems_dir, edit, words):
    data = synthetic(tmp_path, problems_dir)
    edit(data)
    with pytest.raises(railtune.RailtuneError) as info:
        build_problem(data, str(tmp_path / "cal.toml"))
    message = str(info.value)
    assert "\n" not in message
    for word in words:
        assert word in message


def _run(*args, cwd):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "railtune", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


def test_command_line_calibrates_and_writes_its_files(tmp_path, problems_dir):
    import tomli_w

    data = synthetic(tmp_path, problems_dir, 0.3, low_band=400.0)
    (tmp_path / "cal.toml").write_text(tomli_w.dumps(data))
    proc = _run("calibrate", "cal.toml", "--out", "fitted.toml", "--json", "fit.json",
                "--plot", "fit.png", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "pad_stiffness = " in out and "MN/m" in out and "95 %" in out
    assert "not identifiable from these data: ballast_stiffness" in out
    record = json.loads((tmp_path / "fit.json").read_text())
    assert record["parameters"]["pad_stiffness"]["units"] == "N/m"
    assert (tmp_path / "fit.png").stat().st_size > 0
    assert railtune.load_problem(tmp_path / "fitted.toml").calibration is None
    refused = _run("solve", "cal.toml", cwd=tmp_path)
    assert refused.returncode == 2 and "calibrate first" in refused.stderr
    assert refused.stderr.count("\n") == 1 and "Traceback" not in refused.stderr


def test_command_line_bad_measurement_writes_nothing(tmp_path, problems_dir):
    import tomli_w

    data = synthetic(tmp_path, problems_dir)
    (tmp_path / "tdr.csv").write_text("band_hz,decay_rate_db_per_m\n100,0\n")
    (tmp_path / "cal.toml").write_text(tomli_w.dumps(data))
    proc = _run("calibrate", "cal.toml", "--out", "fitted.toml", cwd=tmp_path)
    assert proc.returncode == 2 and "tdr.csv" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "fitted.toml").exists()


def test_shipped_example_calibrates(problems_dir):
    problem = railtune.load_problem(problems_dir / "calibration" / "site-a.toml")
    assert problem.calibration.names == tuple(TRUE)
    result = railtune.calibrate(problem)
    for name in ("pad_stiffness", "pad_loss_factor"):
        assert result.fit.values[name] == pytest.approx(TRUE[name], rel=0.05)
    assert os.path.basename(result.source) == "site-a.toml"


def test_hybrid_decay_rate_adds_the_models_damper_increment(problems_dir):
    from railtune.calibration.hybrid import HYBRID_HEADER, hybrid_decay_rate

    problem = railtune.load_problem(problems_dir / "paper-d595-decay-rate.toml")
    bare = railtune.decay_rate(problem.case.with_damper(None))
    damped = railtune.decay_rate(problem)
    keep = (bare.band >= 100) & (bare.band <= 5000)
    site = bare.decay_rate[keep] + 1.5  # a site 1.5 dB/m better damped than the model
    from railtune.calibration.measurements import MeasuredDecayRate

    measured = MeasuredDecayRate(bare.band[keep], site, "site")
    result = hybrid_decay_rate(measured, damped, bare)
    np.testing.assert_allclose(result.hybrid, damped.decay_rate[keep] + 1.5, rtol=1e-12)
    assert result.to_csv().splitlines()[0] == ",".join(HYBRID_HEADER)
    with pytest.raises(railtune.RailtuneError, match="the problem needs a damper"):
        hybrid_decay_rate(measured, bare, None)


def test_decay_rate_command_reports_the_hybrid_prediction(tmp_path, problems_dir):
    import csv

    measured = problems_dir / "calibration" / "site-a-tdr.csv"
    problem = problems_dir / "paper-d595-decay-rate.toml"
    proc = _run("decay-rate", str(problem), "--measured", str(measured), "--out", "tdr.csv",
                cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "measured_bare  hybrid" in proc.stdout
    rows = list(csv.DictReader((tmp_path / "tdr.csv").open()))
    site = {float(r["band_hz"]): float(r["decay_rate_db_per_m"])
            for r in csv.DictReader(measured.open())}
    for row in rows:
        band = float(row["band_hz"])
        if band in site:
            expected = (site[band] + float(row["decay_rate_db_per_m"])
                        - float(row["decay_rate_bare_db_per_m"]))
            assert float(row["hybrid_db_per_m"]) == pytest.approx(expected, abs=2e-6)
        else:
            assert row["hybrid_db_per_m"] == ""
    missing = _run("decay-rate", str(problem), "--measured", "nothere.csv", "--out", "x.csv",
                   cwd=tmp_path)
    assert missing.returncode == 2 and "nothere.csv: not found" in missing.stderr
    assert not (tmp_path / "x.csv").exists()


def test_the_sleeper_mass_can_be_fitted_too(tmp_path, problems_dir):
    """Five parameters: with a receptance the sleeper mass comes out within 2 %."""
    data = synthetic(tmp_path, problems_dir, 0.3, receptance=True)
    data["support"]["sleeper_mass"] = {"min": 80.0, "max": 250.0}
    fit = fitted(tmp_path, data).fit
    assert fit.values["sleeper_mass"] == pytest.approx(150.0, rel=0.02)
    truth = {**TRUE, "sleeper_mass": 150.0}
    for name, value in truth.items():
        lo, hi = fit.interval[name]
        assert lo <= value <= hi, (name, lo, value, hi)
    assert fit.not_identifiable == {}


@pytest.mark.parametrize(("edit", "words"), [
    (lambda d: d["support"].update(sleepers=100),
     ["[support] sleepers = 100", "EN 15461 positions", "add sleepers"]),
    (lambda d: d["frequencies"].update(max=3000.0),
     ["[frequencies] max = 3000.0", "band holds no line of the frequency grid 88-3000 Hz",
      "widen the grid"]),
])
def test_a_measurement_the_model_cannot_match_names_the_file_key_and_value(
        tmp_path, problems_dir, edit, words):
    """The fit's domain errors carry the field they refuse; the file names it in its words."""
    data = synthetic(tmp_path, problems_dir)
    for name in ("objective", "noise", "damper"):  # only the calibration reads the track
        data.pop(name)
    edit(data)
    problem = build_problem(data, str(tmp_path / "cal.toml"))
    with pytest.raises(railtune.RailtuneError) as info:
        railtune.calibrate(problem)
    message = str(info.value)
    assert message.startswith(str(tmp_path / "cal.toml")) and "\n" not in message
    for word in words:
        assert word in message
