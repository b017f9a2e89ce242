"""``peak``: the largest receptance magnitude over the band's lines and points."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from railtune.core import backend as bk
from railtune.objectives.base import BandPower, Objective

__all__ = ["Peak"]


@dataclass(frozen=True, kw_only=True)
class Peak(Objective):
    """The largest receptance magnitude ``max_i |alpha_i|`` over the lines and points, m/N.

    Not smooth: the NLP bounds every line's ``|alpha|^2`` instead of the max()
    (:class:`railtune.tuning.nlp.forms.Epigraph`).
    """

    kind: ClassVar[str] = "peak"
    units: ClassVar[str] = "m/N"
    smooth: ClassVar[bool] = False
    batched: ClassVar[bool] = True

    def value(self, sample: BandPower) -> Any:
        """Return ``sqrt(max |alpha|^2)``, m/N."""
        return bk.sqrt(bk.largest(bk.rows(sample.power, self.lines(sample.frequency))))
