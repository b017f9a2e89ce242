"""What the commands share: loading a problem, the damper lines, outputs and their checks."""

from __future__ import annotations

import argparse
import contextlib
import itertools
import os
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from railtune.cli.result import Output
from railtune.core.errors import RailtuneError, RailtuneWarning
from railtune.core.files import save_figure_atomic

if TYPE_CHECKING:
    from railtune.problem import Problem

__all__ = ["OUTPUT_FORMATS", "PLOT_FORMATS", "check_outputs", "damper_lines", "file_output",
           "load", "plot_output", "warned"]

PLOT_FORMATS = (".png", ".svg", ".pdf", ".jpg", ".jpeg", ".eps", ".ps", ".tif", ".tiff",
                ".webp")
"""Image formats ``--plot`` writes, by suffix."""

_OUTPUT_EXAMPLES = {"--out": "result.csv", "--plot": "plot.png", "--json": "fit.json"}

OUTPUT_FORMATS = {
    ("receptance", "--out"): (".csv",),
    ("decay-rate", "--out"): (".csv",),
    ("noise", "--out"): (".csv",),
    ("bloch", "--out"): (".csv",),
    ("solve", "--out"): (".json",),
    ("calibrate", "--out"): (".toml",),
    ("calibrate", "--json"): (".json",),
}
"""The suffixes each command's ``--out`` and ``--json`` may have, by the format they write:
a table in CSV, a result in JSON, a problem file in TOML (``--plot`` takes :data:`PLOT_FORMATS`)."""


def load(path: str) -> tuple[Problem, tuple[str, ...]]:
    """Return the problem file's problem and a warning line for each unit slip.

    The computation still runs; the warnings are the command's to print, once: the
    :class:`~railtune.core.errors.RailtuneWarning` the loading emits is held back.
    """
    from railtune.problemfile.builder import load_problem
    from railtune.problemfile.plausibility import warning_lines

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RailtuneWarning)
        problem = load_problem(path)
    return problem, tuple(warning_lines(problem))


@contextlib.contextmanager
def warned(warnings: tuple[str, ...]) -> Iterator[None]:
    """Let the warnings already given travel with an error raised in the block.

    They become the error's notes, which :func:`railtune.cli.main.main` prints as
    warning lines before the error line: a units mistake the warning names is
    often why the computation failed.
    """
    try:
        yield
    except RailtuneError as exc:
        for warning in warnings:
            exc.add_note(warning)
        raise


def damper_lines(problem: Problem) -> list[str]:
    """Return what the analysis commands print of the damper they use.

    On a tuning file the damper's free parameters are set to their ``initial``
    values or the midpoints of their ranges; the lines say which.
    """
    from railtune.model.dampers import Damper
    from railtune.problemfile.plausibility import natural_frequencies
    from railtune.tuning.summary import damper_line, parameter_text

    damper = problem.track.damper
    if not isinstance(damper, Damper):  # none (a problem file's damper is a Damper)
        return []
    lines = [f"damper: {damper_line(damper)}; natural frequencies (blocked rail) "
             + ", ".join(f"{f:.1f} Hz" for f in natural_frequencies(damper))]
    if problem.tuning is not None:
        used = [f"{parameter_text(damper, v.name)} ("
                + ("its initial value" if v.initial is not None else "the midpoint of its range")
                + ")" for v in problem.tuning.variables]
        lines.append(f"a tuning file: this analysis uses {', '.join(used)}; railtune solve "
                     f"tunes them")
    return lines


def file_output(path: str | None, write: Callable[[str], object]) -> tuple[Output, ...]:
    """Return the output ``write(path)`` writes, or none when the option was not given."""
    return () if not path else (Output(path, write),)


def plot_output(path: str | None, draw: Callable[[], Any]) -> tuple[Output, ...]:
    """Return the image output of ``draw()`` (a result's figure), or none without ``--plot``.

    The figure is drawn when the output is written, saved atomically and released.
    """
    def write(target: str) -> None:
        import matplotlib.pyplot as plt

        figure = draw()
        try:
            save_figure_atomic(figure, target, dpi=120)
        finally:
            plt.close(figure)

    return file_output(path, write)


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse unwritable outputs before any computing, so nothing partial is left.

    An output must name a file (not a folder) in an existing folder that can be
    written; an existing file must be writable; ``--out``, ``--plot`` and
    ``--json`` must differ, and each must end in a suffix of the format it gets
    (:data:`OUTPUT_FORMATS`).  The messages name the path as the user gave it.
    ``batch`` and ``report`` check their own outputs, before any work.
    """
    if args.command in ("batch", "report"):
        return
    given = [(o, p) for o, p in (("--out", args.out), ("--plot", args.plot),
                                 ("--json", getattr(args, "json", None))) if p]
    for (a, first), (b, second) in itertools.combinations(given, 2):
        if Path(first).resolve() == Path(second).resolve():
            raise RailtuneError(f"{a} and {b} are the same file {first}; give two names")
    for option, path in given:
        target = Path(path)
        parent = target.parent
        if target.is_dir():
            raise RailtuneError(f"{option} {path}: is a folder; give a file name, e.g. "
                                f"{target / Path(_OUTPUT_EXAMPLES[option]).name}")
        if not parent.is_dir():
            raise RailtuneError(f"{option} {path}: folder {parent} does not exist; create it "
                                f"or choose another path")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise RailtuneError(f"{option} {path}: folder {parent} is not writable; choose "
                                f"another path")
        if target.exists() and not os.access(target, os.W_OK):
            raise RailtuneError(f"{option} {path}: the file exists and is not writable; "
                                f"choose another path or make it writable")
        if option == "--plot" and target.suffix.lower() not in PLOT_FORMATS:
            raise RailtuneError(f"--plot {path}: unknown image format; use one of "
                                f"{', '.join(PLOT_FORMATS)}")
        allowed = OUTPUT_FORMATS.get((args.command, option))
        if allowed is not None and target.suffix.lower() not in allowed:
            raise RailtuneError(f"{option} {path}: {args.command} writes "
                                f"{allowed[0][1:].upper()} there; give a name ending in "
                                f"{' or '.join(allowed)}")
