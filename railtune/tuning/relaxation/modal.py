"""Modal view of a physical damper: blocked-rail modes, modal masses, placement on the grid."""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
import scipy.optimize

from railtune.model.dampers import (
    Mounting,
    OneMassDamper,
    chain_matrices,
)


def chain_of(damper) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    """Masses, stiffnesses and loss factors of ``damper`` from the rail outwards."""
    if isinstance(damper, OneMassDamper):
        return (damper.m1,), (damper.k1,), (damper.eta1,)
    if damper.mounting is Mounting.M1_ON_RAIL:
        return ((damper.m1, damper.m2), (damper.k1, damper.k2), (damper.eta1, damper.eta2))
    return ((damper.m2, damper.m1), (damper.k2, damper.k1), (damper.eta2, damper.eta1))


def modes(damper) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Blocked-rail modes of a chain damper: frequencies (Hz), modal masses (kg), loss factors.

    With M-normalised mode shapes phi_r of the clamped chain and the rigid
    influence vector iota = (1, ..., 1), the effective mass of mode r is
    ``(phi_r^T M iota)^2`` (they sum to the total mass) and, undamped,
    ``k_d(omega) = -omega^2 sum_r m_r omega_r^2 / (omega_r^2 - omega^2)``.
    The modal loss factor is the strain-energy weighted mean of the springs'.
    """
    masses, springs, etas = (np.array(v, dtype=float) for v in chain_of(damper))
    n = masses.size
    lam, phi = scipy.linalg.eigh(*chain_matrices(masses, springs))
    modal_mass = (phi.T @ (masses * np.ones(n))) ** 2
    stretch = np.diff(np.vstack([np.zeros((1, n)), phi]), axis=0)  # spring i: phi_i - phi_{i-1}
    energy = springs[:, None] * stretch**2
    eta = (etas @ energy) / energy.sum(axis=0)
    return np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi), modal_mass, eta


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
