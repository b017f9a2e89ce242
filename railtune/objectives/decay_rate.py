"""``decay-rate``: the mean EN 15461 track decay rate over the one-third-octave bands."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from railtune.analysis.decay import EN15461_POSITIONS, en15461_decay_rate, position_weights
from railtune.core import backend as bk
from railtune.core.errors import RailtuneError
from railtune.model.case import Case
from railtune.objectives.base import BandPower, ThirdOctaveObjective, option

__all__ = ["DecayRate"]

BAND_MEANS = ("arithmetic", "radiating-length")
"""How the bands' decay rates combine (:attr:`DecayRate.band_mean`)."""


@dataclass(frozen=True, kw_only=True)
class DecayRate(ThirdOctaveObjective):
    """The mean EN 15461 track decay rate over the one-third-octave bands, dB/m (maximised).

    Per band ``DR_b = 4.343 / sum_n (E_n / E_0) Delta x_n``
    (:func:`railtune.analysis.decay.en15461_decay_rate`, the one copy of the
    formula), at the 29 EN 15461 positions from the force.
    """

    kind: ClassVar[str] = "decay-rate"
    units: ClassVar[str] = "dB/m"
    maximise: ClassVar[bool] = True
    batched: ClassVar[bool] = True
    BAND_MEANS: ClassVar[tuple[str, ...]] = BAND_MEANS

    band_mean: str = option(
        "arithmetic", choices=BAND_MEANS,
        description="the bands' arithmetic mean, or the decay rate of their mean radiating "
                    "length (1 / mean of 1 / DR)")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.band_mean not in self.BAND_MEANS:
            raise RailtuneError(f"the decay-rate objective's band_mean must be one of "
                                f"{', '.join(repr(m) for m in self.BAND_MEANS)}, got "
                                f"{self.band_mean!r}")

    def combine(self, rates: list) -> Any:
        """Return the bands' decay rates (dB/m) combined as :attr:`band_mean` says.

        ``"arithmetic"``: their mean.  ``"radiating-length"``: the decay rate of
        the mean radiating length, ``1 / mean_b (1 / DR_b)`` (their harmonic
        mean), which is how the rail's radiated power weighs them: a band's
        sound power grows with ``8.686 / DR_b``, the length of rail that
        radiates, so one poorly damped band outweighs several well damped ones.
        """
        if self.band_mean == "arithmetic":
            return bk.average(rates)
        return 1.0 / bk.average([1.0 / r for r in rates])

    @property
    def needs_decay_positions(self) -> bool:
        """True: the decay rate reads the 29 EN 15461 positions."""
        return True

    def response_distances(self, spacing: float) -> np.ndarray:
        """Distances from the force of the EN 15461 positions, m."""
        return np.array(EN15461_POSITIONS, dtype=float) * spacing

    def response_points(self, case: Case) -> np.ndarray:
        """Return the 29 EN 15461 positions from the case's force, m."""
        return case.force_x + self.response_distances(case.track.spacing)

    def value(self, sample: BandPower) -> Any:
        """Return the bands' EN 15461 decay rates combined by :meth:`combine`, dB/m."""
        dx = position_weights(self.response_distances(sample.spacing))
        return self.combine([en15461_decay_rate(bk.mean_rows(bk.rows(sample.power, g)), dx)
                             for g in self.groups(sample.frequency)])

    def describe(self) -> str:
        """Return the one-line description, with the band mean when it is not arithmetic."""
        text = super().describe()
        return text if self.band_mean == "arithmetic" else f"{text}, {self.band_mean} mean"

    def to_dict(self) -> dict:
        """Return the base description, and ``band_mean`` when it is not arithmetic."""
        data = super().to_dict()
        return data if self.band_mean == "arithmetic" else {**data, "band_mean": self.band_mean}
