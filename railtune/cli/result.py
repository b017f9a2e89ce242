"""What a command returns: the lines it prints, its warnings, its exit status, its files.

A command computes and formats; :func:`railtune.cli.main.main` writes the files
(each atomically), prints the lines and the warnings and returns the status.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["EXIT_BAD_INPUT", "EXIT_NOT_SOLVED", "EXIT_OK", "CommandResult", "Output"]

EXIT_OK = 0
EXIT_NOT_SOLVED = 1
"""A solve or fit that did not converge, or a batch with failed runs."""
EXIT_BAD_INPUT = 2
"""Bad input: a problem-file error, an unwritable output."""


@dataclass(frozen=True)
class Output:
    """A file a command writes when it is done.

    Attributes
    ----------
    path : str
        The file, as the user gave it (the "wrote PATH" line names it so).
    write : callable
        ``write(path)`` writes the file to ``path`` atomically; the command line
        gives it a hidden name beside the file, and renames it into place once
        every output is complete (:mod:`railtune.cli.main`).
    """

    path: str
    write: Callable[[str], object]


@dataclass(frozen=True)
class CommandResult:
    """The outcome of one command.

    Attributes
    ----------
    lines : tuple of str
        What it prints on standard output, line by line (a "wrote PATH" line
        follows for each output written).
    outputs : tuple of Output
        The files to write, in the order their "wrote" lines are printed.
    warnings : tuple of str
        Lines for standard error, each printed as ``railtune: warning: ...``.
    exit_status : int
        :data:`EXIT_OK`, or :data:`EXIT_NOT_SOLVED`.
    """

    lines: tuple[str, ...]
    outputs: tuple[Output, ...] = ()
    warnings: tuple[str, ...] = ()
    exit_status: int = EXIT_OK
