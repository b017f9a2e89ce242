"""Receptance and its exact derivative with respect to the damper stiffness k_d.

With every damper identical, the track's receptance at each frequency is a
holomorphic function of the one complex number k_d(omega).  Running the wave
engine on :class:`~railtune.core.complexmath.Dual` numbers gives alpha and
d alpha / d k_d together, exactly (forward-mode differentiation of the same
code), for the convex relaxation's linearisation.
"""

from __future__ import annotations

import numpy as np

from railtune.core.complexmath import Dual
from railtune.core.errors import RailtuneError
from railtune.engine.wave import wave_receptance
from railtune.model.track import DAMPER, Track

__all__ = ["receptance_sensitivity"]


def receptance_sensitivity(
    track: Track,
    frequency: np.ndarray,
    force_x: float,
    response_x: np.ndarray,
    damper_stiffness: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``alpha`` (m/N) and ``d alpha / d k_d`` (m/N per N/m).

    Parameters
    ----------
    track : Track
        A track with a damper (its k_d is the default linearisation point).
    frequency : array_like, shape (n_frequency,)
        Frequencies, Hz.
    force_x : float
        Force position, m.
    response_x : array_like, shape (n_response,)
        Response positions, m.
    damper_stiffness : array_like of complex, shape (n_frequency,), optional
        The k_d (N/m) at which to evaluate, instead of the track's damper.

    Returns
    -------
    alpha, derivative : ndarray of complex, shape (n_frequency, n_response)
    """
    if track.damper is None:
        raise RailtuneError("receptance_sensitivity needs a track with a damper")
    frequency = np.asarray(frequency, dtype=float).reshape(-1)
    response = np.atleast_1d(np.asarray(response_x, dtype=float))
    points = np.append(response, float(force_x))
    x, kind, stiffness = track.springs(frequency, (points.min(), points.max()))
    kd = stiffness[DAMPER] if damper_stiffness is None else np.asarray(damper_stiffness)
    stiffness[DAMPER] = Dual(kd, np.ones_like(kd))
    cols = wave_receptance(track.rail.free_waves(frequency), x, kind, stiffness,
                           float(force_x), response, track.cell)
    alpha = np.stack([np.broadcast_to(c.value, frequency.shape) for c in cols], axis=-1)
    deriv = np.stack([np.broadcast_to(c.deriv, frequency.shape) for c in cols], axis=-1)
    return alpha, deriv
