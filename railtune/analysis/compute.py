"""One entry point per job: receptance and decay rate of a problem or a track."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from railtune.analysis.decay import decay_rate as _track_decay_rate
from railtune.analysis.results import DecayRateResult, ReceptanceResult
from railtune.core.errors import RailtuneError, TrackTooShortError
from railtune.model.case import Case
from railtune.model.rail import Rail
from railtune.model.track import Track

__all__ = ["HasCase", "decay_rate", "pinned_pinned_frequency", "ppr_frequency", "ppr_width",
           "receptance"]


@runtime_checkable
class HasCase(Protocol):
    """What the entry points need of a problem: its case and name (read-only)."""

    @property
    def case(self) -> Case:
        """The load case."""
        ...

    @property
    def name(self) -> str:
        """The problem's name."""
        ...


def _split(source: Case | HasCase | Track) -> tuple[Case | None, Track]:
    """Return the case of ``source`` (None for a track built in code) and its track."""
    if isinstance(source, Case):
        return source, source.track
    if isinstance(source, HasCase):
        return source.case, source.case.track
    return None, source


def _label(source: Case | HasCase | Track) -> str:
    return source.name if isinstance(source, HasCase) else "track"


def _grid(case: Case | None, frequency: npt.ArrayLike | None) -> np.ndarray:
    if frequency is None:
        if case is not None:
            return case.frequency
        raise RailtuneError("frequency (Hz) is required when computing from a Track")
    frequency = np.asarray(frequency, dtype=float).reshape(-1)
    if frequency.size == 0 or not np.all(np.isfinite(frequency)) or np.any(frequency <= 0):
        raise RailtuneError("frequencies must be finite and > 0 Hz")
    return frequency


def receptance(
    source: Case | HasCase | Track,
    *,
    frequency: npt.ArrayLike | None = None,
    force_x: float | None = None,
    response_x: npt.ArrayLike | None = None,
    method: str = "wave",
) -> ReceptanceResult:
    """Return the receptance of a problem or a track (paper eq 36).

    Parameters
    ----------
    source : Case, Problem or Track
        A load case or a loaded problem (its grid, force and response points are
        the defaults), or a track built in code.
    frequency : array_like, optional
        Frequencies, Hz; required for a Track.
    force_x : float, optional
        Force position, m; default the problem's, or the track's centre mid-bay.
    response_x : float or array_like, optional
        Response positions, m; default the problem's, or the force point.
    method : {"wave", "dense"}
        The O(N) wave engine or the paper's dense solve of eq (35).

    Returns
    -------
    ReceptanceResult
        ``.values`` of shape (n_frequency, n_response), m/N.
    """
    case, track = _split(source)
    grid = _grid(case, frequency)
    if force_x is None:
        force_x = case.force_x if case is not None else track.centre_mid_bay
    if response_x is None:
        response_x = case.response_x if case is not None else force_x
    response = np.atleast_1d(np.asarray(response_x, dtype=float))
    values = track.receptance(grid, force_x, response, method=method)
    label = _label(source)
    return ReceptanceResult(frequency=grid, x=response, force_x=float(force_x),
                            values=values, label=label)


def decay_rate(
    source: Case | HasCase | Track,
    *,
    frequency: npt.ArrayLike | None = None,
    force_x: float | None = None,
) -> DecayRateResult:
    """Return the EN 15461 track decay rate per one-third-octave band.

    Parameters
    ----------
    source : Case, Problem or Track
        A load case or a loaded problem (its grid and force point), or a track
        built in code.
    frequency : array_like, optional
        Frequency lines, Hz; required for a Track.  Bands whose nominal
        frequency lies in the grid's range and that hold at least one line are
        reported.
    force_x : float, optional
        Force position, m; default the problem's, or the centre mid-bay.

    Raises
    ------
    TrackTooShortError
        For a track too short for the 29 EN 15461 positions; for a case or a problem
        its ``field`` is ``"support.sleepers"`` and the message says how many to use.
    """
    case, track = _split(source)
    if case is not None:
        x0: float | str | None = force_x
        if x0 is None:  # a keyword position moves with N, which the error message uses
            x0 = case.force_at or case.force_x
        try:
            return _track_decay_rate(track, _grid(case, frequency), x0,
                                     label=_label(source))
        except TrackTooShortError as exc:
            raise TrackTooShortError(str(exc), field="support.sleepers",
                                     value=case.track.sleepers) from None
    return _track_decay_rate(track, _grid(None, frequency), force_x, label="track")


def pinned_pinned_frequency(rail: Rail, spacing: float) -> float:
    """Return the pinned-pinned frequency of a rail span ``spacing`` long, Hz.

    The frequency at which the propagating bending wavenumber equals
    pi / spacing (half a wavelength per bay), i.e. a simply supported span of
    the rail beam (Timoshenko or Euler-Bernoulli as the rail is set).
    """
    from scipy.optimize import brentq  # here, so that the decay rate does not load SciPy

    def mismatch(f: float) -> float:
        k = rail.free_waves(np.array([f])).k[0]
        return float(np.max(k.real)) * spacing - np.pi  # the propagating wave's wavenumber

    hi = 10.0
    while mismatch(hi) < 0:
        hi *= 2
    return float(brentq(mismatch, hi / 2 if hi > 10 else 1.0, hi, xtol=1e-6))


def ppr_frequency(track: Track, resolution: float = 1.0) -> float:
    """Return the pinned-pinned resonance of the bare track, Hz.

    The peak of the bare track's centre mid-bay point receptance on a grid of
    ``resolution`` Hz within +-25 % of :func:`pinned_pinned_frequency`.
    """
    f_pp = pinned_pinned_frequency(track.rail, track.spacing)
    grid = np.arange(np.floor(0.75 * f_pp), np.ceil(1.25 * f_pp) + resolution, resolution)
    bare = track.bare()
    mag = np.abs(bare.receptance(grid, bare.centre_mid_bay, bare.centre_mid_bay)[:, 0])
    return float(grid[np.argmax(mag)])


def ppr_width(track: Track, ppr_hz: float | None = None) -> float | None:
    """Return the half-power width of the bare track's pinned-pinned resonance, Hz.

    The band around the peak of the bare track's centre mid-bay point receptance
    within which ``|alpha|^2`` stays above half its peak (the -3 dB points), found
    on the receptance itself.  At the PPR the rail bends between supports that
    hardly move, so its width is mostly the rail's own damping, ``eta f_pp`` for a
    loss factor ``eta`` on E and G, plus what the pads and sleepers take out: on
    the paper's track (``loss_factor = 0``) about 2 Hz at 982 Hz, with a rail loss
    factor of 0.02 about 20 Hz.

    Parameters
    ----------
    track : Track
        The track; its damper, if any, is left out.
    ppr_hz : float, optional
        The PPR, Hz (default :func:`ppr_frequency`), refined here to its peak.

    Returns
    -------
    float or None
        The width, Hz; None when the receptance does not fall 3 dB on both sides
        within +-25 % of :func:`pinned_pinned_frequency` (no distinct resonance).
    """
    from scipy.optimize import brentq, minimize_scalar

    bare = track.bare()
    x = bare.centre_mid_bay
    f_pp = pinned_pinned_frequency(track.rail, track.spacing)
    centre = ppr_frequency(track) if ppr_hz is None else float(ppr_hz)

    def power(f: float) -> float:
        return float(np.abs(bare.receptance(np.array([f]), x, x)[0, 0]) ** 2)

    peak_at = minimize_scalar(lambda f: -power(f), bounds=(centre - 1.0, centre + 1.0),
                              method="bounded", options={"xatol": 1e-4}).x
    half = power(peak_at) / 2

    def edge(direction: float) -> float | None:
        limit = f_pp * (1 + 0.25 * direction)
        step, inner = 0.01, peak_at
        while True:
            outer = peak_at + direction * step
            if direction * (outer - limit) > 0:
                return None
            if power(outer) < half:
                return float(brentq(lambda f: power(f) - half, min(inner, outer),
                                    max(inner, outer), xtol=1e-4))
            inner, step = outer, step * 1.5

    lower, upper = edge(-1.0), edge(1.0)
    return None if lower is None or upper is None else upper - lower
