"""The lines an epigraph (the peak) bounds in the NLP: where a working set starts and grows.

At the optimum only a few lines bound the peak; the NLP can bound a working set of
lines, and :func:`railtune.tuning.solve.solve` checks every line after it.  Both rules
read numeric ``|alpha|^2`` of shape (n_lines, n_points), (m/N)^2, and return row indices.
"""

from __future__ import annotations

import numpy as np

__all__ = ["violated_lines", "working_lines"]


def working_lines(power: np.ndarray, *, neighbours: int = 1, top: int = 3) -> np.ndarray:
    """Return the lines an epigraph on a working set starts from.

    The rule: every local maximum of every response point's ``|alpha|^2``
    over the lines (a line at least as large as both neighbours; a line at
    the band's edge compared with its one neighbour, so that a peak at the
    edge counts), ``neighbours`` lines either side of each, and the ``top``
    largest lines of each point.  A resonance that moves under tuning by a
    line or so stays inside; one that moves further shows up as a violated
    line (:func:`violated_lines`).

    Parameters
    ----------
    power : ndarray, shape (n_lines, n_points)
        ``|alpha|^2`` on the objective's lines, (m/N)^2.
    neighbours : int
        Lines added on either side of each local maximum.
    top : int
        Largest lines of each point added.

    Returns
    -------
    ndarray of int
        Sorted, distinct row indices of ``power``.
    """
    power = np.asarray(power, dtype=float)
    n = power.shape[0]
    lower = np.vstack([np.full((1, power.shape[1]), -np.inf), power[:-1]])
    upper = np.vstack([power[1:], np.full((1, power.shape[1]), -np.inf)])
    peaks = np.flatnonzero(np.any((power >= lower) & (power >= upper), axis=1))
    around = (peaks[:, None] + np.arange(-neighbours, neighbours + 1)).ravel()
    largest = np.argsort(-power, axis=0, kind="stable")[:top].ravel()
    return np.unique(np.concatenate([np.clip(around, 0, n - 1), largest]))


def violated_lines(power: np.ndarray, bound: float, rtol: float) -> np.ndarray:
    """Return the lines whose ``|alpha|^2`` exceeds ``bound`` by more than ``rtol``.

    A line is violated where ``|alpha_i|^2 > bound (1 + rtol)`` at any point.

    Parameters
    ----------
    power : ndarray, shape (n_lines, n_points)
        ``|alpha|^2`` on the objective's lines, (m/N)^2.
    bound : float
        The epigraph's bound on ``|alpha|^2``, (m/N)^2.
    rtol : float
        Relative tolerance.

    Returns
    -------
    ndarray of int
        Sorted row indices of ``power``.
    """
    return np.flatnonzero(np.any(np.asarray(power) > bound * (1 + rtol), axis=1))
