"""Bloch waves of the periodic track: propagation constants and decay per wave.

A bay of the track (half sleeper, free rail d/2, damper, free rail d/2, half
sleeper) has, in the wave basis of :mod:`railtune.engine.wave`, a symmetric
scattering matrix (rho, tau).  Its transfer matrix from the left end to the
right end,

``T = [[tau - rho tau^-1 rho, rho tau^-1], [-tau^-1 rho, tau^-1]]``,

has four eigenvalues in pairs lambda, 1/lambda (reciprocity): the Bloch
multipliers per bay, ``w(x + d) = lambda w(x)``.  The two with |lambda| < 1
are the waves that decay in +x; each has propagation constant
``gamma = -ln(lambda) / d`` (Np/m + i rad/m) and decay
``-20 log10 |lambda| / d`` dB/m.  The least-decaying wave sets the track's
far-field decay.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from railtune.analysis.plotting import draw_bloch, figure_of, new_axes
from railtune.analysis.results import DecayRateResult
from railtune.core.errors import RailtuneError
from railtune.core.files import csv_table
from railtune.core.frozen import freeze_arrays
from railtune.core.records import Record
from railtune.model.track import Track

__all__ = ["BlochWaves", "bloch_waves"]


@dataclass(frozen=True, eq=False)
class BlochWaves(Record):
    """The two Bloch waves decaying in +x, least-decaying first.

    Attributes
    ----------
    frequency : ndarray, shape (n_frequency,)
        Hz.
    multiplier : ndarray of complex, shape (n_frequency, 2)
        lambda per bay, |lambda| < 1.
    propagation_constant : ndarray of complex, shape (n_frequency, 2)
        gamma = -ln(lambda) / d: real part attenuation (Np/m), imaginary part
        the Bloch wavenumber (rad/m, within the first Brillouin zone).
    decay_db_per_m : ndarray, shape (n_frequency, 2)
        -20 log10 |lambda| / d, dB/m.
    """

    frequency: np.ndarray
    multiplier: np.ndarray
    propagation_constant: np.ndarray
    decay_db_per_m: np.ndarray

    def __post_init__(self) -> None:
        freeze_arrays(self, ("frequency", "multiplier", "propagation_constant", "decay_db_per_m"))

    SUMMARY_HZ = (250.0, 500.0, 1000.0, 2000.0)
    """Frequencies, Hz, at which :meth:`summary` gives the decay of both waves."""

    def summary(self) -> str:
        """Return the lines ``railtune bloch`` prints: both waves' decay (dB/m) at a few lines.

        One line per frequency of :attr:`SUMMARY_HZ` inside the grid, at the
        nearest grid line.
        """
        lines = []
        for f in self.SUMMARY_HZ:
            if self.frequency[0] <= f <= self.frequency[-1]:
                i = int(np.argmin(np.abs(self.frequency - f)))
                lines.append(f"{self.frequency[i]:g} Hz: decay {self.decay_db_per_m[i, 0]:.3f} "
                             f"and {self.decay_db_per_m[i, 1]:.3f} dB/m")
        return "\n".join(lines)

    def to_csv(self, path: str | os.PathLike | None = None) -> str:
        """Return (and write atomically to ``path`` if given) the table as CSV.

        Columns ``frequency_hz,wave,multiplier_re,multiplier_im,
        attenuation_np_per_m,wavenumber_rad_per_m,decay_db_per_m``, one row per
        frequency and wave (wave 1 the least decaying).
        """
        def row(i: int, w: int) -> list:
            lam, gamma = self.multiplier[i, w], self.propagation_constant[i, w]
            return [f"{self.frequency[i]:.10g}", w + 1, f"{lam.real:.10e}", f"{lam.imag:.10e}",
                    f"{gamma.real:.10e}", f"{gamma.imag:.10e}", f"{self.decay_db_per_m[i, w]:.6f}"]

        return csv_table(["frequency_hz", "wave", "multiplier_re", "multiplier_im",
                          "attenuation_np_per_m", "wavenumber_rad_per_m", "decay_db_per_m"],
                         (row(i, w) for i in range(self.frequency.size)
                          for w in range(self.multiplier.shape[1])), path)

    def plot(self, ax: Any = None, *, decay: DecayRateResult | None = None,
             title: str = "") -> Any:
        """Plot the decay (dB/m) of both waves against frequency; return the figure.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw; a new figure is created only when omitted.
        decay : DecayRateResult, optional
            The track's EN 15461 decay rate per band, overlaid as points.
        title : str
            Axes title.

        Returns
        -------
        matplotlib.figure.Figure
            The figure of the axes drawn.
        """
        return figure_of(draw_bloch(new_axes() if ax is None else ax, self, decay=decay,
                                    title=title))


def _inv2(m):
    det = m[..., 0, 0] * m[..., 1, 1] - m[..., 0, 1] * m[..., 1, 0]
    out = np.empty_like(m)
    out[..., 0, 0], out[..., 1, 1] = m[..., 1, 1] / det, m[..., 0, 0] / det
    out[..., 0, 1], out[..., 1, 0] = -m[..., 0, 1] / det, -m[..., 1, 0] / det
    return out


def bloch_waves(track: Track, frequency: np.ndarray) -> BlochWaves:
    """Return the Bloch waves of ``track``'s periodic bay.

    Parameters
    ----------
    track : Track
        Only its rail, support, spacing and damper matter (the bay repeats).
    frequency : array_like
        Frequencies, Hz.
    """
    frequency = np.asarray(frequency, dtype=float).reshape(-1)
    if frequency.size == 0 or np.any(frequency <= 0) or not np.all(np.isfinite(frequency)):
        raise RailtuneError("frequencies must be finite and > 0 Hz")
    bay = track.bay_scattering(frequency)
    n = frequency.size

    def mat(m):
        out = np.empty((n, 2, 2), dtype=complex)
        for i, v in enumerate(m):
            out[:, i // 2, i % 2] = np.broadcast_to(v, (n,))
        return out

    rho, tau = mat(bay.rl), mat(bay.tr)
    tau_inv = _inv2(tau)
    transfer = np.empty((n, 4, 4), dtype=complex)
    transfer[:, :2, :2] = tau - rho @ tau_inv @ rho
    transfer[:, :2, 2:] = rho @ tau_inv
    transfer[:, 2:, :2] = -tau_inv @ rho
    transfer[:, 2:, 2:] = tau_inv
    lam = np.linalg.eigvals(transfer)
    order = np.argsort(np.abs(lam), axis=1)  # the two smallest |lambda| decay in +x
    decaying = np.take_along_axis(lam, order[:, :2], axis=1)
    decaying = decaying[:, ::-1]  # least-decaying (largest |lambda|) first
    gamma = -np.log(decaying) / track.spacing
    decay = -20 * np.log10(np.abs(decaying)) / track.spacing
    return BlochWaves(frequency, decaying, gamma, decay)
