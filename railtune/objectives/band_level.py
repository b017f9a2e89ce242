"""``band-level``: the mean one-third-octave band level of the receptance."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from railtune.core import backend as bk
from railtune.objectives.base import BandPower, ThirdOctaveObjective

__all__ = ["BandLevel"]


@dataclass(frozen=True, kw_only=True)
class BandLevel(ThirdOctaveObjective):
    """The mean one-third-octave band level ``mean_b 10 log10 E_b``, dB re 1 m/N.

    ``E_b`` is the band energy, the mean of ``|alpha|^2`` over the band's lines
    and the points: every band counts equally, as a noise engineer reads a spectrum.
    """

    kind: ClassVar[str] = "band-level"
    units: ClassVar[str] = "dB re 1 m/N"
    batched: ClassVar[bool] = True

    def value(self, sample: BandPower) -> Any:
        """Return ``mean_b 10 log10(mean |alpha|^2 over band b)``, dB re 1 m/N."""
        return bk.average([10 * bk.log10(bk.mean(bk.rows(sample.power, g)))
                           for g in self.groups(sample.frequency)])
