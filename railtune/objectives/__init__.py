"""Objectives a damper is tuned for: one module per kind, registered by its problem-file name.

Every objective is evaluated on the problem's frequency lines inside its band, from the
squared receptance magnitudes ``|alpha|^2`` ((m/N)^2) at its response points:

``peak`` (:class:`~railtune.objectives.peak.Peak`)
    max |alpha| over the lines and points, m/N.
``band-average`` (:class:`~railtune.objectives.band_average.BandAverage`)
    sqrt(mean |alpha|^2) over the lines and points, m/N.
``band-level`` (:class:`~railtune.objectives.band_level.BandLevel`)
    mean over the one-third-octave bands of 10 log10(band energy), dB re 1 m/N.
``decay-rate`` (:class:`~railtune.objectives.decay_rate.DecayRate`)
    mean EN 15461 track decay rate over those bands, dB/m (maximised).
``noise`` (:class:`~railtune.objectives.noise.Noise`)
    A-weighted rolling-noise sound power level, dB(A) re 1 pW.

A new objective is one module with an :class:`~railtune.objectives.base.Objective`
subclass and one :meth:`OBJECTIVES.register <railtune.core.registry.Registry.register>`
call; the NLP scales its value by default, and a solve without its convex surrogate
starts from the midpoint of the design box.
"""

from __future__ import annotations

from typing import Any

from railtune.core.errors import RailtuneError
from railtune.core.registry import Registry
from railtune.objectives.band_average import BandAverage
from railtune.objectives.band_level import BandLevel
from railtune.objectives.base import (
    BandPower,
    Criterion,
    DecayPositions,
    Objective,
    ThirdOctaveObjective,
    WeightedSum,
    band_groups,
    band_lines,
    option,
)
from railtune.objectives.decay_rate import DecayRate
from railtune.objectives.noise import Noise
from railtune.objectives.peak import Peak

__all__ = [
    "OBJECTIVES",
    "BandAverage",
    "BandLevel",
    "BandPower",
    "Criterion",
    "DecayPositions",
    "DecayRate",
    "Noise",
    "Objective",
    "Peak",
    "ThirdOctaveObjective",
    "WeightedSum",
    "band_groups",
    "band_lines",
    "objective",
    "option",
]

OBJECTIVES: Registry[type[Objective]] = Registry("objective kind", {
    cls.kind: cls for cls in (Peak, BandAverage, BandLevel, DecayRate, Noise)})
"""The objectives by problem-file ``kind``, in registration order."""


def objective(kind: str, band: tuple[float, float], **options: Any) -> Objective:
    """Return the objective registered as ``kind`` over ``band`` (Hz).

    ``options`` are the kind's own fields (``band_mean`` of the decay rate).

    Raises
    ------
    RailtuneError
        If ``kind`` is not in :data:`OBJECTIVES` (the message names the registered
        kinds), or an option is not one of the kind's fields.
    """
    cls = OBJECTIVES.lookup(kind)
    known = {f.name for f in cls.options()}
    unknown = sorted(set(options) - known)
    if unknown:
        raise RailtuneError(f"the {kind!r} objective has no option {unknown[0]!r}"
                            + (f"; its options are {', '.join(sorted(known))}" if known
                               else "; it takes only a band"))
    return cls(band=band, **options)
