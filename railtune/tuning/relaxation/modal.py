"""Modal view of a physical damper: blocked-rail modes, modal masses, placement on the grid."""

from __future__ import annotations

import math

import numpy as np


def on_grid(freqs: np.ndarray, masses: np.ndarray, grid_hz: np.ndarray) -> np.ndarray:
    """Spread each modal mass over its two neighbouring grid points (linear in log f)."""
    w = np.zeros(grid_hz.size)
    lg = np.log(grid_hz)
    for f, m in zip(freqs, masses, strict=True):
        x = float(np.clip(math.log(f), lg[0], lg[-1]))
        j = int(np.clip(np.searchsorted(lg, x) - 1, 0, lg.size - 2))
        t = (x - lg[j]) / (lg[j + 1] - lg[j])
        w[j] += (1 - t) * m
        w[j + 1] += t * m
    return w
