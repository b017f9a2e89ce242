"""A load case: a track, where the unit force acts, where the response is read, and the grid."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from railtune.core.checks import grid_slip, warn
from railtune.core.frozen import read_only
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
        For a grid that ends below 50 Hz (likely given in kHz).  Whether the damper
        acts on the grid is the problem's to say (:class:`railtune.problem.Problem`):
        a solve restricts the case to an objective band the damper may well miss.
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
        if self.frequency.size:
            warn([grid_slip(self.frequency)])

    def with_damper(self, damper: DynamicStiffness | None) -> Case:
        """Return the same case with ``damper`` (None: the bare track) at every mid-bay."""
        return dataclasses.replace(self, track=dataclasses.replace(self.track, damper=damper))

    def receptance(self) -> np.ndarray:
        """Return alpha at the response points, (n_frequency, n_response), m/N."""
        return self.track.receptance(self.frequency, self.force_x, self.response_x)
