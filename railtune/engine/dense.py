"""The paper's straightforward method: a dense solve of eq (35) per frequency.

Kept as the reference the wave engine is benchmarked and tested against.  With
``g_T = -alpha_f`` (paper eq 32 in railtune's sign convention, receptance
positive downwards), eq (34) at the spring positions reads
``(I + G K) W = alpha_f(s - x0)``, ``G_ij = alpha_f(s_i - s_j)`` and
``K = diag(k_t, ..., k_d, ...)``; the response follows from eq (33).
Cost O(N^3) per frequency.
"""

from __future__ import annotations

import numpy as np

from railtune.engine.freewaves import FreeWaves

__all__ = ["dense_receptance"]


def dense_receptance(
    waves: FreeWaves,
    spring_x: np.ndarray,
    spring_kind: np.ndarray,
    stiffness: list,
    force_x: float,
    response_x: np.ndarray,
) -> np.ndarray:
    """Return the receptance (n_frequency, n_response), m/N, by eq (35).

    Parameters are those of :func:`railtune.engine.wave.wave_receptance`, with numeric
    stiffness arrays only.  One frequency at a time, as the paper does.
    """
    spring_x = np.asarray(spring_x, dtype=float)
    response_x = np.asarray(response_x, dtype=float).reshape(-1)
    kappa = np.stack([np.asarray(stiffness[k]) for k in spring_kind], axis=-1)
    d_ss = np.abs(spring_x[:, None] - spring_x[None, :])
    d_s0 = np.abs(spring_x - force_x)
    d_xs = np.abs(response_x[:, None] - spring_x[None, :])
    d_x0 = np.abs(response_x - force_x)
    eye = np.eye(spring_x.size)
    out = np.empty((waves.k.shape[0], response_x.size), dtype=complex)
    for i in range(waves.k.shape[0]):
        one = FreeWaves(k=waves.k[i : i + 1], a=waves.a[i : i + 1])
        g_ss = one.receptance(d_ss)[0]
        w_s = np.linalg.solve(eye + g_ss * kappa[i], one.receptance(d_s0)[0])
        out[i] = one.receptance(d_x0)[0] - one.receptance(d_xs)[0] @ (kappa[i] * w_s)
    return out
