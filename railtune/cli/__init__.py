"""The ``railtune`` command line: :func:`main` (``railtune`` and ``python -m railtune``).

:mod:`~railtune.cli.parser` builds the argument parser; one module per command
(:mod:`~railtune.cli.receptance`, ...) computes and formats, returning a
:class:`~railtune.cli.result.CommandResult`; :mod:`~railtune.cli.main` writes,
prints and returns the exit status.
"""

from railtune.cli.main import BLAS_THREAD_VARIABLES, main

__all__ = ["BLAS_THREAD_VARIABLES", "main"]
