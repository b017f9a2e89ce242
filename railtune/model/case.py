"""A load case: a track, where the unit force acts, where the response is read, and the grid."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from railtune.core.checks import damper_grid_slip, grid_slip, warn
from railtune.core.frozen import read_only
from railtune.model.dampers.base import Damper
from railtune.model.track import DynamicStiffness, Track

__all__ = ["Case"]


@dataclass(frozen=True, kw_only=True, eq=False)
class Case:
    """Everything a receptance computation needs.

    Attributes
    ----------
    track : Track
        The track (with its damper, if any).
    force_x : float
        Position of the unit force, m.
    response_x : tuple of float
        Response positions, m.
    frequency : ndarray, shape (n_frequency,)
        Frequency lines, Hz (read-only).
    force_at : {"mid-bay", "sleeper"} or None
        The keyword that placed the force at the centre of the track, if one
        did: the centre moves with the number of sleepers, which the EN 15461
        "track too short" message needs to know.

    Warns
    -----
    RailtuneWarning
        For a grid that ends below 50 Hz (likely given in kHz) and for a damper
        whose natural frequencies all miss the grid (likely stiffnesses in MN/m).
    """

    track: Track
    force_x: float
    response_x: tuple[float, ...]
    frequency: np.ndarray
    force_at: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "frequency", read_only(self.frequency, dtype=float))
        object.__setattr__(self, "response_x", tuple(float(x) for x in self.response_x))
        object.__setattr__(self, "force_x", float(self.force_x))
        if self.frequency.size == 0:
            return
        damper = self.track.damper
        slips = [grid_slip(self.frequency)]
        if isinstance(damper, Damper):  # a mix built in code has no blocked-rail matrices
            slips.append(damper_grid_slip(damper, self.frequency))
        warn(slips)

    def with_damper(self, damper: DynamicStiffness | None) -> Case:
        """Return the same case with ``damper`` (None: the bare track) at every mid-bay."""
        return dataclasses.replace(self, track=dataclasses.replace(self.track, damper=damper))

    def receptance(self) -> np.ndarray:
        """Return alpha at the response points, (n_frequency, n_response), m/N."""
        return self.track.receptance(self.frequency, self.force_x, self.response_x)
