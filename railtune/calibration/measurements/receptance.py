"""A measured point receptance at the force point, compared in dB (magnitude and phase).

Formats (each file one line of error naming the file, the row and what is wrong):

- CSV ``frequency_hz,receptance_re,receptance_im`` (m/N, complex, phase fitted too) or
  ``frequency_hz,magnitude_db`` (dB re 1 m/N, magnitude only); frequencies strictly
  increasing.
- UFF dataset 58 (``.uff``/``.unv``), read by :mod:`railtune.calibration.measurements.uff`.

Its residuals per line are ``20 lg |alpha_model / alpha_measured|`` and, where the phase
was measured, ``8.686 * arg(alpha_model / alpha_measured)`` (the imaginary part of the
complex logarithm on the same dB scale).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from railtune.calibration.measurements.base import (
    DB_PER_NEPER,
    Comparison,
    Measurement,
    TrackModel,
    numbers,
)
from railtune.core.errors import RailtuneError
from railtune.core.files import csv_rows
from railtune.core.frozen import freeze_arrays

__all__ = ["COMPLEX_HEADER", "MAGNITUDE_HEADER", "MeasuredReceptance", "read_receptance"]

COMPLEX_HEADER = ("frequency_hz", "receptance_re", "receptance_im")
MAGNITUDE_HEADER = ("frequency_hz", "magnitude_db")


@dataclass(frozen=True)
class MeasuredReceptance(Measurement):
    """A measured point receptance at the problem's force point.

    Attributes
    ----------
    frequency : ndarray
        Frequencies, Hz, increasing.
    magnitude_db : ndarray
        ``20 lg |alpha|``, dB re 1 m/N.
    values : ndarray of complex or None
        The complex receptance, m/N, when the phase was measured.
    source : str
        The file it was read from.
    notes : tuple of str
        What was skipped (further datasets of a UFF file).
    """

    description: ClassVar[str] = (
        "a measured point receptance at the force point: CSV "
        "frequency_hz,receptance_re,receptance_im or frequency_hz,magnitude_db, "
        "or UFF dataset 58 (.uff, .unv)")

    frequency: np.ndarray
    magnitude_db: np.ndarray
    values: np.ndarray | None = None
    source: str = "<memory>"
    notes: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        freeze_arrays(self)
        if self.frequency.size == 0:
            raise RailtuneError(f"receptance file {self.source}: no data rows")
        if np.any(np.diff(self.frequency) <= 0) or np.any(self.frequency <= 0):
            raise RailtuneError(f"receptance file {self.source}: frequencies must be > 0 Hz "
                                f"and strictly increasing")
        if np.any(~np.isfinite(self.magnitude_db)):
            raise RailtuneError(f"receptance file {self.source}: values must be finite "
                                f"(and a complex receptance nonzero)")

    @property
    def has_phase(self) -> bool:
        """True if the complex receptance (not only its magnitude) was measured."""
        return self.values is not None

    @property
    def measured(self) -> np.ndarray:
        """The complex receptance (m/N) if the phase was measured, else its level (dB)."""
        return self.values if self.values is not None else self.magnitude_db

    @classmethod
    def read(cls, path: Path) -> MeasuredReceptance:
        """Read a measured receptance, CSV or UFF (:func:`read_receptance`)."""
        return read_receptance(path)

    def compare(self, model: TrackModel) -> Comparison:
        """Return the level (and phase) residuals, dB, and the model's (Re, Im) columns, m/N."""
        import casadi as ca

        out = model.receptance(self.frequency, [model.case.force_x])
        re, im = out[0, :].T, out[1, :].T
        level = 10 * ca.log10(re * re + im * im)
        residual = level - ca.DM(self.magnitude_db)
        if self.values is not None:  # has_phase
            c = np.conj(self.values) / np.abs(self.values) ** 2  # 1 / alpha_measured
            ratio_re = re * ca.DM(c.real) - im * ca.DM(c.imag)
            ratio_im = re * ca.DM(c.imag) + im * ca.DM(c.real)
            residual = ca.vertcat(residual, DB_PER_NEPER * ca.atan2(ratio_im, ratio_re))
        return Comparison(residual, ca.horzcat(re, im))

    def fitted(self, curve: np.ndarray) -> np.ndarray:
        """Return the model's complex receptance at the measured lines, m/N."""
        return curve[:, 0] + 1j * curve[:, 1]


def read_receptance(path: str | Path) -> MeasuredReceptance:
    """Read a measured point receptance: CSV or UFF dataset 58 (module docstring).

    Raises
    ------
    RailtuneError
        One line naming the file: missing, unreadable, wrong columns, rows that are
        not numbers, unsorted frequencies, a UFF file without a dataset 58 frequency
        response of displacement, velocity or acceleration per force.
    """
    path = Path(path)
    if path.suffix.lower() in (".uff", ".unv"):
        from railtune.calibration.measurements.uff import read_uff_receptance

        f, values, notes = read_uff_receptance(path)
        with np.errstate(divide="ignore"):
            magnitude = 20 * np.log10(np.abs(values))
        return MeasuredReceptance(f, magnitude, values, str(path), notes)
    rows = csv_rows(path, "receptance")
    header = tuple(c.strip() for c in rows[0][1]) if rows else ()
    if header not in (COMPLEX_HEADER, MAGNITUDE_HEADER):
        raise RailtuneError(
            f"receptance file {path}: the first row must be the header "
            f"{','.join(COMPLEX_HEADER)} or {','.join(MAGNITUDE_HEADER)}, got "
            f"{','.join(header) or 'an empty file'!r}")
    meaning = ("the frequency in Hz and the receptance's real and imaginary parts in m/N"
               if header == COMPLEX_HEADER else "the frequency in Hz and 20 lg|alpha| in dB "
               "re 1 m/N")
    data = np.array([numbers(path, "receptance", line, row, len(header), meaning)
                     for line, row in rows[1:]]).reshape(-1, len(header))
    if header == COMPLEX_HEADER:
        values = data[:, 1] + 1j * data[:, 2]
        with np.errstate(divide="ignore"):
            magnitude = 20 * np.log10(np.abs(values))
        return MeasuredReceptance(data[:, 0], magnitude, values, str(path))
    return MeasuredReceptance(data[:, 0], data[:, 1], None, str(path))
