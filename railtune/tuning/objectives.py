"""Objectives a damper is tuned for, each numerically and as a CasADi expression.

Every objective is evaluated on the problem's frequency lines inside its band:

``peak``
    max |alpha| over the lines, m/N (in the NLP: a smooth epigraph, never max()).
``band-average``
    sqrt(mean |alpha|^2) over the lines, m/N.
``band-level``
    mean over the one-third-octave bands inside the band of 10 log10(band
    energy), dB re 1 m/N: every band counts equally, as a noise engineer reads a
    spectrum.
``decay-rate``
    mean EN 15461 track decay rate over those bands, dB/m (maximised).

An :class:`Objective` knows its name and units, evaluates on numeric
receptances, and builds its CasADi expression from symbolic ones; weighted sums
(:class:`WeightedSum`) compose them in the Python API.  The receptances it
needs are at the problem's response points, or for the decay rate at the 29
EN 15461 positions from the force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from railtune.analysis.bands import third_octave_bands
from railtune.analysis.decay import EN15461_POSITIONS, position_weights
from railtune.core.errors import RailtuneError

__all__ = ["KINDS", "Objective", "WeightedSum", "band_groups", "band_lines", "objective"]

KINDS = ("peak", "band-average", "band-level", "decay-rate")
UNITS = {"peak": "m/N", "band-average": "m/N", "band-level": "dB re 1 m/N",
         "decay-rate": "dB/m"}


def band_lines(frequency: np.ndarray, band: tuple[float, float]) -> np.ndarray:
    """Return the indices of the frequency lines inside ``band`` (Hz, inclusive)."""
    lo, hi = band
    return np.flatnonzero((frequency >= lo * (1 - 1e-12)) & (frequency <= hi * (1 + 1e-12)))


def band_groups(frequency: np.ndarray, band: tuple[float, float]) -> list[np.ndarray]:
    """Return the line indices of each one-third-octave band (nominal centre in ``band``)."""
    groups = []
    for b in third_octave_bands(*band):
        inside = np.flatnonzero((frequency >= b.lower) & (frequency < b.upper)
                                & (frequency >= band[0] * (1 - 1e-12))
                                & (frequency <= band[1] * (1 + 1e-12)))
        if inside.size:
            groups.append(inside)
    return groups


@dataclass(frozen=True)
class Objective:
    """One objective kind over a band.

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`.
    band : (float, float)
        Frequency band, Hz.
    """

    kind: str
    band: tuple[float, float]

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise RailtuneError(f"objective kind must be one of {KINDS}, got {self.kind!r}")

    @property
    def units(self) -> str:
        """Units of the value."""
        return UNITS[self.kind]

    @property
    def maximise(self) -> bool:
        """True for the decay rate, which is maximised."""
        return self.kind == "decay-rate"

    @property
    def needs_decay_positions(self) -> bool:
        """True if the objective needs the 29 EN 15461 transfer receptances."""
        return self.kind == "decay-rate"

    def response_distances(self, spacing: float) -> np.ndarray:
        """Distances from the force of the decay-rate positions, m."""
        return np.array(EN15461_POSITIONS, dtype=float) * spacing

    def lines(self, frequency: np.ndarray) -> np.ndarray:
        """Return the indices of the grid lines the objective uses."""
        idx = band_lines(frequency, self.band)
        if idx.size == 0:
            raise RailtuneError(
                f"the objective band {self.band[0]:g}-{self.band[1]:g} Hz holds no frequency "
                f"line of the grid {frequency[0]:g}-{frequency[-1]:g} Hz"
            )
        if self.kind in ("band-level", "decay-rate") and not band_groups(frequency, self.band):
            raise RailtuneError(
                f"the objective band {self.band[0]:g}-{self.band[1]:g} Hz holds no "
                f"one-third-octave band with frequency lines"
            )
        return idx

    # -- numeric ------------------------------------------------------------------------

    def evaluate(self, frequency: np.ndarray, alpha: np.ndarray, spacing: float) -> float:
        """Return the objective's value from numeric receptances.

        Parameters
        ----------
        frequency : ndarray, shape (n_frequency,)
            The lines of ``alpha``, Hz.
        alpha : ndarray of complex, shape (n_frequency, n_response)
            Receptances, m/N: at the response points, or for ``decay-rate`` at the
            29 EN 15461 positions (first column at the force).
        spacing : float
            Sleeper spacing, m (for the decay-rate weights).
        """
        return self.evaluate_power(frequency, np.abs(alpha) ** 2, spacing)

    def evaluate_power(self, frequency: np.ndarray, power: np.ndarray, spacing: float) -> float:
        """Return the objective's value from ``power = |alpha|^2`` ((m/N)^2)."""
        idx = self.lines(frequency)
        if self.kind == "peak":
            return math.sqrt(float(np.max(power[idx])))
        if self.kind == "band-average":
            return math.sqrt(float(np.mean(power[idx])))
        groups = band_groups(frequency, self.band)
        if self.kind == "band-level":
            return float(np.mean([10 * np.log10(np.mean(power[g])) for g in groups]))
        weights = position_weights(self.response_distances(spacing))
        rates = []
        for g in groups:
            energy = np.mean(power[g], axis=0)
            rates.append(4.343 / float(np.sum(energy / energy[0] * weights)))
        return float(np.mean(rates))


@dataclass(frozen=True)
class WeightedSum:
    """A weighted sum of objectives, to minimise: ``sum_i w_i * merit_i`` (Python API).

    ``merit_i`` is each term's value in its own units, negated for the decay
    rate (which is maximised), so ``WeightedSum(((1.0, band_level), (0.5, decay)))``
    trades 1 dB of band level against 2 dB/m of decay rate.  The weights carry
    the units; the peak, an epigraph in the NLP, cannot be a term.

    Attributes
    ----------
    terms : tuple of (float, Objective)
        Weights and objectives.
    """

    terms: tuple[tuple[float, Objective], ...]

    def __post_init__(self) -> None:
        if not self.terms:
            raise RailtuneError("a weighted sum needs at least one (weight, objective) term")
        for weight, term in self.terms:
            if not isinstance(term, Objective) or term.kind == "peak":
                raise RailtuneError(
                    f"weighted-sum terms must be band-average, band-level or decay-rate "
                    f"objectives, got {term!r}")
            if not math.isfinite(weight) or weight <= 0:
                raise RailtuneError(f"weights must be finite and > 0, got {weight!r}")

    kind = "weighted-sum"
    units = "weighted merit"
    maximise = False
    needs_decay_positions = False

    @property
    def band(self) -> tuple[float, float]:
        """The span of the terms' bands, Hz."""
        return (min(t.band[0] for _, t in self.terms), max(t.band[1] for _, t in self.terms))

    def lines(self, frequency: np.ndarray) -> np.ndarray:
        """Check every term has lines; return the union of their lines."""
        return np.unique(np.concatenate([t.lines(frequency) for _, t in self.terms]))


def objective(kind: str, band: tuple[float, float]) -> Objective:
    """Return the objective ``kind`` over ``band`` (Hz)."""
    return Objective(kind, (float(band[0]), float(band[1])))
