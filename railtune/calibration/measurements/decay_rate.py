"""A measured EN 15461 track decay rate per one-third-octave band, compared in dB.

The file is a CSV ``band_hz,decay_rate_db_per_m``: one row per one-third-octave band
(nominal centre, Hz; decay rate > 0, dB/m).  The EN 15461 bands are 100-5000 Hz (its
Table 1); rows of other bands are ignored with a note.  An empty value is an error naming
the band (a band without a value is not silently dropped).

Its residual per band is ``10 lg(Delta_model / Delta_measured)``, the model's decay rate
computed as ``railtune decay-rate`` does: the grid's lines between the band's edges and the
29 EN 15461 positions from the force.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from railtune.analysis.bands import third_octave_bands
from railtune.analysis.decay import EN15461_POSITIONS, en15461_decay_rate, position_weights
from railtune.calibration.measurements.base import Comparison, Measurement, TrackModel, numbers
from railtune.core.errors import RailtuneError
from railtune.core.files import csv_rows
from railtune.core.frozen import freeze_arrays

__all__ = ["DECAY_HEADER", "EN15461_BANDS", "MeasuredDecayRate", "read_decay_rate"]

EN15461_BANDS = tuple(b.nominal for b in third_octave_bands(100.0, 5000.0))
"""The one-third-octave bands of an EN 15461 decay-rate measurement, nominal Hz (100-5000)."""

DECAY_HEADER = ("band_hz", "decay_rate_db_per_m")


@dataclass(frozen=True)
class MeasuredDecayRate(Measurement):
    """A measured track decay rate per one-third-octave band.

    Attributes
    ----------
    band : ndarray
        Nominal band centres, Hz (EN 15461 bands only, ascending).
    decay_rate : ndarray
        Decay rates, dB/m (> 0).
    source : str
        The file it was read from.
    notes : tuple of str
        What was ignored (rows of bands EN 15461 does not have).
    """

    description: ClassVar[str] = ("a measured decay rate, CSV band_hz,decay_rate_db_per_m "
                                  "(EN 15461 bands), relative to the problem file")

    band: np.ndarray
    decay_rate: np.ndarray
    source: str = "<memory>"
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        freeze_arrays(self, ("band", "decay_rate"))
        if self.band.size == 0:
            raise RailtuneError(f"decay-rate file {self.source}: no EN 15461 band (100-5000 "
                                f"Hz) in it")
        if np.any(~np.isfinite(self.decay_rate)) or np.any(self.decay_rate <= 0):
            bad = self.band[~(self.decay_rate > 0)][0]
            raise RailtuneError(f"decay-rate file {self.source}: the {bad:g} Hz band: decay "
                                f"rates must be finite and > 0 dB/m")

    @classmethod
    def read(cls, path: Path) -> MeasuredDecayRate:
        """Read a decay-rate CSV (:func:`read_decay_rate`)."""
        return read_decay_rate(path)

    def compare(self, model: TrackModel) -> Comparison:
        """Return ``10 lg(Delta_model / Delta_measured)`` per band and the model's rates (dB/m).

        Raises
        ------
        RailtuneError
            When a measured band holds no line of the frequency grid, or a finite
            track ends before the last EN 15461 position.
        """
        import casadi as ca

        track, case = model.track, model.case
        frequency = case.frequency
        bands = {b.nominal: b for b in third_octave_bands(frequency.min() * 0.5,
                                                          frequency.max() * 2)}
        groups = []
        for nominal in self.band:
            band = bands.get(float(nominal))
            lines = (np.flatnonzero((frequency >= band.lower) & (frequency < band.upper))
                     if band is not None else np.zeros(0, dtype=int))
            if lines.size == 0:
                raise RailtuneError(
                    f"the measured {nominal:g} Hz band holds no line of the frequency grid "
                    f"{frequency.min():g}-{frequency.max():g} Hz: widen the grid (or add "
                    f"lines) to cover every measured band", field="frequencies.max",
                    value=float(frequency.max()))
            groups.append(lines)
        distances = np.array(EN15461_POSITIONS, dtype=float) * track.spacing
        if not track.infinite and case.force_x + distances[-1] > track.length * (1 + 1e-12):
            raise RailtuneError(
                f"the decay rate needs {EN15461_POSITIONS[-1]} spacings of track after the "
                f"force at {case.force_x:g} m (its EN 15461 positions); add sleepers",
                field="support.sleepers", value=track.sleepers)
        used = np.unique(np.concatenate(groups))
        where = {line: i for i, line in enumerate(used)}
        out = model.receptance(frequency[used], case.force_x + distances)
        n = distances.size
        re, im = out[:n, :].T, out[n:, :].T
        power = re * re + im * im
        dx = position_weights(distances)
        rates = []
        for lines in groups:
            rows = [where[line] for line in lines]
            energy = ca.sum1(power[rows, :]) / len(rows)
            rates.append(en15461_decay_rate(energy, dx))
        curve = ca.vertcat(*rates)
        return Comparison(10 * ca.log10(curve / ca.DM(self.decay_rate)), curve)

    def fitted(self, curve: np.ndarray) -> np.ndarray:
        """Return the model's decay rates per measured band, dB/m."""
        return curve.ravel()


def read_decay_rate(path: str | Path) -> MeasuredDecayRate:
    """Read a decay-rate CSV ``band_hz,decay_rate_db_per_m`` (module docstring).

    Raises
    ------
    RailtuneError
        One line naming the file: missing, unreadable, wrong header, a row that is
        not two numbers, a band given twice or without a value, a rate <= 0.
    """
    path = Path(path)
    rows = csv_rows(path, "decay-rate")
    header = tuple(c.strip() for c in rows[0][1]) if rows else ()
    if header != DECAY_HEADER:
        got = ",".join(header) or "an empty file"
        raise RailtuneError(f"decay-rate file {path}: the first row must be the header "
                            f"{','.join(DECAY_HEADER)}, got {got!r}")
    found: dict[float, float] = {}
    notes = []
    for line, row in rows[1:]:
        cells = [c.strip() for c in row]
        if len(cells) == 2 and cells[1] == "" and _is_number(cells[0]):
            raise RailtuneError(f"decay-rate file {path}: row {line}: the {float(cells[0]):g} "
                                f"Hz band has no value: give its decay rate in dB/m or "
                                f"delete the row")
        band, rate = numbers(path, "decay-rate", line, row, 2,
                             "the band's nominal centre in Hz and its decay rate in dB/m")
        nominal = next((b for b in EN15461_BANDS if abs(b - band) <= 1e-6 * b), None)
        if nominal is None:
            notes.append(f"{band:g} Hz is not an EN 15461 band (100-5000 Hz): ignored")
            continue
        if nominal in found:
            raise RailtuneError(f"decay-rate file {path}: row {line}: the {nominal:g} Hz "
                                f"band is given twice")
        if not rate > 0:
            raise RailtuneError(f"decay-rate file {path}: row {line}: the {nominal:g} Hz "
                                f"band's decay rate {rate:g} dB/m must be > 0")
        found[nominal] = rate
    bands = sorted(found)
    return MeasuredDecayRate(np.array(bands), np.array([found[b] for b in bands]), str(path),
                             tuple(notes))


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
