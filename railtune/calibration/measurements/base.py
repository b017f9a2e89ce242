"""The contract of a measurement kind: read its file, compare it with the track model.

A kind is a frozen dataclass of measured values that subclasses :class:`Measurement`:
:meth:`~Measurement.read` turns a file into it, :meth:`~Measurement.compare` gives its
residuals in dB against the model as CasADi expressions of the fitted parameters, and
:meth:`~Measurement.fitted` turns the model's curve at the optimum into the measured
quantity.  Registered in :data:`railtune.calibration.measurements.MEASUREMENTS` under the
name a problem gives it, the calibration fits it with no other change.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from railtune.core.errors import RailtuneError
from railtune.model.case import Case
from railtune.model.track import Track

__all__ = ["DB_PER_NEPER", "Comparison", "Measurement", "TrackModel", "numbers"]

DB_PER_NEPER = 20 / math.log(10)
"""8.686 dB per neper: ``20 lg|x| = 8.686 ln|x|``, the scale of a phase residual."""


@dataclass(frozen=True)
class TrackModel:
    """The model a measurement is compared with, its parameters CasADi expressions.

    Attributes
    ----------
    track : Track
        The track measured (bare, or with the problem's fixed damper).
    case : Case
        The load case: force position and frequency grid.
    values : mapping of str to CasADi expression
        The fitted support parameters, SI, as functions of the scaled variables.
    """

    track: Track
    case: Case
    values: dict[str, Any]
    _owners: list = field(default_factory=list, repr=False, compare=False)
    _samples: list = field(default_factory=list, repr=False, compare=False)

    @property
    def samples(self) -> tuple[tuple[int, int], ...]:
        """The (lines, positions) of every receptance the measurements asked for."""
        return tuple(self._samples)

    def receptance(self, frequency: np.ndarray, positions: Sequence[float]) -> Any:
        """Return the receptances from the force to ``positions`` at ``frequency`` (Hz).

        A CasADi matrix, ``(2 * len(positions), len(frequency))``: the real parts of the
        positions' receptances (m/N) in its first rows, their imaginary parts after.
        """
        from railtune.derivatives.callback import callback_receptance

        out, owner = callback_receptance(self.track, frequency, self.case.force_x, positions,
                                         self.values)
        self._samples.append((np.size(frequency), np.size(positions)))
        if owner is not None:
            self._owners.append(owner)  # the callback lives as long as its expressions
        return out


@dataclass(frozen=True)
class Comparison:
    """A measurement against the model.

    Attributes
    ----------
    residuals : CasADi column
        The residuals, dB (a log ratio of model to measurement per value).
    curve : CasADi matrix
        The model's values of what was measured, for :meth:`Measurement.fitted`.
    """

    residuals: Any
    curve: Any


class Measurement(ABC):
    """A measured quantity of the track that the calibration fits the model to."""

    description: ClassVar[str]
    """What the file holds and its formats, for the problem-file reference."""

    source: str
    notes: tuple[str, ...]

    @classmethod
    @abstractmethod
    def read(cls, path: Path) -> Measurement:
        """Read the measurement from ``path``; raise :class:`RailtuneError` naming the file."""

    @abstractmethod
    def compare(self, model: TrackModel) -> Comparison:
        """Return the residuals against ``model`` and the model's curve (CasADi)."""

    @abstractmethod
    def fitted(self, curve: np.ndarray) -> np.ndarray:
        """Return the measured quantity from the model's ``curve`` evaluated at the fit."""


def numbers(path: Path, what: str, line: int, row: list[str], size: int,
            meaning: str) -> list[float]:
    """Return a CSV row of ``size`` finite numbers; raise naming the file, row and ``meaning``."""
    cells = [c.strip() for c in row]
    if len(cells) != size:
        raise RailtuneError(f"{what} file {path}: row {line} = {','.join(row)!r}: must be "
                            f"{size} numbers, {meaning}")
    try:
        values = [float(c) for c in cells]
    except ValueError:
        raise RailtuneError(f"{what} file {path}: row {line} = {','.join(row)!r}: must be "
                            f"{size} numbers, {meaning}") from None
    if not all(math.isfinite(v) for v in values):
        raise RailtuneError(f"{what} file {path}: row {line} = {','.join(row)!r}: values "
                            f"must be finite")
    return values
