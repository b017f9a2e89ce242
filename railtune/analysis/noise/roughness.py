"""Roughness spectra: the combined wheel and rail roughness level per wavelength.

A spectrum gives the roughness level ``L_r`` (dB re 1 um, the rms roughness in
one-third-octave wavelength bands) at a set of wavelengths; a band of centre
frequency ``f`` at train speed ``v`` sees the wavelength ``lambda = v / f`` and the
level there is interpolated linearly in ``log lambda``.  A wavelength outside the
spectrum is an error, never an extrapolation: roughness spectra do not follow one
law beyond what was measured.

Spectra come from :data:`ROUGHNESS_PRESETS` (the EN ISO 3095 limit) or from a
CSV file ``wavelength_m,level_db`` (:meth:`RoughnessSpectrum.from_csv`).
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from types import MappingProxyType

import numpy as np

from railtune.core.errors import RailtuneError
from railtune.core.files import number_pairs

__all__ = ["CSV_HEADER", "ROUGHNESS_PRESETS", "RoughnessSpectrum", "interpolate_log_wavelength",
           "iso3095_limit"]

CSV_HEADER = ("wavelength_m", "level_db")
"""The header row of a roughness CSV file: wavelength in m, level in dB re 1 um."""

_SPAN_RTOL = 1e-12
"""How far past a table's end a wavelength still counts as on it (rounding only)."""


def interpolate_log_wavelength(wavelength: np.ndarray | float, table_wavelength: np.ndarray,
                               table_level: np.ndarray) -> tuple[np.ndarray, float | None]:
    """Return a table's values at ``wavelength``, linear in ``log lambda``, and any miss.

    Parameters
    ----------
    wavelength : float or array_like
        Wavelengths, m.
    table_wavelength, table_level : ndarray
        The table, wavelengths increasing, m.

    Returns
    -------
    values : ndarray
        The interpolated values, of the shape of ``wavelength``.
    outside : float or None
        The first wavelength outside the table's span (NaN included), which the
        caller refuses (no extrapolation); None when every one is inside.
    """
    lam = np.asarray(wavelength, dtype=float)
    lo, hi = float(table_wavelength[0]), float(table_wavelength[-1])
    inside = (lam >= lo * (1 - _SPAN_RTOL)) & (lam <= hi * (1 + _SPAN_RTOL))  # NaN: outside
    outside = None if np.all(inside) else float(np.ravel(lam[~inside])[0])
    clipped = np.clip(lam, lo, hi)  # the tolerance only
    return np.interp(np.log(clipped), np.log(table_wavelength), table_level), outside


@dataclass(frozen=True, eq=False)
class RoughnessSpectrum:
    """A roughness level spectrum, dB re 1 um, against wavelength.

    Attributes
    ----------
    wavelength : ndarray, shape (n,)
        Wavelengths, m, strictly decreasing or increasing as given (stored
        increasing), n >= 2.
    level : ndarray, shape (n,)
        Roughness levels ``L_r = 20 lg(r_rms / 1 um)`` at those wavelengths, dB re 1 um.
    name : str
        What the spectrum is: a preset's name or the file it was read from.

    Raises
    ------
    RailtuneError
        For fewer than two points, non-finite or non-positive wavelengths,
        non-finite levels, or wavelengths that are not strictly monotonic
        (unsorted or repeated).
    """

    wavelength: np.ndarray
    level: np.ndarray
    name: str = ""

    def __post_init__(self) -> None:
        lam = np.array(self.wavelength, dtype=float).reshape(-1)
        lev = np.array(self.level, dtype=float).reshape(-1)
        where = f"roughness spectrum {self.name!r}" if self.name else "roughness spectrum"
        if lam.size != lev.size or lam.size < 2:
            raise RailtuneError(f"{where}: needs at least two (wavelength, level) points of "
                                f"equal number, got {lam.size} wavelengths and {lev.size} levels")
        if not np.all(np.isfinite(lam)) or np.any(lam <= 0):
            raise RailtuneError(f"{where}: wavelengths must be finite and > 0 m")
        if not np.all(np.isfinite(lev)):
            raise RailtuneError(f"{where}: levels must be finite numbers in dB re 1 um")
        step = np.diff(lam)
        if not (np.all(step > 0) or np.all(step < 0)):
            raise RailtuneError(f"{where}: wavelengths must be strictly increasing or "
                                f"decreasing (sorted, none repeated)")
        order = np.argsort(lam)
        for name, arr in (("wavelength", lam[order]), ("level", lev[order])):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def span(self) -> tuple[float, float]:
        """The shortest and longest wavelength of the spectrum, m."""
        return float(self.wavelength[0]), float(self.wavelength[-1])

    def covers(self, wavelength: float) -> bool:
        """Return whether ``wavelength`` (m) lies within the spectrum's span."""
        return interpolate_log_wavelength(wavelength, self.wavelength, self.level)[1] is None

    def level_at(self, wavelength: np.ndarray | float) -> np.ndarray:
        """Return the level, dB re 1 um, interpolated linearly in ``log lambda``.

        Parameters
        ----------
        wavelength : float or array_like
            Wavelengths, m, within :attr:`span`.

        Raises
        ------
        RailtuneError
            For a wavelength outside the span (no extrapolation).
        """
        values, outside = interpolate_log_wavelength(wavelength, self.wavelength, self.level)
        if outside is not None:
            lo, hi = self.span
            raise RailtuneError(f"roughness spectrum {self.name!r} covers {lo:g}-{hi:g} m; "
                                f"wavelengths outside it are not extrapolated")
        return values

    @classmethod
    def from_csv(cls, path: str | Path) -> RoughnessSpectrum:
        """Read a spectrum from a CSV file with the header ``wavelength_m,level_db``.

        One row per point: the wavelength in m and the level in dB re 1 um; blank
        lines are skipped; the wavelengths must be strictly monotonic.

        Raises
        ------
        RailtuneError
            One line naming the file (and the row) for a file that is missing or
            unreadable, a wrong header, a row that is not two numbers, a
            non-finite value, or unsorted or repeated wavelengths.
        """
        path = Path(path)
        pairs = number_pairs(path, "roughness", CSV_HEADER,
                             "wavelength in m and level in dB re 1 um")
        wavelength = [lam for _, _, lam, _ in pairs]
        level = [lev for _, _, _, lev in pairs]
        try:
            return cls(np.array(wavelength), np.array(level), str(path))
        except RailtuneError as exc:
            raise RailtuneError(f"roughness file {path}: "
                                f"{str(exc).split(': ', 1)[-1]}") from None


def iso3095_limit() -> RoughnessSpectrum:
    """Return the EN ISO 3095:2013 rail roughness limit (Figure 2), 0.4 m to 3.15 mm.

    The 22 one-third-octave levels, dB re 1 um, of the reference track's rail
    roughness limit, by nominal band wavelength, as transcribed in the open-source
    ``phonometry`` project (see ``railtune/data/iso3095_rail_roughness_limit.toml``
    for the provenance).  A transcription, not the standard: check it against your
    copy of EN ISO 3095.  The nominal wavelengths are used as printed (they differ
    from the exact base-ten ones ``10**(n/10)`` m by up to 0.6 %).
    """
    text = (resources.files("railtune.data").joinpath("iso3095_rail_roughness_limit.toml")
            .read_text())
    data = tomllib.loads(text)
    return RoughnessSpectrum(np.array(data["wavelength_m"]), np.array(data["level_db"]),
                             "iso3095-limit")


ROUGHNESS_PRESETS: Mapping[str, Callable[[], RoughnessSpectrum]] = MappingProxyType({
    "iso3095-limit": iso3095_limit,
})
"""Roughness spectra by the name the noise spec's roughness is chosen by."""
