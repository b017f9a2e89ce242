"""Exceptions raised by railtune.

Every error caused by user input subclasses a built-in exception and carries a
message that names where the bad value came from, the value, what is allowed and
what to do; the command line prints it on one line and exits with status 2.
"""

from __future__ import annotations

__all__ = ["ConvergenceWarning", "ProblemFileError", "RailtuneError", "TrackTooShortError"]


class RailtuneError(ValueError):
    """Invalid input to a railtune model or computation."""


class ProblemFileError(RailtuneError):
    """An invalid problem file: the message names the file, the section and key."""


class TrackTooShortError(RailtuneError):
    """The truncated track does not contain the positions a computation needs."""


class ConvergenceWarning(RuntimeWarning):
    """A computation returned its best effort without converging.

    Raised (as a warning) by a tuning solve that IPOPT did not finish and by the
    infinite track's periodic tail when it has not converged; callers filter this
    class, never every RuntimeWarning.
    """
