r"""Rolling noise radiated by the rail, per one-third-octave band, and its A-weighted sum.

The model (vertical, per band ``i`` with nominal centre in :attr:`NoiseSpec.band`)
follows the moving-roughness model of rolling noise (P. J. Remington, "Wheel/rail
noise, Part IV: rolling noise", J. Sound Vib. 46(3), 1976, 419-436; D. J.
Thompson, *Railway Noise and Vibration*, Elsevier 2009, chapters 5 and 6):

1. **Roughness.**  At train speed ``v`` the band sees the wavelength
   ``lambda_i = v / f_i`` (``f_i`` the exact base-ten centre, see
   :func:`~railtune.analysis.noise.weighting.base_ten_centre`) and the roughness
   amplitude ``r_i = 1e-6 * 10**(L_r,i / 20)`` m, ``L_r,i`` the spectrum's level
   there (:mod:`~railtune.analysis.noise.roughness`); the contact filter passes
   ``|H_i|^2`` of its mean square (:mod:`~railtune.analysis.noise.contact`).
2. **Rail vibration at the contact.**  Per frequency line, the roughness between
   wheel and rail moves the rail by ``u_r / r = alpha_r / (alpha_r + alpha_w +
   alpha_c)``: ``alpha_r`` the rail's point receptance at the contact (railtune's
   receptance at the force point), ``alpha_w = -1 / (m_w omega^2)`` the
   wheel as its unsprung mass and ``alpha_c = 1 / k_c`` the linearised Hertz
   contact spring.  The band's mean-square velocity is
   ``<v^2>_i = r_i^2 |H_i|^2 * mean over the band's lines of omega^2 |u_r / r|^2``
   and its level ``L_v,i = 10 lg(<v^2>_i / v_0^2)``, ``v_0`` = :data:`V_REF`.
3. **Sound power.**  ``W_i = rho_0 c_0 sigma_i P <v^2>_i * 8.686 / Delta_i``: the
   vibration decays away from the contact as ``exp(-2 beta |x|)`` in mean square in
   both directions, so the rail radiates as a length ``2 / (2 beta) = 8.686 /
   Delta_i`` vibrating at the contact's level, with ``Delta_i`` the EN 15461 track
   decay rate of the same track in the same band (dB/m,
   :func:`railtune.analysis.compute.decay_rate`); ``8.686 = 2 * 4.343`` makes
   that length exactly twice the EN 15461 decay length ``S`` (formula 1).  ``sigma_i``
   is the radiation ratio (:mod:`~railtune.analysis.noise.radiation`), ``P`` the
   rail's perimeter, ``rho_0`` = :data:`RHO_AIR`, ``c_0`` = :data:`C_AIR`;
   ``L_W,i = 10 lg(W_i / 1e-12 W)``.
4. **A-weighted sum.**  ``L_WA = 10 lg sum_i 10**((L_W,i + A_i) / 10)``, ``A_i``
   the IEC 61672-1 A-weighting at ``f_i``
   (:func:`~railtune.analysis.noise.weighting.a_weighting`); with a damper the same
   for the bare track, and ``Delta L_A = L_WA(damped) - L_WA(bare)``, negative
   for a reduction.
5. **Sleepers** (with ``sleeper_area``).  The contact force per unit roughness,
   ``F / r = 1 / (alpha_r + alpha_w + alpha_c)``, moves the rail above support
   ``j`` by ``alpha(x_j, x_0) F`` and the half-sleeper there by ``T`` times that,
   ``T = k_r / (k_r + k_b - omega^2 M_s)``
   (:func:`railtune.model.support.sleeper_transmissibility`).  Summed over every
   support (:func:`railtune.analysis.noise.sleeper.support_energy`: the truncated
   track's, or the infinite track's by its Bloch tails),
   ``<v_s^2>_i = r_i^2 |H_i|^2 * mean over the band's lines of omega^2 |T|^2 E /
   |alpha_r + alpha_w + alpha_c|^2`` with ``E = sum_j |alpha(x_j, x_0)|^2``, and
   ``W_s,i = rho_0 c_0 sigma_s,i S_s <v_s^2>_i``, ``S_s`` the radiating area per
   support and ``sigma_s`` the sleeper's radiation ratio (default a baffled rigid
   plate of that area, :class:`~railtune.analysis.noise.radiation.BaffledPlateRadiation`).
6. **Wheel** (with ``wheel``).  ``L_W,wheel,i = L_r,i + 10 lg |H_i|^2 +
   L_H,wheel,i`` dB re 1 pW, the wheel's transfer function per contact
   (:class:`~railtune.analysis.noise.wheel.WheelTransfer`: a CNOSSOS-EU preset or a
   CSV), the same roughness and contact filter as the rail's.  It does not depend
   on the track, so a rail damper does not change it (the rigid-wheel model: the
   wheel's own modes are in its transfer function).
7. **Total rolling noise.**  ``L_WA,total = 10 lg sum over the sources and bands of
   10**((L_W,source,i + A_i) / 10)`` (:func:`sound_power_level_a`), and
   ``Delta L_A,total`` = damped - bare.  Without a wheel, the share ``s`` of the
   total A-weighted rolling noise that the rail radiates (``rail_share``; the
   wheels' share unchanged by a rail damper) turns the rail's change into the
   total's, ``10 lg((1 - s) + s 10**(Delta L_A / 10))``, also negative for a
   reduction (:func:`total_change`); with a wheel the share follows from the model
   and ``rail_share`` is refused.

Separation for optimisation
---------------------------
Only ``alpha_r`` (per line), ``Delta_i`` (per band) and, for the sleepers, ``E``
(per line) depend on the damper.
:func:`noise_bands` precomputes everything else, per speed, into a
:class:`NoiseBands`: the lines of each band, their weights ``omega^2 / n_i``, the
per-line ``alpha_w + alpha_c``, the band coefficient ``C_i = rho_0 c_0 sigma_i P *
8.686 * r_i^2 |H_i|^2``, the sleepers' ``|T|^2`` per line and coefficient ``rho_0 c_0
sigma_s,i S_s r_i^2 |H_i|^2``, the wheel's power and the A-weights.
:func:`sound_power_level_a` is the damper-dependent step: from ``alpha_r``,
``Delta_i`` and ``E`` to ``L_WA`` with ``+ - * /``,
squared magnitudes as ``re^2 + im^2``, sums and one ``log10``, for numpy arrays and
CasADi expressions (``alpha_r`` a :class:`~railtune.core.complexmath.SymComplex`)
alike.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from railtune.analysis.bands import Band, third_octave_bands
from railtune.analysis.compute import HasCase
from railtune.analysis.compute import decay_rate as _decay_rate
from railtune.analysis.decay import EN15461_CONSTANT
from railtune.analysis.noise.contact import ContactFilter, IncoherentPatch
from railtune.analysis.noise.radiation import (
    SPEED_OF_SOUND,
    BaffledPlateRadiation,
    CylinderRadiation,
    RadiationRatio,
)
from railtune.analysis.noise.result import NoiseResult, total_change
from railtune.analysis.noise.roughness import RoughnessSpectrum, iso3095_limit
from railtune.analysis.noise.sleeper import support_energy, support_positions
from railtune.analysis.noise.weighting import a_weighting, base_ten_centre
from railtune.analysis.noise.wheel import WheelTransfer
from railtune.analysis.results import DecayRateResult
from railtune.core import backend as bk
from railtune.core.checks import check_fields, check_quantity, quantity_field, speed_slips, warn
from railtune.core.errors import RailtuneError
from railtune.core.frozen import freeze_arrays
from railtune.model.case import Case
from railtune.model.support import Support

__all__ = [
    "C_AIR",
    "DEFAULT_BAND",
    "RADIATING_LENGTH_DB",
    "RHO_AIR",
    "SOURCES",
    "V_REF",
    "W_REF",
    "HasNoise",
    "NoiseBands",
    "NoiseSpec",
    "band_mean_square_velocity",
    "band_sound_power",
    "check_grid",
    "noise_bands",
    "rail_sound_power_level_a",
    "rolling_noise",
    "sleeper_band_power",
    "sleeper_band_sums",
    "sound_power_level_a",
    "source_band_powers",
    "total_change",
]

RHO_AIR = 1.21
"""Density of air rho_0, kg/m^3 (the usual value for air at about 20 degC)."""

C_AIR = SPEED_OF_SOUND
"""Speed of sound in air c_0, m/s."""

V_REF = 5e-8
"""Reference velocity of the rail velocity level, m/s: the reference of railway noise
work (Thompson 2009); ISO 1683's preferred reference is 1e-9 m/s, 34 dB lower."""

W_REF = 1e-12
"""Reference sound power, W (ISO 1683)."""

RADIATING_LENGTH_DB = 2 * EN15461_CONSTANT
"""8.686 dB: ``RADIATING_LENGTH_DB / Delta`` is the rail's radiating length, m, for a decay
rate ``Delta`` in dB/m, twice the EN 15461 decay length (both directions from the contact)."""

KMH = 3.6
"""km/h per m/s."""

DEFAULT_BAND = (100.0, 5000.0)
"""The nominal band centres summed unless a band is given, Hz, narrowed to the speeds
(:attr:`NoiseSpec.band`)."""

SOURCES = ("rail", "sleeper", "wheel")
"""The rolling-noise sources, in the order they are reported."""


@dataclass(frozen=True, kw_only=True)
class NoiseSpec:
    """What the rolling-noise calculation needs besides the track.

    Attributes
    ----------
    speeds : tuple of float
        Train speeds, km/h, one scenario each (a single number is taken as a
        one-element tuple).
    roughness : RoughnessSpectrum
        The combined wheel and rail roughness level, dB re 1 um (default: the
        EN ISO 3095 limit).
    contact_filter : ContactFilter
        The contact filter (default:
        :class:`~railtune.analysis.noise.contact.IncoherentPatch` with its 6 mm semi-axis).
    wheel_mass : float
        The wheel's unsprung mass m_w, kg (default 600: half a wheelset).
    contact_stiffness : float
        Linearised Hertz contact stiffness k_c, N/m (default 1.2e9: a 920 mm wheel
        carrying 60 kN on a 300 mm crown radius, see the contact filter's default).
    radiation_ratio : RadiationRatio
        The rail's radiation ratio (default:
        :class:`~railtune.analysis.noise.radiation.CylinderRadiation`).
    rail_share : float or None
        Share (0 to 1) of the total A-weighted rolling-noise power that the rail
        radiates, to turn the rail's change into the total change
        (:func:`total_change`); None: not given.  Refused with a ``wheel``.
    band : (float, float) or None
        Range of the nominal band centres summed, Hz.  None (the default) is
        :data:`DEFAULT_BAND`, 100 to 5000 Hz, narrowed to the bands whose wavelength
        the roughness spectrum covers at every speed (above some 140 km/h the 100 Hz
        band's exceeds the EN ISO 3095 limit's 0.4 m; below some 60 km/h the 5000 Hz
        band's falls under its 3.15 mm), so that the default works at any one speed;
        :attr:`band_note` says so.  The field then holds the bands chosen.
    sleeper_area : float or None
        The sleepers' radiating area per support ``S_s``, m^2 (half a mono-block
        sleeper's top face, about 1.25 m by 0.25 m); None: no sleeper source.
    sleeper_radiation_ratio : RadiationRatio or None
        ``sigma_s``; None (default): a baffled rigid plate of ``sleeper_area`` and
        ``sleeper_width`` (:class:`~railtune.analysis.noise.radiation.BaffledPlateRadiation`).
    sleeper_width : float
        The radiating face's width along the rail, m (default 0.25; its length
        across the track is ``sleeper_area / sleeper_width``).
    wheel : WheelTransfer or None
        The wheel's transfer function per contact; None: no wheel source.
    sources : tuple of str or None
        The sources summed (a subset of :data:`SOURCES`); None (default): every
        source described (the rail, the sleepers with ``sleeper_area``, the wheel
        with ``wheel``), :attr:`summed_sources`.

    Raises
    ------
    RailtuneError
        For an implausible number (through :data:`railtune.core.checks.QUANTITIES`),
        an empty band, or a band whose wavelength at some speed lies outside the
        roughness spectrum (the message names the band and the speed).

    Warns
    -----
    RailtuneWarning
        For a speed below 50 km/h, most likely given in m/s.
    """

    speeds: tuple[float, ...]
    roughness: RoughnessSpectrum = field(default_factory=iso3095_limit)
    contact_filter: ContactFilter = field(default_factory=IncoherentPatch)
    wheel_mass: float = quantity_field("wheel_mass", default=600.0)
    contact_stiffness: float = quantity_field("contact_stiffness", default=1.2e9)
    radiation_ratio: RadiationRatio = field(default_factory=CylinderRadiation)
    rail_share: float | None = quantity_field("share", default=None)
    # None is chosen from the speeds when built: once built, the field always holds a pair
    band: tuple[float, float] = None  # type: ignore[assignment]
    sleeper_area: float | None = quantity_field("sleeper_area", default=None)
    sleeper_radiation_ratio: RadiationRatio | None = None
    sleeper_width: float = quantity_field("sleeper_dimension", default=0.25)
    wheel: WheelTransfer | None = None
    sources: tuple[str, ...] | None = None
    band_note: str = field(init=False, default="", repr=False, compare=False)
    """How the default band was narrowed to the speeds ("" for a band given, or not narrowed)."""

    def __post_init__(self) -> None:
        check_fields(self)
        speeds = self.speeds
        if isinstance(speeds, (int, float)):
            speeds = (speeds,)
        if not isinstance(speeds, Sequence) or isinstance(speeds, str) or not speeds:
            raise RailtuneError(f"NoiseSpec.speeds must be one speed or a list of them in "
                                f"km/h, got {self.speeds!r}")
        object.__setattr__(self, "speeds", tuple(
            check_quantity("NoiseSpec", "speeds", v, "train_speed") for v in speeds))
        warn(speed_slips(self.speeds))  # 22 m/s is 80 km/h
        for name, kind in (("roughness", RoughnessSpectrum), ("contact_filter", ContactFilter),
                           ("radiation_ratio", RadiationRatio)):
            if not isinstance(getattr(self, name), kind):
                raise RailtuneError(f"NoiseSpec.{name} must be a {kind.__name__}, got "
                                    f"{getattr(self, name)!r}")
        if self.band is None:
            self._default_band()
        lo, hi = (check_quantity("NoiseSpec", "band", v, "frequency") for v in self.band)
        if not lo <= hi or not third_octave_bands(lo, hi):  # lo == hi: that one band
            raise RailtuneError(f"NoiseSpec.band = {self.band!r}: must hold at least one "
                                f"one-third-octave band centre, low <= high, Hz")
        object.__setattr__(self, "band", (lo, hi))
        self._check_roughness_covers()
        self._check_sources()

    def _check_sources(self) -> None:
        """Refuse sources and a sleeper radiation that do not fit what is described.

        The fields keep what was given (``dataclasses.replace`` of another area or
        wheel resolves afresh); :attr:`summed_sources` and :attr:`sleeper_radiation`
        are the resolved values.
        """
        if self.wheel is not None and not isinstance(self.wheel, WheelTransfer):
            raise RailtuneError(f"NoiseSpec.wheel must be a WheelTransfer, got {self.wheel!r}")
        if self.wheel is not None and self.rail_share is not None:
            raise RailtuneError(
                f"NoiseSpec.rail_share = {self.rail_share!r} with a wheel: the rail's share "
                f"of the total follows from the model once the wheel is described; drop "
                f"rail_share")
        if self.sleeper_radiation_ratio is not None and not isinstance(
                self.sleeper_radiation_ratio, RadiationRatio):
            raise RailtuneError(f"NoiseSpec.sleeper_radiation_ratio must be a RadiationRatio, "
                                f"got {self.sleeper_radiation_ratio!r}")
        if self.sources is None:
            return
        sources = self.sources
        if isinstance(sources, str) or not isinstance(sources, Sequence) or not sources:
            raise RailtuneError(f"NoiseSpec.sources must be a list of sources from "
                                f"{list(SOURCES)}, got {sources!r}")
        described = self._described
        for name in sources:
            if name not in described:
                raise RailtuneError(f"NoiseSpec.sources: unknown source {name!r}; the sources "
                                    f"are {', '.join(SOURCES)}")
            if not described[name]:
                need = {"sleeper": "sleeper_area (m^2)", "wheel": "wheel"}[name]
                raise RailtuneError(f"NoiseSpec.sources names {name!r} but it is not "
                                    f"described: give {need}")
        if len(set(sources)) != len(sources):
            raise RailtuneError(f"NoiseSpec.sources lists a source twice: {list(sources)}")
        object.__setattr__(self, "sources", tuple(sources))

    @property
    def _described(self) -> dict[str, bool]:
        return {"rail": True, "sleeper": self.sleeper_area is not None,
                "wheel": self.wheel is not None}

    @property
    def summed_sources(self) -> tuple[str, ...]:
        """The sources summed, in :data:`SOURCES` order: :attr:`sources`, or every one described."""
        chosen = self.sources if self.sources is not None else tuple(
            name for name, given in self._described.items() if given)
        return tuple(name for name in SOURCES if name in chosen)

    @property
    def sleeper_radiation(self) -> RadiationRatio | None:
        """The sleepers' radiation ratio: :attr:`sleeper_radiation_ratio`, or the plate of the area.

        None without ``sleeper_area``.
        """
        if self.sleeper_area is None:
            return None
        if self.sleeper_radiation_ratio is not None:
            return self.sleeper_radiation_ratio
        return BaffledPlateRadiation(length=self.sleeper_area / self.sleeper_width,
                                     width=self.sleeper_width)

    @property
    def bands(self) -> list[Band]:
        """The one-third-octave bands summed: nominal centre within :attr:`band`."""
        return third_octave_bands(*self.band)

    def wavelengths(self, speed_kmh: float) -> np.ndarray:
        """Return ``lambda_i = v / f_i``, m, of the bands at ``speed_kmh``."""
        return speed_kmh / KMH / np.array([base_ten_centre(b) for b in self.bands])

    def _default_band(self) -> None:
        """Set :attr:`band` to :data:`DEFAULT_BAND`'s bands the roughness covers at every speed.

        The bands covered at one speed are contiguous, so are those covered at all of
        them.  At a speed so low that none of the default is covered (a few km/h), the
        bands are those covered below it.  None covered at all (speeds too far apart
        for one spectrum): the default is kept, and :meth:`_check_roughness_covers`
        refuses it naming the band and the speed.
        """
        def covered(band: Band) -> bool:
            return all(self.roughness.covers(v / KMH / base_ten_centre(band))
                       for v in self.speeds)

        every = third_octave_bands(*DEFAULT_BAND)
        chosen = [b for b in every if covered(b)]
        if not chosen:
            chosen = [b for b in third_octave_bands(1.0, DEFAULT_BAND[0]) if covered(b)]
        if not chosen or len(chosen) == len(every):
            object.__setattr__(self, "band", DEFAULT_BAND)
            return
        lo, hi = chosen[0].nominal, chosen[-1].nominal
        object.__setattr__(self, "band", (lo, hi))
        speeds = ", ".join(f"{v:g}" for v in self.speeds)
        object.__setattr__(self, "band_note", (
            f"bands {lo:g}-{hi:g} Hz, chosen from the speed: the default "
            f"{DEFAULT_BAND[0]:g}-{DEFAULT_BAND[1]:g} Hz holds wavelengths the roughness "
            f"{self.roughness.name!r} does not cover at {speeds} km/h"))

    def _check_roughness_covers(self) -> None:
        """Refuse a band whose wavelength at some speed the roughness spectrum lacks."""
        bands = self.bands
        covered = [all(self.roughness.covers(lam) for lam in
                       (self.wavelengths(v)[i] for v in self.speeds)) for i in range(len(bands))]
        for v in self.speeds:
            for band, lam in zip(bands, self.wavelengths(v), strict=True):
                if self.roughness.covers(lam):
                    continue
                lo, hi = self.roughness.span
                inside = [b.nominal for b, ok in zip(bands, covered, strict=True) if ok]
                hint = (f"narrow band to [{inside[0]:g}, {inside[-1]:g}] Hz, " if inside
                        else "")
                raise RailtuneError(
                    f"the roughness spectrum {self.roughness.name!r} covers wavelengths "
                    f"{lo:g}-{hi:g} m, but at {v:g} km/h the {band.nominal:g} Hz band sees "
                    f"{lam:.4g} m (not extrapolated): {hint}change the speed, or give a "
                    f"spectrum that covers it")


@dataclass(frozen=True, eq=False)
class NoiseBands:
    """Everything of the rolling-noise sum that does not depend on the damper, one speed.

    Built by :func:`noise_bands`; :func:`rail_sound_power_level_a` combines it with
    the damper-dependent receptance and decay rates.  Arrays are read-only.

    Attributes
    ----------
    speed_kmh : float
        Train speed, km/h.
    band : ndarray, shape (n_band,)
        Nominal band centres, Hz.
    centre : ndarray, shape (n_band,)
        Exact base-ten centres ``f_i``, Hz.
    wavelength : ndarray, shape (n_band,)
        ``lambda_i = v / f_i``, m.
    roughness_db : ndarray, shape (n_band,)
        Roughness level ``L_r,i``, dB re 1 um.
    contact_filter_db : ndarray, shape (n_band,)
        ``10 lg |H_i|^2``, dB.
    radiation_ratio : ndarray, shape (n_band,)
        ``sigma_i``.
    a_weighting_db : ndarray, shape (n_band,)
        ``A_i``, dB.
    excitation : ndarray, shape (n_band,)
        ``r_i^2 |H_i|^2``, m^2: the mean-square roughness that acts.
    radiation_coefficient : ndarray, shape (n_band,)
        ``rho_0 c_0 sigma_i P * 8.686``, kg s^-1 m^-1 dB (W per m^2 s^-2 of
        ``<v^2>`` per 1/(dB/m) of ``1 / Delta``).
    line_index : ndarray of int, shape (n_line,)
        The lines of the problem's frequency grid used, band after band.
    band_slices : tuple of (int, int)
        For each band, its lines as ``line_index[start:stop]``.
    frequency : ndarray, shape (n_line,)
        Those lines, Hz.
    line_weight : ndarray, shape (n_line,)
        ``omega^2 / n_i``, rad^2/s^2: the weights of the band mean of
        ``omega^2 |u_r / r|^2`` (``n_i`` the band's number of lines).
    wheel_contact_receptance : ndarray of complex, shape (n_line,)
        ``alpha_w + alpha_c = -1 / (m_w omega^2) + 1 / k_c``, m/N.
    sources : tuple of str
        The sources summed (:attr:`NoiseSpec.summed_sources`).
    sleeper_transfer : ndarray, shape (n_line,), or None
        ``|T|^2 = |u_s / u_r|^2`` of the support (None without the sleeper source).
    sleeper_radiation_ratio : ndarray, shape (n_band,), or None
        ``sigma_s,i``.
    sleeper_coefficient : ndarray, shape (n_band,), or None
        ``rho_0 c_0 sigma_s,i S_s r_i^2 |H_i|^2``, kg/s m^2: ``W_s,i`` per unit of the
        band's ``mean of omega^2 |T|^2 E / |alpha_r + alpha_w + alpha_c|^2``.
    wheel_power : ndarray, shape (n_band,), or None
        The wheel's sound power per band, W (None without the wheel source).
    """

    speed_kmh: float
    band: np.ndarray
    centre: np.ndarray
    wavelength: np.ndarray
    roughness_db: np.ndarray
    contact_filter_db: np.ndarray
    radiation_ratio: np.ndarray
    a_weighting_db: np.ndarray
    excitation: np.ndarray
    radiation_coefficient: np.ndarray
    line_index: np.ndarray
    band_slices: tuple[tuple[int, int], ...]
    frequency: np.ndarray
    line_weight: np.ndarray
    wheel_contact_receptance: np.ndarray
    sources: tuple[str, ...] = ("rail",)
    sleeper_transfer: np.ndarray | None = None
    sleeper_radiation_ratio: np.ndarray | None = None
    sleeper_coefficient: np.ndarray | None = None
    wheel_power: np.ndarray | None = None

    def __post_init__(self) -> None:
        freeze_arrays(self)

    @property
    def coefficient(self) -> np.ndarray:
        """``C_i = rho_0 c_0 sigma_i P * 8.686 * r_i^2 |H_i|^2``: ``W_i = C_i S_i / Delta_i``.

        ``S_i = sum over the band's lines of (omega^2 / n_i) |u_r / r|^2``, s^-2.
        """
        return self.radiation_coefficient * self.excitation


def check_grid(bands: Sequence[Band], frequency: np.ndarray) -> None:
    """Refuse a frequency grid that does not span each band from edge to edge.

    Raises
    ------
    RailtuneError
        Naming the band, its edges and the grid, and what to change.
    """
    frequency = np.asarray(frequency, dtype=float)
    f_lo, f_hi = float(frequency.min()), float(frequency.max())
    for band in bands:
        low, high = f_lo > band.lower * (1 + 1e-9), f_hi < band.upper * (1 - 1e-9)
        if low or high:
            raise RailtuneError(
                f"the frequency grid {f_lo:g}-{f_hi:g} Hz does not cover the {band.nominal:g} "
                f"Hz band, {band.lower:.2f}-{band.upper:.2f} Hz: set the grid's min <= "
                f"{bands[0].lower:.2f} Hz and its max >= {bands[-1].upper:.2f} Hz for the noise "
                f"bands {bands[0].nominal:g}-{bands[-1].nominal:g} Hz, or narrow the noise "
                f"spec's band", field="frequencies.min" if low else "frequencies.max",
                value=f_lo if low else f_hi)
        if not np.any((frequency >= band.lower) & (frequency < band.upper)):
            raise RailtuneError(f"the {band.nominal:g} Hz band holds no line of the frequency "
                                f"grid: use more lines", field="frequencies.count",
                                value=frequency.size)


def noise_bands(spec: NoiseSpec, frequency: np.ndarray, perimeter: float,
                speed_kmh: float, support: Support | None = None) -> NoiseBands:
    """Return the damper-independent part of the rolling-noise sum at one speed.

    Parameters
    ----------
    spec : NoiseSpec
        Roughness, contact, wheel, radiation and bands.
    frequency : array_like
        The frequency grid, Hz; it must span every band (:func:`check_grid`).
    perimeter : float
        Rail perimeter P, m.
    speed_kmh : float
        Train speed, km/h (one of ``spec.speeds`` or any other the roughness covers).
    support : Support, optional
        The track's support, for the sleepers' ``|T|^2``; needed when ``spec``
        sums the sleepers.

    Raises
    ------
    RailtuneError
        Without a support for the sleeper source; a wheel table without a band.
    """
    frequency = np.asarray(frequency, dtype=float)
    bands = spec.bands
    check_grid(bands, frequency)
    centre = np.array([base_ten_centre(b) for b in bands])
    wavelength = speed_kmh / KMH / centre
    roughness_db = spec.roughness.level_at(wavelength)
    filter_power = spec.contact_filter.band_power(2 * np.pi / wavelength)
    sigma = spec.radiation_ratio.ratio(centre, perimeter)
    index: list[int] = []
    slices: list[tuple[int, int]] = []
    weight: list[float] = []
    for band in bands:
        lines = np.flatnonzero((frequency >= band.lower) & (frequency < band.upper))
        slices.append((len(index), len(index) + lines.size))
        index.extend(lines)
        weight.extend((2 * np.pi * frequency[lines]) ** 2 / lines.size)
    line_index = np.array(index, dtype=int)
    omega = 2 * np.pi * frequency[line_index]
    excitation = (1e-6 * 10 ** (roughness_db / 20)) ** 2 * filter_power
    sleeper: dict[str, Any] = {}
    sources = spec.summed_sources
    if "sleeper" in sources:
        if support is None:
            raise RailtuneError("the sleeper source needs the track's support (noise_bands("
                                "..., support=track.support))")
        radiation = spec.sleeper_radiation
        assert radiation is not None and spec.sleeper_area is not None
        sigma_s = radiation.ratio(centre, perimeter)
        sleeper = {
            "sleeper_transfer": np.abs(
                support.sleeper_transmissibility(frequency[line_index])) ** 2,
            "sleeper_radiation_ratio": sigma_s,
            "sleeper_coefficient": RHO_AIR * C_AIR * sigma_s * spec.sleeper_area * excitation,
        }
    wheel_power = None
    if "wheel" in sources:
        assert spec.wheel is not None
        level = spec.wheel.sound_power_db(np.array([b.nominal for b in bands]), roughness_db,
                                          10 * np.log10(filter_power))
        wheel_power = W_REF * 10 ** (np.asarray(level) / 10)
    return NoiseBands(
        speed_kmh=float(speed_kmh),
        band=np.array([b.nominal for b in bands]),
        centre=centre,
        wavelength=wavelength,
        roughness_db=roughness_db,
        contact_filter_db=10 * np.log10(filter_power),
        radiation_ratio=sigma,
        a_weighting_db=a_weighting(centre),
        excitation=excitation,
        radiation_coefficient=RHO_AIR * C_AIR * sigma * perimeter * RADIATING_LENGTH_DB,
        line_index=line_index,
        band_slices=tuple(slices),
        frequency=frequency[line_index],
        line_weight=np.array(weight),
        wheel_contact_receptance=(-1 / (spec.wheel_mass * omega**2)
                                  + 1 / spec.contact_stiffness + 0j),
        sources=tuple(sources),
        wheel_power=wheel_power,
        **sleeper,
    )


# -- the damper-dependent step: plain arithmetic, for numpy and CasADi alike ----------------


def _contact_sums(bands: NoiseBands, receptance: Any, numerator: Any = None) -> list:
    """Return ``S_i = sum_l (omega_l^2 / n_i) N_l / |alpha_r + alpha_w + alpha_c|^2``.

    ``N_l = |alpha_r|^2`` by default (the rail at the contact); the sleepers pass
    ``|T|^2 E`` (numbers, or a CasADi column for a symbolic ``E``).
    """
    re, im = bk.parts(receptance)
    wc = bands.wheel_contact_receptance
    sums = []
    for start, stop in bands.band_slices:
        r, q = re[start:stop], im[start:stop]
        total_re = r + bk.constant(wc.real[start:stop], re, im, numerator)
        total_im = q + bk.constant(wc.imag[start:stop], re, im, numerator)
        top = r * r + q * q if numerator is None else numerator[start:stop]
        ratio = top / (total_re * total_re + total_im * total_im)
        weight = bk.constant(bands.line_weight[start:stop], re, im, numerator)
        sums.append(bk.sum_rows(ratio * weight))
    return sums


def sleeper_band_sums(bands: NoiseBands, receptance: Any, support_energy: Any) -> list:
    """Return per band the mean of ``omega^2 |T|^2 E / |alpha_r + alpha_w + alpha_c|^2``, s^-2.

    Times ``bands.sleeper_coefficient`` this is the sleepers' sound power ``W_s,i``
    (module docstring, step 5).

    Parameters
    ----------
    bands : NoiseBands
        The damper-independent constants, with the sleeper source.
    receptance : ndarray of complex, shape (n_line,), or SymComplex
        ``alpha_r`` at the contact on ``bands.line_index``, m/N.
    support_energy : ndarray, shape (n_line,), or CasADi column
        ``E = sum_j |alpha(x_j, x_0)|^2`` on the same lines, (m/N)^2
        (:func:`railtune.analysis.noise.sleeper.support_energy`).
    """
    if bands.sleeper_transfer is None:
        raise RailtuneError("these noise constants have no sleeper source (no sleeper_area)")
    transfer = bk.constant(bands.sleeper_transfer, support_energy)
    return _contact_sums(bands, receptance, transfer * support_energy)


def sleeper_band_power(bands: NoiseBands, receptance: Any, support_energy: Any) -> list:
    """Return the sleepers' sound power ``W_s,i``, W, per band (numeric or symbolic).

    ``bands.sleeper_coefficient`` times :func:`sleeper_band_sums` (module docstring,
    step 5); the arguments as there.
    """
    sums = sleeper_band_sums(bands, receptance, support_energy)
    assert bands.sleeper_coefficient is not None  # sleeper_band_sums checked the source
    return [c * x for c, x in zip(bands.sleeper_coefficient, sums, strict=True)]


def band_mean_square_velocity(bands: NoiseBands, receptance: Any) -> list:
    """Return ``<v^2>_i = r_i^2 |H_i|^2 S_i``, (m/s)^2, per band (numeric or symbolic).

    Parameters
    ----------
    bands : NoiseBands
        The damper-independent constants.
    receptance : ndarray of complex, shape (n_line,), or SymComplex
        The rail's point receptance ``alpha_r`` at the contact on ``bands.line_index``, m/N.
    """
    return [x * s for x, s in zip(bands.excitation, _contact_sums(bands, receptance),
                                  strict=True)]


def band_sound_power(bands: NoiseBands, receptance: Any, decay_rate: Any) -> list:
    """Return ``W_i = C_i S_i / Delta_i``, W, per band (numeric or symbolic).

    Parameters
    ----------
    bands : NoiseBands
        The damper-independent constants.
    receptance : ndarray of complex, shape (n_line,), or SymComplex
        The rail's point receptance ``alpha_r`` at the contact on ``bands.line_index``, m/N.
    decay_rate : sequence, shape (n_band,)
        The track decay rates ``Delta_i`` of the bands, dB/m (numbers or CasADi
        scalars, or a CasADi column).
    """
    sums = _contact_sums(bands, receptance)
    return [c * s / decay_rate[i] for i, (c, s) in enumerate(zip(bands.coefficient, sums,
                                                                  strict=True))]


def source_band_powers(bands: NoiseBands, receptance: Any, decay_rate: Any,
                       support_energy: Any = None) -> dict[str, list]:
    """Return the sound power per band, W, of each of ``bands.sources`` (numeric or symbolic).

    Parameters
    ----------
    bands : NoiseBands
        The damper-independent constants at one speed.
    receptance : ndarray of complex, shape (n_line,), or SymComplex
        ``alpha_r`` at the contact on ``bands.line_index``, m/N.
    decay_rate : sequence, shape (n_band,)
        The EN 15461 decay rates of the bands, dB/m.
    support_energy : ndarray, shape (n_line,), or CasADi column, optional
        ``E`` on the same lines (needed with the sleeper source).

    Returns
    -------
    dict of str to list
        ``{"rail": [W_1, ...], "sleeper": [...], "wheel": [...]}``, the sources
        of ``bands.sources`` only.
    """
    powers: dict[str, list] = {}
    if "rail" in bands.sources:
        powers["rail"] = band_sound_power(bands, receptance, decay_rate)
    if "sleeper" in bands.sources:
        if support_energy is None:
            raise RailtuneError("the sleeper source needs the support energy E per line")
        powers["sleeper"] = sleeper_band_power(bands, receptance, support_energy)
    if "wheel" in bands.sources:
        assert bands.wheel_power is not None
        powers["wheel"] = list(bands.wheel_power)
    return powers


def sound_power_level_a(bands: NoiseBands, receptance: Any, decay_rate: Any,
                        support_energy: Any = None) -> Any:
    """Return the A-weighted sound power level of ``bands.sources`` together, dB(A) re 1 pW.

    ``L_WA,total = 10 lg(sum_sources sum_i 10**(A_i / 10) W_source,i / W_ref)``
    (module docstring, step 7); with the rail alone it is
    :func:`rail_sound_power_level_a`.  Numeric or symbolic, as
    :func:`source_band_powers`.
    """
    return _level_a(bands, *source_band_powers(bands, receptance, decay_rate,
                                               support_energy).values())


def _level_a(bands: NoiseBands, *powers: list) -> Any:
    """Return ``10 lg(sum over the lists and bands of 10**(A_i / 10) W_i / W_ref)``."""
    weights = 10 ** (bands.a_weighting_db / 10) / W_REF
    total = sum(w * p for per_band in powers for w, p in zip(weights, per_band, strict=True))
    return 10 * bk.log10(total)


def rail_sound_power_level_a(bands: NoiseBands, receptance: Any, decay_rate: Any) -> Any:
    """Return the rail's A-weighted sound power level ``L_WA``, dB(A) re 1 pW.

    ``L_WA = 10 lg(sum_i 10**(A_i / 10) W_i / W_ref)`` with ``W_i = C_i S_i /
    Delta_i`` (:func:`band_sound_power`): the only step of the rolling-noise sum
    that depends on the damper, written with ``+ - * /``, squared magnitudes as
    ``re^2 + im^2``, sums and one ``log10``, so that the same code evaluates numpy
    arrays and CasADi expressions.

    Parameters
    ----------
    bands : NoiseBands
        The damper-independent constants at one speed (:func:`noise_bands`).
    receptance : ndarray of complex, shape (n_line,), or SymComplex
        The rail's point receptance at the contact on the lines ``bands.line_index``
        of the grid, m/N; a :class:`~railtune.core.complexmath.SymComplex` of CasADi
        columns in an NLP.
    decay_rate : sequence, shape (n_band,)
        The EN 15461 decay rates ``Delta_i`` of the same track in the bands, dB/m.

    Returns
    -------
    float or CasADi expression
        ``L_WA``, dB(A) re 1 pW.
    """
    return _level_a(bands, band_sound_power(bands, receptance, decay_rate))


# -- the entry point -------------------------------------------------------------------------


@runtime_checkable
class HasNoise(Protocol):
    """What :func:`rolling_noise` needs of a problem: its case, name and noise spec."""

    case: Case
    name: str
    noise: NoiseSpec | None


def rolling_noise(source: Case | HasCase, noise: NoiseSpec | None = None) -> NoiseResult:
    """Return the rail's rolling noise: band spectra and ``L_WA`` at each speed.

    Parameters
    ----------
    source : Problem or Case
        A loaded problem (its noise spec, grid, force point) or a load case.
        The contact is at the force point; the grid must span the bands.
    noise : NoiseSpec, optional
        The noise specification; default the problem's.

    Returns
    -------
    NoiseResult
        Per speed and band the columns of the model (module docstring); with a
        damper also the bare track's sound power and ``Delta L_A``.

    Raises
    ------
    RailtuneError
        With the ``field`` of the problem it refuses: no noise spec (``noise.speed``),
        a rail without perimeter (``rail.perimeter``), a grid that misses a band
        (``frequencies.min`` ...), a track too short for EN 15461 (``support.sleepers``).
    """
    problem = source if isinstance(source, HasCase) else None
    case = problem.case if problem is not None else source
    if not isinstance(case, Case):
        raise RailtuneError(f"rolling_noise needs a problem or a Case, got {source!r}")
    spec = source.noise if noise is None and isinstance(source, HasNoise) else noise
    if spec is None:
        raise RailtuneError("there is no rolling-noise spec to compute with: give one, with "
                            "at least the train speed in km/h (100.0, say; every other "
                            "parameter has a default)", field="noise.speed")
    track = case.track
    if track.rail.perimeter is None:
        raise RailtuneError("the rail's sound power needs its cross-section perimeter in m "
                            "(a rail preset gives it)", field="rail.perimeter")
    check_grid(spec.bands, case.frequency)
    damped = _decay_rate(source if problem is not None else case)
    tracks = [(track, damped)]
    if track.damper is not None:
        tracks.append((track.bare(), _decay_rate(case.with_damper(None))))
    sleepers = "sleeper" in spec.summed_sources
    positions = support_positions(track, case.force_x) if sleepers else np.zeros(0)
    per_track = []
    for t, decay in tracks:
        alpha = t.receptance(case.frequency, case.force_x, np.append(case.force_x, positions))
        energy = (support_energy(t, case.frequency, case.force_x, alpha[:, 1:]) if sleepers
                  else None)
        per_track.append((alpha[:, 0], decay, energy))
    rows: dict[str, list] = {name: [] for name in (
        "wavelength", "roughness_db", "contact_filter_db", "rail_velocity_db", "sound_power_db",
        "level_a", "rail_velocity_bare_db", "sound_power_bare_db", "level_a_bare",
        "sleeper_power_db", "sleeper_power_bare_db", "wheel_power_db")}
    for speed in spec.speeds:
        bands = noise_bands(spec, case.frequency, track.rail.perimeter, speed, track.support)
        rows["wavelength"].append(bands.wavelength)
        rows["roughness_db"].append(bands.roughness_db)
        rows["contact_filter_db"].append(bands.contact_filter_db)
        if bands.wheel_power is not None:
            rows["wheel_power_db"].append(10 * np.log10(bands.wheel_power / W_REF))
        for k, (point, decay, energy) in enumerate(per_track):
            rates = _band_rates(decay, bands.band)
            alpha = point[bands.line_index]
            velocity = np.array(band_mean_square_velocity(bands, alpha))
            power = np.array(band_sound_power(bands, alpha, rates))
            suffix = "" if k == 0 else "_bare"
            rows[f"rail_velocity{suffix}_db"].append(10 * np.log10(velocity / V_REF**2))
            rows[f"sound_power{suffix}_db"].append(10 * np.log10(power / W_REF))
            rows[f"level_a{suffix}"].append(float(rail_sound_power_level_a(bands, alpha, rates)))
            if energy is not None:
                watts = sleeper_band_power(bands, alpha, energy[bands.line_index])
                rows[f"sleeper_power{suffix}_db"].append(10 * np.log10(np.array(watts) / W_REF))
    bare = track.damper is not None

    def stacked(name: str, present: bool = True) -> np.ndarray | None:
        return np.array(rows[name]) if present and rows[name] else None

    return NoiseResult(
        speeds=np.array(spec.speeds),
        band=bands.band,
        centre=bands.centre,
        a_weighting_db=bands.a_weighting_db,
        radiation_ratio=bands.radiation_ratio,
        decay_rate=_band_rates(damped, bands.band),
        decay_rate_bare=_band_rates(per_track[1][1], bands.band) if bare else None,
        wavelength=np.array(rows["wavelength"]),
        roughness_db=np.array(rows["roughness_db"]),
        contact_filter_db=np.array(rows["contact_filter_db"]),
        rail_velocity_db=np.array(rows["rail_velocity_db"]),
        sound_power_db=np.array(rows["sound_power_db"]),
        level_a=np.array(rows["level_a"]),
        rail_velocity_bare_db=stacked("rail_velocity_bare_db", bare),
        sound_power_bare_db=stacked("sound_power_bare_db", bare),
        level_a_bare=stacked("level_a_bare", bare),
        rail_share=spec.rail_share,
        label=problem.name if problem is not None else "track",
        sources=spec.summed_sources,
        sleeper_radiation_ratio=bands.sleeper_radiation_ratio,
        sleeper_power_db=stacked("sleeper_power_db"),
        sleeper_power_bare_db=stacked("sleeper_power_bare_db", bare),
        wheel_power_db=stacked("wheel_power_db"),
    )


def _band_rates(decay: DecayRateResult, nominal: np.ndarray) -> np.ndarray:
    """Return the decay rates (dB/m) of a DecayRateResult at the bands ``nominal`` (Hz)."""
    by_band = dict(zip(decay.band.tolist(), decay.decay_rate.tolist(), strict=True))
    return np.array([by_band[float(b)] for b in nominal])

