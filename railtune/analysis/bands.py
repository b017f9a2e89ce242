"""One-third-octave bands (base-2, IEC 61260-1) and band energies."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Band", "band_energy", "third_octave_bands"]

_NOMINAL = (10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0)


@dataclass(frozen=True)
class Band:
    """A one-third-octave band.

    Attributes
    ----------
    index : int
        k in ``f_c = 1000 * 2**(k/3)`` (k = 0 is the 1 kHz band).
    centre : float
        Exact mid-band frequency 1000 * 2**(k/3), Hz.
    lower, upper : float
        Exact band edges ``f_c * 2**(-1/6)``, ``f_c * 2**(1/6)``, Hz.
    nominal : float
        Nominal mid-band frequency the band is labelled by (100, 125, 160, ...), Hz.
    """

    index: int
    centre: float
    lower: float
    upper: float
    nominal: float


def _band(k: int) -> Band:
    centre = 1000.0 * 2.0 ** (k / 3)
    decade, step = divmod(k + 30, 10)  # k = -30 is the 1 Hz band: 10 * 10**-1
    nominal = round(_NOMINAL[step] * 10.0 ** (decade - 1), 6)
    return Band(k, centre, centre * 2 ** (-1 / 6), centre * 2 ** (1 / 6), nominal)


def third_octave_bands(f_min: float, f_max: float) -> list[Band]:
    """Return the bands whose nominal mid-band frequency lies in [f_min, f_max], Hz.

    Selecting by the nominal label means a 50-5000 Hz range gives the bands a
    noise engineer names 50 ... 5000 Hz (the exact centres are 49.6 and 5039.7 Hz).
    """
    k_lo = int(np.floor(3 * np.log2(f_min / 1000.0))) - 1
    k_hi = int(np.ceil(3 * np.log2(f_max / 1000.0))) + 1
    bands = (_band(k) for k in range(k_lo, k_hi + 1))
    return [b for b in bands if f_min * (1 - 1e-12) <= b.nominal <= f_max * (1 + 1e-12)]


def band_energy(frequency: np.ndarray, values: np.ndarray, band: Band) -> np.ndarray:
    """Return the mean of ``|values|**2`` over the lines inside ``band``.

    Parameters
    ----------
    frequency : ndarray, shape (n_frequency,)
        Frequency lines, Hz.
    values : ndarray, shape (n_frequency, ...)
        Complex spectra (e.g. receptances, m/N) on those lines.
    band : Band
        The band; lines with ``lower <= f < upper`` count.

    Returns
    -------
    ndarray, shape values.shape[1:]
        Band energy (mean squared magnitude, e.g. (m/N)^2); NaN for a band
        without lines.
    """
    inside = (frequency >= band.lower) & (frequency < band.upper)
    if not inside.any():
        return np.full(values.shape[1:], np.nan)
    return np.mean(np.abs(values[inside]) ** 2, axis=0)
