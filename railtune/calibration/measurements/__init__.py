"""The measurement kinds a calibration fits the track to, by the name a problem gives them.

Adding a kind is one module with a :class:`~railtune.calibration.measurements.base.Measurement`
subclass (how to read its file, its residuals against the model, its fitted curve) and one
entry in :data:`MEASUREMENTS`; the problem file then has a key of that name in its
measurements, and a weight of that name.
"""

from __future__ import annotations

from railtune.calibration.measurements.base import Comparison, Measurement, TrackModel
from railtune.calibration.measurements.decay_rate import (
    EN15461_BANDS,
    MeasuredDecayRate,
    read_decay_rate,
)
from railtune.calibration.measurements.receptance import MeasuredReceptance, read_receptance
from railtune.core.registry import Registry

__all__ = [
    "EN15461_BANDS",
    "MEASURED_TRACKS",
    "MEASUREMENTS",
    "Comparison",
    "MeasuredDecayRate",
    "MeasuredReceptance",
    "Measurement",
    "TrackModel",
    "read_decay_rate",
    "read_receptance",
]

MEASUREMENTS: Registry[type[Measurement]] = Registry("measurement kind", {
    "decay_rate": MeasuredDecayRate,
    "receptance": MeasuredReceptance,
})
"""Measurement kinds by name: the problem's key for the file and the kind's weight."""

MEASURED_TRACKS = ("bare", "with-damper")
"""The tracks a measurement may be of: the bare track (before the damper is bought) or the
track with the problem's fixed damper."""
