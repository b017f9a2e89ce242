"""The ``railtune`` command line: parse, run one command, write its files, print.

Bad input never shows a traceback: any :class:`~railtune.core.errors.RailtuneError`
(a problem-file error names the file, section, key and value) is printed on one
line to standard error and the exit status is 2.  A solve or fit that does not
converge prints a warning line on standard error and exits 1; its files are
still written and say so.  Each command (one module per command, its ``run``)
returns a :class:`~railtune.cli.result.CommandResult`; the files are written
only after everything has been computed, each atomically, with the permissions
the umask gives any new file.

An interrupt means the same wherever it falls (loading, the relaxation, IPOPT,
a fit, a plot, the writing): Ctrl-C prints ``railtune: interrupted`` on one line
and exits 130, SIGTERM prints ``railtune: terminated`` and exits 143 (128 + the
signal's number, as a shell reports it), and no output file is written: each file
goes to a hidden temporary file beside it, and all are renamed into place together
once every one is complete, with the signals held back for those renames
(:mod:`railtune.core.interrupts`; a solver that catches the interrupt and reports a
failed solve does not count, nor a CasADi error wrapping it).  Only printing the
lines is left after that.  ``railtune batch`` keeps its finished runs, ends its
workers and writes its summary, on SIGTERM as on Ctrl-C, and says how many it kept.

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

import argparse
import importlib
import os
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

from railtune.cli.common import check_outputs
from railtune.cli.parser import build_parser
from railtune.cli.result import EXIT_BAD_INPUT, CommandResult
from railtune.core.errors import RailtuneError, RailtuneWarning
from railtune.core.interrupts import Noticed, Terminated, held, noticed, sigterm_interrupts
from railtune.core.registry import Registry

__all__ = ["BLAS_THREAD_VARIABLES", "COMMANDS", "EXIT_INTERRUPTED", "EXIT_TERMINATED", "main"]

BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""Thread counts of OpenBLAS, OpenMP and MKL, set to 1 by :func:`main` where unset."""

EXIT_INTERRUPTED = 130
"""Ctrl-C (SIGINT): 128 + 2."""
EXIT_TERMINATED = 143
"""SIGTERM: 128 + 15."""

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


def _staging(path: str) -> Path:
    """Return a hidden name beside ``path`` for its file until it is complete.

    It keeps the suffix, which names the format of a plot.
    """
    import secrets

    target = Path(path)
    return target.with_name(f".{target.stem}.{secrets.token_hex(4)}.part{target.suffix}")


def _written(result: CommandResult, seen: Noticed) -> list[str]:
    """Write the command's files; return its lines with a "wrote PATH" for each.

    Each file is written (atomically) under a :func:`_staging` name; when all are
    complete, and no interrupt came meanwhile (``seen``), they are renamed into
    place together, with interrupts held back.  An interrupt or an error before
    then removes the staged files: none of the command's files is written.
    """
    lines = list(result.lines)
    staged: list[tuple[Path, str]] = []
    try:
        for output in result.outputs:
            with held():  # noted before anything can be written under its name
                staged.append((_staging(output.path), output.path))
            output.write(str(staged[-1][0]))
        with held():
            if seen:  # swallowed where it fell (a finaliser, say): the command is stopped
                raise seen.interrupt()
            for staging, path in staged:
                if os.path.lexists(staging):  # not when the write put nothing there
                    os.replace(staging, path)
            staged.clear()
    except OSError as exc:
        if exc.filename in (str(staging) for staging, _ in staged):
            exc.filename = next(path for staging, path in staged
                                if str(staging) == exc.filename)
        raise
    finally:
        with held():
            for staging, _ in staged:
                staging.unlink(missing_ok=True)
    lines.extend(f"wrote {output.path}" for output in result.outputs)
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status.

    0 ok; 1 a solve or fit that did not converge, or a batch with failed runs;
    2 bad input; 130 interrupted (Ctrl-C); 143 terminated (SIGTERM).
    """
    _one_blas_thread()
    args = build_parser().parse_args(argv)
    with sigterm_interrupts():
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    """Run the parsed command: compute, write, print; return the exit status."""
    seen = Noticed()
    try:
        with noticed() as seen:
            return _complete(args, seen)
    except KeyboardInterrupt as exc:  # a batch says what it kept (BatchInterrupted)
        terminated = seen.terminated or isinstance(exc, Terminated)
        print(f"railtune: {'terminated' if terminated else 'interrupted'}"
              f"{': ' if str(exc) else ''}{exc}", file=sys.stderr)
        return EXIT_TERMINATED if terminated else EXIT_INTERRUPTED


def _complete(args: argparse.Namespace, seen: Noticed) -> int:
    """Run the command, write its files and print its lines; return the exit status."""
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
        lines = _written(result, seen)
    except RailtuneError as exc:  # its notes: the warnings given before it (cli.common.warned)
        if seen:  # an interrupt swallowed on the way: it is what the user asked for
            raise seen.interrupt() from None
        for note in getattr(exc, "__notes__", ()):
            print(f"railtune: warning: {note}", file=sys.stderr)
        print(f"railtune: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # an output path that cannot be written
        if seen:
            raise seen.interrupt() from None
        target = exc.filename or ""
        print(f"railtune: error: cannot write {target}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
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
