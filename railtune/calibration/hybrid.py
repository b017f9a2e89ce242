"""Hybrid prediction: a site's measured decay rate plus the model's damper increment.

The practice combines a site measurement of the bare track with a damper characterised
elsewhere.  Toward, Squicciarini, Thompson and Gao (IWRN 2013) state it as "damped-track
decay rate = site decay rate + decay rate of a free rail with the damper fitted"; railtune
takes the increment from its own model of the same track instead, per one-third-octave
band ``Delta_hybrid = Delta_measured,bare + (Delta_model,damped - Delta_model,bare)``,
which keeps the interaction of the damper with the supports that a free rail lacks.  Next to
the fully modelled ``Delta_model,damped`` it shows how much of a prediction rests on the
model's bare track.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from railtune.analysis.results import DecayRateResult
from railtune.calibration.measurements.decay_rate import MeasuredDecayRate
from railtune.core.errors import RailtuneError
from railtune.core.files import csv_table
from railtune.core.frozen import freeze_arrays

__all__ = ["HYBRID_HEADER", "HybridDecayRate", "hybrid_decay_rate"]

HYBRID_HEADER = ("band_hz", "measured_bare_db_per_m", "model_bare_db_per_m",
                 "model_damped_db_per_m", "hybrid_db_per_m")


@dataclass(frozen=True)
class HybridDecayRate:
    """Measured, modelled and hybrid decay rates per band, dB/m.

    Attributes
    ----------
    band : ndarray
        Nominal band centres, Hz (the measured bands).
    measured : ndarray
        The site's bare-track decay rate.
    model_bare, model_damped : ndarray
        The model's bare track and the track with the problem's damper.
    """

    band: np.ndarray
    measured: np.ndarray
    model_bare: np.ndarray
    model_damped: np.ndarray

    def __post_init__(self) -> None:
        freeze_arrays(self)

    @property
    def hybrid(self) -> np.ndarray:
        """``measured + (model_damped - model_bare)``, dB/m."""
        return self.measured + (self.model_damped - self.model_bare)

    def to_csv(self, path: str | os.PathLike | None = None) -> str:
        """Return (and write atomically to ``path``) the table, columns :data:`HYBRID_HEADER`."""
        rows = ([f"{b:g}", *(f"{v:.6g}" for v in values)]
                for b, *values in zip(self.band, self.measured, self.model_bare,
                                      self.model_damped, self.hybrid, strict=True))
        return csv_table(list(HYBRID_HEADER), rows, path)


def hybrid_decay_rate(measured: MeasuredDecayRate, damped: DecayRateResult,
                      bare: DecayRateResult | None) -> HybridDecayRate:
    """Return the hybrid prediction from the model's decay rates with and without the damper.

    ``damped`` and ``bare`` are :func:`railtune.decay_rate` of the problem and of
    its bare track on the same grid (the caller has them already).

    Raises
    ------
    RailtuneError
        If there is no bare-track result (a problem without a damper: no increment
        to add), or a measured band holds no line of the model's grid.
    """
    if bare is None:
        raise RailtuneError("the hybrid decay rate adds the model's damper increment to the "
                            "measurement: the problem needs a damper")
    where = {float(b): i for i, b in enumerate(damped.band)}
    missing = [b for b in measured.band if float(b) not in where]
    if missing:
        raise RailtuneError(f"{measured.source}: the measured {missing[0]:g} Hz band holds no "
                            f"line of the problem's frequency grid: widen the grid to cover it")
    index = [where[float(b)] for b in measured.band]
    return HybridDecayRate(band=np.array(measured.band), measured=np.array(measured.decay_rate),
                           model_bare=bare.decay_rate[index], model_damped=damped.decay_rate[index])
