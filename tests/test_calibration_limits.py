"""Calibration that knows its limits, on synthetic measurements of a known track.

Too few values are refused, a rank-deficient Jacobian is named with no standard error,
intervals are log-scale, parameters on a bound are flagged, and the decay-rate file's
ignored rows are named by ``decay-rate --measured`` too.  The measurements come from
:func:`test_calibration.synthetic`; the rank-deficient fit uses a measurement kind added
for the test, a static support stiffness that sees only the pad and ballast stiffness in
series.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
import tomli_w
from test_calibration import TRUE, _run, fitted, synthetic

import railtune
from railtune.calibration.measurements import MEASUREMENTS, Comparison, Measurement, TrackModel
from railtune.problemfile.builder import build_problem


def test_fewer_values_than_parameters_are_refused(tmp_path, problems_dir):
    data = synthetic(tmp_path, problems_dir, low_band=5000.0)  # one band, four parameters
    problem = build_problem(data, str(tmp_path / "cal.toml"))
    with pytest.raises(railtune.RailtuneError) as info:
        railtune.calibrate(problem)
    message = str(info.value)
    assert "1 value(s)" in message and "4 parameters" in message and "\n" not in message
    (tmp_path / "cal.toml").write_text(tomli_w.dumps(data))
    proc = _run("calibrate", "cal.toml", "--out", "fitted.toml", "--json", "fit.json",
                cwd=tmp_path)
    assert proc.returncode == 2, proc.stdout
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "1 value(s)" in proc.stderr and "4 parameters" in proc.stderr
    assert "optimal" not in proc.stdout
    assert not (tmp_path / "fitted.toml").exists() and not (tmp_path / "fit.json").exists()
    data = synthetic(tmp_path, problems_dir, receptance=True, low_band=5000.0)
    data["measurement"]["weights"] = {"receptance": 0.0}  # a kind weighing 0 tells nothing
    with pytest.raises(railtune.RailtuneError, match=r"1 value\(s\) \(decay rate 1\)"):
        railtune.calibrate(build_problem(data, str(tmp_path / "cal.toml")))


@dataclass(frozen=True)
class MeasuredStaticStiffness(Measurement):
    """Repeated measurements of the support's static stiffness, pad and ballast in series, N/m.

    It depends on the two stiffnesses only through their series combination and on
    neither loss factor, so a fit to it alone has a Jacobian of rank 1.
    """

    description: ClassVar[str] = "the static stiffness of pad and ballast in series"

    values: np.ndarray
    source: str = "<memory>"
    notes: tuple[str, ...] = ()

    @classmethod
    def read(cls, path: Path) -> MeasuredStaticStiffness:
        """Read one stiffness per line, N/m."""
        return cls(np.loadtxt(path, ndmin=1), str(path))

    def compare(self, model: TrackModel) -> Comparison:
        """Return ``20 lg(k_model / k_measured)`` per value and the model's stiffness."""
        import casadi as ca

        pad, ballast = model.values["pad_stiffness"], model.values["ballast_stiffness"]
        series = pad * ballast / (pad + ballast)
        residuals = 20 * ca.log10(series / ca.DM(self.values))
        return Comparison(residuals, series)

    def fitted(self, curve: np.ndarray) -> np.ndarray:
        """Return the model's static stiffness, N/m."""
        return np.ravel(curve)


def test_a_rank_deficient_fit_names_the_null_space_and_gives_no_standard_error(
        tmp_path, problems_dir):
    data = synthetic(tmp_path, problems_dir)
    series = TRUE["pad_stiffness"] * TRUE["ballast_stiffness"] / (
        TRUE["pad_stiffness"] + TRUE["ballast_stiffness"])
    measured = MeasuredStaticStiffness(series * np.array([0.99, 1.0, 1.01, 1.0, 1.005]))
    with MEASUREMENTS.registered("static_stiffness", MeasuredStaticStiffness):
        base = build_problem(data, str(tmp_path / "cal.toml"))
        spec = dataclasses.replace(base.calibration,
                                   measurements={"static_stiffness": measured})
        problem = dataclasses.replace(base, calibration=spec)
        result = railtune.calibrate(problem)
        record = json.loads(result.to_json())
        again = type(result).from_dict(record, result.problem)
    reasons = result.fit.not_identifiable
    assert set(reasons) == set(TRUE)  # rank 1 of 4: nothing is identifiable on its own
    assert "rank 1 of 4" in reasons["pad_stiffness"]
    assert "ballast_stiffness" in reasons["pad_stiffness"]
    assert "pad_stiffness" in reasons["ballast_stiffness"]
    assert "do not depend on it" in reasons["pad_loss_factor"]
    assert result.fit.standard_error == {} and result.fit.interval == {}
    summary = result.summary()
    assert "+-" not in summary and "95 %" not in summary
    assert summary.count("no standard error") == 4
    assert all(p["standard_error"] is None and p["interval_95"] is None and
               not p["identifiable"] for p in record["parameters"].values())
    assert again.fit.standard_error == {} and again.fit.not_identifiable == reasons
    header = result.fitted_toml().split("\n\n")[0]
    assert "interval" not in header and header.count("NOT IDENTIFIABLE") == 4
    assert ",,,no" in result.to_csv()


def test_four_high_bands_leave_the_ballast_in_the_null_space(tmp_path, problems_dir):
    """As many values as parameters, but above 2 kHz the ballast is not seen at all."""
    result = fitted(tmp_path, synthetic(tmp_path, problems_dir, 0.3, low_band=2500.0))
    reasons = result.fit.not_identifiable
    for name in ("ballast_stiffness", "ballast_loss_factor"):
        assert "rank 3 of 4" in reasons[name] and name not in result.fit.standard_error
    assert "pad_stiffness" in result.fit.standard_error
    assert all(np.isfinite(result.fit.interval["pad_stiffness"]))


def test_the_full_rank_fit_is_not_called_rank_deficient(tmp_path, problems_dir):
    result = fitted(tmp_path, synthetic(tmp_path, problems_dir, 0.3, low_band=400.0))
    assert not any("rank-deficient" in why for why in result.fit.not_identifiable.values())
    assert set(result.fit.standard_error) == set(TRUE)


def test_intervals_of_positive_parameters_are_taken_on_the_log_scale(tmp_path, problems_dir):
    """A loss factor poorly determined keeps a positive interval, symmetric in ln."""
    data = synthetic(tmp_path, problems_dir, 0.3, low_band=400.0)
    result = fitted(tmp_path, data)
    fit_ = result.fit
    for name, value in fit_.values.items():
        lo, hi = fit_.interval[name]
        assert 0 < lo < value < hi, (name, lo, value, hi)
        assert lo * hi == pytest.approx(value ** 2, rel=1e-9), name
    eta = fit_.values["ballast_loss_factor"]
    se = fit_.standard_error["ballast_loss_factor"]
    assert 1.96 * se > eta  # the old interval, eta - 1.96 se, went below zero
    assert fit_.interval["ballast_loss_factor"][1] == pytest.approx(
        eta * np.exp(1.96 * se / eta), rel=1e-12)


def test_a_parameter_ending_on_a_bound_is_flagged(tmp_path, problems_dir):
    data = synthetic(tmp_path, problems_dir)
    data["support"]["pad_stiffness"] = {"min": 50e6, "max": 300e6}  # the truth is 400 MN/m
    result = fitted(tmp_path, data)
    assert result.fit.at_bound == {"pad_stiffness": "upper"}
    assert result.fit.values["pad_stiffness"] == pytest.approx(300e6, rel=1e-3)
    assert "on a bound" in result.summary() and "pad_stiffness (upper bound)" in result.summary()
    record = json.loads(result.to_json())
    assert record["at_bound"] == {"pad_stiffness": "upper"}
    assert type(result).from_dict(record, result.problem).fit.at_bound == result.fit.at_bound
    assert "on its upper bound" in result.fitted_toml()
    inside = fitted(tmp_path, synthetic(tmp_path, problems_dir))
    assert inside.fit.at_bound == {} and "on a bound" not in inside.summary()


def test_decay_rate_measured_names_the_rows_outside_the_en_15461_bands(tmp_path,
                                                                      problems_dir):
    site = (problems_dir / "calibration" / "site-a-tdr.csv").read_text().splitlines()
    (tmp_path / "tdr.csv").write_text("\n".join([site[0], "63,9", *site[1:]]) + "\n")
    problem = problems_dir / "paper-d595-decay-rate.toml"
    proc = _run("decay-rate", str(problem), "--measured", "tdr.csv", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "note: 63 Hz is not an EN 15461 band (100-5000 Hz): ignored" in proc.stdout
