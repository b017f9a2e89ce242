"""The convex model of one trust-region step, solved by Clarabel, and cvxpy's status map.

Each scenario contributes its objective's own convex surrogate
(:meth:`railtune.tuning.objectives.Criterion.surrogate`) of the linearised
receptance; this module adds the mass budget and the trust region and combines
the scenarios.
"""

from __future__ import annotations

from types import MappingProxyType

import cvxpy as cp
import numpy as np

from railtune.tuning.relaxation.linearise import Linearisation
from railtune.tuning.spec import TuningSpec
from railtune.tuning.status import Status

__all__ = ["STATUS_MAP", "convex_status", "step_model"]

STATUS_MAP = MappingProxyType({
    cp.OPTIMAL: Status.OPTIMAL,
    cp.OPTIMAL_INACCURATE: Status.OPTIMAL_INACCURATE,
    cp.INFEASIBLE: Status.INFEASIBLE,
    cp.INFEASIBLE_INACCURATE: Status.INFEASIBLE,
    cp.UNBOUNDED: Status.FAILED,
    cp.UNBOUNDED_INACCURATE: Status.FAILED,
    cp.USER_LIMIT: Status.ITERATION_LIMIT,
})
"""cvxpy problem statuses mapped to railtune's; anything else is FAILED."""


def convex_status(status: str | None) -> Status:
    """Return the railtune :class:`Status` of a cvxpy problem status (FAILED if unknown)."""
    return STATUS_MAP.get(status, Status.FAILED)


def step_model(spec: TuningSpec, lins: list[Linearisation], w_prev: np.ndarray, radius: float,
               mass: tuple[float, float], scale: float, offset: float
               ) -> tuple[cp.Problem, cp.Variable]:
    """Return the trust-region step's convex model, in ``(merit - offset) / merit_unit``.

    Parameters
    ----------
    spec : TuningSpec
        The tuning problem; its objective gives each scenario's surrogate.
    lins : list of Linearisation
        Each scenario's receptance, linear in the grid weights, scaled by ``1 / scale``.
    w_prev : ndarray, shape (n_grid,)
        The current grid weights, kg.
    radius : float
        Trust-region radius: ``||w - w_prev||_1 <= radius * mass[1]``.
    mass : (float, float)
        Smallest and largest total mass, kg.
    scale : float
        Receptance scale of ``lins``, m/N.
    offset : float
        The current merit, subtracted so that the model's numbers are small.
    """
    w = cp.Variable(w_prev.size, nonneg=True)
    constraints = [cp.sum(w) >= mass[0], cp.sum(w) <= mass[1],
                   cp.norm1(w - w_prev) <= radius * mass[1]]
    values = []
    for lin in lins:
        value, extra = spec.objective.surrogate(lin, w, scale, offset)
        values.append(value)
        constraints += extra
    if len(values) == 1:
        objective = values[0]
    elif spec.aggregate == "mean":
        objective = sum(values) / len(values)
    else:  # worst: epigraph
        t = cp.Variable()
        constraints += [v <= t for v in values]
        objective = t
    return cp.Problem(cp.Minimize(objective), constraints), w
