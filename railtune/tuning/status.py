"""One status vocabulary for every solve: the NLP, the relaxation and the whole tuning.

Each solver adapter maps its own return codes onto :class:`Status` next to its
code (IPOPT's in :mod:`railtune.tuning.ipopt`, cvxpy's in
:mod:`railtune.tuning.relaxation.convex`); everything else speaks only this.
"""

from __future__ import annotations

import enum

__all__ = ["SUCCESS", "Status"]


class Status(enum.Enum):
    """Outcome of a solve."""

    OPTIMAL = "optimal"
    OPTIMAL_INACCURATE = "optimal-inaccurate"
    ITERATION_LIMIT = "iteration-limit"
    INFEASIBLE = "infeasible"
    FAILED = "failed"


SUCCESS = frozenset({Status.OPTIMAL, Status.OPTIMAL_INACCURATE})
"""The statuses that come with a usable solution (cvxpy's ``SOLUTION_PRESENT``)."""
