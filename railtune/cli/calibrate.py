"""``railtune calibrate``: fit the track's ranged support parameters to its measurements."""

from __future__ import annotations

import argparse

from railtune.cli.common import file_output, plot_output
from railtune.cli.result import EXIT_NOT_SOLVED, EXIT_OK, CommandResult

__all__ = ["run"]


def run(args: argparse.Namespace) -> CommandResult:
    """Fit; a fit that does not converge keeps its outputs and exits 1 with a warning."""
    from railtune.problemfile.builder import load_problem
    from railtune.problemfile.calibration import calibrate
    from railtune.problemfile.errors import in_file

    problem = load_problem(args.problem)
    with in_file(problem.source):
        result = calibrate(problem, memory_limit=getattr(args, "memory_limit", None))
    spec = problem.calibration
    notes = () if spec is None else tuple(
        n for m in (spec.decay_rate, spec.receptance) if m is not None for n in m.notes)
    lines = (*result.summary().splitlines(), *(f"note: {note}" for note in notes))
    outputs = (*file_output(args.out, result.fitted_toml),
               *file_output(args.json, result.to_json),
               *plot_output(args.plot, result.plot))
    warnings: tuple[str, ...] = ()
    if not result.converged:
        warnings = (f"{problem.name}: the fit did not converge (IPOPT status "
                    f"{result.fit.status.value}); the values are its last iterate",)
    return CommandResult(lines, outputs, warnings,
                         EXIT_OK if result.converged else EXIT_NOT_SOLVED)
