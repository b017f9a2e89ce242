"""The result of the rolling-noise calculation: band spectra and A-weighted totals per speed."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from railtune.analysis.noise.weighting import a_weighted_total
from railtune.analysis.plotting import draw_noise, draw_noise_sources, figure_of, new_axes
from railtune.core.files import csv_table
from railtune.core.frozen import freeze_arrays
from railtune.core.records import Record

__all__ = ["CSV_COLUMNS", "NoiseResult", "total_change"]

CSV_COLUMNS = ("speed_kmh", "band_hz", "wavelength_m", "roughness_db", "contact_filter_db",
               "rail_velocity_db", "decay_rate_db_per_m", "radiation_ratio", "sound_power_db",
               "a_weighting_db")
"""Columns of :meth:`NoiseResult.to_csv`; ``sound_power_bare_db`` follows with a damper."""


def total_change(rail_change: Any, rail_share: float) -> Any:
    """Return the change of the total A-weighted rolling noise, dB(A), from the rail's.

    ``10 lg((1 - s) + s 10**(Delta L_A,rail / 10))`` for a rail radiating the share
    ``s`` of the total A-weighted rolling-noise power, the rest (wheels) unchanged:
    0 at ``s = 0``, the rail's change at ``s = 1``.  Like ``Delta L_A,rail`` it is
    negative for a reduction; written as a reduction, ``-10 lg(...)`` is the same
    number with the sign turned (positive for a quieter track).
    """
    return 10 * np.log10((1 - rail_share) + rail_share * 10 ** (np.asarray(rail_change) / 10))


@dataclass(frozen=True, eq=False)
class NoiseResult(Record):
    """The rail's rolling noise per speed and one-third-octave band.

    The track as given (with its damper, if any) and, with a damper, the same
    track without it ("bare").  Arrays are read-only; per-speed arrays have the
    speeds along the first axis.

    Attributes
    ----------
    speeds : ndarray, shape (n_speed,)
        Train speeds, km/h.
    band : ndarray, shape (n_band,)
        Nominal band centres, Hz.
    centre : ndarray, shape (n_band,)
        Exact base-ten band centres ``f_i``, Hz.
    wavelength : ndarray, shape (n_speed, n_band)
        Roughness wavelength ``v / f_i``, m.
    roughness_db : ndarray, shape (n_speed, n_band)
        Roughness level, dB re 1 um.
    contact_filter_db : ndarray, shape (n_speed, n_band)
        ``10 lg |H_i|^2``, dB.
    rail_velocity_db : ndarray, shape (n_speed, n_band)
        Rail velocity level at the contact, dB re 5e-8 m/s.
    decay_rate : ndarray, shape (n_band,)
        EN 15461 track decay rate, dB/m.
    radiation_ratio : ndarray, shape (n_band,)
        ``sigma_i``.
    sound_power_db : ndarray, shape (n_speed, n_band)
        Rail sound power level ``L_W,i``, dB re 1 pW.
    a_weighting_db : ndarray, shape (n_band,)
        ``A_i``, dB (IEC 61672-1).
    level_a : ndarray, shape (n_speed,)
        ``L_WA = 10 lg sum 10**((L_W,i + A_i) / 10)``, dB(A) re 1 pW.
    rail_velocity_bare_db, sound_power_bare_db : ndarray, shape (n_speed, n_band), or None
        The same for the bare track (None without a damper).
    decay_rate_bare : ndarray, shape (n_band,), or None
        The bare track's decay rate, dB/m.
    level_a_bare : ndarray, shape (n_speed,), or None
        The bare track's ``L_WA``, dB(A).
    rail_share : float or None
        Share of the total rolling noise the rail radiates, for :attr:`total_change`.
    label : str
        What was computed, for legends.
    sources : tuple of str
        The sources summed in the total (``"rail"``, ``"sleeper"``, ``"wheel"``).
    sleeper_radiation_ratio : ndarray, shape (n_band,), or None
        ``sigma_s,i`` of the sleepers.
    sleeper_power_db, sleeper_power_bare_db : ndarray, shape (n_speed, n_band), or None
        The sleepers' sound power level, all supports together, dB re 1 pW, with the
        damper and bare.
    wheel_power_db : ndarray, shape (n_speed, n_band), or None
        The wheel's sound power level per contact, dB re 1 pW (the same bare).
    """

    speeds: np.ndarray
    band: np.ndarray
    centre: np.ndarray
    wavelength: np.ndarray
    roughness_db: np.ndarray
    contact_filter_db: np.ndarray
    rail_velocity_db: np.ndarray
    decay_rate: np.ndarray
    radiation_ratio: np.ndarray
    sound_power_db: np.ndarray
    a_weighting_db: np.ndarray
    level_a: np.ndarray
    rail_velocity_bare_db: np.ndarray | None = None
    sound_power_bare_db: np.ndarray | None = None
    decay_rate_bare: np.ndarray | None = None
    level_a_bare: np.ndarray | None = None
    rail_share: float | None = None
    label: str = ""
    sources: tuple[str, ...] = ("rail",)
    sleeper_radiation_ratio: np.ndarray | None = None
    sleeper_power_db: np.ndarray | None = None
    sleeper_power_bare_db: np.ndarray | None = None
    wheel_power_db: np.ndarray | None = None

    def __post_init__(self) -> None:
        freeze_arrays(self)

    def source_power_db(self, source: str, bare: bool = False) -> np.ndarray:
        """Return the sound power level of one source per speed and band, dB re 1 pW.

        Parameters
        ----------
        source : {"rail", "sleeper", "wheel"}
            One of :attr:`sources`.
        bare : bool
            The bare track's (the wheel's is the same either way).

        Raises
        ------
        ValueError
            For a source not computed, or ``bare`` without a damper.
        """
        if source not in self.sources:
            raise ValueError(f"no {source!r} source in this result (sources: "
                             f"{', '.join(self.sources)})")
        if bare and self.level_a_bare is None:
            raise ValueError("no bare track in this result (the track has no damper)")
        table = {"rail": self.sound_power_bare_db if bare else self.sound_power_db,
                 "sleeper": self.sleeper_power_bare_db if bare else self.sleeper_power_db,
                 "wheel": self.wheel_power_db}[source]
        assert table is not None
        return table

    def total_power_db(self, bare: bool = False) -> np.ndarray:
        """Return the sources' summed sound power level per speed and band, dB re 1 pW."""
        return 10 * np.log10(sum(10 ** (self.source_power_db(name, bare) / 10)
                                 for name in self.sources))

    def source_level_a(self, source: str, bare: bool = False) -> np.ndarray:
        """Return one source's ``L_WA`` per speed, dB(A) re 1 pW."""
        return a_weighted_total(self.source_power_db(source, bare), self.a_weighting_db)

    def level_a_total(self, bare: bool = False) -> np.ndarray:
        """Return ``L_WA,total`` of :attr:`sources` per speed, dB(A) re 1 pW."""
        return a_weighted_total(self.total_power_db(bare), self.a_weighting_db)

    @property
    def delta_a_total(self) -> np.ndarray | None:
        """``Delta L_A,total``, damped - bare, dB(A) per speed (None without a damper)."""
        if self.level_a_bare is None:
            return None
        return self.level_a_total() - self.level_a_total(bare=True)

    def share_a(self, source: str) -> np.ndarray:
        """Return one source's share of the A-weighted total power per speed (0 to 1)."""
        return 10 ** ((self.source_level_a(source) - self.level_a_total()) / 10)

    @property
    def delta_a(self) -> np.ndarray | None:
        """``Delta L_A = L_WA(damped) - L_WA(bare)``, dB(A), per speed (None without damper).

        Negative for a reduction.
        """
        return None if self.level_a_bare is None else self.level_a - self.level_a_bare

    @property
    def total_change(self) -> np.ndarray | None:
        """Change of the total rolling noise, dB(A), per speed, given :attr:`rail_share`.

        ``10 lg((1 - s) + s 10**(Delta L_A / 10))``, negative for a reduction
        (:func:`total_change`); None without a damper or a rail share.
        """
        if self.delta_a is None or self.rail_share is None:
            return None
        return total_change(self.delta_a, self.rail_share)

    def summary(self) -> str:
        """Return the lines ``railtune noise`` prints after its heading.

        The rail alone: one line per speed, its ``L_WA`` bare, with the damper,
        the change and (with :attr:`rail_share`) the change of the total rolling
        noise.  More sources: a table per speed of each source's and the total's
        ``L_WA``, bare, with the damper, the change and its share of the total.
        """
        lines = self._rail_lines() if self.sources == ("rail",) else self._source_lines()
        return "\n".join(lines)

    def _rail_lines(self) -> list[str]:
        lines = []
        bare, delta = self.level_a_bare, self.delta_a  # both None without a damper
        for s, speed in enumerate(self.speeds):
            if bare is None or delta is None:
                lines.append(f"{speed:g} km/h: L_WA {self.level_a[s]:.1f} dB(A)")
                continue
            text = (f"{speed:g} km/h: L_WA bare {bare[s]:.1f} dB(A), with damper "
                    f"{self.level_a[s]:.1f} dB(A), change {delta[s]:+.2f} dB(A)")
            change = self.total_change
            if change is not None:
                text += (f"; total rolling noise (rail share {self.rail_share:g}) "
                         f"{change[s]:+.2f} dB(A)")
            lines.append(text)
        return lines

    def _source_lines(self) -> list[str]:
        damped = self.level_a_bare is not None
        names = [*self.sources, "total"]
        width = max(len(n) for n in names) + 2
        header = (f"{'source':<{width}}{'bare':>12}{'with damper':>14}{'change':>10}"
                  f"{'share':>8}" if damped else f"{'source':<{width}}{'L_WA':>12}{'share':>8}")
        lines = []
        for s, speed in enumerate(self.speeds):
            lines += [f"{speed:g} km/h (L_WA in dB(A) re 1 pW; share of the A-weighted total "
                      f"with the track as given):", header]
            for name in names:
                level = (self.level_a_total() if name == "total"
                         else self.source_level_a(name))[s]
                share = 1.0 if name == "total" else float(self.share_a(name)[s])
                if not damped:
                    lines.append(f"{name:<{width}}{level:>12.1f}{share:>8.0%}")
                    continue
                bare = (self.level_a_total(bare=True) if name == "total"
                        else self.source_level_a(name, bare=True))[s]
                lines.append(f"{name:<{width}}{bare:>12.1f}{level:>14.1f}"
                             f"{level - bare:>+10.2f}{share:>8.0%}")
        return lines

    def to_csv(self, path: str | os.PathLike | None = None) -> str:
        """Return (and write to ``path`` if given) the table as CSV.

        Columns :data:`CSV_COLUMNS` (``speed_kmh,band_hz,wavelength_m,roughness_db,
        contact_filter_db,rail_velocity_db,decay_rate_db_per_m,radiation_ratio,
        sound_power_db,a_weighting_db``; ``sound_power_db`` is the rail's) and, with
        a damper, ``sound_power_bare_db``; with the sleepers ``sleeper_power_db``
        (and ``sleeper_power_bare_db``), with the wheel ``wheel_power_db``, and with
        more than the rail ``total_power_db`` (and ``total_power_bare_db``): one row
        per speed and band, speed after speed.  The velocity, decay-rate and
        sound-power columns are the track's as given (with its damper).
        """
        extra = self._extra_columns()
        rows = []
        for s, speed in enumerate(self.speeds):
            for i, band in enumerate(self.band):
                row = [f"{speed:g}", f"{band:g}", f"{self.wavelength[s, i]:.8g}",
                       f"{self.roughness_db[s, i]:.6f}", f"{self.contact_filter_db[s, i]:.6f}",
                       f"{self.rail_velocity_db[s, i]:.6f}", f"{self.decay_rate[i]:.6f}",
                       f"{self.radiation_ratio[i]:.8g}", f"{self.sound_power_db[s, i]:.6f}",
                       f"{self.a_weighting_db[i]:.6f}"]
                row += [f"{values[s, i]:.6f}" for values in extra.values()]
                rows.append(row)
        return csv_table([*CSV_COLUMNS, *extra], rows, path)

    def _extra_columns(self) -> dict[str, np.ndarray]:
        """Return the CSV's columns after :data:`CSV_COLUMNS`, by name: bare and per source."""
        bare = self.level_a_bare is not None
        columns: dict[str, np.ndarray] = {}
        if bare:
            columns["sound_power_bare_db"] = self.source_power_db("rail", bare=True)
        if "sleeper" in self.sources:
            columns["sleeper_power_db"] = self.source_power_db("sleeper")
            if bare:
                columns["sleeper_power_bare_db"] = self.source_power_db("sleeper", bare=True)
        if "wheel" in self.sources:
            columns["wheel_power_db"] = self.source_power_db("wheel")
        if self.sources != ("rail",):
            columns["total_power_db"] = self.total_power_db()
            if bare:
                columns["total_power_bare_db"] = self.total_power_db(bare=True)
        return columns

    def plot(self, ax: Any = None, *, title: str = "") -> Any:
        """Plot the A-weighted band spectra ``L_W,i + A_i``, bare and damped; return the figure.

        The rail alone: one colour per speed, the track as given solid, the bare
        track dashed; the legend gives each curve's ``L_WA`` in dB(A).  With more
        sources: one axes per speed, each source and the total in its colour, bare
        dashed, with their ``L_WA`` in the legend.

        Parameters
        ----------
        ax : matplotlib.axes.Axes or sequence of them, optional
            Where to draw (one per speed with several sources); a new figure is
            created only when omitted.
        title : str
            Axes title.

        Returns
        -------
        matplotlib.figure.Figure
            The figure of the axes drawn (one axes, or one per speed).
        """
        if self.sources == ("rail",):
            return figure_of(draw_noise(new_axes() if ax is None else ax, self, title=title))
        axes = np.ravel(new_axes(len(self.speeds)) if ax is None else ax)
        if axes.size != len(self.speeds):
            raise ValueError(f"plot needs one axes per speed ({len(self.speeds)}), got "
                             f"{axes.size}")
        for s, axis in enumerate(axes):
            draw_noise_sources(axis, self, s, title=title)
        return figure_of(axes)
