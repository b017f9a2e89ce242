"""Exceptions raised by railtune.

Every error caused by user input subclasses a built-in exception and carries a
message that names where the bad value came from, the value, what is allowed and
what to do; the command line prints it on one line and exits with status 2.
"""

from __future__ import annotations

__all__ = ["ConvergenceWarning", "RailtuneError", "RailtuneWarning", "TrackTooShortError"]


class RailtuneError(ValueError):
    """Invalid input to a railtune model or computation.

    Parameters
    ----------
    message : str
        What is wrong and what to do, without naming a file's syntax.
    field : str, optional
        The dotted path of the input that is wrong, relative to a problem
        (``"support.sleepers"``, ``"noise.speed"``): the problem-file layer turns it into
        a message naming the file, its section, the key and the value
        (:func:`railtune.problemfile.errors.located`).
    value : object, optional
        The offending value, shown with the field.
    """

    def __init__(self, message: str, *, field: str | None = None,
                 value: object = None) -> None:
        super().__init__(message)
        self.field = field
        self.value = value

    def __reduce__(self) -> tuple:  # keep field and value across process pools
        return (_rebuild, (type(self), str(self), self.field, self.value))


def _rebuild(cls: type[RailtuneError], message: str, field: str | None,
             value: object) -> RailtuneError:
    error = cls(message)
    error.field, error.value = field, value
    return error


class TrackTooShortError(RailtuneError):
    """The truncated track does not contain the positions a computation needs."""


class ConvergenceWarning(RuntimeWarning):
    """A computation returned its best effort without converging.

    Raised (as a warning) by a tuning solve that IPOPT did not finish and by the
    infinite track's periodic tail when it has not converged; callers filter this
    class, never every RuntimeWarning.
    """


class RailtuneWarning(UserWarning):
    """A valid input that is probably not what was meant: most often a unit slip.

    Emitted when a model or a problem is built (a damper of 3650 kg, natural
    frequencies that all miss the grid, a grid in kHz, a speed in m/s), so that a
    script sees what the command line prints.  It carries the field path and value
    as :class:`RailtuneError` does, for the problem-file layer to name the file's key.

    Parameters
    ----------
    message : str
        What looks wrong and the likely unit, without naming a file's syntax.
    field : str, optional
        The dotted path of the input, relative to a problem (``"noise.speed"``).
    value : object, optional
        The value warned about.
    """

    def __init__(self, message: str, *, field: str | None = None,
                 value: object = None) -> None:
        super().__init__(message)
        self.field = field
        self.value = value
