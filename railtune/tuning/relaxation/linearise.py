"""The receptance linearised in the grid weights about the current relaxed damper."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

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


def response_points(spec: TuningSpec, scenario: Scenario) -> np.ndarray:
    """Response positions (m) the objective needs on ``scenario``."""
    case = scenario.case
    if spec.objective.needs_decay_positions:
        return case.force_x + spec.objective.response_distances(case.track.spacing)
    return np.asarray(case.response_x, dtype=float)


def linearise(spec: TuningSpec, scenario: Scenario, grid: GridDamper, scale: float
               ) -> Linearisation:
    """Return ``alpha = b + A w`` of ``scenario`` about the grid damper ``grid``."""
    case = scenario.case
    f = case.frequency[spec.objective.lines(case.frequency)]
    kappa = absorbers(2 * np.pi * f, grid.grid_hz, grid.eta)
    track = dataclasses.replace(case.track, damper=grid)
    stiffness = kappa @ grid.weights
    alpha, deriv = receptance_sensitivity(track, f, case.force_x, response_points(spec, scenario),
                                          damper_stiffness=stiffness)
    a = (deriv[:, :, None] * kappa[:, None, :]).reshape(-1, grid.weights.size) / scale
    b = alpha.reshape(-1) / scale - a @ grid.weights
    return Linearisation(a, b, alpha, deriv, stiffness, f, case.track.spacing)
