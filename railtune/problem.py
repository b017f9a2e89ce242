"""A problem: a named load case and what is asked of it (tuning, rolling noise, calibration)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from railtune.analysis.noise.model import NoiseSpec
from railtune.core.checks import damper_grid_slip, warn
from railtune.model.case import Case
from railtune.model.dampers.base import Damper
from railtune.model.track import Track
from railtune.tuning.spec import TuningSpec

if TYPE_CHECKING:  # the fit loads CasADi; a problem without a calibration does not need it
    from railtune.calibration.fit import CalibrationSpec

__all__ = ["Problem"]


@dataclass(frozen=True, eq=False)
class Problem:
    """A validated problem: the load case and the optional tuning, noise and calibration.

    Built by :func:`railtune.load_problem` from a problem file or directly in Python;
    :func:`railtune.problemfile.dump.dump_problem` writes it back as a file.

    Attributes
    ----------
    name : str
        Problem name.
    case : Case
        Track, force point, response points and frequency grid.
    description : str
        Free text.
    source : str
        The file the problem came from ("<memory>" when built in code).
    tuning : TuningSpec or None
        Design variables, objective, scenarios, constraints and solver options
        when the problem is a tuning problem.
    noise : NoiseSpec or None
        Speeds, roughness, contact, wheel and radiation of the rolling-noise
        calculation (:func:`railtune.rolling_noise`).
    calibration : CalibrationSpec or None
        The measurements and the support parameters to fit to them
        (:func:`railtune.calibrate`).  The case's support holds the parameters'
        initial values (or midpoints) until then.

    Warns
    -----
    RailtuneWarning
        For a reference damper whose natural frequencies all miss the grid (the
        case warns about its own damper and grid, the noise spec about its speeds).
    """

    name: str
    case: Case
    description: str = ""
    source: str = "<memory>"
    tuning: TuningSpec | None = None
    noise: NoiseSpec | None = None
    calibration: CalibrationSpec | None = None

    def __post_init__(self) -> None:
        # the case checks its damper against the grid; the reference damper is the problem's
        reference = self.tuning.reference if self.tuning is not None else None
        if isinstance(reference, Damper):
            warn([damper_grid_slip(reference, self.frequency, field="reference_damper")])

    @property
    def track(self) -> Track:
        """The case's track."""
        return self.case.track

    @property
    def force_x(self) -> float:
        """The case's force position, m."""
        return self.case.force_x

    @property
    def response_x(self) -> tuple[float, ...]:
        """The case's response positions, m."""
        return self.case.response_x

    @property
    def frequency(self) -> np.ndarray:
        """The case's frequency lines, Hz."""
        return self.case.frequency
