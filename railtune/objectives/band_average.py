"""``band-average``: the root mean square receptance over the band's lines and points."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from railtune.core import backend as bk
from railtune.objectives.base import BandPower, Objective

__all__ = ["BandAverage"]


@dataclass(frozen=True, kw_only=True)
class BandAverage(Objective):
    """The root mean square ``sqrt(mean |alpha|^2)`` over the lines and points, m/N."""

    kind: ClassVar[str] = "band-average"
    units: ClassVar[str] = "m/N"
    batched: ClassVar[bool] = True

    def mean_power(self, sample: BandPower) -> Any:
        """Return ``mean |alpha|^2`` over the objective's lines and the points, (m/N)^2."""
        return bk.mean(bk.rows(sample.power, self.lines(sample.frequency)))

    def value(self, sample: BandPower) -> Any:
        """Return ``sqrt(mean |alpha|^2)``, m/N."""
        return bk.sqrt(self.mean_power(sample))
