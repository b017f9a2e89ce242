"""``noise``: the A-weighted rolling-noise sound power level of the sources a problem sums."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from railtune.analysis.bands import third_octave_bands
from railtune.analysis.decay import EN15461_POSITIONS, en15461_decay_rate, position_weights
from railtune.core import backend as bk
from railtune.core.errors import RailtuneError
from railtune.model.case import Case
from railtune.objectives.base import BandPower, Objective, option, spans

if TYPE_CHECKING:  # the noise model loads with the first noise objective only
    from railtune.analysis.noise.model import NoiseBands

__all__ = ["Noise"]


@dataclass(frozen=True, kw_only=True)
class Noise(Objective):
    """The A-weighted rolling-noise sound power level ``L_WA``, dB(A) re 1 pW.

    Of every source the scenario's noise constants sum (``sources``): the rail
    alone, or with the sleepers and the wheel the total
    (:func:`railtune.analysis.noise.sound_power_level_a`).  Per scenario, at
    its train speed, one-third-octave band ``i`` radiates ``W_i = C_i S_i /
    Delta_i``, with ``S_i`` the band mean of ``omega^2 |alpha_r / (alpha_r +
    alpha_w + alpha_c)|^2`` at the contact (the force point), ``Delta_i`` the
    EN 15461 decay rate of the band from the 29 positions, and ``C_i``
    everything that does not depend on the damper.  The bands are those of the
    noise constants, their lines all the grid lines between each band's edges.

    With :attr:`sleepers`, the response points go on past the 29 EN 15461
    positions to every support of the truncated track, and the sleepers
    radiate from ``E = sum_j |alpha(x_j, x_0)|^2``.
    """

    kind: ClassVar[str] = "noise"
    units: ClassVar[str] = "dB(A) re 1 pW"
    needs_noise: ClassVar[bool] = True

    sleepers: bool = option(False, in_file=False,
                            description="sum the sleepers' vibration over every support "
                                        "(a truncated track only)")

    @property
    def n_decay(self) -> int:
        """The number of EN 15461 positions, the first response points."""
        return len(EN15461_POSITIONS)

    @property
    def needs_decay_positions(self) -> bool:
        """True: the decay rates read the 29 EN 15461 positions."""
        return True

    def bands(self) -> list:
        """Return the one-third-octave bands (nominal centre in the objective band)."""
        return third_octave_bands(*self.band)

    def band_spans(self, frequency: np.ndarray) -> list:
        """Return each band and its span in the grid: all of the band the grid holds."""
        return spans(self.bands(), frequency)

    def lines(self, frequency: np.ndarray) -> np.ndarray:
        """Return the grid lines of the bands, each band's from its lower to its upper edge."""
        bands = self.bands()
        if not bands:
            raise RailtuneError(f"the noise objective's band {self.band[0]:g}-{self.band[1]:g} "
                                f"Hz holds no one-third-octave band centre")
        frequency = np.asarray(frequency)
        idx = np.concatenate([np.flatnonzero((frequency >= b.lower) & (frequency < b.upper))
                              for b in bands])  # band after band, as NoiseBands.line_index
        if idx.size == 0:
            raise RailtuneError(
                f"the noise bands {bands[0].nominal:g}-{bands[-1].nominal:g} Hz hold no "
                f"frequency line of the grid {frequency[0]:g}-{frequency[-1]:g} Hz")
        return idx

    def response_distances(self, spacing: float) -> np.ndarray:
        """Distances from the force of the EN 15461 positions, m."""
        return np.array(EN15461_POSITIONS, dtype=float) * spacing

    def response_points(self, case: Case) -> np.ndarray:
        """Return the 29 EN 15461 positions from the case's force, m (the force first).

        With :attr:`sleepers`, every support of the truncated track follows them.

        Raises
        ------
        RailtuneError
            With :attr:`sleepers` on the infinite track (whose sleeper sum needs
            the damped bay's Bloch waves, which the NLP does not carry).
        """
        points = case.force_x + self.response_distances(case.track.spacing)
        if not self.sleepers:
            return points
        if case.track.infinite:
            raise RailtuneError(
                "the noise objective sums the sleepers over the supports of a truncated "
                "track; on the infinite track give a number of sleepers (200, say) or leave "
                "the sleepers out of the noise sources", field="track.sleepers",
                value="infinite")
        from railtune.analysis.noise.sleeper import support_positions

        return np.append(points, support_positions(case.track, case.force_x))

    def value(self, sample: BandPower) -> Any:
        """Return ``L_WA`` (dB(A) re 1 pW) from the power at the positions and the contact.

        ``sample.power`` is ``|alpha|^2`` on :meth:`lines` at :meth:`response_points`
        (the 29 positions, then the supports with :attr:`sleepers`) and
        ``sample.contact`` the receptance at the force point on the same lines;
        ``sample.noise`` the scenario's constants, whose ``sources`` are summed.
        """
        from railtune.analysis.noise import sound_power_level_a

        noise, power = sample.noise, sample.power
        if noise is None:
            raise RailtuneError("the noise objective needs each scenario's rolling-noise "
                                "constants: tune it from a problem that describes the noise "
                                "(train speeds, roughness, ...)")
        if ("sleeper" in noise.sources) != self.sleepers:
            raise RailtuneError(f"the noise objective (sleepers={self.sleepers}) and its "
                                f"constants (sources {list(noise.sources)}) disagree")
        energy = bk.sum_columns(bk.columns(power, self.n_decay, None)) if self.sleepers else None
        return sound_power_level_a(noise, sample.contact,
                                   self.band_rates(power, sample.spacing, noise), energy)

    def band_rates(self, power: Any, spacing: float, noise: NoiseBands) -> list:
        """Return the EN 15461 decay rate (dB/m) of each of ``noise``'s bands from ``power``."""
        dx = position_weights(self.response_distances(spacing))
        decay = bk.columns(power, 0, self.n_decay)
        return [en15461_decay_rate(bk.mean_rows(bk.rows(decay, np.arange(a, b))), dx)
                for a, b in noise.band_slices]
