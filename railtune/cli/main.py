"""The ``railtune`` command line: parse, run one command, write its files, print.

Bad input never shows a traceback: any :class:`~railtune.core.errors.RailtuneError`
(a problem-file error names the file, section, key and value) is printed on one
line to standard error and the exit status is 2.  A solve or fit that does not
converge prints a warning line on standard error and exits 1; its files are
still written and say so.  Each command (one module per command, its ``run``)
returns a :class:`~railtune.cli.result.CommandResult`; the files are written
only after everything has been computed, each atomically, with the permissions
the umask gives any new file.

Commands that write a plot select matplotlib's file-only "Agg" backend once, at
start-up; the library itself never touches the backend.

Each command imports what it needs when it runs: ``--help`` loads no numpy, the
analysis commands no CasADi or cvxpy, and only ``--plot`` loads matplotlib.
Before numpy loads, the BLAS libraries (numpy's OpenBLAS, CasADi's OpenBLAS and
OpenMP) are held to one thread each unless the user set
:data:`BLAS_THREAD_VARIABLES`: railtune's matrices are small, so further threads
only spin (``python -m benchmarks.bench_startup --threads`` measures it).
``railtune batch`` workers inherit the setting.
"""

from __future__ import annotations

import importlib
import os
import sys
import warnings
from collections.abc import Sequence

from railtune.cli.common import check_outputs
from railtune.cli.parser import build_parser
from railtune.cli.result import EXIT_BAD_INPUT, CommandResult
from railtune.core.errors import RailtuneError, RailtuneWarning
from railtune.core.registry import Registry

__all__ = ["BLAS_THREAD_VARIABLES", "COMMANDS", "EXIT_INTERRUPTED", "main"]

BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""Thread counts of OpenBLAS, OpenMP and MKL, set to 1 by :func:`main` where unset."""

EXIT_INTERRUPTED = 130

COMMANDS: Registry[str] = Registry("command", {
    "receptance": "railtune.cli.receptance",
    "decay-rate": "railtune.cli.decay_rate",
    "noise": "railtune.cli.noise",
    "bloch": "railtune.cli.bloch",
    "solve": "railtune.cli.solve",
    "calibrate": "railtune.cli.calibrate",
    "batch": "railtune.cli.batch",
    "report": "railtune.cli.report",
})
"""The module of each command, imported when the command runs; each has ``run(args)``."""


def _one_blas_thread() -> None:
    """Set every unset :data:`BLAS_THREAD_VARIABLES` to 1, if numpy is not loaded yet.

    The libraries read them once, when they load; in a process that has
    loaded numpy already (``main`` called from Python) the caller's set-up
    stands and the environment is left alone.
    """
    if "numpy" in sys.modules:
        return
    for name in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(name, "1")


def _use_file_backend() -> None:
    """Select matplotlib's "Agg" backend: the command line writes images, shows none."""
    import matplotlib

    matplotlib.use("Agg")


def _written(result: CommandResult) -> list[str]:
    """Write the command's files in order; return its lines with a "wrote PATH" for each."""
    lines = list(result.lines)
    for output in result.outputs:
        output.write(output.path)
        lines.append(f"wrote {output.path}")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status.

    0 ok; 1 a solve or fit that did not converge, or a batch with failed runs;
    2 bad input; 130 interrupted.
    """
    _one_blas_thread()
    args = build_parser().parse_args(argv)
    try:
        check_outputs(args)
        if getattr(args, "plot", None):
            _use_file_backend()
        if args.command == "batch":  # the workers draw <run>.png; forked or spawned, they
            os.environ["MPLBACKEND"] = "Agg"  # read the backend from the environment
        command = importlib.import_module(COMMANDS.lookup(args.command))
        with warnings.catch_warnings():  # unit slips: said once, as the command's lines
            warnings.simplefilter("ignore", RailtuneWarning)  # (cli.common.load)
            result: CommandResult = command.run(args)
        lines = _written(result)
    except RailtuneError as exc:  # its notes: the warnings given before it (cli.common.warned)
        for note in getattr(exc, "__notes__", ()):
            print(f"railtune: warning: {note}", file=sys.stderr)
        print(f"railtune: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # an output path that cannot be written
        target = exc.filename or ""
        print(f"railtune: error: cannot write {target}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:  # a batch says what it kept (BatchInterrupted)
        print(f"railtune: interrupted{': ' if str(exc) else ''}{exc}", file=sys.stderr)
        return EXIT_INTERRUPTED
    try:
        if lines:
            print("\n".join(lines))
    except BrokenPipeError:  # e.g. piped into `head`
        sys.stderr.close()
        return result.exit_status
    for warning in result.warnings:
        print(f"railtune: warning: {warning}", file=sys.stderr)
    return result.exit_status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
