"""The memory limit a solve or a fit must stay under, and the refusal when it would not.

Tuning and calibration each estimate their own peak (:mod:`railtune.tuning.memory`,
:func:`railtune.calibration.fit.estimate_fit_bytes`) and refuse through :func:`check_peak`
before they start, in one line: the estimate, the limit and what to do.
"""

from __future__ import annotations

import os

from railtune.core.checks import QUANTITIES
from railtune.core.errors import RailtuneError

__all__ = ["GB", "check_peak", "default_memory_limit"]

GB = 1e9
"""Bytes in a GB, the unit of the memory limit."""


def default_memory_limit() -> float:
    """Return half of this machine's physical memory, GB (a shared machine's fair share)."""
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2 / GB


def check_peak(estimate: float, what: str, limit: float | None = None,
               file_limit: float | None = None, source: str = "",
               fewer: str = "fewer frequency lines (a coarser grid)") -> None:
    """Refuse a job whose estimated peak memory ``estimate`` (bytes) exceeds the limit.

    Parameters
    ----------
    estimate : float
        The job's estimated peak, bytes.
    what : str
        The job and its size, for the message ("the solve ... (n objective lines ...)").
    limit : float, optional
        The limit the caller gives, GB (first choice).
    file_limit : float, optional
        The problem's ``[solver] memory_limit``, GB (second choice); without either,
        :func:`default_memory_limit`.
    source : str
        Where the problem came from, named in a refusal under ``limit`` or the default
        (one under ``file_limit`` names its key, ``solver.memory_limit``, instead).
    fewer : str
        What to use less of, in the advice ("use ... or raise the limit").

    Raises
    ------
    RailtuneError
        If the estimate exceeds the limit, or ``limit`` is not a plausible memory size.
    """
    if limit is not None:
        reason = QUANTITIES["memory"].refusal(limit)
        if reason is not None:
            raise RailtuneError(f"memory_limit = {limit!r}: {reason}")
        gb, whose = float(limit), "the memory limit given"
    elif file_limit is not None:
        gb, whose = float(file_limit), "the memory limit"
    else:
        gb, whose = default_memory_limit(), "half this machine's memory"
    if estimate <= gb * GB:
        return
    message = (f"{what} would need about {estimate / GB:.3g} GB, more than {whose}, "
               f"{gb:.3g} GB: use {fewer}, or raise the limit ([solver] memory_limit, GB)")
    if limit is None and file_limit is not None:  # the file's key: name it
        raise RailtuneError(message, field="solver.memory_limit", value=gb)
    raise RailtuneError(f"{source}: {message}" if source else message)
