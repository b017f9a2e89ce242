"""The receptance linearised in the grid weights about the current relaxed damper."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from railtune.derivatives.sensitivity import receptance_sensitivity
from railtune.tuning.relaxation.grid import GridDamper, absorbers
from railtune.tuning.spec import Scenario, TuningSpec


@dataclass(frozen=True)
class Linearisation:
    """One scenario's receptance, linear in the grid weights: ``alpha = b + A w``.

    ``a`` and ``b`` are scaled by ``1 / scale`` and have rows (line, point),
    lines varying slowest.  ``alpha`` and ``deriv`` are the true receptance
    (m/N) and its derivative by k_d (m/N per N/m) at the linearisation point,
    (n_lines, n_points); ``stiffness`` is k_d there (N/m, per line).
    """

    a: np.ndarray
    b: np.ndarray
    alpha: np.ndarray
    deriv: np.ndarray
    stiffness: np.ndarray
    frequency: np.ndarray
    spacing: float

    def receptance(self, stiffness: np.ndarray) -> np.ndarray:
        """Return the linearised receptance (m/N) for damper stiffness ``stiffness`` (N/m)."""
        return self.alpha + self.deriv * (stiffness - self.stiffness)[:, None]

    # -- building blocks of the objectives' convex surrogates ------------------------------

    def parts(self, w: Any) -> tuple[Any, Any]:
        """Return the real and imaginary parts of ``b + A w``, one row per (line, point).

        ``w`` is a cvxpy variable (or a numeric vector) of grid weights, kg.
        """
        return np.real(self.a) @ w + np.real(self.b), np.imag(self.a) @ w + np.imag(self.b)

    def rows_at(self, lines: np.ndarray) -> np.ndarray:
        """Return the rows of ``a`` (line-major) of the lines ``lines`` at every point."""
        n_points = self.alpha.shape[1]
        return (lines[:, None] * n_points + np.arange(n_points)).reshape(-1)

    def energy_factor(self, rows: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """Return R, (n_grid + 1, n_grid + 1), with ``||R (w, 1)||^2 = sum weights |b + A w|^2``.

        The rows of ``[A b]`` (real and imaginary parts stacked, scaled by
        sqrt(weights)) are compressed to the triangular factor of their QR
        decomposition (zero-padded when there are fewer rows), so the conic model
        stays small however many lines and points there are.  Entries below 1e-10
        of the largest are rounding noise of the (numerically rank-deficient) factor
        and are set to zero: they would only spoil the conic solver's scaling.
        """
        root = np.sqrt(weights)[:, None]
        block = np.hstack([self.a[rows], self.b[rows, None]]) * root
        r = np.linalg.qr(np.vstack([np.real(block), np.imag(block)]), mode="r")
        r[np.abs(r) < 1e-10 * np.max(np.abs(r))] = 0.0
        return np.vstack([r, np.zeros((block.shape[1] - r.shape[0], block.shape[1]))])


def linearise(spec: TuningSpec, scenario: Scenario, grid: GridDamper, scale: float
               ) -> Linearisation:
    """Return ``alpha = b + A w`` of ``scenario`` about the grid damper ``grid``."""
    case = scenario.case
    f = case.frequency[spec.objective.lines(case.frequency)]
    kappa = absorbers(2 * np.pi * f, grid.grid_hz, grid.eta)
    track = dataclasses.replace(case.track, damper=grid)
    stiffness = kappa @ grid.weights
    alpha, deriv = receptance_sensitivity(track, f, case.force_x,
                                          spec.objective.response_points(case),
                                          damper_stiffness=stiffness)
    a = (deriv[:, :, None] * kappa[:, None, :]).reshape(-1, grid.weights.size) / scale
    b = alpha.reshape(-1) / scale - a @ grid.weights
    return Linearisation(a, b, alpha, deriv, stiffness, f, case.track.spacing)
