"""A measurement kind added from outside: one class and one registry entry, end to end.

The kind is a measured point accelerance (m/s^2 per N, complex), which railtune does not
ship.  Registered with ``MEASUREMENTS.registered``, it is a key of the problem file's
measurements and a weight; a calibration to accelerances that railtune computed with known
support parameters must give those parameters back.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

import railtune
from railtune.calibration.measurements import MEASUREMENTS, Comparison, Measurement, TrackModel
from railtune.problemfile.builder import build_problem
from railtune.problemfile.schema import measurement_keys

TRUE = {"pad_stiffness": 400e6, "pad_loss_factor": 0.2, "ballast_stiffness": 90e6,
        "ballast_loss_factor": 1.0}
RANGES = {"pad_stiffness": {"min": 50e6, "max": 2e9}, "pad_loss_factor": {"min": 0.05, "max": 0.6},
          "ballast_stiffness": {"min": 20e6, "max": 300e6},
          "ballast_loss_factor": {"min": 0.2, "max": 2.0}}
HEADER = ["frequency_hz", "accelerance_re", "accelerance_im"]


@dataclass(frozen=True)
class MeasuredAccelerance(Measurement):
    """A point accelerance ``-omega^2 alpha`` at the force point, m/s^2/N."""

    description: ClassVar[str] = "a measured point accelerance, CSV " + ",".join(HEADER)

    frequency: np.ndarray
    values: np.ndarray
    source: str = "<memory>"
    notes: tuple[str, ...] = ()

    @classmethod
    def read(cls, path: Path) -> MeasuredAccelerance:
        """Read the CSV ``frequency_hz,accelerance_re,accelerance_im``."""
        with open(path, newline="") as handle:
            rows = list(csv.reader(handle))
        if rows[0] != HEADER:
            raise railtune.RailtuneError(f"accelerance file {path}: the header must be "
                                         f"{','.join(HEADER)}")
        data = np.array(rows[1:], dtype=float)
        return cls(data[:, 0], data[:, 1] + 1j * data[:, 2], str(path))

    def compare(self, model: TrackModel) -> Comparison:
        """Return the level and phase residuals (dB) and the model's (Re, Im) columns."""
        import casadi as ca

        out = model.receptance(self.frequency, [model.case.force_x])
        omega2 = ca.DM((2 * np.pi * self.frequency) ** 2)
        re, im = -omega2 * out[0, :].T, -omega2 * out[1, :].T
        level = 10 * ca.log10(re * re + im * im) - ca.DM(20 * np.log10(np.abs(self.values)))
        c = np.conj(self.values) / np.abs(self.values) ** 2
        phase = ca.atan2(re * ca.DM(c.imag) + im * ca.DM(c.real),
                         re * ca.DM(c.real) - im * ca.DM(c.imag))
        return Comparison(ca.vertcat(level, 8.686 * phase), ca.horzcat(re, im))

    def fitted(self, curve: np.ndarray) -> np.ndarray:
        """Return the model's complex accelerance, m/s^2/N."""
        return curve[:, 0] + 1j * curve[:, 1]


def tables(problems_dir: Path, tmp_path: Path) -> dict:
    """Return the site-a tables measured by accelerance only, its file written from TRUE."""
    import tomllib

    data = tomllib.loads((problems_dir / "calibration" / "site-a.toml").read_text())
    for name in ("objective", "noise", "damper", "measurement"):
        data.pop(name)
    data["frequencies"]["count"] = 50
    data["support"].update(TRUE)
    true = build_problem(data, str(tmp_path / "true.toml"))
    f = np.geomspace(60.0, 2000.0, 90)
    alpha = true.track.receptance(f, true.force_x, np.array([true.force_x]))[:, 0]
    accelerance = -(2 * np.pi * f) ** 2 * alpha
    (tmp_path / "hammer.csv").write_text(
        ",".join(HEADER) + "\n" + "".join(f"{x:.17g},{a.real:.17g},{a.imag:.17g}\n"
                                          for x, a in zip(f, accelerance, strict=True)))
    data["support"].update(RANGES)
    data["measurement"] = {"accelerance": "hammer.csv", "weights": {"accelerance": 2.0}}
    return data


def test_a_registered_accelerance_calibrates_the_track_back_to_its_parameters(
        problems_dir, tmp_path):
    data = tables(problems_dir, tmp_path)
    with MEASUREMENTS.registered("accelerance", MeasuredAccelerance):
        assert "accelerance" in [k.name for k in measurement_keys()]
        problem = build_problem(data, str(tmp_path / "cal.toml"))
        spec = problem.calibration
        assert list(spec.measurements) == ["accelerance"] and spec.weight("accelerance") == 2.0
        result = railtune.calibrate(problem)
    assert result.converged
    for name, value in TRUE.items():
        assert result.fit.values[name] == pytest.approx(value, rel=1e-3), name
    assert result.fit.rms_db["accelerance"] < 1e-3  # dB
    measured = result.fit.measurements["accelerance"].values
    np.testing.assert_allclose(result.fit.fitted["accelerance"], measured, rtol=1e-3)
    assert result.fit.decay_band is None and result.fit.receptance_fitted is None


def test_an_unregistered_kind_is_an_unknown_key(problems_dir, tmp_path):
    data = tables(problems_dir, tmp_path)
    assert "accelerance" not in MEASUREMENTS
    with pytest.raises(railtune.RailtuneError) as info:
        build_problem(data, str(tmp_path / "cal.toml"))
    message = str(info.value)
    assert "[measurement] accelerance" in message and "unknown key" in message
    assert "decay_rate" in message and "receptance" in message
