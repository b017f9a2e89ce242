"""The conic adapter: solve a cvxpy problem with Clarabel, map cvxpy's statuses.

The relaxation builds its convex model (:mod:`railtune.tuning.relaxation.convex`); this
module only runs it and tells the outcome in :class:`~railtune.optim.status.Status`, so
that the solver call and its status map sit together, as IPOPT's do in
:mod:`railtune.optim.ipopt`.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

import cvxpy as cp

from railtune.optim.status import SUCCESS, Status

__all__ = ["STATUS_MAP", "ConicRun", "convex_status", "run_clarabel"]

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
    return Status.FAILED if status is None else STATUS_MAP.get(status, Status.FAILED)


@dataclass(frozen=True, kw_only=True)
class ConicRun:
    """One Clarabel solve of a cvxpy problem.

    Attributes
    ----------
    status : Status
        cvxpy's status mapped by :data:`STATUS_MAP`; FAILED when the problem is not
        DCP or the solver raised.
    message : str
        cvxpy's status, or why there was none.
    is_dcp : bool
        True if the problem is DCP (only then is it solved).
    ran : bool
        True if the solve ran to a status.
    value : float or None
        The optimal value when the status is a success (:data:`~railtune.optim.status.SUCCESS`).
    """

    status: Status
    message: str
    is_dcp: bool
    ran: bool
    value: float | None


def run_clarabel(problem: cp.Problem) -> ConicRun:
    """Solve ``problem`` with Clarabel; never raises on a model that is not DCP or a solver error.

    The variables of ``problem`` hold the solution afterwards, as cvxpy leaves them.
    """
    if not problem.is_dcp():
        return ConicRun(status=Status.FAILED, message="the convex model is not DCP",
                        is_dcp=False, ran=False, value=None)
    try:
        problem.solve(solver=cp.CLARABEL)
    except cp.SolverError as exc:
        return ConicRun(status=Status.FAILED, message=f"solver error: {exc}", is_dcp=True,
                        ran=False, value=None)
    status = convex_status(problem.status)
    return ConicRun(status=status, message=f"cvxpy status {problem.status}", is_dcp=True,
                    ran=True, value=float(problem.value) if status in SUCCESS else None)
