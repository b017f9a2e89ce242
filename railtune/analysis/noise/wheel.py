r"""The wheel's sound power per contact: a transfer function from roughness to power.

railtune's rolling-noise model works per wheel/rail contact.  The wheel's part is
given as a transfer function ``L_H,wheel,i`` per contact and one-third-octave band
``i``, dB: the sound power the wheel radiates, dB re 1 pW, when the (filtered)
roughness at its contact has the level 0 dB re 1 um.  Then, per contact,

.. math:: L_{W,\mathrm{wheel},i} = L_{R,i} + A_i + L_{H,\mathrm{wheel},i}
          \quad \text{(dB re 1 pW)},

with ``L_R,i`` the combined wheel and rail roughness level at the contact, dB re
1 um, and ``A_i`` the contact filter, dB (:meth:`WheelTransfer.sound_power_db`):
CNOSSOS-EU's eq. (2.3.9), ``L_W,0,VEH,i = L_R,TOT,i + L_H,VEH,i + 10 lg N_a``
(Directive (EU) 2015/996 Annex II 2.3.2; ``L_R,TOT,i = L_R,i + A_3,i``, eq. 2.3.7),
written for one contact instead of ``N_a`` axles.

A transfer function comes from a preset of :data:`WHEEL_PRESETS` or from a CSV file
``band_hz,transfer_db`` (:meth:`WheelTransfer.from_csv`).

From CNOSSOS-EU's per-axle tables to one contact
------------------------------------------------
The presets ``"cnossos-920mm"``, ``"cnossos-840mm"``, ``"cnossos-680mm"`` and
``"cnossos-1200mm"`` are CNOSSOS-EU's wheel transfer functions ``L_H,VEH`` (Table G-3,
no measure; :func:`~railtune.analysis.noise.cnossos.wheel_transfer_per_axle`, a
transcription of Directive (EU) 2015/996 Annex II as amended by (EU) 2021/1226, to
be checked against the Official Journal) converted to one contact:

.. math:: L_{H,\mathrm{wheel},i} = L_{H,\mathrm{VEH},i} - 10 \lg 2
          = L_{H,\mathrm{VEH},i} - 3.0103\ \mathrm{dB}.

The reason.  CNOSSOS-EU gives ``L_H,VEH`` per axle: the power radiated by the axle's
two wheels when the roughness level ``L_R,TOT`` (the combined roughness of one rail
and one wheel tread, eq. 2.3.7) acts at each of its two contacts.  The two contacts
are excited by different roughness (each wheel rolls on its own rail with its own
tread), statistically independent, so the responses to them are incoherent: the
axle's power is the sum of the powers due to each contact alone, whatever couples
the two wheels through the axle (the cross terms average to zero for uncorrelated
excitations; the coupling only decides how one contact's power is shared between
the two wheels).  By the wheelset's left-right symmetry each contact alone makes
the same power, so ``W_axle = 2 W_contact`` and the transfer per contact is 10 lg 2 dB
lower.  It is the power the wheelset radiates due to one contact, which is what a
per-contact model adds up.  The same factor converts CNOSSOS-EU's track transfer
functions ``L_H,TR`` (both rails of one axle) to one contact.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from railtune.analysis.noise.cnossos import wheel_transfer_per_axle
from railtune.core.errors import RailtuneError
from railtune.core.files import number_pairs
from railtune.core.frozen import freeze_arrays

__all__ = [
    "AXLE_TO_CONTACT_DB",
    "CSV_HEADER",
    "WHEEL_PRESETS",
    "WheelTransfer",
    "wheel_preset",
]

CSV_HEADER = ("band_hz", "transfer_db")
"""The header row of a wheel-transfer CSV file: nominal band centre in Hz, transfer
function per contact in dB (sound power dB re 1 pW at a roughness of 0 dB re 1 um)."""

AXLE_TO_CONTACT_DB = 10 * math.log10(2)
"""10 lg 2 = 3.0103 dB: an axle's two contacts radiate twice one contact's power
(independent roughness at each; module docstring)."""

_BAND_RTOL = 1e-6  # nominal centres are matched, not interpolated


@dataclass(frozen=True, eq=False, kw_only=True)
class WheelTransfer:
    """The wheel's transfer function per contact, dB, per nominal one-third-octave band.

    Attributes
    ----------
    name : str
        What it is: a preset's name or the file it was read from.
    band_hz : ndarray, shape (n,)
        Nominal band centres, Hz (50, 63, 80, ...), strictly increasing, n >= 1.
    transfer_db : ndarray, shape (n,)
        ``L_H,wheel,i`` per contact, dB: the wheel's sound power, dB re 1 pW, at a
        filtered roughness level of 0 dB re 1 um at the contact.
    source : str
        Where the numbers come from.

    Raises
    ------
    RailtuneError
        For bands and values of unequal number or none, non-finite values, band
        centres that are not > 0 Hz or not strictly increasing.
    """

    name: str
    band_hz: np.ndarray
    transfer_db: np.ndarray
    source: str = ""

    def __post_init__(self) -> None:
        freeze_arrays(self, ("band_hz", "transfer_db"))
        where = f"wheel transfer {self.name!r}"
        f, h = self.band_hz, self.transfer_db
        if f.ndim != 1 or f.shape != h.shape or f.size < 1:
            raise RailtuneError(f"{where}: needs one transfer value per band, at least one "
                                f"band; got {f.size} bands and {h.size} values")
        if not (np.all(np.isfinite(f)) and np.all(f > 0)):
            raise RailtuneError(f"{where}: band centres must be finite numbers > 0 Hz")
        if not np.all(np.isfinite(h)):
            raise RailtuneError(f"{where}: transfer values must be finite numbers in dB")
        if np.any(np.diff(f) <= 0):
            raise RailtuneError(f"{where}: band centres must be strictly increasing "
                                f"(sorted, none repeated)")

    @classmethod
    def from_cnossos(cls, diameter_mm: float) -> WheelTransfer:
        """Return CNOSSOS-EU's wheel transfer function for ``diameter_mm``, per contact.

        Table G-3's ``L_H,VEH`` (per axle, no measure) minus
        :data:`AXLE_TO_CONTACT_DB` (module docstring), named ``"cnossos-<d>mm"``.

        Parameters
        ----------
        diameter_mm : float
            Wheel diameter, mm: 920, 840, 680 or 1200.

        Raises
        ------
        RailtuneError
            For a diameter Table G-3 does not give (naming those it gives).
        """
        axle = wheel_transfer_per_axle(diameter_mm)
        return cls(name=f"cnossos-{float(diameter_mm):g}mm", band_hz=axle.band_hz,
                   transfer_db=axle.level_db - AXLE_TO_CONTACT_DB,
                   source=f"CNOSSOS-EU {axle.table}, {axle.name}, per axle - 10 lg 2 dB: a "
                          f"transcription of Directive (EU) 2015/996 Annex II as amended by "
                          f"(EU) 2021/1226, to be checked against the Official Journal")

    @classmethod
    def from_csv(cls, path: str | Path) -> WheelTransfer:
        """Read a transfer function per contact from a CSV file ``band_hz,transfer_db``.

        One row per band: the nominal band centre in Hz and the transfer function
        per contact in dB (the wheel's sound power, dB re 1 pW, at a filtered
        roughness of 0 dB re 1 um at its contact); blank lines are skipped; bands
        strictly increasing.  A table per axle (as CNOSSOS-EU gives them) must be
        converted first: subtract :data:`AXLE_TO_CONTACT_DB`.

        Raises
        ------
        RailtuneError
            One line naming the file (and the row and its value) for a file that is
            missing or unreadable, a wrong header, no bands, a row that is not two
            numbers, a non-finite value, a band centre not > 0 Hz, or a band that
            does not follow the previous one upwards.
        """
        path = Path(path)
        pairs = number_pairs(path, "wheel transfer", CSV_HEADER,
                             "band centre in Hz and transfer per contact in dB")
        if not pairs:
            raise RailtuneError(f"wheel transfer file {path}: no bands after the header; give "
                                f"one row band_hz,transfer_db per band")
        band, transfer = [], []
        previous: tuple[int, float] | None = None
        for line, text, f, h in pairs:
            if f <= 0:
                raise RailtuneError(f"wheel transfer file {path}: row {line} = {text!r}: the "
                                    f"band centre must be > 0 Hz")
            if previous is not None and f <= previous[1]:
                raise RailtuneError(f"wheel transfer file {path}: row {line} = {text!r}: band "
                                    f"{f:g} Hz does not follow {previous[1]:g} Hz (row "
                                    f"{previous[0]}); list the bands in increasing order, "
                                    f"each once")
            previous = (line, f)
            band.append(f)
            transfer.append(h)
        return cls(name=str(path), band_hz=np.array(band), transfer_db=np.array(transfer),
                   source=f"file {path}")

    def at(self, band_hz: np.ndarray | float) -> np.ndarray:
        """Return the transfer function per contact at nominal band centres ``band_hz``.

        Each centre must be one of :attr:`band_hz` (to 1 part in 10^6); a band the
        table lacks is an error, never an interpolation or extrapolation.

        Parameters
        ----------
        band_hz : float or array_like
            Nominal one-third-octave band centres, Hz (``Band.nominal``: 1000, 1250,
            ...; not the exact centres 1258.9 Hz ...).

        Returns
        -------
        ndarray
            ``L_H,wheel``, dB, of the shape of ``band_hz``.

        Raises
        ------
        RailtuneError
            Naming the bands the table lacks and the bands it has.
        """
        f = np.asarray(band_hz, dtype=float)
        flat = f.ravel()
        distance = np.abs(self.band_hz[None, :] - flat[:, None])
        nearest = np.argmin(distance, axis=1)
        found = distance[np.arange(flat.size), nearest] <= _BAND_RTOL * np.abs(flat)  # NaN: no
        if not np.all(found):
            missing = ", ".join(f"{x:g}" for x in flat[~found])
            have = ", ".join(f"{x:g}" for x in self.band_hz)
            raise RailtuneError(f"wheel transfer {self.name!r} has no value for the band(s) "
                                f"{missing} Hz (it has {have} Hz; nominal centres, no "
                                f"extrapolation): add those bands to it or leave them out "
                                f"of the noise bands")
        return self.transfer_db[nearest].reshape(f.shape)

    def sound_power_db(self, band_hz: np.ndarray, roughness_db: np.ndarray,
                       contact_filter_db: np.ndarray) -> np.ndarray:
        """Return the wheel's sound power per contact, ``L_R + A + L_H,wheel``, dB re 1 pW.

        CNOSSOS-EU eq. (2.3.9) for one contact (module docstring).

        Parameters
        ----------
        band_hz : array_like, shape (n,)
            Nominal band centres, Hz (each one of :attr:`band_hz`).
        roughness_db : array_like, shape (n,)
            Combined wheel and rail roughness level ``L_R`` at the contact, per
            band, dB re 1 um (CNOSSOS-EU adds the two in energy, eq. 2.3.7).
        contact_filter_db : array_like, shape (n,)
            Contact filter ``A`` per band, dB (0 or negative).

        Returns
        -------
        ndarray, shape (n,)
            ``L_W,wheel``, dB re 1 pW, per contact.

        Raises
        ------
        RailtuneError
            For arrays of different shapes or a band the table lacks (:meth:`at`).
        """
        f = np.asarray(band_hz, dtype=float)
        rough = np.asarray(roughness_db, dtype=float)
        filt = np.asarray(contact_filter_db, dtype=float)
        if not (f.shape == rough.shape == filt.shape):
            raise RailtuneError(f"wheel sound power: band_hz {f.shape}, roughness_db "
                                f"{rough.shape} and contact_filter_db {filt.shape} must have "
                                f"one value per band each")
        return rough + filt + self.at(f)


def _cnossos(diameter_mm: float) -> Callable[[], WheelTransfer]:
    def preset() -> WheelTransfer:
        return WheelTransfer.from_cnossos(diameter_mm)

    preset.__doc__ = (f"CNOSSOS-EU's {diameter_mm:g} mm wheel transfer function, per contact "
                      f"(:meth:`WheelTransfer.from_cnossos`).")
    return preset


WHEEL_PRESETS: Mapping[str, Callable[[], WheelTransfer]] = MappingProxyType({
    f"cnossos-{d}mm": _cnossos(d) for d in (920, 840, 680, 1200)
})
"""Wheel transfer functions per contact by the name the noise spec's wheel is chosen by:
CNOSSOS-EU Table G-3 by wheel diameter, converted to one contact."""


def wheel_preset(name: str) -> WheelTransfer:
    """Return the preset of :data:`WHEEL_PRESETS` named ``name``.

    Raises
    ------
    RailtuneError
        For an unknown name, naming the presets (and the closest one).
    """
    if name in WHEEL_PRESETS:
        return WHEEL_PRESETS[name]()
    match = difflib.get_close_matches(name, list(WHEEL_PRESETS), n=1, cutoff=0.6)
    hint = f"; did you mean {match[0]!r}?" if match else ""
    raise RailtuneError(f"unknown wheel preset {name!r}: the presets are "
                        f"{', '.join(map(repr, WHEEL_PRESETS))} (or give a CSV file "
                        f"band_hz,transfer_db per contact){hint}")
