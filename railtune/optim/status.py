"""One status vocabulary for every solve: the NLP, the relaxation and the whole tuning.

Each solver adapter maps its own return codes onto :class:`Status` next to its
code (IPOPT's in :mod:`railtune.optim.ipopt`, cvxpy's in :mod:`railtune.optim.conic`);
everything else speaks only this.
"""

from __future__ import annotations

import enum

__all__ = ["SUCCEEDED", "SUCCESS", "Status"]


class Status(enum.Enum):
    """Outcome of a solve."""

    OPTIMAL = "optimal"
    OPTIMAL_INACCURATE = "optimal-inaccurate"
    ITERATION_LIMIT = "iteration-limit"
    INFEASIBLE = "infeasible"
    FAILED = "failed"


SUCCESS = frozenset({Status.OPTIMAL, Status.OPTIMAL_INACCURATE})
"""The statuses of a converged solve.

A solve or calibration result is ``converged`` with one of these, the relaxation and
the working-set loop go on to their next step only after one, multistart and the
calibration prefer starts that reached one, and batch, report and command line count
a run without one as failed. This is narrower than cvxpy's ``SOLUTION_PRESENT``
(optimal, optimal-inaccurate and user limit): a solver stopped at its limit
(``ITERATION_LIMIT`` here, which cvxpy's ``USER_LIMIT`` maps to) returns an iterate,
but one that has not converged, so it is no success.
"""

SUCCEEDED = frozenset(s.value for s in SUCCESS)
"""The values of :data:`SUCCESS`, as the JSON run records of batch and report spell them."""
