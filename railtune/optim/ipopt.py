"""The IPOPT adapter: run an NLP given as CasADi expressions, map IPOPT's statuses."""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import casadi as ca
import numpy as np

from railtune.core.interrupts import noticed
from railtune.optim.status import Status

__all__ = ["STATUS_MAP", "IpoptRun", "run_ipopt"]

STATUS_MAP = MappingProxyType({
    "Solve_Succeeded": Status.OPTIMAL,
    "Solved_To_Acceptable_Level": Status.OPTIMAL_INACCURATE,
    "Maximum_Iterations_Exceeded": Status.ITERATION_LIMIT,
    "Maximum_CpuTime_Exceeded": Status.ITERATION_LIMIT,
    "Maximum_WallTime_Exceeded": Status.ITERATION_LIMIT,
    "Infeasible_Problem_Detected": Status.INFEASIBLE,
})
"""IPOPT return statuses (``solver.stats()["return_status"]``); anything else is FAILED."""


@dataclass(frozen=True)
class IpoptRun:
    """One IPOPT run.

    Attributes
    ----------
    status : Status
        IPOPT's return status mapped by :data:`STATUS_MAP`.
    ipopt_status : str
        IPOPT's own return status.
    x : ndarray
        The final iterate (all NLP variables).
    iterations : int
        IPOPT iterations.
    seconds : float
        Wall-clock time of the solve, s.
    """

    status: Status
    ipopt_status: str
    x: np.ndarray
    iterations: int
    seconds: float


def run_ipopt(nlp: dict, x0: np.ndarray, *, lbx: np.ndarray, ubx: np.ndarray,
              lbg: np.ndarray, ubg: np.ndarray, max_iter: int, tol: float,
              options: dict | None = None, hessian: ca.Function | None = None) -> IpoptRun:
    """Solve ``nlp`` (CasADi ``{"x", "f", "g"}``) with IPOPT from ``x0``; never raises on failure.

    IPOPT uses its limited-memory Hessian approximation (exact gradients and
    Jacobians come from CasADi), or, given ``hessian``, that function as the
    Hessian of the Lagrangian (CasADi's ``hess_lag``: inputs x, p, lam_f, lam_g;
    output its upper triangle), e.g. the Gauss-Newton ``lam_f J^T J`` of a least-
    squares fit.  ``options`` are further IPOPT options by name.

    Raises
    ------
    KeyboardInterrupt
        On Ctrl-C (:class:`~railtune.core.interrupts.Terminated` on SIGTERM) during
        the solve, which CasADi would otherwise end as a failed solve
        (:func:`railtune.core.interrupts.noticed`); the warning CasADi prints about
        it is left out.
    """
    opts: dict[str, Any] = {  # CasADi's option values: numbers, strings, a Function
        "ipopt.max_iter": int(max_iter),
        "ipopt.tol": float(tol),
        "ipopt.hessian_approximation": "limited-memory",
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "print_time": False,
    }
    if hessian is not None:
        opts["ipopt.hessian_approximation"] = "exact"
        opts["hess_lag"] = hessian
    opts.update({f"ipopt.{k}": v for k, v in (options or {}).items()})
    solver = ca.nlpsol("tune", "ipopt", nlp, opts)
    start = time.perf_counter()
    with noticed(), _unsaid(_CASADI_INTERRUPTED):
        sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    stats = solver.stats()
    raw = stats.get("return_status", "unknown")
    return IpoptRun(STATUS_MAP.get(raw, Status.FAILED), raw, np.array(sol["x"]).ravel(),
                    int(stats.get("iter_count", 0)), time.perf_counter() - start)


@contextlib.contextmanager
def _unsaid(text: str) -> Iterator[None]:
    """Leave out of ``sys.stderr`` the lines written in the block that contain ``text``.

    In the main thread only, where interrupts arrive: ``sys.stderr`` is the
    process's, and solves in threads (a Dask worker's) would swap it in turn.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    stream = _Unsaid(sys.stderr, text)
    try:
        with contextlib.redirect_stderr(stream):
            yield
    finally:
        stream.flush()


_CASADI_INTERRUPTED = '"KeyboardInterruptException"'
"""What CasADi's warning line about an interrupt it caught contains."""


class _Unsaid:
    """A text stream passing on to ``stream`` every line but those containing ``text``.

    CasADi writes its warnings to Python's ``sys.stderr``; the one about an
    interrupt it caught would be a second line beside the command line's
    "interrupted".  A line is passed on when it is complete, the rest on :meth:`flush`.
    """

    def __init__(self, stream: Any, text: str) -> None:
        self._stream, self._text, self._line = stream, text, ""

    def write(self, data: str) -> int:
        """Pass on the complete lines of ``data`` that do not contain the text."""
        *lines, self._line = (self._line + data).split("\n")
        for line in lines:
            if self._text not in line:
                self._stream.write(line + "\n")
        return len(data)

    def flush(self) -> None:
        """Pass on the incomplete line, if any (and if it does not contain the text)."""
        if self._line and self._text not in self._line:
            self._stream.write(self._line)
        self._line = ""
        self._stream.flush()
