"""Result objects of the receptance and decay-rate computations.

Each result follows the results' protocol: ``to_dict``/``from_dict`` (a
record, :mod:`railtune.core.records`), ``to_csv`` (its table), ``plot(ax=None)``
(returns the figure it drew on, creating one only when no axes are given) and
``summary()`` (the lines the command line prints of it).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from railtune.analysis.plotting import draw_decay_rate, draw_receptance, figure_of, new_axes
from railtune.core.errors import RailtuneError
from railtune.core.files import csv_table
from railtune.core.frozen import freeze_arrays
from railtune.core.records import Record

__all__ = ["DecayRateResult", "ReceptanceResult"]


@dataclass(frozen=True, eq=False)
class ReceptanceResult(Record):
    """Receptance of a track at a set of response points.

    Attributes
    ----------
    frequency : ndarray, shape (n_frequency,)
        Frequencies, Hz.
    x : ndarray, shape (n_response,)
        Response positions, m.
    force_x : float
        Force position, m.
    values : ndarray of complex, shape (n_frequency, n_response)
        Receptance alpha(x, x0, f), m/N: displacement per unit force, both
        positive downwards, time convention e^{i omega t}.
    label : str
        What was computed (problem name, "bare track", ...), for legends.
    """

    frequency: np.ndarray
    x: np.ndarray
    force_x: float
    values: np.ndarray
    label: str = ""

    def __post_init__(self) -> None:
        freeze_arrays(self, ("frequency", "x", "values"))

    def magnitude_db(self) -> np.ndarray:
        """Return ``20 log10 |alpha|``, dB re 1 m/N, shape (n_frequency, n_response)."""
        return 20 * np.log10(np.abs(self.values))

    def mobility(self) -> np.ndarray:
        """Return the mobility ``i omega alpha``, m/(N s)."""
        return 2j * np.pi * self.frequency[:, None] * self.values

    def accelerance(self) -> np.ndarray:
        """Return the accelerance ``-omega^2 alpha``, m/(N s^2)."""
        return -((2 * np.pi * self.frequency[:, None]) ** 2) * self.values

    def summary(self, *, bare: ReceptanceResult | None = None,
                ppr_hz: float | None = None) -> str:
        """Return the lines ``railtune receptance`` prints of each response point.

        The largest magnitude (dB re 1 m/N) and its frequency; given the bare
        track's receptance at the same points and its pinned-pinned resonance,
        also both magnitudes at the grid line nearest that resonance.
        """
        db = self.magnitude_db()
        db_bare = None if bare is None else bare.magnitude_db()
        lines = []
        for j, x in enumerate(self.x):
            i = int(np.argmax(db[:, j]))
            text = f"x = {x:.4f} m: max {db[i, j]:.1f} dB re 1 m/N at {self.frequency[i]:g} Hz"
            if db_bare is not None and ppr_hz is not None:
                k = int(np.argmin(np.abs(self.frequency - ppr_hz)))
                text += (f"; at {self.frequency[k]:g} Hz {db[k, j]:.1f} dB with damper, "
                         f"{db_bare[k, j]:.1f} dB bare")
            lines.append(text)
        return "\n".join(lines)

    def to_csv(self, path: str | os.PathLike | None = None) -> str:
        """Return (and write to ``path`` if given) the table as CSV.

        Columns ``frequency_hz,x_m,receptance_re,receptance_im,magnitude_db``,
        one row per frequency and response point (dB re 1 m/N).
        """
        db = self.magnitude_db()
        rows = ([f"{f:.10g}", f"{x:.10g}", f"{self.values[i, j].real:.10e}",
                 f"{self.values[i, j].imag:.10e}", f"{db[i, j]:.6f}"]
                for i, f in enumerate(self.frequency) for j, x in enumerate(self.x))
        return csv_table(["frequency_hz", "x_m", "receptance_re", "receptance_im",
                          "magnitude_db"], rows, path)

    def plot(self, ax: Any = None, *, bare: ReceptanceResult | None = None,
             ppr_hz: float | None = None, natural_hz: Any = None, title: str = "") -> Any:
        """Plot the magnitude (dB re 1 m/N) against log frequency; return the figure.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw; a new figure is created only when omitted.
        bare : ReceptanceResult, optional
            The bare track's receptance at the same points, drawn dashed.
        ppr_hz : float, optional
            Pinned-pinned resonance of the bare track, Hz, marked.
        natural_hz : sequence of float, optional
            The damper's blocked-rail natural frequencies, Hz, marked.
        title : str
            Axes title (default: the force position).

        Returns
        -------
        matplotlib.figure.Figure
            The figure of the axes drawn: one line per response point (plus the
            bare track's).
        """
        return figure_of(draw_receptance(new_axes() if ax is None else ax, self, bare=bare,
                                         ppr_hz=ppr_hz, natural_hz=natural_hz, title=title))


@dataclass(frozen=True, eq=False)
class DecayRateResult(Record):
    """Track decay rate per one-third-octave band (EN 15461).

    Attributes
    ----------
    band : ndarray, shape (n_band,)
        Nominal mid-band frequencies, Hz.
    centre : ndarray, shape (n_band,)
        Exact mid-band frequencies 1000 * 2**(k/3), Hz.
    decay_rate : ndarray, shape (n_band,)
        Decay rate, dB/m.
    iso3095_limit : ndarray, shape (n_band,)
        EN ISO 3095 vertical lower limit, dB/m (NaN where none; see
        :data:`railtune.analysis.decay.ISO3095_VERTICAL_LIMIT` for provenance).
    lines : ndarray of int, shape (n_band,)
        Number of frequency lines inside each band.
    distances : ndarray, shape (29,)
        Response distances from the force, m.
    force_x : float
        Force position, m.
    label : str
        What was computed, for legends.
    """

    band: np.ndarray
    centre: np.ndarray
    decay_rate: np.ndarray
    iso3095_limit: np.ndarray
    lines: np.ndarray
    distances: np.ndarray
    force_x: float
    label: str = ""

    def __post_init__(self) -> None:
        freeze_arrays(self, ("band", "centre", "decay_rate", "iso3095_limit", "lines", "distances"))

    def summary(self, *, bare: DecayRateResult | None = None,
                columns: Mapping[str, Mapping[float, float]] | None = None) -> str:
        """Return the table ``railtune decay-rate`` prints: one row per band.

        The decay rate (dB/m) and the EN ISO 3095 limit (blank where none), with
        the bare track's decay rate when given, and ``columns`` (values by
        nominal band, dB/m, named ``<name>_db_per_m``) after them.
        """
        extra = dict(columns or {})
        lines = ["band_hz  decay_rate_db_per_m  iso3095_limit" + ("  bare" if bare else "")
                 + "".join(f"  {name.removesuffix('_db_per_m')}" for name in extra)]
        for i, band in enumerate(self.band):
            lim = self.iso3095_limit[i]
            row = f"{band:7g}  {self.decay_rate[i]:19.3f}  {'' if np.isnan(lim) else lim:>13}"
            if bare is not None:
                row += f"  {bare.decay_rate[i]:.3f}"
            for values in extra.values():
                row += (f"  {values[float(band)]:13.3f}" if float(band) in values
                        else f"  {'':>13}")
            lines.append(row)
        return "\n".join(lines)

    def to_csv(self, path: str | os.PathLike | None = None, *,
               bare: DecayRateResult | None = None,
               columns: Mapping[str, Mapping[float, float]] | None = None) -> str:
        """Return (and write to ``path`` if given) the table as CSV.

        Columns ``band_hz,decay_rate_db_per_m,iso3095_vertical_limit_db_per_m``
        and, given the bare track's result on the same bands,
        ``decay_rate_bare_db_per_m``; the limit is empty where EN ISO 3095
        gives none.  ``columns`` adds named columns of values by nominal band
        (dB/m; empty in the bands they do not give), e.g. a measurement.
        """
        header = ["band_hz", "decay_rate_db_per_m", "iso3095_vertical_limit_db_per_m"]
        if bare is not None:
            if not np.array_equal(bare.band, self.band):
                raise RailtuneError("the bare track's decay rate must be on the same bands")
            header.append("decay_rate_bare_db_per_m")
        extra = dict(columns or {})
        header += list(extra)
        rows = []
        for i, (band, dr, lim) in enumerate(zip(self.band, self.decay_rate, self.iso3095_limit,
                                                strict=True)):
            row = [f"{band:g}", f"{dr:.6f}", "" if np.isnan(lim) else f"{lim:.2f}"]
            if bare is not None:
                row.append(f"{bare.decay_rate[i]:.6f}")
            row += ["" if float(band) not in v else f"{v[float(band)]:.6f}"
                    for v in extra.values()]
            rows.append(row)
        return csv_table(header, rows, path)

    def plot(self, ax: Any = None, *, bare: DecayRateResult | None = None,
             title: str = "") -> Any:
        """Plot the decay rate (dB/m) per band with the EN ISO 3095 limit; return the figure.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw; a new figure is created only when omitted.
        bare : DecayRateResult, optional
            The bare track's decay rate, drawn dashed.
        title : str
            Axes title.

        Returns
        -------
        matplotlib.figure.Figure
            The figure of the axes drawn.
        """
        return figure_of(draw_decay_rate(new_axes() if ax is None else ax, self, bare=bare,
                                         title=title))
